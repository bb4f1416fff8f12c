"""The paper's fridge experiment (Fig. 6 and 7) in a pure numpy simulation.

The objects beer, bread, coffee, cup, dough, juice, milk and pot are put down and later
picked up at uniformly random positions: beer, juice and milk in the fridge's inner volume,
the others on the table top, each placement going to the other place with probability
:data:`SWAP`. Every putdown and its pickup are observed with isotropic noise of
:data:`NOISE` m. Spatial generalization at M = 0.4 m (the paper's M = 400 mm) of the support
locations and the opinion pool over the default knowledge base's eleven locations give
P(fridge | cluster) for the fridge and the table cluster (paper: 0.53 and 0.15).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np

from groundsym.files import atomic_output
from groundsym.grounding import MAX_DEVIATION, bind, kb_functions, kb_rows, query_clusters
from groundsym.knowledge import KnowledgeBase
from groundsym.memory import MemorySettings, SpatialMemory
from groundsym.observation import Observation
from groundsym.region import Box
from groundsym.symbols import SymbolTable

#: The objects kept in the fridge and those kept on the table (paper Fig. 6).
FRIDGE_OBJECTS: Final = ("beer", "juice", "milk")
TABLE_OBJECTS: Final = ("bread", "coffee", "cup", "dough", "pot")
#: Probability that a placement goes to the other place.
SWAP: Final = 0.1
#: Standard deviation (m) of the observed positions.
NOISE: Final = 0.01
#: The fridge's inner volume (0.44 x 0.40 x 0.44 m, two shelves' worth of height) and the
#: table top (0.60 x 0.40 m, object centres 2-8 cm above it), 1.6 m apart; each fits in a
#: sphere of radius < M = 0.4 m around its centre, so each can become one cluster.
FRIDGE: Final = Box(np.array([0.0, 0.0, 0.90]), np.array([0.44, 0.40, 1.34]))
TABLE: Final = Box(np.array([1.80, -0.20, 0.77]), np.array([2.40, 0.20, 0.83]))


@dataclass(frozen=True, slots=True, eq=False)
class FridgeResult:
    """One run: the clusters found and P(fridge | fridge cluster), P(fridge | table cluster)."""

    seed: int
    clusters: int
    p_fridge_in_fridge: float
    p_fridge_on_table: float
    table: SymbolTable
    observations: tuple[Observation, ...]
    fridge_cluster: str
    table_cluster: str


def simulate_fridge(
    rng: np.random.Generator,
    placements: int = 10,
    swap: float = SWAP,
    noise: float = NOISE,
) -> list[Observation]:
    """Return the putdown and pickup observations of the fridge experiment, in time order."""
    if placements < 1:
        raise ValueError(f"placements must be >= 1, got {placements}")
    if not 0.0 <= swap <= 1.0:
        raise ValueError(f"swap must be in [0, 1], got {swap}")
    home = {o: FRIDGE for o in FRIDGE_OBJECTS} | {o: TABLE for o in TABLE_OBJECTS}
    observations = []
    time = 0.0
    for _ in range(placements):
        for obj in (*FRIDGE_OBJECTS, *TABLE_OBJECTS):
            place = home[obj]
            if rng.random() < swap:
                place = TABLE if place is FRIDGE else FRIDGE
            spot = rng.uniform(place.lo, place.hi)
            for action in ("putdown", "pickup"):
                seen = spot + rng.normal(0.0, noise, 3)
                observations.append(
                    Observation.isotropic(obj, seen, noise, action, "experiment", time, obj)
                )
                time += 1.0
    return observations


def run_fridge(
    seed: int,
    *,
    placements: int = 10,
    swap: float = SWAP,
    max_deviation: float = MAX_DEVIATION,
    method: str = "runnalls",
    kb: KnowledgeBase | None = None,
    settings: MemorySettings | None = None,
) -> FridgeResult:
    """Return one run of the fridge experiment from this seed."""
    kb = KnowledgeBase.default() if kb is None else kb
    rng = np.random.default_rng(seed)
    observations = simulate_fridge(rng, placements, swap)
    memory = SpatialMemory(settings)
    memory.add_many(observations)
    clusters = query_clusters(memory, method, max_deviation)
    locations = kb.location_names()
    labels = {label for c in clusters for label in c.members}
    table = bind(clusters, locations, kb_rows(kb, labels, locations), kb_functions(kb, locations))

    def share(cid: str, box: Box) -> float:
        region = table.region(cid)
        inside = box.inside(region.means, 0.05)
        return float(np.sum(region.weights[inside]) / np.sum(region.weights))

    ids = [r.cluster for r in table.regions()]
    in_fridge = max(ids, key=lambda cid: share(cid, FRIDGE))
    on_table = max(ids, key=lambda cid: share(cid, TABLE))
    return FridgeResult(
        seed,
        len(clusters),
        table.matrix[in_fridge]["fridge"],
        table.matrix[on_table]["fridge"],
        table,
        tuple(observations),
        in_fridge,
        on_table,
    )


def run_fridge_many(seeds: Iterable[int], **options: Any) -> list[FridgeResult]:
    """Return a run of the fridge experiment for each seed."""
    return [run_fridge(seed, **options) for seed in seeds]


def summary(values: Sequence[float]) -> tuple[float, float]:
    """Return (mean, sample standard deviation) of values (sd 0 for a single value)."""
    array = np.asarray(values, dtype=np.float64)
    sd = float(array.std(ddof=1)) if len(array) > 1 else 0.0
    return float(array.mean()), sd


def format_fridge(results: Sequence[FridgeResult]) -> str:
    """Return the per-seed lines and the mean ± sd of the fridge experiment as text."""
    lines = ["seed  clusters  P(fridge|fridge cluster)  P(fridge|table cluster)"]
    for r in results:
        lines.append(
            f"{r.seed:<5} {r.clusters:<9} {r.p_fridge_in_fridge:<25.3f} {r.p_fridge_on_table:.3f}"
        )
    fridge = summary([r.p_fridge_in_fridge for r in results])
    table = summary([r.p_fridge_on_table for r in results])
    two = sum(1 for r in results if r.clusters == 2)
    wins = sum(1 for r in results if r.p_fridge_in_fridge > r.p_fridge_on_table)
    lines.append("")
    lines.append(
        f"over {len(results)} seeds: P(fridge | fridge cluster) = {fridge[0]:.3f} ± "
        f"{fridge[1]:.3f}, P(fridge | table cluster) = {table[0]:.3f} ± {table[1]:.3f} "
        "(paper: 0.53 vs 0.15)"
    )
    lines.append(
        f"two clusters in {two}/{len(results)} seeds; fridge cluster more likely the fridge "
        f"in {wins}/{len(results)}"
    )
    return "\n".join(lines)


def plot_fridge(result: FridgeResult, path: str | Path) -> None:
    """Write the Fig. 7 analogue of one run to a PNG: observations, clusters, P(fridge)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse, Rectangle

    from groundsym.plotting import ellipse_shape
    from groundsym.region import MEMBERSHIP_QUANTILE, REGION_TOLERANCE, chi2_quantile

    fig, (top, side) = plt.subplots(1, 2, figsize=(13, 4.5))
    cmap = plt.get_cmap("tab10")
    colours = {obj: cmap(i) for i, obj in enumerate((*FRIDGE_OBJECTS, *TABLE_OBJECTS))}
    means = np.array([o.mean for o in result.observations])
    labels = [o.label for o in result.observations]
    radius = float(np.sqrt(chi2_quantile(MEMBERSHIP_QUANTILE, 3)))
    for ax, (a, b), names in ((top, (0, 1), ("x", "y")), (side, (0, 2), ("x", "z"))):
        for box, name in ((FRIDGE, "fridge volume"), (TABLE, "table top")):
            ax.add_patch(
                Rectangle(
                    (box.lo[a], box.lo[b]),
                    box.hi[a] - box.lo[a],
                    box.hi[b] - box.lo[b],
                    fill=False,
                    edgecolor="0.6",
                    linestyle=":",
                    label=None,
                )
            )
            ax.annotate(name, (box.lo[a], box.hi[b] + 0.02), fontsize=8, color="0.4")
        for obj, colour in colours.items():
            pick = [i for i, label in enumerate(labels) if label == obj]
            ax.scatter(
                means[pick, a],
                means[pick, b],
                s=10,
                color=colour,
                label=obj[:2] if ax is top else None,
            )
        for region in result.table.regions():
            cov = region.cov + REGION_TOLERANCE**2 * np.eye(3)
            sub = cov[np.ix_([a, b], [a, b])]
            width, height, angle = ellipse_shape(sub, radius, floor=1e-12)
            ax.add_patch(
                Ellipse(
                    (region.mean[a], region.mean[b]),
                    width,
                    height,
                    angle=angle,
                    fill=False,
                    edgecolor="k",
                    linewidth=1.5,
                )
            )
            p = result.table.matrix[region.cluster]["fridge"]
            tag = {result.fridge_cluster: "O1", result.table_cluster: "O2"}.get(
                region.cluster, region.cluster
            )
            top_edge = region.mean[b] + radius * float(np.sqrt(sub[1, 1])) + 0.02
            ax.annotate(
                f"{tag}: P(fridge) = {p:.2f}",
                (region.mean[a], top_edge),
                ha="center",
                va="bottom",
                fontsize=9,
                weight="bold",
            )
        ax.set_xlabel(f"{names[0]} (m)")
        ax.set_ylabel(f"{names[1]} (m)")
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.margins(0.15)
        ax.grid(True, linewidth=0.3)
    fig.legend(fontsize=8, loc="lower center", ncol=len(colours), frameon=False)
    top.set_title("top view")
    side.set_title("side view")
    fig.suptitle(
        f"spatial generalization at M = 0.4 m, seed {result.seed}: {result.clusters} clusters"
    )
    try:
        with atomic_output(path, suffix=".png") as temporary:
            fig.savefig(temporary, dpi=100, bbox_inches="tight")
    finally:
        plt.close(fig)
