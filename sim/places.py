"""The kitchen's places: the world box of each shelf, board, drawer and surface, and who serves it.

A place's box is computed from the furniture's pose and joint state and kept until a door
or drawer moves (:meth:`Places.invalidate`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from groundsym.region import Box
from sim.bodies import Bodies, Piece
from sim.bullet import p


class Places:
    """The place boxes of a kitchen's furniture, and the place and stand of a point."""

    def __init__(self, bodies: Bodies) -> None:
        self._bodies = bodies
        self._boxes: dict[str, Box] | None = None

    def invalidate(self) -> None:
        """Forget the boxes (a drawer's volume moves with it)."""
        self._boxes = None

    def boxes(self) -> dict[str, Box]:
        """Return the world box of every place, by place name."""
        if self._boxes is None:
            self._boxes = self._compute()
        return self._boxes

    def _compute(self) -> dict[str, Box]:
        client = self._bodies.client
        boxes: dict[str, Box] = {}
        for piece in self._bodies.pieces.values():
            for place in piece.layout.places:
                if place.link < 0:
                    corners = [
                        piece.to_world((x, y, z))
                        for x in (place.lo[0], place.hi[0])
                        for y in (place.lo[1], place.hi[1])
                        for z in (place.lo[2], place.hi[2])
                    ]
                else:
                    state = p.getLinkState(
                        piece.body,
                        place.link,
                        computeForwardKinematics=True,
                        physicsClientId=client,
                    )
                    pos, orn = state[4], state[5]
                    joint = piece.layout.joint
                    assert joint is not None
                    # A drawer's place is all the room its inside sweeps, open or shut, so
                    # what was put into it open is still in it once it is closed.
                    q = float(p.getJointState(piece.body, 0, physicsClientId=client)[0])
                    travel: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)]
                    if joint.kind == "prismatic":
                        ax, ay, az = joint.axis
                        travel = [(ax * s, ay * s, az * s) for s in (-q, joint.upper - q)]
                    corners = [
                        np.asarray(p.multiplyTransforms(pos, orn, (x, y, z), (0, 0, 0, 1))[0])
                        + piece.to_world(shift)
                        - piece.to_world((0.0, 0.0, 0.0))
                        for x in (place.lo[0], place.hi[0])
                        for y in (place.lo[1], place.hi[1])
                        for z in (place.lo[2], place.hi[2])
                        for shift in travel
                    ]
                stack = np.array(corners)
                boxes[place.name] = Box(stack.min(axis=0), stack.max(axis=0))
        return boxes

    def at(self, point: NDArray[np.float64]) -> str | None:
        """Return the smallest place whose box holds point (5 mm slack), or None."""
        inside = [
            (float(np.prod(b.hi - b.lo)), name)
            for name, b in self.boxes().items()
            if b.contains(point, 0.005)
        ]
        return min(inside)[1] if inside else None

    def piece_of(self, place: str) -> Piece:
        """Return the piece of furniture a place belongs to (KeyError for an unknown place)."""
        for piece in self._bodies.pieces.values():
            if any(pl.name == place for pl in piece.layout.places):
                return piece
        raise KeyError(place)

    def articulation_of(self, place: str) -> str | None:
        """Return the door or drawer that closes a place, or None."""
        for piece in self._bodies.pieces.values():
            for pl in piece.layout.places:
                if pl.name == place:
                    return pl.articulation
        return None

    def stand_for(self, position: ArrayLike) -> str:
        """Return the stand that serves position (3,): its place's furniture, else the nearest."""
        point = np.asarray(position, dtype=np.float64)
        place = self.at(point)
        if place is not None:
            return self.piece_of(place).furniture.name
        pieces = self._bodies.pieces
        return min(
            pieces,
            key=lambda n: float(np.linalg.norm(pieces[n].stand.position[:2] - point[:2])),
        )
