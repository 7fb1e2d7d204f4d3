"""The beta_yarn study on tiny yarns: its tables, its tasks against direct solves."""

import numpy as np
import pandas as pd
import pytest

from polycone import MaxSlackLP, threshold, yarn
from polycone import vocabulary as V
from polycone.seeds import network_seed, sample_seed


def test_tasks_use_the_sample_network_and_its_own_threshold():
    from studies.beta_yarn import max_entropy_point, max_slack_curve

    s = sample_seed(2018, 1)
    net = yarn(8, 6, 2, seed=network_seed(s))
    lam_c = threshold(net).lam
    ms = max_slack_curve({"N": 8, "eps": "0.1,1"}, s)
    assert ms["lam_c"] == lam_c
    for k, e in enumerate((0.1, 1.0)):  # independent: a cold solve of the same network
        ref = MaxSlackLP(net).solve(lam_c * (1 + e), warm=False).order_parameter
        assert abs(ms[f"order_parameter_{k}"] - ref) < 1e-7 * max(1.0, abs(ref))
    from studies.beta_yarn import critical_point

    yc = critical_point({"N": 8}, s)
    # the critical state's value: max slack at lam_c, between 0 and the eps = 0.1 value
    assert yc["lam_c"] == lam_c and 0 <= yc["order_parameter"] <= ms["order_parameter_0"]
    ref = MaxSlackLP(net).solve(lam_c * (1 + 1e-9), warm=False).order_parameter
    assert abs(yc["order_parameter"] - ref) < 1e-6 * max(1.0, ref)
    me = max_entropy_point({"N": 8, "eps": 1.0, "target": 0.05, "budget": 5.0, "axes": 2,
                            "pilot": 20}, s)
    assert me["status"] == "ok" and me["network_fingerprint"] == ms["network_fingerprint"]
    assert me["lam"] == lam_c * 2.0
    # max entropy is at most max slack (the maximum of the same order parameter)
    assert me["order_parameter"] <= ms["order_parameter_1"] * (1 + 1e-9)
    assert not V.unknown_columns(me)


@pytest.mark.slow  # a study run with its figure: ~100 s on a loaded machine
def test_study_runs_resumes_and_writes_vocabulary_tables(tmp_path):
    from studies import beta_yarn

    argv = ["--N", "8", "12", "--samples", "2", "--eps", "0.1", "1", "10", "--budget", "1",
            "--target", "0.05", "--out", str(tmp_path), "--no-progress", "--round", "2"]
    beta_yarn.main(argv)
    curves = pd.read_parquet(tmp_path / "curves.parquet")
    V.check_columns(curves.columns, "curves")
    assert set(curves.scenario) == {"max_entropy", "max_slack"}
    assert (curves.n_samples == 2).all() and len(curves) == 2 * 2 * 3
    local = pd.read_parquet(tmp_path / "local.parquet")
    V.check_columns(local.columns, "local")
    assert np.isfinite(local.beta).all() and len(local) == 2 * 2  # one window per N, scenario
    inc = pd.read_parquet(tmp_path / "local_increment.parquet")
    V.check_columns(inc.columns, "local_increment")
    assert set(inc.scenario) == {"max_slack"}
    assert len(inc) == (local.scenario == "max_slack").sum()
    before = sorted(p.stat().st_mtime_ns for p in (tmp_path / "samples").glob("*.jsonl"))
    beta_yarn.main(argv)  # resumed: nothing recomputed
    after = sorted(p.stat().st_mtime_ns for p in (tmp_path / "samples").glob("*.jsonl"))
    assert before == after
