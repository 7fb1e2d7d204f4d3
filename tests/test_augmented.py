"""Augmented Gibbs chains (cycle sweeps plus dense line steps): exact, and reproducible.

References: exact rejection draws on small yarns (``tests/test_polytope.py``) and the
simplex of ``tests/test_stopping.py`` (exact mean 21/2). The dense steps are tested on
their own too (one cycle step per draw, many dense steps), so that a wrong chord or a
wrong step law would show.
"""

import numpy as np
import pytest

from ensembles import MaxEntropySampler
from ensembles.chains._dense import dense_chord
from ensembles.chains.augmented import AugmentedKernel, DenseDirections, principal_axes
from ensembles.chains.kernels import GibbsKernel
from polycone import self_coupled_fiber, tension_polytope, threshold, yarn
from tests.test_polytope import compare, order_parameter, rejection_draws
from tests.test_stopping import EXACT, eight


@pytest.fixture(scope="module")
def small():
    """A multi-fibre polytope with closure cycles across fibres (its caps never bind:
    lam_c = 2; the fibre of :func:`fibre` has binding caps)."""
    net = yarn(6, 2, 1, seed=1)
    lam = 2 * threshold(net).lam
    poly = tension_polytope(net, lam)
    cone, T_exact = rejection_draws(net, lam, 20_000, seed=21)
    return poly, cone, T_exact


def _check_against_exact(poly, cone, T_exact, s, label, discard=400):
    T = s.chains(discard=discard, coords="tension")
    R_ex = order_parameter(cone, T_exact, poly.lam)
    R = poly.order_parameter(s.chains(discard=discard))
    compare(f"{label} N<S>/<T>", R, R_ex)
    q = np.quantile(R_ex, 0.8)
    compare(f"{label} 1[R > q80]", (R > q).astype(float), (R_ex > q).astype(float))
    for e in np.flatnonzero(T_exact.std(axis=0) > 1e-9):
        compare(f"{label} T[{e}]/<T>", T[:, :, e], T_exact[:, e])


def test_pilot_axes_chain_matches_rejection(small):
    poly, cone, T_exact = small
    s = MaxEntropySampler(poly, n_chains=4, seed=31, keep_every=1, workers=1)
    s.augment(3, 200)
    assert isinstance(s.kernel, AugmentedKernel) and s.kernel.directions.k == 3
    s.run(draws=4000)
    _check_against_exact(poly, cone, T_exact, s, "augmented")


@pytest.fixture(scope="module")
def fibre():
    """A self-coupled fibre whose caps bind (lam_c ~ 0.41), with its exact law."""
    net = self_coupled_fiber(10, seed=1)
    lam = 2 * threshold(net).lam
    cone, T_exact = rejection_draws(net, lam, 40_000, seed=22)
    return tension_polytope(net, lam), cone, T_exact


def test_dense_chord_ends_on_the_boundary(fibre):
    """Each end of a dense chord is on a facet: the depth is 0 there and > 0 just inside
    (the depth of :meth:`TensionPolytope.depth_of` is computed independently)."""
    poly = fibre[0]
    kern = GibbsKernel(poly, poly.dim / poly.n_elements)
    rng = np.random.default_rng(3)
    st = kern.start(poly.starts(2, seed=1)[1], rng)
    a = kern.arrays
    for _ in range(20):
        kern.advance(st, 1, poly.dim)
        d = DenseDirections(poly, rng.standard_normal((1, poly.dim)))
        z, T = st.work.z.copy(), st.work.T.copy()
        lo, hi = dense_chord(z, T, d.dz[0], d.dT[0], a.zero, a.o0, a.o1, a.lx, a.qslot,
                             np.zeros(5, dtype=np.int64))
        assert lo < 0 < hi
        for t, inside in ((lo, 0.999 * lo), (hi, 0.999 * hi)):
            assert abs(poly.depth_of(z + t * d.dz[0])) < 1e-9
            assert poly.depth_of(z + inside * d.dz[0]) > 0


def test_dense_steps_alone_match_rejection(fibre):
    """One cycle step per draw and 3 dense steps along random fixed directions: the
    dense steps do most of the mixing, so their chord and law must be right."""
    poly, cone, T_exact = fibre
    s = MaxEntropySampler(poly, n_chains=4, seed=32, keep_every=1, workers=1, thin=1)
    rng = np.random.default_rng(5)
    dirs = DenseDirections(poly, rng.standard_normal((6, poly.dim)))
    s.kernel = AugmentedKernel(s.kernel, dirs, n_dense=3)
    s.run(draws=6000)
    # every state stays in the polytope (a chord too long would leave it)
    assert s.counters()["n_out_of_range"] == 0
    depth = [poly.depth_of(z) for z in s.chains(discard=0)[:, ::50].reshape(-1, poly.n_var)]
    assert min(depth) >= -1e-12
    _check_against_exact(poly, cone, T_exact, s, "dense", discard=600)


def test_simplex_exact_mean():
    poly = tension_polytope(eight(), 4.0)
    s = MaxEntropySampler(poly, n_chains=4, seed=7, keep_every=0, workers=1)
    s.augment(2, 50, n_dense=4)
    s.run(draws=20_000)
    o = s.observable()
    assert o.rhat < 1.01
    assert abs(o.mean - EXACT) < 4.5 * o.mcse, (o.mean, o.mcse)


def test_reproducible_by_seed_and_in_pieces(small):
    poly = small[0]

    def run(seed, pieces):
        s = MaxEntropySampler(poly, n_chains=2, seed=seed, keep_every=1, workers=1)
        s.augment(2, 20)
        for n in pieces:
            s.run(draws=n)
        return s.order_parameter_draws(), s.chains(discard=0)

    R1, Z1 = run(3, [60])
    R2, Z2 = run(3, [7, 23, 30])
    np.testing.assert_array_equal(R1, R2)
    np.testing.assert_array_equal(Z1, Z2)
    R3, _ = run(4, [60])
    assert not np.array_equal(R1, R3)


def test_principal_axes_of_a_known_covariance(small):
    """Draws spread along one known direction that keeps ``sum T`` (so the rescaling to
    ``<T> = 1`` leaves it alone): the first axis is that direction."""
    poly = small[0]
    rng = np.random.default_rng(0)
    g = np.asarray(poly.tension_map().sum(axis=0)).ravel()
    u = rng.standard_normal(poly.dim)
    u -= (u @ g) / (g @ g) * g
    u /= np.linalg.norm(u)
    w = poly.to_w(poly.center) + np.outer(rng.standard_normal(500), u) * 1e-2 \
        + rng.standard_normal((500, poly.dim)) * 1e-4
    z = poly.to_z(w)
    ax = principal_axes(poly, z, 2)
    assert abs(ax.w[0] @ u) > 0.99
    assert ax.values[0] > 100 * ax.values[1]
    np.testing.assert_allclose(ax.dT, poly.tensions(ax.dz), atol=1e-12)


def test_bad_input(small):
    poly = small[0]
    s = MaxEntropySampler(poly, n_chains=2, seed=1)
    with pytest.raises(ValueError, match="k .number of axes"):
        s.augment(0, 20)
    with pytest.raises(ValueError, match="pilot must be"):
        s.augment(2, 2)
    with pytest.raises(ValueError, match="shape"):
        DenseDirections(poly, np.ones((2, poly.dim + 1)))
    with pytest.raises(ValueError, match="non-zero"):
        DenseDirections(poly, np.zeros((1, poly.dim)))
    kern = GibbsKernel(poly, 1.0)
    with pytest.raises(ValueError, match="n_dense"):
        AugmentedKernel(kern, DenseDirections(poly, np.ones((1, poly.dim))), n_dense=-1)
    s.run(draws=10)
    with pytest.raises(ValueError, match="before the first run"):
        s.augment(2, 20)
    with pytest.raises(ValueError, match="clock"):
        s.run(draws=10, clock="gpu")


def test_refreshed_axes_chain_matches_rejection(small):
    """Axes computed again after the pilot (``refresh``): still the exact law."""
    poly, cone, T_exact = small
    s = MaxEntropySampler(poly, n_chains=4, seed=33, keep_every=1, workers=1)
    s.augment(3, 100, refresh=200, n_dense=6)
    assert s.kernel.directions.k == 3 and s.kernel.n_dense == 6
    s.run(draws=4000)
    _check_against_exact(poly, cone, T_exact, s, "refreshed")


def test_refresh_changes_the_axes_and_is_reproducible(small):
    poly = small[0]

    def axes(refresh, seed=3):
        s = MaxEntropySampler(poly, n_chains=2, seed=seed, keep_every=1, workers=1)
        s.augment(2, 30, refresh=refresh)
        s.run(draws=20)
        return s.kernel.directions.w, s.order_parameter_draws()

    w0, _ = axes(0)
    w1, R1 = axes(40)
    w2, R2 = axes(40)
    np.testing.assert_array_equal(w1, w2)
    np.testing.assert_array_equal(R1, R2)
    assert not np.allclose(np.abs(w0), np.abs(w1))


def test_top_eigenpairs_against_a_dense_solve():
    """The Lanczos route (dim > 64) against numpy's full decomposition of the covariance."""
    from ensembles.chains.augmented import _top_eigenpairs

    rng = np.random.default_rng(4)
    x = rng.standard_normal((300, 120)) * np.r_[np.linspace(6, 2, 5), np.ones(115)]
    x -= x.mean(axis=0)
    ev, U = _top_eigenpairs(x, 5)
    ev_ref, U_ref = np.linalg.eigh(np.cov(x, rowvar=False))
    order = np.argsort(ev)
    np.testing.assert_allclose(ev[order], ev_ref[-5:], rtol=1e-8)
    np.testing.assert_allclose(np.abs(np.sum(U[:, order] * U_ref[:, -5:], axis=0)), 1.0,
                               atol=1e-6)


def test_max_entropy_slack_takes_augment(small):
    from ensembles import max_entropy_slack

    poly = small[0]
    kw = dict(target_rel_mcse=None, max_draws=300, seed=5, workers=1)
    r = max_entropy_slack(poly, augment={"k": 2, "pilot": 50}, **kw)
    # the same chains by hand
    s = MaxEntropySampler(poly, n_chains=4, seed=5, keep_every=0, workers=1)
    s.augment(2, 50)
    s.run(draws=300)
    np.testing.assert_array_equal(r.draws, s.order_parameter_draws())
    assert not np.array_equal(r.draws, max_entropy_slack(poly, **kw).draws)
    with pytest.raises(ValueError, match="or a dict with 'k' and 'pilot'"):
        max_entropy_slack(poly, augment={"k": 2}, **kw)
    with pytest.raises(ValueError, match="refresh must be"):
        max_entropy_slack(poly, augment={"k": 2, "pilot": 50, "refresh": 3}, **kw)


def test_min_fraction_keeps_the_cycle_kernel_and_its_chain(small):
    """Below ``min_fraction`` the pilot is warm-up only: the chain continues with the
    cycle kernel, exactly as a plain run of the pilot's length would have."""
    poly = small[0]
    s = MaxEntropySampler(poly, n_chains=2, seed=8, keep_every=0, workers=1)
    assert not s.augment(2, 40, min_fraction=1.5)
    assert isinstance(s.kernel, GibbsKernel) and 1 / poly.dim <= s.leading_fraction <= 1
    s.run(draws=30)
    ref = MaxEntropySampler(poly, n_chains=2, seed=8, keep_every=0, workers=1)
    ref.run(draws=70)
    np.testing.assert_array_equal(s.order_parameter_draws(), ref.order_parameter_draws()[:, 40:])
    s2 = MaxEntropySampler(poly, n_chains=2, seed=8, keep_every=0, workers=1)
    assert s2.augment(2, 40, min_fraction=0.0)
    assert isinstance(s2.kernel, AugmentedKernel) and s2.leading_fraction == s.leading_fraction


def test_auto_augment_only_where_there_are_cycle_moves(small):
    from ensembles import max_entropy_slack

    kw = dict(target_rel_mcse=None, max_draws=50, seed=5, workers=1)
    net = self_coupled_fiber(10, seed=1)  # single-contact moves: 'auto' adds nothing
    lam = 2 * threshold(net).lam
    np.testing.assert_array_equal(max_entropy_slack(net, lam, augment="auto", **kw).draws,
                                  max_entropy_slack(net, lam, **kw).draws)
    with pytest.raises(ValueError, match="augment must be 'auto', None or a dict"):
        max_entropy_slack(net, lam, augment="yes", **kw)
