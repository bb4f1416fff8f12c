"""The kitchen implements the World protocol: stands, articulations, actions, checks, truth."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from groundsym.world import FailureReason, Outcome, World
from sim.kitchen import Kitchen
from sim.reach import SLIDE

pytestmark = pytest.mark.physics


@pytest.fixture(scope="module")
def kitchen() -> Iterator[Kitchen]:
    with Kitchen(seed=0) as k:
        yield k


def test_the_kitchen_is_a_world(kitchen: Kitchen) -> None:
    assert isinstance(kitchen, World)
    assert {s.name for s in kitchen.stands()} == {
        "fridge", "counter", "cupboard", "shelf", "shelf2", "table"
    }  # fmt: skip
    assert {(a.name, a.kind, a.stand) for a in kitchen.articulations()} == {
        ("fridge-door", "door", "fridge"),
        ("cupboard-door", "door", "cupboard"),
        ("drawer", "drawer", "counter"),
    }


def test_every_object_starts_in_its_place(kitchen: Kitchen) -> None:
    truth = kitchen.truth
    expected = {o.name: o.place for o in kitchen.scene.objects}
    assert {name: truth.place_of(name) for name in truth.objects} == expected


def test_pick_from_the_fridge_and_put_on_the_table() -> None:
    with Kitchen(seed=1) as k:
        milk = k.truth.position("milk-1")
        assert k.pick("milk", milk).reason == FailureReason.UNREACHABLE  # from the table stand
        assert k.move_to("fridge").success
        closed = k.pick("milk", milk)
        assert closed.reason == FailureReason.CLOSED
        assert closed.message == "cannot pick an object: fridge is closed (fridge-door)"
        assert k.open("fridge-door").success
        picked = k.pick("milk", milk + np.array([0.03, -0.02, 0.01]))  # a believed pose, close
        assert picked.success, picked.message
        assert picked.message == "picked milk-1 from fridge"
        assert k.holding() == "milk-1"
        assert [(o.action, o.object) for o in picked.observations] == [("pickup", "milk-1")]
        assert k.move_to("table").success
        check = k.check_placement("milk", np.array([0.1, -0.35, 0.9]))
        assert check.ok, check.message
        assert check.position is not None
        placed = k.place(check.position)
        assert placed.success, placed.message
        assert placed.position is not None  # observed: within a few σ of where it rests
        assert np.linalg.norm(placed.position - k.truth.position("milk-1")) < 0.03
        assert np.linalg.norm(k.truth.position("milk-1") - check.position) < 0.005
        assert k.truth.place_of("milk-1") == "table"
        assert k.holding() is None
        assert k.time() > 10.0  # two base moves of ~2.6 m at 0.5 m/s


def test_objects_settle_where_they_are(kitchen: Kitchen) -> None:
    before = kitchen.truth
    kitchen.clock.step(240)  # one more simulated second
    after = kitchen.truth
    for name, obj in before.objects.items():
        drift = float(np.linalg.norm(after.objects[name].position - obj.position))
        assert drift < 0.005, f"{name} drifted {drift * 1000:.1f} mm"


@pytest.mark.slow
def test_the_same_seed_lays_the_kitchen_out_the_same_way() -> None:
    with Kitchen(seed=3) as one, Kitchen(seed=3) as two, Kitchen(seed=4) as other:
        first, second, different = one.truth, two.truth, other.truth
    for name, obj in first.objects.items():
        assert np.array_equal(second.objects[name].position, obj.position)
    assert any(
        not np.allclose(different.objects[n].position, o.position, atol=0.01)
        for n, o in first.objects.items()
    )


def test_doors_open_only_from_their_stand(kitchen: Kitchen) -> None:
    assert kitchen.current_stand() == "table"
    outcome = kitchen.open("fridge-door")
    assert outcome.reason == FailureReason.NOT_AT_STAND
    assert outcome.message == (
        "the robot must stand at fridge to open fridge-door (it is at table)"
    )
    assert kitchen.open("oven-door").reason == FailureReason.NOT_FOUND


def test_a_closed_container_refuses_a_put_down(kitchen: Kitchen) -> None:
    inside = kitchen.truth.places["cupboard"].centre
    check = kitchen.check_placement("cup", inside)
    assert not check.ok and check.reason == FailureReason.CLOSED
    assert check.message == "cupboard is closed (cupboard-door)"


def test_the_placement_check_snaps_onto_the_surface(kitchen: Kitchen) -> None:
    table = kitchen.truth.places["table"]
    check = kitchen.check_placement("cup", np.array([0.0, -0.35, table.lo[2] + 0.2]))
    assert check.ok and check.position is not None
    assert check.position[2] == pytest.approx(table.lo[2] + 0.0475, abs=0.003)
    floor = kitchen.check_placement("cup", np.array([0.0, -1.4, 0.3]))
    assert (floor.supported, floor.reason) == (False, FailureReason.NOT_SUPPORTED)
    far = kitchen.check_placement("cup", np.array([0.0, 0.15, table.lo[2] + 0.05]))
    assert far.supported and far.free and not far.reachable
    assert far.reason == FailureReason.UNREACHABLE


def test_the_placement_check_refuses_an_occupied_spot(kitchen: Kitchen) -> None:
    milk = kitchen.truth.position("milk-1")
    check = kitchen.check_placement("juice", milk)
    assert not check.free and check.reason == FailureReason.OCCUPIED


def test_empty_and_full_hands(kitchen: Kitchen) -> None:
    assert kitchen.place(np.array([0.0, -0.35, 0.8])).reason == FailureReason.HAND_EMPTY
    nothing = kitchen.pick("spoon", np.array([0.0, -0.35, 0.8]))
    assert nothing.reason == FailureReason.NOT_FOUND
    assert nothing.message == "nothing to grasp at (0.00, -0.35, 0.80)"
    assert kitchen.pick_named("spoon-1").reason == FailureReason.NOT_FOUND


def test_the_start_up_banner_stays_off_the_terminal(tmp_path: object) -> None:
    import subprocess
    import sys

    code = "from sim.kitchen import Kitchen\nwith Kitchen(seed=0) as k:\n    k.time()\n"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout == "" and done.stderr == ""


def test_sim_render_writes_a_picture(tmp_path: object) -> None:
    from pathlib import Path

    from executive.cli import main

    out = Path(str(tmp_path)) / "kitchen.png"
    assert main(["sim", "render", "-o", str(out), "--width", "160", "--height", "100"]) == 0
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 1000
    assert list(out.parent.iterdir()) == [out]  # nothing left behind


def _table_spot(kitchen: Kitchen, label: str, rng: np.random.Generator) -> np.ndarray:
    box = kitchen.truth.places["table"]
    for _ in range(40):
        x = rng.uniform(box.lo[0] + 0.12, box.hi[0] - 0.12)
        y = rng.uniform(box.lo[1] + 0.08, box.lo[1] + 0.4)
        check = kitchen.check_placement(label, np.array([x, y, box.lo[2] + 0.1]))
        if check.ok and check.position is not None:
            return check.position
    raise AssertionError(f"no spot on the table for {label}")


@pytest.mark.slow
def test_every_action_succeeds_nominally_in_95_percent_of_20_seeds() -> None:
    tally: dict[str, list[bool]] = {}

    def did(kind: str, ok: bool) -> bool:
        tally.setdefault(kind, []).append(ok)
        return ok

    knocks = 0

    def picked(outcome: Outcome) -> bool:
        # A pick refused because the object would knock a neighbour on its way home is
        # an answer, not a failure: the robot moves the neighbour aside first.
        nonlocal knocks
        refused = outcome.reason is FailureReason.COLLISION and "would knock" in outcome.message
        knocks += refused
        return did("pick", outcome.success or refused) and outcome.success

    for seed in range(20):
        rng = np.random.default_rng(seed)
        with Kitchen(seed=seed) as k:
            did("move", k.move_to("fridge").success)
            did("open", k.open("fridge-door").success)
            if picked(k.pick("milk", k.truth.position("milk-1"))):
                did("move", k.move_to("table").success)
                placed = k.place(_table_spot(k, "milk", rng))
                did("place", placed.success and k.truth.place_of("milk-1") == "table")
                did("move", k.move_to("fridge").success)
            did("close", k.close("fridge-door").success and not k.truth.open["fridge-door"])
            did("move", k.move_to("shelf").success)
            if picked(k.pick("cup", k.truth.position("cup-1"))):
                did("move", k.move_to("table").success)
                placed = k.place(_table_spot(k, "cup", rng))
                did("place", placed.success and k.truth.place_of("cup-1") == "table")
    rates = {kind: sum(oks) / len(oks) for kind, oks in tally.items()}
    assert set(rates) == {"move", "open", "pick", "place", "close"}
    assert all(rate >= 0.95 for rate in rates.values()), rates
    assert knocks <= len(tally["pick"]) // 4, knocks


def test_the_camera_does_not_see_into_a_closed_fridge() -> None:
    with Kitchen(seed=0) as k:
        k.move_to("fridge")
        inside = set(k.truth.at("fridge"))
        closed = k.perceive()
        assert not inside & {o.object for o in closed.observations}
        assert closed.views and not closed.covers(k.truth.position(sorted(inside)[0]))
        k.open("fridge-door")
        seen = k.perceive()
        found = {o.object: o for o in seen.observations}
        assert len(inside & set(found)) >= 3
        errors = []
        for name in inside & set(found):
            o = found[name]
            error = o.mean - k.truth.position(name)
            errors.append(float(np.linalg.norm(error)))
            assert float(error @ np.linalg.solve(o.cov, error)) < 16.0  # within 4 σ
            assert o.action == "seen" and o.label == k.truth.objects[name].label
        assert float(np.median(errors)) < 0.03


def test_what_is_in_the_drawer_moves_with_it_and_stays_in_its_place() -> None:
    with Kitchen(seed=0) as k:
        before = k.truth
        assert before.place_of("knife-1") == "drawer"
        k.move_to("counter")
        assert k.open("drawer").success
        after = k.truth
        moved = after.position("knife-1") - before.position("knife-1")
        assert moved[1] == pytest.approx(-0.26, abs=0.005)  # the drawer's travel, outwards
        assert after.place_of("knife-1") == "drawer"
        assert np.allclose(after.places["drawer"].lo, before.places["drawer"].lo, atol=1e-6)


def test_a_knife_deep_in_the_drawer_is_held_by_its_near_end() -> None:
    # Layout seed 15 leaves the knife 6 cm in front of the worktop's edge with the drawer
    # open, its far end under the worktop: grasped at its centre, the hand meets the
    # counter; the robot's pick holds it 4 cm nearer its own end instead.
    with Kitchen(seed=15) as k:
        assert k.move_to("counter").success
        assert k.open("drawer").success
        knife = k.truth.position("knife-1")
        assert knife[1] > 1.33  # the counter's front is at y = 1.40
        reacher = k._placement._reacher
        thing = k._bodies.things["knife-1"]
        centre, quat = k._bodies.pose(thing)
        at_centre, _ = reacher.plan(thing.cls, np.asarray(centre), quat, "counter", thing.body)
        assert at_centre.reason == FailureReason.COLLISION
        assert "counter" in at_centre.message
        picked = k.pick("knife", knife)
        assert picked.success, picked.message
        assert k.holding() == "knife-1"
        held = np.asarray(k._bodies.robot.grasp[0])  # the knife's centre in the hand frame
        assert float(np.linalg.norm(held)) == pytest.approx(SLIDE, abs=0.01)


@pytest.mark.parametrize(("seed", "mode"), [(37, "top"), (60, "front")])
def test_a_loaf_low_under_the_cupboards_top_is_picked_by_a_last_grasp(seed: int, mode: str) -> None:
    # Layout seeds 37 and 60 leave the bread flat on the cupboard's board, under its
    # top: a grasp at its height touches the board's edge and the top is too close above
    # for the usual grasp from the top. The robot's own pick tries the top anyway
    # (seed 37) and then holds it near its top from the front (seed 60).
    with Kitchen(seed=seed) as k:
        assert k.move_to("cupboard").success
        assert k.open("cupboard-door").success
        reacher = k._placement._reacher
        thing = k._bodies.things["bread-1"]
        centre, quat = k._bodies.pose(thing)
        assert reacher.modes(thing.cls, np.asarray(centre)) == ["front"]
        usual, _ = reacher.plan(thing.cls, np.asarray(centre), quat, "cupboard", thing.body)
        assert usual.reason == FailureReason.COLLISION and "cupboard" in usual.message
        last, _ = reacher.plan(
            thing.cls, np.asarray(centre), quat, "cupboard", thing.body, slide=True
        )
        assert last.ok and last.mode == mode, last.message
        picked = k.pick("bread", k.truth.position("bread-1"))
        assert picked.success, picked.message
        assert k.holding() == "bread-1"


def test_gui_without_a_display_is_a_clear_world_error(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: object
) -> None:
    import sys

    from executive.cli import main

    if not sys.platform.startswith("linux"):
        pytest.skip("the DISPLAY check is for X11")
    monkeypatch.delenv("DISPLAY", raising=False)
    assert main(["sim", "render", "--gui", "-o", f"{tmp_path}/k.png"]) == 7
    assert capsys.readouterr().err == (
        "groundsym sim: a window needs a display, but DISPLAY is not set; run headless\n"
    )


def test_a_put_down_may_not_keep_the_hand_from_a_neighbour() -> None:
    with Kitchen(seed=0) as k:
        k.move_to("fridge")
        k.open("fridge-door")
        assert k.pick_named("milk-1").success
        k.move_to("table")
        spot = k.check_placement("milk", np.array([0.0, -0.35, 0.9]))
        assert spot.position is not None and k.place(spot.position).success
        beside = k.check_placement("juice", np.array([0.11, -0.35, 0.9]))
        assert (beside.free, beside.reason) == (False, FailureReason.OCCUPIED)
        assert beside.message == "it would keep the hand from milk-1"
        assert k.check_placement("juice", np.array([0.2, -0.35, 0.9])).ok


def test_a_plate_carried_home_does_not_sweep_its_neighbour_off_the_table() -> None:
    # A plate picked from the table goes home with the hand; with the milk beside it on
    # the robot's side, the swing home that carried the plate through the milk (which
    # then slid 33 cm into the table, out of reach) is planned around it now.
    with Kitchen(seed=1) as k:
        bodies = k._bodies
        plate, milk = bodies.things["plate-1"], bodies.things["milk-1"]
        k.move_to("table")
        bodies.teleport(plate, ((-0.206, -0.318, 0.751 + plate.cls.half_height), (0, 0, 0, 1)))
        bodies.teleport(milk, ((0.046, -0.475, 0.751 + milk.cls.half_height), (0, 0, 0, 1)))
        k.clock.step(50)
        before = bodies.pose(milk)[0]
        k.perceive()
        outcome = k.pick("plate", bodies.pose(plate)[0])
        k.clock.step(100)
        assert outcome.success and k.holding() == "plate-1"
        assert float(np.linalg.norm(bodies.pose(milk)[0] - before)) < 0.01


def test_the_base_steps_along_the_counter_to_reach_its_far_end_and_back() -> None:
    # The counter is 1.2 m long; from its stand in the middle the arm does not reach
    # 0.45 m to the side. The robot's own put-down and pick step the base sideways along
    # the front, and it stands at its stand again afterwards.
    with Kitchen(seed=0) as k:
        assert k.move_to("counter").success
        bowl = k.truth.position("bowl-1")
        assert k.pick("bowl", bowl).success
        far = np.array([-0.25, 1.56, 1.0])  # the counter spans x from -1.3 to -0.1
        truth_check = k.check_placement("bowl", far)  # the stand alone
        assert truth_check.reason == FailureReason.UNREACHABLE, truth_check.message
        mapped = k.check_on_map("bowl", far)
        assert mapped.ok, mapped.message
        assert mapped.message == "reachable from counter, a step to the side"
        assert mapped.position is not None
        travelled = k.clock.travel
        placed = k.place(mapped.position)
        assert placed.success, placed.message
        assert k.truth.place_of("bowl-1") == "counter"
        assert np.linalg.norm(k.truth.position("bowl-1")[:2] - far[:2]) < 0.02
        stand = next(s for s in k.stands() if s.name == "counter")
        assert k._bodies.robot.stand == stand  # back at its stand
        # the step there and back (0.35 m each way at 0.5 m/s) is base travel on the clock
        assert k.clock.travel - travelled == pytest.approx(2 * 0.35 / 0.5, abs=0.01)
        again = k.pick("bowl", k.truth.position("bowl-1"))
        assert again.success, again.message
        assert k._bodies.robot.stand == stand


def test_a_pick_blocked_by_an_object_names_the_object_not_the_furniture() -> None:
    # A milk carton set down 13 cm beside a knife on the table: every way to the knife
    # fails, one grasp meeting the table's edge and another the milk. The world names the
    # milk, which the robot can take away first; the table it cannot.
    with Kitchen(seed=21) as k:
        bodies = k._bodies
        knife, milk = bodies.things["knife-1"], bodies.things["milk-1"]
        bodies.teleport(knife, ((-0.082, -0.392, 0.761), (0.0, 0.0, 0.0, 1.0)))
        bodies.teleport(milk, ((-0.209, -0.430, 0.849), (0.0, 0.0, 0.0, 1.0)))
        k.clock.step(60)
        assert k.move_to("table").success
        k.perceive()  # the world names only what the robot has seen
        blocked = k.pick("knife", k.truth.position("knife-1"))
        assert blocked.reason == FailureReason.COLLISION, blocked.message
        assert blocked.obstacle == "milk-1"
        assert "milk-1" in blocked.message
        bodies.teleport(milk, ((0.4, -0.3, 0.849), (0.0, 0.0, 0.0, 1.0)))
        k.clock.step(60)
        assert k.pick("knife", k.truth.position("knife-1")).success


def test_a_put_down_the_arm_cannot_make_past_an_object_names_the_object() -> None:
    # The milk stands at the front of the fridge's top board; the juice in the hand is
    # to go 12 cm behind it. The arm would hit the milk on its way: the world says so,
    # and names the milk (seen) as the obstacle, as a blocked pick does.
    with Kitchen(seed=0) as k:
        assert k.move_to("fridge").success and k.open("fridge-door").success
        k.perceive()
        assert k.pick("juice", k.truth.position("juice-1")).success
        behind = k.truth.position("milk-1") + np.array([0.0, 0.12, 0.0])
        refused = k.place(behind)
        assert refused.reason == FailureReason.COLLISION, refused.message
        assert refused.obstacle == "milk-1" and "milk-1" in refused.message
        assert k.holding() == "juice-1"
