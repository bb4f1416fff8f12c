"""Subcommands of the corpus stage: ``groundsym corpus count`` and ``groundsym corpus show``.

``count`` streams syntactic n-gram files (gzip or plain) and writes a knowledge base;
``show`` prints one (the default: the paper's Table I and II) as tables.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from groundsym.errors import CorpusError
from groundsym.knowledge import KnowledgeBase

#: How many malformed lines are shown on stderr.
SHOWN_MALFORMED = 5


def register(subparsers: Any) -> None:
    """Add this stage's subcommands to the groundsym parser."""
    parser = subparsers.add_parser(
        "corpus",
        help="count prepositional contexts in syntactic n-grams; show a knowledge base",
        description="Common sense from text (paper Section III-B): count pattern (7) in "
        "Google Books syntactic n-gram files into a knowledge base of P_L(loc|obj) "
        "and prepositions, or show a knowledge base.",
    )
    sub = parser.add_subparsers(dest="corpus_command", metavar="SUBCOMMAND")
    parser.set_defaults(handler=lambda args: _help(parser))

    count = sub.add_parser(
        "count",
        help="count syntactic n-gram files into a knowledge base",
        description="Stream syntactic n-gram files (gzip, detected by magic bytes, or plain "
        "text; any set: arcs, biarcs, ...) and write a knowledge base (JSON). Objects and "
        "locations default to those of the default knowledge base.",
    )
    count.add_argument("files", nargs="+", type=Path, metavar="FILE", help="corpus files")
    count.add_argument("--objects", help="comma-separated object names (e.g. milk,juice)")
    count.add_argument("--locations", help="comma-separated location names (e.g. fridge,table)")
    count.add_argument(
        "--synonyms",
        default="",
        help="comma-separated word=symbol pairs giving an object or a location another "
        "surface word (e.g. refrigerator=fridge)",
    )
    count.add_argument(
        "--plurals",
        default="",
        help="comma-separated plural=singular pairs; admits NNS tokens (off by default)",
    )
    count.add_argument("--years", help="count only the year entries in FROM-TO (e.g. 1900-2008)")
    count.add_argument(
        "--check-every-line",
        action="store_true",
        help="parse every line (slower) and count every malformed line; by default only "
        "candidate lines (a word of interest before /NN/ and a /prep/ label) are parsed, and "
        "the knowledge base's malformed_lines counts the malformed ones among them "
        "(malformed_checked says which)",
    )
    count.add_argument("-o", "--output", type=Path, required=True, help="knowledge base to write")
    where = count.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="count on a local Dask cluster of N worker processes (1 to four per CPU, at "
        "most 64; more is refused); the count fails unless every worker runs a first "
        "groundsym task within 60 s",
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="count on a running Dask cluster (tcp://HOST:PORT); a peer that does not answer "
        "as a Dask scheduler within 10 s is refused, and the count fails unless a worker "
        "joins and every worker runs a first groundsym task within 60 s",
    )
    count.add_argument(
        "--no-progress", action="store_true", help="no progress bar even on a terminal"
    )
    count.set_defaults(handler=run_count)

    show = sub.add_parser(
        "show",
        help="print a knowledge base as tables",
        description="Print P_L(loc|obj) and the prepositions of each location.",
    )
    show.add_argument("kb", nargs="?", type=Path, help="knowledge base (default: the shipped one)")
    show.add_argument("--locations", help="restrict L to these comma-separated locations")
    show.set_defaults(handler=run_show)


def _help(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def _names(text: str | None) -> list[str] | None:
    if text is None:
        return None
    return [t.strip() for t in text.split(",") if t.strip()]


def run_count(args: argparse.Namespace) -> int:
    """Count the corpus files into the knowledge base file; return the exit code."""
    from groundsym.corpus.counting import CountSpec, count_files, parse_synonyms, parse_years

    if args.workers is not None:
        from groundsym.corpus.distributed import MAX_LOCAL_WORKERS, ClusterError

        if not 1 <= args.workers <= MAX_LOCAL_WORKERS:
            raise ClusterError(
                f"--workers: expected 1 to {MAX_LOCAL_WORKERS} local workers (four per CPU, "
                f"at most 64), got {args.workers}"
            )
    default = KnowledgeBase.default()
    objects = _names(args.objects)
    names = _names(args.locations)
    locations: Sequence[str] | dict[str, tuple[str, ...]] = (
        names if names is not None else dict(default.locations)
    )
    spec = CountSpec.build(
        objects if objects is not None else list(default.objects),
        locations,
        synonyms=parse_synonyms(args.synonyms),
        plurals=parse_synonyms(args.plurals),
        years=parse_years(args.years) if args.years else None,
        every_line=args.check_every_line,
    )
    paths: list[Path] = list(args.files)
    seen: set[str] = set()
    for path in paths:
        if str(path) in seen:
            raise CorpusError(f"{path}: given twice; each corpus file is counted once")
        seen.add(str(path))
    if args.scheduler is None:
        for path in paths:
            if not path.is_file():
                raise CorpusError(f"{path}: no such corpus file")
    total_bytes = sum(p.stat().st_size for p in paths if p.is_file())
    show_bar = sys.stderr.isatty() and not args.no_progress
    with _progress(total_bytes, show_bar) as advance:
        if args.workers is None and args.scheduler is None:
            tally = count_files(paths, spec, advance)
        else:
            from groundsym.corpus.distributed import connect, count_on_cluster, local_cluster

            sizes = {str(p): (p.stat().st_size if p.is_file() else 0) for p in paths}
            opened = (
                local_cluster(args.workers) if args.scheduler is None else connect(args.scheduler)
            )
            with opened as client:
                tally = count_on_cluster(
                    client, paths, spec, lambda name: advance(sizes.get(name, 0))
                )
    kb = tally.to_knowledge_base(spec)
    kb.save(args.output)
    if tally.malformed:
        print(
            f"groundsym corpus count: warning: skipped {tally.malformed} malformed "
            f"line{'s' if tally.malformed != 1 else ''} among {kb.malformed_checked}; the first:",
            file=sys.stderr,
        )
        for example in tally.examples[:SHOWN_MALFORMED]:
            print(f"  {example}", file=sys.stderr)
    matched = sum(kb.object_totals.values()) if kb.object_totals else 0
    print(
        f"wrote {args.output}: {len(kb.objects)} objects, {len(kb.locations)} locations, "
        f"{tally.lines:,} lines from {len(paths)} file{'s' if len(paths) != 1 else ''} "
        f"({matched:,} object contexts, {tally.malformed} malformed among "
        f"{kb.malformed_checked})"
    )
    return 0


@contextmanager
def _progress(total: int, enabled: bool) -> Iterator[Callable[[int], None]]:
    """Yield a callback advancing a tqdm bar of compressed bytes (a no-op when disabled)."""
    if not enabled:
        yield lambda n: None
        return
    from tqdm import tqdm

    with tqdm(
        total=total, unit="B", unit_scale=True, unit_divisor=1024, desc="counting", file=sys.stderr
    ) as bar:
        yield bar.update


def run_show(args: argparse.Namespace) -> int:
    """Print the knowledge base as tables; return the exit code."""
    kb = KnowledgeBase.default() if args.kb is None else KnowledgeBase.load(args.kb)
    chosen = _names(args.locations) or list(kb.location_names())
    print(render(kb, chosen, "the default knowledge base" if args.kb is None else str(args.kb)))
    return 0


def render(kb: KnowledgeBase, locations: Sequence[str], title: str) -> str:
    """Return the knowledge base as two plain-text tables: P_L(loc|obj) and prepositions."""
    rows = {obj: kb.p_restricted(obj, locations) for obj in kb.objects}
    chosen = list(next(iter(rows.values())))
    head = ["object", *chosen]
    if kb.object_totals is not None:
        head.append("N_obj")
    body = []
    for obj, row in rows.items():
        cells = [obj, *(f"{row[loc]:.4f}" for loc in chosen)]
        if kb.object_totals is not None:
            cells.append(str(kb.object_totals[obj]))
        body.append(cells)
    origin = (
        f"{kb.lines_read:,} lines from {len(kb.sources)} file{'s' if len(kb.sources) != 1 else ''}"
        f", {kb.malformed_lines} malformed among {kb.malformed_checked}"
        if kb.has_counts
        else "a table without counts"
    )
    lines = [f"P_L(location | object) of {title} ({origin})", *_table(head, body), ""]
    prep_rows = []
    for loc in chosen:
        shares = kb.prepositions(loc)
        text = ", ".join(f"{p} {s:.2f}" for p, s in list(shares.items())[:4]) or "-"
        prep_rows.append([loc, kb.function(loc), text])
    lines += ["Prepositions", *_table(["location", "function", "prepositions"], prep_rows)]
    return "\n".join(lines)


def _table(head: Sequence[str], body: Sequence[Sequence[str]]) -> list[str]:
    widths = [max(len(head[i]), *(len(r[i]) for r in body)) for i in range(len(head))]
    out = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)).rstrip()]
    out.append("  ".join("-" * w for w in widths))
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in body]
    return out
