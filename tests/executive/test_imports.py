"""The executive's layering: outside its command line it imports nothing from the simulator."""

from __future__ import annotations

import ast
from pathlib import Path

EXECUTIVE = Path(__file__).parents[2] / "executive"


def imported(path: Path) -> set[str]:
    """Return the absolute module names a file imports, at any depth (lazy imports too)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    return names


def test_the_executive_outside_its_command_line_imports_nothing_from_sim() -> None:
    files = [p for p in EXECUTIVE.rglob("*.py") if "cli" not in p.relative_to(EXECUTIVE).parts]
    assert files
    offenders = {
        str(p.relative_to(EXECUTIVE)): sorted(n for n in imported(p) if n.split(".")[0] == "sim")
        for p in files
    }
    assert {k: v for k, v in offenders.items() if v} == {}
