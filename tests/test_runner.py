"""Tests of the ensemble runner: seeding, parallel runs, persistence and crash resume."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ensembles.disorder.runner import read_results, run_ensemble

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent


@pytest.fixture(autouse=True)
def _no_cluster(monkeypatch):
    """Local executors only, even where the shell exports a Dask scheduler."""
    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)


def toy(params: dict, seed: np.random.SeedSequence) -> dict:
    """One normal draw; optionally sleeps, logs the call, or fails on one sample."""
    i = seed.spawn_key[-1]
    if params.get("counter"):
        with open(params["counter"], "a") as f:  # one short O_APPEND write per call
            f.write(f"{i}\n")
    if params.get("sleep"):
        time.sleep(params["sleep"] * (1 + i % 3))  # uneven, so workers finish out of order
    if params.get("fail_at") == i:
        raise ValueError(f"boom at {i}")
    rng = np.random.default_rng(seed)
    return {"x": params["scale"] * rng.normal(), "n": np.int64(i % 4)}


def calls(counter: Path) -> list[int]:
    return [int(s) for s in counter.read_text().split()] if counter.exists() else []


def values(table: pd.DataFrame) -> pd.DataFrame:
    """Table without the wall times, which differ between runs."""
    return table.drop(columns="seconds").reset_index(drop=True)


def test_table_layout_and_timing():
    table = run_ensemble(toy, {"scale": 2.0, "label": "a"}, 5, seed=3, workers=1, progress=False)
    assert list(table.columns) == ["scale", "label", "sample", "seed", "x", "n", "seconds"]
    assert table["sample"].tolist() == list(range(5))
    assert (table["seed"] == 3).all() and (table["scale"] == 2.0).all()
    assert (table["seconds"] >= 0).all()
    rng = np.random.default_rng(np.random.SeedSequence(3).spawn(5)[2])
    assert table["x"][2] == 2.0 * rng.normal()


def test_fn_seconds_is_kept():
    def timed(params, seed):
        return {"seconds": 42.0, "y": 1}

    table = run_ensemble(timed, {}, 2, seed=0, workers=1, progress=False)
    assert table["seconds"].tolist() == [42.0, 42.0]
    assert list(table.columns) == ["sample", "seed", "y", "seconds"]


def test_same_seed_same_table_for_any_worker_count():
    params = {"scale": 1.0, "sleep": 0.01}
    one = run_ensemble(toy, params, 12, seed=5, workers=1, progress=False)
    two = run_ensemble(toy, params, 12, seed=5, workers=2, progress=False)
    chunked = run_ensemble(toy, params, 12, seed=5, workers=2, chunksize=5, progress=False)
    pd.testing.assert_frame_equal(values(one), values(two))
    pd.testing.assert_frame_equal(values(one), values(chunked))
    other = run_ensemble(toy, params, 12, seed=6, workers=1, progress=False)
    assert not np.isin(other["x"], one["x"]).any()
    assert one["x"].nunique() == 12


def test_pool_writes_file_like_inline(tmp_path):
    params = {"scale": 1.0, "sleep": 0.01}
    inline = run_ensemble(
        toy, params, 8, seed=1, path=tmp_path / "a.jsonl", workers=1, progress=False
    )
    pooled = run_ensemble(
        toy, params, 8, seed=1, path=tmp_path / "b.jsonl", workers=2, progress=False
    )
    pd.testing.assert_frame_equal(values(inline), values(pooled))
    header, table = read_results(tmp_path / "b.jsonl")
    assert header["params"] == params and header["root_seed"] == 1 and header["n_samples"] == 8
    assert set(header["versions"]) == {"python", "numpy", "polycone", "code"}
    pd.testing.assert_frame_equal(table, pooled)


def test_resume_after_truncated_file(tmp_path):
    path, counter = tmp_path / "run.jsonl", tmp_path / "calls.txt"
    params = {"scale": 1.0, "counter": str(counter)}
    full = run_ensemble(toy, params, 10, seed=7, path=path, workers=1, progress=False)
    assert calls(counter) == list(range(10))

    lines = path.read_bytes().splitlines(keepends=True)
    assert len(lines) == 11
    half = lines[5][: len(lines[5]) // 2]  # sample 4, cut in the middle of the write
    path.write_bytes(b"".join(lines[:5]) + half)
    counter.unlink()

    resumed = run_ensemble(toy, params, 10, seed=7, path=path, workers=1, progress=False)
    assert calls(counter) == list(range(4, 10))
    pd.testing.assert_frame_equal(values(resumed), values(full))
    pd.testing.assert_frame_equal(resumed.iloc[:4], full.iloc[:4])  # reused, seconds included
    on_disk = path.read_bytes().splitlines(keepends=True)
    assert len(on_disk) == 11 and all(line.endswith(b"\n") for line in on_disk)
    assert all(json.loads(line) for line in on_disk)

    again = run_ensemble(toy, params, 10, seed=7, path=path, workers=2, progress=False)
    assert calls(counter) == list(range(4, 10))  # nothing left to compute
    pd.testing.assert_frame_equal(again, resumed)


def test_corrupt_last_line_is_dropped_but_middle_line_is_an_error(tmp_path):
    path = tmp_path / "run.jsonl"
    params = {"scale": 1.0}
    full = run_ensemble(toy, params, 4, seed=2, path=path, workers=1, progress=False)
    lines = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(b"".join(lines[:3]) + b"#garbage#\n")
    pd.testing.assert_frame_equal(
        values(run_ensemble(toy, params, 4, seed=2, path=path, workers=1, progress=False)),
        values(full),
    )
    lines = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(lines[0] + b"#garbage#\n" + b"".join(lines[1:]))
    with pytest.raises(ValueError, match="line 2 is corrupt"):
        run_ensemble(toy, params, 4, seed=2, path=path, workers=1, progress=False)


def test_duplicate_sample_lines_keep_the_first(tmp_path):
    path = tmp_path / "run.jsonl"
    full = run_ensemble(toy, {"scale": 1.0}, 3, seed=4, path=path, workers=1, progress=False)
    with open(path, "a") as f:
        f.write(
            json.dumps(
                {"kind": "sample", "sample": 1, "values": {"x": 99.0, "n": 0, "seconds": 0.0}}
            )
            + "\n"
        )
    _, table = read_results(path)
    pd.testing.assert_frame_equal(table, full)
    rerun = run_ensemble(toy, {"scale": 1.0}, 3, seed=4, path=path, workers=1, progress=False)
    pd.testing.assert_frame_equal(rerun, full)


def test_mismatch_is_refused(tmp_path):
    path = tmp_path / "run.jsonl"
    run_ensemble(toy, {"scale": 1.0, "L": 8}, 3, seed=4, path=path, workers=1, progress=False)
    before = path.read_bytes()
    with pytest.raises(ValueError, match=r"params\['scale'\] is 2.0 in this run but 1.0"):
        run_ensemble(toy, {"scale": 2.0, "L": 8}, 3, seed=4, path=path, workers=1, progress=False)
    with pytest.raises(ValueError, match=r"params\['L'\] is 8.0 in this run but 8 in"):
        run_ensemble(toy, {"scale": 1.0, "L": 8.0}, 3, seed=4, path=path, workers=1, progress=False)
    with pytest.raises(ValueError, match=r"params\['extra'\] is 1 in this run but '<absent>'"):
        run_ensemble(
            toy, {"scale": 1.0, "L": 8, "extra": 1}, 3, seed=4, path=path, workers=1, progress=False
        )
    with pytest.raises(ValueError, match="root_seed is 5 in this run but 4"):
        run_ensemble(toy, {"scale": 1.0, "L": 8}, 3, seed=5, path=path, workers=1, progress=False)
    assert path.read_bytes() == before


@pytest.mark.parametrize(
    ("params", "key"),
    [
        ({"scale": [1.0, 2.0]}, "scale"),
        ({"scale": 1.0, "f": np.ones(2)}, "f"),
        ({"scale": 1.0, "sample": 3}, "sample"),
    ],
)
def test_bad_params_name_the_key(params, key):
    with pytest.raises(ValueError, match=f"'{key}'"):
        run_ensemble(toy, params, 2, seed=0, workers=1, progress=False)


def test_numpy_scalar_params_are_accepted():
    table = run_ensemble(
        toy, {"scale": np.float64(1.5), "L": np.int32(4)}, 2, seed=0, workers=1, progress=False
    )
    assert table["L"].tolist() == [4, 4] and table["scale"].tolist() == [1.5, 1.5]


def test_growing_n_samples(tmp_path):
    path, counter = tmp_path / "run.jsonl", tmp_path / "calls.txt"
    params = {"scale": 1.0, "counter": str(counter)}
    run_ensemble(toy, params, 5, seed=9, path=path, workers=1, progress=False)
    grown = run_ensemble(toy, params, 8, seed=9, path=path, workers=2, progress=False)
    assert sorted(calls(counter)) == list(range(8))
    direct = run_ensemble(toy, {"scale": 1.0, "counter": ""}, 8, seed=9, workers=1, progress=False)
    pd.testing.assert_frame_equal(
        values(grown).drop(columns="counter"), values(direct).drop(columns="counter")
    )
    header, table = read_results(path)
    assert header["n_samples"] == 8 and len(table) == 8
    fewer = run_ensemble(toy, params, 3, seed=9, path=path, workers=1, progress=False)
    pd.testing.assert_frame_equal(fewer, grown.iloc[:3])
    assert read_results(path)[0]["n_samples"] == 8


@pytest.mark.parametrize("workers", [1, 2])
def test_failing_sample_raises_and_keeps_finished_samples(tmp_path, workers):
    path = tmp_path / "run.jsonl"
    params = {"scale": 1.0, "fail_at": 3}
    with pytest.raises(RuntimeError, match=r"sample 3 \(seed .*spawn_key=\(3,\)\) failed: .*boom"):
        run_ensemble(toy, params, 10, seed=1, path=path, workers=workers, progress=False)
    _, table = read_results(path)
    done = set(table["sample"])
    assert 3 not in done
    if workers == 1:
        assert done == {0, 1, 2}
    clean = run_ensemble(toy, {"scale": 1.0}, 10, seed=1, workers=1, progress=False)
    expected = clean.set_index("sample").loc[sorted(done), "x"]
    assert table.set_index("sample")["x"].tolist() == expected.tolist()


def test_bad_fn_output_is_a_sample_failure():
    def bad(params, seed):
        return {"v": [1, 2]}

    with pytest.raises(RuntimeError, match="sample 0 .*'v'"):
        run_ensemble(bad, {}, 2, seed=0, workers=1, progress=False)


def test_unpicklable_fn_with_pool():
    with pytest.raises(TypeError, match="picklable"):
        run_ensemble(lambda p, s: {"x": 1}, {}, 2, seed=0, workers=2, progress=False)


def test_progress_bar_counts_resumed_samples(tmp_path, capsys):
    path = tmp_path / "run.jsonl"
    run_ensemble(toy, {"scale": 1.0}, 4, seed=0, path=path, workers=1, progress=False)
    assert capsys.readouterr().err == ""
    run_ensemble(toy, {"scale": 1.0}, 6, seed=0, path=path, workers=1, desc="toy")
    err = capsys.readouterr().err
    assert "toy" in err and "4/6" in err and "6/6" in err


@pytest.mark.skipif(sys.platform == "win32", reason="flock and SIGKILL are POSIX")
def test_file_in_use_is_refused(tmp_path):
    import fcntl

    path = tmp_path / "run.jsonl"
    with open(path, "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        with pytest.raises(RuntimeError, match="in use"):
            run_ensemble(toy, {"scale": 1.0}, 2, seed=0, path=path, workers=1, progress=False)


CHILD = """
import sys
from ensembles.disorder.runner import run_ensemble
from test_runner import toy
run_ensemble(toy, {"scale": 1.0, "sleep": 0.03, "counter": sys.argv[2]}, 40, seed=123,
             path=sys.argv[1], workers=2, progress=False)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="flock and SIGKILL are POSIX")
def test_resume_after_sigkill(tmp_path):
    path, counter = tmp_path / "run.jsonl", tmp_path / "calls.txt"
    params = {"scale": 1.0, "sleep": 0.03, "counter": str(counter)}
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(TESTS)])}
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path), str(counter)], env=env, cwd=tmp_path,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not (path.exists() and path.read_bytes().count(b"\n") >= 7):
            assert proc.poll() is None, "child ended before it was killed"
            assert time.monotonic() < deadline, "child wrote no samples"
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the runner and its workers, as in a node crash
        proc.wait()
    _, before = read_results(path)
    on_disk = set(before["sample"])
    assert 6 <= len(on_disk) < 40
    counter.unlink()

    resumed = run_ensemble(toy, params, 40, seed=123, path=path, workers=2, progress=False)
    # exactly the samples missing from the file were computed again, each once
    assert sorted(calls(counter)) == sorted(set(range(40)) - on_disk)
    records = [json.loads(line) for line in path.read_bytes().splitlines()]
    assert records[0]["kind"] == "header"
    indices = [r["sample"] for r in records[1:]]
    assert sorted(indices) == list(range(40))  # every sample exactly once
    # the samples on disk were read back as they were (wall times included)
    pd.testing.assert_frame_equal(
        resumed[resumed["sample"].isin(on_disk)].reset_index(drop=True),
        before.reset_index(drop=True))
    clean = run_ensemble(toy, {**params, "sleep": 0, "counter": ""}, 40, seed=123, workers=1,
                         progress=False)
    drop = ["sleep", "counter"]
    pd.testing.assert_frame_equal(values(resumed).drop(columns=drop),
                                  values(clean).drop(columns=drop))


def test_import_does_not_load_dask():
    code = "import sys, ensembles; print(sorted({'dask', 'distributed'} & set(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "[]"


UNREACHABLE = "tcp://127.0.0.1:1"  # nothing listens there: using it would fail


def test_environment_scheduler_is_ignored_in_process_or_when_empty(monkeypatch):
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", UNREACHABLE)
    expected = run_ensemble(toy, {"scale": 1.0}, 3, seed=2, workers=1, progress=False)
    table = run_ensemble(toy, {"scale": 1.0}, 3, seed=2, workers=2, progress=False, scheduler="")
    pd.testing.assert_frame_equal(values(table), values(expected))


def test_bad_scheduler_arguments(monkeypatch):
    with pytest.raises(ValueError, match="retries"):
        run_ensemble(toy, {"scale": 1.0}, 2, seed=0, workers=1, retries=-1)
    with pytest.raises(ValueError, match="scheduler must be an address"):
        run_ensemble(toy, {"scale": 1.0}, 2, seed=0, scheduler=8786)
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if dask were not installed
    with pytest.raises(ImportError, match="pip install 'dask"):
        run_ensemble(toy, {"scale": 1.0}, 2, seed=0, progress=False, scheduler=UNREACHABLE)
