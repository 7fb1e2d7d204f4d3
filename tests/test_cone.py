"""Tests of the tension cone (docs/model.md, polycone.cone): matrices, slack, check,
forced zeros."""

import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import linprog

import polycone
from polycone import ContactNetwork, self_coupled_fiber, splice, tension_cone, yarn

# splice element indices: fiber 0 = (T0, T1, free), fiber 1 = (free, T2, T3)
I0, I1, I2, I3 = 0, 1, 4, 5


def splice_T(T0, T1, T2, T3):
    return np.array([T0, T1, 0.0, 0.0, T2, T3])


def net_of(N, free_start, free_end, contacts, symmetrized=False):
    """A network from a list of contacts ``(fa, ka, fb, kb, over_a, xi)``."""
    fa, ka, fb, kb, ov, xi = zip(*contacts, strict=True)
    return ContactNetwork(N=N, free_start=free_start, free_end=free_end, fiber_a=fa, k_a=ka,
                          fiber_b=fb, k_b=kb, over_a=ov, xi=xi, symmetrized=symmetrized)


# ------------------------------------------------------------------ splice: eq. (1)


def test_splice_matrices_rows():
    xi1, xi2 = 0.7, 1.6
    cone = tension_cone(splice(xi1, xi2))
    assert cone.E.shape == cone.D.shape == cone.M.shape == (2, 6)
    np.testing.assert_array_equal(cone.fixed, [False, False, True, True, False, False])
    rng = np.random.default_rng(0)
    for _ in range(20):
        T = rng.random(6)
        T[cone.fixed] = 0
        T0, T1, T2, T3 = T[[I0, I1, I2, I3]]
        # balance: T0 = T1 + T2 and T1 + T2 = T3 (E @ T = D_a + D_b)
        np.testing.assert_allclose(cone.E @ T, [T1 + T2 - T0, T3 - T1 - T2], atol=1e-15)
        # D @ T = D_a on fiber 0: T1 - T0 at contact 1, 0 - T1 at contact 2
        np.testing.assert_allclose(cone.D @ T, [T1 - T0, -T1], atol=1e-15)
        # caps: over-wrapped fiber 0 at contact 1, fiber 1 at contact 2
        np.testing.assert_allclose(cone.M @ T, [xi1 * (T0 + T1) / 2, xi2 * (T2 + T3) / 2],
                                   atol=1e-15)
        # on the balance subspace the caps are exactly the paper's
        T1b, T2b = rng.random(2)
        Tb = splice_T(T1b + T2b, T1b, T2b, T1b + T2b)
        np.testing.assert_allclose(cone.E @ Tb, 0, atol=1e-15)
        np.testing.assert_allclose(np.abs(cone.D @ Tb),
                                   [abs(Tb[I1] - Tb[I0]), abs(Tb[I2] - Tb[I3])], atol=1e-15)
        lam = rng.uniform(0.1, 3)
        G = cone.caps(lam)
        assert G.shape == (4, 6)
        d, mm = cone.D @ T, cone.M @ T
        np.testing.assert_allclose(G @ T, np.concatenate([d - lam * mm, -d - lam * mm]),
                                   atol=1e-14)


def splice_lock(xi1, xi2):
    """Root of lam (xi1 + xi2) + 1.5 lam^2 xi1 xi2 = 2."""
    a, b = 1.5 * xi1 * xi2, xi1 + xi2
    return (-b + math.sqrt(b * b + 8 * a)) / (2 * a)


@pytest.mark.parametrize(("xi1", "xi2"), [(1.0, 1.0), (0.5, 1.7), (2.0, 0.3)])
def test_splice_cone_membership_follows_eq1(xi1, xi2):
    """Scan T1/T0 on the balance subspace: a ratio is feasible at lam iff the paper's caps
    hold, and feasibility first appears at the lock condition lam1 + lam2 + 1.5 lam1 lam2 = 2."""
    cone = tension_cone(splice(xi1, xi2))
    lam_c = splice_lock(xi1, xi2)
    x = np.linspace(0, 1, 20001)  # T0 = 1, T1 = x, T2 = 1 - x, T3 = 1

    def any_feasible(lam):
        ok = []
        for xv in x[::50]:
            ok.append(cone.check(splice_T(1, xv, 1 - xv, 1), lam).ok)
        caps = (np.abs(x - 1) <= lam * xi1 * (1 + x) / 2 + 1e-12) & (
            x <= lam * xi2 * (2 - x) / 2 + 1e-12)
        assert ok == caps[::50].tolist()
        return caps.any()

    assert any_feasible(lam_c * 1.001)
    assert not any_feasible(lam_c * 0.999)


def test_splice_threshold_matches_eq1():
    for xi1, xi2 in [(1.0, 1.0), (0.5, 1.7)]:
        res = polycone.threshold(splice(xi1, xi2))
        assert res.lam == pytest.approx(splice_lock(xi1, xi2), rel=1e-7)


# ------------------------------------------------------------------ random yarn matrices


def loop_rows(net, T):
    """E@T, D@T, M@T by a plain loop over contacts (docs/model.md definitions)."""
    off = net.offsets
    E, D, M = [], [], []
    for c in range(net.n_contacts):
        fa, ka, fb, kb = net.fiber_a[c], net.k_a[c], net.fiber_b[c], net.k_b[c]
        a0, a1 = T[off[fa] + ka - 1], T[off[fa] + ka]
        b0, b1 = T[off[fb] + kb - 1], T[off[fb] + kb]
        E.append((a1 - a0) + (b1 - b0))
        D.append(a1 - a0)
        if net.symmetrized:
            M.append(net.xi[c] * (a0 + a1 + b0 + b1) / 4)
        elif net.over_a[c]:
            M.append(net.xi[c] * (a0 + a1) / 2)
        else:
            M.append(net.xi[c] * (b0 + b1) / 2)
    return np.array(E), np.array(D), np.array(M)


@pytest.mark.parametrize("symmetrized", [False, True])
@pytest.mark.parametrize(
    "make",
    [lambda s: yarn(7, 6, 3, sigma=0.4, seed=s, symmetrized=False),
     lambda s: yarn(5, 4, 2, sigma=0.2, variant="uniform", seed=s),
     lambda s: self_coupled_fiber(16, sigma=0.3, seed=s)],
    ids=["yarn", "yarn-uniform", "self"],
)
def test_rows_match_loop(make, symmetrized):
    base = make(4)
    c, f = base.to_frames()
    net = ContactNetwork.from_frames(c, f, symmetrized=symmetrized)
    cone = tension_cone(net)
    assert cone.E.shape == (net.n_contacts, net.n_elements)
    rng = np.random.default_rng(1)
    for _ in range(5):
        T = rng.random(net.n_elements)
        E, D, M = loop_rows(net, T)
        np.testing.assert_allclose(cone.E @ T, E, atol=1e-13)
        np.testing.assert_allclose(cone.D @ T, D, atol=1e-13)
        np.testing.assert_allclose(cone.M @ T, M, atol=1e-13)
    np.testing.assert_array_equal(cone.fixed, net.fixed_zero())
    # each yarn fiber has its two end elements fixed
    assert cone.fixed.sum() == 2 * net.n_fibers
    # one balance row and two caps per contact: (3/2) N m r constraints
    assert cone.caps(0.5).shape == (2 * net.n_contacts, net.n_elements)


def test_adjacent_self_contact_shares_element():
    """Contact (2, 3) on one fiber shares element 2: E@T = T3 - T1, exactly."""
    for sym in (False, True):
        net = net_of([4], [True], [True], [(0, 2, 0, 3, True, 1.5), (0, 1, 0, 4, False, 0.5)],
                     symmetrized=sym)
        cone = tension_cone(net)
        T = np.array([0.0, 1.0, 10.0, 100.0, 0.0])
        np.testing.assert_allclose(cone.E @ T, [100 - 1, (1 - 0) + (0 - 100)])
        np.testing.assert_allclose(cone.D @ T, [10 - 1, 1 - 0])
        if sym:
            np.testing.assert_allclose(cone.M @ T, [1.5 * (1 + 2 * 10 + 100) / 4,
                                                    0.5 * (0 + 1 + 100 + 0) / 4])
        else:
            # contact 0 over a (k=2: elements 1, 2); contact 1 over b (k=4: elements 3, 4)
            np.testing.assert_allclose(cone.M @ T, [1.5 * (1 + 10) / 2, 0.5 * (100 + 0) / 2])


def test_symmetrized_M_averages_four_elements():
    xi1, xi2 = 0.8, 1.2
    c, f = splice(xi1, xi2).to_frames()
    cone = tension_cone(ContactNetwork.from_frames(c, f, symmetrized=True))
    T = np.array([3.0, 5.0, 7.0, 11.0, 13.0, 17.0])
    np.testing.assert_allclose(cone.M @ T, [xi1 * (3 + 5 + 11 + 13) / 4,
                                            xi2 * (5 + 7 + 13 + 17) / 4])
    # and the non-symmetrized one only the over-wrapped fiber's two
    plain = tension_cone(splice(xi1, xi2))
    np.testing.assert_allclose(plain.M @ T, [xi1 * (3 + 5) / 2, xi2 * (13 + 17) / 2])
    # symmetrized yarn from the builder
    net = yarn(4, 4, 2, sigma=0.3, symmetrized=True, seed=0)
    T = np.random.default_rng(0).random(net.n_elements)
    np.testing.assert_allclose(tension_cone(net).M @ T, loop_rows(net, T)[2], atol=1e-13)


def test_breakpoints_and_o_p_elements():
    net = yarn(6, 4, 2, sigma=0.3, seed=8)
    cone = tension_cone(net)
    np.testing.assert_allclose(cone.breakpoints, 2 / net.xi)
    off = net.offsets
    a0 = off[net.fiber_a] + net.k_a - 1
    b0 = off[net.fiber_b] + net.k_b - 1
    np.testing.assert_array_equal(cone.o0, np.where(net.over_a, a0, b0))
    np.testing.assert_array_equal(cone.o1, np.where(net.over_a, a0, b0) + 1)
    np.testing.assert_array_equal(cone.p0, np.where(net.over_a, b0, a0))
    np.testing.assert_array_equal(cone.p1, np.where(net.over_a, b0, a0) + 1)


# ------------------------------------------------------------------ slack, order parameter


def test_slack_values():
    xi1, xi2, lam = 1.0, 0.5, 1.2
    cone = tension_cone(splice(xi1, xi2))
    T = splice_T(1.0, 0.4, 0.6, 1.0)
    S = cone.slack(T, lam)
    np.testing.assert_allclose(S, [lam * xi1 * 1.4 / 2 - 0.6, lam * xi2 * 1.6 / 2 - 0.4])


def test_order_parameter_no_transfer_is_Lambda():
    """T = 1 on every element: D = 0 everywhere, and N<S>/<T> = lam sum(xi) (= Lambda at
    sigma = 0, docs/model.md)."""
    N, lam = 20, 0.37
    net = self_coupled_fiber(N, seed=1)
    cone = tension_cone(net)
    T = np.ones(net.n_elements)
    np.testing.assert_allclose(cone.D @ T, 0)
    assert cone.order_parameter(T, lam) == pytest.approx(N * lam / 2, rel=1e-13)
    net = self_coupled_fiber(N, sigma=0.4, seed=2)
    cone = tension_cone(net)
    assert cone.order_parameter(T, lam) == pytest.approx(lam * net.xi.sum(), rel=1e-13)
    # invariant under scaling of T
    assert cone.order_parameter(3.5 * T, lam) == pytest.approx(lam * net.xi.sum(), rel=1e-13)


def test_order_parameter_interior_ones_exact():
    """One fiber, N = 8, contacts (1,8), (2,3), (4,5), (6,7); T = 1 on elements 1..7 and 0
    on the two end elements. Only contact (1,8) transfers (D = +1 at position 1, -1 at
    8, balanced); it is over-wrapped at position 1, so T_m = 1/2 and S = lam xi/2 - 1.
    <S> = sum S / (2 * 4), <T> = 7/9, N<S>/<T> = 8 * (sum S / 8) * 9 / 7."""
    N, lam = 8, 1.3
    xi = [0.9, 1.1, 1.3, 0.7]
    net = net_of([N], [True], [True],
                 [(0, 1, 0, 8, True, xi[0]), (0, 2, 0, 3, True, xi[1]),
                  (0, 4, 0, 5, False, xi[2]), (0, 6, 0, 7, True, xi[3])])
    cone = tension_cone(net)
    T = np.ones(N + 1)
    T[[0, N]] = 0
    np.testing.assert_allclose(cone.E @ T, 0)
    np.testing.assert_allclose(cone.D @ T, [1, 0, 0, 0])
    S = [lam * xi[0] / 2 - 1, lam * xi[1], lam * xi[2], lam * xi[3]]
    np.testing.assert_allclose(cone.slack(T, lam), S)
    expected = sum(S) * 9 / 7
    assert cone.order_parameter(T, lam) == pytest.approx(expected, rel=1e-13)
    # over-wrapped at position 8 instead: same T_m = 1/2 there (elements 7, 8)
    net2 = net_of([N], [True], [True],
                  [(0, 8, 0, 1, True, xi[0]), (0, 2, 0, 3, True, xi[1]),
                   (0, 4, 0, 5, False, xi[2]), (0, 6, 0, 7, True, xi[3])])
    assert tension_cone(net2).order_parameter(T, lam) == pytest.approx(expected, rel=1e-13)


def test_order_parameter_uses_mean_fiber_length():
    """N in N<S>/<T> is the mean fiber length: splice (N = 2 each)."""
    lam = 1.0
    cone = tension_cone(splice(1.0, 1.0))
    T = splice_T(1.0, 0.5, 0.5, 1.0)
    S = cone.slack(T, lam)
    assert cone.order_parameter(T, lam) == pytest.approx(2 * (S.sum() / 4) / (3.0 / 6))


def test_wrong_shape_raises():
    cone = tension_cone(splice(1.0, 1.0))
    with pytest.raises(ValueError, match="shape"):
        cone.slack(np.ones(5), 1.0)
    with pytest.raises(ValueError, match="shape"):
        cone.check(np.ones((6, 1)), 1.0)


# ------------------------------------------------------------------ check


def test_check_in_cone_and_perturbations():
    cone = tension_cone(splice(1.0, 1.0))
    lam = 1.0
    T = splice_T(1.0, 0.5, 0.5, 1.0)  # slack 0.25 at both caps
    chk = cone.check(T, lam)
    assert chk.ok and chk.max_residual <= chk.rtol
    assert chk.scale == 1.0

    # one balance equation broken: T3 too large
    Tb = splice_T(1.0, 0.5, 0.5, 1.01)
    chk = cone.check(Tb, lam)
    assert not chk.ok
    assert "balance" in chk.worst
    assert chk.balance == pytest.approx(0.01 / 1.01)

    # one cap broken, balance intact: at lam = 0.5 contact 1 needs 0.5 <= 0.375
    chk = cone.check(T, 0.5)
    assert not chk.ok and "cap" in chk.worst
    assert chk.cap == pytest.approx(0.5 - 0.5 * 1.5 / 2)
    assert chk.balance == 0.0

    # a negative entry, balance and caps intact (at a large lam)
    Tn = splice_T(1.0, -0.01, 1.01, 1.0)
    chk = cone.check(Tn, 100.0)
    assert not chk.ok and "T >= 0" in chk.worst and "negative" in chk.worst
    assert chk.negative == pytest.approx(0.01 / 1.01)
    assert chk.balance < 1e-15 and chk.cap == 0.0

    # a nonzero free end (fiber 0's last element), balance compensated through T3
    Te = splice_T(1.0, 0.5, 0.5, 0.99)
    Te[2] = 0.01
    chk = cone.check(Te, lam)
    np.testing.assert_allclose(cone.E @ Te, 0, atol=1e-15)
    assert not chk.ok and "free end" in chk.worst
    assert chk.ends == pytest.approx(0.01)

    # zero vector is never a certificate
    chk = cone.check(np.zeros(6), lam)
    assert not chk.ok


def test_check_is_independent_of_scale():
    cone = tension_cone(splice(1.0, 1.0))
    T = splice_T(1.0, 0.5, 0.5, 1.0)
    assert cone.check(1e-8 * T, 1.0).ok and cone.check(1e8 * T, 1.0).ok


def test_check_tiny_seed_relative_to_local_tension():
    """A splice locked at lam = 1 (max T = 1) plus a separate pair of fibers: fiber 2 (free
    start) over-wraps fiber 3 at its first contact, lam xi = 1 < 2, with a seed of 1e-12 in
    its first interior element, balanced by fiber 3. Tiny against max(T), but the cap is
    violated by half the contact's own largest tension, so the check must fail."""
    base = [(0, 1, 1, 1, True, 1.0), (0, 2, 1, 2, False, 1.0)]
    net = net_of([2, 2, 1, 1], [False, True, True, False], [True, False, False, False],
                 base + [(2, 1, 3, 1, True, 1.0)])
    cone = tension_cone(net)
    T = np.zeros(net.n_elements)
    T[:6] = splice_T(1.0, 0.5, 0.5, 1.0)
    assert cone.check(T, 1.0).ok  # the seed-free vector is in the cone
    T[7] = 1e-12  # fiber 2, element 1
    T[8], T[9] = 2e-12, 1e-12  # fiber 3 passes 1e-12 on
    np.testing.assert_allclose(cone.E @ T, 0, atol=1e-27)
    chk = cone.check(T, 1.0)
    assert not chk.ok
    # cap excess 1e-12 (1 - 1/2) over the contact's own largest tension 2e-12 ...
    assert cone.check(T, 1.0, local_floor=0.0).cap == pytest.approx(0.25, rel=1e-6)
    # ... and, by default, below the floor 1e-6 max(T) floating point proves nothing:
    # the exact check decides, and no rational cone state has that support
    assert chk.exact is False and "exact" in chk.worst and chk.cap == 0.0
    # at lam xi = 2 the cap holds for any T >= 0, and the seed passes
    assert cone.check(T, 2.0).ok


# ------------------------------------------------------------------ forced zeros


def test_forced_zeros_end_overwrap():
    """Splice with contact 1 over-wrapped by fiber 1, whose start is free: below lam =
    2/xi1 the cap kills T2, and the cascade kills all; exactly at 2/xi1 nothing is forced
    and a T with T2 > 0 is in the cone."""
    xi1, xi2 = 1.0, 0.5
    net = net_of([2, 2], [False, True], [True, False],
                 [(0, 1, 1, 1, False, xi1), (0, 2, 1, 2, False, xi2)])
    cone = tension_cone(net)
    lam_bp = 2 / xi1
    z = cone.forced_zeros(np.nextafter(lam_bp, 0))
    assert z[I2]
    assert np.all(z)  # T2 = 0 -> T3 = 0 (cap 2) -> T1 = 0 -> T0 = 0
    z = cone.forced_zeros(lam_bp)
    np.testing.assert_array_equal(z, cone.fixed)
    T = splice_T(2.0, 1.0, 1.0, 2.0)
    assert cone.check(T, lam_bp).ok and T[I2] > 0
    assert not cone.check(T, np.nextafter(lam_bp, 0) * (1 - 1e-6)).ok


def test_forced_zeros_first_interior_element():
    """A free-start fiber over-wrapping at its position 1 with lam xi < 2: element 1 is
    forced to zero; at lam = 2/xi exactly it is not."""
    xi = 1.25
    # fiber 0: N=3, both ends free; fiber 1: N=3, loaded ends. Contact at fiber 0 pos 1
    # (over-wrapped by fiber 0) with fiber 1 pos 1; others with large-breakpoint caps.
    net = net_of([3, 3], [True, False], [True, False],
                 [(0, 1, 1, 1, True, xi), (0, 2, 1, 2, False, 0.01),
                  (0, 3, 1, 3, False, 0.01)])
    cone = tension_cone(net)
    bp = 2 / xi
    assert cone.breakpoints[0] == bp
    for lam in (0.1, 1.0, np.nextafter(bp, 0)):
        z = cone.forced_zeros(lam)
        assert z[1], lam
        assert np.all(z[cone.fixed])
    z = cone.forced_zeros(bp)
    assert not z[1]
    np.testing.assert_array_equal(z, cone.fixed)


def test_forced_zeros_not_over_wrapped_end_not_forced():
    """The same contact over-wrapped by the other (loaded) fiber forces nothing."""
    net = net_of([3, 3], [True, False], [True, False],
                 [(0, 1, 1, 1, False, 1.0), (0, 2, 1, 2, False, 1.0),
                  (0, 3, 1, 3, True, 1.0)])
    cone = tension_cone(net)
    z = cone.forced_zeros(0.5)
    assert not z[1]


def test_splice_has_no_forced_zeros_beyond_ends():
    cone = tension_cone(splice(1.0, 1.0))
    for lam in (0.01, 0.5, 1.0, 3.0):
        np.testing.assert_array_equal(cone.forced_zeros(lam), cone.fixed)


@pytest.mark.parametrize("seed", range(4))
def test_forced_zeros_superset_and_monotone(seed):
    net = yarn(8, 4, 2, sigma=0.3, seed=seed, symmetrized=bool(seed % 2))
    cone = tension_cone(net)
    prev = None
    for lam in (3.0, 2.0, 1.5, 1.0, 0.7, 0.4, 0.1):  # decreasing lam: more tight caps
        z = cone.forced_zeros(lam)
        assert z.dtype == bool and z.shape == (net.n_elements,)
        assert np.all(z[cone.fixed])
        if prev is not None:
            assert np.all(z[prev])
        prev = z
    # at a lam below every breakpoint with the over-wrapped end rule, the first interior
    # element of a fiber whose position-1 contact it over-wraps is forced (non-symmetrized)
    if not net.symmetrized:
        lam = 0.5 * cone.breakpoints.min()
        z = cone.forced_zeros(lam)
        off = net.offsets
        for c in range(net.n_contacts):
            for f, k, over in ((net.fiber_a[c], net.k_a[c], net.over_a[c]),
                               (net.fiber_b[c], net.k_b[c], not net.over_a[c])):
                if over and k == 1:
                    assert z[off[f] + 1]
                if over and k == net.N[f]:
                    assert z[off[f] + k - 1]


def max_forced_tension(cone, lam, z):
    """max sum_{z} T over the cone at lam with sum T <= 1 (0 if z is sound)."""
    ne = cone.n_elements
    c = -z.astype(float)
    A_ub = sp.vstack([cone.caps(lam), sp.csr_matrix(np.ones((1, ne)))], format="csr")
    b_ub = np.zeros(A_ub.shape[0])
    b_ub[-1] = 1.0
    bounds = [(0, 0) if f else (0, None) for f in cone.fixed]
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=cone.E, b_eq=np.zeros(cone.n_contacts),
                  bounds=bounds, method="highs")
    assert res.status == 0
    return -res.fun, res.x


@pytest.mark.parametrize("seed", range(4))
def test_forced_zeros_sound_by_lp(seed):
    """No T in the cone (found by an LP that ignores forced_zeros) puts weight on them."""
    net = yarn(6, 4, 2, sigma=0.3, seed=seed, symmetrized=seed == 3)
    cone = tension_cone(net)
    for lam in (0.6, 1.0, 1.4, 2.0):
        z = cone.forced_zeros(lam) & ~cone.fixed
        if not z.any():
            continue
        val, _ = max_forced_tension(cone, lam, z)
        assert val < 1e-7, (lam, val)


@pytest.mark.parametrize(
    "make",
    [pytest.param(lambda: yarn(8, 4, 2, sigma=0.3, seed=1), id="y1"),
     pytest.param(lambda: yarn(10, 4, 3, sigma=0.3, seed=2), id="y2"),
     pytest.param(lambda: yarn(6, 6, 2, sigma=0.5, seed=3), id="y3"),
     pytest.param(lambda: yarn(8, 4, 2, sigma=0.2, variant="uniform", seed=4), id="y4-uniform"),
     pytest.param(lambda: yarn(8, 4, 2, sigma=0.3, symmetrized=True, seed=5), id="y5-sym"),
     pytest.param(lambda: self_coupled_fiber(20, sigma=0.3, seed=6), id="self6"),
     pytest.param(lambda: self_coupled_fiber(30, seed=7), id="self7")],
)
def test_forced_zeros_sound_on_threshold_tensions(make):
    net = make()
    res = polycone.threshold(net)
    assert res.T is not None
    cone = tension_cone(net)
    z = cone.forced_zeros(res.lam)
    assert cone.check(res.T, res.lam).ok
    assert np.all(res.T[z] == 0)
    # and just above threshold the (larger) cone forces a subset
    z_hi = cone.forced_zeros(res.lam * 1.01)
    assert np.all(z[z_hi])


def test_threshold_at_breakpoint_bracket_consistent():
    """The same bug seen through the bracket: proven lam_c >= lower, so lam >= lower, and
    the cone at the reported lam must not be {0} by the exact forced-zero rules."""
    net = yarn(8, 4, 2, sigma=0.3, seed=1)
    res = polycone.threshold(net)
    cone = tension_cone(net)
    assert np.any(np.isclose(cone.breakpoints, res.lam, rtol=1e-9))  # lam_c at 2/xi_c
    assert not np.all(cone.forced_zeros(res.lam))
    assert res.lower <= res.lam
