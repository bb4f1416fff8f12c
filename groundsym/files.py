"""Atomic file output: a temporary file in the target's folder, flushed, then renamed.

Every file groundsym writes goes through here, so that a reader never sees half a
file and a failed write leaves the old file (or nothing) behind:

- :func:`write_text_atomic`, :func:`write_bytes_atomic` and :func:`write_json_atomic`
  for content in memory;
- :func:`atomic_output` for writers that need a path of their own (matplotlib's
  ``savefig``, image writers, SQLite): it yields the temporary path and publishes
  it when the ``with`` block ends without an exception.

:func:`parse_json` reads back what was written: bad JSON becomes the caller's
:class:`~groundsym.errors.SourceError` at the offending line and column, quoted with
:func:`source_line`.

The temporary file (``.NAME.XXXX`` plus a suffix) lives in the target's folder, so
the final :func:`os.replace` is a rename within one file system. It is written to
disk (fsync) before the rename and removed on any failure. A missing folder raises
:class:`~groundsym.errors.InputError` saying to create it.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from groundsym.errors import InputError, SourceError

__all__ = [
    "atomic_output",
    "parse_json",
    "source_line",
    "write_bytes_atomic",
    "write_json_atomic",
    "write_text_atomic",
]


@contextlib.contextmanager
def atomic_output(
    path: str | Path, suffix: str = ".tmp", *, overwrite: bool = True
) -> Iterator[Path]:
    """Yield a temporary path beside path; on success it becomes path, on failure it is removed.

    The suffix is the temporary file's ending (``".png"`` lets a writer infer the
    format from it). With ``overwrite=False`` an existing path is kept as it is (the
    new file is linked into place only where none exists yet), for files that must
    be created once, however many processes race to create them.
    """
    target = Path(path)
    folder = target.parent
    try:
        handle, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=folder)
    except FileNotFoundError:
        if folder.is_dir():
            raise
        raise InputError(f"{path}: the folder {folder} does not exist; create it first") from None
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        _sync(temporary)
        if overwrite:
            os.replace(temporary, target)
        else:
            _publish_new(temporary, target)
    finally:
        temporary.unlink(missing_ok=True)


def write_text_atomic(path: str | Path, text: str, *, encoding: str = "utf-8") -> Path:
    """Write text to path atomically; return the path written."""
    target = Path(path)
    with atomic_output(target) as temporary:
        temporary.write_text(text, encoding=encoding)
    return target


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write bytes to path atomically; return the path written."""
    target = Path(path)
    with atomic_output(target) as temporary:
        temporary.write_bytes(data)
    return target


def write_json_atomic(path: str | Path, data: Any, *, indent: int = 1) -> Path:
    """Write data as indented JSON to path atomically; return the path written.

    Nothing is written when data cannot be turned into JSON.
    """
    return write_text_atomic(path, json.dumps(data, indent=indent) + "\n")


def _sync(path: Path) -> None:
    # Flush the finished file to disk so that the rename never publishes an empty file.
    handle = os.open(path, os.O_RDWR)
    try:
        os.fsync(handle)
    finally:
        os.close(handle)


def _publish_new(temporary: Path, target: Path) -> None:
    try:
        os.link(temporary, target)
    except FileExistsError:
        pass  # created meanwhile by someone else: theirs stands
    except OSError:
        # A file system without hard links: fall back to a rename where none exists yet.
        if not target.exists():
            os.replace(temporary, target)


def _expected_json(reason: str) -> str:
    return f"expected JSON: {reason}"


def parse_json(
    text: str,
    path: str | Path | None,
    error: type[SourceError],
    message: Callable[[str], str] = _expected_json,
) -> Any:
    """Return the JSON value in text, or raise error at the offending line with a caret.

    ``message`` turns the decoder's reason (``"Expecting value"``) into the error's
    message; the default reads ``expected JSON: Expecting value``.
    """
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        source = source_line(text, exc.lineno)
        raise error(message(exc.msg), path, exc.lineno, exc.colno, source) from None


def source_line(text: str | None, number: int) -> str | None:
    """Return line number (1-based) of text, or None when there is no text or no such line."""
    if text is None or number <= 0:
        return None
    lines = text.splitlines()
    return lines[number - 1] if number <= len(lines) else None
