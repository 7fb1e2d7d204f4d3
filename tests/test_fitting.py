"""Power-law fits: recovery within errors, coverage of the error bars, goodness of
fit, corrections to scaling, the disorder bootstrap, window scans, bad input."""

import numpy as np
import pandas as pd
import pytest

from ensembles.disorder.fitting import bootstrap_power_law, fit_power_law, window_scan

BETA, AMP = 0.75, 2.0
EPS = np.geomspace(0.01, 0.5, 12)
WINDOW = (0.01, 0.5)


def noisy(rng: np.random.Generator, rel: float = 0.03, eps: np.ndarray = EPS,
          law=lambda e: AMP * e**BETA) -> tuple[np.ndarray, np.ndarray]:
    """Values of ``law`` with Gaussian relative noise ``rel``, and their errors."""
    y = law(eps)
    return y * (1 + rel * rng.standard_normal(eps.size)), rel * y


def per_sample_table(rng: np.random.Generator, n_samples: int = 40) -> pd.DataFrame:
    """Disorder samples whose curves share an amplitude and a tilt (so the values of
    one sample at different epsilon are correlated), with mean exactly A eps^beta."""
    c = 0.1 * rng.standard_normal((n_samples, 1))
    tilt = 0.05 * rng.standard_normal((n_samples, 1))
    lev = np.log(EPS / np.sqrt(EPS[0] * EPS[-1]))
    v = AMP * EPS**BETA * (1 + c) * (1 + tilt * lev)
    v = v * (1 + 0.05 * rng.standard_normal(v.shape))
    return pd.DataFrame(dict(sample=np.repeat(np.arange(n_samples), EPS.size),
                             eps=np.tile(EPS, n_samples), order_parameter=v.ravel(),
                             order_parameter_se=0.05 * v.ravel()))


def test_pure_fit_recovers_exponent():
    rng = np.random.default_rng(11)
    y, se = noisy(rng)
    f = fit_power_law(EPS, y, se, window=WINDOW)
    print(f"beta = {f.beta:.4f} +- {f.beta_se:.4f}, A = {f.A:.3f} +- {f.A_se:.3f}, "
          f"chi2/dof = {f.chi2:.2f}/{f.dof}, p = {f.p_value:.3f}")
    assert abs(f.beta - BETA) < 3 * f.beta_se
    assert abs(f.A - AMP) < 3 * f.A_se
    assert (f.n_points, f.dof, f.params) == (12, 10, ("A", "beta"))
    assert f.covariance.shape == (2, 2) and np.isclose(f.covariance[1, 1], f.beta_se**2)
    assert np.allclose(f.predict(EPS), f.A * EPS**f.beta)
    # the window is honoured: points outside it are ignored
    g = fit_power_law(EPS, y, se, window=(0.02, 0.3))
    assert g.n_points == np.count_nonzero((EPS >= 0.02) & (EPS <= 0.3))


def test_error_bars_cover_and_p_values_are_uniform():
    rng = np.random.default_rng(12)
    n_sets = 300
    hits, pvals = [], []
    for _ in range(n_sets):
        y, se = noisy(rng)
        f = fit_power_law(EPS, y, se, window=WINDOW)
        hits.append(abs(f.beta - BETA) < 1.96 * f.beta_se)
        pvals.append(f.p_value)
    cover, mean_p = np.mean(hits), np.mean(pvals)
    print(f"coverage of +-1.96 se: {cover:.3f}; mean p-value {mean_p:.3f}")
    assert 0.90 <= cover <= 0.99
    assert abs(mean_p - 0.5) < 0.05


def test_wrong_model_has_small_p_value():
    rng = np.random.default_rng(13)
    y, se = noisy(rng, rel=0.01, law=lambda e: AMP * e**BETA * (1 + 2.0 * e))
    f = fit_power_law(EPS, y, se, window=WINDOW)
    print(f"pure law on a corrected curve: chi2/dof = {f.chi2:.1f}/{f.dof}, p = {f.p_value:.2e}")
    assert f.p_value < 1e-3


@pytest.mark.parametrize("omega", [0.8, "fit"])
def test_corrections_to_scaling_recovered(omega):
    law = lambda e: AMP * e**BETA * (1 + 1.5 * e**0.8)  # noqa: E731
    y = law(EPS)
    f = fit_power_law(EPS, y, 1e-4 * y, window=(0.0, 1.0), omega=omega)
    print(f"omega={omega}: beta={f.beta:.6f} B={f.B:.6f} omega={f.omega:.6f} +- {f.omega_se}")
    assert np.isclose(f.beta, BETA, atol=1e-6) and np.isclose(f.B, 1.5, atol=1e-5)
    assert np.isclose(f.omega, 0.8, atol=1e-5) and f.chi2 < 1e-6
    assert f.params == (("A", "beta", "B") if omega == 0.8 else ("A", "beta", "B", "omega"))
    assert np.isnan(f.omega_se) == (omega == 0.8)


def test_corrections_fit_with_noise_is_within_errors():
    rng = np.random.default_rng(14)
    eps = np.geomspace(0.005, 0.8, 20)
    y, se = noisy(rng, rel=0.005, eps=eps, law=lambda e: AMP * e**BETA * (1 + 1.5 * e**0.8))
    f = fit_power_law(eps, y, se, window=(0.0, 1.0), omega="fit")
    print(f"noisy corrections fit: beta={f.beta:.4f}+-{f.beta_se:.4f} "
          f"omega={f.omega:.3f}+-{f.omega_se:.3f} B={f.B:.3f}+-{f.B_se:.3f} p={f.p_value:.2f}")
    for est, err, true in ((f.beta, f.beta_se, BETA), (f.omega, f.omega_se, 0.8),
                           (f.B, f.B_se, 1.5)):
        assert abs(est - true) < 3 * err


def test_bootstrap_error_covers_where_naive_errors_do_not():
    rng = np.random.default_rng(15)
    n_sets = 300
    boot_hits, naive_hits, ratio = [], [], []
    for k in range(n_sets):
        b = bootstrap_power_law(per_sample_table(rng), WINDOW, seed=k, n_boot=200)
        boot_hits.append(abs(b.fit.beta - BETA) < 1.96 * b.beta_se)
        naive_hits.append(abs(b.fit.beta - BETA) < 1.96 * b.fit.beta_se)
        ratio.append(b.beta_se / b.fit.beta_se)
        assert b.n_failed == 0
        lo, hi = b.beta_interval
        assert lo < b.fit.beta < hi
    cover, naive = np.mean(boot_hits), np.mean(naive_hits)
    print(f"bootstrap coverage {cover:.3f}; naive (sample-mean fit) coverage {naive:.3f}; "
          f"mean se ratio boot/naive {np.mean(ratio):.2f}")
    assert 0.90 <= cover <= 0.99
    assert naive < 0.88  # the correlated tilt is what the bootstrap is for


def test_bootstrap_points_mode_and_corrections_run_seeded():
    tab = per_sample_table(np.random.default_rng(16))
    a = bootstrap_power_law(tab, WINDOW, seed=1, n_boot=100, pool="points")
    b = bootstrap_power_law(tab, WINDOW, seed=np.random.default_rng(1), n_boot=100,
                            pool="points")
    assert a.beta_se == b.beta_se  # same seed, same answer
    assert abs(a.fit.beta - BETA) < 3 * a.beta_se
    c = bootstrap_power_law(tab, WINDOW, seed=2, n_boot=30, omega=1.0)
    assert c.draws.shape == (30, 3) and set(c.se) == {"A", "beta", "B"}


def test_window_scan_is_tidy():
    rng = np.random.default_rng(17)
    y, se = noisy(rng)
    df = window_scan(EPS, y, se, lows=EPS[:4], highs=EPS[-3:])
    assert list(df.columns[:5]) == ["eps_lo", "eps_hi", "n_points", "beta", "beta_se"]
    assert len(df) == 12 and (df.n_points >= 3).all()
    # every window's estimate is consistent with the truth
    assert (np.abs(df.beta - BETA) < 4 * df.beta_se).all()
    full = window_scan(EPS, y, se)
    assert (full.n_points >= 3).all() and len(full) == sum(range(1, EPS.size - 1))


@pytest.mark.parametrize(
    ("eps", "y", "se", "window", "kw", "match"),
    [
        (EPS, -np.ones(12), np.ones(12), WINDOW, {}, "y must be finite and > 0"),
        (np.r_[0.0, EPS[1:]], np.ones(12), np.ones(12), (0.0, 1.0), {}, "epsilon must be"),
        (EPS, np.r_[np.nan, np.ones(11)], np.ones(12), WINDOW, {}, "y holds NaN"),
        (EPS, np.ones(12), np.zeros(12), WINDOW, {}, "se must be finite and > 0"),
        (EPS, np.ones(12), np.ones(12), (0.3, 0.5), {}, "holds 2 points of epsilon"),
        (EPS, np.ones(12), np.ones(12), (0.5, 0.1), {}, "lo < hi"),
        (EPS, np.ones(11), np.ones(12), WINDOW, {}, "differ in length"),
        (EPS[:3], np.ones(3), np.ones(3), WINDOW, {"omega": "fit"}, "fewer than the 4"),
        (EPS, np.ones(12), np.ones(12), WINDOW, {"omega": -1.0}, "omega must be"),
    ],
)
def test_bad_input_names_the_parameter(eps, y, se, window, kw, match):
    with pytest.raises(ValueError, match=match):
        fit_power_law(eps, y, se, window=window, **kw)


def test_bootstrap_bad_input():
    tab = per_sample_table(np.random.default_rng(18), n_samples=5)
    with pytest.raises(ValueError, match="lacks column"):
        bootstrap_power_law(tab.drop(columns="order_parameter_se"), WINDOW, seed=0, pool="points")
    with pytest.raises(ValueError, match="repeats"):
        bootstrap_power_law(pd.concat([tab, tab]), WINDOW, seed=0)
    with pytest.raises(ValueError, match="need >= 2"):
        bootstrap_power_law(tab[tab["sample"] == 0], WINDOW, seed=0)
    with pytest.raises(TypeError):
        bootstrap_power_law(tab, WINDOW)  # the seed is required
