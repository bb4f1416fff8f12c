"""Counting on a local Dask cluster: one task per file, the same result as in one process."""

from __future__ import annotations

import contextlib
import gzip
import shutil
import socketserver
import struct
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

from groundsym.corpus import CountSpec, count_files
from groundsym.corpus.distributed import (
    MAX_LOCAL_WORKERS,
    ClusterError,
    connect,
    count_on_cluster,
    local_cluster,
)
from groundsym.errors import CorpusError

DATA = Path(__file__).resolve().parents[2] / "data" / "corpus"
NAMES = ("arcs-a.txt", "arcs-b.txt.gz", "arcs-c.txt.gz")


@pytest.mark.slow
def test_two_workers_share_the_files_and_agree_with_one_process(tmp_path: Path) -> None:
    from dask.distributed import get_task_stream

    files = [tmp_path / n for n in NAMES]
    for n, f in zip(NAMES, files, strict=True):
        shutil.copy(DATA / n, f)
    spec = CountSpec.build(
        ["milk", "juice", "knife"], ["fridge", "table", "drawer"], {"refrigerator": "fridge"}
    )
    here = count_files(files, spec)
    done: list[str] = []
    with local_cluster(2) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        with get_task_stream(client) as stream:
            there = count_on_cluster(client, files, spec, done.append)
        # a broken file on a worker comes back as a CorpusError naming it
        cut = tmp_path / "cut.gz"
        cut.write_bytes(gzip.compress(b"".join(b"%d\n" % i for i in range(5000)))[:100])
        with pytest.raises(CorpusError, match=f"{cut}: the gzip stream ends inside member"):
            count_on_cluster(client, [files[0], cut], spec)
    assert sorted(done) == sorted(str(f) for f in files)
    assert len({task["worker"] for task in stream.data}) == 2
    assert here.to_knowledge_base(spec).to_json() == there.to_knowledge_base(spec).to_json()
    assert there.examples == here.examples


def test_unreachable_scheduler() -> None:
    with pytest.raises(ClusterError) as err, connect("tcp://127.0.0.1:9", timeout=0.5):
        pass
    assert str(err.value).startswith("cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'")
    assert "ask for local workers instead" in str(err.value)


def test_at_least_one_worker() -> None:
    with pytest.raises(ClusterError, match="expected at least 1 worker, got 0"), local_cluster(0):
        pass


class _Peer(socketserver.BaseRequestHandler):
    """A TCP peer that is not Dask: it sends its class's greeting, then waits for the client."""

    greeting = b""

    def handle(self) -> None:
        if self.greeting:
            self.request.sendall(self.greeting)
        with contextlib.suppress(OSError):
            while self.request.recv(65536):  # read, and never answer, until the client hangs up
                pass


@contextlib.contextmanager
def _peer(greeting: bytes) -> Iterator[str]:
    """Yield the tcp:// address of a local peer sending greeting on every connection."""
    handler = type("Handler", (_Peer,), {"greeting": greeting})
    server = socketserver.ThreadingTCPServer(("127.0.0.1", 0), handler)
    server.daemon_threads = True
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        host, port = server.server_address[:2]
        yield f"tcp://{host}:{port}"
    finally:
        server.shutdown()
        server.server_close()


def test_finding_7_a_silent_listener_is_refused_within_the_timeout() -> None:
    # it accepts the connection and says nothing: Dask alone waited for its handshake forever
    with _peer(b"") as address, pytest.raises(ClusterError) as err, connect(address, timeout=0.5):
        pass
    assert str(err.value).startswith(
        f"cannot reach the Dask scheduler at {address!r} within 0.5 s "
        "(no Dask handshake came in time)"
    )


def test_finding_7_an_http_server_is_not_a_scheduler() -> None:
    # Dask read the first 8 bytes of "HTTP/1.1" as a frame length and allocated 3 EiB
    reply = b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n"
    with _peer(reply) as address, pytest.raises(ClusterError) as err, connect(address, timeout=5):
        pass
    size = struct.unpack("Q", reply[:8])[0]
    assert str(err.value).startswith(
        f"{address!r} is not a Dask scheduler (its first message announces {size:,} bytes); "
        "start one with `dask scheduler`"
    )


@pytest.mark.parametrize(
    "junk",
    [
        b"\xff" * 64,  # an absurd length
        struct.pack("Q", 16) + b"\x00" * 16,  # a small frame that is not a handshake
        struct.pack("Q", 40),  # a length, then the peer hangs up... or stays silent
    ],
)
def test_finding_7_junk_bytes_are_refused_without_memory_error(junk: bytes) -> None:
    with _peer(junk) as address, pytest.raises(ClusterError) as err, connect(address, timeout=0.5):
        pass
    message = str(err.value)
    assert "not a Dask scheduler" in message or "no Dask handshake came in time" in message


def test_finding_7_a_real_scheduler_still_passes_the_greeting_check(tmp_path: Path) -> None:
    from dask.distributed import LocalCluster

    with (
        LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster,
        connect(cluster.scheduler_address, timeout=10) as client,
    ):
        assert client.scheduler_info()["address"] == cluster.scheduler_address
        # no worker ever joins: the count says so instead of waiting forever
        spec = CountSpec.build(["milk"], ["fridge"])
        with pytest.raises(ClusterError) as err:
            count_on_cluster(client, [DATA / NAMES[0]], spec, worker_timeout=0.5)
    assert str(err.value).startswith(
        f"no worker joined the Dask scheduler at {cluster.scheduler_address!r} within 0.5 s"
    )


def test_finding_7_local_workers_are_bounded() -> None:
    too_many = MAX_LOCAL_WORKERS + 1
    expected = f"at most {MAX_LOCAL_WORKERS} local workers"
    with pytest.raises(ClusterError, match=expected), local_cluster(too_many):
        pass
    assert MAX_LOCAL_WORKERS <= 64


@pytest.mark.slow
def test_finding_7_a_worker_that_cannot_load_the_task_is_named_not_waited_for() -> None:
    import logging

    from dask.distributed import Client, LocalCluster

    # a worker without groundsym: it fails to unpickle the task and the task waits forever
    broken = "import sys; sys.modules['groundsym'] = None"
    spec = CountSpec.build(["milk"], ["fridge"])
    with (
        LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.CRITICAL,
            preload=[broken],
        ) as cluster,
        Client(cluster) as client,
    ):
        (worker,) = client.nthreads()
        with pytest.raises(ClusterError) as err:
            count_on_cluster(client, [DATA / NAMES[0]], spec, worker_timeout=3)
    assert str(err.value) == (
        f"Dask workers of {cluster.scheduler_address!r} could not run a groundsym task: "
        f"{worker} (nothing within 3 s); every worker must import groundsym and read the "
        "files under the same paths"
    )
