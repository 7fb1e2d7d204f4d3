"""Thresholds settled in rational arithmetic (python-flint), the local-lock bound, the
one meaning of "certified" (docs/model.md#10) and the pencil's eigenvalue count."""

import numpy as np
import pytest
import scipy.sparse as sp

from polycone import (
    ContactNetwork,
    naive_threshold,
    self_coupled_fiber,
    splice,
    tension_cone,
    threshold,
    yarn,
)
from polycone.lp import ViolationLP
from polycone.pencil import eigs_between, pencil_root
from polycone.transforms import disjoint_union


def symmetrized(net: ContactNetwork) -> ContactNetwork:
    base = {k: getattr(net, k) for k in ("N", "free_start", "free_end", "fiber_a", "k_a",
                                         "fiber_b", "k_b", "over_a", "xi")}
    return ContactNetwork(**base, symmetrized=True, meta={**net.meta, "symmetrized": True})


def local_lock_bound(net: ContactNetwork) -> float:
    """``min 2/xi_c`` over contacts between adjacent positions of one fibre: element
    ``k`` alone is a cone state there, so every threshold is at most this."""
    adj = (net.fiber_a == net.fiber_b) & (np.abs(net.k_a - net.k_b) == 1)
    return float(np.min(2.0 / net.xi[adj])) if adj.any() else np.inf


def exactly_feasible(net: ContactNetwork, lam: float, T: np.ndarray | None = None) -> bool:
    """A rational cone state at ``lam``: ``T`` (if given) or the violation LP's vertex
    there, made exact on its support and checked constraint by constraint in rational
    arithmetic (independent of how the state was found)."""
    cone = tension_cone(net)
    if T is not None and cone.exact_state(T, lam) is not None:
        return True
    zero = cone.forced_zeros(lam)
    sol = ViolationLP(cone).solve(lam, zero)
    if sol.status != "optimal" or sol.s > 0:
        return False
    T = sol.x[:-1].copy()
    T[zero | (T < 1e-12 * T.max())] = 0.0
    return cone.exact_state(T, lam) is not None


def exactly_zero(net: ContactNetwork, lam: float) -> bool:
    """A Farkas certificate that the cone at ``lam`` is {0}, verified exactly; bases
    tried from ``lam`` and from cold solves further below (see lp.exact_proof)."""
    lp = ViolationLP(tension_cone(net))
    return any(lp.exact_proof(lam, at) for at in
               (None, lam * (1 - 1e-6), lam * (1 - 1e-3), lam * (1 - 1e-2), lam * 0.9))


def exact_bracket(net: ContactNetwork, lam: float, T: np.ndarray | None = None,
                  rel: float = 1e-12) -> bool:
    """The exact threshold lies in ``[lam (1 - rel), lam (1 + rel)]``."""
    return exactly_zero(net, lam * (1 - rel)) and exactly_feasible(net, lam * (1 + rel), T)


# ------------------------------------------------------------------ exact regression values

CASES = {
    # (network, the exact threshold's float, what the naive bisection reported)
    "scf24-s20": (lambda: self_coupled_fiber(24, seed=20), 2.0, 1.9995),
    "yarn16-s5": (lambda: yarn(16, 4, 2, seed=5), 2.0, 1.974),
    "yarn16-s8": (lambda: yarn(16, 4, 2, seed=8), 2.0, 1.893),
    "yarn16-s24": (lambda: yarn(16, 4, 2, seed=24), 2.0, 1.946),
    "yarn16-sigma.5-s8": (lambda: yarn(16, 4, 2, sigma=0.5, seed=8), 1.1310575188235938,
                          1.131055165),
    # local locks of contact (5, 6) at 2/xi, which the search used to miss
    "scf8-sigma.3-s3": (lambda: self_coupled_fiber(8, sigma=0.3, seed=3), None, 1.9658),
    "scf8-sigma.5-s3": (lambda: self_coupled_fiber(8, sigma=0.5, seed=3), None, 1.9436),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_exact_threshold_and_toolkit_agree(name):
    make, value, _naive = CASES[name]
    net = make()
    if value is None:
        value = local_lock_bound(net)
    r = threshold(net)
    assert exact_bracket(net, value, r.T), name  # the exact threshold, to 1e-12
    assert r.status == "locked" and r.resolved and r.check.ok, (name, r.proof)
    assert abs(r.lam - value) <= 1e-12 * value, (name, r.lam, value)
    assert r.lower <= value * (1 + 1e-12)


def test_naive_is_fooled_where_the_cone_is_exactly_zero():
    """yarn(16, 4, 2, seed=8): the naive bisection's 1.893 is exactly {0}."""
    net = yarn(16, 4, 2, seed=8)
    nv = naive_threshold(net).lam
    assert nv < 1.9 and exactly_zero(net, nv)


# ------------------------------------------------------------------ the local-lock bound


def _bound_samples():
    for N in (8, 12, 16, 24, 32):
        for sigma in (0.0, 0.3, 0.5):
            for seed in range(8):
                net = self_coupled_fiber(N, sigma=sigma, seed=seed)
                yield net
                yield symmetrized(net)
    for seed in range(100):  # where about 3% used to miss a local lock
        yield self_coupled_fiber(8, sigma=0.3, seed=seed)


def test_every_threshold_obeys_the_local_lock_bound():
    n = 0
    for net in _bound_samples():
        r = threshold(net)
        assert r.resolved and r.check.ok, net.identity()
        assert r.lam <= local_lock_bound(net), (net.identity(), r.lam)
        n += 1
    assert n == 340


def test_agrees_with_naive_or_naive_is_exactly_wrong():
    """Against the naive bisection on a subset: equal to 1e-7, or the naive value lies
    where the cone is exactly {0} (its LP fooled by a cascade next to a local lock)."""
    fooled = 0
    for i, net in enumerate(_bound_samples()):
        if i % 4:
            continue
        ours, ref = threshold(net).lam, naive_threshold(net).lam
        if abs(ours - ref) > 1e-7 * ours:
            assert ref < ours and exactly_zero(net, ref), (net.identity(), ours, ref)
            fooled += 1
    assert fooled <= 5


# ------------------------------------------------------------------ "certified" is one thing


def test_cascade_state_is_not_certified_where_farkas_proves_zero():
    """yarn(16, 4, 2, seed=24) is {0} below 2 (exactly); an LP without the forced zeros
    finds at 1.987 a state whose tensions fall to 1e-10 of the largest. The old floor
    (contact residuals relative to 1e-6 max T) passed it; now it must not pass."""
    net = yarn(16, 4, 2, seed=24)
    cone = tension_cone(net)
    assert exactly_zero(net, 1.987)
    sol = ViolationLP(cone).solve(1.987, cone.fixed.copy())
    T = sol.x[:-1].copy()
    T[T < 1e-12 * T.max()] = 0.0
    assert T[T > 0].min() < 1e-9 * T.max()
    assert not cone.check(T, 1.987).ok
    r = threshold(net)
    assert r.lam == 2.0 and r.lower >= 1.987


def test_state_spanning_many_decades_is_certified_exactly():
    """Two splices side by side, one carrying 1e-8 of the other's tension: a genuine
    state spanning eight decades is verified exactly; where the small splice's caps
    fail (by an eighth of its own tension, 1e-9 of max T) floating point with the old
    floor passed it, the exact check does not."""
    net = disjoint_union(splice(2.0, 2.0), splice(1.0, 1.0))
    cone = tension_cone(net)
    one = np.array([1.0, 0.5, 0.0, 0.0, 0.5, 1.0])  # slack 1/4 at lam xi = 1
    T = np.concatenate([one, 1e-8 * one])
    chk = cone.check(T, 1.0)
    assert chk.ok and chk.exact is True
    chk = cone.check(T, 0.5)  # the big splice holds (lam xi = 1), the small one not
    assert not chk.ok and chk.exact is False
    assert cone.check(T, 0.5, local_floor=1e-6).max_residual <= 1e-9  # float alone passes


# ------------------------------------------------------------------ the pencil's count


def _hidden_eigenvalue_pencil(n: int = 80):
    """``P0 + mu P1`` with ``P1 = -I`` and eigenvalues 2, 3, ... and 1.9, whose left
    eigenvector is orthogonal to the power iteration's fixed start vector: from the
    shift 1 the iteration converges to 2 and never sees the nearer 1.9."""
    v0 = np.random.default_rng(0).standard_normal(n)  # pencil.py's start vector
    d = 2.0 + np.arange(n, dtype=float)
    d[1] = 1.9
    W = np.eye(n)
    W[1, 0] = -v0[1] / v0[0]  # row 1 of W, the left eigenvector of 1.9, is orthogonal to v0
    P0 = np.linalg.solve(W, np.diag(d) @ W)  # W^-1 D W
    return sp.csc_matrix(P0), -sp.identity(n, format="csc")


def test_nearest_eigenvalue_is_evidence_not_proof():
    P0, P1 = _hidden_eigenvalue_pencil()
    root = pencil_root(P0, P1, 1.0)
    assert root is not None and root.nearest
    assert root.mu == pytest.approx(2.0, rel=1e-9)  # the power iteration's answer ...
    assert eigs_between(P0, P1, 1.0, root.mu) == 1  # ... skips 1.9, which the count finds
    assert eigs_between(P0, P1, 1.0, 1.9) == 0
    assert eigs_between(P0, P1, 1.0, 3.5) == 2
    assert eigs_between(P0, P1, 1.0, 2.0, max_n=10) is None  # too large to count


def test_close_eigenvalues_are_counted():
    """Two eigenvalues 1e-6 apart: the count separates them."""
    d = np.array([0.5, 1.0, 1.0 + 1e-6, 3.0])
    P0, P1 = sp.csc_matrix(np.diag(d)), -sp.identity(4, format="csc")
    assert eigs_between(P0, P1, 0.6, 1.0 + 1e-6) == 1
    assert eigs_between(P0, P1, 0.6, 1.0) == 0
