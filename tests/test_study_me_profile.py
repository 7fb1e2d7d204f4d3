"""The max-entropy profile study on a tiny configuration (tables, normalizations, the
distances it prints recomputed from its own profile table, resume), and its rms helper
on curves of known distance."""

import json

import numpy as np
import pandas as pd
import pytest
from threadpoolctl import threadpool_limits

from studies.me_profile import EDGES, SCENARIOS, closest, main, rms_distance, unit_mean

ARGS = ["--N", "20", "--yarn-N", "6", "--eps", "0.5", "--seconds", "0.3", "--yarn-seconds",
        "0.3", "--chains", "2", "--keep-every", "2"]


def test_rms_distance_of_known_curves():
    s = np.linspace(0, 1, 501)
    y = np.sin(3 * s) + s**2
    assert rms_distance(y, y) == 0.0
    for c in (1e-3, 0.25, -2.0):
        assert rms_distance(y, y + c) == pytest.approx(abs(c), rel=1e-12)
    # sin over whole periods on a periodic grid: rms 1/sqrt(2)
    t = np.arange(400) / 400
    assert rms_distance(np.sin(2 * np.pi * 3 * t), np.zeros(400)) == pytest.approx(
        2**-0.5, rel=1e-12)
    # symmetric: the distance does not depend on the order
    assert rms_distance(y, np.cos(s)) == rms_distance(np.cos(s), y)
    with pytest.raises(ValueError, match="shape"):
        rms_distance(y, y[:-1])
    with pytest.raises(ValueError, match="finite"):
        rms_distance(y, np.where(s > 0.5, np.nan, y))


def test_unit_mean_and_closest():
    np.testing.assert_allclose(unit_mean([1.0, 2.0, 3.0]), [0.5, 1.0, 1.5], rtol=1e-15)
    assert closest({"critical": 0.3, "stretch_slip": 0.1, "max_slack": 0.2}) == "stretch_slip"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("me_profile")
    with threadpool_limits(limits=1):  # as `python -m studies` runs it
        main(ARGS + ["--out", str(out)])
    return out


def test_tables_and_figures_are_written(run):
    d = pd.read_parquet(run / "distances.parquet")
    assert list(d.model) == ["self_coupled", "yarn"] and list(d.N) == [20, 6]
    assert set(d.closest) <= set(SCENARIOS) and (d.n_samples == 1).all()
    assert (d.order_parameter_se > 0).all() and (d.seconds > 0).all()
    assert json.loads((run / "distances.json").read_text())[0]["closest"] == d.closest[0]
    for model in ("self_coupled", "yarn"):
        assert (run / f"me_profile_{model}.png").read_bytes()[:4] == b"\x89PNG"


def test_distances_are_those_of_the_profile_table(run):
    from polycone.theory import critical_profile

    d = pd.read_parquet(run / "distances.parquet")
    p = pd.read_parquet(run / "profile.parquet")
    for r in d.itertuples():
        g = p[p.model == r.model].sort_values("e")
        assert len(g) == r.N + 1
        np.testing.assert_allclose(g.s, (np.arange(r.N + 1) + 0.5) / (r.N + 1), rtol=1e-15)
        for col in ["T_mean"] + [f"T_{k}" for k in SCENARIOS]:
            assert g[col].mean() == pytest.approx(1.0, rel=1e-12), col  # unit mean
        np.testing.assert_allclose(g.T_critical, unit_mean(critical_profile(g.s)), rtol=1e-12)
        for k in SCENARIOS:
            want = np.sqrt(np.mean((g.T_mean - g[f"T_{k}"]) ** 2))
            assert getattr(r, f"rms_{k}") == pytest.approx(want, rel=1e-12)
        # free ends (and elements forced to 0): T = 0 in every draw, MCSE 0; others > 0
        assert g.T_mean.iloc[0] == 0 and g.T_mean.iloc[-1] == 0
        assert (g.T_se[g.T_mean == 0] == 0).all() and (g.T_se[g.T_mean > 0] > 0).all()
        assert (g.T_mean > 0).sum() >= r.N - 4
        assert r.noise_rms == pytest.approx(np.sqrt(np.mean(g.T_se**2)), rel=1e-12)


def test_element_tension_distributions_are_normalized(run):
    h = pd.read_parquet(run / "element_tension.parquet")
    width = np.diff(EDGES)
    for _, g in h.groupby("model"):
        assert len(g) == len(width)
        # max entropy: the bins and the fraction beyond the last one make all live elements
        assert (g.density * width).sum() + g.beyond.iloc[0] == pytest.approx(1.0, abs=1e-9)
        # max slack: the positive tensions and those at exactly 0, at most all of them
        ms = (g.density_max_slack * width).sum() + g.max_slack_zero.iloc[0]
        assert 0.5 < ms <= 1.0 + 1e-9


def test_rerun_resumes_and_recomputes_nothing(run):
    before = {p.name: p.read_bytes() for p in (run / "runs").iterdir()}
    d0 = pd.read_parquet(run / "distances.parquet")
    with threadpool_limits(limits=1):
        main(ARGS + ["--out", str(run)])
    assert {p.name: p.read_bytes() for p in (run / "runs").iterdir()} == before
    pd.testing.assert_frame_equal(pd.read_parquet(run / "distances.parquet"), d0)
