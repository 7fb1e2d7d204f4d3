"""Dead branches: parts of a network that carry no tension anywhere on the cone.

``tension_polytope`` removes them (elements zero on the whole cone beyond the forced
zeros, and the contacts that pass nothing because of them) and samples the polytope in
its affine hull. The references are independent of that code: dead sets worked out by
hand on tiny networks, the closed-form uniform law of a simplex, ``cdd`` ray enumeration
(rank of the extreme rays = dimension of the cone), one LP per dropped element, and
fibre relabelling / reversal.
"""

import numpy as np
import pytest
from scipy.optimize import linprog

from ensembles.chains.diagnostics import summarize
from ensembles.chains.sampler import MaxEntropySampler, max_entropy_slack
from polycone import (
    ContactNetwork,
    PolytopeError,
    self_coupled_fiber,
    splice,
    tension_cone,
    tension_polytope,
    threshold,
    yarn,
)
from polycone.polytope import _assemble, _check_dead_fixed, _implicit_equality_names
from polycone.transforms import disjoint_union, relabel_fibers, reverse_fibers

cdd = pytest.importorskip("cdd")

Z_TOL = 4.5


def one_fiber(pairs, over_a):
    """A single fiber with free ends whose positions are paired as given (xi = 1)."""
    ka, kb = np.array(pairs).T
    n = 2 * len(pairs)
    return ContactNetwork(N=[n], free_start=[True], free_end=[True], fiber_a=np.zeros(len(pairs)),
                          k_a=ka, fiber_b=np.zeros(len(pairs)), k_b=kb, over_a=over_a,
                          xi=np.ones(len(pairs)))


def eight():
    """Positions (7,8), (3,2), (5,6) over a, (4,1) over b, elements e0..e8.

    By balance alone, e3 = e1, e4 = e1 + J2 + J3 + J4 = 0 and e6 = e5 + J6 = 0: elements 4
    and 6 are zero for every tension, at every lam, though no forced-zero rule sees it.
    With a = e1, b = e2, c = e5, d = e7, the caps read a <= lam a/2, c <= lam c/2,
    d <= lam d/2 and |a - b| <= lam (a + b)/2: for lam > 2 the cone is the orthant
    {a, b, c, d >= 0}, of dimension 4, and the slice sum T = 2a + b + c + d = 9 is a
    simplex. At lam = 2 exactly the first three caps hold with equality on the whole
    cone with T_m > 0 (locked contacts).
    """
    return one_fiber([(7, 8), (3, 2), (5, 6), (4, 1)], [True, True, True, False])


def six():
    """Positions (4,3), (6,5), (1,2), all over b. Balance gives e4 = e2 and e4 = 0; then
    the caps read e1 <= lam e1/2, e3 <= lam e3/2, e5 <= lam e5/2: below lam = 2 every
    element is zero, though only the free ends are forced zeros."""
    return one_fiber([(4, 3), (6, 5), (1, 2)], [False, False, False])


def cdd_dim(cone, lam):
    """Dimension of the cone's linear span: rank of its extreme rays (exact enumeration)."""
    free = np.flatnonzero(~cone.forced_zeros(lam))
    E, D, M = (x[:, free].toarray() for x in (cone.E, cone.D, cone.M))
    ineq = np.vstack([np.eye(free.size), lam * M - D, lam * M + D])
    arr = np.vstack([np.column_stack([np.zeros(E.shape[0]), E]),
                     np.column_stack([np.zeros(ineq.shape[0]), ineq])])
    mat = cdd.matrix_from_array(arr.tolist(), lin_set=set(range(E.shape[0])),
                                rep_type=cdd.RepType.INEQUALITY)
    gen = cdd.copy_generators(cdd.polyhedron_from_matrix(mat))
    assert not gen.lin_set
    G = np.array(gen.array, dtype=float)
    return int(np.linalg.matrix_rank(G[:, 1:], tol=1e-9))


def span_dim(cone, zero):
    """Dimension of {T : balance, T = 0 on ``zero``}: where the moves must live."""
    A = np.vstack([cone.E.toarray(), np.eye(cone.n_elements)[zero]])
    return cone.n_elements - int(np.linalg.matrix_rank(A))


def lp_max_element(cone, lam, e):
    """max T_e over cone ∩ {sum T = n_el}, with only the forced zeros fixed (scipy HiGHS)."""
    obj = np.zeros(cone.n_elements)
    obj[e] = 1.0
    return lp_max(cone, lam, obj)


def lp_max(cone, lam, obj):
    """max obj . T over cone ∩ {sum T = n_el}, with only the forced zeros fixed."""
    ne = cone.n_elements
    zero = cone.forced_zeros(lam)
    res = linprog(-np.asarray(obj), A_ub=cone.caps(lam), b_ub=np.zeros(2 * cone.n_contacts),
                  A_eq=np.vstack([cone.E.toarray(), np.ones((1, ne))]),
                  b_eq=np.r_[np.zeros(cone.n_contacts), float(ne)],
                  bounds=[(0.0, 0.0) if z else (0.0, None) for z in zero], method="highs")
    assert res.status == 0, res.message
    return -res.fun


# ------------------------------------------------------------------ tiny, by hand


def test_eight_dead_elements_by_hand():
    net = eight()
    lam = 4.0
    cone = tension_cone(net)
    assert np.flatnonzero(cone.forced_zeros(lam)).tolist() == [0, 8]  # rules miss them
    poly = tension_polytope(net, lam)
    assert np.flatnonzero(poly.zero).tolist() == [0, 4, 6, 8]
    assert poly.info["n_dead_elements"] == 2 and poly.info["n_dead_contacts"] == 0
    assert poly.info["n_implicit_equalities"] == 2
    assert poly.dim == 4 == cdd_dim(cone, lam)
    assert poly.depth > 0


def test_eight_samples_the_simplex():
    """Uniform on {2a + b + c + d = 9}: (2a, b, c, d) / 9 is Dirichlet(1, 1, 1, 1), so
    E[e1] = E[e3] = 9/8 and E[e2] = E[e5] = E[e7] = 9/4; N<S>/<T> = 3a + 2b + c + d - |a-b|
    (lam = 4), compared with exact i.i.d. Dirichlet draws."""
    net, lam = eight(), 4.0
    poly = tension_polytope(net, lam)
    s = MaxEntropySampler(poly, n_chains=4, seed=3, keep_every=1)
    s.run(draws=4000)
    T = s.chains(discard=400, coords="tension")
    assert np.all(T[:, :, [0, 4, 6, 8]] == 0.0)
    exact_mean = np.array([0, 9 / 8, 9 / 4, 9 / 8, 0, 9 / 4, 0, 9 / 4, 0])
    for e in (1, 2, 5, 7):
        m = summarize(T[:, :, e])
        assert m.rhat < 1.01 and abs(m.mean - exact_mean[e]) < Z_TOL * m.mcse, (e, m)
    u = np.random.default_rng(4).dirichlet(np.ones(4), 200_000) * 9
    a, b, c, d = u[:, 0] / 2, u[:, 1], u[:, 2], u[:, 3]
    R_ex = 3 * a + 2 * b + c + d - np.abs(a - b)
    R = summarize(poly.order_parameter(s.chains(discard=400)))
    se = np.hypot(R.mcse, R_ex.std() / np.sqrt(R_ex.size))
    assert abs(R.mean - R_ex.mean()) < Z_TOL * se, (R, R_ex.mean())


def test_eight_at_lam_2_names_the_locked_contacts():
    """At lam = 2 the dead elements go, but three caps stay tight on the whole cone with
    T_m > 0: not a dead branch, so an error naming them."""
    with pytest.raises(PolytopeError, match="not full-dimensional") as exc:
        tension_polytope(eight(), 2.0)
    msg = str(exc.value)
    assert "locked" in msg and "2 dead element(s)" in msg
    for c in (0, 2, 3):
        assert f"at contact {c} (locked" in msg
    assert "at contact 1 " not in msg


def test_dead_component_of_a_disjoint_union():
    """A live fiber A and the six-position fiber B below lam = 2: the cone is the product
    of the two, B's is {0}, so B's elements 1..5 and its 3 contacts are dead."""
    A = self_coupled_fiber(10, seed=1)
    lam = 2 * threshold(A).lam
    assert lam < 2
    B = six()
    U = disjoint_union(A, B)
    cone = tension_cone(U)
    b_el = np.arange(A.n_elements, U.n_elements)
    assert np.flatnonzero(cone.forced_zeros(lam) & (np.arange(U.n_elements) >= A.n_elements)
                          ).tolist() == [b_el[0], b_el[-1]]
    pa, pu = tension_polytope(A, lam), tension_polytope(U, lam)
    assert pa.info["n_dead_elements"] == 0
    assert np.array_equal(np.flatnonzero(pu.zero & ~cone.forced_zeros(lam)), b_el[1:-1])
    assert pu.info["n_dead_elements"] == 5 and pu.info["n_dead_contacts"] == 3
    assert not np.any(pu.active[A.n_contacts:U.n_contacts])
    assert pu.dim == pa.dim == cdd_dim(cone, lam)
    # the draws on the union are A's draws padded with zeros: same law of N<S>/<T> up to
    # the exact factor of the union's means (N_mean, 2 n_contacts, n_elements)
    fac = (U.N_mean / A.N_mean) * (A.n_contacts / U.n_contacts) * (U.n_elements / A.n_elements)
    kw = dict(target_rel_mcse=None, max_draws=3000, n_chains=4)
    ra, ru = max_entropy_slack(pa, seed=1, **kw), max_entropy_slack(pu, seed=2, **kw)
    se = np.hypot(ra.mcse * fac, ru.mcse)
    assert abs(ru.value - fac * ra.value) < Z_TOL * se
    assert ru.record()["n_dead_elements"] == 5 and ru.record()["n_dead_contacts"] == 3


def test_a_dead_stretch_that_moves_is_refused():
    """Marking an element zero that a closure move changes (e2 of ``eight``, inside the
    range of the (4,1) contact's move) must raise, not sample a wrong polytope."""
    net = eight()
    cone = tension_cone(net)
    zero = np.zeros(net.n_elements, bool)
    zero[[0, 2, 4, 6, 8]] = True
    with pytest.raises(PolytopeError, match="element 2 of fiber 0 .* dead stretch"):
        _check_dead_fixed(_assemble(cone, 4.0, zero))
    zero[2] = False
    _check_dead_fixed(_assemble(cone, 4.0, zero))  # the true dead set passes


def test_a_zero_loaded_end_closes_like_a_free_end():
    """Splice: fiber 1's last element is a loaded end. Held at zero, it must be kept at
    zero by the moves (a closure row for that fiber), not merely masked."""
    net = splice(0.7, 1.3)
    cone = tension_cone(net)
    zero = cone.forced_zeros(1.0)
    assert not zero[5] and not net.free_end[1]
    zero[5] = True
    poly = _assemble(cone, 1.0, zero)
    _check_dead_fixed(poly)
    assert poly.tension_map()[poly.zero].count_nonzero() == 0
    assert poly.dim == span_dim(cone, zero) == 1


# ------------------------------------------------------------------ yarns


DEAD_YARNS = [(32, 1016), (32, 1021), (32, 1023), (64, 1000)]  # seeds with dead parts


@pytest.fixture(scope="module")
def yarn64():
    net = yarn(64, 6, 2, seed=1000)
    lam = 2 * threshold(net).lam  # eps = 1
    return net, lam, tension_polytope(net, lam)


def test_yarn64_seed1000_builds_and_samples(yarn64):
    """The issue's sample: 38 constraints tight on the whole polytope, 18 elements
    (T >= 0) and the two caps of 10 contacts whose over-wrapped elements are dead."""
    net, lam, poly = yarn64
    assert poly.info["n_implicit_equalities"] == 38
    assert poly.info["n_dead_elements"] == 18 and poly.info["n_dead_contacts"] == 10
    assert poly.depth > 0  # every element not in zero is positive somewhere: none missed
    res = max_entropy_slack(poly, lam, max_seconds=5, target_rel_mcse=None, seed=0, workers=1)
    assert np.isfinite(res.value) and np.isfinite(res.mcse) and res.value > 0
    rec = res.record()
    assert rec["n_dead_elements"] == 18 and rec["n_dead_contacts"] == 10
    s = MaxEntropySampler(poly, n_chains=2, seed=1, keep_every=20)
    s.run(draws=400)
    for t in s.chains(coords="tension").reshape(-1, poly.n_elements)[::10]:
        chk = poly.cone.check(t, lam)  # dead elements held at 0 keep balance everywhere
        assert chk.ok, chk.worst


@pytest.mark.parametrize("N,seed", DEAD_YARNS)
def test_dropped_elements_are_zero_by_lp(N, seed):
    net = yarn(N, 6, 2, seed=seed)
    lam = 1.1 * threshold(net).lam
    poly = tension_polytope(net, lam)
    cone = poly.cone
    dropped = np.flatnonzero(poly.zero & ~cone.forced_zeros(lam))
    assert dropped.size == poly.info["n_dead_elements"] > 0
    for e in dropped:
        assert lp_max_element(cone, lam, e) <= 1e-9, e
    alive = np.flatnonzero(~poly.zero)
    for e in alive[:: max(1, alive.size // 10)]:
        assert lp_max_element(cone, lam, e) > 1e-3, e
    # the moves span exactly the balance solutions that vanish on the zeros, in which the
    # cone is full-dimensional (depth > 0): the moves span the polytope's affine hull
    assert poly.dim == span_dim(cone, poly.zero)
    assert poly.tension_map()[poly.zero].count_nonzero() == 0
    if N <= 32:  # the count is that of all implicit equalities (caps included) before
        forced = _assemble(cone, lam, cone.forced_zeros(lam))
        names = _implicit_equality_names(cone, lam, forced.zero, forced.active, 1e-9)
        assert len(names) == poly.info["n_implicit_equalities"]
        assert sum(n.startswith("T >= 0") for n in names) == dropped.size


@pytest.mark.slow
def test_silent_contacts_are_the_inactive_ones():
    net = yarn(32, 6, 2, seed=1021)
    lam = 1.1 * threshold(net).lam
    poly = tension_polytope(net, lam)
    cone = poly.cone
    # every contact that passes nothing anywhere on the cone (max |D_c| = 0 by LP) is
    # inactive, and the dead ones are those beyond the contacts of the forced zeros
    D = cone.D.toarray()
    silent = np.array([max(lp_max(cone, lam, D[c]), lp_max(cone, lam, -D[c])) <= 1e-9
                       for c in range(net.n_contacts)])
    forced_poly = _assemble(cone, lam, cone.forced_zeros(lam))
    assert np.array_equal(silent, ~poly.active[:net.n_contacts])
    assert (silent & forced_poly.active[:net.n_contacts]).sum() == poly.info["n_dead_contacts"]


@pytest.mark.parametrize("N,seed", DEAD_YARNS[:3])
def test_dead_counts_invariant(N, seed):
    net = yarn(N, 6, 2, seed=seed)
    lam = 1.5 * threshold(net).lam
    ref = tension_polytope(net, lam)
    dead = ref.zero & ~ref.cone.forced_zeros(lam)
    rng = np.random.default_rng(seed)
    rel, emap = relabel_fibers(net, rng.permutation(net.n_fibers))
    rev, rmap = reverse_fibers(net)
    for other, m in ((rel, emap), (rev, rmap)):
        p = tension_polytope(other, lam)
        for k in ("n_dead_elements", "n_dead_contacts", "n_implicit_equalities"):
            assert p.info[k] == ref.info[k], k
        d = np.zeros(other.n_elements, bool)
        d[m[dead]] = True
        assert np.array_equal(d, p.zero & ~p.cone.forced_zeros(lam))
        assert p.dim == ref.dim


def test_no_dead_parts_no_extra_counts():
    net = self_coupled_fiber(40, seed=2)
    poly = tension_polytope(net, 2 * threshold(net).lam)
    assert poly.info["n_dead_elements"] == poly.info["n_dead_contacts"] == 0
    assert poly.info["n_implicit_equalities"] == 0


@pytest.mark.parametrize("f", [0.5, 0.9])
def test_below_threshold_still_raises(f):
    net = yarn(32, 6, 2, seed=1016)  # dead parts above the threshold
    with pytest.raises(PolytopeError, match="threshold"):
        tension_polytope(net, f * threshold(net).lam)
