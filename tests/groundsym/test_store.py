import dataclasses
import errno
import io
import sqlite3
import subprocess
import sys
import textwrap
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from groundsym.errors import InputError, MemoryFileError, RecordError, UnknownNameError
from groundsym.memory import MemorySettings, replay
from groundsym.observation import Observation
from groundsym.store import (
    BUSY_TIMEOUT,
    MAX_LINE_BYTES,
    SCHEMA_VERSION,
    open_memory,
    read_observations,
    write_observations,
)

DATA = Path(__file__).parent.parent / "data" / "memory"


def observations(n: int, seed: int = 0) -> list[Observation]:
    rng = np.random.default_rng(seed)
    return [
        Observation.isotropic(
            str(rng.choice(["cup", "milk", "plate"])),
            rng.uniform(0, 2, 3),
            0.03,
            str(rng.choice(["seen", "pickup", "putdown"])),
            object=f"o-{rng.integers(0, 5)}",
            time=float(k),
            enclosed=[None, True, False][int(rng.integers(3))],
        )
        for k in range(n)
    ]


def same_memory(a: object, b: object) -> bool:
    assert hasattr(a, "buffers") and hasattr(b, "buffers")
    keys = set(a.buffers()) | set(b.buffers())
    return all(a.mixture(label, kind).same_as(b.mixture(label, kind)) for kind, label in keys)


def test_reopening_gives_identical_mixtures_and_replay_rebuilds_them(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    batch = observations(300)
    with open_memory(path, MemorySettings(0.95, 0.05, 2.0), create=True) as memory:
        assert memory.add(batch[:120]) == 120
        assert memory.add(batch[120:]) == 180
        live = memory.memory
    with open_memory(path) as memory:
        assert memory.settings == MemorySettings(0.95, 0.05, 2.0)
        assert memory.memory.observation_count() == 300
        assert same_memory(memory.memory, live)
        assert same_memory(memory.replay(), live)
        assert same_memory(replay(batch, memory.settings), live)
        latest = memory.memory.latest_observations()
        assert latest.keys() == live.latest_observations().keys()
        for name, obs in latest.items():
            assert obs.time == live.latest_observations()[name].time
        assert [o.time for o in memory.observations()] == [o.time for o in batch]
        # Continuing after a reopen equals continuing without one.
        more = observations(50, seed=1)
        memory.add(more)
        live.add_many(more)
        assert same_memory(memory.memory, live)
        memory.rebuild()
        assert same_memory(memory.memory, live)


def test_the_file_is_sqlite_in_wal_mode_with_a_schema_version(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    open_memory(path, create=True).close()
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION == 2
    meta = dict(db.execute("SELECT key, value FROM meta"))
    assert meta["schema_version"] == "2"
    assert meta["format"] == "groundsym-memory"
    db.close()


def test_a_missing_file_is_not_created_without_create(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    with pytest.raises(MemoryFileError) as error:
        open_memory(path)
    assert str(error.value) == (
        f"{path}: no such memory file; create it by adding observations (`groundsym memory add`)"
    )
    assert not path.exists()


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (b"", "not a groundsym memory (not an SQLite database)"),
        (b"hello world\n" * 20, "not a groundsym memory (not an SQLite database)"),
    ],
)
def test_non_sqlite_files_are_refused_and_left_untouched(
    tmp_path: Path, content: bytes, reason: str
) -> None:
    path = tmp_path / "m.db"
    path.write_bytes(content)
    with pytest.raises(MemoryFileError) as error:
        open_memory(path, create=True)
    assert str(error.value).startswith(f"{path}: {reason}; the file was left untouched")
    assert path.read_bytes() == content


def test_a_foreign_sqlite_database_is_refused_and_left_untouched(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE songs (title TEXT)")
    db.commit()
    db.close()
    before = path.read_bytes()
    with pytest.raises(MemoryFileError, match="an SQLite database, but not a groundsym memory"):
        open_memory(path)
    assert path.read_bytes() == before


def test_a_corrupt_memory_is_refused_and_left_untouched(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    with open_memory(path, create=True) as memory:
        memory.add(observations(400))
    data = bytearray(path.read_bytes())
    data[200:] = b"\x13" * (len(data) - 200)
    path.write_bytes(bytes(data))
    with pytest.raises(MemoryFileError, match="the file was left untouched"):
        open_memory(path)
    assert path.read_bytes() == bytes(data)


def test_a_newer_schema_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    open_memory(path, create=True).close()
    db = sqlite3.connect(path)
    db.execute("PRAGMA user_version = 7")
    db.close()
    with pytest.raises(MemoryFileError) as error:
        open_memory(path)
    assert str(error.value) == (
        f"{path}: the memory has schema version 7, this groundsym reads version 2; "
        "upgrade groundsym to read it"
    )


def test_settings_cannot_change(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    open_memory(path, MemorySettings(0.9, 0.1, 1.0), create=True).close()
    with pytest.raises(MemoryFileError) as error:
        open_memory(path, MemorySettings(0.8, 0.1, 1.0))
    assert str(error.value) == (
        f"{path}: the memory was created with gamma=0.9, prune_below=0.1, merge_below=1, got "
        "gamma=0.8, prune_below=0.1, merge_below=1; a memory's settings cannot change: leave "
        "them out, or create a new memory file"
    )


def test_a_failed_write_adds_nothing(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    with open_memory(path, create=True) as memory:
        memory.add(observations(20))
        before = memory.memory.copy()
        db = sqlite3.connect(path)
        db.execute(
            "CREATE TRIGGER refuse BEFORE INSERT ON observations WHEN NEW.label = 'boom' "
            "BEGIN SELECT RAISE(ABORT, 'refused'); END"
        )
        db.commit()
        db.close()
        bad = [*observations(5, seed=2), Observation.isotropic("boom", [0, 0, 0], 0.1, "pickup")]
        with pytest.raises(MemoryFileError) as error:
            memory.add(bad)
        assert str(error.value) == (f"{path}: cannot write the memory (refused); nothing was added")
        assert memory.memory.observation_count() == 20
        assert same_memory(memory.memory, before)
    with open_memory(path) as memory:
        assert memory.memory.observation_count() == 20
        assert same_memory(memory.memory, before)


def test_a_crash_mid_write_loses_no_committed_observation(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    script = textwrap.dedent(
        f"""
        import os, sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_store import observations
        from groundsym.store import open_memory
        memory = open_memory({str(path)!r}, create=True)
        memory.add(observations(30))
        db = memory._db
        db.execute("BEGIN IMMEDIATE")
        db.execute("DELETE FROM mixtures")
        db.execute("UPDATE meta SET value = '999' WHERE key = 'observations'")
        os._exit(9)  # dies in the middle of a transaction
        """
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert run.returncode == 9, run.stderr
    with open_memory(path) as memory:
        assert memory.memory.observation_count() == 30
        assert same_memory(memory.memory, memory.replay())


def test_a_reader_sees_the_last_commit_while_a_writer_is_writing(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    with open_memory(path, create=True) as writer:
        writer.add(observations(10))
        db = sqlite3.connect(path, isolation_level=None)
        db.execute("BEGIN IMMEDIATE")
        db.execute("UPDATE meta SET value = '11' WHERE key = 'observations'")
        with open_memory(path) as reader:
            assert reader.memory.observation_count() == 10
        db.execute("ROLLBACK")
        db.close()


def test_jsonl_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "o.jsonl"
    batch = observations(12)
    assert write_observations(path, batch) == 12
    back = read_observations(path)
    assert [o.to_json() for o in back] == [o.to_json() for o in batch]
    assert len(read_observations(DATA / "kitchen.jsonl")) == 90


def test_a_bad_json_line_names_file_line_and_column(tmp_path: Path) -> None:
    path = tmp_path / "o.jsonl"
    path.write_text('{"label": "cup", "mean": [0, 0, 0], "sigma": 0.1}\n\n{"label": "cup",\n')
    with pytest.raises(RecordError) as error:
        read_observations(path)
    assert str(error.value) == (
        f"{path}:3:17: not a JSON object: Expecting property name enclosed in double quotes"
        '\n    {"label": "cup",\n                    ^'
    )


def test_a_bad_observation_names_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "o.jsonl"
    line = '{"label": "cup", "mean": [0, 0, 0], "cov": [[1, 0, 0], [0, -1, 0], [0, 0, 1]]}'
    path.write_text('{"label": "cup", "mean": [0, 0, 0], "sigma": 0.1}\n' + line + "\n")
    with pytest.raises(RecordError) as error:
        read_observations(path)
    assert str(error.value) == (
        f"{path}:2: cov must be positive-definite (m², all eigenvalues > 0), "
        f"got eigenvalues [-1.0, 1.0, 1.0]\n    {line}"
    )


# -- finding 4: one accepted observation poisons the memory: remove and export repair it ----


@pytest.mark.parametrize("settings", [MemorySettings(0.95, 0.05, 2.0), MemorySettings(1, 0, 0)])
def test_poisoned_memory_remove_leaves_the_mixtures_of_the_remaining_observations(
    tmp_path: Path, settings: MemorySettings
) -> None:
    path = tmp_path / "m.db"
    batch = observations(300)
    with open_memory(path, settings, create=True) as memory:
        memory.add(batch)
        held = memory.memory  # the object a caller holds stays the live state
        removed = memory.remove(ids=[1, 7, 150], objects=["o-3"], labels=[])
        ids = {1, 7, 150} | {i for i, o in enumerate(batch, 1) if o.object == "o-3"}
        assert [i for i, _ in removed] == sorted(ids)
        assert [o.to_json() for _, o in removed] == [batch[i - 1].to_json() for i in sorted(ids)]
        rest = [o for i, o in enumerate(batch, 1) if i not in ids]
        assert memory.memory is held
        assert memory.memory.observation_count() == len(rest)
        assert same_memory(memory.memory, replay(rest, settings))
        # Continuing after a removal equals continuing a memory that never had them.
        memory.add(observations(40, seed=5))
        expected = replay([*rest, *observations(40, seed=5)], settings)
        assert same_memory(memory.memory, expected)
    with open_memory(path) as memory:
        assert same_memory(memory.memory, expected)
        assert [o.to_json() for o in memory.observations()] == [
            o.to_json() for o in [*rest, *observations(40, seed=5)]
        ]
        assert memory.memory.latest_observations().keys() == expected.latest_observations().keys()
        assert [memory.memory.object_of(i) for i in range(1, len(rest) + 41)] == [
            expected.object_of(i) for i in range(1, len(rest) + 41)
        ]
        # Removing a whole class leaves no mixture of it, as if it had never been added.
        memory.remove(labels=["milk"])
        assert "milk" not in memory.memory.classes("support") + memory.memory.classes("seen")
        assert same_memory(memory.memory, memory.replay())


def test_poisoned_memory_remove_refuses_an_empty_selection(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    with open_memory(path, create=True) as memory:
        memory.add(observations(20))
        with pytest.raises(InputError) as error:
            memory.remove()
        assert str(error.value) == (
            "nothing to remove: select observations with --id, --object or --label"
        )
        with pytest.raises(InputError) as error:
            memory.remove(ids=[3, 21])
        assert str(error.value) == "no observation with id 21: the memory holds ids 1 to 20"
        with pytest.raises(UnknownNameError) as error:
            memory.remove(objects=["o-9"], labels=["cup"])
        assert str(error.value).startswith("unknown object 'o-9' (known: o-0, ")
        assert memory.memory.observation_count() == 20
    with open_memory(path) as memory:
        assert memory.memory.observation_count() == 20


def test_poisoned_memory_remove_is_all_or_nothing(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    with open_memory(path, create=True) as memory:
        memory.add(observations(30))
        before = memory.memory.copy()
        db = sqlite3.connect(path)
        db.execute(
            "CREATE TRIGGER refuse BEFORE INSERT ON mixtures WHEN NEW.label = 'plate' "
            "BEGIN SELECT RAISE(ABORT, 'refused'); END"
        )
        db.commit()
        db.close()
        with pytest.raises(MemoryFileError) as error:
            memory.remove(labels=["cup"], ids=[2])
        assert str(error.value) == f"{path}: cannot write the memory (refused); nothing was removed"
        assert same_memory(memory.memory, before)
        assert memory.memory.observation_count() == 30
    with open_memory(path) as memory:
        assert memory.memory.observation_count() == 30
        assert same_memory(memory.memory, before)


# -- finding 5: concurrent writers and scale ----------------------------------------------


def test_concurrent_writers_a_second_writer_adds_after_the_first(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    first, second = observations(40), observations(30, seed=3)
    open_memory(path, create=True).close()
    with open_memory(path) as one, open_memory(path) as two:
        assert one._db.execute("PRAGMA busy_timeout").fetchone()[0] == BUSY_TIMEOUT * 1000
        held = two.memory
        assert one.add(first) == 40
        assert two.add(second) == 30  # it had read the memory before the first committed
        assert two.memory is held
        expected = replay([*first, *second], two.settings)
        assert same_memory(two.memory, expected)
        assert [(i, o.to_json()) for i, o in two.remove(ids=[1])] == [(1, first[0].to_json())]
        assert one.add(observations(5, seed=4)) == 5
        expected = replay([*first[1:], *second, *observations(5, seed=4)], one.settings)
        assert same_memory(one.memory, expected)
    with open_memory(path) as memory:
        assert same_memory(memory.memory, expected)


def test_concurrent_writers_a_second_writer_waits_for_the_lock(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    open_memory(path, create=True).close()
    holder = sqlite3.connect(path, isolation_level=None)
    holder.execute("BEGIN IMMEDIATE")  # another writer, mid-transaction
    outcome: list[object] = []

    def add() -> None:
        try:
            with open_memory(path) as memory:
                outcome.append(memory.add(observations(10)))
        except Exception as exc:  # reported to the test below
            outcome.append(exc)

    writer = threading.Thread(target=add)
    writer.start()
    writer.join(1.0)
    assert outcome == []  # still waiting for its turn, not failed
    holder.execute("COMMIT")
    holder.close()
    writer.join()
    assert outcome == [10]
    with open_memory(path) as memory:
        assert memory.memory.observation_count() == 10


class _EndlessLine(io.RawIOBase):
    """A stream of one line that never ends (guarded: a reader of it all fails)."""

    def __init__(self) -> None:
        self.given = 0

    def readable(self) -> bool:
        return True

    def readinto(self, buffer: Any) -> int:
        if self.given > 64 << 20:
            raise OSError(errno.EFBIG, "read the whole endless line")
        head = b'{"label": "cup", "task": "' if self.given == 0 else b""
        data = head + b"x" * (len(buffer) - len(head))
        buffer[: len(data)] = data
        self.given += len(data)
        return len(data)


def test_concurrent_writers_and_scale_a_line_is_capped_and_streamed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "o.jsonl"
    good = '{"label": "cup", "mean": [0, 0, 0], "sigma": 0.1}\n'
    long = '{"label": "cup", "mean": [0, 0, 0], "sigma": 0.1, "task": "' + "x" * MAX_LINE_BYTES
    path.write_text(good + long + '"}\n')
    with pytest.raises(RecordError) as error:
        read_observations(path)
    assert str(error.value) == (
        f"{path}:2: the line is longer than 1048576 bytes (1 MiB): expected one observation, "
        "a JSON object, a line; is this the right file?"
    )
    # A line of exactly the cap is read.
    start = '{"label": "cup", "mean": [0, 0, 0], "sigma": 0.1, "task": "'
    task = "x" * (MAX_LINE_BYTES - len(start) - 2)
    path.write_text(good + start + task + '"}\n')
    assert [o.task for o in read_observations(path)] == [None, task]
    # Standard input is read a line at a time: an endless line fails at the cap.
    stream = _EndlessLine()
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BufferedReader(stream)))
    with pytest.raises(RecordError, match=r"^<stdin>:1: the line is longer than 1048576 bytes"):
        read_observations("-")
    assert stream.given < 2 * MAX_LINE_BYTES


def _as_version_1(path: Path) -> None:
    """Turn a memory into one written before containment (schema version 1)."""
    db = sqlite3.connect(path)
    db.execute("ALTER TABLE observations DROP COLUMN enclosed")
    db.execute("PRAGMA user_version = 1")
    db.execute("UPDATE meta SET value = '1' WHERE key = 'schema_version'")
    db.commit()
    db.close()


def test_containment_is_stored_and_read_back(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    batch = observations(40)
    assert {o.enclosed for o in batch} == {None, True, False}
    with open_memory(path, create=True) as memory:
        memory.add(batch)
    with open_memory(path) as memory:
        assert [o.enclosed for o in memory.observations()] == [o.enclosed for o in batch]
        live = replay(batch, memory.settings)
        for kind, label in live.buffers():
            stored = memory.memory.mixture(label, kind)
            for source in stored.sources:
                assert memory.memory.containment(source) == live.containment(source)


def test_a_version_1_memory_is_read_and_upgraded_by_its_first_write(tmp_path: Path) -> None:
    path = tmp_path / "m.db"
    old = [dataclasses.replace(o, enclosed=None) for o in observations(20)]
    with open_memory(path, create=True) as memory:
        memory.add(old)
    _as_version_1(path)
    with open_memory(path) as memory:  # read as it is: nothing known about containment
        assert [o.to_json() for o in memory.observations()] == [o.to_json() for o in old]
        assert all(memory.memory.containment(s) == (0.0, 0.0) for s in _sources(memory))
    assert sqlite3.connect(path).execute("PRAGMA user_version").fetchone()[0] == 1
    new = observations(5, seed=3)
    with open_memory(path) as memory:
        memory.add(new)
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == 2
    assert db.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone() == ("2",)
    db.close()
    with open_memory(path) as memory:
        got = [o.enclosed for o in memory.observations()]
    assert got == [None] * 20 + [o.enclosed for o in new]


def _sources(memory: Any) -> list[Any]:
    return [
        s
        for kind, label in memory.memory.buffers()
        for s in memory.memory.mixture(label, kind).sources
    ]


def test_the_stops_in_transit_are_found_again_when_the_memory_is_reopened(tmp_path: Path) -> None:
    stops = [
        Observation.isotropic("milk", [x, 0.0, 0.8], 0.02, action, object="milk-1", task=task)
        for x, action, task in (
            (0.0, "pickup", "shopping"),
            (1.0, "putdown", "shopping"),
            (1.0, "pickup", "shopping"),
            (0.0, "putdown", "shopping"),
            (0.0, "pickup", "breakfast"),
        )
    ]
    path = tmp_path / "m.db"
    with open_memory(path, create=True) as memory:
        memory.add(stops)
        assert memory.memory.transit() == frozenset({2, 3})
    with open_memory(path) as memory:
        assert memory.memory.transit() == frozenset({2, 3})
