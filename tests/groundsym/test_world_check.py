"""check_world: a tiny world that keeps the World contract passes; each broken one fails."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from groundsym.errors import WorldError
from groundsym.observation import Observation
from groundsym.world import (
    GRASP_TOLERANCE,
    Articulation,
    ArticulationSeen,
    FailureReason,
    Outcome,
    Perception,
    PlacementCheck,
    StandPose,
)
from groundsym.world_check import WorldCheckReport, WorldContractError, check_world

TABLE_Z = 0.8
SHELF_Z = 1.2
SIZES = {"cup": (0.08, 0.08, 0.1), "plate": (0.2, 0.2, 0.02), "jam": (0.06, 0.06, 0.08)}


class TinyWorld:
    """Two stands: the table's (a cup and a plate on it) and the cupboard's (jam, door closed).

    Every answer is one a robot could get: perception sees what is on the furniture in
    front of the stand (nothing behind the closed cupboard door), a pick grasps within
    GRASP_TOLERANCE of the position asked for, and messages name only what was seen.
    """

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)
        self.positions = {
            "cup-1": np.array([1.0, 0.5, TABLE_Z]),
            "plate-1": np.array([1.2, 0.5, TABLE_Z]),
            "jam-1": np.array([3.0, 0.5, SHELF_Z]),
        }
        self.furniture = {"cup-1": "table", "plate-1": "table", "jam-1": "cupboard"}
        self.door_open = False
        self.stand: str | None = None
        self.hand: str | None = None
        self.clock = 0.0

    # -- helpers ---------------------------------------------------------------------------

    @staticmethod
    def label(name: str) -> str:
        return name.rsplit("-", 1)[0]

    @staticmethod
    def piece(stand: str | None) -> str | None:
        return None if stand is None else stand.removesuffix("-stand")

    def noisy(self, position: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(position + self.rng.normal(0.0, 0.004, 3))

    def visible(self) -> list[str]:
        here = self.piece(self.stand)
        if here == "cupboard" and not self.door_open:
            return []
        return [n for n, f in self.furniture.items() if f == here and n != self.hand]

    def support(self, position: NDArray[np.float64]) -> tuple[str, float] | None:
        x, y, z = position
        if 0.7 <= x <= 1.5 and 0.2 <= y <= 0.8 and abs(z - TABLE_Z) < 0.1:
            return "table", TABLE_Z
        if 2.7 <= x <= 3.3 and 0.2 <= y <= 0.8 and abs(z - SHELF_Z) < 0.1:
            return "cupboard", SHELF_Z
        return None

    # -- the World protocol ----------------------------------------------------------------

    def stands(self) -> tuple[StandPose, ...]:
        return (
            StandPose("table-stand", np.array([1.1, -0.4, 0.0]), math.pi / 2),
            StandPose("cupboard-stand", np.array([3.0, -0.4, 0.0]), math.pi / 2),
        )

    def articulations(self) -> tuple[Articulation, ...]:
        return (
            Articulation("cupboard-door", "door", np.array([3.25, 0.2, 1.3]), "cupboard-stand"),
        )

    def current_stand(self) -> str | None:
        return self.stand

    def holding(self) -> str | None:
        return self.hand

    def time(self) -> float:
        return self.clock

    def move_to(self, stand: str) -> Outcome:
        if stand not in {s.name for s in self.stands()}:
            return Outcome.fail(FailureReason.NOT_FOUND, f"no stand {stand!r}")
        self.stand = stand
        self.clock += 1.0
        return Outcome.ok(duration=1.0)

    def perceive(self, target: NDArray[np.float64] | None = None) -> Perception:
        del target
        self.clock += 0.5
        seen = tuple(
            Observation.isotropic(
                self.label(n), self.noisy(self.positions[n]), 0.01, time=self.clock, object=n
            )
            for n in self.visible()
        )
        doors = (
            (ArticulationSeen("cupboard-door", self.door_open),)
            if self.stand == "cupboard-stand"
            else ()
        )
        return Perception(seen, (), doors)

    def pick(self, label: str, position: NDArray[np.float64]) -> Outcome:
        self.clock += 2.0
        if self.hand is not None:
            return Outcome.fail(FailureReason.HAND_FULL, f"the hand holds {self.hand}")
        near = [
            n
            for n in self.visible()
            if np.linalg.norm(self.positions[n] - position) <= GRASP_TOLERANCE
        ]
        if not near:
            return self.nothing_at(position)
        if self.label(near[0]) != label:
            return Outcome.fail(FailureReason.GRASP_FAILED, f"what is there is not a {label}")
        self.hand = near[0]
        pickup = Observation.isotropic(
            label, self.noisy(self.positions[near[0]]), 0.01, "pickup", object=near[0]
        )
        return Outcome.ok(observations=(pickup,), duration=2.0)

    def nothing_at(self, position: NDArray[np.float64]) -> Outcome:
        return Outcome.fail(FailureReason.NOT_FOUND, f"nothing within 6 cm of {list(position)}")

    def place(self, position: NDArray[np.float64]) -> Outcome:
        self.clock += 2.0
        if self.hand is None:
            return Outcome.fail(FailureReason.HAND_EMPTY, "the hand holds nothing")
        found = self.support(np.asarray(position))
        if found is None or found[0] != self.piece(self.stand):
            return Outcome.fail(FailureReason.NOT_SUPPORTED, "nothing to rest on there")
        name, self.hand = self.hand, None
        rest = np.array([position[0], position[1], found[1]])
        self.positions[name] = rest
        self.furniture[name] = found[0]
        putdown = Observation.isotropic(
            self.label(name), self.noisy(rest), 0.01, "putdown", object=name
        )
        return Outcome.ok(observations=(putdown,), position=rest, duration=2.0)

    def articulate(self, articulation: str, value: bool) -> Outcome:
        self.clock += 3.0
        if articulation != "cupboard-door":
            return Outcome.fail(FailureReason.NOT_FOUND, f"no articulation {articulation!r}")
        if self.stand != "cupboard-stand":
            return Outcome.fail(FailureReason.NOT_AT_STAND, "stand at cupboard-stand first")
        self.door_open = value
        return Outcome.ok(duration=3.0)

    def open(self, articulation: str) -> Outcome:
        return self.articulate(articulation, True)

    def close(self, articulation: str) -> Outcome:
        return self.articulate(articulation, False)

    def check_on_map(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
        del label
        found = self.support(np.asarray(position))
        if found is None:
            return PlacementCheck(
                False, True, False, None, FailureReason.NOT_SUPPORTED, "nothing below"
            )
        return PlacementCheck(True, True, True, np.array([position[0], position[1], found[1]]))

    def model_size(self, label: str) -> NDArray[np.float64]:
        return np.array(SIZES[label])


NAMES = ("cup-1", "plate-1", "jam-1")


def problems_of(world: object, **kwargs: object) -> tuple[str, ...]:
    with pytest.raises(WorldContractError) as caught:
        check_world(world, names=NAMES, **kwargs)  # type: ignore[arg-type]
    return caught.value.problems


def test_a_tiny_world_that_keeps_the_contract_passes_and_is_left_usable() -> None:
    world, twin = TinyWorld(seed=1), TinyWorld(seed=1)
    report = check_world(world, twin=twin, names=NAMES, seed_note="TinyWorld(seed=1)")
    assert isinstance(report, WorldCheckReport)
    assert report.stands == ("table-stand", "cupboard-stand")
    assert report.perceived == ("cup-1", "plate-1")  # jam-1 is behind the closed door
    assert report.labels == ("cup", "plate")
    assert (report.picked, report.put_back, report.twin) == ("cup-1", True, True)
    assert report.skipped == ()
    assert report.calls > 20
    assert world.holding() is None
    assert world.furniture["cup-1"] == "table"
    assert np.linalg.norm(world.positions["cup-1"] - [1.0, 0.5, TABLE_Z]) < 0.02


def test_the_error_is_a_world_error_listing_each_problem_on_a_line() -> None:
    class Broken(TinyWorld):
        def stands(self) -> tuple[StandPose, ...]:
            return list(super().stands())  # type: ignore[return-value]

        def model_size(self, label: str) -> NDArray[np.float64]:
            return np.array([0.1, 0.0, 0.1])

    with pytest.raises(WorldContractError) as caught:
        check_world(Broken(), seed_note="Broken(seed=0)")
    error = caught.value
    assert isinstance(error, WorldError)
    assert error.exit_code == 7
    assert str(error) == (
        "the world (Broken(seed=0)) breaks the World contract (3 problems):\n"
        "  - stands() must return a non-empty tuple of StandPose, got a list of StandPose\n"
        "  - model_size('cup') must return a finite positive (3,) array (m), "
        "got (0.100, 0.000, 0.100)\n"
        "  - model_size('plate') must return a finite positive (3,) array (m), "
        "got (0.100, 0.000, 0.100)"
    )


def test_a_failure_message_naming_an_unperceived_object_is_a_problem() -> None:
    class Leaky(TinyWorld):
        def nothing_at(self, position: NDArray[np.float64]) -> Outcome:
            nearest = min(
                self.positions, key=lambda n: np.linalg.norm(self.positions[n] - position)
            )
            return Outcome.fail(FailureReason.NOT_FOUND, f"nothing there; the nearest is {nearest}")

    assert problems_of(Leaky()) == (
        "pick('cup', (51.100, -0.400, -1.000)): the message names 'jam-1', which the robot "
        "has not perceived: 'nothing there; the nearest is jam-1'",
    )


def test_an_obstacle_the_robot_has_not_perceived_is_a_problem() -> None:
    class Blocked(TinyWorld):
        def place(self, position: NDArray[np.float64]) -> Outcome:
            if self.hand is not None:
                self.clock += 1.0
                return Outcome.fail(FailureReason.COLLISION, "the arm is blocked", obstacle="jam-1")
            return super().place(position)

    problems = problems_of(Blocked())
    assert len(problems) == 2  # the put-back and its retry 1 cm higher
    assert problems[0].startswith("place((1.0")
    assert problems[0].endswith(": the obstacle 'jam-1' is an object the robot has not perceived")


def test_a_wrong_type_is_a_problem() -> None:
    class Listed(TinyWorld):
        def perceive(self, target: NDArray[np.float64] | None = None) -> Perception:
            seen = super().perceive(target)
            return Perception(list(seen.observations), seen.views, seen.articulations)  # type: ignore[arg-type]

    assert problems_of(Listed()) == (
        "perceive() at 'table-stand': Perception.observations must be a tuple of Observation, "
        "got a list of Observation",
        "perceive() at 'cupboard-stand': Perception.observations must be a tuple of "
        "Observation, got a list (empty)",
    )


def test_a_failure_without_a_reason_is_a_problem() -> None:
    class Reasonless(TinyWorld):
        def place(self, position: NDArray[np.float64]) -> Outcome:
            outcome = super().place(position)
            if not outcome.success:
                object.__setattr__(outcome, "reason", None)  # what a careless world returns
            return outcome

    problems = problems_of(Reasonless())
    assert problems == (
        "place((1.100, 0.100, 0.800)) failed without a FailureReason (reason None): "
        "'the hand holds nothing'",
        "place((1.100, 0.100, 0.800)) (with an empty hand) must fail with hand-empty, "
        "got None: 'the hand holds nothing'",
    )


def test_a_clock_that_goes_back_is_a_problem() -> None:
    class Rewinding(TinyWorld):
        def move_to(self, stand: str) -> Outcome:
            outcome = super().move_to(stand)
            if stand == "cupboard-stand":
                self.clock = 0.0
            return outcome

    assert problems_of(Rewinding()) == (
        "time() went back from 9.500 s to 0.000 s after move_to('cupboard-stand')",
    )


def test_a_negative_duration_is_a_problem() -> None:
    class Hasty(TinyWorld):
        def move_to(self, stand: str) -> Outcome:
            outcome = super().move_to(stand)
            return Outcome.ok(duration=-1.0) if outcome.success else outcome

    problems = problems_of(Hasty())
    assert problems[0] == (
        "move_to('table-stand'): Outcome.duration must be a finite number of seconds >= 0, got -1.0"
    )


def test_wrong_failure_reasons_are_problems() -> None:
    class Vague(TinyWorld):
        def move_to(self, stand: str) -> Outcome:
            if stand not in {s.name for s in self.stands()}:
                return Outcome.fail(FailureReason.UNKNOWN, "no such stand")
            return super().move_to(stand)

        def articulate(self, articulation: str, value: bool) -> Outcome:
            if articulation == "cupboard-door" and self.stand != "cupboard-stand":
                self.door_open = value  # a door opened from across the room
                return Outcome.ok(duration=3.0)
            return super().articulate(articulation, value)

    assert problems_of(Vague()) == (
        "move_to('no-such-stand') (an unknown stand) must fail with not-found, "
        "got unknown: 'no such stand'",
        "open('cupboard-door') (from 'table-stand', not its stand 'cupboard-stand') must fail "
        "with not-at-stand, but it succeeded",
        "close('cupboard-door') (from 'table-stand', not its stand 'cupboard-stand') must fail "
        "with not-at-stand, but it succeeded",
    )


def test_a_pick_that_names_another_object_than_the_hand_holds_is_a_problem() -> None:
    class Confused(TinyWorld):
        def holding(self) -> str | None:
            return None if self.hand is None else "plate-1"

    assert problems_of(Confused()) == (
        "pick('cup', (1.001, 0.499, 0.803)) picked up 'cup-1' but holding() is then 'plate-1'",
    )


def test_a_pick_with_a_full_hand_must_fail_with_hand_full() -> None:
    class Greedy(TinyWorld):
        def pick(self, label: str, position: NDArray[np.float64]) -> Outcome:
            if self.hand is not None:
                self.clock += 1.0
                return Outcome.fail(FailureReason.GRASP_FAILED, "the gripper is not open")
            return super().pick(label, position)

    assert problems_of(Greedy()) == (
        "pick('plate', (1.200, 0.498, 0.801)) (while holding cup-1) must fail with hand-full, "
        "got grasp-failed: 'the gripper is not open'",
    )


def test_a_perceived_observation_must_be_labelled_seen() -> None:
    class Remembering(TinyWorld):
        def perceive(self, target: NDArray[np.float64] | None = None) -> Perception:
            seen = super().perceive(target)
            relabelled = tuple(
                Observation(o.label, o.mean, o.cov, "putdown", object=o.object)
                for o in seen.observations
            )
            return Perception(relabelled, seen.views, seen.articulations)

    report_problems = problems_of(Remembering())
    assert report_problems == (
        "perceive() at 'table-stand': the observation of 'cup-1' is labelled 'putdown', "
        "expected 'seen'",
        "perceive() at 'table-stand': the observation of 'plate-1' is labelled 'putdown', "
        "expected 'seen'",
    )


def test_a_world_that_lacks_a_method_is_not_a_world() -> None:
    class Partial(TinyWorld):
        model_size = None  # type: ignore[assignment]

    assert problems_of(Partial()) == ("not a World: it lacks model_size",)


def test_an_exception_from_the_world_is_a_problem_and_the_probe_goes_on() -> None:
    class Crashing(TinyWorld):
        def check_on_map(self, label: str, position: NDArray[np.float64]) -> PlacementCheck:
            raise RuntimeError("the map is\nnot loaded")

    problems = problems_of(Crashing())
    assert len(problems) == 2
    assert problems[1] == (
        "check_on_map('cup', (51.100, -0.400, 0.000)) raised RuntimeError: the map is not loaded"
    )


def test_a_twin_that_answers_otherwise_is_reported_at_the_first_difference() -> None:
    with pytest.raises(WorldContractError) as caught:
        check_world(TinyWorld(seed=1), twin=TinyWorld(seed=2), names=NAMES)
    (problem,) = caught.value.problems
    assert problem == (
        "determinism: the twin answers otherwise at call 8, perceive(): "
        "seen [seen cup cup-1 (1.001, 0.503, 0.801), seen plate plate-1 (1.195, 0.504, 0.802)] "
        "doors [] | twin: seen [seen cup cup-1 (1.001, 0.498, 0.798), seen plate plate-1 "
        "(1.190, 0.507, 0.805)] doors []"
    )


def test_a_twin_that_is_not_a_world_is_reported() -> None:
    assert problems_of(TinyWorld(), twin=object()) == (
        "twin: not a World: it lacks stands, articulations, current_stand, holding, time, "
        "move_to, perceive, pick, place, open, close, check_on_map, model_size",
    )


def test_checks_that_could_not_be_made_are_reported_as_skipped() -> None:
    class Butterfingers(TinyWorld):
        def pick(self, label: str, position: NDArray[np.float64]) -> Outcome:
            outcome = super().pick(label, position)
            if outcome.success:
                self.hand = None
                return Outcome.fail(FailureReason.GRASP_FAILED, "the gripper closed on nothing")
            return outcome

    report = check_world(Butterfingers(), names=NAMES)
    assert (report.picked, report.put_back) == (None, False)
    assert report.skipped == (
        "pick while holding, and the put-down: no pick of 2 perceived objects succeeded",
    )
