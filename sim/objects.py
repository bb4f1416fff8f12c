"""The kitchen's objects: every class of the paper's Table I plus plate and bowl.

Each class has a simple collision shape at a plausible real size (metres), a mass (kg),
a friction coefficient, an RGBA colour and a grasp: the point the Panda's hand holds
(in the object's frame, whose −y axis faces the robot) and the width its fingers close
to. The Panda hand opens to 8 cm, so every grasp width is below 0.08 m: wide things are
held by an edge (plate and bowl by the rim, the pot by its handle).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from groundsym.errors import UnknownNameError

#: The widest gap the Panda's fingers can close around (m).
HAND_OPENING = 0.08


@dataclass(frozen=True, slots=True)
class ObjectClass:
    """A class of object: label, shape ("box" or "cylinder"), size, mass, friction, colour, grasp.

    ``size`` is (x, y, z) extents for a box and (diameter, diameter, height) for a
    cylinder; ``grasp_offset`` is the held point relative to the centre (object frame);
    ``grasp_width`` the gap the fingers close to; ``handle`` an optional extra box
    (centre, extents) fixed to the body, such as a pot's handle.
    """

    label: str
    shape: str
    size: tuple[float, float, float]
    mass: float
    friction: float
    colour: tuple[float, float, float, float]
    grasp_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    grasp_width: float = 0.0
    handle: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    pinch: str = "x"

    def __post_init__(self) -> None:
        if self.pinch not in ("x", "y"):
            raise ValueError(
                f"pinch must be 'x' or 'y' (the axis the fingers close along), got {self.pinch!r}"
            )
        if self.shape not in ("box", "cylinder"):
            raise ValueError(f"shape must be 'box' or 'cylinder', got {self.shape!r}")
        if len(self.size) != 3 or min(self.size) <= 0:
            raise ValueError(f"size must be three positive extents (m), got {self.size}")
        if self.mass <= 0:
            raise ValueError(f"mass must be positive (kg), got {self.mass}")
        if not 0 < self.friction <= 2:
            raise ValueError(f"friction must be in (0, 2], got {self.friction}")
        if not 0 < self.grasp_width < HAND_OPENING:
            raise ValueError(
                f"grasp width of {self.label!r} must be in (0, {HAND_OPENING}) m, "
                f"got {self.grasp_width}"
            )

    @property
    def half_height(self) -> float:
        """Return half the height (m): the centre's height above its support."""
        return self.size[2] / 2

    @property
    def footprint(self) -> tuple[float, float]:
        """Return the (x, y) extents (m) of the body and any handle, seen from above."""
        x, y = self.size[0] / 2, self.size[1] / 2
        if self.handle is not None:
            (cx, cy, _), (ex, ey, _) = self.handle
            x = max(x, abs(cx) + ex / 2)
            y = max(y, abs(cy) + ey / 2)
        return (2 * x, 2 * y)

    @property
    def flat(self) -> bool:
        """Return True for objects too low to hold from the side with upright fingers."""
        return self.size[2] < 0.045

    @property
    def side_graspable(self) -> bool:
        """Return True when a hand coming horizontally from the robot can hold it."""
        return not self.flat and self.pinch == "x"


#: Every object class of the kitchen, by label.
OBJECT_CLASSES: Mapping[str, ObjectClass] = MappingProxyType(
    {
        c.label: c
        for c in (
            # a brown glass bottle, 0.33 l
            ObjectClass(
                "beer",
                "cylinder",
                (0.066, 0.066, 0.23),
                0.55,
                0.7,
                (0.45, 0.25, 0.08, 1.0),
                grasp_width=0.066,
            ),
            # a small loaf
            ObjectClass(
                "bread",
                "box",
                (0.22, 0.075, 0.08),
                0.4,
                0.9,
                (0.80, 0.58, 0.30, 1.0),
                grasp_width=0.075,
            ),
            # a cereal box, narrow side towards the robot
            ObjectClass(
                "cereal",
                "box",
                (0.065, 0.19, 0.27),
                0.45,
                0.6,
                (0.95, 0.75, 0.10, 1.0),
                grasp_width=0.065,
            ),
            # a 250 g coffee pack
            ObjectClass(
                "coffee",
                "box",
                (0.07, 0.07, 0.16),
                0.3,
                0.7,
                (0.30, 0.18, 0.10, 1.0),
                grasp_width=0.07,
            ),
            # a mug
            ObjectClass(
                "cup",
                "cylinder",
                (0.074, 0.074, 0.095),
                0.3,
                0.8,
                (0.20, 0.45, 0.85, 1.0),
                grasp_width=0.074,
            ),
            # a packet of pizza dough
            ObjectClass(
                "dough",
                "box",
                (0.07, 0.16, 0.05),
                0.4,
                0.9,
                (0.95, 0.92, 0.80, 1.0),
                grasp_width=0.07,
            ),
            # a 1 l carton
            ObjectClass(
                "juice",
                "box",
                (0.07, 0.07, 0.22),
                1.05,
                0.6,
                (1.00, 0.55, 0.05, 1.0),
                grasp_width=0.07,
            ),
            # a table knife (17 cm) lying flat, pointing away from the robot
            ObjectClass(
                "knife",
                "box",
                (0.022, 0.17, 0.02),
                0.08,
                0.8,
                (0.75, 0.75, 0.78, 1.0),
                grasp_width=0.022,
            ),
            # a tray of meat
            ObjectClass(
                "meat",
                "box",
                (0.07, 0.15, 0.05),
                0.4,
                0.9,
                (0.80, 0.20, 0.25, 1.0),
                grasp_width=0.07,
            ),
            # a 1 l carton
            ObjectClass(
                "milk",
                "box",
                (0.07, 0.07, 0.2),
                1.05,
                0.6,
                (0.96, 0.96, 0.96, 1.0),
                grasp_width=0.07,
            ),
            # a cooking pot, held by its handle (towards the robot, −y)
            ObjectClass(
                "pot",
                "cylinder",
                (0.18, 0.18, 0.12),
                1.0,
                0.7,
                (0.35, 0.35, 0.38, 1.0),
                grasp_offset=(0.0, -0.125, 0.02),
                grasp_width=0.025,
                handle=((0.0, -0.115, 0.02), (0.03, 0.07, 0.025)),
            ),
            # a 0.75 l bottle
            ObjectClass(
                "wine",
                "cylinder",
                (0.072, 0.072, 0.29),
                1.25,
                0.7,
                (0.35, 0.05, 0.12, 1.0),
                grasp_width=0.072,
            ),
            # a dinner plate, held by its rim
            ObjectClass(
                "plate",
                "cylinder",
                (0.24, 0.24, 0.022),
                0.5,
                0.8,
                (0.92, 0.92, 0.88, 1.0),
                grasp_offset=(0.0, -0.105, 0.0),
                grasp_width=0.022,
                pinch="y",
            ),
            # a cereal bowl, held by its rim
            ObjectClass(
                "bowl",
                "cylinder",
                (0.14, 0.14, 0.065),
                0.35,
                0.8,
                (0.85, 0.35, 0.20, 1.0),
                grasp_offset=(0.0, -0.062, 0.025),
                grasp_width=0.03,
                pinch="y",
            ),
        )
    }
)


def object_class(label: str) -> ObjectClass:
    """Return the object class of label; UnknownNameError (with the known ones) otherwise."""
    try:
        return OBJECT_CLASSES[label]
    except KeyError:
        raise UnknownNameError("object class", label, OBJECT_CLASSES) from None
