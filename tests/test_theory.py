"""Tests of the mean-field theory (paper eq. 2): closed forms, general solver, exact curves."""

import numpy as np
import pytest
from scipy import integrate, special

from polycone import theory as th


def observed_orders(errors: list[float]) -> np.ndarray:
    """log2 of successive error ratios (grid halved each step)."""
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


# ------------------------------------------------------------------ closed forms


def test_x0_and_critical_constants():
    a = th.x0()
    assert abs(2 * a * special.dawsn(a) - 1) < 1e-15
    assert abs(a - 0.924138873) < 1e-9
    assert th.Lambda_c() == pytest.approx(4 * a**2, rel=1e-15)
    assert th.Lambda_c() == pytest.approx(3.416130626, abs=1e-9)
    assert th.N_lambda_c() == pytest.approx(6.832261253, abs=1e-9)


def _critical_residual(s: float, Lam: float) -> float:
    """T'(s) - Lam * int sgn(s' - s) [T(s) + T(s')] ds' for the closed-form profile."""
    a = th.x0()
    x = a * (2 * s - 1)
    dT = -8 * a**3 * (special.dawsn(x) + x * (1 - 2 * x * special.dawsn(x)))
    T = float(th.critical_profile(s))
    left = integrate.quad(th.critical_profile, 0, s, epsabs=1e-13)[0]
    right = integrate.quad(th.critical_profile, s, 1, epsabs=1e-13)[0]
    return dT - Lam * (right - left + (1 - 2 * s) * T)


def test_critical_profile_solves_eq2():
    assert abs(th.critical_profile(0.0)) < 1e-14
    assert abs(th.critical_profile(1.0)) < 1e-14
    total = integrate.quad(th.critical_profile, 0, 1, epsabs=1e-14)[0]
    assert abs(total - 1) < 1e-13
    s = np.linspace(0.01, 0.99, 15)
    res = [abs(_critical_residual(float(v), th.Lambda_c())) for v in s]
    assert max(res) < 1e-10
    # The residual test discriminates: a 1% wrong Lambda fails it by far.
    assert max(abs(_critical_residual(float(v), 1.01 * th.Lambda_c())) for v in s) > 1e-2


# ------------------------------------------------------------------ general solver


def test_solver_reproduces_critical_point():
    sol = th.solve_mean_field(th.critical_kernel(), p=20, panels=1)
    assert abs(sol.Lambda / th.Lambda_c() - 1) < 1e-8, (sol.n, sol.seconds)
    assert np.max(np.abs(sol.T - th.critical_profile(sol.s))) < 1e-6
    # The interpolated profile too, and off the nodes.
    s = np.linspace(0, 1, 101)
    assert np.max(np.abs(sol.T_at(s) - th.critical_profile(s))) < 1e-6
    assert sol.slack == 0.0 and sol.epsilon == 0.0
    # Error estimate honest and small; record grid size and wall time.
    assert abs(sol.Lambda - th.Lambda_c()) <= sol.Lambda_err + 1e-13
    assert sol.Lambda_err < 1e-8
    assert sol.n == 20 and 0 < sol.seconds < 5
    print(f"critical: n={sol.n} seconds={sol.seconds:.4f} Lambda_err={sol.Lambda_err:.1e}")


@pytest.mark.parametrize("p", [2, 3])
def test_h_convergence_order_critical(p):
    """Eigenvalue O(h^(2p)), nodal tension O(h^(p+1)) under panel doubling."""
    eL, eT = [], []
    for m in (4, 8, 16, 32):
        sol = th.solve_mean_field(th.critical_kernel(), p=p, panels=m, estimate_error=False)
        eL.append(abs(sol.Lambda / th.Lambda_c() - 1))
        eT.append(np.max(np.abs(sol.T - th.critical_profile(sol.s))))
    assert np.all(np.abs(observed_orders(eL)[-2:] - 2 * p) < 0.15)
    assert np.all(np.abs(observed_orders(eT)[-2:] - (p + 1)) < 0.3)


def test_h_convergence_order_band_kernel():
    """Max-slack band (discontinuous on s' = s +- w): order 2p on a shift-invariant mesh."""
    w, p = 0.25, 2
    ref = th.max_slack_point(w, p=24, estimate_error=False).Lambda
    err = [abs(th.solve_mean_field(th.max_slack_kernel(w), p=p, panels=m,
                                   estimate_error=False).Lambda / ref - 1)
           for m in (4, 8, 16, 32)]
    assert np.all(np.abs(observed_orders(err) - 2 * p) < 0.1)


def test_p_convergence_geometric():
    """Fixed mesh aligned with the kinks, p raised: geometric decay (spectral)."""
    ref = th.max_slack_point(0.3, p=28, estimate_error=False).Lambda
    err = [abs(th.solve_mean_field(th.max_slack_kernel(0.3), p=p, estimate_error=False)
               .Lambda / ref - 1) for p in (4, 6, 8)]
    assert err[0] < 1e-7 and err[1] < 1e-2 * err[0] and err[2] < 1e-13


@pytest.mark.parametrize("w", [0.05, 0.2, 0.4])
def test_solver_matches_stretch_slip_closed_form(w):
    sol = th.solve_mean_field(th.stretch_slip_kernel(w))
    Lam = float(th.stretch_slip_Lambda(w))
    assert abs(sol.Lambda / Lam - 1) < 1e-8
    assert np.max(np.abs(sol.T - th.stretch_slip_profile(sol.s, w))) < 1e-8
    eps = (Lam - th.Lambda_c()) / th.Lambda_c()
    row = th.scenario_table("stretch_slip", eps)
    assert abs(row["w"] - w) < 1e-10
    assert abs(sol.slack / row["order_parameter"] - 1) < 1e-8
    assert abs(sol.epsilon / eps - 1) < 1e-8


def test_stretch_slip_closed_form_structure():
    w = 0.2
    s = np.linspace(0, 1, 2001)
    T = th.stretch_slip_profile(s, w)
    assert abs(T[0]) < 1e-13 and abs(T[-1]) < 1e-13
    assert np.max(np.abs(T - T[::-1])) < 1e-12  # symmetric
    core = np.abs(s - 0.5) < w
    assert np.ptp(T[core]) < 1e-13  # uniform in the core (affine stretch)
    total = integrate.quad(lambda v: th.stretch_slip_profile(v, w), 0, 1,
                           points=[0.5 - w, 0.5 + w], epsabs=1e-14)[0]
    assert abs(total - 1) < 1e-12
    # w = 0 is the critical point.
    assert np.max(np.abs(th.stretch_slip_profile(s, 0.0) - th.critical_profile(s))) < 1e-13
    assert float(th.stretch_slip_Lambda(0.0)) == th.Lambda_c()


def test_stretch_slip_near_critical_asymptotics():
    """No digits lost as epsilon -> 0: the leading-order law S = 8 x0^2 xi^2,
    xi^3 = 3 e^{x0^2} epsilon / (16 x0), is off by a relative O(xi^2) ~ epsilon^(2/3),
    and that tiny deviation is itself resolved cleanly down to epsilon = 1e-12."""
    a = th.x0()
    eps = np.array([1e-12, 1e-10])
    lead = 8 * a**2 * (3 * np.exp(a**2) * eps / (16 * a)) ** (2 / 3)
    dev = np.abs(th.stretch_slip_curve(eps) / lead - 1)
    assert np.all(dev < 1e-6)
    assert dev[1] / dev[0] == pytest.approx(100 ** (2 / 3), rel=1e-2)


# ------------------------------------------------------------------ exact curves


def test_max_slack_exact_vs_eq3():
    eps = 1e-4
    exact = th.max_slack_curve(eps)
    assert abs(exact / th.eq3_max_slack(eps) - 1) < 1e-4
    # ...and the comparison discriminates: at epsilon = 1 they differ by more than 1%.
    assert th.eq3_max_slack(1.0) / th.max_slack_curve(1.0) - 1 > 0.01


def test_max_slack_epsilon_identity_near_critical():
    """epsilon from the adjoint identity: consistent with Lambda and with 1/L + w^2 = 1/Lc."""
    sol = th.max_slack_point(0.2)
    assert abs(sol.epsilon - (sol.Lambda / th.Lambda_c() - 1)) < 1e-12
    w = 1e-3
    sol = th.max_slack_point(w)
    assert abs(sol.epsilon / (th.Lambda_c() * w**2) - 1) < 10 * w
    assert sol.epsilon_err < 1e-12 * sol.epsilon
    # Band measure 2w, less within w of the ends: a relative deficit O(w^2).
    assert 0 < 1 - sol.slack / (2 * w * sol.Lambda) < w**2


def test_local_exponents_at_criticality():
    beta = th.local_exponent("stretch_slip", np.array([1e-4, 1e-6, 1e-8]))
    assert np.all(np.abs(beta - 2 / 3) < 1e-3)
    assert np.all(np.diff(np.abs(beta - 2 / 3)) < 0)  # tends to 2/3
    assert abs(th.local_exponent("max_slack", 1e-6) - 0.5) < 1e-3
    # Analytic stretch-and-slip exponent equals a finite difference of the curve.
    e, h = np.array([1e-3, 1.0, 1e3]), 1e-5
    fd = np.log(th.stretch_slip_curve(e * np.exp(h)) / th.stretch_slip_curve(e * np.exp(-h)))
    assert np.allclose(fd / (2 * h), th.local_exponent("stretch_slip", e), atol=1e-8)


@pytest.mark.parametrize("scenario", th.SCENARIOS)
def test_curves_finite_monotone_and_asymptote(scenario):
    eps = np.logspace(-6, 6, 9)
    tab = th.scenario_table(scenario, eps)
    S, Lam = tab["order_parameter"], tab["Lambda"]
    assert np.all(np.isfinite(S)) and np.all(np.diff(S) > 0) and np.all(np.diff(tab["w"]) > 0)
    assert np.allclose(Lam, th.Lambda_c() * (1 + eps), rtol=1e-12)
    assert np.all(S < Lam)  # 1 - |psi| <= 1
    assert 1 - S[-1] / Lam[-1] < 1e-5  # N<S> -> Lambda <T>
    assert abs(tab["local_exponent"][-1] - 1) < 1e-5
    assert np.all(np.isfinite(tab["local_exponent"]))


# ------------------------------------------------------------------ input checks


def test_bad_input_raises():
    with pytest.raises(ValueError, match="epsilon"):
        th.stretch_slip_curve(0.0)
    with pytest.raises(ValueError, match="epsilon"):
        th.eq3_max_slack(-1.0)
    with pytest.raises(ValueError, match="w must lie in"):
        th.stretch_slip_kernel(0.5)
    with pytest.raises(ValueError, match="w must lie in"):
        th.max_slack_kernel(1.0)
    with pytest.raises(ValueError, match="w must lie in"):
        th.stretch_slip_Lambda(-0.1)
    with pytest.raises(ValueError, match="scenario"):
        th.local_exponent("max_entropy", 1.0)
    with pytest.raises(ValueError, match="p must be"):
        th.solve_mean_field(th.critical_kernel(), p=4)
    with pytest.raises(ValueError, match="s must lie"):
        th.critical_profile(1.5)
