"""The executive against a scripted world: dispatch, monitoring, look-ahead, replanning, reports."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray
from scripted_backend import ScriptedBackend
from scripted_world import (
    Displacement,
    DoorMove,
    Failure,
    ScriptedWorld,
    at,
    box_symbols,
    kitchen_places,
    world,
)
from scripted_world import place as scripted_place

from executive.episode import EpisodeLog
from executive.execution.backend import PddlBackend, TaskBackend
from executive.execution.loop import Executive
from executive.execution.monitor import DiscrepancyKind
from executive.execution.report import EpisodeFailedError, EpisodeStatus, require_success
from executive.execution.settings import ExecutiveSettings
from executive.planning import Planner
from executive.signature import kitchen_signature
from executive.world_memory import ELSEWHERE, WorldMemory
from groundsym.errors import InputError
from groundsym.knowledge import KnowledgeBase
from groundsym.observation import Observation
from groundsym.pddl import load_domain
from groundsym.pddl.plan import Goal
from groundsym.world import FailureReason, Outcome, Perception, View, WorldOnly

DOMAIN = Path(__file__).parents[2] / "domains" / "kitchen.pddl"
SIGNATURE = kitchen_signature(load_domain(DOMAIN))


#: Scripted plans: the cup from the shelf to the table, and the held cup put on the table.
FETCH_CUP = ["(pickup cup-1 shelf hand)", "(putdown cup-1 table hand)"]
PUT_CUP = ["(putdown cup-1 table hand)"]


def prior(cls: str) -> dict[str, float]:
    """Where the household keeps things (the scripted robot's prior)."""
    return {
        "milk": {"fridge": 0.7, "counter": 0.2, "table": 0.1},
        "plate": {"shelf": 0.6, "counter": 0.3, "table": 0.1},
        "cup": {"shelf": 0.6, "table": 0.4},
    }.get(cls, {})


def executive(
    w: ScriptedWorld,
    planner: Planner | None,
    *,
    believed: dict[str, str] | None = None,
    settings: ExecutiveSettings | None = None,
    learned: list[Observation] | None = None,
    plans: list[list[str] | None] | None = None,
) -> Executive:
    """The executive in a scripted world: Fast Downward plans, or the scripted plans given."""
    symbols = box_symbols(w.places)
    wm = WorldMemory(symbols, prior=prior)
    for name, pos in w.positions.items():
        if believed is not None and name in believed:
            wm.add_object(name, at=believed[name])
        else:
            wm.add_object(name, position=pos)
    wm.tie_doors(w.articulations())
    kb = KnowledgeBase.default()
    backend: TaskBackend
    if plans is not None:
        backend = ScriptedBackend(load_domain(DOMAIN), symbols, plans, kb=kb)
    else:
        backend = PddlBackend(load_domain(DOMAIN), symbols, kb=kb, planner=planner)
    return Executive(
        w,
        wm,
        backend,
        SIGNATURE,
        settings=settings or ExecutiveSettings(),
        rng=np.random.default_rng(3),
        learn=None if learned is None else learned.extend,
    )


def test_set_table_reaches_its_goal_in_the_truth(planner: Planner) -> None:
    w = world({"milk-1": "fridge", "cup-1": "shelf", "plate-1": "counter"})
    learned: list[Observation] = []
    ex = executive(w, planner, learned=learned)
    report = ex.run("set-table")
    assert report.success and report.status == "reached" and report.replans == 0
    assert w.truth() == {"milk-1": "table", "cup-1": "table", "plate-1": "table"}
    # The fridge had to be opened first; every putdown was sampled in the table's region.
    assert w.trace.index("open fridge-door") < w.trace.index("pick milk-1")
    steps = ex.log.events("step")
    assert [s["action"] for s in steps].count("putdown") == 3
    for s in steps:
        if s["action"] == "putdown":
            assert any(c["accepted"] for c in s["candidates"])
            assert symbols_contain(w, "table", s["position"])
    # The robot learns from its own actions: three pickups and three putdowns.
    assert sorted(o.action for o in learned) == ["pickup"] * 3 + ["putdown"] * 3
    assert ex.learned == 6


def test_the_executive_needs_nothing_but_the_protocol(planner: Planner) -> None:
    w = world({"milk-1": "fridge", "cup-1": "shelf"})
    ex = executive(w, planner)
    ex.world = WorldOnly(w)
    report = ex.run([Goal(("at", "milk-1", "table")), Goal(("at", "cup-1", "table"))])
    assert report.success, report.message
    assert w.truth() == {"milk-1": "table", "cup-1": "table"}
    # Every grasp was at a pose the robot had seen the object at, within the tolerance.
    assert all(
        min(
            np.linalg.norm(p - q)
            for q in (at(w.places, "fridge", -0.2), at(w.places, "shelf", -0.2))
        )
        < 0.02
        for _, p in w.picked_at
    )


def symbols_contain(w: ScriptedWorld, name: str, position: list[float]) -> bool:
    return bool(box_symbols(w.places).get(name).contains(np.array(position)))


def test_stow_away_puts_things_home_and_closes_the_doors(planner: Planner) -> None:
    w = world({"milk-1": "table", "cup-1": "table"})
    report = executive(w, planner).run("stow-away")
    assert report.success, report.message
    truth = w.truth()
    assert truth["milk-1"] == "fridge"  # the knowledge base's home for milk
    assert truth["cup-1"] != "table"
    assert not any(w.doors_open.values())
    assert ("open", "fridge") in {g.fact for g in report.goals if not g.positive}


class MilkBehindTheCup(ScriptedWorld):
    """A world whose camera sees the milk only once the cup has left the table."""

    def perceive(self, target: Any = None) -> Perception:
        seen = super().perceive(target)
        if self.truth().get("cup-1") != "table":
            return seen
        kept = tuple(o for o in seen.observations if o.object != "milk-1")
        return Perception(kept, seen.views, seen.articulations)


def test_an_object_seen_on_the_table_only_once_it_is_cleared_is_stowed_too(
    planner: Planner,
) -> None:
    # The robot knows only the cup; the milk behind it shows in the last sweep's look
    # at the table, gets its goal then, and goes home before the episode ends.
    start = world({"cup-1": "table", "milk-1": "table"})
    w = MilkBehindTheCup(start.places, start.positions)
    ex = executive(w, planner)
    del ex.memory.objects["milk-1"]
    report = ex.run("stow-away")
    assert report.success, report.message
    assert [r["goals"] for r in ex.log.events("found")] == [["(at milk-1 fridge)"]]
    assert w.truth()["milk-1"] == "fridge" and w.truth()["cup-1"] != "table"
    assert not any(w.doors_open.values())


@pytest.mark.parametrize("where", ["fridge", "counter", None])
def test_an_object_taken_off_the_table_before_the_first_look_is_still_stowed(
    planner: Planner, where: str | None
) -> None:
    # The robot set the cup on the table; someone put it into the shut fridge before the
    # stow-away's survey, which finds it nowhere. It keeps its goal and is searched for.
    # Seen on the counter by the survey instead, it is not the task's any more. Gone
    # from the kitchen (memory's table was old news), its goal is dropped after three
    # searches in vain, and the rest of the table is cleared.
    w = world({"milk-1": "table"} | ({} if where is None else {"cup-1": where}))
    ex = executive(w, planner, settings=ExecutiveSettings(survey=True))
    ex.memory.add_object("cup-1", "cup", position=at(w.places, "table", 0.2))
    report = ex.run("stow-away")
    assert report.success, report.message
    cup_goals = [g.fact for g in report.goals if g.positive and g.fact[1] == "cup-1"]
    start = ex.log.events("start")[0]
    dropped = ex.log.events("dropped")
    if where == "counter":
        assert cup_goals == [] and "not_found" not in start and not dropped
        assert w.truth()["cup-1"] == "counter"
    elif where == "fridge":
        assert len(cup_goals) == 1 and start["not_found"] == [f"(at cup-1 {cup_goals[0][2]})"]
        assert w.truth()["cup-1"] == cup_goals[0][2] != "fridge" and not dropped
    else:
        assert cup_goals == [] and [r["goal"] for r in dropped] == start["not_found"]
        assert dropped[0]["text"] == "cup-1 was not found in 3 searches"
    assert w.truth()["milk-1"] == "fridge" and not any(w.doors_open.values())


class CupBehindTheMilk(ScriptedWorld):
    """A world that refuses to lift the cup while the milk stands on the table: it would hit it."""

    def pick(self, label: str, position: NDArray[np.float64]) -> Outcome:
        if label == "cup" and self.truth().get("milk-1") == "table":
            self.trace.append("pick cup")
            return Outcome.fail(
                FailureReason.COLLISION,
                "cannot pick cup-1: the object in the hand would knock milk-1",
                obstacle="milk-1",
            )
        return super().pick(label, position)


def test_an_item_whose_pick_would_hit_another_goal_object_waits_for_it(planner: Planner) -> None:
    start = world({"cup-1": "table", "milk-1": "table"})
    w = CupBehindTheMilk(start.places, start.positions)
    ex = executive(w, planner)
    report = ex.run("stow-away")
    assert report.success, report.message
    waits = ex.log.events("wait")
    assert [(r["object"], r["goal"]) for r in waits] == [("cup-1", "(at milk-1 fridge)")]
    assert w.truth()["milk-1"] == "fridge" and w.truth()["cup-1"] not in (None, "table")
    picks = [t for t in w.trace if t.startswith("pick")]
    assert picks.index("pick milk-1") < len(picks) - 1 - picks[::-1].index("pick cup-1")


def test_a_missing_effect_triggers_a_replan() -> None:
    # The first putdown reports success, but the cup comes to rest on the counter.
    w = world(
        {"cup-1": "shelf"},
        failures=[
            Failure(
                "place", FailureReason.UNKNOWN, silent=True, position=np.array([4.0, 0.2, 0.95])
            )
        ],
    )
    plans = [FETCH_CUP, ["(pickup cup-1 counter hand)", "(putdown cup-1 table hand)"]]
    ex = executive(w, None, plans=plans)
    report = ex.run([Goal(("at", "cup-1", "table"))])
    assert report.success and report.replans == 1
    first = report.discrepancies[0]
    assert first.kind is DiscrepancyKind.EFFECT
    assert first.missing == {("at", "cup-1", "table")}
    assert first.unexpected == {("at", "cup-1", "counter")}
    assert w.truth()["cup-1"] == "table"
    assert [r["event"] for r in ex.log].count("replan") == 1


def test_a_displaced_object_is_caught_by_the_look_ahead() -> None:
    # After the robot's first action (picking the cup at the counter) a person moves the
    # plate from the counter to the shelf; the robot sees the counter without it.
    w = world(
        {"cup-1": "counter", "plate-1": "counter"},
        displacements=[Displacement(1, "plate-1", at_place("shelf"))],
    )
    first_plan = [
        "(pickup cup-1 counter hand)",
        "(putdown cup-1 table hand)",
        "(pickup plate-1 counter hand)",
        "(putdown plate-1 table hand)",
    ]
    then = [
        "(putdown cup-1 table hand)",
        "(pickup plate-1 shelf hand)",
        "(putdown plate-1 table hand)",
    ]
    ex = executive(w, None, plans=[first_plan, then])
    report = ex.run([Goal(("at", "cup-1", "table")), Goal(("at", "plate-1", "table"))])
    assert report.success, report.message
    first = report.discrepancies[0]
    assert first.kind == "look-ahead"
    assert ("at", "plate-1", "counter") in first.missing
    # Noticed before reaching for it: the robot never tried to pick the plate at the counter.
    picks = [s for s in ex.log.events("step") if s["action"] == "pickup"]
    assert [s["args"][:2] for s in picks] == [["cup-1", "counter"], ["plate-1", "shelf"]]
    assert w.truth() == {"cup-1": "table", "plate-1": "table"}


def at_place(name: str) -> np.ndarray:
    from scripted_world import kitchen_places

    return at(kitchen_places(), name, dx=0.15)


def test_search_by_belief_tries_the_next_likely_place(planner: Planner) -> None:
    # The robot believes the milk is in the fridge; it is on the counter.
    w = world({"milk-1": "counter"})
    ex = executive(w, planner, believed={"milk-1": "fridge"})
    report = ex.run([Goal(("at", "milk-1", "table"))])
    assert report.success, report.message
    assert report.discrepancies[0].kind in ("look-ahead", "failure")
    picks = [s["args"][1] for s in ex.log.events("step") if s["action"] == "pickup"]
    assert picks[-1] == "counter"
    assert "open fridge-door" in w.trace  # it looked inside before believing it empty
    assert w.truth()["milk-1"] == "table"


def test_a_door_closed_behind_the_robots_back_is_found_out_at_the_place(
    planner: Planner,
) -> None:
    # The robot opens the fridge and fetches the cup from the table; meanwhile a person
    # closes the fridge. Believed open, it is found closed when the put-down is refused.
    w = world({"cup-1": "table"}, door_moves=[DoorMove(2, "fridge-door")])
    ex = executive(w, planner)
    report = ex.run([Goal(("at", "cup-1", "fridge"))])
    assert report.success, report.message
    assert w.trace.index("person closed fridge-door") < w.trace.index("place")
    assert w.trace.count("open fridge-door") == 2
    first = report.discrepancies[0]
    assert first.kind == "failure" and first.message.startswith("closed")
    assert w.truth()["cup-1"] == "fridge"
    # The first plan was made believing the fridge closed (the map says nothing): it opened it.
    assert ex.log.events("plan")[0]["steps"][0] == "(open fridge hand)"


def test_an_impossible_goal_ends_with_a_report(planner: Planner) -> None:
    w = world({"cup-1": "shelf"})
    ex = executive(w, planner)
    report = ex.run([Goal(("at", "cup-1", "table")), Goal(("at", "cup-1", "shelf"))])
    assert not report.success and report.status == "unsolvable"
    assert report.message == (
        "goals not reached: (at cup-1 table): no plan from the believed state: "
        "the problem has no plan: Fast Downward proved the goal unreachable"
    )
    assert report.plans == 1 and report.steps == 0
    with pytest.raises(EpisodeFailedError) as failed:
        require_success(report)
    assert failed.value.exit_code == 6


def test_the_replan_bound_holds() -> None:
    w = world({"cup-1": "shelf"}, failures=[Failure("place", FailureReason.COLLISION, every=True)])
    settings = ExecutiveSettings(max_replans=2, no_progress=100)
    ex = executive(w, None, settings=settings, plans=[FETCH_CUP, PUT_CUP, PUT_CUP, PUT_CUP])
    report = ex.run([Goal(("at", "cup-1", "table"))])
    assert not report.success and report.status == "replan-bound"
    assert report.replans == 2 and report.plans == 3
    assert "gave up after 2 replans (the bound)" in report.message
    assert "collision: scripted failure" in report.message


def test_the_same_failure_without_progress_ends_the_episode() -> None:
    w = world({"cup-1": "shelf"}, failures=[Failure("place", FailureReason.COLLISION, every=True)])
    ex = executive(w, None, plans=[FETCH_CUP, PUT_CUP, PUT_CUP, PUT_CUP])
    report = ex.run([Goal(("at", "cup-1", "table"))])
    assert report.status is EpisodeStatus.NO_PROGRESS
    assert report.plans == ExecutiveSettings().no_progress
    assert report.message == (
        "goals not reached: (at cup-1 table): the same discrepancy came back 3 times with no "
        "goal gained (failure: step 1 (putdown cup-1 table hand); missing (at cup-1 table), "
        "(handempty hand); unexpected (holding hand cup-1); collision: scripted failure)"
    )


def test_a_slip_is_noticed_and_the_object_picked_again(planner: Planner) -> None:
    # The cup slips from the hand on the way and lands on the counter, out of sight.
    w = world(
        {"cup-1": "shelf"},
        failures=[Failure("place", FailureReason.SLIPPED, position=at_place("counter"))],
    )
    ex = executive(w, planner)
    report = ex.run([Goal(("at", "cup-1", "table"))])
    assert report.success, report.message
    assert report.discrepancies[0].kind == "failure"
    assert report.discrepancies[0].missing == {("at", "cup-1", "table")}
    # It searched by belief (shelf and table first, by the prior) and found it.
    picks = [s["args"][1] for s in ex.log.events("step") if s["action"] == "pickup"]
    assert picks[0] == "shelf" and picks[-1] == "counter"
    assert w.truth()["cup-1"] == "table"


def test_the_episode_log_round_trips(tmp_path: Path) -> None:
    w = world({"cup-1": "shelf"})
    ex = executive(w, None, plans=[FETCH_CUP])
    report = ex.run("set-table")
    assert ex.backend.asked == [(Goal(("at", "cup-1", "table")),)]  # type: ignore[attr-defined]
    path = tmp_path / "logs" / "ep.jsonl"  # the folder is made
    ex.log.save(path)
    log = EpisodeLog.load(path)
    events = [r["event"] for r in log]
    assert events[0] == "start" and events[-1] == "end" and "plan" in events
    end: dict[str, Any] = log.records[-1]
    assert end["success"] is True and end["steps"] == report.steps
    assert report.summary.startswith("set-table: reached its goal in 2 steps, 0 replans")


def test_a_last_look_catches_what_was_moved_behind_the_robots_back(planner: Planner) -> None:
    # The first thing is put down; while the robot picks the second, a person takes the
    # first back to the shelf (the one in the hand stays). Only a final look tells.
    w = world(
        {"cup-1": "shelf", "plate-1": "shelf"},
        displacements=[
            Displacement(3, "cup-1", at_place("shelf")),
            Displacement(3, "plate-1", at_place("shelf")),
        ],
    )
    ex = executive(w, planner)
    goals = [Goal(("at", "cup-1", "table")), Goal(("at", "plate-1", "counter"))]
    report = ex.run(goals)
    assert report.success, report.message
    assert sum(t.startswith("displaced") for t in w.trace) == 1
    assert report.replans == 1 and report.discrepancies[0].kind == "goal"
    assert w.truth() == {"cup-1": "table", "plate-1": "counter"}
    looks = [r for r in ex.log.events("look") if "object" not in r]
    assert {r["place"] for r in looks} == {"table", "counter"}


def test_a_stow_away_item_whose_home_is_full_goes_to_its_next_home(planner: Planner) -> None:
    home = executive(world({"cup-1": "table"}), planner).run("stow-away").goals[0].fact[2]
    w = world({"cup-1": "table"}, full=frozenset({home}))
    ex = executive(w, planner)
    report = ex.run("stow-away")
    assert report.success, report.message
    new = w.truth()["cup-1"]
    assert new not in (home, "table", None)
    assert Goal(("at", "cup-1", new)) in report.goals
    assert Goal(("at", "cup-1", home)) not in report.goals
    (moved,) = ex.log.events("rehome")
    assert (moved["object"], moved["old"], moved["new"]) == ("cup-1", home, new)
    assert report.rehomed == (moved["text"],)
    assert f"{home} has no room" in report.summary
    # Two putdowns found no pose at the full home before the goal moved.
    fails = [s for s in ex.log.events("step") if s["action"] == "putdown" and not s["success"]]
    assert [s["args"][1] for s in fails] == [home] * ExecutiveSettings().full_after
    # A closed new home: the cup was put back on the table first, so the new plan
    # started with the hand free; an open one takes it straight from the hand.
    backs = ex.log.events("put-back")
    if new in ("fridge", "cupboard"):
        assert [(b["object"], b["place"], b["success"]) for b in backs] == [
            ("cup-1", "table", True)
        ]
    else:
        assert backs == []
        after = ex.log.events("step")[len(fails) + 1 :]  # after the pickup and the failures
        assert (after[0]["action"], after[0]["args"][1]) == ("putdown", new)


def test_a_new_home_is_one_with_room_by_belief_and_a_full_one_is_found_out_there(
    planner: Planner,
) -> None:
    w = world({"cup-1": "table"})
    ex = executive(w, planner)
    first = ex.run("stow-away").goals[0].fact[2]
    ranked = [h for h, _ in ex.backend.homes("stow-away", "cup-1", [first], ex.memory)]  # type: ignore[attr-defined]
    assert first not in ranked and "table" not in ranked and len(ranked) >= 2
    # The next home is full too, but the robot has never seen it so: its belief finds
    # room there, it goes, is refused there, and moves on to the one after.
    w = world({"cup-1": "table"}, full=frozenset({first, ranked[0]}))
    ex = executive(w, planner)
    report = ex.run("stow-away")
    assert report.success, report.message
    assert w.truth()["cup-1"] == ranked[1]
    moves = [(r["old"], r["new"]) for r in ex.log.events("rehome")]
    assert moves == [(first, ranked[0]), (ranked[0], ranked[1])]
    refused = [
        s["args"][1]
        for s in ex.log.events("step")
        if s["action"] == "putdown" and s["reason"] == "occupied"
    ]
    assert refused == [first, first, ranked[0], ranked[0]]


def test_no_home_with_room_ends_the_episode_with_a_report(planner: Planner) -> None:
    everywhere = frozenset(p.name for p in kitchen_places() if p.name != "table")
    w = world({"cup-1": "table"}, full=everywhere)
    ex = executive(w, planner)
    report = ex.run("stow-away")
    assert not report.success
    records = ex.log.events("rehome")
    tried = [r["new"] for r in records if r["new"] is not None]
    assert len(tried) == len(set(tried)) >= 2  # every home at most once
    last = records[-1]
    assert last["new"] is None and last["text"].startswith("no other home of cup-1 has room")
    assert w.truth()["cup-1"] is None  # still in the hand: it was never put down anywhere


def test_a_set_down_on_the_way_with_no_room_puts_the_item_back_where_it_came_from() -> None:
    # To free the hand for the fridge's door, the plan sets the cup down on the counter,
    # which is full: the cup goes back on the table, and the next plan starts with the
    # hand free (not with the same set-down, over and over).
    w = world({"cup-1": "table"}, full=frozenset({"counter"}))
    plans: list[list[str] | None] = [
        [
            "(pickup cup-1 table hand)",
            "(putdown cup-1 counter hand)",
            "(open fridge hand)",
            "(pickup cup-1 counter hand)",
            "(putdown cup-1 fridge hand)",
        ],
        ["(open fridge hand)", "(pickup cup-1 table hand)", "(putdown cup-1 fridge hand)"],
    ]
    ex = executive(w, None, plans=plans)
    report = ex.run([Goal(("at", "cup-1", "fridge"))])
    assert report.success, report.message
    assert w.truth()["cup-1"] == "fridge"
    (back,) = ex.log.events("put-back")
    assert (back["object"], back["place"], back["success"]) == ("cup-1", "table", True)
    assert report.goals == (Goal(("at", "cup-1", "fridge")),) and not ex.log.events("rehome")


def test_an_item_whose_place_is_full_waits_for_what_has_to_leave_it() -> None:
    # The shelf holds one object, the plate, which has to go to the table: the cup for
    # the shelf goes back on the table and waits for the plate to leave, no goal moves.
    w = world({"cup-1": "table", "plate-1": "shelf"}, capacity={"shelf": 1})
    plans: list[list[str] | None] = [
        [
            "(pickup cup-1 table hand)",
            "(putdown cup-1 shelf hand)",
            "(pickup plate-1 shelf hand)",
            "(putdown plate-1 table hand)",
        ],
        ["(pickup plate-1 shelf hand)", "(putdown plate-1 table hand)"],
        ["(pickup cup-1 table hand)", "(putdown cup-1 shelf hand)"],
    ]
    ex = executive(w, None, plans=plans)
    goals = (Goal(("at", "cup-1", "shelf")), Goal(("at", "plate-1", "table")))
    report = ex.run(list(goals))
    assert report.success, report.message
    assert w.truth() == {"cup-1": "shelf", "plate-1": "table"}
    (wait,) = ex.log.events("wait")
    assert (wait["object"], wait["place"], wait["goal"]) == ("cup-1", "shelf", str(goals[1]))
    (back,) = ex.log.events("put-back")
    assert (back["object"], back["place"]) == ("cup-1", "table")
    assert report.goals == goals and not ex.log.events("rehome")


def test_a_set_table_goal_never_moves_when_the_table_is_full(planner: Planner) -> None:
    w = world({"cup-1": "shelf"}, full=frozenset({"table"}))
    ex = executive(w, planner)
    report = ex.run("set-table")
    assert not report.success and report.status == "no-progress"
    assert report.rehomed == () and not ex.log.events("rehome")
    assert w.truth()["cup-1"] != "table"


def test_an_object_seen_where_no_symbol_is_is_fetched_from_its_spot(planner: Planner) -> None:
    # A second shelf nobody named: the cup is seen there during the survey.
    places = (*kitchen_places(), scripted_place("shelf2", 10.0, z=1.0))
    w = ScriptedWorld(places, {"cup-1": at(places, "shelf2")})
    symbols = box_symbols(p for p in places if p.name != "shelf2")
    wm = WorldMemory(symbols, prior=prior)
    wm.add_object("cup-1", at="shelf")  # believed on the named shelf
    wm.tie_doors(w.articulations())
    backend = PddlBackend(load_domain(DOMAIN), symbols, kb=KnowledgeBase.default(), planner=planner)
    ex = Executive(w, wm, backend, SIGNATURE, settings=ExecutiveSettings(survey=True))
    report = ex.run([Goal(("at", "cup-1", "table"))])
    assert report.success, report.message
    assert w.truth()["cup-1"] == "table"
    picks = [s["args"][1] for s in ex.log.events("step") if s["action"] == "pickup"]
    assert picks == [ELSEWHERE]
    assert "(at cup-1 elsewhere)" in ex.log.events("plan")[0]["state"]


class HiddenPlate(ScriptedWorld):
    """A world whose camera never sees the plate: something nearer hides it from every look."""

    def perceive(self, target: Any = None) -> Perception:
        seen = super().perceive(target)
        views = tuple(View(v.view, v.projection, np.full_like(v.depth, 0.3)) for v in seen.views)
        kept = tuple(o for o in seen.observations if o.object != "plate-1")
        return Perception(kept, views, seen.articulations)


@pytest.mark.parametrize("known", [True, False])
def test_the_survey_lowers_only_what_a_look_could_have_seen(planner: Planner, known: bool) -> None:
    # The robot put the plate on the table (known position), and every look at the table
    # has something nearer the camera in front of it: not seeing the plate proves nothing.
    # Believed there by a prior alone, the survey still takes it to be elsewhere.
    w = HiddenPlate(kitchen_places(), {"plate-1": at(kitchen_places(), "table")})
    symbols = box_symbols(w.places)
    wm = WorldMemory(symbols, prior=prior)
    if known:
        wm.add_object("plate-1", position=w.positions["plate-1"], spread=0.005)
    else:
        wm.add_object("plate-1", at="table")
    wm.tie_doors(w.articulations())
    backend = PddlBackend(load_domain(DOMAIN), symbols, kb=KnowledgeBase.default(), planner=planner)
    ex = Executive(w, wm, backend, SIGNATURE, settings=ExecutiveSettings(survey=True))
    ex._senses.survey()
    assert (wm.place_of("plate-1") == "table") is known
    assert wm.confirmed("plate-1") is known


class CrowdedTable(ScriptedWorld):
    """A world whose every look at the table has something nearer the camera: it sees nothing."""

    def perceive(self, target: Any = None) -> Perception:
        seen = super().perceive(target)
        here = self._here()
        if here is None or here.name != "table":
            return seen
        views = tuple(View(v.view, v.projection, np.full_like(v.depth, 0.3)) for v in seen.views)
        return Perception((), views, seen.articulations)


@pytest.mark.parametrize("remembered", [True, False])
def test_a_goal_met_only_by_a_place_remembered_from_before_the_task_is_looked_at(
    planner: Planner, remembered: bool
) -> None:
    # The long-term memory puts the plate on the table, where the household has since
    # taken it away to the shelf; no look at the crowded table can tell. Remembered from
    # before the task, the goal does not count until it is seen: the robot looks, lowers
    # the belief and fetches the plate. Put down in this task, the plate counts at once.
    places = kitchen_places()
    w = CrowdedTable(places, {"plate-1": at(places, "shelf")})
    symbols = box_symbols(w.places)
    wm = WorldMemory(symbols, prior=prior)
    wm.add_object("plate-1", position=at(places, "table"), spread=0.005)
    if remembered:
        wm.remembered.add("plate-1")
    wm.tie_doors(w.articulations())
    backend = PddlBackend(load_domain(DOMAIN), symbols, kb=KnowledgeBase.default(), planner=planner)
    ex = Executive(w, wm, backend, SIGNATURE, settings=ExecutiveSettings(survey=False))
    report = ex.run([Goal((SIGNATURE.at, "plate-1", "table"))])
    if remembered:
        assert report.success, report.message
        assert w.truth()["plate-1"] == "table"
        assert [r["object"] for r in ex.log.events("look") if r.get("object")] == ["plate-1"]
    else:
        assert report.success and w.truth()["plate-1"] == "shelf"  # what a belief is worth


def test_the_neighbour_the_world_names_as_in_the_way_is_moved_aside(planner: Planner) -> None:
    # The milk stands 13 cm behind the cup (off the hand's way in the floor plane, so
    # only the world's word tells that the arm would hit it).
    w = world({"cup-1": "shelf", "milk-1": "shelf"}, blocked_by={"cup-1": "milk-1"})
    w.positions["milk-1"] = w.positions["cup-1"] + np.array([0.0, 0.13, 0.0])
    ex = executive(w, planner)
    report = ex.run([Goal(("at", "cup-1", "table"))])
    assert report.success, report.message
    assert w.truth() == {"cup-1": "table", "milk-1": "shelf"}
    picks = [t for t in w.trace if t.startswith("pick")]
    assert picks == ["pick cup-1", "pick milk-1", "pick cup-1"]


def test_a_neighbour_with_no_room_left_on_its_place_is_set_aside_on_the_nearest_open_one(
    planner: Planner,
) -> None:
    w = world(
        {"cup-1": "shelf", "milk-1": "shelf"},
        blocked_by={"cup-1": "milk-1"},
        full=frozenset({"shelf"}),
    )
    w.positions["milk-1"] = w.positions["cup-1"] + np.array([0.0, 0.13, 0.0])
    ex = executive(w, planner)
    report = ex.run([Goal(("at", "cup-1", "table"))])
    assert report.success, report.message
    # The cupboard is nearer but closed: the milk went to the counter, and the robot
    # believes it there.
    assert w.truth() == {"cup-1": "table", "milk-1": "counter"}
    assert ex.memory.place_of("milk-1") == "counter" and ex.memory.confirmed("milk-1")
    # It was to go back once the cup was gone, but the shelf stays full: it stays.
    assert [r["text"] for r in ex.log.events("set-aside")] == [
        "milk-1 goes back to shelf once cup-1 is gone from there",
        "milk-1 stays at counter: shelf has no room for it",
    ]
    assert not ex.log.events("rehome")  # no goal of the task moved


def test_a_neighbour_set_aside_on_another_place_goes_back_once_the_item_is_gone(
    planner: Planner,
) -> None:
    # The shelf takes a putdown only when it holds nothing: with the cup still on it,
    # the milk has no room elsewhere there and is set aside on the counter; once the cup
    # is on the table, there is room again and the milk goes back.
    w = world(
        {"cup-1": "shelf", "milk-1": "shelf"}, blocked_by={"cup-1": "milk-1"}, capacity={"shelf": 1}
    )
    w.positions["milk-1"] = w.positions["cup-1"] + np.array([0.0, 0.13, 0.0])
    ex = executive(w, planner)
    report = ex.run([Goal(("at", "cup-1", "table"))])
    assert report.success, report.message
    assert w.truth() == {"cup-1": "table", "milk-1": "shelf"}
    assert [r["text"] for r in ex.log.events("set-aside")] == [
        "milk-1 goes back to shelf once cup-1 is gone from there"
    ]
    picks = [t for t in w.trace if t.startswith("pick")]
    assert picks[-1] == "pick milk-1" and picks.count("pick milk-1") == 2  # aside, then back


class FixedHomes(PddlBackend):
    """Stow-away with given goals and given other homes (the knowledge base left out)."""

    def __init__(self, *args: Any, goals: tuple[Any, ...], others: dict[str, str], **kw: Any):
        super().__init__(*args, **kw)
        self.fixed = goals
        self.others = others

    def goals(self, task: Any, memory: WorldMemory) -> tuple[Any, ...]:
        return self.fixed

    def homes(self, task: Any, item: str, full: Any, memory: WorldMemory) -> list[tuple[str, str]]:
        home = self.others[item]
        return [] if home in full else [(home, "given")]


def crowded_counter(planner: Planner, goals: tuple[Any, ...]) -> tuple[ScriptedWorld, Executive]:
    """The counter holds one object, the cup is on it; the plate's only other home, the
    fridge, is taken by a pot the robot has seen there."""
    w = world(
        {"cup-1": "counter", "plate-1": "table", "pot-1": "fridge"},
        capacity={"counter": 1},
        sizes={"pot": (0.7, 0.5, 0.2)},
    )
    w.positions["pot-1"] = at(w.places, "fridge")
    return w, fixed_homes(w, planner, goals, {"plate-1": "fridge", "cup-1": "shelf"})


def fixed_homes(
    w: ScriptedWorld, planner: Planner, goals: tuple[Any, ...], others: dict[str, str]
) -> Executive:
    """The executive seeing everything where it is, with given goals and other homes."""
    symbols = box_symbols(w.places)
    wm = WorldMemory(symbols, prior=prior)
    for name, pos in w.positions.items():
        wm.add_object(name, position=pos)
    wm.tie_doors(w.articulations())
    backend = FixedHomes(load_domain(DOMAIN), symbols, planner=planner, goals=goals, others=others)
    return Executive(w, wm, backend, SIGNATURE, rng=np.random.default_rng(3))


def test_a_neighbour_goes_to_its_next_home_to_make_room_for_an_item_with_no_other(
    planner: Planner,
) -> None:
    goals = (Goal(("at", "cup-1", "counter")), Goal(("at", "plate-1", "counter")))
    w, ex = crowded_counter(planner, goals)
    report = ex.run("stow-away")
    assert report.success, report.message
    assert w.truth() == {"cup-1": "shelf", "plate-1": "counter", "pot-1": "fridge"}
    # The fridge was judged full by belief (the pot): the robot never went to try it.
    assert "open fridge-door" not in w.trace
    texts = [r["text"] for r in ex.log.events("rehome")]
    assert texts[0] == "no other home of plate-1 has room (tried fridge)"
    assert (
        texts[1] == "cup-1 goes to shelf instead of counter to make room there for plate-1 (given)"
    )
    # The plate went back to the table first, and waited until the cup had moved.
    picks = [
        s["args"][0] for s in ex.log.events("step") if s["action"] == "pickup" and s["success"]
    ]
    assert picks == ["plate-1", "cup-1", "plate-1"]
    assert [b["place"] for b in ex.log.events("put-back")] == ["table"]


def test_a_neighbour_the_task_has_no_goal_for_gets_one_to_make_room(planner: Planner) -> None:
    w, ex = crowded_counter(planner, (Goal(("at", "plate-1", "counter")),))
    report = ex.run("stow-away")
    assert report.success, report.message
    assert w.truth() == {"cup-1": "shelf", "plate-1": "counter", "pot-1": "fridge"}
    # The cup's new goal is the episode's, and the truth is asked about it too.
    assert report.goals == (Goal(("at", "plate-1", "counter")), Goal(("at", "cup-1", "shelf")))


def test_an_object_searched_for_in_vain_twice_is_looked_for_from_every_stand(
    planner: Planner,
) -> None:
    # The cup is on a second shelf nobody named; the robot believes it on the shelf and,
    # without a survey, searches the places its prior names first.
    places = (*kitchen_places(), scripted_place("shelf2", 10.0, z=1.0))
    w = ScriptedWorld(places, {"cup-1": at(places, "shelf2")})
    symbols = box_symbols(p for p in places if p.name != "shelf2")
    wm = WorldMemory(symbols, prior=prior)
    wm.add_object("cup-1", at="shelf")
    wm.tie_doors(w.articulations())
    backend = PddlBackend(load_domain(DOMAIN), symbols, kb=KnowledgeBase.default(), planner=planner)
    ex = Executive(w, wm, backend, SIGNATURE, rng=np.random.default_rng(3))
    report = ex.run([Goal(("at", "cup-1", "table"))])
    assert report.success, report.message
    assert w.truth()["cup-1"] == "table"
    (again,) = ex.log.events("resurvey")
    assert again["object"] == "cup-1"
    misses = [s for s in ex.log.events("step") if s["reason"] == "not-found"]
    assert len(misses) == ExecutiveSettings().survey_after
    picks = [
        s["args"][1] for s in ex.log.events("step") if s["action"] == "pickup" and s["success"]
    ]
    assert picks == [ELSEWHERE]


@pytest.mark.parametrize(
    ("bounds", "message"),
    [
        ({"max_replans": -1}, "max_replans must be a whole number ≥ 0, got -1"),
        ({"place_attempts": 0}, "place_attempts must be a whole number ≥ 1, got 0"),
        ({"no_progress": 0}, "no_progress must be a whole number ≥ 1, got 0"),
        ({"max_steps": 2.5}, "max_steps must be a whole number ≥ 1, got 2.5"),
        ({"full_after": 0}, "full_after must be a whole number ≥ 1, got 0"),
        ({"survey_after": 0}, "survey_after must be a whole number ≥ 1, got 0"),
        ({"planner_timeout": 0.0}, "planner_timeout must be > 0 s, got 0.0"),
    ],
)
def test_settings_refuse_bounds_out_of_range(bounds: dict[str, Any], message: str) -> None:
    with pytest.raises(InputError) as error:
        ExecutiveSettings(**bounds)
    assert str(error.value) == message and error.value.exit_code == 2


def test_statuses_and_discrepancy_kinds_keep_their_log_values() -> None:
    assert [str(s) for s in EpisodeStatus] == [
        "reached",
        "unsolvable",
        "planner-timeout",
        "planner-error",
        "replan-bound",
        "no-progress",
        "step-bound",
    ]
    assert [str(k) for k in DiscrepancyKind] == [
        "effect",
        "failure",
        "look-ahead",
        "precondition",
        "goal",
    ]


def test_an_object_out_of_place_at_a_full_home_goes_home_before_the_item_is_rehomed(
    planner: Planner,
) -> None:
    # The counter holds one object: a cup, whose home is the shelf. The plate's other
    # home, the fridge, has room; still the cup goes home and the plate to the counter.
    w = world({"cup-1": "counter", "plate-1": "table"}, capacity={"counter": 1})
    goals = (Goal(("at", "plate-1", "counter")),)
    ex = fixed_homes(w, planner, goals, {"plate-1": "fridge", "cup-1": "shelf"})
    report = ex.run("stow-away")
    assert report.success, report.message
    assert w.truth() == {"cup-1": "shelf", "plate-1": "counter"}
    assert not [r for r in ex.log.events("rehome") if r["object"] == "plate-1"]
    waits = ex.log.events("wait")
    assert [(r["object"], r["goal"]) for r in waits] == [("plate-1", "(at cup-1 shelf)")]
    assert "cup-1 is out of place there (given)" in waits[0]["text"]
