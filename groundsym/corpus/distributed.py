"""Counting many corpus files on a Dask cluster: one task per file, merged in file order.

The map is :func:`groundsym.corpus.counting.count_file` on a worker; the reduce adds the
integer tallies in the order the files were given, so the knowledge base is identical
whatever the number of workers. :func:`local_cluster` starts a cluster of worker
processes on this machine; :func:`connect` joins a running ``dask.distributed`` scheduler
(every worker must be able to read the files under the same paths).

Dask is imported only inside these functions.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from groundsym.corpus.counting import CountSpec, Tally, count_file
from groundsym.errors import CorpusError, GroundsymError, InputError

__all__ = ["ClusterError", "connect", "count_on_cluster", "local_cluster"]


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
    """Yield a Client connected to the Dask scheduler at address (``tcp://HOST:PORT``)."""
    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover - dask is a dependency
        raise ClusterError(f"dask.distributed is not installed ({exc})") from None
    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ClusterError(
            f"cannot reach the Dask scheduler at {address!r} within {timeout:g} s ({exc}); "
            f"start one with `dask scheduler` and workers with `dask worker {address}`, or "
            f"ask for local workers instead"
        ) from None
    try:
        yield client
    finally:
        client.close()


def count_on_cluster(
    client: Any,
    paths: Sequence[str | Path],
    spec: CountSpec,
    on_file_done: Callable[[str], None] | None = None,
) -> Tally:
    """Return the merged Tally of the files, one task per file on the client's cluster.

    on_file_done(path) is called as each file finishes (in completion order); the tallies
    are merged in the order of paths. The first failure (a truncated gzip, ...) is raised
    as a CorpusError once every task has ended.
    """
    from dask.distributed import as_completed

    names = [str(p) for p in paths]
    futures = [
        client.submit(_count_task, name, spec, key=f"groundsym-count-{i}-{name}", pure=False)
        for i, name in enumerate(names)
    ]
    index = {f.key: i for i, f in enumerate(futures)}
    results: list[Tally | _Failure | None] = [None] * len(futures)
    for future in as_completed(futures):
        i = index[future.key]
        results[i] = future.result()
        if on_file_done is not None:
            on_file_done(names[i])
    total = Tally()
    for result in results:
        if isinstance(result, _Failure):
            raise CorpusError(result.message)
        assert result is not None
        total.merge(result)
    return total
