"""The import graph of the project's own modules: one-way layers and no circle.

Read statically from the source (every ``import`` and ``from ... import``, at module
level or inside a function: a lazy import that goes back up is a circle all the same).
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("groundsym", "executive", "sim")


def module_name(path: Path) -> str:
    """Return the dotted module name of a source file under ROOT."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    """Return every module of the project's packages, by dotted name."""
    return {
        module_name(path): path
        for package in PACKAGES
        for path in sorted((ROOT / package).rglob("*.py"))
    }


def imported(name: str, path: Path, known: set[str]) -> Iterator[str]:
    """Yield the dotted names a module imports (project modules resolved to the module)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                candidate = f"{source}.{alias.name}"
                yield candidate if candidate in known else source


def graph() -> dict[str, set[str]]:
    """Return module -> the project modules it imports."""
    found = modules()
    known = set(found)
    return {
        name: {m for m in imported(name, path, known) if m in known and m != name}
        for name, path in found.items()
    }


def test_groundsym_imports_neither_sim_nor_executive_nor_physics_nor_the_planner() -> None:
    for name, path in modules().items():
        if not name.startswith("groundsym"):
            continue
        for target in imported(name, path, set()):
            top = target.split(".")[0]
            assert top not in ("sim", "executive", "pybullet", "unified_planning"), (name, target)


def test_sim_never_imports_the_executive() -> None:
    for name, path in modules().items():
        if name.startswith("sim"):
            assert not any(t.startswith("executive") for t in imported(name, path, set())), name


def test_the_executive_imports_sim_only_in_its_command_line() -> None:
    for name, path in modules().items():
        if name.startswith("executive") and not name.startswith("executive.cli"):
            sim = [t for t in imported(name, path, set()) if t.split(".")[0] == "sim"]
            assert not sim, (name, sim)


def test_no_module_imports_itself_back_through_others() -> None:
    edges = graph()
    state: dict[str, int] = {}
    stack: list[str] = []
    circles: list[list[str]] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for target in sorted(edges[node]):
            if state.get(target) == 1:
                circles.append([*stack[stack.index(target) :], target])
            elif target not in state:
                visit(target)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node)
    assert not circles, "import circles: " + "; ".join(" -> ".join(c) for c in circles)


@pytest.mark.parametrize("package", PACKAGES)
def test_the_graph_reads_every_module(package: str) -> None:
    assert any(name.startswith(package) for name in graph())
