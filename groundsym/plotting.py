"""Top-view figures of the spatial memory (like the paper's Fig. 2 and 3).

matplotlib is imported inside the functions only (with the Agg backend), so importing
groundsym never loads it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from groundsym.errors import InputError
from groundsym.files import atomic_output
from groundsym.gaussian import Cluster
from groundsym.memory import SpatialMemory
from groundsym.ontology import Ontology
from groundsym.region import MEMBERSHIP_QUANTILE, REGION_TOLERANCE, chi2_quantile
from groundsym.symbols import LocationSymbol, SymbolTable


def ellipse_shape(cov: ArrayLike, scale: float, floor: float = 0.0) -> tuple[float, float, float]:
    """Return (width, height, angle in degrees) of the scale-sigma ellipse of a 2x2 covariance.

    The variances are clipped at floor first (a degenerate covariance draws a flat ellipse).
    """
    values, vectors = np.linalg.eigh(np.asarray(cov, dtype=float))
    values = np.clip(values, floor, None)
    angle = float(np.degrees(np.arctan2(vectors[1, 1], vectors[0, 1])))
    return 2.0 * scale * float(np.sqrt(values[1])), 2.0 * scale * float(np.sqrt(values[0])), angle


def draw_ellipses(
    ax: Any,
    means: ArrayLike,
    covs: ArrayLike,
    weights: ArrayLike | None = None,
    color: Any = "C0",
    label: str | None = None,
    *,
    sigma: float = 2.0,
    linewidth: float = 1.0,
    linestyle: str = "-",
    fill: bool = True,
    marker: str | None = ".",
    floor: float = 0.0,
) -> list[Any]:
    """Draw the x–y (top view) sigma-contours of Gaussians on ax; return the patches.

    means (n, 3) and covs (n, 3, 3) in metres / m²; the default draws 2-sigma ellipses.
    With weights, fill opacity grows with the weight (relative to the largest). The
    variances are clipped at floor (m²) first, as in :func:`ellipse_shape`.
    """
    from matplotlib.patches import Ellipse

    m = np.asarray(means, dtype=float).reshape(-1, 3)
    c = np.asarray(covs, dtype=float).reshape(-1, 3, 3)
    if weights is None:
        share = np.ones(len(m))
    else:
        w = np.asarray(weights, dtype=float).reshape(-1)
        share = w / np.max(w) if len(w) and np.max(w) > 0 else np.ones(len(m))
    patches = []
    for k in range(len(m)):
        width, height, angle = ellipse_shape(c[k, :2, :2], sigma, floor)
        patch = Ellipse(
            (float(m[k, 0]), float(m[k, 1])),
            width=width,
            height=height,
            angle=angle,
            facecolor=color if fill else "none",
            edgecolor=color,
            alpha=None,
            linewidth=linewidth,
            linestyle=linestyle,
            label=label if k == 0 else None,
        )
        if fill:
            patch.set_facecolor((*_rgb(color), 0.08 + 0.32 * float(share[k])))
        ax.add_patch(patch)
        patches.append(patch)
    if marker is not None and len(m):
        ax.plot(m[:, 0], m[:, 1], marker, color=color, markersize=3, linestyle="none")
    return patches


def _rgb(color: Any) -> tuple[float, float, float]:
    from matplotlib.colors import to_rgb

    r, g, b = to_rgb(color)
    return (r, g, b)


def plot_memory(
    memory: SpatialMemory,
    path: str | Path,
    *,
    classes: Sequence[str] | None = None,
    kind: str = "support",
    method: str = "runnalls",
    clusters: int | None = None,
    max_deviation: float | None = None,
    ontology: Ontology | None = None,
    title: str | None = None,
) -> Path:
    """Write a top view of the memory's components (per class) and query clusters; return path.

    Components are filled 2-sigma ellipses coloured by class (opacity by weight); when a
    stop condition is given, the clusters of that query are drawn as thick dashed black
    ellipses labelled with their main members. The file type follows the suffix (.png,
    .pdf, .svg); the file is written atomically.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    target = Path(path)
    labels = memory.resolve(classes, kind, ontology)
    result: list[Cluster] = []
    if clusters is not None or max_deviation is not None:
        result = memory.query(classes, method, clusters, max_deviation, kind, ontology)
    fig, ax = plt.subplots(figsize=(7.0, 6.0), dpi=120)
    try:
        points = []
        for index, label in enumerate(labels):
            mixture = memory.mixture(label, kind)
            if not len(mixture):
                continue
            draw_ellipses(
                ax,
                mixture.means,
                mixture.covs,
                mixture.weights,
                color=f"C{index % 10}",
                label=f"{label} ({len(mixture)})",
                linewidth=0.6,
            )
            points.append(mixture.means[:, :2])
        for number, cluster in enumerate(result, 1):
            draw_ellipses(
                ax,
                cluster.mean[None],
                cluster.cov[None],
                color="black",
                label="clusters" if number == 1 else None,
                linewidth=1.8,
                linestyle="--",
                fill=False,
                marker="x",
            )
            top = sorted(cluster.members.items(), key=lambda kv: -kv[1])[:3]
            text = f"{number}: " + ", ".join(name for name, _ in top)
            ax.annotate(
                text,
                (float(cluster.mean[0]), float(cluster.mean[1])),
                xytext=(6, 6),
                textcoords="offset points",
                fontsize=8,
            )
            spread = 2.0 * np.sqrt(np.clip(np.diag(cluster.cov)[:2], 0.0, None))
            points.append(np.array([cluster.mean[:2] - spread, cluster.mean[:2] + spread]))
        if points:
            xy = np.vstack(points)
            low, high = xy.min(axis=0), xy.max(axis=0)
            pad = np.maximum(0.1 * (high - low), 0.1)
            ax.set_xlim(low[0] - pad[0], high[0] + pad[0])
            ax.set_ylim(low[1] - pad[1], high[1] + pad[1])
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(True, linewidth=0.3, alpha=0.5)
        if title is None:
            title = f"spatial memory, {kind} mixtures (top view, 2σ)"
            if result:
                stop = f"K = {clusters}" if clusters is not None else f"M = {max_deviation} m"
                title += f"\n{method} reduction, {stop}: {len(result)} clusters"
        ax.set_title(title, fontsize=10)
        if labels:
            ax.legend(loc="best", fontsize=8)
        fig.tight_layout()
        suffix = target.suffix.lstrip(".").lower() or "png"
        try:
            with atomic_output(target) as temporary:
                fig.savefig(temporary, format=suffix)
        except ValueError as exc:
            raise InputError(
                f"cannot write a figure of type {suffix!r} ({exc}); use .png, .pdf or .svg"
            ) from None
    finally:
        plt.close(fig)
    return target


def plot_table(
    table: SymbolTable,
    path: str | Path,
    title: str | None = None,
    quantile: float | None = None,
) -> None:
    """Write a top view (x-y) of the table's regions to a PNG at path, atomically.

    Each cluster's components are drawn as 2-sigma ellipses and its merged Gaussian as a
    dashed ellipse at the membership quantile, labelled with its name and P.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # the x-y shadow of the 3-D membership ellipsoid: the marginal ellipse at the same radius
    limit = float(np.sqrt(chi2_quantile(quantile or MEMBERSHIP_QUANTILE, 3)))
    fig, ax = plt.subplots(figsize=(7, 6))
    colours = plt.get_cmap("tab10")
    points = []
    for k, region in enumerate(table.regions()):
        colour = colours(k % 10) if isinstance(region, LocationSymbol) else "0.5"
        draw_ellipses(
            ax,
            region.means,
            region.covs,
            color=colour,
            linewidth=0.8,
            fill=False,
            marker=None,
            floor=1e-12,
        )
        widened = region.cov + REGION_TOLERANCE**2 * np.eye(3)
        draw_ellipses(
            ax,
            region.mean[None],
            widened[None],
            color=colour,
            sigma=limit,
            linewidth=1.5,
            linestyle="--",
            fill=False,
            marker=None,
            floor=1e-12,
        )
        name = region.name if isinstance(region, LocationSymbol) else "(unnamed)"
        top = region.mean[1] + limit * float(np.sqrt(widened[1, 1])) + 0.02
        ax.annotate(
            f"{region.cluster} {name} P={region.probability:.2f} (z {region.mean[2]:.2f} m)",
            (region.mean[0], top),
            ha="center",
            va="bottom",
            fontsize=8,
            color=colour,
            weight="bold",
        )
        points.append(region.means[:, :2])
        points.append(np.array([[region.mean[0], top + 0.15]]))
    if points:
        stacked = np.vstack(points)
        low, high = stacked.min(axis=0), stacked.max(axis=0)
        pad = 0.3 + 0.1 * float(np.max(high - low))
        ax.set_xlim(low[0] - pad, high[0] + pad)
        ax.set_ylim(low[1] - pad, high[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or "grounded location symbols (top view)")
    ax.grid(True, linewidth=0.3)
    try:
        with atomic_output(path, suffix=".png") as temporary:
            fig.savefig(temporary, dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
