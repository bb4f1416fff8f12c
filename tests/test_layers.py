"""The package layers are one-way: groundsym <- sim <- executive; start-up loads little."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
KITCHEN = ROOT / "domains" / "kitchen.pddl"
#: What a command that only reads PDDL never needs.
HEAVY = ("numpy", "scipy", "unified_planning", "up_fast_downward", "pybullet", "matplotlib")


def loaded_after(statement: str) -> set[str]:
    code = f"import sys; {statement}; print(' '.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def loaded_by_command(*argv: str) -> set[str]:
    """Return the modules loaded once `groundsym ARGV` ran (its output is dropped)."""
    code = (
        "import contextlib, io, sys\n"
        "from executive.cli import main\n"
        "out, err = io.StringIO(), io.StringIO()\n"
        "with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):\n"
        "    try:\n"
        f"        code = main({list(argv)!r})\n"
        "    except SystemExit as exit_:\n"
        "        code = exit_.code\n"
        "assert code == 0, code\n"
        "print(' '.join(sorted(sys.modules)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def of_packages(modules: set[str], packages: tuple[str, ...]) -> set[str]:
    return {m for m in modules if m.split(".")[0] in packages}


def test_importing_groundsym_loads_neither_pybullet_nor_unified_planning() -> None:
    modules = loaded_after("import groundsym, groundsym.world, groundsym.gaussian")
    assert "pybullet" not in modules
    assert not any(m == "unified_planning" or m.startswith("unified_planning.") for m in modules)
    assert not any(m.startswith(("executive", "sim.", "matplotlib", "dask")) for m in modules)


def test_the_command_line_imports_without_physics_or_planner() -> None:
    modules = loaded_after("import executive.cli")
    assert "pybullet" not in modules
    assert "matplotlib" not in modules


def test_importing_the_command_line_loads_no_subcommand_nor_numpy_nor_lark() -> None:
    modules = loaded_after("import executive.cli")
    assert of_packages(modules, (*HEAVY, "lark")) == set()
    assert {m for m in modules if m.startswith("executive.cli.")} == set()


def test_version_loads_no_subcommand_module() -> None:
    modules = loaded_by_command("--version")
    assert of_packages(modules, (*HEAVY, "lark")) == set()
    assert {m for m in modules if m.startswith("executive.cli.")} == set()


def test_check_loads_only_its_own_subcommand_module_and_no_numpy() -> None:
    modules = loaded_by_command("check", str(KITCHEN), str(ROOT / "problems" / "set-table-1.pddl"))
    assert of_packages(modules, HEAVY) == set()
    assert {m for m in modules if m.startswith("executive.cli.")} == {"executive.cli.pddl"}


def test_plan_with_the_default_validator_loads_no_unified_planning(tmp_path: Path) -> None:
    plan = tmp_path / "set-table.plan"
    problem = ROOT / "problems" / "set-table-1.pddl"
    modules = loaded_by_command("plan", str(KITCHEN), str(problem), "-o", str(plan))
    assert plan.read_text().startswith("(")
    assert of_packages(modules, HEAVY) == set()


def test_importing_groundsym_loads_no_numpy_until_an_observation_name_is_used() -> None:
    assert "numpy" not in loaded_after("import groundsym")
    assert "numpy" in loaded_after("import groundsym; groundsym.Observation")
    import groundsym
    from groundsym.observation import ACTIONS, SUPPORT_ACTIONS, Observation

    assert (groundsym.Observation, groundsym.ACTIONS) == (Observation, ACTIONS)
    assert groundsym.SUPPORT_ACTIONS == SUPPORT_ACTIONS
    assert {"ACTIONS", "Observation", "GroundsymError"} <= set(dir(groundsym))
    with pytest.raises(AttributeError, match="has no attribute 'Observaton'"):
        _ = groundsym.Observaton  # type: ignore[attr-defined]
