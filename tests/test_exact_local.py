"""The local exact check of :meth:`Cone.check` (contacts below the floating-point floor
decided in rational arithmetic, on those contacts only), against the global one (the
state made exact on its whole support) and on a planted case that floating point
cannot decide."""

import numpy as np
import pytest

from polycone import ContactNetwork, max_slack, self_coupled_fiber, tension_cone, threshold, yarn
from polycone.transforms import disjoint_union


def gadget(lam: float, lam_xi: float) -> ContactNetwork:
    """Fiber 0 (free start, one contact, loaded end) over-wraps fiber 1 (both ends
    loaded) at ``lam xi = lam_xi``. With ``T = (0, t | u + t, u)`` balance holds and the
    cap reads ``t <= lam xi t / 2``: exactly feasible iff ``lam xi >= 2``."""
    return ContactNetwork(N=[1, 1], free_start=[True, False], free_end=[False, False],
                          fiber_a=[0], k_a=[1], fiber_b=[1], k_b=[1], over_a=[True],
                          xi=[lam_xi / lam])


def planted(lam_xi: float, seed_scale: float = 1e-8):
    """A yarn's max-slack state at twice its threshold beside the gadget carrying
    ``seed_scale`` of its largest tension."""
    net = yarn(16, 6, 2, seed=1)
    lam = 2 * threshold(net).lam
    T = max_slack(net, lam).T
    both = disjoint_union(net, gadget(lam, lam_xi))
    T = np.concatenate([T / T.max(), seed_scale * np.array([0.0, 1.0, 2.0, 1.0])])
    return tension_cone(both), T, lam


@pytest.mark.parametrize("margin", [1e-10, 1e-12])
def test_planted_near_lock_floating_point_cannot_decide(margin):
    """Just below the lock the gadget's cone is exactly {0}, just above it is not; the
    cap residual (``margin`` of the contact's tension) is below any float tolerance, so
    floating point passes both, and only the exact check tells them apart. (The global
    scope agrees on the infeasible one; on the feasible one its single common cap margin
    cannot fit the yarn's tight caps and the gadget's margin of ``margin`` at once.)"""
    for lam_xi, genuine in ((2.0 * (1 - margin), False), (2.0 * (1 + margin), True)):
        cone, T, lam = planted(lam_xi)
        assert cone.check(T, lam, local_floor=0.0).ok  # floats see no violation
        chk = cone.check(T, lam, exact_scope="local")
        assert chk.exact is genuine and chk.ok is genuine, lam_xi
        if not genuine:
            assert "exact check of the 1 contacts below" in chk.worst
            assert cone.check(T, lam, exact_scope="global").exact is False
    # above the floor floats decide, and the tolerance accepts the near-lock
    cone, T, lam = planted(2.0 * (1 - 1e-12), seed_scale=1e-3)
    chk = cone.check(T, lam)
    assert chk.ok and chk.exact is None


def test_local_exact_state_verifies_only_the_given_contacts():
    cone, T, lam = planted(2.0 * (1 + 1e-10))
    gad = np.zeros(cone.n_contacts, dtype=bool)
    gad[-1] = True
    Tq = cone.exact_state(T, lam, contacts=gad)
    n = cone.n_elements
    assert sorted(Tq) == [n - 3, n - 2, n - 1]  # the gadget's loaded elements only
    t, g0, g1 = (Tq[n - 3], Tq[n - 2], Tq[n - 1])
    assert g0 == t + g1 and t > 0  # balance holds exactly
    np.testing.assert_allclose([float(t), float(g0), float(g1)], T[-3:], rtol=1e-12)
    cone_lo, T_lo, lam_lo = planted(2.0 * (1 - 1e-10))
    assert cone_lo.exact_state(T_lo, lam_lo, contacts=gad) is None


def _solver_state(which: str):
    net = yarn(16, 6, 2, seed=1)
    r = threshold(net)
    if which == "threshold":  # just above the float threshold: exactly feasible
        return tension_cone(net), r.T, r.lam * (1 + 1e-9)
    lam = {"max_slack_2": 2.0, "max_slack_1.2": 1.2}[which] * r.lam
    return tension_cone(net), max_slack(net, lam).T, lam


@pytest.mark.parametrize("floor", [0.2, 0.5])
@pytest.mark.parametrize("which", ["threshold", "max_slack_2", "max_slack_1.2"])
def test_local_and_global_verdicts_agree_on_solver_states(floor, which):
    """Solver states with the floor raised so that many contacts (6 to 53) go to the
    exact check: local and global scope give the same verdict, on the state and on it
    with one element at undecided contacts only pushed off (balance fails exactly there)."""
    cone, T, lam = _solver_state(which)
    res = cone.residuals(T, lam, local_floor=floor)
    below = (res.local > 0) & ~res.decidable
    assert below.sum() >= 6
    for s in ("local", "global"):
        chk = cone.check(T, lam, local_floor=floor, exact_scope=s)
        assert chk.ok and chk.exact is True, s
    inner = cone.elements_at(below) & ~cone.elements_at(res.decidable & (res.local > 0))
    j = int(np.flatnonzero(inner & (T > 0))[0])  # at undecided contacts only
    bad = T.copy()
    bad[j] *= 1 + 1e-4  # stays below the floor; 1e-4 T[j] is far above rtol max(T)
    for s in ("local", "global"):
        chk = cone.check(bad, lam, local_floor=floor, exact_scope=s)
        assert chk.exact is False and not chk.ok, s


def test_local_scope_judges_decidable_contacts_as_floats_do():
    """The threshold state at the float threshold: the global scope finds no exact state
    (the float ``lam_c`` may sit below the exact threshold by a rounding), the local one
    accepts it, as :meth:`Cone.check` does the same state when no contact is below the
    floor (floating point judges the decidable contacts, to ``rtol``)."""
    net = yarn(16, 6, 2, seed=1)
    r = threshold(net)
    cone = tension_cone(net)
    assert cone.check(r.T, r.lam).ok and cone.check(r.T, r.lam).exact is None
    assert cone.check(r.T, r.lam, local_floor=0.2, exact_scope="local").exact is True
    assert cone.check(r.T, r.lam, local_floor=0.2, exact_scope="global").exact is False


def test_local_scope_is_weaker_than_the_global_one(monkeypatch):
    """Why thresholds keep the global check: at a second-order root, with the local check
    in the LP search, the bracket's state lies about 3.5e-6 (relative) below the exact
    threshold 2 (sqrt 5 - 2), its cap residuals (1e-11) under every float tolerance; the
    local check accepts it, the global one finds no exact state there."""
    import functools
    import math

    from polycone import Cone

    net = self_coupled_fiber(32, sigma=0.0, seed=25)
    with monkeypatch.context() as m:
        m.setattr(Cone, "check", functools.partialmethod(Cone.check, exact_scope="local"))
        old = threshold(net, exact=False, method="lp")
    assert old.lam < 2 * (math.sqrt(5) - 2) * (1 - 1e-6)
    cone = tension_cone(net)
    assert cone.check(old.T, old.lam, exact_scope="local").ok
    assert not cone.check(old.T, old.lam).ok  # the default, global


def test_exact_scope_is_checked():
    cone, T, lam = planted(2.0)
    with pytest.raises(ValueError, match="exact_scope must be one of"):
        cone.check(T, lam, exact_scope="everywhere")
    from polycone import SliceLP

    with pytest.raises(ValueError, match="exact_scope must be one of"):
        SliceLP(cone, exact_scope="everywhere")


def test_slice_lp_checks_globally_and_random_edges_locally():
    """Max slack (the slice LP's default) keeps the sound whole-support check; only the
    random edges' slice LP takes the local one."""
    from polycone import SliceLP
    from polycone.edges import _edge_lp

    net = yarn(16, 6, 2, seed=1)
    cone, lam = tension_cone(net), 2 * threshold(net).lam
    assert SliceLP(cone).exact_scope == "global"
    assert _edge_lp(cone, lam, None, None).exact_scope == "local"


def tight_gadget(lam: float, lam_xi: float) -> ContactNetwork:
    """Fiber 0 (both ends loaded) over-wraps fiber 1 (loaded start, free end): with
    its cap tight, ``T = (t0, t1 | t1 - t0, 0)`` and ``t1 / t0 = (1 + lam xi / 2) /
    (1 - lam xi / 2)``, a one-dimensional face (as a random edge's tight caps)."""
    return ContactNetwork(N=[1, 1], free_start=[False, False], free_end=[False, True],
                          fiber_a=[0], k_a=[1], fiber_b=[1], k_b=[1], over_a=[True],
                          xi=[lam_xi / lam])


@pytest.mark.parametrize("lam_xi", np.linspace(0.02, 1.5, 12))
def test_tight_caps_below_the_floor_are_made_exact(lam_xi):
    """A tight cap among the contacts below the floor: the rows with one free common
    margin leave a two-dimensional null space, whose fitted margin is a rounding away
    from 0 (either sign); imposed tight, the face is a ray and the state is exact."""
    net = yarn(16, 6, 2, seed=1)
    lam = 2 * threshold(net).lam
    T = max_slack(net, lam).T
    both = disjoint_union(net, tight_gadget(lam, lam_xi))
    h = lam * (lam_xi / lam) / 2  # lam xi / 2 as the cone computes it
    t0 = 1e-8
    t1 = t0 * (1 + h) / (1 - h)
    T = np.concatenate([T / T.max(), [t0, t1, t1 - t0, 0.0]])
    cone = tension_cone(both)
    res = cone.residuals(T, lam, local_floor=0.0)
    assert res.plus[-1] > -1e-12 and res.balance[-1] < 1e-12  # tight, balanced
    chk = cone.check(T, lam)
    assert chk.exact is True and chk.ok
