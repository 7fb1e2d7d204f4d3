"""One residual rule: every check of a contact (the certificate check, the polishing of
max slack and of strength, the active caps) reads its residual relative to that
contact's own tension scale through :meth:`Cone.residuals`, so max slack and strength
agree on which contacts fail."""

import numpy as np
import pytest

from polycone import (
    SliceLP,
    StrengthLP,
    max_slack,
    self_coupled_fiber,
    tension_cone,
    threshold,
    yarn,
)
from polycone.cone import CERT_RTOL
from polycone.extremality import active_set


def by_definition(net, T, lam):
    """``(balance, cap)`` per contact from docs/model.md sec. 2, each over the largest of
    the contact's four tensions (0 where all four are 0)."""
    start = np.concatenate([[0], np.cumsum(np.asarray(net.N) + 1)])
    bal, cap = [], []
    for c in range(net.n_contacts):
        ea = start[net.fiber_a[c]] + net.k_a[c]
        eb = start[net.fiber_b[c]] + net.k_b[c]
        Da, Db = T[ea] - T[ea - 1], T[eb] - T[eb - 1]
        o = ea if net.over_a[c] else eb
        Tm = ((T[ea] + T[ea - 1] + T[eb] + T[eb - 1]) / 4 if net.symmetrized
              else (T[o] + T[o - 1]) / 2)
        local = max(T[ea], T[ea - 1], T[eb], T[eb - 1])
        d = local if local > 0 else 1.0
        bal.append(abs(Da + Db) / d)
        cap.append((abs(Da) - lam * net.xi[c] * Tm) / d)
    return np.array(bal), np.array(cap)


def ragged(net, lam, seed):
    """A max-slack state with some elements scaled down by up to 20 decades and all
    slightly perturbed: contacts above and below the floor, passing and failing."""
    rng = np.random.default_rng(seed)
    T = max_slack(net, lam).T.copy()
    tiny = rng.random(T.size) < 0.3
    T[tiny] *= 10.0 ** rng.uniform(-20, -3, tiny.sum())
    T *= 1 + 1e-10 * rng.standard_normal(T.size) * (rng.random(T.size) < 0.2)
    return T


NETS = {"yarn": lambda: yarn(12, 6, 2, sigma=0.3, seed=1),
        "symmetrized": lambda: yarn(10, 6, 2, sigma=0.3, symmetrized=True, seed=2),
        "self-coupled": lambda: self_coupled_fiber(30, sigma=0.3, seed=3)}


@pytest.mark.parametrize("name", list(NETS))
def test_residuals_follow_the_definitions(name):
    net = NETS[name]()
    cone, lam = tension_cone(net), 1.5 * threshold(net).lam
    for seed in range(5):
        T = ragged(net, lam, seed)
        r = cone.residuals(T, lam)
        bal, cap = by_definition(net, T, lam)
        np.testing.assert_allclose(r.balance, bal, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(r.cap, cap, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("name", list(NETS))
def test_max_slack_and_strength_agree_on_which_contacts_fail(name):
    net = NETS[name]()
    cone = tension_cone(net)
    lam = 1.5 * threshold(net).lam
    slp = SliceLP(cone, with_slack=True)
    slp.set_lam(lam, cost=np.zeros(slp.n_col))
    stl = StrengthLP(cone, lam)
    n_fail = n_below = 0
    for seed in range(10):
        T = ragged(net, lam, seed)
        want = cone.failing_contacts(T, lam, CERT_RTOL)
        assert np.array_equal(slp._failing_contacts(T, CERT_RTOL), want)
        assert np.array_equal(stl._at_failing(T, CERT_RTOL), cone.elements_at(want))
        r = cone.residuals(T, lam)
        n_fail += want.sum()
        n_below += (want & ~r.decidable).sum()
        # the check fails by floating point exactly where a decidable contact fails
        chk = cone.check(T, lam, CERT_RTOL)
        assert (max(chk.balance, chk.cap) > CERT_RTOL) == bool(np.any(want & r.decidable))
        # and a cap that fails is active by the extremality test's rule
        _, act_p, act_m, _ = active_set(cone, T, lam, 1e-9, 1e-9)
        assert np.all((act_p | act_m)[r.cap > 0])
    assert n_fail > 0 and n_below > 0  # both kinds were there to disagree on


def own_lam_by_definition(net, T, atol):
    """``max_c (|D_c| - atol) / (xi_c T_m,c)`` contact by contact (inf where ``T_m = 0``
    and ``|D| > atol``)."""
    start = np.concatenate([[0], np.cumsum(np.asarray(net.N) + 1)])
    out = 0.0
    for c in range(net.n_contacts):
        ea = start[net.fiber_a[c]] + net.k_a[c]
        eb = start[net.fiber_b[c]] + net.k_b[c]
        D = abs(T[ea] - T[ea - 1]) - atol
        o = ea if net.over_a[c] else eb
        Tm = ((T[ea] + T[ea - 1] + T[eb] + T[eb - 1]) / 4 if net.symmetrized
              else (T[o] + T[o - 1]) / 2)
        if Tm > 0:
            out = max(out, D / (net.xi[c] * Tm))
        elif D > 0:
            return np.inf
    return out


@pytest.mark.parametrize("name", list(NETS))
def test_own_lam_is_the_least_lam_that_holds_the_state(name):
    net = NETS[name]()
    cone = tension_cone(net)
    lam = 1.5 * threshold(net).lam
    T = max_slack(net, lam).T
    atol = 1e-12 * T.max()  # round-off transfers where T_m is exactly 0
    own = cone.own_lam(T, atol=atol)
    assert own == pytest.approx(own_lam_by_definition(net, T, atol), rel=1e-12)
    assert 0 < own <= lam * (1 + 1e-9)
    assert cone.check(T, own * (1 + 1e-9)).ok and not cone.check(T, own * (1 - 1e-6)).ok
    # a tolerance on the excess lowers it, by atol / (xi T_m) at the binding contact
    assert cone.own_lam(T, atol=1e-3 * T.max()) < own
    assert cone.own_lam(T, atol=1e-3 * T.max()) == pytest.approx(
        own_lam_by_definition(net, T, 1e-3 * T.max()), rel=1e-12)
    # a transfer with no over-wrap tension to hold it: infinite; no tension: 0
    if not net.symmetrized:  # tension on fiber a after a contact it does not over-wrap
        c = int(np.flatnonzero(~net.over_a)[0])
        T2 = np.zeros_like(T)
        T2[cone.p1[c]] = 1.0
        assert (cone.M @ T2)[c] == 0 and cone.own_lam(T2) == np.inf
    assert cone.own_lam(np.zeros_like(T)) == 0.0


def test_check_residuals_do_not_depend_on_the_scale_of_T():
    net = NETS["yarn"]()
    cone = tension_cone(net)
    lam = 1.5 * threshold(net).lam
    T = max_slack(net, lam).T.copy()
    i = int(np.flatnonzero((T > 0) & (T < T.max()))[0])
    T[i] = -1e-6 * T.max()  # one negative element, 1e-6 of max(T)
    T[np.flatnonzero(cone.fixed)[0]] = 2e-6 * T.max()  # and tension on a free end
    for k in (1.0, 1e-6, 1e6):
        chk = cone.check(k * T, lam)
        assert chk.negative == pytest.approx(1e-6, rel=1e-9)
        assert chk.ends == pytest.approx(2e-6, rel=1e-9)
        assert chk.cap == pytest.approx(cone.check(T, lam).cap, rel=1e-6, abs=1e-15)


def seeded():
    """test_cone's splice locked at lam = 1 plus a pair of fibers carrying a seed of
    1e-12 (below the floor 1e-6 max(T)): in the cone at lam = 2, decided exactly."""
    from test_cone import net_of, splice_T

    base = [(0, 1, 1, 1, True, 1.0), (0, 2, 1, 2, False, 1.0)]
    net = net_of([2, 2, 1, 1], [False, True, True, False], [True, False, False, False],
                 base + [(2, 1, 3, 1, True, 1.0)])
    T = np.zeros(net.n_elements)
    T[:6] = splice_T(1.0, 0.5, 0.5, 1.0)
    T[7], T[8], T[9] = 1e-12, 2e-12, 1e-12
    return tension_cone(net), T


def test_exact_check_at_any_scale_and_only_when_floating_point_passes():
    cone, T = seeded()
    for k in (1.0, 1e-6, 1e6):  # the exact state agrees with T to rtol of max(T)
        chk = cone.check(k * T, 2.0)
        assert chk.ok and chk.exact is True, k
    # a floating-point failure elsewhere (balance at the splice) is reported as such,
    # without the rational arithmetic
    T[1] += 1e-3
    chk = cone.check(T, 2.0)
    assert not chk.ok and chk.exact is None and "balance" in chk.worst


def test_own_lam_forgives_round_off_transfers_only():
    """The threshold state of yarn(16, 6, 2, seed=1) passes three contacts whose
    over-wrapped fibre carries no tension with an ulp between the other fibre's two
    elements: literally (``rtol=0``) no lam holds it, with the default round-off
    tolerance its own lam is the threshold; a real transfer there stays infinite."""
    net = yarn(16, 6, 2, seed=1)
    cone, r = tension_cone(net), threshold(net)
    m, d = cone.M @ r.T, np.abs(cone.D @ r.T)
    ulp = (m == 0) & (d > 0)
    assert ulp.sum() == 3 and np.all(d[ulp] <= 4 * np.spacing(r.T.max()))
    assert cone.own_lam(r.T, rtol=0.0) == np.inf
    assert cone.own_lam(r.T) == pytest.approx(r.lam, rel=1e-9)
    T = r.T.copy()
    c = int(np.flatnonzero(ulp)[0])
    T[cone.p1[c]] *= 1 + 1e-12  # a transfer of 1e-12 of the tension, not round-off
    assert cone.own_lam(T) == np.inf
