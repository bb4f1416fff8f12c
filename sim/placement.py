"""Placement checks: can an object rest at a point, free, reachable, and not behind a door?

:meth:`Placement.assess` snaps a candidate onto the support found below it and answers
whether it is supported (a level surface of furniture under the whole footprint, not the
floor; ``support`` names the piece), free (1 cm from other objects, clear of the
furniture, and — with guard — not keeping the hand from a neighbour it could pick), not
behind a closed door (``CLOSED``) and reachable (from the given stand, else from the
stand of its place and the nearest other one). :meth:`Placement.check` is the World's
check and remembers the spot it cleared.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from groundsym.world import FailureReason, PlacementCheck
from sim.articulation import Articulations
from sim.bodies import Bodies
from sim.bullet import p
from sim.clock import Clock
from sim.objects import ObjectClass, object_class
from sim.orientation import yaw_quaternion as yaw_quat
from sim.places import Places
from sim.reach import Reacher, grasp_point
from sim.robot import Reach


@dataclass(frozen=True, slots=True, eq=False)
class Assessment:
    """A placement check, and when it passes the reach, its stand and the object's pose."""

    check: PlacementCheck
    reach: Reach | None = None
    stand: str | None = None
    pose: tuple[tuple[float, ...], tuple[float, ...]] | None = None  # object centre, quat
    obstacle: int | None = None  # the body the arm met when no way reached the spot


class Placement:
    """Checks candidate spots for objects among the kitchen's bodies."""

    def __init__(
        self,
        bodies: Bodies,
        places: Places,
        articulations: Articulations,
        reacher: Reacher,
        clock: Clock,
    ) -> None:
        self._bodies = bodies
        self._places = places
        self._articulations = articulations
        self._reacher = reacher
        self._clock = clock
        # The last spot check() cleared (label, position, physics step): a put-down
        # there right after need not ask again whether it blocks a neighbour.
        self._cleared: tuple[str, tuple[float, ...], int] | None = None

    def check(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        """Return whether an object of class label can rest at position, reached from some stand."""
        cls = object_class(label)
        check = self.assess(cls.label, np.asarray(position, dtype=np.float64), None, None).check
        if check.ok and check.position is not None:
            self._cleared = (
                cls.label,
                tuple(np.round(check.position, 6).tolist()),
                self._clock.steps,
            )
        return check

    def cleared(self, label: str, position: NDArray[np.float64]) -> bool:
        """Return whether check() has just cleared this spot for label (no step since)."""
        return self._cleared == (
            label,
            tuple(np.round(position, 6).tolist()),
            self._clock.steps,
        )

    def assess(
        self,
        label: str,
        position: NDArray[np.float64],
        stand: str | None,
        ignore: int | None,
        closed_ok: bool = False,
        guard: bool = True,
        lift: bool = False,
        sidestep: bool = False,
    ) -> Assessment:
        """Return the placement check of label at position (from stand, or the serving stand).

        guard also refuses a spot where the object would keep the hand from a neighbour
        it can pick now (the layout checks that afterwards, for all objects at once);
        lift asks that the object can be picked up from there again, not only put down;
        sidestep lets the base step sideways along the stand's furniture to reach it
        (:meth:`sim.reach.Reacher.sidesteps`, the robot's own put-downs).
        """
        pieces = self._bodies.pieces
        cls = object_class(label)
        serving = stand or self._places.stand_for(position)
        yaw = pieces[serving].stand.yaw - math.pi / 2
        quat = yaw_quat(yaw)
        z, reason, message, under = self._support(cls, position, yaw)
        if z is None:
            return Assessment(
                PlacementCheck(
                    False, reason != FailureReason.OCCUPIED, False, None, reason, message
                )
            )
        centre = np.array([position[0], position[1], z + cls.half_height + 0.001])
        on = next((n for n, pc in pieces.items() if pc.body == under), "")
        place = self._places.at(centre)
        if stand is None and place is not None:
            serving = self._places.piece_of(place).furniture.name
        articulation = None if place is None else self._places.articulation_of(place)
        if (
            articulation is not None
            and not self._articulations.is_open(articulation)
            and not closed_ok
        ):
            return Assessment(
                PlacementCheck(
                    True,
                    True,
                    False,
                    centre,
                    FailureReason.CLOSED,
                    f"{place} is closed ({articulation})",
                    on,
                )
            )
        busy = self._free(cls, centre, quat)
        if busy:
            return Assessment(
                PlacementCheck(True, False, False, centre, FailureReason.OCCUPIED, busy, on)
            )
        candidates = [serving]
        if stand is None:
            others = sorted(
                (n for n in pieces if n != serving),
                key=lambda n: float(np.linalg.norm(pieces[n].stand.position[:2] - centre[:2])),
            )
            candidates += others[:1]
        first: Reach | None = None
        for name in candidates:
            reach, _ = self._reacher.plan(
                cls, centre, quat, name, ignore, lift=lift, sidestep=sidestep
            )
            if reach.ok:
                blocked = self._blocks(cls, centre, quat, ignore) if guard else ""
                if blocked:
                    return Assessment(
                        PlacementCheck(
                            True, False, True, centre, FailureReason.OCCUPIED, blocked, on
                        )
                    )
                aside = "" if reach.base is None else ", a step to the side"
                return Assessment(
                    PlacementCheck(
                        True, True, True, centre, None, f"reachable from {name}{aside}", on
                    ),
                    reach,
                    name,
                    (tuple(centre.tolist()), tuple(quat)),
                )
            first = first or reach
        assert first is not None
        return Assessment(
            PlacementCheck(True, True, False, centre, first.reason, first.message, on),
            obstacle=first.obstacle,
        )

    def _support(
        self, cls: ObjectClass, point: NDArray[np.float64], yaw: float
    ) -> tuple[float | None, FailureReason | None, str, int]:
        """Return the height of the level support under the footprint (or why there is
        none), and the body below its centre (-1 for none)."""
        bodies = self._bodies
        fx, fy = cls.footprint
        c, s = math.cos(yaw), math.sin(yaw)
        offsets = [(0.0, 0.0)] + [
            (0.4 * fx * a * c - 0.4 * fy * b * s, 0.4 * fx * a * s + 0.4 * fy * b * c)
            for a in (-1, 1)
            for b in (-1, 1)
        ]
        top = point[2] + cls.half_height + 0.02
        bottom = point[2] - cls.half_height - 0.3
        froms = [[point[0] + dx, point[1] + dy, top] for dx, dy in offsets]
        tos = [[point[0] + dx, point[1] + dy, bottom] for dx, dy in offsets]
        hits = p.rayTestBatch(froms, tos, physicsClientId=bodies.client)
        things = {t.body for t in bodies.things.values()}
        held = bodies.robot.held
        first = hits[0]
        below = int(first[0])
        if below < 0:
            return None, FailureReason.NOT_SUPPORTED, "nothing below to rest on", below
        if below in things and below != held:
            return None, FailureReason.OCCUPIED, f"{bodies.thing_of(below).name} is there", below
        if below == bodies.room:
            return None, FailureReason.NOT_SUPPORTED, "only the floor is below", below
        if below in (bodies.robot.arm, bodies.robot.base, held):
            return None, FailureReason.OCCUPIED, "the robot is there", below
        z = float(first[3][2])
        if first[4][2] < 0.9:
            return None, FailureReason.NOT_SUPPORTED, "the surface below is not level", below
        for hit in hits[1:]:
            if hit[0] in things and hit[0] != held:
                return (
                    None,
                    FailureReason.OCCUPIED,
                    f"{bodies.thing_of(hit[0]).name} is in the way",
                    below,
                )
            if hit[0] != first[0] or hit[1] != first[1] or abs(hit[3][2] - z) > 0.01:
                return (
                    None,
                    FailureReason.NOT_SUPPORTED,
                    "the footprint overhangs its support",
                    below,
                )
        return z, None, "", below

    def _free(self, cls: ObjectClass, centre: NDArray[np.float64], quat: Sequence[float]) -> str:
        """Return what an object at (centre, quat) would touch (objects 1 cm, furniture), or ""."""
        bodies = self._bodies
        c = bodies.client
        lift = centre + np.array([0.0, 0.0, 0.004])
        fx, fy = cls.footprint
        r = 0.5 * math.hypot(fx, fy) + 0.012
        lo = [lift[0] - r, lift[1] - r, lift[2] - cls.half_height]
        hi = [lift[0] + r, lift[1] + r, lift[2] + cls.half_height + 0.01]
        held = bodies.robot.held
        things = {t.body: t for t in bodies.things.values()}
        near = sorted(
            {h[0] for h in p.getOverlappingObjects(lo, hi, physicsClientId=c) or ()}
            - {bodies.robot.arm, bodies.robot.base, -1}
        )
        for body in near:
            if body == held:
                continue
            gap = 0.01 if body in things else 0.002
            points = p.getClosestPoints(
                bodyA=body,
                bodyB=-1,
                distance=gap,
                collisionShapeB=bodies.probe(cls),
                collisionShapePositionB=lift.tolist(),
                collisionShapeOrientationB=list(quat),
                physicsClientId=c,
            )
            if points:
                if body in things:
                    return f"too close to {things[body].name}"
                return "it would overlap the furniture"
        return ""

    def _blocks(
        self,
        cls: ObjectClass,
        centre: NDArray[np.float64],
        quat: Sequence[float],
        ignore: int | None,
    ) -> str:
        """Return which pickable neighbour an object at (centre, quat) would block, or ""."""
        bodies = self._bodies
        held = bodies.robot.held
        radius = 0.5 * math.hypot(*cls.footprint)
        near = []
        for thing in bodies.things.values():
            if thing.body in (ignore, held):
                continue
            there, orn = bodies.pose(thing)
            if abs(there[2] - centre[2]) > 0.2:
                continue
            # The hand reaches at most ~0.12 m around the point it holds.
            yaw = bodies.pieces[self._places.stand_for(there)].stand.yaw
            grip = grasp_point(thing.cls, there, orn, "top", yaw)
            if float(np.linalg.norm(grip[:2] - centre[:2])) - radius < 0.13:
                near.append((thing, there, orn))
        if not near:
            return ""
        ghost = p.createMultiBody(
            0, bodies.probe(cls), -1, centre.tolist(), list(quat), physicsClientId=bodies.client
        )
        try:
            for thing, there, orn in near:
                stand = self._places.stand_for(there)
                with_ghost, _ = self._reacher.plan(
                    thing.cls, there, orn, stand, thing.body, extra=(ghost,)
                )
                if with_ghost.ok:
                    continue
                without, _ = self._reacher.plan(thing.cls, there, orn, stand, thing.body)
                if without.ok:
                    return f"it would keep the hand from {thing.name}"
        finally:
            p.removeBody(ghost, physicsClientId=bodies.client)
        return ""
