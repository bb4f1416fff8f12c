"""Time adding observations to a class that holds 200 components.

A class (``cup``) is first given 200 places far apart; then observations arrive at
those places in random order, so each one ages the mixture, is added and merges into
its place's component (γ = 0.999, W_prune = 0.01, D_min = 2): the mixture stays at
200 components. Printed, in observations per second:

* groundsym's in-memory update (lazy aging, one vectorised Mahalanobis pass);
* a straightforward update (age every weight, solve (Σᵢ+Σⱼ) d for every component);
* the SQLite long-term memory with the writes batched in one transaction per call;
* the SQLite long-term memory with one transaction per observation.

Run: ``python -m benchmarks.memory_add`` (``--quick`` for a short run).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import print_table
from groundsym.memory import MemorySettings, SpatialMemory
from groundsym.observation import Observation
from groundsym.store import open_memory

PLACES = 200


def places(seed: int = 0) -> np.ndarray:
    """Return 200 place positions on a 20 x 10 grid, 25 cm apart, at table height."""
    del seed
    x, y = np.meshgrid(np.arange(20) * 0.25, np.arange(10) * 0.25)
    return np.column_stack([x.ravel(), y.ravel(), np.full(PLACES, 0.75)])


def stream(n: int, seed: int) -> list[Observation]:
    """Return n cup observations at the places in random order, 1 cm noise, σ = 2 cm."""
    rng = np.random.default_rng(seed)
    spots = places()
    where = rng.integers(0, PLACES, n)
    means = spots[where] + rng.normal(0, 0.01, (n, 3))
    return [Observation.isotropic("cup", m, 0.02, "putdown", object="cup-1") for m in means]


def prepared(settings: MemorySettings) -> SpatialMemory:
    """Return a memory whose cup mixture holds one component at each of the 200 places."""
    memory = SpatialMemory(settings)
    for spot in places():
        memory.add(Observation.isotropic("cup", spot, 0.02, "putdown", object="cup-1"))
    return memory


def straightforward(observations: list[Observation], settings: MemorySettings) -> int:
    """Run the direct update (eq. 2, 3, 1, 4) on the 200-place mixture; return its size."""
    weights = [1.0] * PLACES
    means = [np.array(p) for p in places()]
    covs = [np.eye(3) * 0.02**2 for _ in range(PLACES)]
    for obs in observations:
        weights = [w * settings.gamma for w in weights]
        keep = [i for i, w in enumerate(weights) if w >= settings.prune_below]
        weights = [weights[i] for i in keep]
        means = [means[i] for i in keep]
        covs = [covs[i] for i in keep]
        weights.append(1.0)
        means.append(obs.mean)
        covs.append(obs.cov)
        k = len(weights) - 1
        while True:
            best = None
            for j in range(len(weights)):
                if j == k:
                    continue
                d = means[k] - means[j]
                dist = float(np.sqrt(d @ np.linalg.solve(covs[k] + covs[j], d)))
                if dist < settings.merge_below and (best is None or dist < best[0]):
                    best = (dist, j)
            if best is None:
                break
            a, b = sorted((k, best[1]))
            w = weights[a] + weights[b]
            m = (weights[a] * means[a] + weights[b] * means[b]) / w
            da, db = means[a] - m, means[b] - m
            covs[a] = (
                weights[a] * (covs[a] + np.outer(da, da))
                + weights[b] * (covs[b] + np.outer(db, db))
            ) / w
            weights[a], means[a] = w, m
            del weights[b], means[b], covs[b]
            k = a
    return len(weights)


def rate(count: int, seconds: float) -> float:
    """Return observations per second."""
    return count / seconds


def main() -> None:
    """Print the add-throughput table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer observations")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    n = 5_000 if args.quick else 50_000
    # γ = 0.999 so that no place goes unvisited long enough to be pruned: the class keeps
    # its 200 components (with the default 0.99 about one place in ten is pruned at a time).
    settings = MemorySettings(gamma=0.999)
    observations = stream(n, seed=1)
    rows = []

    best, best_cpu = np.inf, np.inf
    size = 0
    for _ in range(args.repeat):
        memory = prepared(settings)
        start, cpu = time.perf_counter(), time.process_time()
        memory.add_many(observations)
        best = min(best, time.perf_counter() - start)
        best_cpu = min(best_cpu, time.process_time() - cpu)
        size = len(memory.mixture("cup"))
    memory_rate = rate(n, best)
    rows.append(
        [
            "in memory (SpatialMemory.add)",
            n,
            size,
            f"{memory_rate:,.0f}",
            f"{rate(n, best_cpu):,.0f}",
            "1.0x",
        ]
    )

    few = observations[: max(200, n // 50)]
    start = time.perf_counter()
    size = straightforward(few, settings)
    slow = rate(len(few), time.perf_counter() - start)
    rows.append(
        ["straightforward update", len(few), size, f"{slow:,.0f}", "", f"{slow / memory_rate:.3f}x"]
    )

    for batch in (1_000, 10_000):
        best, best_cpu = np.inf, np.inf
        for _ in range(args.repeat):
            with tempfile.TemporaryDirectory() as folder:
                path = Path(folder) / "m.db"
                with open_memory(path, settings, create=True) as ltm:
                    ltm.add(Observation.isotropic("cup", p, 0.02, "putdown") for p in places())
                    start, cpu = time.perf_counter(), time.process_time()
                    for lo in range(0, n, batch):
                        ltm.add(observations[lo : lo + batch])
                    best = min(best, time.perf_counter() - start)
                    best_cpu = min(best_cpu, time.process_time() - cpu)
                    size = len(ltm.memory.mixture("cup"))
        value = rate(n, best)
        rows.append(
            [
                f"SQLite, {batch:,} per transaction",
                n,
                size,
                f"{value:,.0f}",
                f"{rate(n, best_cpu):,.0f}",
                f"{value / memory_rate:.2f}x",
            ]
        )

    single = observations[:500]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "m.db"
        with open_memory(path, settings, create=True) as ltm:
            ltm.add(Observation.isotropic("cup", p, 0.02, "putdown") for p in places())
            start = time.perf_counter()
            for obs in single:
                ltm.add([obs])
            value = rate(len(single), time.perf_counter() - start)
            size = len(ltm.memory.mixture("cup"))
    rows.append(
        [
            "SQLite, 1 per transaction",
            len(single),
            size,
            f"{value:,.0f}",
            "",
            f"{value / memory_rate:.3f}x",
        ]
    )
    print(f"adding observations to a class holding {PLACES} components (best of {args.repeat})")
    print_table(
        [
            "update",
            "observations",
            "components after",
            "obs/s (wall)",
            "obs/s (CPU)",
            "vs in memory",
        ],
        rows,
    )


if __name__ == "__main__":
    main()
