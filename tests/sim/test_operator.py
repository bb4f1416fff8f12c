"""The scripted operator: placement policy, tasks, and the observations the robot records."""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from groundsym.observation import Observation
from groundsym.region import Box
from groundsym.world import (
    Articulation,
    FailureReason,
    Outcome,
    Perception,
    PlacementCheck,
    StandPose,
)
from sim.operator import (
    HOMES,
    TASKS,
    Command,
    Operator,
    OperatorSettings,
    choose_home,
    explore,
    plan_tasks,
)
from sim.truth import GroundTruth, ObjectTruth

#: Half heights (m) of the scripted kitchen's objects.
HALF = 0.05
PLACES = {
    "fridge": Box(np.array([-2.2, 1.4, 0.35]), np.array([-1.6, 1.9, 1.6])),
    "counter": Box(np.array([-1.3, 1.4, 0.9]), np.array([-0.1, 2.0, 1.25])),
    "drawer": Box(np.array([-1.0, 1.45, 0.69]), np.array([-0.4, 1.85, 0.78])),
    "cupboard": Box(np.array([0.4, 1.55, 0.45]), np.array([1.0, 1.95, 1.4])),
    "shelf": Box(np.array([1.5, 1.7, 0.45]), np.array([2.4, 2.0, 1.3])),
    "table": Box(np.array([-0.6, -0.6, 0.75]), np.array([0.6, 0.2, 1.1])),
}
DOORS = {"fridge-door": "fridge", "cupboard-door": "cupboard", "drawer": "counter"}


class ScriptedKitchen:
    """A kitchen without physics: objects move exactly where they are put, from any stand."""

    homes = HOMES

    def __init__(self, objects: dict[str, tuple[str, str]], unreachable: str | None = None) -> None:
        rng = np.random.default_rng(0)
        self.positions: dict[str, np.ndarray] = {}
        self.labels: dict[str, str] = {}
        for name, (label, place) in objects.items():
            box = PLACES[place]
            xy = rng.uniform(box.lo[:2] + 0.05, box.hi[:2] - 0.05)
            self.positions[name] = np.array([*xy, box.lo[2] + HALF])
            self.labels[name] = label
        self.open_: dict[str, bool] = dict.fromkeys(DOORS, False)
        self.stand: str | None = "table"
        self.held: str | None = None
        self.clock = 0.0
        self.unreachable = unreachable
        self.looks = 0

    # World protocol
    def stands(self) -> tuple[StandPose, ...]:
        return tuple(
            StandPose(p, b.centre - [0, 0.6, b.centre[2]], 0.0)
            for p, b in PLACES.items()
            if p != "drawer"
        )

    def articulations(self) -> tuple[Articulation, ...]:
        return tuple(
            Articulation(a, "drawer" if a == "drawer" else "door",
                         PLACES[a if a == "drawer" else s].centre, s)
            for a, s in DOORS.items()
        )  # fmt: skip

    def current_stand(self) -> str | None:
        return self.stand

    def holding(self) -> str | None:
        return self.held

    def time(self) -> float:
        return self.clock

    def move_to(self, stand: str) -> Outcome:
        self.clock += 2.0
        self.stand = stand
        return Outcome.ok(duration=2.0)

    def perceive(self, target: np.ndarray | None = None) -> Perception:
        self.looks += 1
        if target is None and self.stand is not None:
            target = PLACES[self.stand].centre
        seen = tuple(
            Observation.isotropic(self.labels[n], pos, 0.01, "seen", None, self.clock, n)
            for n, pos in self.positions.items()
            if target is not None and np.linalg.norm(pos - target) < 0.8 and n != self.held
        )
        return Perception(seen)

    def _closed(self, place: str) -> bool:
        return any(not self.open_[a] for a, s in DOORS.items()
                   if (a == place) or (a != "drawer" and s == place))  # fmt: skip

    def pick(self, label: str, position: np.ndarray) -> Outcome:
        near = [n for n, pos in self.positions.items()
                if self.labels[n] == label and np.linalg.norm(pos - position) <= 0.06]  # fmt: skip
        if not near:
            return Outcome.fail(FailureReason.NOT_FOUND, "nothing to grasp there")
        return self.pick_named(near[0])

    def pick_named(self, name: str) -> Outcome:
        if self.held is not None:
            return Outcome.fail(FailureReason.HAND_FULL, "hand full")
        place = self.truth.place_of(name)
        if place is None or self._closed(place):
            return Outcome.fail(FailureReason.CLOSED, f"{place} is closed")
        self.held = name
        obs = Observation.isotropic(
            self.labels[name], self.positions[name], 0.005, "pickup", None, self.clock, name
        )
        return Outcome.ok(observations=(obs,))

    def place(self, position: np.ndarray) -> Outcome:
        if self.held is None:
            return Outcome.fail(FailureReason.HAND_EMPTY, "hand empty")
        name, self.held = self.held, None
        self.positions[name] = np.asarray(position, dtype=np.float64)
        obs = Observation.isotropic(
            self.labels[name], position, 0.005, "putdown", "wrong-task", self.clock, name
        )
        return Outcome.ok(observations=(obs,), position=position)

    def open(self, articulation: str) -> Outcome:
        return self._operate(articulation, True)

    def close(self, articulation: str) -> Outcome:
        return self._operate(articulation, False)

    def _operate(self, articulation: str, opened: bool) -> Outcome:
        if self.held is not None:
            return Outcome.fail(FailureReason.HAND_FULL, "the hand must be empty")
        if self.stand != DOORS[articulation]:
            return Outcome.fail(FailureReason.NOT_AT_STAND, "not at its stand")
        self.open_[articulation] = opened
        return Outcome.ok()

    def check_on_map(self, label: str, position: np.ndarray) -> PlacementCheck:
        return self.check_placement(label, position)

    def model_size(self, label: str) -> np.ndarray:
        return np.full(3, 2 * HALF)

    def check_placement(self, label: str, position: np.ndarray) -> PlacementCheck:
        place = self.truth.place_at(position)
        if place is None:
            return PlacementCheck(False, True, True, None, FailureReason.NOT_SUPPORTED, "")
        rest = np.array([position[0], position[1], PLACES[place].lo[2] + HALF])
        reachable = place != self.unreachable
        reason = None if reachable else FailureReason.UNREACHABLE
        return PlacementCheck(True, True, reachable, rest, reason, "")

    @property
    def truth(self) -> GroundTruth:
        objects = {
            n: ObjectTruth(n, self.labels[n], p, np.array([0, 0, 0, 1.0]))
            for n, p in self.positions.items()
        }
        return GroundTruth(objects, PLACES, self.open_, self.held, self.clock)


def default_objects() -> dict[str, tuple[str, str]]:
    return {
        "milk-1": ("milk", "fridge"),
        "juice-1": ("juice", "fridge"),
        "cereal-1": ("cereal", "cupboard"),
        "bread-1": ("bread", "cupboard"),
        "cup-1": ("cup", "shelf"),
        "plate-1": ("plate", "shelf"),
        "knife-1": ("knife", "drawer"),
        "pot-1": ("pot", "counter"),
    }


def test_the_policy_covers_every_object_class() -> None:
    from sim.objects import OBJECT_CLASSES

    assert set(HOMES) == set(OBJECT_CLASSES)
    assert set(HOMES["milk"]) == {"fridge"} and set(HOMES["cup"]) == {"shelf", "table"}


def test_choose_home_follows_the_weights_and_the_places_there_are() -> None:
    rng = np.random.default_rng(0)
    picks = Counter(choose_home("cup", rng, HOMES, PLACES) for _ in range(3000))
    assert set(picks) == {"shelf", "table"}
    assert 1.7 < picks["shelf"] / picks["table"] < 2.3
    assert choose_home("cup", rng, HOMES, ["table"]) == "table"
    assert choose_home("milk", rng, HOMES, ["table"]) is None


def test_breakfast_brings_things_to_the_table() -> None:
    kitchen = ScriptedKitchen(default_objects())
    operator = Operator(kitchen, np.random.default_rng(1))
    tasks = dict(plan_tasks(kitchen.truth, operator.rng))
    assert 3 <= len(tasks["breakfast"]) <= 5
    for command in operator.commands("breakfast", tasks["breakfast"]):
        assert operator.carry_out(command)
    truth = kitchen.truth
    assert all(truth.place_of(n) == "table" for n in tasks["breakfast"])
    assert all(not is_open for is_open in truth.open.values())  # doors shut behind it


def test_an_episode_records_pickups_putdowns_and_sightings_with_their_task() -> None:
    kitchen = ScriptedKitchen(default_objects())
    operator = Operator(kitchen, np.random.default_rng(2))
    record = operator.episode()
    actions = Counter(o.action for o in record.observations)
    assert actions["pickup"] == actions["putdown"] == len(record.done) > 0
    assert actions["seen"] > 0
    assert {o.task for o in record.observations} <= {"breakfast", "tidying", "shopping"}
    assert {o.task for o in record.observations if o.action == "putdown"} >= {"breakfast"}
    assert record.failed == []
    # After tidying and shopping every object is at one of the operator's homes.
    truth = kitchen.truth
    for name, obj in truth.objects.items():
        assert truth.place_of(name) in HOMES[obj.label], name


def test_a_place_the_robot_cannot_reach_gets_no_putdowns() -> None:
    kitchen = ScriptedKitchen(default_objects(), unreachable="table")
    observations = explore(kitchen, 2, np.random.default_rng(3))
    putdowns = [o for o in observations if o.action == "putdown"]
    assert putdowns and not any(PLACES["table"].contains(o.mean, 0.01) for o in putdowns)


def test_a_failed_put_down_returns_the_object_where_it_came_from() -> None:
    kitchen = ScriptedKitchen(default_objects(), unreachable="table")
    operator = Operator(kitchen, np.random.default_rng(4))
    assert not operator.carry_out(Command("breakfast", "milk-1", "table"))
    assert kitchen.truth.place_of("milk-1") == "fridge"
    assert kitchen.holding() is None
    assert operator.record.failed == [(Command("breakfast", "milk-1", "table"),
                                       "cannot put it in table")]  # fmt: skip


def test_exploration_is_deterministic_from_its_seed() -> None:
    def run(seed: int) -> list[dict[str, object]]:
        kitchen = ScriptedKitchen(default_objects())
        return [o.to_json() for o in explore(kitchen, 2, np.random.default_rng(seed))]

    assert run(5) == run(5)
    assert run(5) != run(6)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: OperatorSettings(breakfast_items=(4, 2)), "breakfast_items must be a range"),
        (
            lambda: OperatorSettings(attempts=0),
            "attempts and candidates must be at least 1, got 0 and 4",
        ),
    ],
)
def test_bad_operator_settings_are_rejected(make: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make()  # type: ignore[operator]


def test_negative_episodes_are_rejected() -> None:
    with pytest.raises(ValueError, match="episodes must be a count ≥ 0, got -1"):
        explore(ScriptedKitchen({}), -1, np.random.default_rng(0))


def explore_cli(argv: list[str]) -> tuple[int, str]:
    """Run ``groundsym explore`` argv through the command line; return (code, stderr text)."""
    import contextlib
    import io

    from executive.cli import main

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(["explore", *argv])
    return code, err.getvalue().rstrip("\n")


def test_explore_needs_at_least_one_episode(tmp_path: Path) -> None:
    memory = tmp_path / "m.db"
    assert explore_cli(["--episodes", "0", "--memory", str(memory)]) == (
        2,
        "groundsym explore: --episodes must be at least 1, got 0",
    )
    assert not memory.exists()


def test_explore_refuses_a_missing_folder(tmp_path: Path) -> None:
    memory = tmp_path / "nowhere" / "m.db"
    assert explore_cli(["--memory", str(memory)]) == (
        2,
        f"groundsym explore: --memory {memory}: the folder {memory.parent} does not exist; "
        "create it first",
    )


SMALL_KITCHEN = Path(__file__).parent.parent / "data" / "sim" / "small_kitchen.toml"


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, Path, Path, str]:
    """One `groundsym explore` run in the small kitchen: (code, memory, jsonl, stdout)."""
    import contextlib
    import io

    folder = tmp_path_factory.mktemp("explore")
    memory, jsonl = folder / "m.db", folder / "obs.jsonl"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code, _ = explore_cli(
            [
                *("--episodes", "1", "--memory", str(memory), "--seed", "0"),
                *("--observations", str(jsonl), "--scene", str(SMALL_KITCHEN)),
            ]
        )
    return code, memory, jsonl, out.getvalue()


@pytest.mark.physics
@pytest.mark.slow
def test_explore_fills_the_memory_with_what_the_robot_did_and_saw(
    cli_run: tuple[int, Path, Path, str],
) -> None:
    from groundsym.store import open_memory, read_observations

    code, memory, jsonl, stdout = cli_run
    assert code == 0
    observations = read_observations(jsonl)
    counts = Counter(o.action for o in observations)
    assert counts["pickup"] > 0 and counts["putdown"] > 0 and counts["seen"] > 0
    head, commands = stdout.split("; ")
    assert head == (
        f"1 episode: {len(observations)} observations ({counts['pickup']} pickup, "
        f"{counts['putdown']} putdown, {counts['seen']} seen) added to {memory}"
    )
    match = re.fullmatch(r"the robot carried out (\d+) of (\d+) commands\n", commands)
    assert match is not None, commands
    done, total = int(match[1]), int(match[2])
    assert 0 < done <= total
    with open_memory(memory) as stored:
        assert stored.memory.observation_count() == len(observations)
    assert {o.task for o in observations} <= set(TASKS)
    assert all(o.time is not None for o in observations)


@pytest.mark.physics
@pytest.mark.slow
def test_explore_is_reproducible_and_its_positions_are_real_places(
    cli_run: tuple[int, Path, Path, str],
) -> None:
    from groundsym.store import read_observations
    from sim.kitchen import Kitchen

    _, _, jsonl, _ = cli_run
    with Kitchen(SMALL_KITCHEN, seed=0) as kitchen:
        again = explore(kitchen, 1, np.random.default_rng([0, 11]))
        truth = kitchen.truth
    assert [o.to_json() for o in again] == [o.to_json() for o in read_observations(jsonl)]
    # Every pick and put-down happened at a place of the kitchen (the robot reached it).
    for o in again:
        if o.is_support:
            assert truth.place_at(o.mean) is not None, o.to_json()
    # Everything seen was really there when it was seen: objects move only when the
    # robot moves them, so an object is where it was last picked up or put down (or,
    # before that, where its first pickup found it, or where it stays all along).
    # The robot's own observations are noisy too: their covariance adds to the sighting's.
    exact = np.zeros((3, 3))
    where = {n: (obj.position, exact) for n, obj in truth.objects.items()}
    for o in reversed(again):
        if o.action == "pickup":
            where[o.object] = (o.mean, o.cov)
    checked = 0
    for o in again:
        if o.is_support:
            where[o.object] = (o.mean, o.cov)
        else:
            mean, cov = where[o.object]
            error = o.mean - mean
            assert float(error @ np.linalg.solve(o.cov + cov, error)) < 16.27, o.to_json()
            checked += 1
    assert checked > 0


def test_explore_refuses_a_file_that_is_no_memory_before_exploring(tmp_path: Path) -> None:
    memory, jsonl = tmp_path / "m.db", tmp_path / "obs.jsonl"
    memory.write_text("not a memory\n")
    assert explore_cli(["--memory", str(memory), "--observations", str(jsonl)]) == (
        2,
        f"groundsym explore: {memory}: not a groundsym memory (not an SQLite database); "
        f"the file was left untouched; give another memory file, or move {memory} away "
        "and rebuild it from its observations (`groundsym memory add`)",
    )
    assert memory.read_text() == "not a memory\n"
    assert not jsonl.exists()
