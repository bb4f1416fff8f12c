"""Benchmark of the PyBullet kitchen: scene load, a camera frame, and episode speed.

Prints one table: the time to load the default kitchen (layout included), the time of a
320×240 head-camera frame (render + detection, sim.perception), a physics step as the
baseline measured in the same run, and the speed of a scripted five-object set-table
episode headless — simulated seconds (physics at 240 Hz, base travel at 0.5 m/s) per
wall second, against the target of 20× real time.

Run from the repository root: ``python -m benchmarks.sim [--seeds N]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from benchmarks.common import best_time, print_table
from sim import perception as vision
from sim.bullet import p
from sim.kitchen import Kitchen

#: The objects a set-table episode brings to the table.
SET_TABLE = ("cup-1", "plate-1", "bowl-1", "knife-1", "milk-1")


def table_spots(kitchen: Kitchen, rng: np.random.Generator, label: str) -> np.ndarray:
    """Return a free, reachable spot on the table for label (bounded attempts)."""
    box = kitchen.truth.places["table"]
    for _ in range(60):
        x = rng.uniform(box.lo[0] + 0.12, box.hi[0] - 0.12)
        y = rng.uniform(box.lo[1] + 0.08, box.lo[1] + 0.4)
        check = kitchen.check_placement(label, np.array([x, y, box.lo[2] + 0.1]))
        if check.ok and check.position is not None:
            return check.position
    raise RuntimeError(f"no spot on the table for {label}")


def set_table(kitchen: Kitchen, rng: np.random.Generator) -> tuple[int, int]:
    """Run the scripted set-table episode; return (successful actions, actions)."""
    done = total = 0

    def act(outcome_ok: bool) -> None:
        nonlocal done, total
        done += outcome_ok
        total += 1
        kitchen.perceive()  # the executive looks after every step

    truth = kitchen.truth
    doors = {a.stand: a.name for a in kitchen.articulations()}
    for name in SET_TABLE:
        place = truth.place_of(name)
        assert place is not None
        stand = kitchen.stand_for(truth.position(name))
        act(kitchen.move_to(stand).success)
        door = doors.get(stand) if place != stand or place in ("fridge", "cupboard") else None
        if place == "drawer":
            door = "drawer"
        if door is not None:
            act(kitchen.open(door).success)
        act(kitchen.pick_named(name).success)
        if door is not None and kitchen.holding() is None:
            act(kitchen.close(door).success)
        act(kitchen.move_to("table").success)
        if kitchen.holding() is not None:
            label = truth.objects[name].label
            act(kitchen.place(table_spots(kitchen, rng, label)).success)
        if door is not None:
            act(kitchen.move_to(stand).success)
            act(kitchen.close(door).success)
    return done, total


def main() -> None:
    """Measure and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="episodes to time (default 3)")
    args = parser.parse_args()

    load = best_time(lambda: Kitchen(seed=0).shutdown(), repeat=3)

    with Kitchen(seed=0) as kitchen:
        stand = kitchen.pieces["fridge"].stand
        kitchen.move_to("fridge")
        camera = vision.camera_pose_for(stand.position, stand.yaw, kitchen._look_points()[0])
        targets = kitchen._targets()
        rng = np.random.default_rng(0)

        def frame() -> None:
            vision.detect(kitchen.client, vision.render(kitchen.client, camera), targets, rng)

        frame_time = best_time(frame, repeat=5)
        step_time = (
            best_time(
                lambda: [p.stepSimulation(physicsClientId=kitchen.client) for _ in range(240)],
                repeat=3,
            )
            / 240
        )

    speeds, cpu_speeds, walls, sims, success = [], [], [], [], []
    for seed in range(args.seeds):
        with Kitchen(seed=seed) as kitchen:
            start_sim = kitchen.time()
            start, start_cpu = time.perf_counter(), time.process_time()
            done, total = set_table(kitchen, np.random.default_rng(seed))
            wall = time.perf_counter() - start
            cpu = time.process_time() - start_cpu
            sim = kitchen.time() - start_sim
        walls.append(wall)
        sims.append(sim)
        speeds.append(sim / wall)
        cpu_speeds.append(sim / cpu)
        success.append(done / total)

    print_table(
        ["figure", "value", "unit", "baseline / target"],
        [
            ["scene load (default kitchen, layout)", load, "s", ""],
            ["camera frame 320x240 (render + detect)", frame_time * 1000, "ms", ""],
            ["physics step (baseline)", step_time * 1000, "ms", "1 step = 4.17 ms simulated"],
            ["physics alone vs real time", PHYSICS_STEP / step_time, "x", ""],
            [f"set-table episode, sim time (mean of {args.seeds})", statistics.mean(sims), "s", ""],
            ["set-table episode, wall time", statistics.mean(walls), "s", ""],
            ["set-table episode speed vs real time", statistics.mean(speeds), "x", "target >= 20"],
            [
                "  the same per CPU second (load-independent)",
                statistics.mean(cpu_speeds),
                "x",
                "",
            ],
            ["set-table actions that succeeded", statistics.mean(success) * 100, "%", ""],
        ],
    )


PHYSICS_STEP = 1.0 / 240

if __name__ == "__main__":
    main()
