"""How much does common sense save? Binding accuracy and teacher effort in random kitchens.

Each kitchen has 4-6 places drawn from fridge, table, cupboard, shelf, counter and drawer,
each with a true volume (an axis-aligned box) at a random spot of a 6 m x 5 m room, at
least 1.3 m from the others. A household keeps each object class at its own home places
(:data:`POLICY`, this benchmark's own placement policy, not drawn from Table I): every
placement picks a class at random, a home by the policy (renormalised over the places the
kitchen has), and a uniform spot in that home's volume; the putdown and the later pickup
are observed with 2 cm noise. Grounding: the default spatial memory, Runnalls reduction
at M = 0.4 m, the default knowledge base restricted to the kitchen's places.

Printed, against the number of observations (10, 20, 50, 100, 200):

* binding accuracy: the share of the kitchen's symbols bound to the cluster of their true
  place, for the optimal assignment (groundsym), each cluster's argmax (greedy, a symbol may
  be bound twice: all but the most probable count as wrong) and a uniformly random binding
  (chance), all measured in this run; "observed" is the share of places that got any
  observation (the ceiling of every method);
* the margin rule (``groundsym symbols confirm``): how many answers it takes and the
  accuracy it reaches when only bindings with a margin below CONFIRM_MARGIN are asked about;
* teacher effort: the answers ("is this cluster the fridge?") the active grounding loop
  (:func:`groundsym.grounding.teacher.confirm` asking about every cluster) needs to reach a fully
  correct binding, asking in the order of the common-sense prior against a uniform order.

Run: ``/tmp/venv/bin/python benchmarks/grounding.py [--kitchens 30] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.common import print_table
from groundsym.grounding import CONFIRM_MARGIN, bind, kb_functions, kb_rows, query_clusters
from groundsym.grounding.teacher import OracleTeacher, binding_of, confirm
from groundsym.knowledge import KnowledgeBase
from groundsym.memory import SpatialMemory
from groundsym.observation import Observation
from groundsym.region import Box
from groundsym.symbols import SymbolTable

PLACES = ("fridge", "table", "cupboard", "shelf", "counter", "drawer")
#: Size (x, y, z extent in m) and height of the bottom of each place's volume: where the
#: centres of objects resting in or on it can be. Each fits a sphere of radius 0.4 m.
SIZES = {
    "fridge": ((0.44, 0.40, 0.44), 0.90),
    "table": ((0.60, 0.45, 0.06), 0.75),
    "cupboard": ((0.50, 0.30, 0.30), 1.50),
    "shelf": ((0.60, 0.25, 0.06), 1.20),
    "counter": ((0.60, 0.40, 0.06), 0.92),
    "drawer": ((0.40, 0.35, 0.08), 0.70),
}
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


@dataclass(frozen=True)
class Kitchen:
    """A random kitchen: its places' true volumes."""

    places: dict[str, Box]


def random_kitchen(rng: np.random.Generator) -> Kitchen:
    """Return a kitchen of 4-6 places at random spots at least 1.3 m apart."""
    n = int(rng.integers(4, 7))
    names = sorted(rng.choice(PLACES, size=n, replace=False).tolist(), key=PLACES.index)
    centres: list[np.ndarray] = []
    while len(centres) < n:
        spot = rng.uniform([0.5, 0.5], [5.5, 4.5])
        if all(np.linalg.norm(spot - c) >= 1.3 for c in centres):
            centres.append(spot)
    places = {}
    for name, centre in zip(names, centres, strict=True):
        size, bottom = SIZES[name]
        low = np.array([centre[0] - size[0] / 2, centre[1] - size[1] / 2, bottom])
        places[name] = Box(low, low + np.array(size))
    return Kitchen(places)


def observe(kitchen: Kitchen, count: int, rng: np.random.Generator) -> list[Observation]:
    """Return count observations (putdown, then pickup, of count/2 placements) by POLICY."""
    household = {
        cls: {p: s for p, s in homes.items() if p in kitchen.places}
        for cls, homes in POLICY.items()
    }
    household = {cls: homes for cls, homes in household.items() if homes}
    classes = sorted(household)
    observations: list[Observation] = []
    time = 0.0
    while len(observations) < count:
        cls = classes[int(rng.integers(len(classes)))]
        homes = household[cls]
        names = sorted(homes)
        share = np.array([homes[p] for p in names])
        place = kitchen.places[names[int(rng.choice(len(names), p=share / share.sum()))]]
        spot = rng.uniform(place.lo, place.hi)
        for action in ("putdown", "pickup"):
            if len(observations) == count:
                break
            seen = spot + rng.normal(0.0, NOISE, 3)
            observations.append(Observation.isotropic(cls, seen, NOISE, action, None, time))
            time += 1.0
    return observations


def accuracy(binding: dict[str, str], truth: dict[str, str | None], places: Sequence[str]) -> float:
    """Return the share of places whose symbol is bound to the cluster of that place."""
    right = sum(1 for p in places if p in binding and truth.get(binding[p]) == p)
    return right / len(places)


def fully_correct(table: SymbolTable, truth: dict[str, str | None]) -> bool:
    """Return True when every place with a cluster is bound to one of its clusters, rightly."""
    bound = {s.name: s.cluster for s in table.symbols}
    places = {place for place in truth.values() if place is not None}
    return places <= set(bound) and all(truth.get(cid) == name for name, cid in bound.items())


def run(kitchens: int, seed: int) -> None:
    """Print the accuracy and teacher-effort tables over this many kitchens."""
    kb = KnowledgeBase.default()
    # separate streams: the kitchens and their observations do not depend on the teachers
    rng = np.random.default_rng([seed, 0])
    asking = np.random.default_rng([seed, 1])
    guessing = np.random.default_rng([seed, 2])
    results: dict[int, dict[str, list[float]]] = {n: {} for n in COUNTS}
    per_place: dict[str, list[float]] = {}
    for _ in range(kitchens):
        kitchen = random_kitchen(rng)
        places = tuple(kitchen.places)
        oracle = OracleTeacher(kitchen.places)
        for count in COUNTS:
            memory = SpatialMemory()
            memory.add_many(observe(kitchen, count, rng))
            clusters = query_clusters(memory, "runnalls", 0.4)
            labels = {label for c in clusters for label in c.members}
            table = bind(clusters, places, kb_rows(kb, labels, places), kb_functions(kb, places))
            truth = {r.cluster: oracle.truth(r) for r in table.regions()}
            ids = [r.cluster for r in table.regions()]
            row = results[count]

            def add(key: str, value: float, row: dict[str, list[float]] = row) -> None:
                row.setdefault(key, []).append(value)

            add("optimal", accuracy(binding_of(table), truth, places))
            # greedy: every cluster takes its argmax; a symbol taken twice keeps its best
            greedy: dict[str, tuple[float, str]] = {}
            for cid in ids:
                probs = dict(table.matrix[cid])
                name = max(places, key=probs.__getitem__)
                if name not in greedy or probs[name] > greedy[name][0]:
                    greedy[name] = (probs[name], cid)
            add("greedy", accuracy({k: v[1] for k, v in greedy.items()}, truth, places))
            # chance: a uniformly random one-to-one binding of symbols to clusters
            order = guessing.permutation(len(ids))
            chance = {p: ids[order[i]] for i, p in enumerate(places) if i < len(ids)}
            add("chance", accuracy(chance, truth, places))
            add("observed", len({t for t in truth.values() if t}) / len(places))
            add("clusters", float(len(ids)))
            if count == COUNTS[-1]:
                for p in places:
                    right = p in table and truth.get(table.get(p).cluster) == p
                    per_place.setdefault(p, []).append(float(right))
            teacher = OracleTeacher(kitchen.places)
            checked = confirm(table, teacher)  # only bindings below the margin, in prior order
            add("questions margin", float(teacher.questions))
            add("accuracy margin", accuracy(binding_of(checked), truth, places))
            for mode in ("prior", "uniform"):
                teacher = OracleTeacher(kitchen.places)
                done = confirm(table, teacher, everything=True, order=mode, rng=asking, merge=False)
                add(f"questions {mode}", float(teacher.questions))
                add(f"correct {mode}", float(fully_correct(done, truth)))

    def ratio(a: list[float], b: list[float]) -> float:
        return float(np.mean(a)) / float(np.mean(b))

    def cell(values: list[float]) -> str:
        return f"{np.mean(values):.3f} ± {np.std(values, ddof=1):.3f}"

    print(f"binding accuracy over {kitchens} random kitchens (4-6 places), seed {seed}")
    print_table(
        ["observations", "optimal (groundsym)", "greedy argmax", "chance", "observed"],
        [
            [n, cell(r["optimal"]), cell(r["greedy"]), cell(r["chance"]), cell(r["observed"])]
            for n, r in results.items()
        ],
    )
    print()
    print(f"share of kitchens where the prior binds each place rightly, {COUNTS[-1]} observations")
    print_table(
        ["place", "kitchens with it", "bound rightly"],
        [[p, len(per_place[p]), f"{np.mean(per_place[p]):.2f}"] for p in PLACES if p in per_place],
    )
    print()
    print(f"the margin rule: ask only about bindings whose margin is below {CONFIRM_MARGIN}")
    print_table(
        ["observations", "answers", "accuracy before", "accuracy after"],
        [
            [n, cell(r["questions margin"]), cell(r["optimal"]), cell(r["accuracy margin"])]
            for n, r in results.items()
        ],
    )
    print()
    print("teacher answers to reach a fully correct binding (every cluster asked about)")
    print_table(
        [
            "observations",
            "clusters (lower bound)",
            "prior order",
            "uniform order",
            "uniform / prior",
            "fully correct",
        ],
        [
            [
                n,
                cell(r["clusters"]),
                cell(r["questions prior"]),
                cell(r["questions uniform"]),
                f"{ratio(r['questions uniform'], r['questions prior']):.2f}",
                f"{np.mean(r['correct prior']):.2f} / {np.mean(r['correct uniform']):.2f}",
            ]
            for n, r in results.items()
        ],
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark from the command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--kitchens", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    run(args.kitchens, args.seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
