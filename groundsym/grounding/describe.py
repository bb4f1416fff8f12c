"""The symbol table as text: symbols with P and margin, unnamed clusters, the matrix."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from groundsym.grounding.assignment import CONFIRM_MARGIN, margins
from groundsym.grounding.binding import table_binding
from groundsym.symbols import SymbolTable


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
    parts: dict[str, list[str]] = {}
    for part in table.merged:
        parts.setdefault(table.root(part), []).append(part)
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
        cid = "+".join([symbol.cluster, *sorted(parts.get(symbol.cluster, []))])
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
