"""Tension polytope in transfer coordinates and the max-entropy Gibbs sampler.

The reference is exact rejection sampling, built independently of the transfer
coordinates: a null-space basis of the equalities in T space (balance, free ends,
forced zeros), the pyramid ``{cone, sum T <= n_el}`` boxed by LPs, uniform proposals in
the box. Uniform draws in the pyramid rescaled to ``sum T = n_el`` are uniform on the slice.
"""

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import linprog

from ensembles.chains.diagnostics import summarize
from ensembles.chains.kernels import GibbsKernel
from ensembles.chains.sampler import max_entropy_slack
from polycone import (
    PolytopeError,
    self_coupled_fiber,
    tension_cone,
    tension_polytope,
    threshold,
    yarn,
)

Z_TOL = 4.5  # |difference| < Z_TOL * combined standard error


def rejection_draws(net, lam, n_accept, seed):
    """Exact uniform draws of T on cone ∩ {sum T = n_el}, by rejection from a box."""
    cone = tension_cone(net)
    zero = cone.forced_zeros(lam)
    ne = cone.n_elements
    Z = np.eye(ne)[zero]
    eq = np.vstack([cone.E.toarray(), Z])
    B = scipy.linalg.null_space(eq)  # T = B y
    B[zero] = 0.0  # exact zeros: a round-off row 1e-17 . y <= 0 would reject half the space
    G = np.vstack([-np.eye(ne)[~zero], cone.caps(lam).toarray()]) @ B
    ones = np.ones(ne) @ B
    A = np.vstack([G, ones])
    b = np.r_[np.zeros(G.shape[0]), float(ne)]
    k = B.shape[1]
    lo, hi = np.empty(k), np.empty(k)
    for j in range(k):
        e = np.eye(k)[j]
        lo[j] = linprog(e, A_ub=A, b_ub=b, bounds=[(None, None)] * k).x[j]
        hi[j] = linprog(-e, A_ub=A, b_ub=b, bounds=[(None, None)] * k).x[j]
    rng = np.random.default_rng(seed)
    out = []
    n = 0
    while n < n_accept:
        y = rng.uniform(lo, hi, size=(200_000, k))
        ok = np.all(y @ A.T <= b, axis=1)
        T = y[ok] @ B.T
        out.append(T)
        n += T.shape[0]
    T = np.concatenate(out)[:n_accept]
    return cone, T * (ne / T.sum(axis=1, keepdims=True))


def order_parameter(cone, T, lam):
    S = lam * (T @ cone.M.T.toarray()) - np.abs(T @ cone.D.T.toarray())
    return cone.net.N_mean * (S.sum(axis=1) / (2 * cone.n_contacts)) / T.mean(axis=1)


def gibbs_draws(poly, n_draws, n_chains, seed, block, tree=False):
    kern = GibbsKernel(poly, poly.dim / poly.n_elements, block=block, tree=tree)
    ss = np.random.SeedSequence(seed)
    starts = poly.starts(n_chains, seed=ss.spawn(1)[0])
    zs = []
    for k, child in enumerate(ss.spawn(n_chains)):
        st = kern.start(starts[k], np.random.default_rng(child))
        _, z = kern.advance(st, n_draws, poly.dim, store_z=True)
        zs.append(z)
    return np.array(zs)


def compare(label, chains, exact):
    """chains (n_chains, n_draws) against i.i.d. exact draws."""
    s = summarize(chains)
    se = np.hypot(s.mcse, exact.std(ddof=1) / np.sqrt(exact.size))
    z = (s.mean - exact.mean()) / se
    print(f"{label}: gibbs {s.mean:.5f} +- {s.mcse:.5f}, exact {exact.mean():.5f}, z={z:+.2f}, "
          f"ESS {s.ess:.0f}, R-hat {s.rhat:.4f}")
    assert not s.failed and s.rhat < 1.01
    assert abs(z) < Z_TOL, f"{label}: {z:.2f} combined SE"


@pytest.fixture(scope="module")
def tiny():
    net = self_coupled_fiber(10, seed=1)  # lam_c ~ 0.41 < 2: caps bind at 2 lam_c
    lam = 2 * threshold(net).lam
    return net, lam, tension_polytope(net, lam)


@pytest.mark.parametrize(("block", "tree"), [(0, False), (4, False), (2, True)],
                         ids=["scan", "blocks", "tree"])
def test_gibbs_matches_rejection(tiny, block, tree):
    net, lam, poly = tiny
    cone, T_exact = rejection_draws(net, lam, 40_000, seed=1)
    assert poly.dim == np.linalg.matrix_rank(T_exact[:200])  # the slice has dim - 1 dims
    z = gibbs_draws(poly, 6000, 4, seed=2, block=block, tree=tree)
    T = poly.tensions(z)
    T = T * (poly.n_elements / T.sum(axis=2, keepdims=True))
    assert all(cone.check(t, lam).ok for t in T[:, ::500].reshape(-1, poly.n_elements))
    compare("N<S>/<T>", poly.order_parameter(z), order_parameter(cone, T_exact, lam))
    for e in np.flatnonzero(~poly.zero)[::2]:
        compare(f"T[{e}]/<T>", T[:, :, e], T_exact[:, e])
    # a second moment and a tail probability of the order parameter
    R_ex = order_parameter(cone, T_exact, lam)
    q = np.quantile(R_ex, 0.8)
    compare("1[R > q80]", (poly.order_parameter(z) > q).astype(float), (R_ex > q).astype(float))


def test_max_entropy_slack_matches_rejection(tiny):
    net, lam, _ = tiny
    cone, T_exact = rejection_draws(net, lam, 40_000, seed=3)
    exact = order_parameter(cone, T_exact, lam)
    res = max_entropy_slack(net, lam, target_rel_mcse=2e-3, max_seconds=20, seed=4)
    se = np.hypot(res.mcse, exact.std(ddof=1) / np.sqrt(exact.size))
    assert res.converged and res.rhat < 1.01
    assert abs(res.value - exact.mean()) < Z_TOL * se
    assert {"seconds", "rel_mcse", "ess", "rhat"} <= set(res.trace.columns)
    assert res.seconds_total >= res.seconds_sampling > 0


def test_generic_kernel_matches_rejection(tiny):
    net, lam, poly = tiny
    cone, T_exact = rejection_draws(net, lam, 40_000, seed=5)
    exact = order_parameter(cone, T_exact, lam)
    res = max_entropy_slack(poly, target_rel_mcse=None, max_draws=3000, seed=6,
                            kernel="generic")
    se = np.hypot(res.mcse, exact.std(ddof=1) / np.sqrt(exact.size))
    assert res.rhat < 1.01 and abs(res.value - exact.mean()) < Z_TOL * se


@pytest.fixture(scope="module", params=[(4, 4, 1), (6, 2, 1)], ids=["yarn441", "yarn621"])
def small_yarn(request):
    """Multi-fiber polytopes with closure cycles across fibers, and their exact law."""
    net = yarn(*request.param, seed=1)
    lam = 2 * threshold(net).lam
    poly = tension_polytope(net, lam)
    assert not poly.self_loops and poly.dim >= 5
    cone, T_exact = rejection_draws(net, lam, 20_000, seed=11)
    return poly, cone, T_exact


@pytest.mark.parametrize("kernel,moves", [("scan", "auto"), ("blocks", "auto"),
                                          ("blocks", "basis"), ("tree", "auto"),
                                          ("generic", "basis")])
def test_yarn_kernels_match_rejection(small_yarn, kernel, moves):
    """Each kernel, with the basis alone and with the overcomplete move set of
    :func:`polycone.moves.move_set` (random spanning forests and short cycles)."""
    from ensembles import MaxEntropySampler

    poly, cone, T_exact = small_yarn
    s = MaxEntropySampler(poly, n_chains=4, seed=12, kernel=kernel, block=4, keep_every=1,
                          moves=moves)
    assert s.kernel.n_moves > poly.dim if moves == "auto" else True
    s.run(draws=4000)
    T = s.chains(discard=400, coords="tension")
    R_ex = order_parameter(cone, T_exact, poly.lam)
    R = poly.order_parameter(s.chains(discard=400))
    compare(f"{kernel} N<S>/<T>", R, R_ex)
    q = np.quantile(R_ex, 0.8)
    compare(f"{kernel} 1[R > q80]", (R > q).astype(float), (R_ex > q).astype(float))
    moving = np.flatnonzero(T_exact.std(axis=0) > 1e-9)
    for e in moving:
        compare(f"{kernel} T[{e}]/<T>", T[:, :, e], T_exact[:, e])
    fixed = np.setdiff1d(np.arange(poly.n_elements), moving)
    np.testing.assert_allclose(T[:, :, fixed].std(axis=(0, 1)), 0.0, atol=1e-9)


def test_yarn_closure_respected():
    net = yarn(8, 4, 2, seed=3)
    lam = 2 * threshold(net).lam
    poly = tension_polytope(net, lam)
    assert not poly.self_loops  # cycles couple contacts of different fibers
    z = gibbs_draws(poly, 300, 2, seed=7, block=8)
    T = poly.tensions(z).reshape(-1, poly.n_elements)
    cone = poly.cone
    for t in T:
        chk = cone.check(t, lam)
        assert chk.ok, chk.worst
    # the free ends are zero by closure itself, not only by the final mask
    J = poly.tensions(z[0, -1])
    off = net.offsets
    assert np.allclose(J[off[1:] - 1], 0.0)
    s = summarize(poly.order_parameter(z))
    assert not s.failed


def test_thin_polytope_samples_or_raises():
    net = self_coupled_fiber(40, seed=2)
    lam_c = threshold(net).lam
    lam = lam_c * (1 + 1e-4)
    try:
        res = max_entropy_slack(net, lam, target_rel_mcse=1e-2, max_seconds=15, seed=8)
    except PolytopeError as exc:
        msg = str(exc)
        assert "thin" in msg or "not full-dimensional" in msg, msg
        return
    assert res.rhat < 1.01, res


def test_below_threshold_raises():
    net = self_coupled_fiber(40, seed=2)
    with pytest.raises(PolytopeError, match="threshold|thin|full-dimensional"):
        tension_polytope(net, 0.5 * threshold(net).lam)


def test_determinism_by_seed(tiny):
    _, _, poly = tiny
    kw = dict(target_rel_mcse=None, max_draws=300, n_chains=3)
    a = max_entropy_slack(poly, seed=11, **kw)
    b = max_entropy_slack(poly, seed=11, **kw)
    c = max_entropy_slack(poly, seed=12, **kw)
    np.testing.assert_array_equal(a.draws, b.draws)
    assert not np.array_equal(a.draws, c.draws)
    assert a.draws.shape == (3, 300)


@pytest.mark.parametrize("kernel", ["scan", "blocks", "tree", "generic"])
def test_max_draws_is_bit_for_bit_whatever_the_blocks(tiny, kernel):
    # check_every sets the block sizes from measured timing: the draws must not depend on it
    _, _, poly = tiny
    kw = dict(target_rel_mcse=None, max_draws=300, n_chains=2, seed=13, kernel=kernel)
    a = max_entropy_slack(poly, check_every=1e-4, **kw)
    b = max_entropy_slack(poly, check_every=10.0, **kw)
    assert len(a.trace) > len(b.trace)  # really cut into other blocks
    np.testing.assert_array_equal(a.draws, b.draws)


def test_polytope_maps(tiny):
    net, lam, poly = tiny
    cone = poly.cone
    T = poly.tensions(poly.center)
    assert cone.check(T, lam).ok and np.isclose(T.sum(), poly.n_elements)
    assert poly.depth > 0
    G, g = poly.inequalities()
    w = poly.to_w(poly.center)
    assert np.all(G @ w < 0)
    np.testing.assert_allclose(poly.tension_map() @ w, T, atol=1e-12)
    np.testing.assert_allclose(g @ w, T.sum())
    np.testing.assert_allclose(poly.to_z(w), poly.center, atol=1e-12)
    np.testing.assert_allclose(poly.order_parameter(poly.center), cone.order_parameter(T, lam))


@pytest.mark.slow
def test_n2000_converges_in_two_minutes():
    net = self_coupled_fiber(2000, seed=1)
    lam = 2 * threshold(net).lam
    res = max_entropy_slack(net, lam, target_rel_mcse=1e-3, max_seconds=110, seed=1)
    print(res.record())
    assert res.converged and res.rhat < 1.01 and res.seconds_total < 120
