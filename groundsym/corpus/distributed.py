"""Counting many corpus files on a Dask cluster: one task per file, merged in file order.

The map is :func:`groundsym.corpus.counting.count_file` on a worker; the reduce adds the
integer tallies in the order the files were given, so the knowledge base is identical
whatever the number of workers. :func:`local_cluster` starts a cluster of worker
processes on this machine; :func:`connect` joins a running ``dask.distributed`` scheduler
(every worker must be able to read the files under the same paths).

Before Dask is given the address, :func:`connect` reads the scheduler's greeting (a Dask
scheduler speaks first) on a plain socket under its timeout, so a peer that is silent,
speaks HTTP or sends junk is refused with a :class:`ClusterError` instead of hanging in
Dask's handshake (which has no deadline) or making it allocate the exabyte frame the junk
announces; the Dask client then gets the time left. :func:`count_on_cluster` first runs a
small task on every worker and waits at most ``worker_timeout`` seconds for them: a worker
that cannot load a groundsym task would otherwise keep the count waiting forever.

Dask is imported only inside these functions.
"""

from __future__ import annotations

import logging
import math
import os
import socket
import struct
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from groundsym.corpus.counting import CountSpec, Tally, count_file
from groundsym.errors import CorpusError, GroundsymError, InputError

__all__ = [
    "MAX_LOCAL_WORKERS",
    "WORKER_TIMEOUT",
    "ClusterError",
    "connect",
    "count_on_cluster",
    "local_cluster",
]

#: The most worker processes :func:`local_cluster` starts: four per CPU, at most 64.
MAX_LOCAL_WORKERS = min(64, 4 * (os.cpu_count() or 1))

#: Seconds :func:`count_on_cluster` waits for a worker to join the scheduler.
WORKER_TIMEOUT = 60.0

#: The largest greeting accepted from a scheduler (a Dask handshake is about 60 bytes).
_GREETING_LIMIT = 64 * 1024


class ClusterError(InputError):
    """A Dask scheduler cannot be reached, or a cluster cannot be started."""


@dataclass(frozen=True, slots=True)
class _Failure:
    """A groundsym error raised on a worker, carried back as a value and raised again here."""

    message: str
    kind: str


def _count_task(path: str, spec: CountSpec) -> Tally | _Failure:
    """Return the tally of one file on a worker, or the failure it met."""
    try:
        return count_file(path, spec)
    except GroundsymError as exc:
        return _Failure(str(exc), type(exc).__name__)


def _ready() -> bool:
    """Return True: a first task, run on each worker, showing that it can load groundsym."""
    return True


def _check_workers(client: Any, timeout: float) -> None:
    """Raise ClusterError unless a worker joins and every worker runs a task within timeout."""
    from dask.distributed import wait

    if not math.isfinite(timeout) or timeout <= 0:
        raise ClusterError(f"expected a positive worker timeout, got {timeout}")
    deadline = time.monotonic() + timeout
    address = client.scheduler.address
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise ClusterError(
            f"no worker joined the Dask scheduler at {address!r} within {timeout:g} s, so no "
            f"file can be counted; start workers with `dask worker {address}`"
        ) from None
    workers = sorted(client.nthreads())
    probes = [
        client.submit(
            _ready, key=f"groundsym-ready-{i}", workers=[w], allow_other_workers=False, pure=False
        )
        for i, w in enumerate(workers)
    ]
    with suppress(TimeoutError):  # the late ones are named below
        wait(probes, timeout=max(deadline - time.monotonic(), 0.1))
    late = [w for w, f in zip(workers, probes, strict=True) if f.status == "pending"]
    failed = {w: f.exception() for w, f in zip(workers, probes, strict=True) if f.status == "error"}
    client.cancel(probes)
    if late or failed:
        named = ", ".join(
            [f"{w} (nothing within {timeout:g} s)" for w in late]
            + [f"{w} ({type(e).__name__}: {e})" for w, e in failed.items()]
        )
        raise ClusterError(
            f"Dask workers of {address!r} could not run a groundsym task: {named}; every "
            "worker must import groundsym and read the files under the same paths"
        )


def _same_groundsym_preload() -> str:
    """Return a worker preload script that imports groundsym from where this process does.

    Worker processes inherit this process's sys.path; a directory named ``groundsym``
    without ``__init__.py`` earlier on it (a test tree mirroring the package, say) would
    otherwise be imported as an empty namespace package and every task would fail to load.
    """
    import groundsym

    root = str(Path(groundsym.__file__).resolve().parents[1])
    return f"import sys; sys.path.insert(0, {root!r})"


@contextmanager
def local_cluster(workers: int) -> Iterator[Any]:
    """Yield a Client of a local Dask cluster of `workers` single-threaded worker processes.

    The workers import groundsym from the same directory as this process.
    """
    if workers < 1:
        raise ClusterError(f"expected at least 1 worker, got {workers}")
    if workers > MAX_LOCAL_WORKERS:
        raise ClusterError(
            f"expected at most {MAX_LOCAL_WORKERS} local workers (four per CPU, at most 64), "
            f"got {workers}"
        )
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - dask is a dependency
        raise ClusterError(f"dask.distributed is not installed ({exc})") from None
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
        preload=[_same_groundsym_preload()],
    )
    try:
        with Client(cluster) as client:
            yield client
    finally:
        cluster.close()


@contextmanager
def connect(address: str, timeout: float = 10.0) -> Iterator[Any]:
    """Yield a Client connected to the Dask scheduler at address (``tcp://HOST:PORT``).

    Raise ClusterError when no Dask scheduler answers there within timeout seconds.
    """
    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover - dask is a dependency
        raise ClusterError(f"dask.distributed is not installed ({exc})") from None
    hint = (
        f"start one with `dask scheduler` and workers with `dask worker {address}`, or "
        f"ask for local workers instead"
    )
    deadline = time.monotonic() + timeout
    try:
        _check_greeting(address, deadline)
        left = max(deadline - time.monotonic(), 0.1)
        client = Client(address, timeout=left)
    except _NotDaskError as exc:
        raise ClusterError(f"{address!r} is not a Dask scheduler ({exc}); {hint}") from None
    except (OSError, TimeoutError, ValueError, MemoryError) as exc:
        raise ClusterError(
            f"cannot reach the Dask scheduler at {address!r} within {timeout:g} s ({exc}); {hint}"
        ) from None
    try:
        yield client
    finally:
        client.close()


class _NotDaskError(Exception):
    """The peer answered, but not as a Dask scheduler does."""


def _check_greeting(address: str, deadline: float) -> None:
    """Read the handshake a Dask scheduler sends on connection, before the deadline.

    Raise _NotDaskError when the peer's first bytes are not a small Dask handshake, TimeoutError
    when it says nothing in time, OSError when it cannot be reached, ValueError for a
    malformed address. Addresses of schemes other than tcp are left to Dask.
    """
    from distributed.comm import parse_address, parse_host_port
    from distributed.protocol.core import loads
    from distributed.protocol.utils import unpack_frames

    scheme, location = parse_address(address)
    if scheme != "tcp":
        return
    host, port = parse_host_port(location)
    with socket.create_connection((host, port), timeout=_left(deadline)) as sock:
        (size,) = struct.unpack("Q", _receive(sock, 8, deadline))
        if size > _GREETING_LIMIT:
            raise _NotDaskError(f"its first message announces {size:,} bytes")
        body = _receive(sock, size, deadline)
    try:
        frames, rest = unpack_frames(body, partial=True)
        greeting = loads(frames)
    except Exception as exc:  # any decoding failure means "not Dask"
        raise _NotDaskError(f"its first message does not decode: {type(exc).__name__}") from None
    if rest or not isinstance(greeting, dict) or "pickle-protocol" not in greeting:
        raise _NotDaskError("its first message is not a Dask handshake")


def _left(deadline: float) -> float:
    """Return the seconds left before deadline; raise TimeoutError when none are."""
    left = deadline - time.monotonic()
    if left <= 0:
        raise TimeoutError("no Dask handshake came in time")
    return left


def _receive(sock: socket.socket, size: int, deadline: float) -> bytes:
    """Return exactly size bytes from sock, all received before the deadline."""
    chunks: list[bytes] = []
    needed = size
    while needed:
        sock.settimeout(_left(deadline))
        try:
            chunk = sock.recv(min(needed, 65536))
        except TimeoutError:
            raise TimeoutError("no Dask handshake came in time") from None
        if not chunk:
            raise _NotDaskError("it closed the connection before a Dask handshake")
        chunks.append(chunk)
        needed -= len(chunk)
    return b"".join(chunks)


def count_on_cluster(
    client: Any,
    paths: Sequence[str | Path],
    spec: CountSpec,
    on_file_done: Callable[[str], None] | None = None,
    worker_timeout: float = WORKER_TIMEOUT,
) -> Tally:
    """Return the merged Tally of the files, one task per file on the client's cluster.

    on_file_done(path) is called as each file finishes (in completion order); the tallies
    are merged in the order of paths. The first failure (a truncated gzip, ...) is raised
    as a CorpusError once every task has ended. Before the files are given out, every
    worker must run a first groundsym task within worker_timeout seconds, a worker having
    joined the scheduler first: a worker that cannot load the task (groundsym missing
    there, say) would otherwise keep it waiting forever. Either failure is a ClusterError.
    """
    from dask.distributed import as_completed

    _check_workers(client, worker_timeout)
    names = [str(p) for p in paths]
    futures = [
        client.submit(_count_task, name, spec, key=f"groundsym-count-{i}-{name}", pure=False)
        for i, name in enumerate(names)
    ]
    index = {f.key: i for i, f in enumerate(futures)}
    results: list[Tally | _Failure | None] = [None] * len(futures)
    for future in as_completed(futures):
        i = index[future.key]
        try:
            results[i] = future.result()
        except Exception as exc:  # the task could not run there (a worker died, ...)
            raise ClusterError(
                f"a Dask worker could not count {names[i]} ({type(exc).__name__}: {exc}); "
                "every worker must import groundsym and read the files under the same paths"
            ) from None
        if on_file_done is not None:
            on_file_done(names[i])
    total = Tally()
    for result in results:
        if isinstance(result, _Failure):
            raise CorpusError(result.message)
        assert result is not None
        total.merge(result)
    return total
