"""Teachers and the active grounding loop: confirm a prior binding with few questions.

The common-sense binding is a prior (paper Section IV-B). :func:`confirm` turns it into
certainty by asking a :class:`Teacher` "is this cluster the counter?": the clusters whose
binding is uncertain (margin below :data:`groundsym.grounding.CONFIRM_MARGIN`), and the
unnamed clusters when some symbol of L is still unbound. With ``order="prior"`` the
clusters are visited most certain first (largest margin), so that confirmed symbols leave
the candidates of the harder ones, and each cluster is asked about its symbols in the order
of the best joint binding with that pair forced — the assignment's own choice first, then
its runners-up; ``order="uniform"`` asks in a random order instead (the baseline that shows
what the prior saves). A "yes" binds the pair for good, a "no" forbids it; the final binding
is the optimal assignment under these constraints, and every answer is recorded in the
table (``symbols.json``'s ``teacher`` record). A cluster may also be asked whether it is
another part of its most probable symbol when that symbol is bound elsewhere (a tall
fridge's shelves can fall into separate clusters); after the candidates with evidence,
since places are mostly one cluster. A yes merges it into that symbol's region.

A :class:`TerminalTeacher` asks a person; an :class:`OracleTeacher` answers from
ground-truth regions (axis-aligned boxes), as a simulator can.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final, Protocol, TextIO

import numpy as np

from groundsym.errors import InputError, SourceError
from groundsym.files import decode_text, parse_json
from groundsym.gaussian import Cluster
from groundsym.grounding.assignment import CONFIRM_MARGIN, PART_REACH, decide, margins
from groundsym.grounding.binding import bind_matrix, table_clusters, table_matrix, uncertain
from groundsym.grounding.describe import describe_region
from groundsym.region import Box
from groundsym.symbols import Answer, Region, SymbolTable

#: The orders in which :func:`confirm` can ask about a cluster's candidate symbols.
ORDERS: Final = ("prior", "uniform")
#: Default slack (m) by which an :class:`OracleTeacher` widens each ground-truth box: the
#: perceived centre of an object may sit just outside the volume it is in.
ORACLE_SLACK: Final = 0.05


class TeacherError(InputError):
    """A teacher could not answer (end of input, bad ground-truth file)."""


class TeacherStoppedError(TeacherError):
    """The teacher stopped answering part way; ``table`` holds the answers given before."""

    def __init__(self, reason: str, table: SymbolTable, given: int, interrupted: bool) -> None:
        super().__init__(reason)
        self.table = table
        self.given = given
        self.interrupted = interrupted


class GroundTruthError(SourceError):
    """A ground-truth regions file is not valid JSON or not a map of boxes."""


class Teacher(Protocol):
    """Something that answers "is this cluster the SYMBOL?"."""

    def ask(self, region: Region, symbol: str) -> bool:
        """Return True when the cluster's region is the place symbol names."""
        ...


class TerminalTeacher:
    """A person at the terminal: shows the cluster, asks "is this cluster the X? [y/n]".

    Given the ``table`` the cluster comes from, it shows where the cluster is, what it
    holds, how it was reached and its neighbouring places
    (:func:`~groundsym.grounding.describe.describe_region`); with ``pictures`` (a folder)
    also a PNG per question, the cluster in red among the others from the top and the
    side (:func:`groundsym.plotting.plot_question`), and, given a ``camera`` (region,
    path) that draws what a camera sees there (the simulator's), that picture beside it.
    """

    def __init__(
        self,
        stdin: TextIO | None = None,
        stdout: TextIO | None = None,
        table: SymbolTable | None = None,
        pictures: str | Path | None = None,
        camera: Callable[[Region, Path], object] | None = None,
    ) -> None:
        self.stdin = stdin if stdin is not None else sys.stdin
        self.stdout = stdout if stdout is not None else sys.stdout
        self.table = table
        self.pictures = None if pictures is None else Path(pictures)
        self.camera = camera
        self.questions = 0

    def ask(self, region: Region, symbol: str) -> bool:
        """Return the person's answer, asking again until it is y(es) or n(o)."""
        self.questions += 1
        print(describe_region(region, self.table), file=self.stdout)
        if self.pictures is not None and self.table is not None:
            from groundsym.plotting import plot_question

            stem = f"question-{self.questions:02d}-{region.cluster}-{symbol}"
            picture = self.pictures / f"{stem}.png"
            plot_question(self.table, region.cluster, symbol, picture)
            print(f"  picture: {picture}", file=self.stdout)
            if self.camera is not None:
                view = self.pictures / f"{stem}-camera.png"
                self.camera(region, view)
                print(f"  camera view: {view}", file=self.stdout)
        while True:
            print(f"is this cluster the {symbol}? [y/n] ", end="", file=self.stdout, flush=True)
            line = self.stdin.readline()
            if not line:
                raise TeacherError(
                    f"no answer to 'is this cluster the {symbol}?' (end of input); "
                    "answer y or n, or let a scripted teacher answer from a ground-truth file"
                )
            reply = line.strip().lower()
            if reply in ("y", "yes"):
                return True
            if reply in ("n", "no"):
                return False
            print("please answer y or n", file=self.stdout)


@dataclass
class OracleTeacher:
    """A scripted teacher answering from ground-truth places: name -> true box.

    A cluster is a place when most of its weight (its components' means) lies in that
    place's box widened by ``slack``. Counts its questions in ``questions``.
    """

    places: Mapping[str, Box]
    slack: float = ORACLE_SLACK
    questions: int = field(default=0)

    def truth(self, region: Region | Cluster) -> str | None:
        """Return the place holding most of the region's (or cluster's) weight, or None."""
        best, share = None, 0.5
        total = float(np.sum(region.weights))
        for name, box in self.places.items():
            inside = float(np.sum(region.weights[box.inside(region.means, self.slack)]))
            if inside / total > share:
                best, share = name, inside / total
        return best

    def ask(self, region: Region, symbol: str) -> bool:
        """Return True when the region lies in the true place called symbol."""
        self.questions += 1
        return self.truth(region) == symbol

    def check_names(self, locations: Iterable[str], path: str | Path | None = None) -> None:
        """Raise GroundTruthError when none of the places is a location of L.

        Such an oracle would answer no to every question and forbid every binding: it is
        the ground truth of another kitchen, or its places are spelt otherwise.
        """
        known = sorted(set(locations))
        if not set(self.places) & set(known):
            shown = ", ".join(sorted(self.places)[:10])
            raise GroundTruthError(
                f"none of the ground-truth places ({shown}) is a location of the symbols "
                f"({', '.join(known) or 'none'}): give the places of this kitchen, named as "
                "its locations",
                path,
            )

    @classmethod
    def load(cls, path: str | Path, slack: float = ORACLE_SLACK) -> OracleTeacher:
        """Return the oracle of a JSON file {"fridge": {"min": [x,y,z], "max": [x,y,z]}, ...}."""
        file = Path(path)
        try:
            data = file.read_bytes()
        except OSError as exc:
            raise GroundTruthError(
                f"cannot read the ground-truth regions: {exc.strerror}", file
            ) from None
        text = decode_text(data, file, GroundTruthError, "a JSON file of places")
        return cls(places_from_json(parse_json(text, file, GroundTruthError), file), slack)


def places_from_json(data: Any, path: str | Path | None = None) -> dict[str, Box]:
    """Return the boxes of {"name": {"min": [...], "max": [...]}} (or {"places": {...}}).

    ``"lo"`` and ``"hi"`` may stand for ``"min"`` and ``"max"``.
    """
    if isinstance(data, dict) and isinstance(data.get("places"), dict):
        data = data["places"]
    if not isinstance(data, dict) or not data:
        raise GroundTruthError(
            'expected a JSON object of places {"fridge": {"min": [x, y, z], '
            '"max": [x, y, z]}, ...}',
            path,
        )
    places = {}
    for name, entry in data.items():
        keys = ("min", "max") if isinstance(entry, dict) and "min" in entry else ("lo", "hi")
        if not isinstance(entry, dict) or not set(keys) <= set(entry):
            raise GroundTruthError(
                f'expected place {name!r} to be {{"min": [x, y, z], "max": [x, y, z]}}', path
            )
        try:
            places[str(name)] = Box(np.asarray(entry[keys[0]]), np.asarray(entry[keys[1]]))
        except (ValueError, TypeError) as exc:
            raise GroundTruthError(f"place {name!r}: {exc}", path) from None
    return places


def confirm(
    table: SymbolTable,
    teacher: Teacher,
    *,
    margin: float = CONFIRM_MARGIN,
    order: str = "prior",
    rng: np.random.Generator | None = None,
    everything: bool = False,
    max_questions: int | None = None,
    merge: bool = True,
) -> SymbolTable:
    """Return the table after asking the teacher about its uncertain clusters.

    ``everything`` asks about every cluster; ``max_questions`` bounds the number of new
    questions. ``order`` is "prior" or "uniform" (random, from rng). With ``merge`` a
    cluster is also asked about the symbols already bound to other clusters, most probable
    first, after the free symbols it has evidence for ("is this cluster the fridge?" for a
    second fridge shelf): a yes merges it into that symbol's region. Without ``merge`` the
    loop stops once every symbol of L is confirmed.
    """
    if order not in ORDERS:
        raise ValueError(f"order must be one of {', '.join(ORDERS)}, got {order!r}")
    if order == "uniform" and rng is None:
        raise ValueError("order='uniform' needs a numpy Generator rng")
    ids, matrix = table_matrix(table)
    names = list(table.locations)
    n_symbols = len(names)
    index = {cid: i for i, cid in enumerate(ids)}
    where = {s: j for j, s in enumerate(names)}
    regions = list(table.regions())
    positions = np.array([r.mean[:2] for r in regions]).reshape(len(regions), 2)
    answers = list(table.answers)
    yes: dict[int, int] = {}  # cluster -> its confirmed symbol (one cluster per symbol)
    parts: set[int] = set()  # clusters confirmed as parts of a place bound elsewhere
    no: set[tuple[int, int]] = set()
    for a in answers:
        c, s = index.get(table.root(a.cluster)), where.get(a.symbol)
        if c is None or s is None:
            continue
        if not a.answer:
            no.add((c, s))
        elif c not in yes:
            yes[c] = s

    def constraints(extra: tuple[int, int] | None = None) -> dict[int, int]:
        pairs = set(yes.items()) | ({extra} if extra else set())
        banned = no | {(m, j) for m in parts for j in range(n_symbols)}
        return decide(table.model, matrix, table.threshold, pairs, banned, positions)

    def result() -> SymbolTable:
        """Return the table bound with the answers given so far."""
        return bind_matrix(
            table_clusters(table),
            matrix,
            names,
            table.functions,
            threshold=table.threshold,
            ids=ids,
            answers=answers,
            like=table.like,
            merged=table.merged,
            model=table.model,
        )

    def value(binding: dict[int, int]) -> float:
        return float(sum(matrix[i, j] for i, j in binding.items()))

    bound = {index[s.cluster] for s in table.symbols if s.cluster in index}
    if everything:
        visit = list(range(len(ids)))
    else:
        visit = [index[c] for c in uncertain(table, margin)]
        visit += [i for i in range(len(ids)) if i not in bound]
    margin_of = margins(matrix, constraints())

    def strength(c: int) -> float:
        return margin_of.get(c, float(matrix[c].max()) - 1.0 if names else -1.0)

    if order == "prior":
        visit.sort(key=lambda c: (c not in bound, -strength(c)))
    else:
        assert rng is not None
        visit = [visit[k] for k in rng.permutation(len(visit))]

    asked = 0
    for c in visit:
        if c in yes or c in parts or not names:
            continue  # already confirmed
        done = set(yes.values())
        if not merge and len(done) == n_symbols:
            break  # every symbol is confirmed: nothing left to learn
        binding = constraints()
        taken = {s for cc, s in binding.items() if cc != c}  # bound to other clusters
        unbound_only = not everything and c not in bound
        candidates = [
            s
            for s in range(n_symbols)
            if s not in done and (c, s) not in no and not (unbound_only and s in taken)
        ]
        # symbols bound elsewhere, most probable first: this cluster may be another part
        extras = (
            sorted(
                (s for s in range(n_symbols) if s not in candidates and (c, s) not in no),
                key=lambda s: (-matrix[c, s], names[s]),
            )
            if merge
            else []
        )
        if order == "prior" and table.model == "evidence":
            # the evidence model's P(s | c) is this cluster's own posterior: most probable
            # first; "another part of it?" only for places within PART_REACH (a symbol is
            # one place), ranked by the same P
            def near(s: int, c: int = c) -> bool:
                return any(
                    float(np.linalg.norm(positions[c] - positions[k])) < PART_REACH
                    for k, j in yes.items()
                    if j == s
                )

            candidates += [s for s in extras if near(s)]
            candidates.sort(key=lambda s: (-matrix[c, s], names[s]))
        elif order == "prior":
            # the symbol whose best joint binding (this cluster being that symbol) is the most
            # probable comes first: the assignment's own choice, then its runners-up
            def joint(s: int, c: int = c) -> float:
                return value(constraints((c, s)))

            candidates.sort(key=lambda s: (-joint(s), -matrix[c, s], names[s]))
            # places are mostly one cluster: "another part of it?" comes after every
            # candidate with evidence (P at least the binding threshold)
            at = sum(1 for s in candidates if matrix[c, s] >= table.threshold)
            candidates[at:at] = extras
        else:
            assert rng is not None
            candidates += extras
            candidates = [candidates[k] for k in rng.permutation(len(candidates))]
        for s in candidates:
            if max_questions is not None and asked >= max_questions:
                break
            try:
                reply = bool(teacher.ask(regions[c], names[s]))
            except (TeacherError, KeyboardInterrupt) as exc:
                reason = "interrupted" if isinstance(exc, KeyboardInterrupt) else str(exc)
                stopped = TeacherStoppedError(
                    reason, result(), asked, interrupted=isinstance(exc, KeyboardInterrupt)
                )
                raise stopped from None
            asked += 1
            answers.append(Answer(ids[c], names[s], reply))
            if reply:
                if s in set(yes.values()):
                    parts.add(c)  # another part of a confirmed place: merged into it
                else:
                    yes[c] = s
                break
            no.add((c, s))
        if max_questions is not None and asked >= max_questions:
            break
    return result()


def binding_of(table: SymbolTable) -> dict[str, str]:
    """Return {symbol name: cluster id} of the table's binding."""
    return {s.name: s.cluster for s in table.symbols}


def new_questions(before: SymbolTable, after: SymbolTable) -> Sequence[Answer]:
    """Return the answers after holds that before did not (the questions just asked)."""
    return after.answers[len(before.answers) :]
