"""How much does common sense save? Binding accuracy and teacher effort, random and simulated.

**Random kitchens** (``--kitchens``, default 30). Each has 4-6 places drawn from fridge,
table, cupboard, shelf, counter and drawer, in units at random spots of a 6 m x 5 m room
at least 1.5 m apart. Places are stacked as in real kitchens: a drawer is always under a
counter top (0.22-0.35 m below it), a cupboard hangs over the counter in half the
kitchens, a fridge has 2-3 boards, a cupboard 1-2, a shelf 1-2; a table is 0.8-1.6 m
long (more than one cluster at M = 0.4 m). Each place's true volume is the box around
its boards. A household keeps each object class at its homes (:data:`POLICY`, this
benchmark's own placement policy, not drawn from Table I): every placement picks a class
at random, a home by the policy (renormalised over the places the kitchen has), a board
of it and a uniform spot on the board; the putdown and the later pickup are observed with
2 cm noise and say whether the robot had to open a door or drawer (the places of
:data:`DOORS`). Grounding: the default spatial memory, Runnalls reduction at M = 0.4 m
cut into support levels, the default knowledge base restricted to the kitchen's places.

**Simulated kitchens**: ``--generated`` (default 5) kitchens of ``groundsym sim generate
--seed K`` (K = 1, 2, ...) and the shipped kitchen with ``--shipped`` (default 3)
demonstration seeds, whose observations are the simulated robot's own demonstrations
there (``sim.operator.explore``, 6 episodes), the truth the simulator's place volumes.

Printed for each, with no teacher, for three bindings measured in the same run: the
evidence model with its claim rule (groundsym's default), the paper's opinion pool with a
one-to-one assignment (``model="pool"``), and chance (a uniformly random one-to-one
binding of symbols to clusters):

* **correct**: the share of the kitchen's places whose symbol is bound, and bound only to
  clusters of that place;
* **wrong**: the share of bound symbols with a cluster of another place (or of none);
* **abstained**: the share of places whose symbol is bound to nothing;
* **observed**: the share of places that got any observation (the ceiling of every method).

Then, in the random and the simulated kitchens, the answers ("is this cluster the
fridge?") the active grounding loop (:func:`groundsym.grounding.teacher.confirm`, every
cluster asked about) needs to reach a fully correct binding, asking in the order of the
prior against a uniform order. Targets at 100 observations in the random kitchens:
correct ≥ 90 %, wrong ≤ 2 %, uniform / prior ≥ 2.

Run: ``python benchmarks/grounding.py [--kitchens 30] [--generated 5] [--shipped 3] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.common import print_table
from groundsym.grounding import ground, query_clusters
from groundsym.grounding.teacher import OracleTeacher, confirm
from groundsym.knowledge import KnowledgeBase
from groundsym.memory import SpatialMemory
from groundsym.observation import Observation
from groundsym.region import Box
from groundsym.symbols import SymbolTable

if TYPE_CHECKING:
    from groundsym.gaussian import Cluster

PLACES = ("fridge", "table", "cupboard", "shelf", "counter", "drawer")
#: The places the robot has to open a door or a drawer for.
DOORS = frozenset({"fridge", "cupboard", "drawer"})
#: The household's placement policy: class -> home place -> share of its placements.
POLICY = {
    "milk": {"fridge": 0.85, "table": 0.15},
    "juice": {"fridge": 0.8, "table": 0.2},
    "beer": {"fridge": 0.9, "counter": 0.1},
    "meat": {"fridge": 0.9, "counter": 0.1},
    "dough": {"fridge": 0.6, "counter": 0.4},
    "cup": {"cupboard": 0.6, "table": 0.4},
    "cereal": {"cupboard": 0.5, "shelf": 0.3, "table": 0.2},
    "coffee": {"cupboard": 0.6, "counter": 0.4},
    "bread": {"counter": 0.6, "table": 0.2, "cupboard": 0.2},
    "pot": {"counter": 0.5, "cupboard": 0.3, "shelf": 0.2},
    "knife": {"drawer": 0.8, "counter": 0.1, "table": 0.1},
    "wine": {"shelf": 0.7, "fridge": 0.2, "table": 0.1},
}
NOISE = 0.02
COUNTS = (10, 20, 50, 100, 200)
#: Heights (m) above a board where the centres of the objects on it lie.
ON_BOARD = (0.02, 0.13)
METHODS = ("evidence", "pool", "chance")


@dataclass(frozen=True)
class Kitchen:
    """A random kitchen: each place's true volume and the boards objects stand on."""

    places: dict[str, Box]
    boards: dict[str, list[Box]]


def _boards(rng: np.random.Generator, name: str, top: float, over_counter: bool) -> list[float]:
    """Return the board heights (m) of a place (top: the counter's, for a drawer under it)."""
    if name == "fridge":
        picks = rng.choice([0.35, 0.75, 1.15, 1.5], size=int(rng.integers(2, 4)), replace=False)
        return sorted(float(z + rng.uniform(-0.03, 0.03)) for z in picks)
    if name == "table":
        return [float(rng.uniform(0.70, 0.78))]
    if name == "counter":
        return [top]
    if name == "drawer":
        return [top - float(rng.uniform(0.22, 0.35)) - 0.02]
    if name == "cupboard":
        base = 1.45 if over_counter else float(rng.uniform(0.3, 0.5))
        return [base + 0.35 * k for k in range(int(rng.integers(1, 3)))]
    low = float(rng.uniform(1.0, 1.5))  # a shelf: one or two boards
    return [low] if rng.random() < 0.5 else [low - 0.4, low]


#: Footprint ranges (width, depth in m) of each place.
FOOTPRINTS = {
    "fridge": ((0.5, 0.6), (0.45, 0.55)),
    "table": ((0.8, 1.6), (0.6, 0.9)),
    "counter": ((0.8, 1.4), (0.55, 0.65)),
    "drawer": ((0.4, 0.6), (0.4, 0.5)),
    "cupboard": ((0.6, 1.0), (0.3, 0.4)),
    "shelf": ((0.6, 1.2), (0.25, 0.35)),
}


def random_kitchen(rng: np.random.Generator) -> Kitchen:
    """Return a kitchen of 4-6 places in units at least 1.5 m apart, some places stacked."""
    n = int(rng.integers(4, 7))
    names = sorted(rng.choice(PLACES, size=n, replace=False).tolist(), key=PLACES.index)
    if "drawer" in names and "counter" not in names:  # a drawer is under a worktop
        names[names.index("drawer")] = "counter"
        names = sorted(set(names), key=PLACES.index)
    units: list[list[str]] = []
    rest = list(names)
    if "counter" in rest:
        unit = ["counter"] + [p for p in ("drawer",) if p in rest]
        if "cupboard" in rest and rng.random() < 0.5:
            unit.append("cupboard")
        units.append(unit)
        rest = [p for p in rest if p not in unit]
    units += [[p] for p in rest]
    centres: list[np.ndarray] = []
    while len(centres) < len(units):
        spot = rng.uniform([0.6, 0.6], [5.4, 4.4])
        if all(np.linalg.norm(spot - c) >= 1.5 for c in centres):
            centres.append(spot)
    places: dict[str, Box] = {}
    boards: dict[str, list[Box]] = {}
    for unit, centre in zip(units, centres, strict=True):
        top = float(rng.uniform(0.88, 0.95))
        for name in unit:
            (w0, w1), (d0, d1) = FOOTPRINTS[name]
            half = np.array([rng.uniform(w0, w1), rng.uniform(d0, d1)]) / 2
            lo_xy, hi_xy = centre - half, centre + half
            boxes = [
                Box(np.array([*lo_xy, z + ON_BOARD[0]]), np.array([*hi_xy, z + ON_BOARD[1]]))
                for z in _boards(rng, name, top, "counter" in unit)
            ]
            boards[name] = boxes
            low = np.min([b.lo for b in boxes], axis=0) - np.array([0.0, 0.0, ON_BOARD[0]])
            places[name] = Box(low, np.max([b.hi for b in boxes], axis=0))
    return Kitchen(places, boards)


def observe(kitchen: Kitchen, count: int, rng: np.random.Generator) -> list[Observation]:
    """Return count observations (putdown, then pickup, of count/2 placements) by POLICY."""
    household = {
        cls: {p: s for p, s in homes.items() if p in kitchen.places}
        for cls, homes in POLICY.items()
    }
    household = {cls: homes for cls, homes in household.items() if homes}
    classes = sorted(household)
    observations: list[Observation] = []
    time_s = 0.0
    while len(observations) < count:
        cls = classes[int(rng.integers(len(classes)))]
        homes = household[cls]
        names = sorted(homes)
        share = np.array([homes[p] for p in names])
        name = names[int(rng.choice(len(names), p=share / share.sum()))]
        board = kitchen.boards[name][int(rng.integers(len(kitchen.boards[name])))]
        spot = rng.uniform(board.lo, board.hi)
        for action in ("putdown", "pickup"):
            if len(observations) == count:
                break
            seen = spot + rng.normal(0.0, NOISE, 3)
            observations.append(
                Observation.isotropic(
                    cls, seen, NOISE, action, None, time_s, enclosed=name in DOORS
                )
            )
            time_s += 1.0
    return observations


@dataclass(frozen=True)
class Score:
    """One binding scored against the truth (shares of places, of bound symbols)."""

    correct: float
    wrong: float
    abstained: float
    bound: int


def score(
    binding: dict[str, list[str]],
    parts_truth: dict[str, str | None],
    places: Sequence[str],
) -> Score:
    """Score a binding {symbol: its cluster ids} against each cluster's true place."""
    right = sum(
        1 for p in places if binding.get(p) and all(parts_truth[c] == p for c in binding[p])
    )
    wrong = sum(1 for s, ids in binding.items() if any(parts_truth[c] != s for c in ids))
    bound = sum(1 for ids in binding.values() if ids)
    return Score(
        right / len(places),
        wrong / bound if bound else 0.0,
        sum(1 for p in places if not binding.get(p)) / len(places),
        bound,
    )


def table_binding(table: SymbolTable) -> dict[str, list[str]]:
    """Return {symbol: the ids of every cluster it is made of} of a table."""
    return {s.name: [s.cluster, *table.parts(s.cluster)] for s in table.symbols}


def chance_binding(
    ids: Sequence[str], places: Sequence[str], rng: np.random.Generator
) -> dict[str, list[str]]:
    """Return a uniformly random one-to-one binding of symbols to clusters."""
    order = rng.permutation(len(ids))
    return {p: [ids[order[i]]] for i, p in enumerate(places) if i < len(ids)}


def fully_correct(table: SymbolTable, truth: OracleTeacher) -> bool:
    """Return True when every place with a cluster is bound, each symbol rightly."""
    bound = {s.name: truth.truth(s) for s in table.symbols}
    present = {truth.truth(r) for r in table.regions()} - {None}
    return present <= set(bound) and all(t == name for name, t in bound.items())


def bind_all(
    memory: SpatialMemory,
    kb: KnowledgeBase,
    places: Sequence[str],
    oracle: OracleTeacher,
    rng: np.random.Generator,
) -> tuple[dict[str, Score], dict[str, SymbolTable], list[Cluster]]:
    """Return each method's score, the two models' tables, and the memory's clusters."""
    found = query_clusters(memory, "runnalls", 0.4)
    ids = [f"c{i}" for i in range(len(found))]
    truth = {cid: oracle.truth(c) for cid, c in zip(ids, found, strict=True)}
    tables = {
        model: ground(memory, kb, places, max_deviation=0.4, model=model)
        for model in ("evidence", "pool")
    }
    scores = {model: score(table_binding(t), truth, places) for model, t in tables.items()}
    scores["chance"] = score(chance_binding(ids, places, rng), truth, places)
    return scores, tables, found


def cell(values: Sequence[float]) -> str:
    """Return mean ± standard deviation."""
    spread = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
    return f"{np.mean(values):.3f} ± {spread:.3f}"


def pooled_wrong(scores: Sequence[Score]) -> str:
    """Return the share of wrong bindings over all kitchens (wrong / bound)."""
    bound = sum(s.bound for s in scores)
    wrong = sum(round(s.wrong * s.bound) for s in scores)
    return f"{wrong / bound:.3f} ({wrong}/{bound})" if bound else "-"


def print_scores(title: str, rows: dict[object, dict[str, list[Score]]], observed: dict) -> None:
    """Print correct / wrong / abstained per method for each row key."""
    print(title)
    headers = ["observations"]
    for method in METHODS:
        headers += [f"{method} correct", f"{method} wrong", f"{method} abstained"]
    headers.append("observed")
    table = []
    for key, by_method in rows.items():
        line: list[object] = [key]
        for method in METHODS:
            got = by_method[method]
            line += [
                cell([s.correct for s in got]),
                pooled_wrong(got),
                cell([s.abstained for s in got]),
            ]
        line.append(cell(observed[key]))
        table.append(line)
    print_table(headers, table)


def run_random(kitchens: int, seed: int, kb: KnowledgeBase) -> None:
    """Print the accuracy and teacher-effort tables over random kitchens."""
    # separate streams: the kitchens and their observations do not depend on the teachers
    rng = np.random.default_rng([seed, 0])
    asking = np.random.default_rng([seed, 1])
    guessing = np.random.default_rng([seed, 2])
    rows: dict[object, dict[str, list[Score]]] = {n: {m: [] for m in METHODS} for n in COUNTS}
    observed: dict[object, list[float]] = {n: [] for n in COUNTS}
    effort: dict[int, dict[str, list[float]]] = {n: {} for n in COUNTS}
    per_place: dict[str, dict[str, list[float]]] = {}
    for k in range(kitchens):
        kitchen = random_kitchen(rng)
        places = tuple(kitchen.places)
        oracle = OracleTeacher(kitchen.places)
        for count in COUNTS:
            memory = SpatialMemory()
            memory.add_many(observe(kitchen, count, rng))
            scores, tables, found = bind_all(memory, kb, places, oracle, guessing)
            for method, value in scores.items():
                rows[count][method].append(value)
            seen = {oracle.truth(c) for c in found} - {None}
            observed[count].append(len(seen) / len(places))
            if count == 100:
                for model, t in tables.items():
                    binding = table_binding(t)
                    for p in places:
                        right = p in t and oracle.truth(t.get(p)) == p and bool(binding.get(p))
                        per_place.setdefault(p, {}).setdefault(model, []).append(float(right))
            runs = (("prior", "evidence"), ("uniform", "evidence"), ("prior", "pool"))
            for order, model in runs:
                teacher = OracleTeacher(kitchen.places)
                done = confirm(
                    tables[model], teacher, everything=True, order=order, rng=asking, merge=False
                )
                key = f"{order} {model}"
                effort[count].setdefault(key, []).append(float(teacher.questions))
                effort[count].setdefault(f"done {key}", []).append(
                    float(fully_correct(done, oracle))
                )
        print(f"\rrandom kitchens: {k + 1}/{kitchens}", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    print_scores(
        f"binding with no teacher over {kitchens} random kitchens with stacked places, seed {seed}",
        rows,
        observed,
    )
    print()
    print("share of kitchens where each place is bound rightly, 100 observations")
    print_table(
        ["place", "kitchens with it", "evidence", "pool"],
        [
            [p, len(v["evidence"]), f"{np.mean(v['evidence']):.2f}", f"{np.mean(v['pool']):.2f}"]
            for p in PLACES
            if (v := per_place.get(p))
        ],
    )
    print()
    print("teacher answers to reach a fully correct binding (every cluster asked about)")
    print_table(
        [
            "observations",
            "evidence, prior order",
            "evidence, uniform order",
            "uniform / prior",
            "pool, prior order",
            "fully correct (evidence prior / uniform / pool)",
        ],
        [
            [
                n,
                cell(e["prior evidence"]),
                cell(e["uniform evidence"]),
                f"{np.mean(e['uniform evidence']) / np.mean(e['prior evidence']):.2f}",
                cell(e["prior pool"]),
                " / ".join(
                    f"{np.mean(e[f'done {k}']):.2f}"
                    for k in ("prior evidence", "uniform evidence", "prior pool")
                ),
            ]
            for n, e in effort.items()
        ],
    )


def run_simulated(generated: int, shipped: int, seed: int, kb: KnowledgeBase) -> None:
    """Print binding scores and teacher answers from the simulated robot's demonstrations.

    Generated kitchens 1..generated (demonstration seed K in kitchen K) and the shipped
    kitchen with demonstration seeds 0..shipped-1.
    """
    from executive.cli.demo import DEMO_LOCATIONS
    from sim.generate import generate_scene
    from sim.kitchen import Kitchen as SimKitchen
    from sim.operator import explore
    from sim.scene import parse_scene

    guessing = np.random.default_rng([seed, 3])
    asking = np.random.default_rng([seed, 4])
    runs = [(f"generated {k}", k) for k in range(1, generated + 1)]
    runs += [(f"shipped, seed {k}", k) for k in range(shipped)]
    keys = {"generated": "generated kitchens", "shipped": "shipped kitchen"}
    rows: dict[object, dict[str, list[Score]]] = {}
    observed: dict[object, list[float]] = {}
    effort: dict[str, dict[str, list[float]]] = {}
    counts: dict[str, list[int]] = {}
    start = time.perf_counter()
    for done_runs, (name, k) in enumerate(runs, 1):
        key = keys[name.split()[0].rstrip(",")]
        scene = None
        if name.startswith("generated"):
            scene = parse_scene(generate_scene(k), f"generated kitchen {k}")
        with SimKitchen(scene, seed=k) as world:
            observations = explore(world, 6, np.random.default_rng([k, 11]))
            truth_places = dict(world.truth.places)
        memory = SpatialMemory()
        memory.add_many(observations)
        counts.setdefault(key, []).append(sum(1 for o in observations if o.is_support))
        places = [p for p in DEMO_LOCATIONS if p in truth_places]
        oracle = OracleTeacher(truth_places)
        scores, tables, found = bind_all(memory, kb, places, oracle, guessing)
        for method, value in scores.items():
            rows.setdefault(key, {m: [] for m in METHODS})[method].append(value)
        seen = {oracle.truth(c) for c in found} - {None}
        observed.setdefault(key, []).append(len(seen & set(places)) / len(places))
        for order, model in (("prior", "evidence"), ("uniform", "evidence"), ("prior", "pool")):
            teacher = OracleTeacher(truth_places)
            confirm(tables[model], teacher, everything=True, order=order, rng=asking, merge=False)
            effort.setdefault(key, {}).setdefault(f"{order} {model}", []).append(
                float(teacher.questions)
            )
        elapsed = time.perf_counter() - start
        print(
            f"\rsimulated kitchens: {done_runs}/{len(runs)} ({elapsed:.0f} s)",
            end="",
            file=sys.stderr,
        )
    print(file=sys.stderr)
    print(
        f"binding with no teacher from the simulated robot's demonstrations (6 episodes): "
        f"{generated} generated kitchens (groundsym sim generate --seed 1..{generated}), "
        f"the shipped kitchen with {shipped} demonstration seeds (0..{shipped - 1}); "
        + ", ".join(f"{k}: {np.mean(v):.0f} support observations" for k, v in counts.items())
    )
    print_scores("", rows, observed)
    print()
    print("teacher answers to reach a fully correct binding, simulated kitchens")
    print_table(
        ["kitchens", "evidence, prior order", "evidence, uniform order", "uniform / prior",
         "pool, prior order"],
        [
            [
                key,
                cell(e["prior evidence"]),
                cell(e["uniform evidence"]),
                f"{np.mean(e['uniform evidence']) / np.mean(e['prior evidence']):.2f}",
                cell(e["prior pool"]),
            ]
            for key, e in effort.items()
        ],
    )  # fmt: skip


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark from the command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--kitchens", type=int, default=30, help="random kitchens (30)")
    parser.add_argument(
        "--generated", type=int, default=5, help="generated kitchens simulated (5; 0: none)"
    )
    parser.add_argument(
        "--shipped", type=int, default=3, help="demonstration seeds in the shipped kitchen (3)"
    )
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    kb = KnowledgeBase.default()
    if args.kitchens:
        run_random(args.kitchens, args.seed, kb)
    if args.generated or args.shipped:
        print()
        run_simulated(args.generated, args.shipped, args.seed, kb)
    return 0


if __name__ == "__main__":
    sys.exit(main())
