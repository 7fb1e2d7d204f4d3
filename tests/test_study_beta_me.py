"""The beta_me study's analysis on curves whose exponents are known exactly."""

import numpy as np
import pandas as pd
import pytest

from studies.beta_me import EPS, NU, analyse


def _curves(beta_of_N, n_fibres=4, seed=0, c=0.0):
    """Power laws ``a_i eps^beta (1 + c eps)`` per fibre (a_i random), per N."""
    rng = np.random.default_rng(seed)
    rows = []
    for sc, beta_N in beta_of_N.items():
        for N, beta in beta_N.items():
            for i in range(n_fibres):
                a = rng.uniform(0.5, 2.0)
                for e in EPS:
                    y = a * e**beta * (1 + c * e)
                    rows.append({"scenario": sc, "N": N, "sample": i, "eps": e,
                                 "order_parameter": y, "order_parameter_se": 1e-3 * y,
                                 "seconds": 1.0})
    return pd.DataFrame(rows)


def test_local_exponents_of_exact_power_laws():
    curves = _curves({"max_entropy": {10_000: 0.7, 100_000: 0.7},
                      "max_slack": {10_000: 0.5, 100_000: 0.5}})
    summary, local, limits, _ = analyse(curves, x_min=3.0, eps_fit_max=0.1,
                                        mean_field=False, collapse=False)
    # every window of 3 consecutive eps, for each scenario and size
    assert len(local) == 2 * 2 * (len(EPS) - 2)
    for sc, beta in (("max_entropy", 0.7), ("max_slack", 0.5)):
        sub = local[local.scenario == sc]
        np.testing.assert_allclose(sub.beta, beta, atol=1e-12)
        lim = limits[(limits.scenario == sc) & limits.beta_inf.notna()]
        assert len(lim) and np.allclose(lim.beta_inf, beta, atol=1e-9)
        fit = summary[sc]["eps_to_zero"]
        assert fit["beta_0"] == pytest.approx(beta, abs=1e-9)
    assert local.mean_field_max_slack.isna().all()  # not asked


def test_limits_follow_the_size_correction():
    # beta(N) = 0.75 - 2 N^(-1/nu): the N -> infinity limit must undo the drift
    b = {N: 0.75 - 2 * N ** (-1 / NU) for N in (1000, 10_000, 100_000)}
    summary, local, limits, _ = analyse(_curves({"max_entropy": b}), x_min=3.0,
                                        mean_field=False, collapse=False)
    lim = limits[limits.beta_inf.notna() & (limits.sizes >= 2)]
    assert len(lim)
    np.testing.assert_allclose(lim.beta_inf, 0.75, atol=1e-9)
    assert summary["max_entropy"]["eps_to_zero"]["beta_0"] == pytest.approx(0.75, abs=1e-6)
    # the scaling region: at N = 1000 only windows with eps N^(1/2) >= 3 (eps >= 0.095)
    used = limits[limits.sizes == 3]
    assert (used.eps * 1000 ** 0.5 >= 3).all()


def test_eps_correction_is_fitted_out():
    # y = a eps^0.75 (1 + c eps): local exponent 0.75 + c eps / (1 + c eps) -> 0.75
    curves = _curves({"max_entropy": {100_000: 0.75, 1_000_000: 0.75}}, c=0.5)
    summary, local, _, _ = analyse(curves, x_min=3.0, eps_fit_max=0.1, mean_field=False,
                                     collapse=False)
    assert local.beta.max() > 0.76  # the correction is there at eps ~ 0.3
    assert summary["max_entropy"]["eps_to_zero"]["beta_0"] == pytest.approx(0.75, abs=0.01)


def test_too_few_fibres_give_no_exponent():
    curves = _curves({"max_entropy": {1000: 0.7}}, n_fibres=1)
    summary, local, limits, _ = analyse(curves, mean_field=False, collapse=False)
    assert len(local) == 0 and len(limits) == 0


def test_a_gap_in_one_size_makes_no_wide_window():
    curves = _curves({"max_entropy": {1000: 0.7, 10_000: 0.7}})
    # N = 10^4 has only the first and the last two eps so far
    keep = (curves.N == 1000) | curves.eps.isin([EPS[0], EPS[-2], EPS[-1]])
    _, local, _, _ = analyse(curves[keep], mean_field=False, collapse=False)
    assert not (local.N == 10_000).any()
    assert (local.N == 1000).sum() == len(EPS) - 2
