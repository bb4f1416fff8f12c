"""The package layers are one-way: groundsym <- sim <- executive; start-up loads little."""

import ast
import importlib.util
import pkgutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
KITCHEN = ROOT / "domains" / "kitchen.pddl"
#: What a command that only reads PDDL never needs.
HEAVY = ("numpy", "scipy", "unified_planning", "up_fast_downward", "pybullet", "matplotlib")
#: What no module of groundsym may import: the physics, the planner, the layers above.
NOT_IN_GROUNDSYM = ("pybullet", "pybullet_data", "unified_planning", "up_fast_downward")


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
        _ = groundsym.Observaton


def walk(package: str) -> Iterator[tuple[str, Path]]:
    """Yield (dotted name, source file) of package and every module below it, importing none.

    ``pkgutil.walk_packages`` would import each subpackage to read its ``__path__``
    (``executive.skills`` alone pulls in numpy and the whole skill stack); the finders
    that ``pkgutil.iter_modules`` yields locate each source file without importing it.
    """
    yield package, ROOT / package / "__init__.py"
    stack = [(package, ROOT / package)]
    while stack:
        prefix, folder = stack.pop()
        for info in pkgutil.iter_modules([str(folder)], prefix + "."):
            spec = info.module_finder.find_spec(info.name, None)
            assert spec is not None and spec.origin is not None, info.name
            yield info.name, Path(spec.origin)
            if info.ispkg:
                stack.append((info.name, Path(spec.origin).parent))


def imports_of(name: str, source: Path) -> set[str]:
    """Return every dotted name source imports (relative imports resolved), lazy ones too."""
    package = name if source.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(source.read_text(encoding="utf-8"), str(source))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = importlib.util.resolve_name("." * node.level + (node.module or ""), package)
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names if alias.name != "*")
    return found


def tops(names: set[str]) -> set[str]:
    return {n.split(".")[0] for n in names}


def test_the_walk_finds_every_module_of_groundsym_and_the_executive() -> None:
    walked = {name: path for package in ("groundsym", "executive") for name, path in walk(package)}
    assert {"groundsym.world", "groundsym.pddl.compile.tidy", "executive.skills.pick"} <= set(
        walked
    )
    assert {"executive.cli", "executive.cli.demo", "executive.__main__"} <= set(walked)
    on_disk = {
        ".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
        for package in ("groundsym", "executive")
        for p in (ROOT / package).rglob("*.py")
    }
    assert set(walked) == on_disk
    assert len(walked) >= 90
    assert all(path.is_file() for path in walked.values())


def test_the_import_reader_resolves_relative_imports() -> None:
    found = imports_of("groundsym.pddl.compile", ROOT / "groundsym/pddl/compile/__init__.py")
    assert {"groundsym.pddl.compile.tidy", "groundsym.pddl.compile.tidy.tidy"} <= found
    found = imports_of("executive.skills.pick", ROOT / "executive/skills/pick.py")
    assert "groundsym.world" in found or "groundsym.world.Outcome" in found
    assert not any(n.startswith(".") for n in found)


def test_no_groundsym_module_imports_the_physics_or_the_planner() -> None:
    offending = {
        name: sorted(tops(imports_of(name, path)) & set(NOT_IN_GROUNDSYM))
        for name, path in walk("groundsym")
    }
    assert {name: found for name, found in offending.items() if found} == {}


def test_executive_modules_import_sim_only_in_the_command_line() -> None:
    offending = {
        name: sorted(n for n in imports_of(name, path) if n.split(".")[0] == "sim")
        for name, path in walk("executive")
        if name != "executive.cli" and not name.startswith("executive.cli.")
    }
    assert {name: found for name, found in offending.items() if found} == {}
    demo = imports_of("executive.cli.demo", ROOT / "executive/cli/demo.py")
    assert "sim" in tops(demo)  # the composition root is where the kitchen is wired in


def test_only_the_composition_root_judges_or_reads_the_truth() -> None:
    """The judge (executive.evaluation) and a world's truth are used only beside the CLI."""
    core = {
        name: path
        for name, path in walk("executive")
        if name != "executive.cli" and not name.startswith("executive.cli.")
    }
    judging = {
        name: sorted(n for n in imports_of(name, path) if n.startswith("executive.evaluation"))
        for name, path in core.items()
        if name != "executive.evaluation"
    }
    assert {name: found for name, found in judging.items() if found} == {}
    readers = {
        name
        for name, path in core.items()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.Attribute) and node.attr in ("truth", "fault_log", "things")
    }
    assert readers == set()
    judge = imports_of("executive.cli.judge", ROOT / "executive/cli/judge.py")
    assert {"executive.evaluation", "groundsym.world.WorldOnly"} <= judge
