"""Scene descriptions: a kitchen's furniture, objects and robot start, read from TOML.

A scene file has a ``[kitchen]`` table (name, room size, the robot's start stand), one
``[[furniture]]`` table per piece and one ``[[objects]]`` table per object::

    [kitchen]
    name = "default"
    room = [-2.6, -1.8, 3.6, 2.0]   # x_min, y_min, x_max, y_max of the walls (m)
    start = "table"                  # the stand the robot starts at

    [[furniture]]
    name = "fridge"                  # also the name of its place and its stand
    kind = "cabinet"                 # table | counter | cabinet | shelf
    position = [-1.9, 1.675]         # centre of the footprint (m, world frame)
    yaw = 0                          # degrees, a multiple of 90; 0 = front faces −y
    size = [0.65, 0.65, 1.75]        # width (x), depth (y), height (z) in m
    colour = [0.93, 0.94, 0.96]
    bottom = 0.3                     # cabinet/shelf: height of the lowest board (m)
    boards = [0.75, 1.15]            # cabinet/shelf: heights of the boards above it
    door = { name = "fridge-door", hinge = "left" }   # optional: angle = 100 (degrees)
    stand_distance = 0.5             # from the front face to the robot's base centre (m)
    # counter: drawer = { name = "drawer", width = 0.6, depth = 0.45, height = 0.12,
    #                     bottom = 0.68, travel = 0.26 }

    [[objects]]
    class = "milk"                   # a class of sim.objects
    place = "fridge"                 # where it starts (a random free reachable spot)
    # name = "milk-1"                # default: class-N, numbered per class
    # position = [x, y, z]           # optional exact centre instead of a random spot

    [homes]                          # the household's homes: class = place, or
    milk = "fridge"                  #   class = { place = weight, ... }
    cup = { shelf = 2, table = 1 }

The ``[homes]`` table is where the household keeps each class: the scripted operator
puts things away there (drawing among several homes by their weights), and the judge of
an episode expects a stowed object at one of its homes other than the table
(:meth:`Scene.stow_homes`; the heaviest of them is its *home*, :meth:`Scene.home`). A
scene without ``[homes]`` has the shipped kitchen's.

Kinds: a ``table`` (top on four legs), a ``counter`` (a block with a worktop, perhaps a
drawer), a ``cabinet`` (walls, boards, perhaps a hinged door: fridge, cupboard) and a
``shelf`` (a cabinet without a door). Every piece of furniture is a place (the drawer is
one too) and has a stand pose in front of it; the default kitchen ships in
``sim/scenes/default/kitchen.toml``. The Panda reaches front grasps poorly between about
0.15 and 0.4 m above its mount (0.45 m): boards at 0.3, 0.95 and 1.3 m suit it.
"""

from __future__ import annotations

import functools
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from groundsym.errors import InputError, SourceError
from groundsym.files import decode_text
from groundsym.nesting import MAX_TOML_DEPTH, line_and_column, toml_too_deep
from sim.objects import OBJECT_CLASSES

#: The default kitchen shipped with the package.
DEFAULT_SCENE = Path(__file__).parent / "scenes" / "default" / "kitchen.toml"

KINDS = ("table", "counter", "cabinet", "shelf")
#: The place the set-table task fills and the stow-away task clears.
TABLE = "table"


class SceneError(SourceError):
    """A scene file is not valid TOML or does not describe a kitchen."""


@dataclass(frozen=True, slots=True)
class Door:
    """A hinged door across a cabinet's front: name, hinge side, opening angle (rad)."""

    name: str
    hinge: str = "left"
    angle: float = math.radians(100)

    def __post_init__(self) -> None:
        if self.hinge not in ("left", "right"):
            raise ValueError(f"door hinge must be 'left' or 'right', got {self.hinge!r}")
        if not 0 < self.angle <= math.radians(120):
            raise ValueError(f"door angle must be in (0, 120] degrees, got {self.angle}")


@dataclass(frozen=True, slots=True)
class Drawer:
    """A drawer in a counter: name, outer width, depth and height (m), bottom height, travel."""

    name: str
    width: float = 0.5
    depth: float = 0.45
    height: float = 0.12
    bottom: float = 0.68
    travel: float = 0.34

    def __post_init__(self) -> None:
        for key in ("width", "depth", "height", "bottom", "travel"):
            value = getattr(self, key)
            if value <= 0:
                raise ValueError(f"drawer {key} must be positive, got {value}")
        if self.travel >= self.depth:
            raise ValueError(
                f"drawer travel must be less than its depth {self.depth}, got {self.travel}"
            )


@dataclass(frozen=True, slots=True)
class Furniture:
    """One piece of furniture: name (= its place and stand), kind, footprint centre, yaw, size.

    ``yaw`` is in degrees (a multiple of 90; 0 means the front faces −y); ``size`` is
    width, depth, height (m). Cabinets and shelves have boards at ``bottom`` and
    ``boards`` (heights, m); a cabinet may have a ``door``, a counter a ``drawer``.
    """

    name: str
    kind: str
    position: tuple[float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0
    colour: tuple[float, float, float] = (0.8, 0.8, 0.8)
    bottom: float = 0.0
    boards: tuple[float, ...] = ()
    door: Door | None = None
    drawer: Drawer | None = None
    stand_distance: float = 0.5

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"furniture kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if min(self.size) <= 0:
            raise ValueError(f"furniture size must be positive (m), got {list(self.size)}")
        if self.yaw % 90 != 0:
            raise ValueError(f"furniture yaw must be a multiple of 90 degrees, got {self.yaw}")
        heights = (self.bottom, *self.boards)
        if any(b >= a for a, b in zip(heights[1:], heights, strict=False)) or any(
            h <= 0 or h >= self.size[2] for h in self.boards
        ):
            raise ValueError(
                f"boards of {self.name!r} must rise from bottom {self.bottom} and stay below "
                f"the height {self.size[2]}, got {list(self.boards)}"
            )
        if self.door is not None and self.kind != "cabinet":
            raise ValueError(f"only a cabinet has a door, {self.name!r} is a {self.kind}")
        if self.drawer is not None:
            if self.kind != "counter":
                raise ValueError(f"only a counter has a drawer, {self.name!r} is a {self.kind}")
            if self.drawer.width >= self.size[0] or self.drawer.depth >= self.size[1]:
                raise ValueError(f"the drawer of {self.name!r} must fit inside the counter")
            if self.drawer.bottom + self.drawer.height >= self.size[2] - 0.04:
                raise ValueError(f"the drawer of {self.name!r} must fit below the counter top")


@dataclass(frozen=True, slots=True)
class ObjectPlacement:
    """An object of the scene: class label, instance name, starting place or exact position."""

    cls: str
    name: str
    place: str | None = None
    position: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if self.cls not in OBJECT_CLASSES:
            raise ValueError(
                f"unknown object class {self.cls!r} (known: {', '.join(sorted(OBJECT_CLASSES))})"
            )
        if (self.place is None) == (self.position is None):
            raise ValueError(f"object {self.name!r} needs exactly one of place or position")


def place_names(furniture: tuple[Furniture, ...]) -> tuple[str, ...]:
    """Return the names of the places of some furniture: each piece, then its drawer."""
    out: list[str] = []
    for f in furniture:
        out.append(f.name)
        if f.drawer is not None:
            out.append(f.drawer.name)
    return tuple(out)


@functools.cache
def default_homes() -> Mapping[str, Mapping[str, float]]:
    """Return the shipped kitchen's [homes] (class -> {place: weight}), read once."""
    data = tomllib.loads(DEFAULT_SCENE.read_text(encoding="utf-8"))
    homes = _Builder("", DEFAULT_SCENE).homes(data["homes"])
    return MappingProxyType({c: MappingProxyType(h) for c, h in homes.items()})


@dataclass(frozen=True, slots=True)
class Scene:
    """A kitchen: name, room walls (x_min, y_min, x_max, y_max), furniture, objects, start stand."""

    name: str
    room: tuple[float, float, float, float]
    furniture: tuple[Furniture, ...]
    objects: tuple[ObjectPlacement, ...]
    start: str
    path: str | None = None
    homes: Mapping[str, Mapping[str, float]] = field(default_factory=lambda: default_homes())

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "homes",
            MappingProxyType({c: MappingProxyType(dict(h)) for c, h in self.homes.items()}),
        )
        names = [f.name for f in self.furniture]
        if len(set(names)) != len(names):
            raise ValueError(f"furniture names must be unique, got {names}")
        articulations = [
            a.name for f in self.furniture for a in (f.door, f.drawer) if a is not None
        ]
        if set(articulations) & set(names) or len(set(articulations)) != len(articulations):
            raise ValueError("door and drawer names must be unique and differ from furniture")
        places = self.places()
        for obj in self.objects:
            if obj.place is not None and obj.place not in places:
                raise ValueError(
                    f"object {obj.name!r} starts at unknown place {obj.place!r} "
                    f"(known: {', '.join(places)})"
                )
        objects = [o.name for o in self.objects]
        if len(set(objects)) != len(objects):
            raise ValueError(f"object names must be unique, got {objects}")
        if self.start not in names:
            raise ValueError(
                f"start stand must be a piece of furniture ({', '.join(names)}), got {self.start!r}"
            )

    def home(self, cls: str) -> str | None:
        """Return the home of a class: the heaviest of its homes in this kitchen but the table.

        Ties go to the home listed first; None when the class has no such home here.
        """
        homes = self.stow_homes(cls)
        return homes[0] if homes else None

    def stow_homes(self, cls: str) -> tuple[str, ...]:
        """Return every home of a class in this kitchen but the table, heaviest first.

        These are the places the household itself puts the class away in (the operator
        draws among them by weight, and its tidying leaves an object at any of them), so
        a stowed object is at home at any one. Ties keep the order listed; empty when the
        class has no such home here.
        """
        places = set(self.places())
        options = [
            (place, weight)
            for place, weight in self.homes.get(cls, {}).items()
            if place in places and place != TABLE
        ]
        order = sorted(range(len(options)), key=lambda i: (-options[i][1], i))
        return tuple(options[i][0] for i in order)

    def places(self) -> tuple[str, ...]:
        """Return the names of the places objects can be at (furniture and drawers)."""
        return place_names(self.furniture)

    def get(self, name: str) -> Furniture:
        """Return the piece of furniture called name."""
        for f in self.furniture:
            if f.name == name:
                return f
        raise KeyError(name)


_TOML_POSITION = re.compile(r"\(at line (\d+), column (\d+)\)")


def load_scene(path: str | Path | None = None) -> Scene:
    """Return the scene in the TOML file at path (default: the shipped default kitchen)."""
    file = DEFAULT_SCENE if path is None else Path(path)
    try:
        data = file.read_bytes()
    except IsADirectoryError:
        raise InputError(
            f"{file}: is a folder, not a scene file; give a TOML file such as {DEFAULT_SCENE}"
        ) from None
    except OSError as exc:
        raise InputError(
            f"cannot read scene file {str(file)!r}: {exc.strerror}; "
            f"give an existing TOML file (the default is {DEFAULT_SCENE})"
        ) from None
    return parse_scene(decode_text(data, file, SceneError, "a TOML scene"), file)


def parse_scene(text: str, path: str | Path | None = None) -> Scene:
    """Return the scene described by TOML text (path names it in messages)."""
    deep = toml_too_deep(text)
    if deep is not None:
        row, column = line_and_column(text, deep)
        raise SceneError(
            f"arrays and tables nested deeper than {MAX_TOML_DEPTH} levels: expected a scene "
            "(see sim/scene.py for the format)",
            path,
            row,
            column,
            _line(text, row),
        )
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        match = _TOML_POSITION.search(message)
        line = col = None
        if match:
            line, col = int(match.group(1)), int(match.group(2))
            message = message[: match.start()].strip()
        raise SceneError(message, path, line, col, _line(text, line)) from None
    builder = _Builder(text, path)
    return builder.scene(data)


def _line(text: str, line: int | None) -> str | None:
    if line is None:
        return None
    lines = text.splitlines()
    return lines[line - 1] if 0 < line <= len(lines) else None


class _Builder:
    """Turns parsed TOML into a Scene, locating each error at the key it concerns."""

    def __init__(self, text: str, path: str | Path | None) -> None:
        self.text = text
        self.path = path

    def error(self, message: str, key: str | None = None, nth: int = 0) -> SceneError:
        line = col = None
        if key is not None:
            pattern = re.compile(rf"^\s*{re.escape(key)}\s*=", re.MULTILINE)
            hits = list(pattern.finditer(self.text))
            if hits:
                hit = hits[min(nth, len(hits) - 1)]
                line = self.text.count("\n", 0, hit.start()) + 1
                start = self.text.rfind("\n", 0, hit.start()) + 1
                col = (
                    len(self.text[start : hit.start()])
                    + len(hit.group(0))
                    - len(hit.group(0).lstrip())
                    + 1
                )
        return SceneError(message, self.path, line, col, _line(self.text, line))

    def error_in(
        self, message: str, section: str, index: int, key: str | None = None
    ) -> SceneError:
        """Return the error located at key in the index-th [[section]] table (else its header)."""
        headers = list(re.finditer(rf"^\s*\[\[\s*{re.escape(section)}\s*\]\]", self.text, re.M))
        if index >= len(headers):  # an inline array of tables: no header to point at
            return self.error(message, key)
        begin = headers[index].start()
        following = re.compile(r"^\s*\[", re.MULTILINE).search(self.text, headers[index].end())
        end = len(self.text) if following is None else following.start()
        at = begin
        outer, _, inner = (key or "").partition(".")  # "drawer.travel": a key of an inline table
        if outer:
            hit = re.compile(rf"^\s*{re.escape(outer)}\s*=|[{{,]\s*{re.escape(outer)}\s*=", re.M)
            found = hit.search(self.text, begin, end)
            if found is not None:
                at = _key_start(found)
                if inner:
                    brace = self.text.find("}", at, end)
                    within = re.compile(rf"[{{,]\s*{re.escape(inner)}\s*=")
                    sub = within.search(self.text, at, end if brace < 0 else brace)
                    if sub is not None:
                        at = _key_start(sub)
        line = self.text.count("\n", 0, at) + 1
        column = at - (self.text.rfind("\n", 0, at) + 1) + 1
        return SceneError(message, self.path, line, column, _line(self.text, line))

    def section(self, data: Mapping[str, Any], key: str, kind: type) -> Any:
        value = data.get(key)
        if not isinstance(value, kind):
            raise self.error(
                f"expected a [{key}] table" if kind is dict else f"expected [[{key}]] tables",
                key,
            )
        return value

    def scene(self, data: Mapping[str, Any]) -> Scene:
        unknown = set(data) - {"kitchen", "furniture", "objects", "homes"}
        if unknown:
            raise self.error(
                f"unknown section {sorted(unknown)[0]!r} (known: kitchen, furniture, objects, "
                "homes)"
            )
        homes = None if "homes" not in data else self.homes(data["homes"])
        kitchen = self.section(data, "kitchen", dict)
        furniture = tuple(
            self.furniture(f, i) for i, f in enumerate(self.section(data, "furniture", list))
        )
        named = place_names(furniture)
        for cls, weights in (homes or {}).items():
            strays = sorted(set(weights) - set(named))
            if strays:
                raise self.error(
                    f"[homes]: {cls} has a home at unknown place {strays[0]!r} "
                    f"(known: {', '.join(named)})",
                    cls,
                )
        counts: dict[str, int] = {}
        objects = []
        for i, o in enumerate(data.get("objects", [])):
            objects.append(self.placement(o, i, counts))
        try:
            room = _floats(kitchen.get("room", (-3.0, -2.0, 3.0, 2.0)), 4, "room")
            if len(room) != 4 or room[0] >= room[2] or room[1] >= room[3]:
                raise ValueError(f"room must be [x_min, y_min, x_max, y_max], got {list(room)}")
            return Scene(
                name=str(kitchen.get("name", "kitchen")),
                room=room,
                furniture=furniture,
                objects=tuple(objects),
                start=str(kitchen.get("start", furniture[0].name if furniture else "")),
                path=None if self.path is None else str(self.path),
                **({} if homes is None else {"homes": homes}),
            )
        except (ValueError, TypeError) as exc:
            raise self.error(str(exc), "room" if "room" in str(exc) else None) from None

    def homes(self, raw: Any) -> dict[str, dict[str, float]]:
        """Return the [homes] table: class -> {place: weight} (a bare place has weight 1)."""
        if not isinstance(raw, dict):
            raise self.error("expected a [homes] table of class = place", "homes")
        out: dict[str, dict[str, float]] = {}
        for cls, value in raw.items():
            if cls not in OBJECT_CLASSES:
                raise self.error(
                    f"[homes]: unknown object class {cls!r} "
                    f"(known: {', '.join(sorted(OBJECT_CLASSES))})",
                    cls,
                )
            if isinstance(value, str):
                out[cls] = {value: 1.0}
                continue
            if not isinstance(value, dict) or not value:
                raise self.error(
                    f"[homes]: {cls} must be a place or a table {{ place = weight, ... }}, "
                    f"got {value!r}",
                    cls,
                )
            weights = {}
            for place, weight in value.items():
                try:
                    number = _number(weight, f"the weight of {cls} at {place}")
                except _ValueAtKeyError as exc:
                    raise self.error(f"[homes]: {exc}", cls) from None
                if number <= 0:
                    raise self.error(
                        f"[homes]: the weight of {cls} at {place} must be positive, got {number}",
                        cls,
                    )
                weights[str(place)] = number
            out[cls] = weights
        return out

    def furniture(self, raw: Any, index: int) -> Furniture:
        allowed = {
            "name",
            "kind",
            "position",
            "size",
            "yaw",
            "colour",
            "bottom",
            "boards",
            "door",
            "drawer",
            "stand_distance",
        }
        if not isinstance(raw, dict):
            raise self.error("expected a [[furniture]] table", "furniture")
        unknown = set(raw) - allowed
        if unknown:
            key = sorted(unknown)[0]
            raise self.error(
                f"unknown furniture key {key!r} (known: {', '.join(sorted(allowed))})", key
            )
        try:
            door = raw.get("door")
            drawer = raw.get("drawer")
            return Furniture(
                name=str(raw["name"]),
                kind=str(raw["kind"]),
                position=_floats(raw["position"], 2, "position"),  # type: ignore[arg-type]
                size=_floats(raw["size"], 3, "size"),  # type: ignore[arg-type]
                yaw=_number(raw.get("yaw", 0.0), "yaw"),
                colour=_floats(raw.get("colour", (0.8, 0.8, 0.8)), 3, "colour"),  # type: ignore[arg-type]
                bottom=_number(raw.get("bottom", 0.0), "bottom"),
                boards=_floats(raw.get("boards", ()), None, "boards"),
                door=None
                if door is None
                else Door(
                    name=str(door["name"]),
                    hinge=str(door.get("hinge", "left")),
                    angle=math.radians(_number(door.get("angle", 100.0), "angle")),
                ),
                drawer=None if drawer is None else _drawer(drawer),
                stand_distance=_number(raw.get("stand_distance", 0.5), "stand_distance"),
            )
        except KeyError as exc:
            raise self.error_in(
                f"furniture #{index + 1} lacks the key {exc.args[0]!r}", "furniture", index
            ) from None
        except (ValueError, TypeError) as exc:
            key = _key_of(exc, allowed)
            raise self.error_in(f"furniture #{index + 1}: {exc}", "furniture", index, key) from None

    def placement(self, raw: Any, index: int, counts: dict[str, int]) -> ObjectPlacement:
        allowed = {"class", "name", "place", "position"}
        if not isinstance(raw, dict):
            raise self.error("expected an [[objects]] table", "objects")
        unknown = set(raw) - allowed
        if unknown:
            key = sorted(unknown)[0]
            raise self.error(
                f"unknown object key {key!r} (known: {', '.join(sorted(allowed))})", key
            )
        try:
            cls = str(raw["class"])
            counts[cls] = counts.get(cls, 0) + 1
            position = raw.get("position")
            return ObjectPlacement(
                cls=cls,
                name=str(raw.get("name", f"{cls}-{counts[cls]}")),
                place=None if raw.get("place") is None else str(raw["place"]),
                position=None if position is None else _floats(position, 3, "position"),  # type: ignore[arg-type]
            )
        except KeyError as exc:
            raise self.error_in(
                f"object #{index + 1} lacks the key {exc.args[0]!r}", "objects", index
            ) from None
        except (ValueError, TypeError) as exc:
            key = _key_of(exc, allowed)
            raise self.error_in(f"object #{index + 1}: {exc}", "objects", index, key) from None


class _ValueAtKeyError(ValueError):
    """A value of the scene that is not what its key takes; key locates it in the file."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(message)
        self.key = key


def _number(value: Any, key: str) -> float:
    """Return value as a float: a finite TOML number (not a boolean, not a string)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _ValueAtKeyError(key, f"{key} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise _ValueAtKeyError(key, f"{key} must be a finite number, got {value}")
    return float(value)


def _floats(values: Any, n: int | None, what: str) -> tuple[float, ...]:
    if not isinstance(values, list | tuple) or (n is not None and len(values) != n):
        count = "numbers" if n is None else f"{n} numbers"
        raise _ValueAtKeyError(what, f"{what} must be a list of {count}, got {values!r}")
    return tuple(_number(v, what) for v in values)


def _key_start(match: re.Match[str]) -> int:
    """Return where the key of a ``key =`` match starts (after the spaces, ``{`` or ``,``)."""
    return match.start() + len(match.group(0)) - len(match.group(0).lstrip(" \t{,"))


def _key_of(exc: BaseException, keys: set[str]) -> str | None:
    """Return the key an error concerns: its own, or the first key its message names."""
    if isinstance(exc, _ValueAtKeyError):
        return exc.key
    text = str(exc)
    named = [(text.find(k), k) for k in keys if re.search(rf"\b{re.escape(k)}\b", text)]
    return min(named)[1] if named else None


_DRAWER_KEYS = {"name", "width", "depth", "height", "bottom", "travel"}


def _drawer(raw: Any) -> Drawer:
    """Return the Drawer of a ``drawer = { ... }`` table; an error names its key as drawer.KEY."""
    if not isinstance(raw, dict) or "name" not in raw:
        raise ValueError("drawer must be a table with a name")
    unknown = set(raw) - _DRAWER_KEYS
    if unknown:
        key = sorted(unknown)[0]
        raise _ValueAtKeyError(
            f"drawer.{key}", f"unknown drawer key {key!r} (known: {sorted(_DRAWER_KEYS)})"
        )
    try:
        args: dict[str, Any] = {
            k: (str(v) if k == "name" else _number(v, k)) for k, v in raw.items()
        }
        return Drawer(**args)
    except _ValueAtKeyError as exc:
        raise _ValueAtKeyError(f"drawer.{exc.key}", str(exc)) from None
    except ValueError as exc:
        key = _key_of(exc, _DRAWER_KEYS - {"name"})
        raise _ValueAtKeyError("drawer" if key is None else f"drawer.{key}", str(exc)) from None
