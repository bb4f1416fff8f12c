"""Time the three mixture reductions (N random 3-D components -> 5 clusters).

Prints, for N = 250, 500, 1000, 2000 components (eight objects spread over a kitchen),
the wall time of each algorithm as implemented in groundsym.reduction (pairwise costs
computed once, vectorised, then only the merged row and column), next to a
straightforward version that recomputes every pair cost at every step (vectorised per
step), measured in this process up to N = 500 and extrapolated beyond with its fitted
growth exponent. Williams' straightforward version evaluates the squared difference of
every candidate reduced mixture afresh, O(N⁵); it is measured at small N and extrapolated.
The baseline runs on the same mixture as groundsym's version (seed 0).

Then, for a maximum deviation M (default 0.05 m) and no K, the Runnalls and West rows:
groundsym's version with its cached cluster radius bounds against the same version
computing the deviation of every candidate merge, both measured in this run on the same
mixture, with the number of deviations each computed and whether the results agree.

Run: ``python -m benchmarks.reduction`` (``--quick`` for a short run; ``--max-deviation M``).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from functools import partial

import numpy as np
from numpy.typing import NDArray

from benchmarks.common import growth_exponent, print_table
from groundsym.gaussian import Cluster
from groundsym.reduction import (
    _run,
    integral_squared_difference,
    kl_divergence,
    reduce_mixture,
    runnalls_cost,
)

Array = NDArray[np.float64]
Mix = tuple[Array, Array, Array]


def kitchen_components(n: int, seed: int = 0) -> Mix:
    """Return n random components around eight object places of a 5 m x 4 m kitchen."""
    rng = np.random.default_rng(seed)
    places = np.array(
        [
            [0.4, 3.6, 1.10],  # fridge shelf
            [0.4, 3.6, 0.50],  # fridge, lower shelf
            [2.5, 2.0, 0.75],  # table
            [3.0, 2.2, 0.75],  # table, other end
            [4.6, 0.4, 0.90],  # counter
            [4.6, 1.5, 1.60],  # cupboard
            [1.5, 0.3, 0.90],  # counter by the sink
            [1.6, 0.3, 0.45],  # drawer
        ]
    )
    means = places[rng.integers(0, len(places), n)] + rng.normal(0, 0.08, (n, 3)) * [1, 1, 0.2]
    sigma = rng.uniform(0.01, 0.05, (n, 3))
    q, _ = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    covs = q @ (sigma[:, :, None] ** 2 * np.swapaxes(q, 1, 2))
    weights = rng.uniform(0.05, 1.0, n)
    return weights, means, 0.5 * (covs + np.swapaxes(covs, 1, 2))


def _merge(groups: list[list[int]], w: Array, m: Array, c: Array, a: int, b: int) -> None:
    total = w[a] + w[b]
    mean = (w[a] * m[a] + w[b] * m[b]) / total
    da, db = m[a] - mean, m[b] - mean
    c[a] = (w[a] * (c[a] + np.outer(da, da)) + w[b] * (c[b] + np.outer(db, db))) / total
    w[a], m[a] = total, mean
    groups[a].extend(groups[b])
    for array in (w, m, c):
        array[b:-1] = array[b + 1 :].copy()
    del groups[b]


def baseline(method: str, mix: Mix, k: int) -> list[list[int]]:
    """Return the groups of a reduction that recomputes every pair cost at every step."""
    w0, m0, c0 = mix
    w, m, c = w0 / w0.sum(), m0.copy(), c0.copy()
    groups = [[i] for i in range(len(w))]
    n = len(w)
    while n > k:
        w, m, c = w[:n], m[:n], c[:n]
        if method == "runnalls":
            cost = runnalls_cost(w[:, None], m[:, None], c[:, None], w[None], m[None], c[None])
            cost[np.arange(n), np.arange(n)] = np.inf
            flat = int(np.argmin(cost))
            i, j = divmod(flat, n)
        elif method == "west":
            kl = np.array([kl_divergence(m[i], c[i], m, c) for i in range(n)])
            i = int(np.argmin(w))
            row = kl[i]
            row[i] = np.inf
            j = int(np.argmin(row))
        else:
            best = (np.inf, 0, 0)
            for i in range(n):
                for j in range(i + 1, n):
                    keep = [x for x in range(n) if x != i and x != j]
                    g = Cluster.from_components(w[[i, j]], m[[i, j]], c[[i, j]], {})
                    isd = integral_squared_difference(
                        w0 / w0.sum(), m0, c0,
                        np.append(w[keep], g.weight), np.vstack([m[keep], g.mean]),
                        np.concatenate([c[keep], g.cov[None]]),
                    )  # fmt: skip
                    if isd < best[0]:
                        best = (isd, i, j)
            _, i, j = best
        a, b = min(i, j), max(i, j)
        _merge(groups, w, m, c, a, b)
        n -= 1
    return [sorted(g) for g in groups]


def fast_groups(method: str, mix: Mix, k: int) -> list[list[int]]:
    """Return the component groups of groundsym's reduction (indices into mix)."""
    means = mix[1]
    out = []
    for cluster in reduce_mixture(*mix, method, clusters=k):
        rows = [int(np.flatnonzero((means == row).all(axis=1))[0]) for row in cluster.means]
        out.append(sorted(rows))
    return out


def _keep(
    out: list[list[list[int]]],
    run: Callable[[str, Mix, int], list[list[int]]],
    method: str,
    mix: Mix,
    k: int,
) -> None:
    out.append(run(method, mix, k))


def _under_limit(
    out: list[list[Cluster]], checks: list[int], mix: Mix, method: str, limit: float, bound: bool
) -> None:
    """Reduce mix under the maximum deviation limit, with or without the radius bounds."""
    out.append(_run(*mix, method, None, limit, None, fast=True, bound=bound, checks=checks))


def timed(run: Callable[[], object], repeat: int) -> tuple[float, float]:
    """Return the best (wall, CPU) times in s of repeat runs (one run if it takes over 5 s).

    The CPU time of this process is shown too: on a machine shared with other jobs, the
    wall time also counts the time the process waited for a core.
    """
    best_wall, best_cpu = np.inf, np.inf
    for attempt in range(max(1, repeat)):
        wall, cpu = time.perf_counter(), time.process_time()
        run()
        best_wall = min(best_wall, time.perf_counter() - wall)
        best_cpu = min(best_cpu, time.process_time() - cpu)
        if attempt == 0 and best_wall > 5.0:
            break
    return best_wall, best_cpu


def limit_rows(sizes: list[int], limit: float, repeat: int) -> list[list[object]]:
    """Return the table rows of Runnalls and West under the maximum deviation limit."""
    rows: list[list[object]] = []
    for method in ("runnalls", "west"):
        for n in sizes[:3]:
            mix = kitchen_components(n)
            measured: dict[bool, tuple[float, float, int, list[list[float]]]] = {}
            for bound in (False, True):
                checks: list[int] = []
                result: list[list[Cluster]] = []
                run = partial(_under_limit, result, checks, mix, method, limit, bound)
                wall, cpu = timed(run, repeat)
                measured[bound] = (wall, cpu, checks[-1], [c.weights.tolist() for c in result[-1]])
            base, ours = measured[False], measured[True]
            rows.append(
                [
                    method, n, len(ours[3]), ours[0], ours[1], ours[2], base[0], base[1], base[2],
                    f"{base[0] / ours[0]:.1f}x",
                    "same result" if ours[3] == base[3] else "DIFFERENT RESULT",
                ]
            )  # fmt: skip
    return rows


def main() -> None:
    """Print the reduction timing table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes, one repeat")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--max-deviation", type=float, default=0.05, help="M in metres")
    parser.add_argument("--skip-k", action="store_true", help="only the M rows")
    args = parser.parse_args()
    sizes = [100, 200] if args.quick else [250, 500, 1000, 2000]
    base_sizes = {"runnalls": sizes[:2], "west": sizes[:2], "williams": [20, 30, 40]}
    fast_limit = {"runnalls": sizes[-1], "west": sizes[-1], "williams": sizes[1]}
    repeat = 1 if args.quick else args.repeat
    k = 5
    rows = []
    for method in () if args.skip_k else ("runnalls", "west", "williams"):
        fast: dict[int, float] = {}
        cpu: dict[int, float] = {}
        for n in sizes:
            if n <= fast_limit[method]:
                run = partial(reduce_mixture, *kitchen_components(n), method, clusters=k)
                fast[n], cpu[n] = timed(run, repeat)
        base: dict[int, float] = {}
        agree = True
        for n in base_sizes[method]:
            mix = kitchen_components(n)
            result: list[list[list[int]]] = []
            base[n], _ = timed(partial(_keep, result, baseline, method, mix, k), 1)
            agree &= result[0] == fast_groups(method, mix, k)
        fit_fast = growth_exponent(list(fast), list(fast.values()))
        fit_base = growth_exponent(list(base), list(base.values()))
        for n in sizes:
            if n in fast:
                t_fast, t_cpu, note = fast[n], f"{cpu[n]:.3f}", ""
            else:
                last = max(fast)
                t_fast, t_cpu, note = fast[last] * (n / last) ** fit_fast, "", " (extrapolated)"
            if n in base:
                t_base, base_note = base[n], ""
            else:
                last = max(base)
                t_base, base_note = base[last] * (n / last) ** fit_base, " (extrapolated)"
            rows.append(
                [
                    method,
                    n,
                    f"{t_fast:.3f}{note}",
                    t_cpu,
                    f"{t_base:.3g}{base_note}",
                    f"{t_base / t_fast:.0f}x",
                ]
            )
        rows.append(
            [
                method,
                "exponent",
                f"{fit_fast:.2f}",
                "",
                f"{fit_base:.2f} (fit on N = {', '.join(map(str, base))})",
                "same result" if agree else "DIFFERENT RESULT",
            ]
        )
    if rows:
        print(
            f"reduction of N components to {k} clusters: times in s, best of {repeat}; load "
            f"average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs"
        )
        print_table(
            [
                "method",
                "N",
                "groundsym wall",
                "groundsym CPU",
                "recompute-all baseline wall",
                "ratio",
            ],
            rows,
        )
        print()
    limit = args.max_deviation
    m_rows = limit_rows(sizes[:3], limit, repeat)
    print(
        f"reduction of N components under a maximum deviation M = {limit} m (no K): times in "
        f"s, best of {repeat}; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs"
    )
    print_table(
        [
            "method", "N", "clusters", "bounds wall", "bounds CPU", "deviations",
            "every-deviation wall", "every-deviation CPU", "deviations", "ratio", "",
        ],
        m_rows,
    )  # fmt: skip


if __name__ == "__main__":
    main()
