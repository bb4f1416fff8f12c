"""The episode log: one JSON object a line, and the summary line of an episode.

Records (each with ``"event"`` and the world's clock ``"time"`` where it matters):

``start``      task, goals, seed, the initial belief (world memory)
``plan``       plan number, steps, planner status, seconds
``step``       plan number, step index, action and arguments, success, failure reason and
               message, sampled putdown candidates, resting position, what perception saw
``discrepancy`` the evidence (step, kind, missing, unexpected, message)
``replan``     the replan count and why
``end``        outcome (status, success, message), counts, wall and world time

The log is written atomically when the episode ends (a temporary file and a rename),
whether it succeeded or not.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from groundsym.errors import InputError


class EpisodeLogError(InputError):
    """An episode log cannot be read: a line is not a JSON object with an "event"."""


@dataclass(slots=True)
class EpisodeLog:
    """The records of one episode, kept in order; :meth:`save` writes them as JSON Lines."""

    records: list[dict[str, Any]] = field(default_factory=list)

    def add(self, event: str, **fields: Any) -> dict[str, Any]:
        """Append a record and return it."""
        record = {"event": event, **fields}
        self.records.append(record)
        return record

    def events(self, event: str) -> list[dict[str, Any]]:
        """Return the records of one kind."""
        return [r for r in self.records if r["event"] == event]

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return iter(self.records)

    def to_text(self) -> str:
        """Return the log as JSON Lines."""
        return "".join(
            json.dumps(r, default=_default, sort_keys=False) + "\n" for r in self.records
        )

    def save(self, path: str | Path) -> None:
        """Write the log to path atomically."""
        write_atomic(Path(path), self.to_text())

    @classmethod
    def load(cls, path: str | Path) -> EpisodeLog:
        """Return the log in a JSON Lines file; raise EpisodeLogError on a bad line."""
        records = []
        try:
            lines = Path(path).read_text(encoding="utf-8").splitlines()
        except OSError as exc:
            raise EpisodeLogError(f"{path}: cannot read the episode log: {exc}") from None
        for number, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError as exc:
                raise EpisodeLogError(
                    f"{path}:{number}: expected a JSON object, {exc.msg}"
                ) from None
            if not isinstance(record, dict) or "event" not in record:
                raise EpisodeLogError(f"{path}:{number}: expected a JSON object with an 'event'")
            records.append(record)
        return cls(records)


def _default(value: Any) -> Any:
    tolist = getattr(value, "tolist", None)
    if callable(tolist):
        return tolist()
    to_json = getattr(value, "to_json", None)
    if callable(to_json):
        return to_json()
    if isinstance(value, frozenset | set | tuple):
        return sorted(value) if isinstance(value, frozenset | set) else list(value)
    return str(value)


def write_atomic(path: Path, text: str) -> None:
    """Write text to path through a temporary file in the same folder and a rename."""
    folder = path.parent if str(path.parent) else Path(".")
    folder.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def summary_line(end: dict[str, Any]) -> str:
    """Return the one-line summary of an episode from its ``end`` record."""
    task = end.get("task", "episode")
    status = end.get("status", "?")
    word = "reached its goal" if end.get("success") else f"failed ({status})"
    steps = end.get("steps", 0)
    replans = end.get("replans", 0)
    text = (
        f"{task}: {word} in {steps} step{'s' * (steps != 1)}, "
        f"{replans} replan{'s' * (replans != 1)}, {end.get('plans', 0)} plan(s), "
        f"{end.get('wall', 0.0):.1f} s wall, {end.get('world_time', 0.0):.1f} s world time"
    )
    if end.get("rehomed"):
        text += f" ({'; '.join(end['rehomed'])})"
    if not end.get("success") and end.get("message"):
        text += f": {end['message']}"
    return text


@dataclass(frozen=True, slots=True)
class Verdict:
    """Whether the ground truth agrees that an episode reached its goals, and where not."""

    success: bool
    failures: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """Return the verdict as a JSON object."""
        return {"success": self.success, "failures": list(self.failures)}


def true_place(truth: Any, point: Any, slack: float = 0.15) -> str | None:
    """Return the true place whose volume holds point, else the one nearest it within slack m.

    A region's mean can fall in a gap between two volumes (between a drawer and the
    counter top above it); the nearest volume is then the place the symbol stands for.
    """
    place = truth.place_at(point)
    if place is not None:
        return str(place)
    q = np.asarray(point, dtype=np.float64)
    best, best_distance = None, slack
    for name, box in truth.places.items():
        gap = np.maximum(np.maximum(box.lo - q, q - box.hi), 0.0)
        distance = float(np.linalg.norm(gap))
        if distance <= best_distance:
            best, best_distance = str(name), distance
    return best


def symbol_place(truth: Any, symbol: Any) -> str | None:
    """Return the true place a location symbol stands for.

    It is the place whose volume holds the symbol's region mean (:func:`true_place`)
    when the region lies in one place. A region over two places — a counter's that also
    took in the drawer below it — can have its mean inside the smaller one; the place
    then is the one holding most of the region's weight (its components' means, each
    located by :func:`true_place`). Ties go to the mean's place.
    """
    at_mean = true_place(truth, symbol.mean)
    weights = getattr(symbol, "weights", None)
    means = getattr(symbol, "means", None)
    if weights is None or means is None:
        return at_mean
    share: dict[str, float] = {}
    for weight, mean in zip(np.asarray(weights), np.asarray(means).reshape(-1, 3), strict=True):
        place = true_place(truth, mean)
        if place is not None:
            share[place] = share.get(place, 0.0) + float(weight)
    if not share:
        return at_mean
    return max(sorted(share), key=lambda p: (share[p], p == at_mean))


def judge(
    truth: Any,
    symbols: Any,
    goals: Iterable[tuple[tuple[str, ...], bool]],
    doors: Mapping[str, str] | None = None,
) -> Verdict:
    """Return the verdict of the ground truth on an episode's goals.

    ``truth`` is the simulator's ground truth (``place_at``, ``place_of``, ``open``):
    a goal ``(at x y)`` holds when x rests inside the true volume of the place symbol y
    stands for (:func:`symbol_place`: the place holding its region mean, or most of its
    region when that spans two places); ``(not (open c))`` when
    the door tied to c is closed (``doors``: symbol -> articulation). The executive's
    belief plays no part.
    """
    failures = []
    for fact, positive in goals:
        if fact[0] == "at" and len(fact) == 3 and positive:
            item, symbol = fact[1], fact[2]
            place = symbol_place(truth, symbols.get(symbol))
            if place is None:
                failures.append(f"no true place holds the region of {symbol}")
                continue
            found = truth.place_of(item)
            if found != place:
                failures.append(
                    f"{item} is {'held' if truth.held == item else f'in {found}'}, "
                    f"not in {place} ({symbol})"
                )
        elif fact[0] == "open" and len(fact) == 2 and not positive:
            door = (doors or {}).get(fact[1])
            if door is not None and truth.open.get(door, False):
                failures.append(f"{door} is open")
    return Verdict(not failures, tuple(failures))
