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
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from groundsym.errors import InputError
from groundsym.files import load_json, write_text_atomic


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
        """Write the log to path atomically (its folder is made when missing)."""
        target = Path(path)
        target.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(target, self.to_text())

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
                record = load_json(line)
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
