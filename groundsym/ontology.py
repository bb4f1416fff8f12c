"""The class ontology: parent–child relations between object classes (paper Section III-A.3).

An ontology file is TOML with one table, ``[parents]``, mapping each class to its
parent class; a class named only as a parent is a root::

    [parents]
    milk = "dairy"
    dairy = "food"

A query for an abstract class (``food``) answers from the mixtures of all its
descendants (ontological generalization). The kitchen ontology ships as
``groundsym/data/ontology.toml``.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType

from groundsym.errors import SourceError, UnknownNameError
from groundsym.files import decode_text
from groundsym.nesting import MAX_TOML_DEPTH, line_and_column, toml_too_deep

#: A class name: lower-case letters, digits, '-' and '_', starting with a letter.
CLASS_NAME = re.compile(r"[a-z][a-z0-9_-]*\Z")


class OntologyError(SourceError, ValueError):
    """An ontology file is not valid TOML, names a bad class, or has a cycle."""


@dataclass(frozen=True, slots=True)
class Ontology:
    """A forest of classes: ``parents`` maps each non-root class to its parent class."""

    parents: Mapping[str, str]
    _children: Mapping[str, tuple[str, ...]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        parents = dict(self.parents)
        for child, parent in parents.items():
            for name in (child, parent):
                if not isinstance(name, str) or not CLASS_NAME.match(name):
                    raise OntologyError(
                        f"expected a class name (lower-case letters, digits, '-', '_'), "
                        f"got {name!r}"
                    )
            if child == parent:
                raise OntologyError(f"class {child!r} cannot be its own parent")
        for start in parents:
            seen = [start]
            node = parents.get(start)
            while node is not None:
                if node in seen:
                    cycle = " -> ".join(repr(c) for c in [*seen[seen.index(node) :], node])
                    raise OntologyError(
                        f"the parent relation has a cycle: {cycle}; make one of them a root"
                    )
                seen.append(node)
                node = parents.get(node)
        children: dict[str, list[str]] = {}
        for child, parent in parents.items():
            children.setdefault(parent, []).append(child)
        object.__setattr__(self, "parents", MappingProxyType(parents))
        object.__setattr__(
            self,
            "_children",
            MappingProxyType({k: tuple(sorted(v)) for k, v in children.items()}),
        )

    @classmethod
    def default(cls) -> Ontology:
        """Return the kitchen ontology shipped in groundsym/data/ontology.toml."""
        resource = resources.files("groundsym") / "data" / "ontology.toml"
        return cls.parse(resource.read_text(encoding="utf-8"), "groundsym/data/ontology.toml")

    @classmethod
    def load(cls, path: str | Path) -> Ontology:
        """Return the ontology of a TOML file; OntologyError (file:line) if it is bad."""
        try:
            data = Path(path).read_bytes()
        except OSError as exc:
            raise OntologyError(
                f"cannot read the ontology file: {exc.strerror or exc}", path
            ) from None
        return cls.parse(decode_text(data, path, OntologyError, "a TOML ontology"), path)

    @classmethod
    def parse(cls, text: str, path: str | Path | None = None) -> Ontology:
        """Return the ontology of TOML text; errors name path:line."""
        lines = text.splitlines()
        deep = toml_too_deep(text)
        if deep is not None:
            row, column = line_and_column(text, deep)
            raise OntologyError(
                f"arrays and tables nested deeper than {MAX_TOML_DEPTH} levels: expected an "
                "ontology of [classes]",
                path,
                row,
                column,
                lines[row - 1] if row <= len(lines) else None,
            )
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            found = re.search(r"\(at line (\d+), column (\d+)\)", str(exc))
            message = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(exc))
            if found is None:
                raise OntologyError(f"invalid TOML: {message}", path) from None
            row, column = int(found.group(1)), int(found.group(2))
            shown = lines[row - 1] if 0 < row <= len(lines) else None
            raise OntologyError(f"invalid TOML: {message}", path, row, column, shown) from None

        def where(key: str) -> tuple[int | None, str | None]:
            pattern = re.compile(rf"^\s*[\"']?{re.escape(key)}[\"']?\s*=")
            for number, line in enumerate(lines, 1):
                if pattern.match(line):
                    return number, line
            return None, None

        extra = sorted(set(data) - {"parents"})
        if extra:
            line, source = where(extra[0])
            raise OntologyError(
                f"unknown key {extra[0]!r}: an ontology file holds only the table [parents]",
                path,
                line,
                None,
                source,
            )
        table = data.get("parents", {})
        if not isinstance(table, dict):
            line, source = where("parents")
            raise OntologyError(
                'expected a table [parents] of class = "parent" entries', path, line, None, source
            )
        for child, parent in table.items():
            if not isinstance(parent, str):
                line, source = where(child)
                raise OntologyError(
                    f"expected the parent of {child!r} as a string, got {parent!r}",
                    path,
                    line,
                    None,
                    source,
                )
        try:
            return cls(table)
        except OntologyError as exc:
            names = re.findall(r"'([^']*)'", exc.message)
            at, text_line = where(names[0]) if names else (None, None)
            raise OntologyError(exc.message, path, at, None, text_line) from None

    def __contains__(self, cls: object) -> bool:
        return isinstance(cls, str) and (cls in self.parents or cls in self._children)

    def __iter__(self) -> Iterator[str]:
        return iter(self.classes())

    def __len__(self) -> int:
        return len(self.classes())

    def classes(self) -> tuple[str, ...]:
        """Return every class of the ontology, sorted."""
        return tuple(sorted(set(self.parents) | set(self._children)))

    def _check(self, cls: str) -> None:
        if cls not in self:
            raise UnknownNameError("class", cls, self.classes())

    def parent(self, cls: str) -> str | None:
        """Return the parent class of cls, or None for a root."""
        self._check(cls)
        return self.parents.get(cls)

    def ancestors(self, cls: str) -> tuple[str, ...]:
        """Return the ancestors of cls, nearest first (its parent, ..., its root)."""
        self._check(cls)
        found: list[str] = []
        node = self.parents.get(cls)
        while node is not None:
            found.append(node)
            node = self.parents.get(node)
        return tuple(found)

    def children(self, cls: str) -> tuple[str, ...]:
        """Return the direct children of cls, sorted."""
        self._check(cls)
        return self._children.get(cls, ())

    def descendants(self, cls: str) -> tuple[str, ...]:
        """Return every descendant of cls (not cls itself), depth first, children sorted."""
        self._check(cls)
        found: list[str] = []
        stack = list(reversed(self._children.get(cls, ())))
        while stack:
            node = stack.pop()
            found.append(node)
            stack.extend(reversed(self._children.get(node, ())))
        return tuple(found)

    def leaves(self, cls: str) -> tuple[str, ...]:
        """Return the descendants of cls that have no children ((cls,) when cls is a leaf)."""
        below = self.descendants(cls)
        if not below:
            return (cls,)
        return tuple(c for c in below if c not in self._children)

    def roots(self) -> tuple[str, ...]:
        """Return the classes without a parent, sorted."""
        return tuple(c for c in self.classes() if c not in self.parents)

    def expand(self, cls: str) -> tuple[str, ...]:
        """Return cls followed by its descendants: the classes a query for cls answers from."""
        if cls not in self:
            return (cls,)
        return (cls, *self.descendants(cls))
