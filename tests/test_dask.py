"""The ensemble runner on a real ``dask.distributed`` cluster (two local worker processes).

One `LocalCluster` on loopback serves the whole module. The toy task lives in
``tests/_dask_tasks.py``; the worker processes import it from ``tests/``, which the
fixture puts on their ``PYTHONPATH`` (including workers a nanny restarts later).
"""

import logging
import os
import signal
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import pytest

distributed = pytest.importorskip(
    "distributed", reason="dask.distributed is not installed (pip install 'dask[distributed]')"
)

import dask  # noqa: E402

from ensembles.disorder.runner import read_results, run_ensemble  # noqa: E402

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
sys.path.insert(0, str(TESTS))  # for `_dask_tasks` here, whatever pytest's import mode

from _dask_tasks import read_log, toy  # noqa: E402

COLUMNS = ["sample", "seed", "x", "n"]  # what must agree whatever the executor
WAIT = 120  # seconds: generous, the test machine may be heavily loaded


def same_values(a: pd.DataFrame, b: pd.DataFrame) -> None:
    pd.testing.assert_frame_equal(
        a[COLUMNS].reset_index(drop=True), b[COLUMNS].reset_index(drop=True)
    )


def local(n: int, seed: int) -> pd.DataFrame:
    return run_ensemble(toy, {"scale": 1.0}, n, seed=seed, workers=1, progress=False)


def file_samples(path: Path) -> list[int]:
    """Sample indices of every sample line in the file, duplicates included."""
    import json

    records = [json.loads(line) for line in path.read_bytes().splitlines()]
    assert records[0]["kind"] == "header"
    return [r["sample"] for r in records[1:] if r["kind"] == "sample"]


@pytest.fixture(scope="module")
def cluster():
    with pytest.MonkeyPatch.context() as mp:
        # workers (and those restarted after a kill) import `_dask_tasks` and `ensembles`
        mp.setenv(
            "PYTHONPATH",
            os.pathsep.join(p for p in (str(TESTS), str(ROOT), os.environ.get("PYTHONPATH")) if p),
        )
        mp.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
        with dask.config.set({"distributed.comm.timeouts.connect": f"{WAIT}s"}):
            with distributed.LocalCluster(
                n_workers=2,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=None,
                silence_logs=logging.CRITICAL,  # a killed worker is expected here
            ) as cl:
                yield cl


@pytest.fixture
def client(cluster):
    with distributed.Client(cluster, set_as_default=False) as c:
        c.wait_for_workers(2, timeout=WAIT)  # a worker killed earlier may still be restarting
        yield c


def test_cluster_table_equals_local_run(cluster, client, tmp_path):
    address = cluster.scheduler_address
    expected = local(10, seed=3)
    for chunksize in (1, 3):
        path = tmp_path / f"c{chunksize}.jsonl"
        table = run_ensemble(
            toy,
            {"scale": 1.0},
            10,
            seed=3,
            path=path,
            chunksize=chunksize,
            progress=False,
            scheduler=address,
        )
        same_values(table, expected)
        assert sorted(file_samples(path)) == list(range(10))
        header, on_disk = read_results(path)
        assert header["root_seed"] == 3 and header["n_samples"] == 10
        pd.testing.assert_frame_equal(on_disk, table)


def test_environment_variable_selects_the_cluster(cluster, client, tmp_path, monkeypatch):
    pids = set(client.run(os.getpid).values())
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", cluster.scheduler_address)
    log = tmp_path / "log.txt"
    params = {"scale": 1.0, "log": str(log)}
    table = run_ensemble(toy, params, 4, seed=8, progress=False)  # workers=None
    same_values(table, local(4, seed=8))
    assert {pid for _, _, pid in read_log(log)} <= pids
    log.unlink()
    run_ensemble(toy, params, 2, seed=8, workers=1, progress=False)  # workers=1: in process
    assert {pid for _, _, pid in read_log(log)} == {os.getpid()}


def test_resume_through_cluster(cluster, client, tmp_path):
    address, path, log = cluster.scheduler_address, tmp_path / "run.jsonl", tmp_path / "log.txt"
    params = {"scale": 1.0, "log": str(log)}
    run_ensemble(toy, params, 12, seed=5, path=path, progress=False, scheduler=address)
    lines = path.read_bytes().splitlines(keepends=True)
    kept = {r for r in file_samples(path)[:5]}
    path.write_bytes(b"".join(lines[:6]) + lines[6][: len(lines[6]) // 2])  # cut mid-write
    log.unlink()

    resumed = run_ensemble(toy, params, 12, seed=5, path=path, progress=False, scheduler=address)
    started = sorted(i for event, i, _ in read_log(log) if event == "start")
    assert started == sorted(set(range(12)) - kept)  # only the lost samples, once each
    same_values(resumed, local(12, seed=5))
    assert sorted(file_samples(path)) == list(range(12))
    pd.testing.assert_frame_equal(read_results(path)[1], resumed)


def test_retries_cover_a_transient_exception(cluster, client, tmp_path):
    params = {"scale": 1.0, "flaky_at": 2, "flaky_dir": str(tmp_path)}
    table = run_ensemble(
        toy, params, 5, seed=4, progress=False, scheduler=cluster.scheduler_address, retries=1
    )
    assert (tmp_path / "failed-2").exists()  # it did fail once
    same_values(table, local(5, seed=4))


def test_failing_sample_raises_after_retries(cluster, client, tmp_path):
    path, log = tmp_path / "run.jsonl", tmp_path / "log.txt"
    params = {"scale": 1.0, "fail_at": 3, "log": str(log)}
    with pytest.raises(RuntimeError, match=r"sample 3 \(seed .*spawn_key=\(3,\)\) failed: .*boom"):
        run_ensemble(
            toy,
            params,
            8,
            seed=1,
            path=path,
            chunksize=2,
            progress=False,
            scheduler=cluster.scheduler_address,
            retries=1,
        )
    assert [i for event, i, _ in read_log(log) if event == "start"].count(3) == 2  # 1 + retries
    done = file_samples(path)
    assert 2 in done and 3 not in done  # the chunk's sample before the failure is kept
    assert len(done) == len(set(done))
    _, table = read_results(path)
    expected = local(8, seed=1).set_index("sample").loc[table["sample"], "x"]
    assert table["x"].tolist() == expected.tolist()


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL is POSIX")
def test_killed_worker_samples_are_rerun(cluster, client, tmp_path):
    address, path, log = cluster.scheduler_address, tmp_path / "run.jsonl", tmp_path / "log.txt"
    release, held, n = tmp_path / "release", 4, 20
    pids = set(client.run(os.getpid).values())
    # sample 4 stays in flight until `release` exists: the worker is killed mid-sample
    params = {"scale": 1.0, "sleep": 0.2, "log": str(log), "hold_at": held, "release": str(release)}
    with ThreadPoolExecutor(1) as pool:
        job = pool.submit(
            run_ensemble, toy, params, n, seed=11, path=path, progress=False, scheduler=address
        )
        deadline = time.monotonic() + WAIT
        while True:
            assert not job.done(), f"run ended before a worker was killed: {job.exception()!r}"
            assert time.monotonic() < deadline, f"sample {held} never started: {read_log(log)}"
            events = read_log(log)
            victim = next((p for e, i, p in events if e == "start" and i == held), None)
            if victim is not None and sum(e == "end" for e, _, _ in events) >= 3:
                break
            time.sleep(0.01)
        assert victim in pids
        os.kill(victim, signal.SIGKILL)
        release.touch()
        table = job.result(timeout=WAIT)

    # the nanny restarts the killed worker: wait for it, so that no later test and not
    # the cluster's teardown meet a worker still starting (slow on a loaded machine)
    client.wait_for_workers(2, timeout=WAIT)
    events = read_log(log)
    assert ("end", held, victim) not in events
    rerun = [p for e, i, p in events if e == "end" and i == held]
    # rescheduled on another worker; Dask runs a task at least once, and on a loaded
    # machine it may run one twice (a worker it took for lost), so the contract checked
    # is the table's: every sample in the file exactly once
    assert rerun and victim not in rerun
    assert sorted(file_samples(path)) == list(range(n))  # every sample exactly once
    assert table["sample"].tolist() == list(range(n))
    same_values(table, local(n, seed=11))
    pd.testing.assert_frame_equal(read_results(path)[1], table)


def test_unreachable_scheduler_is_an_oserror():
    with dask.config.set({"distributed.comm.timeouts.connect": "2s"}):
        with pytest.raises(OSError, match="127.0.0.1:1 after"):
            run_ensemble(
                toy, {"scale": 1.0}, 2, seed=0, progress=False, scheduler="tcp://127.0.0.1:1"
            )
