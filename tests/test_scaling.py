"""Finite-size scaling: extrapolation in N with calibrated errors, threshold widths,
scaling collapse recovering known exponents, bad input."""

import numpy as np
import pandas as pd
import pytest

from ensembles.disorder.scaling import (
    collapse,
    collapse_quality,
    collapsed_frame,
    compare,
    extrapolate,
    fit_width,
    threshold_widths,
)
from polycone.theory import Lambda_c

SIZES = np.array([8, 12, 16, 24, 32, 48, 64, 96, 128.0])
B_TRUE, OMEGA_TRUE = 4.0, 1.0


def thresholds(rng: np.random.Generator, se: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """Synthetic Lambda_c(N) = Lambda_c + b N^-omega with Gaussian errors ``se``."""
    v = Lambda_c() + B_TRUE * SIZES**-OMEGA_TRUE
    return v + se * rng.standard_normal(SIZES.size), np.full(SIZES.size, se)


@pytest.mark.parametrize("omega", [1.0, None])
def test_extrapolation_error_covers_the_limit(omega):
    rng = np.random.default_rng(21)
    hits, pvals, om = [], [], []
    for _ in range(300):
        v, se = thresholds(rng)
        r = extrapolate(SIZES, v, se, omega=omega)
        hits.append(abs(r.compare(Lambda_c()).z) < 1.96)
        pvals.append(r.p_value)
        om.append((r.omega - OMEGA_TRUE) / r.omega_se if omega is None else 0.0)
    cover, mean_p = np.mean(hits), np.mean(pvals)
    print(f"omega={omega}: coverage of a {cover:.3f}, mean p {mean_p:.3f}, "
          f"sd of omega pulls {np.std(om):.2f}")
    assert 0.90 <= cover <= 0.99
    assert abs(mean_p - 0.5) < 0.05
    assert r.params == (("a", "b") if omega else ("a", "b", "omega"))
    assert np.allclose(r.predict(SIZES), r.a + r.b * SIZES**-r.omega)


def test_extrapolation_power2_and_wrong_model():
    N = SIZES
    v = 3.0 + 2.0 * N**-0.5 - 1.0 * N**-1.0
    r = extrapolate(N, v, np.full(N.size, 1e-6), model="power2", omega=None)
    print(f"power2: a={r.a:.6f} b={r.b:.4f} c={r.c:.4f} omega={r.omega:.4f}")
    assert np.isclose(r.a, 3.0, atol=1e-4) and np.isclose(r.omega, 0.5, atol=1e-3)
    assert np.isclose(r.c, -1.0, atol=1e-2)
    # the leading correction alone, with omega fixed at a wrong value, is rejected
    bad = extrapolate(N, v + 1e-3 * np.random.default_rng(22).standard_normal(N.size),
                      np.full(N.size, 1e-3), omega=1.0)
    assert bad.p_value < 1e-3


def test_compare_in_units_of_the_error():
    c = compare(6.9, 0.05, 6.83)
    assert np.isclose(c.z, 1.4) and np.isclose(c.difference, 0.07)
    assert np.isclose(c.p_value, 0.1615, atol=1e-3)
    with pytest.raises(ValueError, match="se must be"):
        compare(1.0, 0.0, 1.0)


def test_threshold_width_gives_nu():
    rng = np.random.default_rng(23)
    nu, sizes, n_per = 2.0, np.array([16, 32, 64, 128, 256.0]), 400
    N = np.repeat(sizes, n_per)
    values = 6.83 + 3.0 * N ** (-1 / nu) * rng.standard_normal(N.size)
    values[:5] = np.inf  # samples that never lock are left out of the width
    w = threshold_widths(N, values, seed=5)
    assert list(w.columns) == ["N", "n", "n_inf", "width", "se"] and w.n_inf.iloc[0] == 5
    f = fit_width(w.N, w.width, w.se)
    print(f"nu = {f.nu:.3f} +- {f.nu_se:.3f} (true {nu}); p = {f.fit.p_value:.2f}")
    assert abs(f.nu - nu) < 3 * f.nu_se
    assert np.isclose(f.exponent, -1 / f.nu)


A_TRUE, B_EXP = 0.25, 0.5
COLLAPSE_SIZES = np.array([16, 32, 64, 128.0])


def scaled_data(rng: np.random.Generator, n_per: int = 50, rel: float = 0.02):
    """y = N^-a f(x N^b) with a peaked f, each point at its own random x."""
    N = np.repeat(COLLAPSE_SIZES, n_per)
    x = rng.uniform(0.02, 1.0, N.size)
    X = x * N**B_EXP
    y = N**-A_TRUE * X * np.exp(-X / 3)
    se = rel * y
    return N, x, y + se * rng.standard_normal(N.size), se


def test_collapse_recovers_exponents_within_errors():
    N, x, y, se = scaled_data(np.random.default_rng(24))
    r = collapse(N, x, y, se, a0=0.2, b0=0.4, n_boot=20, seed=3)
    print(f"a = {r.a:.4f} +- {r.a_se:.4f} (curvature) +- {r.a_boot_se:.4f} (bootstrap); "
          f"b = {r.b:.4f} +- {r.b_se:.4f} +- {r.b_boot_se:.4f}; S = {r.S:.3f} "
          f"over {r.n_terms:.1f} terms")
    assert r.success
    assert abs(r.a - A_TRUE) < 3 * r.a_boot_se and abs(r.b - B_EXP) < 3 * r.b_boot_se
    assert 0.7 < r.S < 1.6  # consistent with the errors
    assert r.boot.shape == (20, 2)
    # the truth collapses far better than a wrong exponent
    assert collapse_quality(N, x, y, se, a=A_TRUE, b=B_EXP)[0] < 0.5 * collapse_quality(
        N, x, y, se, a=A_TRUE, b=B_EXP + 0.1)[0]
    df = r.frame(N, x, y, se)
    assert np.allclose(df.Y, y * N**r.a) and np.allclose(df.X, x * N**r.b)
    assert list(collapsed_frame(N, x, y, se, a=0.1, b=0.2).columns) == [
        "N", "x", "y", "se", "X", "Y", "Y_se"]


def test_collapse_with_one_exponent_fixed():
    N, x, y, se = scaled_data(np.random.default_rng(25))
    r = collapse(N, x, y, se, a0=A_TRUE, b0=0.4, fit_a=False)
    print(f"b alone: {r.b:.4f} +- {r.b_se:.4f}")
    assert r.a == A_TRUE and np.isnan(r.a_se) and r.params == ("b",)
    assert abs(r.b - B_EXP) < 4 * r.b_se


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: extrapolate(SIZES, np.ones(9), np.ones(8)), "differ in length"),
        (lambda: extrapolate(SIZES, np.ones(9), np.zeros(9)), "se must be finite and > 0"),
        (lambda: extrapolate(-SIZES, np.ones(9), np.ones(9)), "N must be finite and > 0"),
        (lambda: extrapolate(SIZES, np.r_[np.nan, np.ones(8)], np.ones(9)), "value must be"),
        (lambda: extrapolate(SIZES[:2], np.ones(2), np.ones(2)), "fewer than the 3"),
        (lambda: extrapolate(SIZES, np.ones(9), np.ones(9), model="exp"), "model must be"),
        (lambda: fit_width(np.r_[0.0, SIZES], np.ones(10), np.ones(10)), "N must be"),
        (lambda: collapse(np.full(5, 8.0), np.arange(1, 6), np.ones(5), np.ones(5), a0=0, b0=0),
         "need >= 2 sizes"),
        (lambda: collapse(*scaled_data(np.random.default_rng(0)), a0=0.2, b0=0.4, n_boot=5),
         "explicit seed"),
        (lambda: threshold_widths([8, 8], [1.0, np.nan], seed=0), "NaN"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# ---------------------------------------------------------------- omega with an error


def test_omega_error_is_propagated_into_the_limit():
    N = np.array([16.0, 32, 64, 128, 256])
    v = 6.83 + 3.0 * N**-0.7
    se = np.full(N.size, 1e-3)
    fixed = extrapolate(N, v, se, omega=0.7)
    r = extrapolate(N, v, se, omega=(0.7, 0.1))
    lo, hi = (extrapolate(N, v, se, omega=o).a for o in (0.6, 0.8))
    assert r.a == fixed.a and r.a_se_stat == fixed.a_se and r.omega_se == 0.1
    assert r.a_se_omega == pytest.approx(abs(hi - lo) / 2)
    assert r.a_se == pytest.approx(np.hypot(fixed.a_se, r.a_se_omega))
    assert r.a_se > 5 * fixed.a_se
    assert fixed.a_se_omega == 0.0
    assert extrapolate(N, v, se, omega=(0.7, 0.0)).a_se == fixed.a_se
    one_sided = extrapolate(N, v, se, omega=(0.05, 0.1))  # 0.05 - 0.1 <= 0: one side
    assert one_sided.a_se_omega == pytest.approx(
        abs(extrapolate(N, v, se, omega=0.15).a - one_sided.a))
    with pytest.raises(ValueError, match="omega"):
        extrapolate(N, v, se, omega=(-0.7, 0.1))
    with pytest.raises(ValueError, match="se"):
        extrapolate(N, v, se, omega=(0.7, np.nan))


def test_propagated_omega_error_covers_where_a_fixed_omega_does_not():
    """omega measured elsewhere with error 0.1 (a fresh measurement per replicate): the
    limit's error with omega's part covers the truth about 68% of the time; treating
    the measured omega as exact does not come close."""
    rng = np.random.default_rng(7)
    N = np.array([16.0, 32, 64, 128, 256])
    hit_fixed, hit_prop = [], []
    for _ in range(400):
        v = 6.83 + 3.0 * N**-0.7 + 1e-3 * rng.standard_normal(N.size)
        om = 0.7 + 0.1 * rng.standard_normal()
        f = extrapolate(N, v, np.full(N.size, 1e-3), omega=float(max(om, 0.05)))
        p = extrapolate(N, v, np.full(N.size, 1e-3), omega=(float(max(om, 0.05)), 0.1))
        hit_fixed.append(abs(f.a - 6.83) <= f.a_se)
        hit_prop.append(abs(p.a - 6.83) <= p.a_se)
    print(f"coverage: omega as exact {np.mean(hit_fixed):.3f}, propagated "
          f"{np.mean(hit_prop):.3f}")
    assert np.mean(hit_fixed) < 0.3
    assert 0.6 <= np.mean(hit_prop) <= 0.8


def test_robust_width_ignores_far_samples():
    rng = np.random.default_rng(8)
    x = rng.normal(3.4, 0.2, 400)
    far = x.copy()
    far[:20] = 7.0  # 5% far out, as local locks are
    N = np.full(x.size, 64.0)
    sd = threshold_widths(N, far, seed=1).width.iloc[0]
    rob = threshold_widths(N, far, seed=1, robust=True)
    assert rob.width.iloc[0] == pytest.approx(0.2, rel=0.15)
    assert sd > 3 * rob.width.iloc[0]
    assert 0 < rob.se.iloc[0] < 0.05
    clean = threshold_widths(N, x, seed=1, robust=True).width.iloc[0]
    assert clean == pytest.approx(np.std(x, ddof=1), rel=0.15)


def test_fss_extrapolation_reports_the_omega_part(capsys):
    from polycone import theory
    from studies.fss import _fit_extrapolation

    Ns = np.array([16, 32, 64, 128, 256])
    per_n = pd.DataFrame({"N": Ns, "median": 6.83 + 3.0 * Ns**-0.7,
                          "median_se": np.full(Ns.size, 1e-3)})
    out = _fit_extrapolation(per_n, "median", theory.N_lambda_c(), (0.7, 0.1))
    assert out["limit_se_omega"] > 5 * out["limit_se_stat"]
    assert out["limit_se"] == pytest.approx(np.hypot(out["limit_se_stat"],
                                                     out["limit_se_omega"]))
    assert out["omega_se"] == 0.1 and out["dropped"] == []
