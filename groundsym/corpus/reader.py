"""Streaming corpus files: gzip (by magic bytes, multi-member) or plain text, in blocks of lines.

Gzip is inflated with ISA-L's igzip (several times faster than zlib); the member trailer's
CRC and length are checked, a stream that ends inside a member is reported as cut short
or damaged (the two look alike: damage can hide the member's end),
and each block holds whole lines only, so a caller can scan it as one buffer.
"""

from __future__ import annotations

import contextlib
import queue
import sys
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

from isal import igzip_lib

from groundsym.errors import CorpusError

__all__ = [
    "GZIP_MAGIC",
    "READ_SIZE",
    "Block",
    "is_gzip",
    "iter_blocks",
    "iter_blocks_ahead",
    "iter_chunks",
]

GZIP_MAGIC = b"\x1f\x8b"

#: File bytes read at a time: small enough that inflated chunks stay in the CPU cache
#: while they are scanned (256 KiB measured fastest), and the progress granularity.
READ_SIZE = 1 << 18

Progress = Callable[[int], None]

#: What the inflater raises on a corrupt stream (isal has no type stubs, hence Any).
_INFLATE_ERRORS: tuple[Any, ...] = (igzip_lib.IsalError,)


@dataclass(frozen=True, slots=True)
class Block:
    """Whole lines of a corpus file: ``data[start:end]`` (end is just past a newline or EOF)."""

    data: bytes
    start: int
    end: int


def is_gzip(path: str | Path) -> bool:
    """Return whether the file at path starts with the gzip magic bytes."""
    with open(path, "rb") as fh:
        return fh.read(2) == GZIP_MAGIC


def iter_chunks(
    path: str | Path, on_progress: Progress | None = None, read_size: int = READ_SIZE
) -> Iterator[bytes]:
    """Yield the decompressed bytes of the file at path, chunk by chunk (not line-aligned).

    on_progress(n) is called with the number of file bytes consumed since its last call.
    Raises CorpusError when the file cannot be read or its gzip stream is cut short or
    corrupt; the message names the file and how far it got.
    """
    p = Path(path)
    try:
        fh = open(p, "rb")  # noqa: SIM115 - closed in the finally below, across yields
    except OSError as exc:
        raise CorpusError(f"{p}: cannot open the corpus file: {exc.strerror or exc}") from None
    try:
        head = fh.read(2)
        if head != GZIP_MAGIC:
            yield from _plain(fh, head, on_progress, read_size)
        else:
            yield from _gzip(p, fh, head, on_progress, read_size)
    except OSError as exc:
        raise CorpusError(f"{p}: cannot read the corpus file: {exc.strerror or exc}") from None
    finally:
        fh.close()


def _plain(fh: BinaryIO, head: bytes, on_progress: Progress | None, size: int) -> Iterator[bytes]:
    data = head + fh.read(size)
    while data:
        if on_progress is not None:
            on_progress(len(data))
        yield data
        data = fh.read(size)


def _gzip(
    path: Path, fh: BinaryIO, head: bytes, on_progress: Progress | None, size: int
) -> Iterator[bytes]:
    consumed = 0  # compressed bytes the inflater has finished with
    produced = 0  # decompressed bytes so far
    members = 1
    inflater = igzip_lib.IgzipDecompressor(flag=igzip_lib.DECOMP_GZIP)
    data = head + fh.read(size)
    while data:
        if on_progress is not None:
            on_progress(len(data))
        while data:
            try:
                out = inflater.decompress(data)
            except _INFLATE_ERRORS as exc:
                raise CorpusError(
                    f"{path}: corrupt gzip stream in member {members} after {consumed:,} "
                    f"compressed bytes ({produced:,} bytes decompressed): {exc}; the file is "
                    f"damaged, download it again"
                ) from None
            if out:
                produced += len(out)
                yield out
            if not inflater.eof:
                consumed += len(data)
                break
            rest = inflater.unused_data
            consumed += len(data) - len(rest)
            if not rest:
                # The member ended exactly where the read did: another member or the end.
                rest = fh.read(size)
                if not rest:
                    return
                if on_progress is not None:
                    on_progress(len(rest))
            if rest[:1] == b"\x00" and _only_zeros(rest, fh, size):
                return  # zero padding after the last member, as gzip allows
            if not rest.startswith(GZIP_MAGIC[: len(rest)]):
                raise CorpusError(
                    f"{path}: expected another gzip member or the end of the file after "
                    f"{consumed:,} compressed bytes, found other data; the file is damaged"
                )
            members += 1
            inflater = igzip_lib.IgzipDecompressor(flag=igzip_lib.DECOMP_GZIP)
            data = rest
        data = fh.read(size)
    raise CorpusError(
        f"{path}: the gzip stream ends inside member {members} after {consumed:,} compressed "
        f"bytes ({produced:,} bytes decompressed): the file was cut short or damaged before "
        "its end; download it again"
    )


def _only_zeros(rest: bytes, fh: BinaryIO, size: int) -> bool:
    if rest.strip(b"\x00"):
        return False
    while block := fh.read(size):
        if block.strip(b"\x00"):
            return False
    return True


def iter_blocks(
    path: str | Path, on_progress: Progress | None = None, read_size: int = READ_SIZE
) -> Iterator[Block]:
    """Yield the file's text as Blocks of whole lines, in order, without copying big chunks.

    A line split across two chunks is joined into a small block of its own; the last line
    may lack its newline.
    """
    tail = b""
    for chunk in iter_chunks(path, on_progress, read_size):
        first = chunk.find(b"\n")
        if first < 0:
            tail += chunk
            continue
        start = 0
        if tail:
            joined = tail + chunk[: first + 1]
            yield Block(joined, 0, len(joined))
            start = first + 1
        last = chunk.rfind(b"\n") + 1
        if last > start:
            yield Block(chunk, start, last)
        tail = chunk[last:]
    if tail:
        yield Block(tail, 0, len(tail))


#: How many blocks the reading thread of :func:`iter_blocks_ahead` keeps ready.
AHEAD = 8
#: The interpreter's thread switch interval (s) while a file is read ahead: a short one
#: hands the GIL to the reading thread soon after its inflate returns, so it keeps ahead.
SWITCH_INTERVAL = 0.0005

_switch_lock = threading.Lock()
_switch_users = 0
_switch_saved = 0.0


def _shorten_switch_interval() -> None:
    global _switch_users, _switch_saved
    with _switch_lock:
        if _switch_users == 0:
            _switch_saved = sys.getswitchinterval()
            sys.setswitchinterval(min(_switch_saved, SWITCH_INTERVAL))
        _switch_users += 1


def _restore_switch_interval() -> None:
    global _switch_users
    with _switch_lock:
        _switch_users -= 1
        if _switch_users == 0:
            sys.setswitchinterval(_switch_saved)


def iter_blocks_ahead(
    path: str | Path, on_progress: Progress | None = None, read_size: int = READ_SIZE
) -> Iterator[Block]:
    """Yield the Blocks of :func:`iter_blocks`, read and inflated in a thread of its own.

    The inflater releases the GIL, so inflating the next blocks overlaps with whatever
    the caller does with this one (on two cores the count takes about the time of its
    own scanning). Up to :data:`AHEAD` blocks wait; on_progress and every error (a
    CorpusError) reach the caller in its own thread, in order. While it runs the thread
    switch interval is :data:`SWITCH_INTERVAL` (restored when the last reader ends).
    """
    items: queue.Queue[tuple[Block | BaseException | None, int]] = queue.Queue(AHEAD)
    stop = threading.Event()

    def produce() -> None:
        read = 0

        def progress(n: int) -> None:
            nonlocal read
            read += n

        try:
            for block in iter_blocks(path, progress, read_size):
                items.put((block, read))
                read = 0
                if stop.is_set():
                    return
            items.put((None, read))
        except BaseException as exc:  # handed to the caller's thread
            items.put((exc, read))

    thread = threading.Thread(target=produce, name="groundsym-inflate", daemon=True)
    _shorten_switch_interval()
    thread.start()
    try:
        while True:
            item, read = items.get()
            if read and on_progress is not None:
                on_progress(read)
            if item is None:
                return
            if isinstance(item, BaseException):
                raise item
            yield item
    finally:
        stop.set()
        while thread.is_alive():  # let a producer blocked on a full queue finish
            with contextlib.suppress(queue.Empty):
                items.get(timeout=0.05)
        thread.join()
        _restore_switch_interval()
