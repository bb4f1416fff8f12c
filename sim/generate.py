"""Kitchens nobody tuned for: a seeded generator of scene files.

:func:`generate_scene` draws a kitchen from a seed and returns its scene file (TOML, the
format of :mod:`sim.scene`):

- a room 5.6–7.0 m wide and 4.2–4.8 m deep, the dining table in its middle;
- the units — fridge, counter, cupboard, shelf and, where the seed wants it, a second
  shelf — along the back wall and the two side walls, each turned to face the room
  (``yaw`` 0 on the back wall, 90 on the left, 270 on the right), in an order and with
  gaps the seed draws, never in a corner another unit's stand needs;
- real sizes drawn from ranges (a fridge 0.6–0.7 m wide and 1.7–1.85 m tall, a counter
  0.88–0.92 m high, ...), with boards at the heights the Panda reaches well (the lowest
  at 0.3 m, then 0.95 m and, in a tall cabinet, 1.3 m, each moved by up to 2 cm);
- a drawer under the counter top where the seed wants it (four kitchens in five),
  always more than ``LEVEL_GAP`` below the worktop, and the knife's home then;
- the objects of the shipped kitchen, each starting at its home, and the shipped
  kitchen's ``[homes]`` (the knife's is the counter when there is no drawer).

Every generated kitchen is checked before it is returned: it must parse, and the
simulator must lay its objects out — plus a cup on the table and one on the second
shelf — at free spots their stands reach (:class:`sim.kitchen.Kitchen` refuses a layout
it cannot reach). A draw that fails the check is drawn again from the next sub-seed, at
most ``attempts`` times.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from groundsym.errors import InputError
from sim.scene import Scene, parse_scene

#: Clearance (m) kept free at each end of a wall: the corner belongs to no unit, so a
#: unit's stand never meets the unit on the next wall.
CORNER = 1.25
#: Gap (m) between the ends of neighbouring units on one wall, drawn in this range.
GAP = (0.15, 0.45)

#: The objects of a generated kitchen: class and the place it starts at (its home).
OBJECTS: tuple[tuple[str, str], ...] = (
    ("milk", "fridge"),
    ("juice", "fridge"),
    ("beer", "fridge"),
    ("meat", "fridge"),
    ("dough", "fridge"),
    ("cereal", "cupboard"),
    ("bread", "cupboard"),
    ("coffee", "shelf"),
    ("wine", "shelf"),
    ("cup", "shelf"),
    ("plate", "counter"),
    ("bowl", "counter"),
    ("pot", "counter"),
    ("knife", "drawer"),
)

_COLOURS = {
    "fridge": ((0.93, 0.94, 0.96), (0.80, 0.82, 0.85), (0.30, 0.32, 0.35)),
    "counter": ((0.55, 0.57, 0.60), (0.85, 0.84, 0.80), (0.35, 0.40, 0.48)),
    "cupboard": ((0.62, 0.43, 0.25), (0.90, 0.88, 0.82), (0.42, 0.50, 0.40)),
    "shelf": ((0.76, 0.62, 0.42), (0.55, 0.40, 0.28), (0.85, 0.85, 0.85)),
    "shelf2": ((0.40, 0.55, 0.45), (0.70, 0.55, 0.40), (0.60, 0.60, 0.66)),
    "table": ((0.66, 0.48, 0.30), (0.50, 0.36, 0.24), (0.80, 0.78, 0.72)),
}


class GenerateError(InputError):
    """No kitchen that passes the checks was drawn from a seed."""


@dataclass(frozen=True, slots=True)
class Unit:
    """One unit to stand along a wall: its TOML lines (without position and yaw) and size."""

    name: str
    width: float
    depth: float
    lines: tuple[str, ...]


def _r(rng: np.random.Generator, lo: float, hi: float, step: float = 0.01) -> float:
    """Return a uniform draw in [lo, hi], rounded to step."""
    return round(round(float(rng.uniform(lo, hi)) / step) * step, 3)


def _colour(rng: np.random.Generator, name: str) -> str:
    options = _COLOURS[name]
    r, g, b = options[int(rng.integers(len(options)))]
    return f"colour = [{r}, {g}, {b}]"


def _units(rng: np.random.Generator) -> tuple[list[Unit], bool]:
    """Return the units of a kitchen (a second shelf where the seed wants it), and a drawer."""
    units = []

    def board(height: float) -> float:
        return round(height + float(rng.uniform(-0.02, 0.02)), 2)

    w, d, h = _r(rng, 0.6, 0.7), _r(rng, 0.6, 0.7), _r(rng, 1.7, 1.85)
    hinge = "left" if rng.random() < 0.5 else "right"
    units.append(
        Unit(
            "fridge",
            w,
            d,
            (
                'kind = "cabinet"',
                f"size = [{w}, {d}, {h}]",
                _colour(rng, "fridge"),
                "bottom = 0.3",
                f"boards = [{board(0.95)}, {board(1.3)}]",
                f'door = {{ name = "fridge-door", hinge = "{hinge}" }}',
            ),
        )
    )
    drawer = bool(rng.random() < 0.8)
    w, h = _r(rng, 1.0, 1.4), _r(rng, 0.88, 0.92)
    lines = ['kind = "counter"', f"size = [{w}, 0.6, {h}]", _colour(rng, "counter")]
    if drawer:
        dw = _r(rng, 0.5, 0.6)
        # the drawer's top 0.10 m below the worktop: its contents lie more than the
        # grounding's level gap (0.15 m) below what stands on the counter
        bottom = round(h - 0.22, 2)
        lines.append(
            f'drawer = {{ name = "drawer", width = {dw}, depth = 0.45, height = 0.12, '
            f"bottom = {bottom}, travel = 0.26 }}"
        )
        lines.append("stand_distance = 0.63")
    else:
        lines.append("stand_distance = 0.55")
    units.append(Unit("counter", w, 0.6, tuple(lines)))
    w, d, h = _r(rng, 0.6, 0.8), _r(rng, 0.45, 0.55), _r(rng, 1.4, 1.6)
    boards = f"[{board(0.95)}, {board(1.3)}]" if h >= 1.55 else f"[{board(0.95)}]"
    hinge = "left" if rng.random() < 0.5 else "right"
    units.append(
        Unit(
            "cupboard",
            w,
            d,
            (
                'kind = "cabinet"',
                f"size = [{w}, {d}, {h}]",
                _colour(rng, "cupboard"),
                "bottom = 0.3",
                f"boards = {boards}",
                f'door = {{ name = "cupboard-door", hinge = "{hinge}" }}',
            ),
        )
    )
    w, d, h = _r(rng, 0.8, 1.0), _r(rng, 0.33, 0.38), _r(rng, 1.3, 1.4)
    units.append(
        Unit(
            "shelf",
            w,
            d,
            (
                'kind = "shelf"',
                f"size = [{w}, {d}, {h}]",
                _colour(rng, "shelf"),
                "bottom = 0.3",
                f"boards = [{board(0.95)}]",
            ),
        )
    )
    if rng.random() < 0.5:
        w, d, h = _r(rng, 0.6, 0.8), _r(rng, 0.33, 0.38), _r(rng, 0.95, 1.05)
        units.append(
            Unit(
                "shelf2",
                w,
                d,
                (
                    'kind = "shelf"',
                    f"size = [{w}, {d}, {h}]",
                    _colour(rng, "shelf2"),
                    "bottom = 0.3",
                ),
            )
        )
    return units, drawer


def _walls(
    rng: np.random.Generator, units: Sequence[Unit], room: tuple[float, float, float, float]
) -> list[tuple[Unit, float, float, int]] | None:
    """Return each unit with its footprint centre (x, y) and yaw, or None when they do not fit."""
    x0, y0, x1, y1 = room
    order = [units[int(k)] for k in rng.permutation(len(units))]
    # wall: (yaw, free length); the back wall takes units first
    lengths = {0: (x1 - x0) - 2 * CORNER, 90: (y1 - y0) - 2 * CORNER, 270: (y1 - y0) - 2 * CORNER}
    on: dict[int, list[Unit]] = {0: [], 90: [], 270: []}
    for unit in order:
        walls = [0, 0, 90, 270]  # the back wall twice as likely
        for _ in range(8):
            wall = walls[int(rng.integers(len(walls)))]
            used = sum(u.width for u in on[wall]) + GAP[1] * len(on[wall])
            if used + unit.width <= lengths[wall]:
                on[wall].append(unit)
                break
        else:
            return None
    placed = []
    for wall, row in on.items():
        if not row:
            continue
        length = lengths[wall]
        gaps = [float(rng.uniform(*GAP)) for _ in range(len(row) - 1)]
        slack = length - sum(u.width for u in row) - sum(gaps)
        at = float(rng.uniform(0.0, max(slack, 0.0)))
        for k, unit in enumerate(row):
            centre = at + unit.width / 2
            if wall == 0:
                placed.append((unit, x0 + CORNER + centre, y1 - unit.depth / 2, 0))
            elif wall == 90:  # the left wall, front facing +x
                placed.append((unit, x0 + unit.depth / 2, y1 - CORNER - centre, 90))
            else:  # the right wall, front facing -x
                placed.append((unit, x1 - unit.depth / 2, y0 + CORNER + centre, 270))
            at += unit.width + (gaps[k] if k < len(gaps) else 0.0)
    return placed


def draw_scene(seed: int, attempt: int = 0) -> str:
    """Return one drawn kitchen's scene file (TOML), not yet checked in the simulator."""
    rng = np.random.default_rng([int(seed), 2411, int(attempt)])
    width, depth = _r(rng, 5.6, 7.0, 0.1), _r(rng, 4.2, 4.8, 0.1)
    room = (-round(width / 2, 2), -round(depth / 2, 2), round(width / 2, 2), round(depth / 2, 2))
    units, drawer = _units(rng)
    placed = None
    for _ in range(20):
        placed = _walls(rng, units, room)
        if placed is not None:
            break
    if placed is None:
        raise GenerateError(f"seed {seed}: the units do not fit along the walls")
    tw, td, th = _r(rng, 1.1, 1.4), _r(rng, 0.75, 0.9), _r(rng, 0.72, 0.76)
    table_x = _r(rng, -0.4, 0.4)
    table_y = round(room[1] + 1.45 + td / 2 + float(rng.uniform(0.0, 0.15)), 2)
    out = [
        f"# A generated groundsym kitchen: `groundsym sim generate --seed {seed}`"
        + (f" (draw {attempt + 1})" if attempt else ""),
        "# (sim/generate.py). The format is that of sim/scene.py.",
        "",
        "[kitchen]",
        f'name = "generated-{seed}"',
        f"room = [{room[0]}, {room[1]}, {room[2]}, {room[3]}]",
        'start = "table"',
    ]
    for unit, x, y, yaw in sorted(placed, key=lambda p: p[0].name):
        out += [
            "",
            "[[furniture]]",
            f'name = "{unit.name}"',
            f"position = [{round(x, 3)}, {round(y, 3)}]",
            f"yaw = {yaw}",
            *unit.lines,
        ]
    out += [
        "",
        "[[furniture]]",
        'name = "table"',
        'kind = "table"',
        f"position = [{table_x}, {table_y}]",
        f"size = [{tw}, {td}, {th}]",
        _colour(rng, "table"),
        "stand_distance = 0.4",
    ]
    for cls, place in OBJECTS:
        if place == "drawer" and not drawer:
            place = "counter"
        out += ["", "[[objects]]", f'class = "{cls}"', f'place = "{place}"']
    out += ["", _homes(drawer)]
    return "\n".join(out) + "\n"


def _homes(drawer: bool) -> str:
    """Return the [homes] table: the shipped kitchen's, the knife's at the counter if no drawer."""
    from sim.scene import default_homes

    lines = ["[homes]"]
    for cls, homes in default_homes().items():
        if cls == "knife" and not drawer:
            homes = {"counter": 1.0}
        if len(homes) == 1:
            lines.append(f'{cls} = "{next(iter(homes))}"')
        else:
            inner = ", ".join(f"{p} = {_number(w)}" for p, w in homes.items())
            lines.append(f"{cls} = {{ {inner} }}")
    return "\n".join(lines)


def _number(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else repr(float(value))


def check_scene_text(text: str, name: str = "<generated>") -> Scene:
    """Return the scene of text when the simulator lays it out reachably; raise otherwise.

    Besides the scene's own objects, a cup goes on the table and one on each shelf
    without objects, so every place is shown to have a spot its stand reaches.
    """
    from sim.kitchen import Kitchen

    scene = parse_scene(text, name)
    extra = []
    used = {o.place for o in scene.objects}
    for f in scene.furniture:
        if f.name not in used:
            extra += [
                "",
                "[[objects]]",
                'class = "cup"',
                f'name = "check-{f.name}"',
                f'place = "{f.name}"',
            ]
    probe = parse_scene(text + "\n".join(extra) + "\n", name) if extra else scene
    with Kitchen(probe, seed=0):
        pass
    return scene


def generate_scene(seed: int, attempts: int = 8) -> str:
    """Return the scene file (TOML) of the kitchen of a seed, checked in the simulator.

    Raises GenerateError when none of ``attempts`` draws passes the checks.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise GenerateError(f"the seed must be a whole number ≥ 0, got {seed!r}")
    reasons = []
    for attempt in range(attempts):
        try:
            text = draw_scene(seed, attempt)
            check_scene_text(text, f"generated kitchen {seed}")
        except Exception as exc:  # a draw the simulator cannot lay out: draw again
            reasons.append(f"draw {attempt + 1}: {exc}")
            continue
        return text
    raise GenerateError(
        f"seed {seed}: no kitchen passed the checks in {attempts} draws ({'; '.join(reasons)})"
    )


__all__ = ["GenerateError", "check_scene_text", "draw_scene", "generate_scene"]
