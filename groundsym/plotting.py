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
    axes: tuple[int, int] = (0, 1),
) -> list[Any]:
    """Draw the x–y (top view) sigma-contours of Gaussians on ax; return the patches.

    means (n, 3) and covs (n, 3, 3) in metres / m²; the default draws 2-sigma ellipses.
    With weights, fill opacity grows with the weight (relative to the largest). The
    variances are clipped at floor (m²) first, as in :func:`ellipse_shape`. ``axes``
    picks the two coordinates drawn: (0, 1) the top view, (0, 2) a side view along y.
    """
    from matplotlib.patches import Ellipse

    pick = list(axes)
    m = np.asarray(means, dtype=float).reshape(-1, 3)[:, pick]
    m = np.column_stack([m, np.zeros(len(m))])
    c = np.asarray(covs, dtype=float).reshape(-1, 3, 3)[:, pick][:, :, pick]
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


def _label_boxes_overlap(a: Any, b: Any, pad: float = 2.0) -> bool:
    return not (a.x1 + pad < b.x0 or b.x1 + pad < a.x0 or a.y1 + pad < b.y0 or b.y1 + pad < a.y0)


#: Where a label may go relative to its anchor (offset points), tried in this order.
_LABEL_OFFSETS = [
    (dx, dy)
    for r in (10, 24, 40, 58, 80)
    for dx, dy in ((0, r), (0, -r), (r, 0), (-r, 0), (r, r), (-r, r), (r, -r), (-r, -r))
]


def place_labels(ax: Any, labels: Sequence[tuple[float, float, str, Any]]) -> list[Any]:
    """Annotate (x, y, text, colour) on ax so that no two labels overlap; return the texts.

    Each label tries offsets around its anchor, nearest first, keeping the first whose
    box meets no label placed before it (nor the axes' edge); a label drawn away from its
    anchor gets a thin leader line. The last offset is kept when none is free.
    """
    from matplotlib.text import Text

    figure = ax.figure
    renderer = figure.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    placed: list[Any] = []
    texts = []
    for x, y, text, colour in labels:
        chosen = None
        for dx, dy in _LABEL_OFFSETS:
            note = ax.annotate(
                text,
                (x, y),
                xytext=(dx, dy),
                textcoords="offset points",
                ha="center",
                va="center",
                fontsize=7,
                color=colour,
                weight="bold",
                arrowprops={"arrowstyle": "-", "color": colour, "linewidth": 0.5},
            )
            note.update_positions(renderer)
            box = Text.get_window_extent(note, renderer)  # the text, not its leader line
            inside = (
                box.x0 >= frame.x0 and box.x1 <= frame.x1 and box.y0 >= frame.y0
            ) and box.y1 <= frame.y1
            if inside and not any(_label_boxes_overlap(box, other) for other in placed):
                chosen = note
                placed.append(box)
                break
            note.remove()
        if chosen is None:  # nowhere free: the nearest spot above it
            chosen = ax.annotate(
                text, (x, y), xytext=(0, 10), textcoords="offset points", ha="center",
                fontsize=7, color=colour, weight="bold",
            )  # fmt: skip
            chosen.update_positions(renderer)
            placed.append(Text.get_window_extent(chosen, renderer))
        texts.append(chosen)
    return texts


def _draw_regions(
    ax: Any,
    table: SymbolTable,
    axes: tuple[int, int],
    limit: float,
    highlight: str | None = None,
) -> list[tuple[float, float, str, Any]]:
    """Draw every region of the table on ax in the view axes; return the label anchors."""
    import matplotlib.pyplot as plt

    colours = plt.get_cmap("tab10")
    anchors = []
    for k, region in enumerate(table.regions()):
        named = isinstance(region, LocationSymbol)
        colour: Any = colours(k % 10) if named else "0.45"
        width = 1.5
        if highlight is not None:
            colour, width = ("red", 2.5) if region.cluster == highlight else ("0.6", 1.0)
        draw_ellipses(
            ax, region.means, region.covs, color=colour, linewidth=0.8 * width / 1.5,
            fill=False, marker=None, floor=1e-12, axes=axes,
        )  # fmt: skip
        widened = region.cov + REGION_TOLERANCE**2 * np.eye(3)
        draw_ellipses(
            ax, region.mean[None], widened[None], color=colour, sigma=limit, linewidth=width,
            linestyle="--", fill=False, marker=None, floor=1e-12, axes=axes,
        )  # fmt: skip
        name = region.name if isinstance(region, LocationSymbol) else "?"
        text = f"{name} ({region.cluster}) P={region.probability:.2f}"
        anchors.append((float(region.mean[axes[0]]), float(region.mean[axes[1]]), text, colour))
    return anchors


def _frame_views(top: Any, side: Any, table: SymbolTable) -> None:
    """Set equal-aspect limits around every region on the top and the side view."""
    regions = table.regions()
    if not regions:
        return
    points = np.vstack([r.means for r in regions])
    low, high = points.min(axis=0), points.max(axis=0)
    pad = 0.4 + 0.1 * float(np.max(high - low))
    top.set_xlim(low[0] - pad, high[0] + pad)
    top.set_ylim(low[1] - pad, high[1] + pad)
    side.set_xlim(low[0] - pad, high[0] + pad)
    side.set_ylim(min(0.0, low[2] - 0.2), max(2.0, high[2] + 0.3))
    for ax, (a, b) in ((top, ("x", "y")), (side, ("x", "z (height)"))):
        ax.set_aspect("equal")
        ax.set_xlabel(f"{a} (m)")
        ax.set_ylabel(f"{b} (m)")
        ax.grid(True, linewidth=0.3)


def _save(fig: Any, path: str | Path) -> None:
    import matplotlib.pyplot as plt

    try:
        with atomic_output(path, suffix=".png") as temporary:
            fig.savefig(temporary, dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)


def plot_table(
    table: SymbolTable,
    path: str | Path,
    title: str | None = None,
    quantile: float | None = None,
) -> None:
    """Write a top view (x-y) and a side view (x-z) of the table's regions to a PNG, atomically.

    Each region's components are drawn as 2-sigma ellipses and its merged Gaussian as a
    dashed ellipse at the membership quantile; labels (name, cluster id, P) are placed
    where they overlap no other label, with a leader line to their region. Unnamed
    clusters are grey and labelled "?".
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # the shadow of the 3-D membership ellipsoid: the marginal ellipse at the same radius
    limit = float(np.sqrt(chi2_quantile(quantile or MEMBERSHIP_QUANTILE, 3)))
    fig, (top, side) = plt.subplots(1, 2, figsize=(13, 6))
    _frame_views(top, side, table)
    place_labels(top, _draw_regions(top, table, (0, 1), limit))
    place_labels(side, _draw_regions(side, table, (0, 2), limit))
    top.set_title("top view")
    side.set_title("side view (heights)")
    fig.suptitle(title or "grounded location symbols")
    _save(fig, path)


def plot_question(
    table: SymbolTable,
    cluster: str,
    symbol: str,
    path: str | Path,
    quantile: float | None = None,
) -> None:
    """Write the picture of a teacher's question: the cluster (red) among the others.

    A top and a side view, as :func:`plot_table`, titled "is this the SYMBOL?".
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    limit = float(np.sqrt(chi2_quantile(quantile or MEMBERSHIP_QUANTILE, 3)))
    fig, (top, side) = plt.subplots(1, 2, figsize=(13, 6))
    _frame_views(top, side, table)
    for ax, axes in ((top, (0, 1)), (side, (0, 2))):
        anchors = _draw_regions(ax, table, axes, limit, highlight=cluster)
        place_labels(ax, anchors)
    top.set_title("top view")
    side.set_title("side view (heights)")
    fig.suptitle(f"cluster {cluster} (red): is this the {symbol}?")
    _save(fig, path)
