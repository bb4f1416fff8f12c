"""Counting on a local Dask cluster: one task per file, the same result as in one process."""

from __future__ import annotations

import gzip
import shutil
from pathlib import Path

import pytest

from groundsym.corpus import CountSpec, count_files
from groundsym.corpus.distributed import ClusterError, connect, count_on_cluster, local_cluster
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
