"""The symbol table as text: symbols with P and margin, unnamed clusters, the matrix."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from groundsym.grounding.assignment import CONFIRM_MARGIN, margins
from groundsym.grounding.binding import table_binding
from groundsym.symbols import LocationSymbol, Region, SymbolTable

#: Regions whose centres are this close horizontally (m) are one above the other.
_OVER: float = 0.4


def members_text(members: Mapping[str, float], most: int) -> str:
    """Return the heaviest members (at most most) as "label weight, ...", heaviest first."""
    items = sorted(members.items(), key=lambda kv: (-kv[1], kv[0]))
    text = ", ".join(f"{label} {weight:.3g}" for label, weight in items[:most])
    return text + (", ..." if len(items) > most else "")


def describe_table(table: SymbolTable, margin: float = CONFIRM_MARGIN) -> str:
    """Return the table as text: symbols with P and margin, unnamed clusters, the matrix."""
    ids, matrix, binding = table_binding(table)
    index = {cid: i for i, cid in enumerate(ids)}
    margin_of = margins(matrix, binding)
    confirmed = {(a.cluster, a.symbol) for a in table.answers if a.answer}
    lines = ["symbol        cluster  P      margin  function  state      members"]
    for symbol in table.symbols:
        c = index[symbol.cluster]
        value = margin_of.get(c, float("nan"))
        if (symbol.cluster, symbol.name) in confirmed:
            state = "confirmed"
        elif value < margin:
            state = "uncertain"
        else:
            state = "prior"
        cid = "+".join([symbol.cluster, *table.parts(symbol.cluster)])
        lines.append(
            f"{symbol.name:<13} {cid:<8} {symbol.probability:<6.3f} "
            f"{value:<7.3f} {symbol.function:<9} {state:<10} {members_text(symbol.members, 5)}"
        )
    if not table.symbols:
        lines.append("(no symbol bound)")
    for region in table.unnamed:
        row = matrix[index[region.cluster]]
        best = table.locations[int(np.argmax(row))] if len(row) else "-"
        lines.append(
            f"{'(unnamed)':<13} {region.cluster:<8} {region.probability:<6.3f} "
            f"{'-':<7} {'-':<9} {'best ' + best:<10} {members_text(region.members, 5)}"
        )
    unbound = [s for s in table.locations if s not in table]
    if unbound:
        lines.append(f"unbound: {', '.join(unbound)}")
    lines.append("")
    lines.append("P(symbol | cluster):")
    width = max([7, *(len(s) + 1 for s in table.locations)])
    lines.append("cluster " + "".join(f"{s:>{width}}" for s in table.locations))
    for i in sorted(range(len(ids)), key=lambda k: (len(ids[k]), ids[k])):
        lines.append(f"{ids[i]:<8}" + "".join(f"{p:>{width}.3f}" for p in matrix[i]))
    yes = sum(1 for a in table.answers if a.answer)
    lines.append("")
    lines.append(f"teacher: {len(table.answers)} questions answered ({yes} yes)")
    return "\n".join(lines)


def _called(region: Region) -> str:
    if isinstance(region, LocationSymbol):
        return f"the {region.name} ({region.cluster})"
    return f"unnamed cluster {region.cluster}"


def neighbours(region: Region, table: SymbolTable, most: int = 3) -> list[str]:
    """Return how the nearest other regions of the table lie, nearest first (at most most)."""
    found = []
    for other in table.regions():
        if other.cluster == region.cluster:
            continue
        offset = other.mean - region.mean
        across = float(np.hypot(offset[0], offset[1]))
        rise = float(offset[2])
        if across < _OVER:
            where = "under" if rise > 0 else "over"
            text = f"{abs(rise):.2f} m {where} {_called(other)}"
        else:
            height = f", {abs(rise):.2f} m {'lower' if rise > 0 else 'higher'}"
            text = f"{across:.1f} m from {_called(other)}" + (height if abs(rise) > 0.1 else "")
        found.append((float(np.linalg.norm(offset)), text))
    return [text for _, text in sorted(found)[:most]]


def describe_region(region: Region, table: SymbolTable | None = None) -> str:
    """Return what a person needs to answer about a cluster, over a few lines.

    Its id and parts, where it is (centre, height, extent of its components), what it
    holds, whether the robot had to open a door or a drawer to reach it, and (given the
    table) its neighbouring places.
    """
    parts = table.parts(region.cluster) if table is not None else ()
    x, y, z = region.mean.tolist()
    low, high = region.means.min(axis=0), region.means.max(axis=0)
    size = high - low
    name = f"cluster {region.cluster}" + (f" (with {', '.join(parts)})" if parts else "")
    lines = [
        f"{name}: centre x {x:.2f} m, y {y:.2f} m; height {z:.2f} m "
        f"(objects from {low[2]:.2f} to {high[2]:.2f} m); spread {size[0]:.2f} x {size[1]:.2f} m, "
        f"{len(region.weights)} components",
        f"  holds: {members_text(region.members, 6) or 'nothing known'}",
    ]
    if region.known > 0:
        share = min(1.0, region.enclosed / region.known)
        reached = (
            "behind a door or in a drawer"
            if share > 0.5
            else "on an open surface (no door or drawer opened)"
        )
        lines.append(f"  reached: {reached}, {share:.0%} of its observations opened one")
    else:
        lines.append("  reached: not known whether a door or drawer was opened")
    if table is not None:
        near = neighbours(region, table)
        if near:
            lines.append(f"  near: {'; '.join(near)}")
    return "\n".join(lines)
