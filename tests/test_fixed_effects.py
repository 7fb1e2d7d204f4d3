"""Fixed-effects power law: a common exponent over samples whose amplitudes differ.

Synthetic disorder samples ``y_s(eps) = A_s eps^beta`` with lognormal amplitudes and
relative noise at their stated errors; each sample covers its own part of the epsilon
grid (as when epsilon is relative to the sample's own threshold), with the amplitude
tied to where it starts, so that a pooled fit with one amplitude is biased.
"""

import numpy as np
import pandas as pd
import pytest

from ensembles.disorder.fitting import fit_power_law
from ensembles.disorder.fixed_effects import fit_power_law_fixed_effects

BETA = 0.75
GRID = np.geomspace(1e-3, 1.0, 13)
WINDOW = (1e-3, 1.0)


def samples(rng, n_samples=8, rel=1e-3, points=7):
    rows = []
    for s in range(n_samples):
        start = rng.integers(0, GRID.size - points + 1)
        eps = GRID[start:start + points]
        amp = np.exp(0.5 * rng.standard_normal() + 0.4 * start)  # differ, and with coverage
        y = amp * eps**BETA
        rows.append(pd.DataFrame({"sample": s, "eps": eps,
                                  "order_parameter": y * (1 + rel * rng.standard_normal(eps.size)),
                                  "order_parameter_se": rel * y}))
    return pd.concat(rows, ignore_index=True)


def test_fixed_effects_recovers_beta_where_the_pooled_fit_cannot():
    t = samples(np.random.default_rng(1))
    fe = fit_power_law_fixed_effects(t, WINDOW)
    pooled = fit_power_law(t.eps, t.order_parameter, t.order_parameter_se, window=WINDOW,
                           scale_errors=True)
    print(f"fixed effects {fe.beta:.5f} +- {fe.beta_se:.5f} (chi2/dof {fe.chi2_dof:.2f}); "
          f"pooled {pooled.beta:.4f} +- {pooled.beta_se:.4f} (chi2/dof {pooled.chi2_dof:.3g})")
    assert abs(fe.beta - BETA) < 3 * fe.beta_se
    assert 0.3 < fe.chi2_dof < 3
    assert fe.n_samples == 8 and len(fe.amplitudes) == 8 and fe.samples_dropped == []
    # the pooled fit reads the amplitudes as noise: chi2/dof in the thousands, the
    # error inflated by its square root (tens), and still off by many of the honest
    # errors (the slope is biased by which samples cover which epsilon)
    assert pooled.chi2_dof > 1e3
    assert pooled.beta_se > 30 * fe.beta_se
    assert abs(pooled.beta - BETA) > 20 * fe.beta_se


def test_fixed_effects_error_is_honest():
    """Over 400 synthetic replicates |beta - 0.75| <= beta_se in about 68% of them."""
    rng = np.random.default_rng(2)
    z = []
    for _ in range(400):
        f = fit_power_law_fixed_effects(samples(rng), WINDOW, model_error=False)
        z.append((f.beta - BETA) / f.beta_se)
    z = np.asarray(z)
    cover = np.mean(np.abs(z) <= 1)
    print(f"coverage of 1 sigma: {cover:.3f}; mean z {z.mean():.3f}, sd {z.std():.3f}")
    assert 0.61 <= cover <= 0.75  # 68% +- 3 binomial SE
    assert abs(z.mean()) < 0.15 and 0.9 < z.std() < 1.1


def test_model_error_from_adjacent_windows():
    """A curve whose local exponent drifts (a correction to scaling): the model error is
    half the spread of the slopes of the window and its neighbours, and the total error
    holds it in quadrature; on a pure power law it is at the noise level."""
    eps = GRID
    rows = []
    for s, amp in enumerate((1.0, 2.0, 0.5)):
        y = amp * eps**BETA * (1 + 2.0 * eps**0.5)
        rows.append(pd.DataFrame({"sample": s, "eps": eps, "order_parameter": y,
                                  "order_parameter_se": 1e-6 * y}))
    t = pd.concat(rows, ignore_index=True)
    win = (GRID[3] * 0.999, GRID[8] * 1.001)
    f = fit_power_law_fixed_effects(t, win)
    slopes = [f.beta] + [b for _, _, b in f.adjacent]
    assert len(f.adjacent) == 2
    assert f.beta_model_se == pytest.approx((max(slopes) - min(slopes)) / 2)
    assert f.beta_model_se > 100 * f.beta_se
    assert f.beta_total_se == pytest.approx(np.hypot(f.beta_se, f.beta_model_se))
    pure = t.assign(order_parameter=t.order_parameter / (1 + 2.0 * t.eps**0.5))
    g = fit_power_law_fixed_effects(pure, win)
    assert g.beta == pytest.approx(BETA, abs=1e-9) and g.beta_model_se < 1e-9


def test_bootstrap_and_dropped_samples():
    t = samples(np.random.default_rng(3), n_samples=12)
    one = pd.DataFrame({"sample": [99], "eps": [0.01], "order_parameter": [1.0],
                        "order_parameter_se": [1e-3]})
    f = fit_power_law_fixed_effects(pd.concat([t, one]), WINDOW, n_boot=300, seed=4)
    assert f.samples_dropped == [99] and f.n_samples == 12
    assert 0.3 < f.beta_se_boot / f.beta_se < 3
    with pytest.raises(ValueError, match="seed"):
        fit_power_law_fixed_effects(t, WINDOW, n_boot=10)
    with pytest.raises(ValueError, match="no sample"):
        fit_power_law_fixed_effects(one, WINDOW)


def test_max_entropy_study_fits_fixed_effects():
    from studies.max_entropy import fit_beta

    t = samples(np.random.default_rng(5))
    f = fit_beta(t.eps, t.order_parameter, t.order_parameter_se, t["sample"], window=(1e-3, 0.1))
    assert f["method"] == "fixed effects"
    assert abs(f["beta"] - BETA) < 3 * f["beta_se"] and f["chi2_red"] < 3
    assert np.isfinite(f["beta_model_se"])  # the window one grid point up exists
    f = fit_beta(t.eps, t.order_parameter, t.order_parameter_se, t["sample"])
    assert np.isnan(f["beta_model_se"])
    one = t[t["sample"] == 0]
    g = fit_beta(one.eps, one.order_parameter, one.order_parameter_se)  # the old call, one sample
    assert g["method"] == "single sample" and abs(g["beta"] - BETA) < 3 * g["beta_se"]


def test_beta_study_windows_carry_fixed_effects(monkeypatch):
    import studies.beta as study

    # the exact mean-field slope costs eigen-solves and is not what is tested here
    monkeypatch.setattr(study, "_mean_field_slope", lambda eps: float("nan"))
    _windows = study._windows

    rng = np.random.default_rng(6)
    grid = np.geomspace(1e-3, 1.0, 7)
    rows = []
    for N in (500, 1000, 2000):
        for s in range(4):
            y = np.exp(0.5 * rng.standard_normal()) * grid**BETA * (1 + 0.5 * grid**0.5)
            rows.append(pd.DataFrame({"N": N, "sample": s, "eps": grid,
                                      "order_parameter": y * (1 + 1e-3 * rng.standard_normal(7)),
                                      "order_parameter_se": 1e-3 * y}))
    table, limits = _windows(pd.concat(rows, ignore_index=True), 0.5, seed=1)
    assert {"beta_fe", "beta_fe_se", "beta_fe_model_se", "beta_fe_total_se"} <= set(table)
    mid = table[table.window == "0.01..0.1"]
    # the correction to scaling makes the slope drift: the window's model error shows it
    assert (mid.beta_fe_model_se > mid.beta_fe_se_boot).all()
    assert all("beta_inf_fe" in lim and lim["beta_inf_fe_se"] >= lim["beta_inf_fe_se_stat"]
               for lim in limits)


def test_fixed_effects_match_dummy_variable_least_squares():
    """Slope, chi2, dof (points less the rank of the design: one intercept per sample and
    the slope), p-value and the chi2-scaled error against weighted ``lstsq`` with one
    indicator column per sample."""
    from scipy.stats import chi2 as chi2_law

    rng = np.random.default_rng(5)
    t = samples(rng, n_samples=5, rel=1e-3, points=4)
    t["order_parameter_se"] /= 3  # errors understated threefold, so that scale_errors applies
    fe = fit_power_law_fixed_effects(t, WINDOW, scale_errors=True, model_error=False)
    ids = pd.factorize(t["sample"])[0]
    X = np.column_stack([np.log(t.eps), np.eye(ids.max() + 1)[ids]])
    y, sw = np.log(t.order_parameter), t.order_parameter / t.order_parameter_se
    coef, rss, rank, _ = np.linalg.lstsq(X * sw.to_numpy()[:, None], y * sw, rcond=None)
    dof = len(t) - rank
    cov = np.linalg.inv((X * sw.to_numpy()[:, None] ** 2).T @ X)
    assert rank == 6 and fe.dof == dof == 20 - 5 - 1
    assert fe.beta == pytest.approx(coef[0], rel=1e-10)
    assert fe.chi2 == pytest.approx(rss[0], rel=1e-8)
    assert fe.beta_se_stated == pytest.approx(np.sqrt(cov[0, 0]), rel=1e-8)
    assert fe.chi2 > dof  # so the error is scaled by sqrt(chi2 / dof)
    assert fe.beta_se == pytest.approx(np.sqrt(cov[0, 0] * rss[0] / dof), rel=1e-8)
    assert fe.p_value == pytest.approx(chi2_law.sf(rss[0], dof), rel=1e-8)


def test_fixed_effects_chi2_has_mean_dof():
    """At honest errors chi2 has mean dof: over 300 replicates of 3 samples x 4 points
    (12 points less 3 intercepts and the slope: dof 8) the mean is 8 within 4 of its
    standard errors (0.23)."""
    rng = np.random.default_rng(6)
    fits = [fit_power_law_fixed_effects(samples(rng, n_samples=3, points=4), WINDOW,
                                        model_error=False) for _ in range(300)]
    assert {f.dof for f in fits} == {8}
    chi2 = np.array([f.chi2 for f in fits])
    assert abs(chi2.mean() - 8) < 4 * np.sqrt(2 * 8 / chi2.size)


def test_samples_with_two_points_enter_and_one_point_is_dropped():
    rng = np.random.default_rng(7)
    t = samples(rng, n_samples=3, points=4)
    t = t[~((t["sample"] == 0) & (t.index % 4 >= 2))]  # sample 0: its first two points
    t = t[~((t["sample"] == 1) & (t.index % 4 >= 1))]  # sample 1: one point, dropped
    fe = fit_power_law_fixed_effects(t, WINDOW, model_error=False)
    assert fe.samples_dropped == [1] and fe.n_samples == 2 and set(fe.amplitudes) == {0, 2}
    assert fe.n_points == 6 and fe.dof == 6 - 2 - 1


def test_errors_are_scaled_from_one_degree_of_freedom():
    rng = np.random.default_rng(8)
    t = samples(rng, n_samples=2, points=2, rel=1e-2)  # 4 points, 2 samples: dof = 1
    t["order_parameter_se"] /= 100  # understated a hundredfold: chi2 >> 1
    fe = fit_power_law_fixed_effects(t, WINDOW, scale_errors=True, model_error=False)
    assert fe.dof == 1 and fe.chi2 > 1
    assert fe.beta_se == pytest.approx(fe.beta_se_stated * np.sqrt(fe.chi2), rel=1e-12)


def test_no_degree_of_freedom_keeps_the_stated_error():
    t = samples(np.random.default_rng(9), n_samples=1, points=2)  # a line through 2 points
    fe = fit_power_law_fixed_effects(t, WINDOW, scale_errors=True, model_error=False)
    assert fe.dof == 0 and np.isnan(fe.p_value)
    assert np.isfinite(fe.beta_se) and fe.beta_se == fe.beta_se_stated


def test_bootstrap_error_is_the_spread_of_refits_of_resampled_samples():
    """``beta_se_boot`` is the sample standard deviation (ddof 1) of the slopes refitted on
    whole samples drawn with replacement, replayed here with the same generator."""
    t = samples(np.random.default_rng(11), n_samples=6)
    n_boot, seed = 25, 4
    fe = fit_power_law_fixed_effects(t, WINDOW, n_boot=n_boot, seed=seed, model_error=False)
    ids = np.unique(t["sample"])
    rng = np.random.default_rng(seed)
    betas = []
    for _ in range(n_boot):
        pick = rng.integers(0, ids.size, ids.size)
        draw = pd.concat([t[t["sample"] == ids[k]].assign(sample=j)
                          for j, k in enumerate(pick)], ignore_index=True)
        betas.append(fit_power_law_fixed_effects(draw, WINDOW, model_error=False).beta)
    assert fe.beta_se_boot == pytest.approx(np.std(betas, ddof=1), rel=1e-10)
    assert fe.beta_se_boot != pytest.approx(np.std(betas, ddof=2), rel=1e-3)
