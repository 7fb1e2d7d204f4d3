"""The blends and failure studies: flags checked up front, tiny end-to-end runs, the fits."""

import json

import numpy as np
import pandas as pd
import pytest


@pytest.mark.parametrize(("study", "argv", "flag"), [
    ("blends", ["--phi", "1.5"], "--phi"),
    ("blends", ["--cv", "-0.2"], "--cv"),
    ("blends", ["--m", "5"], "--m"),
    ("blends", ["--xi-scale", "0"], "--xi-scale"),
    ("blends", ["--samples", "0"], "--samples"),
    ("blends", ["--sigma", "0.7"], "--sigma"),
    ("failure", ["--factors", "0.5"], "--factors"),
    ("failure", ["--N", "2"], "--N"),
    ("failure", ["--m", "x"], "--m"),
    ("failure", ["--tie-break", "first"], "--tie-break"),
])
def test_bad_flag_is_one_argparse_error(study, argv, flag, capsys):
    import importlib

    with pytest.raises(SystemExit) as stop:
        importlib.import_module(f"studies.{study}").main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {flag}" in err and ("must be" in err or "invalid choice" in err)
    assert "Traceback" not in err


def test_blends_tiny_run(tmp_path, capsys):
    from studies.blends import main

    out = tmp_path / "b"
    argv = ["--N", "8", "--r", "2", "--samples", "3", "--cv", "0", "0.5", "--phi", "0", "1",
            "--laws", "gamma", "--workers", "1", "--out", str(out)]
    main(argv)
    s = pd.read_parquet(out / "summary.parquet")
    assert list(s.scan) == ["cv", "cv", "length", "length", "friction", "friction"]
    assert (out / "blends.png").read_bytes()[:4] == b"\x89PNG"
    # the length scan's rows hold two long fibres: r = 2 * 32 / 8
    samples = pd.read_parquet(out / "samples.parquet")
    assert set(samples[samples.scan == "length"].r) == {8}
    # pure low-friction yarn (phi = 1, all xi = 0.5): every threshold exactly doubled
    f = samples[samples.scan == "friction"]
    assert np.allclose(f[f.phi == 1].xi_mean, 0.5)
    # resumed: the second run reads every sample from disk and gives the same table
    main(argv)
    again = pd.read_parquet(out / "samples.parquet")
    pd.testing.assert_series_equal(again.N_lam_c, samples.N_lam_c)


def test_failure_tiny_run(tmp_path):
    from studies.failure import main

    out = tmp_path / "f"
    main(["--N", "8", "--samples", "3", "--workers", "1", "--out", str(out)])
    s = pd.read_parquet(out / "summary.parquet")
    assert list(s.factor) == [1.5, 3.0] and s.all_proven.all()
    samples = pd.read_parquet(out / "samples.parquet")
    for row in samples.itertuples():
        curve = json.loads(row.curve)
        assert len(curve) == row.n_breaks + 1 and curve[-1] == 0
        assert curve[0] == pytest.approx(row.strength, abs=1e-11)
        assert len(json.loads(row.positions)) == row.n_breaks
    # the same yarns at both factors (one root seed)
    a, b = samples[samples.factor == 1.5], samples[samples.factor == 3.0]
    np.testing.assert_array_equal(a.lam_c.to_numpy(), b.lam_c.to_numpy())
    assert (out / "failure.png").read_bytes()[:4] == b"\x89PNG"


def test_weibull_fit_recovers_known_parameters():
    from studies.failure import weibull_fit

    x = 0.4 * np.random.default_rng(3).weibull(6.0, 1500)
    w = weibull_fit(x, n_boot=100)
    assert abs(w["shape"] - 6.0) < 4 * w["shape_se"] and w["shape_se"] < 0.3
    assert abs(w["scale"] - 0.4) < 4 * w["scale_se"]


def test_els_curve():
    from studies.failure import els_curve

    np.testing.assert_allclose(els_curve(4, np.arange(6)), [1, 0.75, 0.5, 0.25, 0, 0])


@pytest.mark.slow
def test_failure_study_on_a_dask_cluster_matches_local(tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    from pathlib import Path

    from studies.failure import main

    root = str(Path(__file__).resolve().parent.parent)
    monkeypatch.setenv("PYTHONPATH", root)  # the worker processes import `studies`
    argv = ["--N", "8", "--samples", "3", "--factors", "2"]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        main([*argv, "--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "d")])
    main([*argv, "--workers", "1", "--out", str(tmp_path / "l")])
    a = pd.read_parquet(tmp_path / "d" / "samples.parquet")
    b = pd.read_parquet(tmp_path / "l" / "samples.parquet")
    cols = ["sample", "lam_c", "strength", "n_breaks", "curve", "positions"]
    pd.testing.assert_frame_equal(a[cols], b[cols])
