"""The yarn-claim study's pieces: one point's record, the averages and the trend in N."""

import numpy as np
import pandas as pd
import pytest

from studies.yarn_slack import answer, summarize, verdict, yarn_point


def test_yarn_point_record():
    p = {"N": 8, "m": 4, "r": 2, "sigma": 0.0, "eps": 1.0, "n_edges": 6, "laws": "gaussian",
         "me_seconds": 0.5, "me_target": 1e-2}
    rec = yarn_point(p, np.random.SeedSequence(3))
    assert rec["status"] == "ok"
    assert np.isclose(rec["lam"], 2 * rec["lam_c"])
    assert rec["edges_gaussian_n"] == 6
    # every scenario is an average over the cone's points: below the max slack
    assert 0 < rec["edges_gaussian"] <= rec["max_slack"] * (1 + 1e-9)
    assert 0 < rec["order_parameter"] <= rec["max_slack"] * (1 + 1e-9)
    # the same sample index is the same network at another eps
    rec2 = yarn_point({**p, "eps": 0.5}, np.random.SeedSequence(3))
    assert rec2["lam_c"] == rec["lam_c"]


def test_summary_and_trend_recover_a_known_limit():
    rng = np.random.default_rng(0)
    rows = []
    for N in (32, 64, 128, 256):
        for s in range(40):
            me = 4.0 + rng.normal(0, 0.1)
            q = 0.9 - 1.5 * N ** -0.5 + rng.normal(0, 0.01)  # ratio -> 0.9
            rows.append({"N": N, "eps": 1.0, "sample": s, "status": "ok", "converged": True,
                         "rhat": 1.0, "order_parameter": me, "max_slack": 2 * me,
                         "edges_gaussian": q * me})
    summ = summarize(pd.DataFrame(rows), ["gaussian"])
    assert len(summ) == 4 and (summ.n_samples == 40).all()
    ans = answer(summ, ["gaussian"], omega=0.5).iloc[0]
    assert abs(ans.ratio_inf - 0.9) < 4 * ans.ratio_inf_se
    assert ans.ratio_inf_se < 0.02
    assert ans.z_from_1 < -5  # the limit 0.9 is told apart from 1
    assert ans.slope_lnN > 0  # rising towards 0.9 ...
    (line,) = verdict(answer(summ, ["gaussian"], omega=0.5))
    assert "its extrapolated limit is not 1" in line  # ... but not to 1


def test_parts_in_separate_files_merge_by_sample(tmp_path):
    """``--parts edges`` then ``--parts me``: two resumable files per point, merged by
    sample into the records and the summary, the same as one combined record would
    give (the network is the same in both parts)."""
    from studies.yarn_slack import main

    common = ["--N", "8", "--samples", "2", "--eps", "1", "--edges", "4", "--laws",
              "gaussian", "--me-seconds", "0.3", "--m", "4", "--no-self-coupled",
              "--out", str(tmp_path)]
    main([*common, "--parts", "edges"])
    first = pd.read_parquet(tmp_path / "summary.parquet")
    assert first.n_max_entropy.iloc[0] == 0 and np.isnan(first.ratio_gaussian.iloc[0])
    assert np.isfinite(first.edges_gaussian.iloc[0])
    main([*common, "--parts", "me"])
    df = pd.read_parquet(tmp_path / "yarn.parquet")
    assert len(df) == 2 and df.order_parameter.notna().all() and df.edges_gaussian.notna().all()
    assert len(list((tmp_path / "samples").glob("*.jsonl"))) == 2
    summ = pd.read_parquet(tmp_path / "summary.parquet")
    assert summ.n_max_entropy.iloc[0] == 2 and np.isfinite(summ.ratio_gaussian.iloc[0])
    assert summ.edges_gaussian.iloc[0] == first.edges_gaussian.iloc[0]  # read back, not redone
    from polycone.seeds import sample_seed

    whole = yarn_point({"N": 8, "m": 4, "r": 2, "sigma": 0.0, "eps": 1.0, "n_edges": 4,
                        "laws": "gaussian", "me_seconds": 0.3, "me_target": 1e-2},
                       sample_seed(2018, 0))
    assert whole["lam_c"] == df.lam_c.iloc[0]
    assert whole["edges_gaussian"] == pytest.approx(df.edges_gaussian.iloc[0], rel=1e-9)


def test_long_mode_grid():
    from studies.yarn_slack import _args

    a = _args(["--long"])
    assert a.N == [256, 512] and a.samples == [16, 16] and len(a.eps) == 9 and a.split
    with pytest.raises(SystemExit):
        _args(["--long", "--quick"])


def test_threshold_once_per_sample(monkeypatch):
    """The grid visits a sample at every eps: its threshold is computed once."""
    import polycone
    from studies import yarn_slack

    calls = []
    real = polycone.threshold

    def counting(net, *a, **k):
        calls.append(net.identity())
        return real(net, *a, **k)

    monkeypatch.setattr(polycone, "threshold", counting)
    monkeypatch.setattr(yarn_slack, "_SAMPLES", {})
    p = {"N": 8, "m": 4, "r": 2, "sigma": 0.0, "n_edges": 3, "laws": "gaussian",
         "part": "edges"}
    recs = [yarn_point({**p, "eps": e}, np.random.SeedSequence(5)) for e in (0.1, 1.0, 10.0)]
    assert len(calls) == 1 and len({r["lam_c"] for r in recs}) == 1
    assert [r["lam"] / r["lam_c"] for r in recs] == pytest.approx([1.1, 2.0, 11.0])
    yarn_point({**p, "eps": 1.0}, np.random.SeedSequence(6))  # another sample
    assert len(calls) == 2
