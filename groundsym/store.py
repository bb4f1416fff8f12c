"""The long-term memory: observations and mixtures in an SQLite file, and JSON Lines I/O.

An SQLite memory file (WAL journal, so a second process can read while one writes)
holds the memory's settings, every observation ever added, and the current state of
every mixture (exact float64 bytes, so reopening gives identical mixtures). Each
:meth:`LongTermMemory.add` is one transaction: a crash or an error mid-write loses no
committed observation and commits nothing of the failed batch. Replaying the stored
observations rebuilds the mixtures (:meth:`LongTermMemory.replay`).
:meth:`LongTermMemory.remove` takes observations out again, also in one transaction.

Concurrent writers take turns: a writer waits up to :data:`BUSY_TIMEOUT` seconds for
another's transaction to end (SQLite's busy timeout), then reads what the other
committed before adding its own. In a folder that may not be written (where SQLite
cannot create the ``-shm`` file WAL needs) the memory is opened read-only and immutable.

A file that is not an SQLite database, is an SQLite database of something else, has a
newer schema, or is corrupt raises :class:`~groundsym.errors.MemoryFileError` and is
never written to. A memory of schema version 1 (before ``enclosed``) is read as it is,
its observations' containment not known; the first write to it adds the column, in the
same transaction as the write.

Schema (version 2, also in ``PRAGMA user_version``; ``PRAGMA application_id`` marks the
file as a groundsym memory):

* ``meta(key, value)``: ``format``, ``schema_version``, ``gamma``, ``prune_below``,
  ``merge_below``, ``observations`` (the count reflected in ``mixtures``).
* ``observations(id, label, object, action, task, time, mean, cov, enclosed)``: ids 1,
  2, ... without gaps (an observation's id is its line number in ``groundsym memory
  export``); mean and cov as float64 bytes; enclosed 1, 0 or NULL (not known).
* ``mixtures(kind, label, scale, count, raw, means, covs, source_counts, source_ids,
  source_weights)``: the components of each mixture (weights = raw · scale).
"""

from __future__ import annotations

import contextlib
import json
import os
import sqlite3
import sys
import tempfile
from collections.abc import Callable, Collection, Iterable, Iterator
from pathlib import Path
from types import TracebackType
from typing import Any, Final

import numpy as np

from groundsym.errors import (
    InputError,
    MemoryFileError,
    ObservationError,
    RecordError,
    SourceError,
    UnknownNameError,
)
from groundsym.files import atomic_output, load_json
from groundsym.memory import MemorySettings, SpatialMemory
from groundsym.mixture import ComponentBuffer
from groundsym.observation import Observation
from groundsym.reduction import to_sym6

#: The schema version this groundsym reads and writes.
SCHEMA_VERSION: Final = 2
#: The oldest schema version this groundsym reads (and upgrades on its first write).
OLDEST_SCHEMA: Final = 1
#: ``PRAGMA application_id`` of a groundsym memory ("GSym").
APPLICATION_ID: Final = int.from_bytes(b"GSym", "big")
#: How long a writer waits for another writer's transaction to end (s) before giving up:
#: SQLite's busy timeout. A ``memory add`` of tens of thousands of observations commits
#: well within it, so a second concurrent one waits its turn instead of failing.
BUSY_TIMEOUT: Final = 30.0
#: The longest line of an observations file (bytes, the newline excluded): an observation
#: takes a few hundred; a longer line is not an observation and is refused unread.
MAX_LINE_BYTES: Final = 1 << 20
_FORMAT: Final = "groundsym-memory"
_HEADER: Final = b"SQLite format 3\x00"

_SCHEMA: Final = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE observations (
    id INTEGER PRIMARY KEY,
    label TEXT NOT NULL,
    object TEXT NOT NULL,
    action TEXT NOT NULL,
    task TEXT,
    time REAL,
    mean BLOB NOT NULL,
    cov BLOB NOT NULL,
    enclosed INTEGER
);
CREATE TABLE mixtures (
    kind TEXT NOT NULL,
    label TEXT NOT NULL,
    scale REAL NOT NULL,
    count INTEGER NOT NULL,
    raw BLOB NOT NULL,
    means BLOB NOT NULL,
    covs BLOB NOT NULL,
    source_counts BLOB NOT NULL,
    source_ids BLOB NOT NULL,
    source_weights BLOB NOT NULL,
    PRIMARY KEY (kind, label)
);
"""


def _way_out(path: Path) -> str:
    return (
        f"the file was left untouched; give another memory file, or move {path} away "
        f"and rebuild it from its observations (`groundsym memory add`)"
    )


class LongTermMemory:
    """A spatial memory persisted in an SQLite file; use :func:`open_memory` to get one.

    ``memory`` stays the same :class:`SpatialMemory` object for the life of the store:
    :meth:`add`, :meth:`remove` and the refresh before a write update it in place, so
    a caller holding ``store.memory`` always sees the stored state.
    """

    def __init__(
        self, path: Path, connection: sqlite3.Connection, *, readonly: bool = False
    ) -> None:
        self.path = path
        self.readonly = readonly
        self._db = connection
        self._version = -1
        self._schema = int(connection.execute("PRAGMA user_version").fetchone()[0])
        self.settings, self.memory = self._load()

    @property
    def _enclosed(self) -> str:
        """Return the column of containment to select (NULL before schema version 2)."""
        return "enclosed" if self._schema >= 2 else "NULL"

    @property
    def _columns(self) -> str:
        """Return the observation columns to select, in :func:`_observation_of`'s order."""
        return f"label, object, action, task, time, mean, cov, {self._enclosed}"

    def _upgrade(self) -> None:
        """Inside a write transaction: bring a version-1 memory to the current schema."""
        if self._schema >= SCHEMA_VERSION:
            return
        self._db.execute("ALTER TABLE observations ADD COLUMN enclosed INTEGER")
        self._db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        self._db.execute(
            "UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),)
        )
        self._schema = SCHEMA_VERSION

    # ---------------------------------------------------------------- reading
    def _load(self) -> tuple[MemorySettings, SpatialMemory]:
        """Return the stored settings and memory, read in one read transaction."""
        with self._reading():
            self._db.execute("BEGIN")
            try:
                return self._read()
            finally:
                self._db.execute("COMMIT")

    @contextlib.contextmanager
    def _reading(self) -> Iterator[None]:
        """Turn what reading the stored state raises into MemoryFileError."""
        try:
            yield
        except sqlite3.DatabaseError as exc:
            raise MemoryFileError(
                f"{self.path}: cannot read the memory ({exc}); {_way_out(self.path)}"
            ) from None
        except (ValueError, TypeError) as exc:
            raise MemoryFileError(
                f"{self.path}: the memory holds a malformed record ({exc}); {_way_out(self.path)}"
            ) from None

    def _read(self) -> tuple[MemorySettings, SpatialMemory]:
        """Return the settings and memory as the current transaction sees them."""
        meta = dict(self._db.execute("SELECT key, value FROM meta").fetchall())
        settings = _settings_of(meta, self.path)
        count = int(meta.get("observations", "-1"))
        self._schema = int(self._db.execute("PRAGMA user_version").fetchone()[0])
        rows = self._db.execute(
            f"SELECT object, {self._enclosed}, action, task FROM observations ORDER BY id"
        ).fetchall()
        objects = [row[0] for row in rows]
        enclosed = [None if row[1] is None else bool(row[1]) for row in rows]
        steps = [(str(row[2]), None if row[3] is None else str(row[3])) for row in rows]
        last = self._db.execute("SELECT COALESCE(MAX(id), 0) FROM observations")
        if count != len(objects) or last.fetchone()[0] != count:
            raise MemoryFileError(
                f"{self.path}: the memory is inconsistent (meta says {count} "
                f"observations, the table holds {len(objects)}); {_way_out(self.path)}"
            )
        buffers = {}
        for row in self._db.execute(
            "SELECT kind, label, scale, count, raw, means, covs, source_counts, "
            "source_ids, source_weights FROM mixtures ORDER BY kind, label"
        ):
            buffers[(row[0], row[1])] = _buffer_of(row)
        latest = {}
        for row in self._db.execute(
            f"SELECT {self._columns} FROM observations "
            "WHERE id IN (SELECT MAX(id) FROM observations GROUP BY object) ORDER BY id"
        ):
            obs = _observation_of(row)
            latest[obs.object] = obs
        # Changes whenever another connection commits: tells a writer to read again.
        self._version = self._db.execute("PRAGMA data_version").fetchone()[0]
        return settings, SpatialMemory.restore(settings, buffers, objects, latest, enclosed, steps)

    def _reset(self, memory: SpatialMemory) -> None:
        """Make self.memory hold memory's state, keeping the object (callers hold it)."""
        if not hasattr(self, "memory"):
            self.memory = memory
            return
        # SpatialMemory keeps its state in plain attributes; take them over wholesale.
        vars(self.memory).update(vars(memory))

    def _reload(self) -> None:
        """Read the committed state again (after a failed write)."""
        self.settings, memory = self._load()
        self._reset(memory)

    def _refresh(self) -> None:
        """Inside a write transaction: read the state again if another writer committed."""
        if self._db.execute("PRAGMA data_version").fetchone()[0] != self._version:
            with self._reading():
                self.settings, memory = self._read()
            self._reset(memory)

    def observations(self) -> Iterator[Observation]:
        """Return an iterator over every stored observation, in the order they were added."""
        rows = self._db.execute(f"SELECT {self._columns} FROM observations ORDER BY id").fetchall()
        for row in rows:
            yield _observation_of(row)

    def replay(self) -> SpatialMemory:
        """Return a new memory built by replaying every stored observation."""
        memory = SpatialMemory(self.settings)
        memory.add_many(self.observations())
        return memory

    # ---------------------------------------------------------------- writing
    def _check_writable(self, nothing: str) -> None:
        if self.readonly:
            raise MemoryFileError(
                f"{self.path}: the folder {self.path.resolve().parent} may not be written, so "
                f"the memory was opened read-only; {nothing}"
            )

    def _write_failed(self, exc: BaseException, nothing: str) -> None:
        """Put the committed state back after a failed write; raise MemoryFileError for SQLite's."""
        # Nothing of the write was committed: put the in-memory mixtures back as well.
        self._reload()
        if isinstance(exc, sqlite3.OperationalError) and "locked" in str(exc):
            raise MemoryFileError(
                f"{self.path}: another writer held the memory for more than "
                f"{BUSY_TIMEOUT:g} s; {nothing}, try again when it has finished"
            ) from None
        if isinstance(exc, sqlite3.DatabaseError):
            raise MemoryFileError(
                f"{self.path}: cannot write the memory ({exc}); {nothing}"
            ) from None

    def add(
        self,
        observations: Iterable[Observation],
        *,
        before_commit: Callable[[], None] | None = None,
    ) -> int:
        """Add observations in one transaction (all or nothing); return how many were added.

        A writer that committed meanwhile is waited for (up to :data:`BUSY_TIMEOUT`) and
        read first. ``before_commit`` runs inside the transaction, with ``self.memory``
        already updated: a caller prints its report there, so that a report that cannot
        be written (stdout on a full device) rolls the addition back.
        """
        batch = list(observations)
        for item in batch:
            if not isinstance(item, Observation):
                raise ObservationError(f"expected an Observation, got {type(item).__name__}")
        if not batch and before_commit is None:
            return 0
        self._check_writable("nothing was added")
        try:
            with _transaction(self._db):
                self._refresh()
                self._upgrade()
                memory = self.memory
                first = memory.observation_count() + 1
                touched: set[tuple[str, str]] = set()
                for obs in batch:
                    memory.add(obs)
                    touched.add(("support" if obs.is_support else "seen", obs.label))
                rows = [
                    (
                        first + offset,
                        obs.label,
                        obs.object,
                        obs.action,
                        obs.task,
                        obs.time,
                        obs.mean.tobytes(),
                        obs.cov.tobytes(),
                        None if obs.enclosed is None else int(obs.enclosed),
                    )
                    for offset, obs in enumerate(batch)
                ]
                buffers = memory.buffers()
                self._db.executemany(
                    "INSERT INTO observations VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)", rows
                )
                self._db.executemany(
                    "INSERT OR REPLACE INTO mixtures VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    [_row_of(kind, label, buffers[(kind, label)]) for kind, label in touched],
                )
                self._db.execute(
                    "UPDATE meta SET value = ? WHERE key = 'observations'",
                    (str(memory.observation_count()),),
                )
                if before_commit is not None:
                    before_commit()
        except BaseException as exc:
            self._write_failed(exc, "nothing was added")
            raise
        return len(batch)

    def remove(
        self,
        ids: Collection[int] = (),
        objects: Collection[str] = (),
        labels: Collection[str] = (),
        *,
        before_commit: Callable[[list[tuple[int, Observation]]], None] | None = None,
    ) -> list[tuple[int, Observation]]:
        """Remove the observations selected by id, object or label (a union), in one transaction.

        Returns the removed observations with the ids they had, in id order. Each id,
        object and label given must select at least one observation, and the selection
        must not be empty; otherwise nothing is removed (InputError, UnknownNameError).
        The remaining observations are renumbered 1, 2, ... in their order, as a memory
        built by adding only them would number them.

        The mixtures stay those of adding only the remaining observations. Aging,
        pruning and merging have no inverse (a pruned or merged component cannot be
        taken apart), so each mixture (class and kind) that held a removed observation
        is rebuilt by replaying its remaining observations in order; a mixture's updates
        depend on its own observations only, so every other mixture is kept as it is,
        its source ids renumbered. Rebuilding costs the replay of the affected classes,
        in the same transaction. ``before_commit`` gets the removed observations inside
        the transaction: a caller prints its report there, so that a report that cannot
        be written rolls the removal back.
        """
        if not (ids or objects or labels):
            raise InputError(
                "nothing to remove: select observations with --id, --object or --label"
            )
        self._check_writable("nothing was removed")
        try:
            with _transaction(self._db):
                self._refresh()
                removed = self._select(ids, objects, labels)
                self._delete(removed)
                with self._reading():
                    self.settings, memory = self._read()
                self._reset(memory)
                result = [(obs_id, obs) for obs_id, obs in removed.items()]
                if before_commit is not None:
                    before_commit(result)
        except BaseException as exc:
            self._write_failed(exc, "nothing was removed")
            raise
        return result

    def _select(
        self, ids: Collection[int], objects: Collection[str], labels: Collection[str]
    ) -> dict[int, Observation]:
        """Return the observations selected (id → observation, in id order); raise if any given
        id, object or label selects none."""
        count = self.memory.observation_count()
        for obs_id in ids:
            if isinstance(obs_id, bool) or not isinstance(obs_id, int) or not 1 <= obs_id <= count:
                raise InputError(
                    f"no observation with id {obs_id!r}: the memory holds ids 1 to {count}"
                    if count
                    else f"no observation with id {obs_id!r}: the memory holds none"
                )
        selected: set[int] = {int(i) for i in ids}
        for column, names in (("object", objects), ("label", labels)):
            for name in names:
                found = [
                    row[0]
                    for row in self._db.execute(
                        f"SELECT id FROM observations WHERE {column} = ?", (name,)
                    )
                ]
                if not found:
                    known = {
                        row[0]
                        for row in self._db.execute(f"SELECT DISTINCT {column} FROM observations")
                    }
                    raise UnknownNameError("object" if column == "object" else "class", name, known)
                selected.update(found)
        removed = {}
        for obs_id in sorted(selected):
            row = self._db.execute(
                f"SELECT {self._columns} FROM observations WHERE id = ?", (obs_id,)
            ).fetchone()
            removed[obs_id] = _observation_of(row)
        return removed

    def _delete(self, removed: dict[int, Observation]) -> None:
        """Delete the observations, renumber the rest, rebuild the mixtures that held them."""
        settings = self.settings
        count = self.memory.observation_count()
        affected = {
            ("support" if obs.is_support else "seen", obs.label) for obs in removed.values()
        }
        gone = sorted(removed)
        # new id of each remaining observation: its old id less the removed ids before it
        renumber: dict[int, int] = {}
        shift = 0
        at = 0
        for old in range(gone[0], count + 1):
            if at < len(gone) and gone[at] == old:
                at += 1
                shift += 1
            else:
                renumber[old] = old - shift
        self._db.executemany("DELETE FROM observations WHERE id = ?", [(i,) for i in gone])
        # Ascending order: each row moves down into a slot that is already free.
        self._db.executemany(
            "UPDATE observations SET id = ? WHERE id = ?",
            [(new, old) for old, new in renumber.items()],
        )
        self._db.execute(
            "UPDATE meta SET value = ? WHERE key = 'observations'", (str(count - len(gone)),)
        )
        rows = []
        for (kind, label), buffer in self.memory.buffers().items():
            if (kind, label) in affected:
                continue
            if any(old in renumber for source in buffer.sources for old in source):
                kept = buffer.copy()
                kept.sources = [
                    {renumber.get(old, old): w for old, w in source.items()}
                    for source in kept.sources
                ]
                rows.append(_row_of(kind, label, kept))
        for kind, label in sorted(affected):
            actions = ("pickup", "putdown") if kind == "support" else ("seen",)
            rebuilt = ComponentBuffer()
            for row in self._db.execute(
                "SELECT id, mean, cov FROM observations WHERE label = ? AND action IN "
                f"({', '.join('?' * len(actions))}) ORDER BY id",
                (label, *actions),
            ):
                rebuilt.add(
                    row[0],
                    np.frombuffer(row[1], dtype=np.float64),
                    to_sym6(np.frombuffer(row[2], dtype=np.float64).reshape(3, 3)),
                    settings.gamma,
                    settings.prune_below,
                    settings.merge_below,
                )
            if rebuilt.n:
                rows.append(_row_of(kind, label, rebuilt))
            else:
                self._db.execute("DELETE FROM mixtures WHERE kind = ? AND label = ?", (kind, label))
        self._db.executemany(
            "INSERT OR REPLACE INTO mixtures VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", rows
        )

    def rebuild(self) -> None:
        """Replace the stored mixtures by those of replaying the stored observations."""
        self._check_writable("nothing was changed")
        memory = self.replay()
        buffers = memory.buffers()
        with _transaction(self._db):
            self._db.execute("DELETE FROM mixtures")
            self._db.executemany(
                "INSERT INTO mixtures VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [_row_of(kind, label, b) for (kind, label), b in sorted(buffers.items())],
            )
        self._reset(memory)

    def close(self) -> None:
        """Close the database connection."""
        self._db.close()

    def __enter__(self) -> LongTermMemory:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


@contextlib.contextmanager
def _transaction(db: sqlite3.Connection) -> Iterator[None]:
    """Run the block in one write transaction: commit on success, roll back on any error."""
    db.execute("BEGIN IMMEDIATE")
    try:
        yield
    except BaseException:
        db.execute("ROLLBACK")
        raise
    db.execute("COMMIT")


def open_memory(
    path: str | Path, settings: MemorySettings | None = None, *, create: bool = False
) -> LongTermMemory:
    """Return the long-term memory in an SQLite file (created with settings if create=True).

    An existing memory keeps the settings it was created with: giving different ones
    raises MemoryFileError. A missing file without create=True, a file that is not a
    groundsym memory, a newer schema or a corrupt file raise MemoryFileError; the file
    is never written to in those cases.
    """
    path = Path(path)
    if not path.exists():
        if not create:
            raise MemoryFileError(
                f"{path}: no such memory file; create it by "
                "adding observations (`groundsym memory add`)"
            )
        _create(path, MemorySettings() if settings is None else settings)
    _check_header(path)
    readonly = not _writable_folder(path)
    try:
        if readonly:
            db = _connect_readonly(path)
        else:
            db = sqlite3.connect(path, isolation_level=None, timeout=BUSY_TIMEOUT)
    except sqlite3.Error as exc:
        raise MemoryFileError(f"{path}: cannot open the memory ({exc})") from None
    try:
        version = db.execute("PRAGMA user_version").fetchone()[0]
        if version > SCHEMA_VERSION:
            raise MemoryFileError(
                f"{path}: the memory has schema version {version}, this groundsym reads "
                f"version {SCHEMA_VERSION}; upgrade groundsym to read it"
            )
        if version < OLDEST_SCHEMA:
            raise MemoryFileError(
                f"{path}: expected a groundsym memory of schema version {OLDEST_SCHEMA} to "
                f"{SCHEMA_VERSION}, found version {version}; {_way_out(path)}"
            )
        tables = {
            row[0] for row in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
        }
        if not {"meta", "observations", "mixtures"} <= tables:
            raise MemoryFileError(
                f"{path}: expected a groundsym memory (tables meta, observations, mixtures), "
                f"found tables {', '.join(sorted(tables)) or 'none'}; {_way_out(path)}"
            )
        if not readonly:
            if db.execute("PRAGMA journal_mode").fetchone()[0] != "wal":
                db.execute("PRAGMA journal_mode = WAL")
            db.execute("PRAGMA synchronous = FULL")
        memory = LongTermMemory(path, db, readonly=readonly)
    except sqlite3.OperationalError as exc:
        db.close()
        raise MemoryFileError(
            f"{path}: cannot open the memory ({exc}); if another process is writing it, "
            f"try again when it has finished"
        ) from None
    except sqlite3.DatabaseError as exc:
        db.close()
        raise MemoryFileError(f"{path}: the memory is corrupt ({exc}); {_way_out(path)}") from None
    except BaseException:
        db.close()
        raise
    if settings is not None and settings != memory.settings:
        memory.close()
        s = memory.settings
        raise MemoryFileError(
            f"{path}: the memory was created with gamma={s.gamma:g}, "
            f"prune_below={s.prune_below:g}, merge_below={s.merge_below:g}, got "
            f"gamma={settings.gamma:g}, prune_below={settings.prune_below:g}, "
            f"merge_below={settings.merge_below:g}; a memory's settings cannot change: "
            f"leave them out, or create a new memory file"
        )
    return memory


def _writable_folder(path: Path) -> bool:
    """Return True when files can be created beside path (SQLite's -wal and -shm)."""
    folder = Path(os.path.realpath(path)).parent
    if not os.access(folder, os.W_OK | os.X_OK):
        return False
    try:  # access() answers yes to root even on a read-only mount: try a nameless file
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError:
        return False
    return True


def _connect_readonly(path: Path) -> sqlite3.Connection:
    """Return a read-only connection to a memory in a folder that may not be written.

    WAL readers need a ``-shm`` file beside the database, which cannot be created
    there. Without a write-ahead log holding changes (the last writer closed cleanly),
    the file is opened immutable: SQLite then reads it as it is, with no locks and no
    ``-shm``; no one can be writing it, since no one can create the log. A log that is
    there and not empty holds committed changes, which immutable would skip: then the
    file is opened plainly read-only, which reads the log where its ``-shm`` exists.
    """
    real = Path(os.path.realpath(path))
    wal = Path(f"{real}-wal")
    pending = wal.exists() and wal.stat().st_size > 0
    query = "mode=ro" if pending else "mode=ro&immutable=1"
    uri = f"{real.as_uri()}?{query}"
    try:
        db = sqlite3.connect(uri, uri=True, isolation_level=None, timeout=BUSY_TIMEOUT)
        db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
    except sqlite3.Error as exc:
        if not pending:
            raise
        raise MemoryFileError(
            f"{path}: the folder {real.parent} may not be written and the memory's "
            f"write-ahead log {wal.name} holds changes that cannot be read without it "
            f"({exc}); open the memory once where its folder may be written, or copy "
            f"{path.name} together with {wal.name} to such a folder"
        ) from None
    return db


def _check_header(path: Path) -> None:
    try:
        with path.open("rb") as handle:
            header = handle.read(100)
    except OSError as exc:
        raise MemoryFileError(f"{path}: cannot read the memory ({exc.strerror or exc})") from None
    if len(header) < 100 or not header.startswith(_HEADER):
        raise MemoryFileError(
            f"{path}: not a groundsym memory (not an SQLite database); {_way_out(path)}"
        )
    if int.from_bytes(header[68:72], "big") != APPLICATION_ID:
        raise MemoryFileError(
            f"{path}: an SQLite database, but not a groundsym memory; {_way_out(path)}"
        )


def _create(path: Path, settings: MemorySettings) -> None:
    """Create an empty memory at path, atomically (a temporary file, then a link)."""
    try:
        # overwrite=False: when someone created the memory meanwhile, open theirs.
        with atomic_output(path, overwrite=False) as temp:
            db = sqlite3.connect(temp, isolation_level=None)
            try:
                db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
                db.execute("PRAGMA journal_mode = WAL")
                db.executescript("BEGIN;" + _SCHEMA + "COMMIT;")
                with _transaction(db):
                    db.executemany(
                        "INSERT INTO meta VALUES (?, ?)",
                        [
                            ("format", _FORMAT),
                            ("schema_version", str(SCHEMA_VERSION)),
                            ("gamma", repr(settings.gamma)),
                            ("prune_below", repr(settings.prune_below)),
                            ("merge_below", repr(settings.merge_below)),
                            ("observations", "0"),
                        ],
                    )
            finally:
                db.close()
    except sqlite3.Error as exc:
        raise MemoryFileError(f"{path}: cannot create the memory ({exc})") from None
    except OSError as exc:
        raise MemoryFileError(f"{path}: cannot create the memory ({exc.strerror or exc})") from None


def _settings_of(meta: dict[str, str], path: Path) -> MemorySettings:
    if meta.get("format") != _FORMAT:
        raise MemoryFileError(f"{path}: not a groundsym memory (no format mark); {_way_out(path)}")
    try:
        return MemorySettings(
            float(meta["gamma"]), float(meta["prune_below"]), float(meta["merge_below"])
        )
    except (KeyError, ValueError) as exc:
        raise MemoryFileError(
            f"{path}: the memory's settings are missing or malformed ({exc}); {_way_out(path)}"
        ) from None


def _row_of(kind: str, label: str, buffer: ComponentBuffer) -> tuple[Any, ...]:
    n = buffer.n
    counts = np.fromiter((len(s) for s in buffer.sources), dtype=np.int64, count=n)
    total = int(counts.sum())
    ids = np.empty(total, dtype=np.int64)
    weights = np.empty(total, dtype=np.float64)
    at = 0
    for source in buffer.sources:
        size = len(source)
        ids[at : at + size] = list(source.keys())
        weights[at : at + size] = list(source.values())
        at += size
    return (
        kind,
        label,
        buffer.scale,
        n,
        buffer.raw[:n].tobytes(),
        buffer.mu[:n].tobytes(),
        buffer.c6[:n].tobytes(),
        counts.tobytes(),
        ids.tobytes(),
        weights.tobytes(),
    )


def _buffer_of(row: tuple[Any, ...]) -> ComponentBuffer:
    n = int(row[3])
    raw = np.frombuffer(row[4], dtype=np.float64)
    mu = np.frombuffer(row[5], dtype=np.float64).reshape(n, 3)
    c6 = np.frombuffer(row[6], dtype=np.float64).reshape(n, 6)
    counts = np.frombuffer(row[7], dtype=np.int64)
    ids = np.frombuffer(row[8], dtype=np.int64).tolist()
    weights = np.frombuffer(row[9], dtype=np.float64).tolist()
    if len(raw) != n or len(counts) != n or len(ids) != int(counts.sum()) != len(weights):
        raise ValueError(f"mixture {row[0]}/{row[1]} has inconsistent component arrays")
    sources = []
    at = 0
    for size in counts.tolist():
        sources.append(dict(zip(ids[at : at + size], weights[at : at + size], strict=True)))
        at += size
    return ComponentBuffer.from_arrays(float(row[2]), raw, mu, c6, sources)


def _observation_of(row: tuple[Any, ...]) -> Observation:
    label, name, action, task, time, mean, cov, enclosed = row
    return Observation(
        label,
        np.frombuffer(mean, dtype=np.float64),
        np.frombuffer(cov, dtype=np.float64).reshape(3, 3),
        action,
        task,
        time,
        name,
        None if enclosed is None else bool(enclosed),
    )


# ------------------------------------------------------------------- JSON Lines


def read_observations(path: str | Path) -> list[Observation]:
    """Return the observations of a JSON Lines file ("-" = stdin); RecordError at file:line.

    The file is read a line at a time, so memory grows with the observations, not with
    the file; a line longer than :data:`MAX_LINE_BYTES` is refused without reading it to
    its end. Blank lines are skipped. The first bad line raises, so a caller commits
    nothing of a bad file.
    """
    shown = "<stdin>" if str(path) == "-" else str(path)
    with contextlib.ExitStack() as stack:
        if str(path) == "-":
            handle = sys.stdin.buffer
        else:
            try:
                handle = stack.enter_context(Path(path).open("rb"))
            except OSError as exc:
                raise SourceError(
                    f"cannot read the observations: {exc.strerror or exc}", shown
                ) from None
        return list(_observations_in(handle, shown))


def _observations_in(handle: Any, shown: str) -> Iterator[Observation]:
    """Yield the observations of an open binary JSON Lines stream, named shown in errors."""
    number = 0
    while True:
        try:
            raw = handle.readline(MAX_LINE_BYTES + 1)
        except OSError as exc:
            raise SourceError(
                f"cannot read the observations: {exc.strerror or exc}", shown, number + 1
            ) from None
        if not raw:
            return
        number += 1
        if len(raw) > MAX_LINE_BYTES and not raw.endswith(b"\n"):
            raise RecordError(
                f"the line is longer than {MAX_LINE_BYTES} bytes (1 MiB): expected one "
                "observation, a JSON object, a line; is this the right file?",
                shown,
                number,
            )
        try:
            line = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise RecordError(
                f"the line is not UTF-8 text (byte {exc.start + 1})", shown, number
            ) from None
        line = line.rstrip("\r\n")
        if not line.strip():
            continue
        nul = line.find("\x00")
        if nul >= 0:
            raise RecordError(
                "binary data (a NUL byte): expected a JSON object a line; is this the right file?",
                shown,
                number,
                nul + 1,
            )
        excerpt = line if len(line) <= 160 else line[:157] + "..."
        try:
            record = load_json(line)
        except json.JSONDecodeError as exc:
            column = exc.colno if exc.colno <= len(excerpt) + 1 else None
            raise RecordError(
                f"not a JSON object: {exc.msg}", shown, number, column, excerpt
            ) from None
        try:
            yield Observation.from_json(record)
        except ObservationError as exc:
            raise RecordError(str(exc), shown, number, None, excerpt) from None


def write_observations(path: str | Path, observations: Iterable[Observation]) -> int:
    """Write observations as JSON Lines atomically; return how many were written."""
    count = 0
    with atomic_output(path) as temp, temp.open("w", encoding="utf-8") as handle:
        for obs in observations:
            handle.write(json.dumps(obs.to_json()) + "\n")
            count += 1
    return count
