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
:class:`~groundsym.errors.InputError` saying to create it. Nothing a user has at the
output path is destroyed: ``-`` means standard output, and a character device
(``/dev/null``) or a FIFO is streamed to, never replaced; a symlink is written through
(the link stays); a file keeps its permission bits, and a new one follows the umask.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

from groundsym.errors import InputError, SourceError
from groundsym.nesting import MAX_JSON_DEPTH, json_too_deep

TYPE_CHECKING = False
if TYPE_CHECKING:
    from typing import Any, Final

__all__ = [
    "WRITE_ERRORS",
    "atomic_output",
    "check_writable",
    "decode_text",
    "load_json",
    "parse_json",
    "same_file",
    "source_line",
    "write_bytes_atomic",
    "write_json_atomic",
    "write_text_atomic",
]


#: The output name that means standard output.
STDOUT: Final = "-"


def same_file(a: str | Path, b: str | Path) -> bool:
    """Return True when two paths name one existing file (the same device and inode)."""
    if STDOUT in (str(a), str(b)):
        return False
    try:
        first, second = os.stat(a), os.stat(b)
    except OSError:
        return False
    return (first.st_dev, first.st_ino) == (second.st_dev, second.st_ino)


def check_writable(path: str | Path) -> None:
    """Raise InputError unless path can be written.

    It can when it is ``-``, a device, a FIFO, or a file whose folder exists and may be
    written.
    """
    target = Path(path)
    if _output_kind(target) == "stream":
        return
    real = Path(os.path.realpath(target))
    folder = real.parent
    if not folder.is_dir():
        raise InputError(f"{path}: the folder {folder} does not exist; create it first")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{path}: the folder {folder} may not be written")
    import tempfile  # here, not at the top: a command that writes nothing never loads it

    try:  # access() answers yes to root everywhere: try a nameless file (Linux) or a named one
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise InputError(f"{path}: cannot write in the folder {folder}: {exc.strerror}") from None


#: What a write of a file that could be opened fails with: the device or the quota is full,
#: the file too big, the disk failing.
WRITE_ERRORS: Final = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO})


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _output_kind(target: Path) -> str:
    """Return "stream" (standard output, a character device, a FIFO), "file" or "new"."""
    if str(target) == STDOUT:
        return "stream"
    try:
        mode = os.stat(target).st_mode  # through a symlink, to what it points at
    except FileNotFoundError:
        return "new"
    except OSError as exc:
        raise InputError(f"{target}: cannot write there: {exc.strerror}") from None
    if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
        return "stream"
    if stat.S_ISDIR(mode):
        raise InputError(f"{target}: is a folder; name a file to write")
    if not stat.S_ISREG(mode):
        raise InputError(f"{target}: not a regular file, a character device or a FIFO")
    return "file"


def _stream(temporary: Path, target: Path) -> None:
    """Copy a finished temporary file to standard output, a device or a FIFO."""
    data = temporary.read_bytes()
    try:
        if str(target) == STDOUT:
            sys.stdout.flush()
            sys.stdout.buffer.write(data)
            sys.stdout.buffer.flush()
        else:
            with open(target, "wb") as stream:
                stream.write(data)
    except OSError as exc:
        where = "standard output" if str(target) == STDOUT else str(target)
        raise InputError(f"{where}: cannot write: {exc.strerror}") from None


@contextlib.contextmanager
def atomic_output(
    path: str | Path, suffix: str = ".tmp", *, overwrite: bool = True
) -> Iterator[Path]:
    """Yield a temporary path beside path; on success it becomes path, on failure it is removed.

    The suffix is the temporary file's ending (``".png"`` lets a writer infer the
    format from it). With ``overwrite=False`` an existing path is kept as it is (the
    new file is linked into place only where none exists yet), for files that must
    be created once, however many processes race to create them.

    What sits at path is respected: ``-`` (standard output), a character device or a
    FIFO gets the finished content streamed to it, never replaced; a symlink is
    written through to its target, the link itself stays; an existing file keeps its
    permission bits, and a new file gets those the umask allows (``0o666 & ~umask``).
    A folder or any other kind of file at path is refused with an InputError.
    """
    import tempfile

    target = Path(path)
    kind = _output_kind(target)
    if kind == "stream":
        handle, name = tempfile.mkstemp(prefix="groundsym-", suffix=suffix)
        os.close(handle)
        temporary = Path(name)
        try:
            yield temporary
            _stream(temporary, target)
        finally:
            temporary.unlink(missing_ok=True)
        return
    real = Path(os.path.realpath(target)) if target.is_symlink() else target
    mode = stat.S_IMODE(os.stat(real).st_mode) if kind == "file" else 0o666 & ~_umask()
    folder = real.parent
    try:
        handle, name = tempfile.mkstemp(prefix=f".{real.name}.", suffix=suffix, dir=folder)
    except FileNotFoundError as exc:
        if folder.is_dir():  # a folder that takes no files, as /proc
            raise InputError(
                f"{path}: cannot write in the folder {folder}: {exc.strerror}"
            ) from None
        raise InputError(f"{path}: the folder {folder} does not exist; create it first") from None
    except PermissionError:
        raise InputError(
            f"{path}: cannot write in the folder {folder}: permission denied"
        ) from None
    except OSError as exc:
        raise InputError(f"{path}: cannot write in the folder {folder}: {exc.strerror}") from None
    os.close(handle)
    temporary = Path(name)
    try:
        try:
            yield temporary
        except OSError as exc:
            if exc.errno not in WRITE_ERRORS:
                raise
            raise InputError(f"{path}: cannot write: {exc.strerror}") from None
        try:
            os.chmod(temporary, mode)
            _sync(temporary)
            if overwrite:
                os.replace(temporary, real)
            else:
                _publish_new(temporary, real)
        except OSError as exc:
            raise InputError(f"{path}: cannot write: {exc.strerror}") from None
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
    import json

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


def load_json(text: str) -> Any:
    """Return the JSON value in text; JSONDecodeError also for nesting deeper than the bound.

    The nesting is measured before decoding (:mod:`groundsym.nesting`), so that no
    depth of arrays or objects ends in a RecursionError.
    """
    import json  # here, not at the top: reading PDDL never needs it

    deep = json_too_deep(text)
    if deep is not None:
        raise json.JSONDecodeError(
            f"arrays and objects nested deeper than {MAX_JSON_DEPTH} levels", text, deep
        )
    return json.loads(text)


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
    import json

    try:
        return load_json(text)
    except json.JSONDecodeError as exc:
        source = source_line(text, exc.lineno)
        raise error(message(exc.msg), path, exc.lineno, exc.colno, source) from None


def decode_text(
    data: bytes, path: str | Path | None, error: type[SourceError], expected: str
) -> str:
    """Return data decoded as UTF-8, or raise error at the first byte that is not.

    expected names what the file should hold ("a JSON symbols file").
    """
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[: exc.start]
        raise error(
            f"not a text file: byte 0x{data[exc.start]:02x} is not UTF-8; expected {expected}",
            path,
            before.count(b"\n") + 1,
            exc.start - (before.rfind(b"\n") + 1) + 1,
        ) from None


def source_line(text: str | None, number: int) -> str | None:
    """Return line number (1-based) of text, or None when there is no text or no such line."""
    if text is None or number <= 0:
        return None
    lines = text.splitlines()
    return lines[number - 1] if number <= len(lines) else None
