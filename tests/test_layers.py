"""The package layers are one-way: groundsym <- sim <- executive."""

import subprocess
import sys


def loaded_after(statement: str) -> set[str]:
    code = f"import sys; {statement}; print(' '.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def test_importing_groundsym_loads_neither_pybullet_nor_unified_planning() -> None:
    modules = loaded_after("import groundsym, groundsym.world, groundsym.gaussian")
    assert "pybullet" not in modules
    assert not any(m == "unified_planning" or m.startswith("unified_planning.") for m in modules)
    assert not any(m.startswith(("executive", "sim.", "matplotlib", "dask")) for m in modules)


def test_the_command_line_imports_without_physics_or_planner() -> None:
    modules = loaded_after("import executive.cli")
    assert "pybullet" not in modules
    assert "matplotlib" not in modules
