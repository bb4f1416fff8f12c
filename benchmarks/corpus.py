"""Corpus counting speed: generated syntactic-arcs files against `zcat FILE > /dev/null`.

Generates gzip files in the Google Books syntactic n-gram format (default 4 million lines
each; 1-40 year entries per line; noun-prep-noun, adjective, verb and compound arcs with
determiners), with --candidates (default 5 %) of the lines candidates (the prep shape and a
word of interest), in two vocabularies: random letters (few nouns end like a word of
interest) and English words with their frequencies (the `wordfreq` package, in the
`bench` extra; left out with a message when it is absent), where many nouns end like one
and many lines that are no candidates look like them. Then prints:

1. counting one file of each vocabulary in this process (ISA-L inflate in a thread of its
   own + every line through the compiled fast path + the exact check of the candidates it
   does not take) as a ratio to `zcat FILE > /dev/null` on the same file, measured in the
   same run, alternating the two (target <= 0.75, moonshot <= 0.4); wall and CPU time
   both, since on a shared machine wall time follows the load;
2. the candidate throughput: a plain file of candidate lines only, counted with total
   counts and with --years (lines/s; target >= 500,000 for total counts), and the first
   count of a small file in a new process, which loads the compiled code from its disk
   cache (or compiles it, about 5 s, when there is none yet);
3. counting four random-letter files one after the other in this process, then on a local
   Dask cluster of 1 and of 2 workers (the cluster start-up is shown separately and
   included in "total"). A count keeps two cores busy (inflate and count in two threads),
   so on a two-core machine the cluster cannot beat counting in turn; it pays off with
   more cores or machines.

    python -m benchmarks.corpus [--lines 4000000] [--candidates 0.05] [--files 4]
        [--candidate-lines 200000] [--dir DIR] [--repeat 3] [--skip-cluster]

Files are kept in --dir (default: a temporary directory, removed at the end) and reused
when they already exist with the same parameters. The load average is printed beside
each measurement.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.common import print_table
from groundsym.corpus import CountSpec, count_file
from groundsym.knowledge import KnowledgeBase

LETTERS = np.frombuffer(b"abcdefghijklmnoprstuvwyaeiouaeioulnrst", dtype=np.uint8)
PREPOSITIONS = ["in", "on", "at", "from", "of", "with", "into", "to", "for", "by", "under"]
DETERMINERS = ["the", "a", "his", "this", "an", "their"]
PREP_SHARE = 0.35  # lines of the noun-prep-noun shape
#: Of the lines naming a word of interest, this share names an object (the rest a location).
OBJECT_PART = 5 / 9
CANDIDATES = 0.05  # default share of candidate lines (prep shape and a word of interest)
ENGLISH_WORDS = 40_000  # the most frequent English words the realistic vocabulary draws from


@dataclass(frozen=True, slots=True)
class Vocabulary:
    """The ordinary words of a generated corpus, with the probability of each noun."""

    name: str
    nouns: list[str]
    noun_p: np.ndarray
    adjectives: list[str]
    verbs: list[str]


def random_words(rng: np.random.Generator, n: int) -> list[str]:
    """Return n random lower-case words of 3-11 letters."""
    lengths = rng.integers(3, 12, size=n)
    codes = rng.choice(LETTERS, size=(n, 11))
    return [bytes(codes[i, : lengths[i]]).decode() for i in range(n)]


def random_vocabulary(rng: np.random.Generator) -> Vocabulary:
    """Return random-letter words, all equally likely (few end like a word of interest)."""
    nouns = random_words(rng, 20000)
    return Vocabulary(
        "random letters", nouns, np.full(len(nouns), 1 / len(nouns)),
        random_words(rng, 3000), random_words(rng, 3000),
    )  # fmt: skip


def english_vocabulary(exclude: set[str]) -> Vocabulary | None:
    """Return English words with their frequencies (wordfreq), or None when it is absent.

    The words of interest are left out, so that they occur only where the generator puts
    them and the share of candidate lines is the one asked for.
    """
    try:
        import wordfreq
    except ImportError:
        return None
    words = [
        w
        for w in wordfreq.top_n_list("en", ENGLISH_WORDS)
        if w.isascii() and w.isalpha() and len(w) >= 2 and w not in exclude
    ]
    freq = np.array([wordfreq.word_frequency(w, "en") for w in words])
    # Nouns follow the English frequencies; modifiers and verbs are the 3000 most frequent.
    return Vocabulary("English (wordfreq)", words, freq / freq.sum(), words[:3000], words[:3000])


def year_lists(rng: np.random.Generator, n: int) -> list[tuple[int, str]]:
    """Return n (total, "year,count\\tyear,count...") pairs with 1-40 year entries each."""
    out = []
    for _ in range(n):
        k = int(rng.integers(1, 41))
        years = np.sort(rng.choice(np.arange(1800, 2009), size=k, replace=False))
        counts = rng.zipf(1.6, size=k).clip(1, 5000)
        out.append(
            (
                int(counts.sum()),
                "\t".join(f"{y},{c}" for y, c in zip(years.tolist(), counts.tolist(), strict=True)),
            )
        )
    return out


def generate(
    path: Path,
    lines: int,
    seed: int,
    objects: list[str],
    places: list[str],
    vocab: Vocabulary,
    candidates: float = CANDIDATES,
    prep_share: float = PREP_SHARE,
) -> None:
    """Write a corpus file (gzip at zlib level 6, like the published files, when it ends .gz).

    Lines are noun-prep-noun (share prep_share, half with a determiner), adjective-noun,
    verb-plural and noun-noun compounds; a word of interest stands in the lines at the rate
    that makes ``candidates`` of all lines candidates (prep shape and a word of interest),
    and at the same rate in the other shapes, where it looks like a candidate but the line
    cannot match.
    """
    if not 0 <= candidates <= prep_share:
        raise ValueError(f"expected a candidate share in [0, {prep_share}], got {candidates}")
    rng = np.random.default_rng(seed)
    interest = candidates / prep_share
    nouns = vocab.nouns
    years = year_lists(rng, 20000)
    batch = 100_000
    gz = path.suffix == ".gz"
    compressor = zlib.compressobj(6, zlib.DEFLATED, 31)
    with path.open("wb") as fh:
        for begin in range(0, lines, batch):
            size = min(batch, lines - begin)
            kind = rng.random(size)
            role = rng.random(size)
            first = rng.choice(len(nouns), size, p=vocab.noun_p)
            second = rng.choice(len(nouns), size, p=vocab.noun_p)
            obj = rng.integers(0, len(objects), size)
            place = rng.integers(0, len(places), size)
            prep = rng.integers(0, len(PREPOSITIONS), size)
            det = rng.integers(0, len(DETERMINERS) * 2, size)
            mod = rng.integers(0, len(vocab.adjectives), size)
            yl = rng.integers(0, len(years), size)
            upper = rng.random(size)
            out = []
            for i in range(size):
                a, b = nouns[first[i]], nouns[second[i]]
                r = role[i]
                if r < interest * OBJECT_PART:
                    a = objects[obj[i]]
                    if r < interest * OBJECT_PART / 2:
                        b = places[place[i]]
                elif r < interest:
                    b = places[place[i]]
                if upper[i] < 0.05:
                    a = a.capitalize()
                k = kind[i]
                if k < prep_share:
                    d = det[i]
                    p = PREPOSITIONS[prep[i]]
                    if d < len(DETERMINERS):
                        ngram = (
                            f"{a}/NN/dobj/0 {p}/IN/prep/1 {DETERMINERS[d]}/DT/det/4 {b}/NN/pobj/2"
                        )
                    else:
                        ngram = f"{a}/NN/nsubj/0 {p}/IN/prep/1 {b}/NN/pobj/2"
                    head = a
                elif k < prep_share + (1 - prep_share) * 0.4:
                    ngram = f"{vocab.adjectives[mod[i]]}/JJ/amod/2 {a}/NN/ROOT/0"
                    head = a
                elif k < prep_share + (1 - prep_share) * 0.75:
                    ngram = f"{vocab.verbs[mod[i]]}/VB/ROOT/0 {b}/NNS/dobj/1"
                    head = vocab.verbs[mod[i]]
                else:
                    ngram = f"{a}/NN/nn/2 {b}/NN/ROOT/0"
                    head = b
                total, entries = years[yl[i]]
                out.append(f"{head}\t{ngram}\t{total}\t{entries}\n")
            text = "".join(out).encode()
            fh.write(compressor.compress(text) if gz else text)
        if gz:
            fh.write(compressor.flush())


def zcat_seconds(path: Path) -> tuple[float, float]:
    """Return (wall, CPU) seconds of `zcat FILE > /dev/null`."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with open(os.devnull, "wb") as null:
        start = time.perf_counter()
        subprocess.run(["zcat", str(path)], stdout=null, check=True)
        wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def count_seconds(path: Path, spec: CountSpec) -> tuple[float, float]:
    """Return (wall, CPU) seconds of counting the file in this process."""
    start, cpu = time.perf_counter(), time.process_time()
    count_file(path, spec)
    return time.perf_counter() - start, time.process_time() - cpu


def interleaved(path: Path, spec: CountSpec, repeat: int) -> tuple[list[float], list[float]]:
    """Return the best (wall, CPU) of zcat and of counting, run alternately repeat times.

    Alternating the two keeps a change in the machine's load from favouring either.
    """
    zcat = [math.inf, math.inf]
    ours = [math.inf, math.inf]
    for _ in range(repeat):
        for best, run in (
            (zcat, lambda: zcat_seconds(path)),
            (ours, lambda: count_seconds(path, spec)),
        ):
            wall, cpu = run()
            best[0], best[1] = min(best[0], wall), min(best[1], cpu)
    return zcat, ours


_IMPORT = "from groundsym.corpus import CountSpec, count_file\n"
_COUNT_SMALL = "count_file('tests/data/corpus/arcs-a.txt', CountSpec.build(['milk'], ['fridge']))\n"


def new_process_seconds(code: str) -> float:
    """Return the best wall seconds of three runs of `python -c CODE` from the repository."""
    root = Path(__file__).resolve().parents[1]
    best = math.inf
    for _ in range(3):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], cwd=root, check=True)
        best = min(best, time.perf_counter() - start)
    return best


def cluster_seconds(paths: list[Path], spec: CountSpec, workers: int) -> tuple[float, float, float]:
    """Return (start-up s, counting s, task s) of the files on a local Dask cluster.

    Task s is the sum of the tasks' compute times: task s / counting s is the parallelism
    the machine actually gave (2 at best with 2 idle cores).
    """
    from dask.distributed import get_task_stream

    from groundsym.corpus.distributed import count_on_cluster, local_cluster

    start = time.perf_counter()
    with local_cluster(workers) as client:
        ready = time.perf_counter()
        with get_task_stream(client) as stream:
            count_on_cluster(client, paths, spec)
        done = time.perf_counter()
    busy = sum(
        part["stop"] - part["start"]
        for task in stream.data
        for part in task["startstops"]
        if part["action"] == "compute"
    )
    return ready - start, done - ready, busy


def corpus_file(
    workdir: Path,
    tag: str,
    lines: int,
    seed: int,
    vocab: Vocabulary,
    kb: KnowledgeBase,
    candidates: float,
    prep_share: float = PREP_SHARE,
    suffix: str = ".gz",
) -> Path:
    """Return the path of a generated corpus file, generating it when it does not exist."""
    path = workdir / f"arcs-{tag}-{lines}-{candidates:g}-{seed:02d}{suffix}"
    if not path.exists():
        places = [w for words in kb.locations.values() for w in words]
        start = time.perf_counter()
        generate(path, lines, seed, list(kb.objects), places, vocab, candidates, prep_share)
        print(
            f"generated {path} ({path.stat().st_size / 1e6:.0f} MB) in "
            f"{time.perf_counter() - start:.0f} s",
            file=sys.stderr,
        )
    return path


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its tables; return 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, default=4_000_000, help="lines per file")
    parser.add_argument(
        "--candidates", type=float, default=CANDIDATES, help="share of candidate lines (0-0.35)"
    )
    parser.add_argument(
        "--candidate-lines", type=int, default=200_000, help="lines of the candidates-only file"
    )
    parser.add_argument("--files", type=int, default=4, help="files for the cluster part")
    parser.add_argument("--dir", type=Path, default=None, help="keep the generated files here")
    parser.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    parser.add_argument("--skip-cluster", action="store_true", help="only the one-file part")
    args = parser.parse_args(argv)

    kb = KnowledgeBase.default()
    spec = CountSpec.build(kb.objects, dict(kb.locations))
    interest = set(kb.objects) | {w for words in kb.locations.values() for w in words}
    vocabularies = [("random", random_vocabulary(np.random.default_rng(0)))]
    english = english_vocabulary(interest)
    if english is None:
        print(
            "wordfreq is not installed (pip install -e '.[bench]'): the English-vocabulary "
            "corpus is left out",
            file=sys.stderr,
        )
    else:
        vocabularies.append(("english", english))
    workdir = args.dir or Path(tempfile.mkdtemp(prefix="groundsym-corpus-"))
    workdir.mkdir(parents=True, exist_ok=True)
    try:
        rows = []
        for tag, vocab in vocabularies:
            path = corpus_file(workdir, tag, args.lines, 0, vocab, kb, args.candidates)
            load = os.getloadavg()[0]
            zcat, ours = interleaved(path, spec, args.repeat)
            tally = count_file(path, spec)
            size = f"{tally.lines:,} lines, {path.stat().st_size / 1e6:.0f} MB gz"
            rows.append(
                [
                    f"{vocab.name}: zcat FILE > /dev/null",
                    size,
                    zcat[0],
                    zcat[1],
                    1.0,
                    1.0,
                    f"{load:.2f}",
                    "",
                ]
            )
            rows.append(
                [
                    f"{vocab.name}: groundsym count_file", f"{args.candidates:.0%} candidates",
                    ours[0], ours[1], ours[0] / zcat[0], ours[1] / zcat[1],
                    f"{os.getloadavg()[0]:.2f}", "<= 0.75 (moonshot <= 0.4)",
                ]
            )  # fmt: skip
        print(
            f"one file each, best of {args.repeat}, zcat and counting alternating; "
            f"{os.cpu_count()} CPUs"
        )
        print_table(
            ["measure", "file", "wall s", "CPU s", "wall ratio", "CPU ratio", "load", "target"],
            rows,
        )

        tag, vocab = vocabularies[-1]
        plain = corpus_file(
            workdir, f"{tag}-candidates", args.candidate_lines, 1, vocab, kb, 1.0, 1.0, ".txt"
        )
        load = os.getloadavg()[0]
        best = min(count_seconds(plain, spec)[0] for _ in range(args.repeat))
        years = CountSpec.build(kb.objects, dict(kb.locations), years=(1900, 2008))
        best_years = min(count_seconds(plain, years)[0] for _ in range(args.repeat))
        print()
        print(
            f"candidate lines only ({vocab.name}, plain text, {args.candidate_lines:,} lines); "
            f"best of {args.repeat}; load average {load:.2f}"
        )
        print_table(
            ["count", "wall s", "lines/s", "target"],
            [
                ["total counts", best, f"{args.candidate_lines / best:,.0f}", ">= 500,000"],
                ["--years 1900-2008", best_years, f"{args.candidate_lines / best_years:,.0f}", ""],
            ],
        )
        print()
        print_table(
            ["in a new process", "wall s"],
            [
                ["python -c pass", new_process_seconds("pass")],
                ["import groundsym.corpus", new_process_seconds(_IMPORT)],
                ["import + count a 28-line file (compiled code from the cache)",
                 new_process_seconds(_IMPORT + _COUNT_SMALL)],
            ],
        )  # fmt: skip

        paths = [
            corpus_file(workdir, "random", args.lines, i, vocabularies[0][1], kb, args.candidates)
            for i in range(max(1, args.files))
        ] if not args.skip_cluster else []  # fmt: skip
        if len(paths) > 1:
            start, cpu = time.perf_counter(), time.process_time()
            for path in paths:
                count_file(path, spec)
            serial, serial_cpu = time.perf_counter() - start, time.process_time() - cpu
            up1, run1, busy1 = cluster_seconds(paths, spec, 1)
            up2, run2, busy2 = cluster_seconds(paths, spec, 2)
            print()
            print(
                f"{len(paths)} files: one after the other in this process, and on a local Dask "
                f"cluster; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs"
            )
            print_table(
                ["run", "start-up s", "counting s", "total s", "speed-up (counting)",
                 "speed-up (total)", "parallelism"],
                [
                    ["this process, in turn", 0.0, serial, serial, 1.0, 1.0, serial_cpu / serial],
                    ["1 worker", up1, run1, up1 + run1, serial / run1, serial / (up1 + run1),
                     busy1 / run1],
                    ["2 workers", up2, run2, up2 + run2, serial / run2, serial / (up2 + run2),
                     busy2 / run2],
                ],
            )  # fmt: skip
            print(
                "(speed-ups over counting in turn in this process; parallelism: CPU seconds over "
                "wall seconds in this process, the tasks' compute seconds over the counting "
                "seconds on the cluster. One count already keeps two cores busy, inflating in "
                "a thread of its own, so on two cores two workers cannot count twice as fast.)"
            )
    finally:
        if args.dir is None:
            shutil.rmtree(workdir, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
