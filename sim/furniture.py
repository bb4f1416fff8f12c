"""Furniture bodies: the boxes, moving link and places of each piece, written as URDF.

Furniture is written as URDF (boxes only) into a directory the caller owns and loaded
with a fixed base, so joint limits are PyBullet's own. Local frame of a piece: origin
at the centre of its footprint on the floor, x to its right, y towards its back, z up;
the front faces −y. :func:`layout` gives a piece's geometry, :func:`urdf` its URDF text
and :func:`room_parts` the floor and walls of the room.
"""

from __future__ import annotations

from dataclasses import dataclass

from sim.scene import Furniture, Scene

WALL = 0.03  #: thickness of cabinet and shelf walls (m)
TOP = 0.04  #: thickness of table and counter tops (m)
DOOR = 0.03  #: thickness of a door (m)
ABOVE = 0.35  #: how far above a surface its place's volume reaches (m)
HANDLE = (0.55, 0.55, 0.58, 1.0)
WORKTOP = (0.22, 0.22, 0.24, 1.0)


@dataclass(frozen=True, slots=True)
class Part:
    """A box of a body: centre and extents (m, in its link's frame), RGBA colour, collides."""

    centre: tuple[float, float, float]
    size: tuple[float, float, float]
    colour: tuple[float, float, float, float]
    collides: bool = True


def box(
    lo: tuple[float, float, float],
    hi: tuple[float, float, float],
    colour: tuple[float, float, float, float],
    collides: bool = True,
) -> Part:
    """Return the part spanning the corners lo and hi."""
    centre = tuple((a + b) / 2 for a, b in zip(lo, hi, strict=True))
    size = tuple(b - a for a, b in zip(lo, hi, strict=True))
    return Part(centre, size, colour, collides)  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True)
class Joint:
    """A moving link: joint kind, origin in the base frame, axis, limits, its parts."""

    name: str
    kind: str  # "revolute" or "prismatic"
    origin: tuple[float, float, float]
    axis: tuple[float, float, float]
    upper: float
    parts: tuple[Part, ...]
    mass: float


@dataclass(frozen=True, slots=True)
class PlaceBox:
    """A place's true volume in a link's frame: name, link (−1 = base), corners, articulation."""

    name: str
    link: int
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    articulation: str | None = None


@dataclass(frozen=True, slots=True)
class Layout:
    """The geometry of one piece of furniture in its local frame (see the module docstring)."""

    parts: tuple[Part, ...]
    joint: Joint | None
    places: tuple[PlaceBox, ...]
    handle: tuple[float, float, float] | None  # in the joint link's frame
    front: float  # local y of the front face (m), including a closed door
    look: tuple[float, float, float]  # where the camera looks from the stand


def _rgba(colour: tuple[float, float, float]) -> tuple[float, float, float, float]:
    return (colour[0], colour[1], colour[2], 1.0)


def layout(f: Furniture) -> Layout:
    """Return the boxes, moving link, places and front of a piece of furniture."""
    w, d, h = f.size
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    c = _rgba(f.colour)
    parts: list[Part] = []
    joint: Joint | None = None
    handle: tuple[float, float, float] | None = None
    places: list[PlaceBox] = []
    front = y0
    if f.kind == "table":
        parts.append(box((x0, y0, h - TOP), (x1, y1, h), c))
        for sx in (x0 + 0.04, x1 - 0.09):
            for sy in (y0 + 0.04, y1 - 0.09):
                parts.append(box((sx, sy, 0.0), (sx + 0.05, sy + 0.05, h - TOP), c))
        places.append(PlaceBox(f.name, -1, (x0, y0, h), (x1, y1, h + ABOVE)))
        look = (0.0, y0 + 0.25, h)
    elif f.kind == "counter":
        top = box((x0, y0 - 0.02, h - TOP), (x1, y1, h), WORKTOP)
        places.append(PlaceBox(f.name, -1, (x0, y0 - 0.02, h), (x1, y1, h + ABOVE)))
        if f.drawer is None:
            parts += [box((x0, y0, 0.0), (x1, y1, h - TOP), c), top]
        else:
            dr = f.drawer
            gap = 0.005
            cx0, cx1 = -dr.width / 2 - gap, dr.width / 2 + gap
            cz0, cz1 = dr.bottom - gap, h - TOP
            cy1 = y0 + dr.depth + 0.01
            parts += [
                box((x0, y0, 0.0), (x1, y1, cz0), c),
                box((x0, y0, cz0), (cx0, y1, cz1), c),
                box((cx1, y0, cz0), (x1, y1, cz1), c),
                box((cx0, cy1, cz0), (cx1, y1, cz1), c),
                top,
            ]
            t = 0.01
            dw, dd, dh = dr.width, dr.depth, dr.height
            drawer_parts = (
                box((-dw / 2, 0.0, 0.0), (dw / 2, dd, t), c),
                box((-dw / 2, 0.0, 0.0), (-dw / 2 + t, dd, dh), c),
                box((dw / 2 - t, 0.0, 0.0), (dw / 2, dd, dh), c),
                box((-dw / 2, dd - t, 0.0), (dw / 2, dd, dh), c),
                # the front covers the opening up to the worktop: a closed drawer hides
                # what is in it
                box(
                    (-dw / 2 - 0.02, -0.02, -0.01), (dw / 2 + 0.02, 0.0, cz1 - dr.bottom - 0.003), c
                ),
                box((-0.1, -0.05, dh / 2 - 0.01), (0.1, -0.02, dh / 2 + 0.01), HANDLE),
            )
            joint = Joint(
                dr.name,
                "prismatic",
                (0.0, y0, dr.bottom),
                (0.0, -1.0, 0.0),
                dr.travel,
                drawer_parts,
                2.0,
            )
            handle = (0.0, -0.035, dh / 2)
            places.append(
                PlaceBox(
                    dr.name, 0, (-dw / 2 + t, t, t), (dw / 2 - t, dd - t, cz1 - dr.bottom), dr.name
                )
            )
            front = y0 - 0.02
        look = (0.0, y0 + 0.2, h)
    else:  # cabinet or shelf
        parts += [
            box((x0, y1 - WALL, 0.0), (x1, y1, h), c),
            box((x0, y0, 0.0), (x0 + WALL, y1 - WALL, h), c),
            box((x1 - WALL, y0, 0.0), (x1, y1 - WALL, h), c),
            box((x0 + WALL, y0, h - WALL), (x1 - WALL, y1 - WALL, h), c),
            box((x0 + WALL, y0, 0.0), (x1 - WALL, y1 - WALL, f.bottom), c),
        ]
        for b in f.boards:
            parts.append(box((x0 + WALL, y0 + 0.01, b - 0.02), (x1 - WALL, y1 - WALL, b), c))
        ix0, ix1 = x0 + WALL, x1 - WALL
        volume_top = h - WALL if f.kind == "cabinet" else h + ABOVE
        if f.door is not None:
            door = f.door
            left = door.hinge == "left"
            hinge_x = x0 if left else x1
            lo_x, hi_x = (0.0, w) if left else (-w, 0.0)
            handle_x = w - 0.06 if left else -w + 0.06
            handle_z = min(1.05, 0.6 * h)
            door_parts = (
                box((lo_x, -DOOR, 0.01), (hi_x, 0.0, h - 0.01), c),
                box(
                    (handle_x - 0.015, -DOOR - 0.035, handle_z - 0.12),
                    (handle_x + 0.015, -DOOR, handle_z + 0.12),
                    HANDLE,
                ),
            )
            joint = Joint(
                door.name,
                "revolute",
                (hinge_x, y0, 0.0),
                (0.0, 0.0, -1.0) if left else (0.0, 0.0, 1.0),
                door.angle,
                door_parts,
                6.0,
            )
            handle = (handle_x, -DOOR - 0.02, handle_z)
            front = y0 - DOOR
        places.append(
            PlaceBox(
                f.name,
                -1,
                (ix0, y0, f.bottom),
                (ix1, y1 - WALL, volume_top),
                None if f.door is None else f.door.name,
            )
        )
        top_board = f.boards[-1] if f.boards else f.bottom
        look = (0.0, y0 + 0.1, (f.bottom + min(top_board + 0.3, h)) / 2)
    return Layout(tuple(parts), joint, tuple(places), handle, front, look)


def _fmt(values: tuple[float, ...]) -> str:
    return " ".join(f"{v:.5f}" for v in values)


def _link_xml(name: str, parts: tuple[Part, ...], mass: float) -> str:
    lines = [f'  <link name="{name}">']
    if mass > 0 and parts:
        lo = [min(p.centre[i] - p.size[i] / 2 for p in parts) for i in range(3)]
        hi = [max(p.centre[i] + p.size[i] / 2 for p in parts) for i in range(3)]
        centre = tuple((a + b) / 2 for a, b in zip(lo, hi, strict=True))
        ex = [b - a for a, b in zip(lo, hi, strict=True)]
        ixx = mass * (ex[1] ** 2 + ex[2] ** 2) / 12
        iyy = mass * (ex[0] ** 2 + ex[2] ** 2) / 12
        izz = mass * (ex[0] ** 2 + ex[1] ** 2) / 12
        lines.append(
            f'    <inertial><origin xyz="{_fmt(centre)}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx:.6f}" iyy="{iyy:.6f}" izz="{izz:.6f}" ixy="0" ixz="0" iyz="0"/>'
            "</inertial>"
        )
    else:
        lines.append(
            '    <inertial><mass value="0"/>'
            '<inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>'
        )
    for i, part in enumerate(parts):
        geometry = (
            f'<origin xyz="{_fmt(part.centre)}"/>'
            f'<geometry><box size="{_fmt(part.size)}"/></geometry>'
        )
        lines.append(
            f'    <visual>{geometry}<material name="{name}{i}">'
            f'<color rgba="{_fmt(part.colour)}"/></material></visual>'
        )
        if part.collides:
            lines.append(f"    <collision>{geometry}</collision>")
    lines.append("  </link>")
    return "\n".join(lines)


def urdf(name: str, parts: tuple[Part, ...], joint: Joint | None = None) -> str:
    """Return the URDF text of a fixed body of boxes with at most one moving link."""
    body = [f'<?xml version="1.0"?>\n<robot name="{name}">', _link_xml("base", parts, 0.0)]
    if joint is not None:
        body.append(_link_xml(joint.name, joint.parts, joint.mass))
        body.append(
            f'  <joint name="{joint.name}" type="{joint.kind}"><parent link="base"/>'
            f'<child link="{joint.name}"/><origin xyz="{_fmt(joint.origin)}"/>'
            f'<axis xyz="{_fmt(joint.axis)}"/>'
            f'<limit lower="0" upper="{joint.upper:.5f}" effort="200" velocity="2"/>'
            '<dynamics damping="2.0" friction="0.5"/></joint>'
        )
    body.append("</robot>\n")
    return "\n".join(body)


def room_parts(scene: Scene) -> tuple[Part, ...]:
    """Return the floor and the walls (back and sides) of the scene's room."""
    x0, y0, x1, y1 = scene.room
    t, h = 0.1, 2.4
    floor = (0.60, 0.55, 0.50, 1.0)
    wall = (0.94, 0.92, 0.86, 1.0)
    return (
        box((x0 - t, y0 - t, -0.05), (x1 + t, y1 + t, 0.0), floor),
        box((x0 - t, y1, 0.0), (x1 + t, y1 + t, h), wall),
        box((x0 - t, y0, 0.0), (x0, y1, h), wall),
        box((x1, y0, 0.0), (x1 + t, y1, h), wall),
    )
