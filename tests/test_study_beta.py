"""The beta study on a tiny grid: tables, the max-slack window exponent against the
mean-field slope, and resume (a second run recomputes nothing and gives the same table)."""

import json

import numpy as np
import pandas as pd
import pytest
from threadpoolctl import threadpool_limits

from studies.beta import _mean_field_slope, main

ARGS = ["--N", "40", "60", "80", "--samples", "2", "--slack-samples", "3", "--eps-lo",
        "0.1", "--eps-hi", "1", "--per-decade", "2", "--budget", "0.3", "--target", "0.05",
        "--workers", "1"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("beta")
    with threadpool_limits(limits=1):  # as `python -m studies` runs it (small dense solves)
        main(ARGS + ["--out", str(out)])
    return out


def test_tables_cover_the_grid(run):
    c = pd.read_parquet(run / "curves.parquet")
    assert set(c.scenario) == {"max_slack", "max_entropy"}
    ms = c[c.scenario == "max_slack"]
    assert len(ms) == 3 * 3 * 3  # sizes x samples x epsilon
    me = c[c.scenario == "max_entropy"]
    assert len(me) == 3 * 2 * 3 and set(me.status) == {"ok"}
    assert (me.order_parameter_se > 0).all() and (me.ess > 0).all()
    # the same disorder samples in both scenarios: the same own threshold
    lc = c.groupby(["scenario", "N", "sample"]).Lambda_c.first().unstack(0).dropna()
    np.testing.assert_allclose(lc.max_entropy, lc.max_slack, rtol=1e-12)
    s = json.loads((run / "beta.json").read_text())
    assert s["settings"]["sizes"] == [40, 60, 80]
    w = pd.read_parquet(run / "windows.parquet")
    assert set(w.window) == {"0.1..1"}


def test_max_slack_window_exponent_near_mean_field(run):
    w = pd.read_parquet(run / "windows.parquet")
    ms = w[w.scenario == "max_slack"]
    mf = _mean_field_slope(np.logspace(-1, 0, 3))
    assert ms.mean_field.iloc[0] == pytest.approx(mf)
    # small fibres, few samples: each within 0.15, their mean within 0.06 of the
    # N -> infinity slope on this window (0.620; 1/2 would be the eps -> 0 limit)
    assert np.all(np.abs(ms.beta - mf) < 0.15) and abs(ms.beta.mean() - mf) < 0.06, ms.beta


def test_rerun_resumes_without_recomputing(run, capsys):
    before = pd.read_parquet(run / "curves.parquet")
    with threadpool_limits(limits=1):
        main(ARGS + ["--out", str(run)])
    after = pd.read_parquet(run / "curves.parquet")
    pd.testing.assert_frame_equal(before, after)
