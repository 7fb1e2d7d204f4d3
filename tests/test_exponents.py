"""Local exponents and their extrapolation (ensembles.disorder.exponents), on curves whose local
exponent is known in closed form, and a bootstrap checked against fresh re-draws."""

import numpy as np
import pandas as pd
import pytest

from ensembles.disorder.exponents import extrapolate_exponent, local_exponents

GRID = np.logspace(-3, 1, 13)  # 3 points a decade


def _table(values: np.ndarray, se: np.ndarray | None = None) -> pd.DataFrame:
    n_s, n_e = values.shape
    d = {"sample": np.repeat(np.arange(n_s), n_e), "eps": np.tile(GRID, n_s),
         "order_parameter": values.ravel()}
    if se is not None:
        d["order_parameter_se"] = se.ravel()
    return pd.DataFrame(d)


def test_pure_power_law_with_random_amplitudes_is_exact():
    rng = np.random.default_rng(1)
    A = rng.uniform(0.5, 2.0, size=(16, 1))
    loc = local_exponents(_table(A * GRID**0.75), seed=2)
    assert len(loc) == GRID.size - 2
    np.testing.assert_allclose(loc.beta, 0.75, atol=1e-12)
    assert loc.se.max() < 1e-12  # every resampled mean curve is the same power law
    assert (loc.se_mc == 0).all() and (loc.n_samples == 16).all()


def test_closed_form_curve_three_point_window():
    # y = sqrt(eps (1 + eps)): the three-point slope is the centred difference
    y = np.sqrt(GRID * (1 + GRID))
    loc = local_exponents(_table(y[None, :]))
    q = np.log(GRID[1] / GRID[0])
    exact = 0.5 + 0.5 * (np.log1p(GRID[2:]) - np.log1p(GRID[:-2])) / (2 * q)
    np.testing.assert_allclose(loc.beta, exact, rtol=1e-12)
    np.testing.assert_allclose(loc.eps, GRID[1:-1], rtol=1e-12)
    assert loc.se.isna().all()  # one sample: no disorder error
    # the local exponent tends to 1/2 as eps -> 0 and to 1 far above
    assert abs(loc.beta.iloc[0] - 0.5) < 2e-3 and loc.beta.iloc[-1] > 0.9


def test_monte_carlo_error_is_propagated():
    y = GRID**0.6
    se = 0.01 * y
    loc = local_exponents(_table(y[None, :], se[None, :]), points=2)
    dx = np.log(GRID[1] / GRID[0])
    np.testing.assert_allclose(loc.se_mc, np.sqrt(2) * 0.01 / dx, rtol=1e-12)
    # and it is the spread of the slope under that noise
    rng = np.random.default_rng(3)
    slopes = [local_exponents(_table((y + se * rng.standard_normal(y.size))[None, :]),
                              points=2).beta.iloc[4] for _ in range(400)]
    assert np.std(slopes) == pytest.approx(loc.se_mc.iloc[4], rel=0.15)


def test_bootstrap_error_matches_fresh_redraws():
    # per-sample exponents b_i ~ N(0.6, 0.05): the bootstrap over one set of 16 samples
    # must reproduce the spread of the estimator over fresh sets of 16
    def draw(rng):
        b = rng.normal(0.6, 0.05, size=(16, 1))
        return _table(GRID**b)

    rng = np.random.default_rng(4)
    fresh = np.array([local_exponents(draw(rng), n_boot=2, seed=0).beta.to_numpy()
                      for _ in range(300)])
    truth = fresh.std(axis=0, ddof=1)
    boot = np.array([local_exponents(draw(rng), n_boot=600, seed=k).se.to_numpy()
                     for k in range(12)])
    ratio = np.median(boot, axis=0) / truth
    assert np.all((ratio > 0.7) & (ratio < 1.3)), ratio


def test_bad_input_is_named():
    t = _table(np.ones((2, GRID.size)))
    with pytest.raises(ValueError, match="points"):
        local_exponents(t, points=1)
    with pytest.raises(ValueError, match="repeats"):
        local_exponents(pd.concat([t, t]))
    with pytest.raises(ValueError, match="lacks"):
        local_exponents(t.drop(columns="order_parameter"))


def test_extrapolation_recovers_the_limit():
    N = np.array([500.0, 1000, 2000, 5000, 20000])
    beta = 0.75 + 0.3 * N**-0.5
    se = np.full(N.size, 1e-3)
    fixed = extrapolate_exponent(N, beta, se, omega=0.5)
    assert fixed.a == pytest.approx(0.75, abs=1e-10) and fixed.a_se < 2e-3
    fitted = extrapolate_exponent(N, beta, se)
    assert fitted.a == pytest.approx(0.75, abs=1e-4)
    assert fitted.omega == pytest.approx(0.5, abs=1e-2)
    with pytest.raises(ValueError, match="omega"):
        extrapolate_exponent(N[:3], beta[:3], se[:3])
