"""Thresholds by LP: closed forms, an independent baseline, exactness traps, errors."""

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from polycone import (
    ContactNetwork,
    LPError,
    naive_threshold,
    self_coupled_fiber,
    splice,
    tension_cone,
    threshold,
    yarn,
)
from polycone.naive import _OPTIONS, _constraints


def splice_root(xi1: float, xi2: float) -> float:
    """Positive root t of t (xi1 + xi2) + 1.5 t^2 xi1 xi2 = 2 (paper eq. 1), stably."""
    a, b = 1.5 * xi1 * xi2, xi1 + xi2
    return 4.0 / (b + math.sqrt(b * b + 8 * a))


@pytest.mark.parametrize("ratio", [1e-3, 1e-2, 0.1, 0.5, 1.0, 2.0, 10.0, 1e2, 1e3])
def test_splice_locking_curve(ratio):
    for xi1, xi2 in ((1.0, ratio), (ratio, 1.0)):
        r = threshold(splice(xi1, xi2))
        exact = splice_root(xi1, xi2)
        assert r.status == "locked"
        assert abs(r.lam - exact) <= 1e-9 * exact
        assert r.check.ok and r.check.max_residual <= 1e-9
        assert r.lower <= exact * (1 + 1e-12)


def test_certificate_is_checked_independently():
    """The returned T satisfies every constraint at the returned lam (relative 1e-9),
    checked here with constraints written out by the naive module, not the cone."""
    for net in (yarn(16, 6, 2, sigma=0.3, seed=1), self_coupled_fiber(40, seed=2)):
        r = threshold(net)
        n, E, Dm, Mm, bounds = _constraints(net)
        T = r.T
        scale = T.max()
        assert np.all(T >= 0)
        assert np.max(np.abs(E @ T)) <= 1e-9 * scale
        assert np.max(np.abs(Dm @ T) - r.lam * (Mm @ T)) <= 1e-9 * scale
        fixed = np.array([b == (0.0, 0.0) for b in bounds])
        assert np.all(T[fixed] == 0)
        assert abs(T.mean() - 1) < 1e-6
        assert r.lower <= r.lam and r.resolved
        assert r.proof == "pencil" or (r.lam - r.lower) <= 1e-9 * r.lam


def _agree(nets):
    worst = 0.0
    for net in nets:
        ours, ref = threshold(net).lam, naive_threshold(net).lam
        assert np.isfinite(ours) and np.isfinite(ref), net.identity()
        worst = max(worst, abs(ours - ref) / ref)
    return worst


def test_agrees_with_cold_linprog_bisection():
    """Sample by sample against cold bisection with linprog, on 60 samples of two
    network types. Samples are drawn where thresholds sit well below lam xi = 2:
    next to a local lock a floating-point LP cannot decide feasibility (see
    test_local_lock_trap), which the naive method does not handle."""
    yarns = [yarn(32, 6, 2, sigma=0.0, seed=s) for s in range(40)]
    fibers = [self_coupled_fiber(32, sigma=0.0, seed=s) for s in range(40)]
    pick = [n for n in yarns if threshold(n).lam < 1.0][:30]
    pick += [n for n in fibers if threshold(n).lam < 1.0][:30]
    assert len(pick) == 60
    assert _agree(pick) <= 1e-7


def test_local_lock_trap():
    """A sample pinned at a local lock: the cone is exactly {0} below lam = 2 (xi = 1),
    yet a tolerance-based LP finds 'tensions' there, seeded at 1e-13 and amplified by
    (1 + lam/2)/(1 - lam/2) per contact. The toolkit returns exactly 2; the naive
    bisection is fooled, and its certificate fails the toolkit's check."""
    net = yarn(16, 4, 2, seed=113)
    r = threshold(net)
    assert r.lam == pytest.approx(2.0, rel=1e-9)
    assert naive_threshold(net).lam < 1.95  # fooled
    n, E, Dm, Mm, bounds = _constraints(net)
    lam = 1.99
    res = linprog(np.zeros(n), A_ub=np.vstack([Dm - lam * Mm, -Dm - lam * Mm]),
                  b_ub=np.zeros(2 * len(Dm)), A_eq=np.vstack([E, np.ones((1, n))]),
                  b_eq=np.r_[np.zeros(len(E)), n], bounds=bounds, method="highs",
                  options=_OPTIONS)
    assert res.status == 0  # the solver's word: feasible
    cone = tension_cone(net)
    assert not cone.check(np.maximum(res.x, 0), lam).ok


def test_never_locks():
    r = threshold(yarn(4, 6, 2, seed=3))
    assert r.status == "never_locks" and math.isinf(r.lam) and r.T is None


def test_self_coupled_long_fiber_near_mean_field():
    r = threshold(self_coupled_fiber(2000, seed=1))
    Lambda = 2000 * r.lam / 2
    assert r.status == "locked" and r.check.ok
    assert 3.0 < Lambda < 3.8  # mean field: Lambda_c = 3.416
    assert r.n_solves < 25


def test_monotone_in_lam_around_threshold():
    """Feasibility is monotone: the LP below lam_c(1 - 1e-6) has a dual proof of {0},
    and the certificate at lam_c also holds at 1.01 lam_c."""
    net = yarn(32, 6, 2, seed=5)
    r = threshold(net)
    cone = tension_cone(net)
    assert cone.check(r.T, 1.01 * r.lam).ok
    assert not cone.check(r.T, 0.99 * r.lam).ok


def test_symmetrized_and_uniform_variants():
    for kw in ({"symmetrized": True}, {"variant": "uniform"}):
        net = yarn(32, 6, 2, seed=7, **kw)
        r = threshold(net)
        assert r.status == "locked" and r.check.ok
        assert abs(r.lam - naive_threshold(net).lam) <= 1e-7 * r.lam


def test_bad_arguments():
    net = splice(1.0, 1.0)
    with pytest.raises(ValueError, match="rtol"):
        threshold(net, rtol=0)
    with pytest.raises(ValueError, match="cert_rtol"):
        threshold(net, cert_rtol=2)
    with pytest.raises(ValueError, match="max_solves"):
        threshold(net, max_solves=1)
    with pytest.raises(TypeError, match="ContactNetwork"):
        threshold("not a network")


def test_nonconvergence_names_the_sample():
    net = yarn(32, 6, 2, seed=3)
    with pytest.raises(LPError, match="seed=3"):
        threshold(net, max_solves=3, exact=False)


def test_loaded_ends_network_from_frames():
    """A user network read from tables: the splice written by hand."""
    import pandas as pd

    contacts = pd.DataFrame({"fiber_a": [0, 0], "k_a": [1, 2], "fiber_b": [1, 1],
                             "k_b": [1, 2], "over": ["a", "b"], "xi": [0.5, 2.0]})
    fibers = pd.DataFrame({"fiber": [0, 1], "N": [2, 2], "free_start": [False, True],
                           "free_end": [True, False]})
    net = ContactNetwork.from_frames(contacts, fibers)
    assert threshold(net).lam == pytest.approx(splice_root(0.5, 2.0), rel=1e-9)


def test_second_order_root_is_exact():
    """A sample whose violation s*(lam) vanishes to second order at the root: no
    floating-point dual proof exists just below it, and the LP bracket alone (exact=False)
    meets the exact value 2 (sqrt 5 - 2) only to O(sqrt(cert_rtol)). The pencil gives it
    to rounding, proven by the pencil's structure."""
    net = self_coupled_fiber(32, sigma=0.0, seed=25)
    exact = 2 * (math.sqrt(5) - 2)
    p = threshold(net)  # the Perron route, for this one-fibre network
    assert p.method == "perron" and abs(p.lam - exact) <= 1e-13 * exact
    r = threshold(net, method="lp")
    assert abs(r.lam - exact) <= 1e-13 * exact
    assert r.check.ok and r.check.max_residual <= 1e-12
    assert r.resolved and r.proof == "pencil" and r.exact and r.lower <= exact
    old = threshold(net, exact=False, method="lp")
    assert not old.resolved and old.n_unproven > 0
    assert abs(old.lam - exact) <= 1e-7 * exact and old.check.ok


def test_records_use_the_shared_vocabulary():
    net = yarn(16, 6, 2, seed=5)
    r = threshold(net)
    rec = r.record()
    assert rec["lam_c"] == r.lam and rec["n_solves"] == r.n_solves
    assert rec["seed"] == 5 and rec["seconds"] == r.seconds and rec["proof"] == r.proof
    assert {"lower", "status", "resolved", "exact", "network"} <= set(rec)
    nv = naive_threshold(net)
    assert set(nv.record()) >= {"lam_c", "n_solves", "seconds"}
    assert abs(nv.record()["lam_c"] - r.lam) <= 1e-8 * r.lam
