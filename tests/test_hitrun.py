"""Tests of the hit-and-run samplers against exactly known moments."""

from fractions import Fraction
from math import comb, factorial

import numpy as np
import pytest
import scipy.sparse as sp
from scipy import stats

from ensembles.chains.diagnostics import summarize
from ensembles.chains.hitrun import sample_exponential, sample_uniform
from ensembles.chains.kernels import truncated_exponential as _chord_draw
from ensembles.chains.polyhedra import chebyshev_center

Z_TOL = 4.5  # |estimate - exact| < Z_TOL * MCSE
MIN_ESS = 100


def simplex(d: int) -> tuple[sp.csr_array, np.ndarray]:
    """{x >= 0, sum x <= 1}."""
    G = sp.vstack([-sp.eye_array(d), sp.csr_array(np.ones((1, d)))], format="csr")
    return G, np.r_[np.zeros(d), 1.0]


def box(d: int, lo: float = 0.0, hi: float = 1.0) -> tuple[sp.csr_array, np.ndarray]:
    G = sp.vstack([sp.eye_array(d), -sp.eye_array(d)], format="csr")
    return G, np.r_[np.full(d, hi), np.full(d, -lo)]


def orthant(d: int) -> tuple[sp.csr_array, np.ndarray]:
    return sp.csr_array(-sp.eye_array(d)), np.zeros(d)


def check_mean(draws: np.ndarray, exact: float, label: str, min_ess: float = MIN_ESS):
    """Draws (n_chains, n_draws) of a scalar agree with its exact mean."""
    s = summarize(draws)
    z = (s.mean - exact) / s.mcse
    print(f"{label}: mean={s.mean:.5g} exact={exact:.5g} z={z:+.2f} ESS={s.ess:.0f} R={s.rhat:.4f}")
    assert not s.failed
    assert s.ess > min_ess, f"{label}: ESS {s.ess:.0f} <= {min_ess}"
    assert abs(z) < Z_TOL, f"{label}: {s.mean} vs {exact}, {z:.2f} MCSE"
    return s


def check_all_coordinates(
    x: np.ndarray, exact_mean: float, exact_var: float, label: str, pooled_mean: bool = True
):
    """Pooled first and second moments over coordinates, plus each coordinate's mean."""
    d = x.shape[2]
    if pooled_mean:  # constant (and skipped) for draws rescaled to a fixed sum
        check_mean(x.mean(axis=2), exact_mean, f"{label} mean over coords")
    check_mean(((x - exact_mean) ** 2).mean(axis=2), exact_var, f"{label} var over coords")
    for j in range(min(d, 5)):
        check_mean(x[:, :, j], exact_mean, f"{label} x[{j}]", min_ess=MIN_ESS / 2)


# ------------------------------------------------------------------ uniform targets


@pytest.mark.parametrize(
    ("d", "method", "thin"),
    [(2, "coordinate", 2), (2, "random", 2), (10, "coordinate", 10), (10, "random", 30)],
)
def test_simplex_beta_marginals(d, method, thin):
    G, h = simplex(d)
    res = sample_uniform(G, h, None, 4000, 4, method=method, thin=thin, seed=10 + d)
    assert res.draws.shape == (4, 4000, d)
    # marginals Beta(1, d)
    mean, var = 1.0 / (d + 1), d / ((d + 1) ** 2 * (d + 2))
    check_all_coordinates(res.draws, mean, var, f"simplex d={d} {method}")
    assert np.all(res.n_out_of_bounds == 0)
    assert np.all(res.draws >= -1e-12) and np.all(res.draws.sum(axis=2) <= 1 + 1e-12)


def test_simplex_d100_coordinate_and_rates():
    d = 100
    G, h = simplex(d)
    res = sample_uniform(G, h, None, 2000, 4, method="coordinate", thin=d, seed=3)
    mean, var = 1.0 / (d + 1), d / ((d + 1) ** 2 * (d + 2))
    check_all_coordinates(res.draws, mean, var, "simplex d=100 coordinate")
    print(f"d=100 uniform coordinate: {res.steps_per_second:.3g} steps/s")


def test_simplex_d100_random_direction():
    d = 100
    G, h = simplex(d)
    res = sample_uniform(G, h, None, 1000, 4, method="random", thin=3 * d, seed=4)
    x = res.draws
    # random directions mix slowly (~d^2 steps), so only pooled moments are tested here
    check_mean(x.mean(axis=2), 1.0 / (d + 1), "simplex d=100 random: mean over coords")
    check_mean(x[:, :, 0], 1.0 / (d + 1), "simplex d=100 random: x[0]", min_ess=50)
    print(f"d=100 uniform random: {res.steps_per_second:.3g} steps/s")


@pytest.mark.parametrize(("d", "method"), [(3, "coordinate"), (3, "random"), (50, "coordinate")])
def test_box_uniform_marginals(d, method):
    G, h = box(d, -1.0, 3.0)
    thin = d if method == "coordinate" else 3 * d
    res = sample_uniform(G, h, None, 3000, 4, method=method, thin=thin, seed=5)
    check_all_coordinates(res.draws, 1.0, 16.0 / 12.0, f"box d={d} {method}")
    # a uniform marginal: a KS test on thinned pooled draws of one coordinate
    x = res.draws[:, ::10, 0].ravel()
    assert stats.kstest(x, stats.uniform(-1.0, 4.0).cdf).pvalue > 1e-4


def irwin_hall_cut_mean(d: int) -> float:
    """E[x_1] for x uniform on [0, 1]^d cut by sum x <= d/2 (exact, by fractions).

    By the symmetry x -> 1 - x, E[S | S <= d/2] = d/2 - E|S - d/2| with S
    Irwin-Hall, and E|S - a| = 2 int_0^a F(s) ds for a = d/2.
    """
    a = Fraction(d, 2)
    integral = sum(
        (-1) ** k * comb(d, k) * (a - k) ** (d + 1) for k in range(int(a) + 1)
    ) / factorial(d + 1)
    return float((a - 2 * integral) / d)


@pytest.mark.parametrize(("d", "method"), [(2, "coordinate"), (5, "random"), (12, "coordinate")])
def test_box_cut_by_hyperplane(d, method):
    G, h = box(d)
    G = sp.vstack([G, sp.csr_array(np.ones((1, d)))], format="csr")
    h = np.r_[h, d / 2.0]
    thin = d if method == "coordinate" else 3 * d
    res = sample_uniform(G, h, None, 4000, 4, method=method, thin=thin, seed=6)
    exact = irwin_hall_cut_mean(d)
    if d == 2:
        assert exact == pytest.approx(1.0 / 3.0)
    check_mean(res.draws.mean(axis=2), exact, f"cut box d={d} {method}")
    check_mean(res.draws[:, :, -1], exact, f"cut box d={d} {method} x[-1]")


def test_box_cut_through_two_coordinates_d100():
    # [-1, 1]^100 cut by x_0 + x_1 <= 0: (x_0, x_1) uniform on a triangle with
    # centroid (-1/3, -1/3), the other coordinates uniform on [-1, 1]
    d = 100
    G, h = box(d, -1.0, 1.0)
    row = np.zeros((1, d))
    row[0, :2] = 1.0
    G = sp.vstack([G, sp.csr_array(row)], format="csr")
    h = np.r_[h, 0.0]
    res = sample_uniform(G, h, None, 2000, 4, thin=d, seed=7)
    check_mean(res.draws[:, :, 0], -1.0 / 3.0, "cut box d=100 x[0]")
    check_mean(res.draws[:, :, 1], -1.0 / 3.0, "cut box d=100 x[1]")
    check_mean(res.draws[:, :, 2:].mean(axis=2), 0.0, "cut box d=100 rest")


@pytest.mark.slow
@pytest.mark.parametrize("method", ["coordinate", "random"])
def test_simplex_d500(method):
    d = 500
    G, h = simplex(d)
    thin = d if method == "coordinate" else 4 * d
    n = 2000 if method == "coordinate" else 300
    res = sample_uniform(G, h, None, n, 4, method=method, thin=thin, seed=8)
    check_mean(res.draws.mean(axis=2), 1.0 / (d + 1), f"simplex d=500 {method} mean", min_ess=50)
    if method == "coordinate":
        check_mean(res.draws[:, :, 0], 1.0 / (d + 1), "simplex d=500 coordinate x[0]")
    print(f"d=500 uniform {method}: {res.steps_per_second:.3g} steps/s")


# ------------------------------------------------------------------ exponential target


def dirichlet_check(res, d: int, label: str):
    x = res.draws / res.draws.sum(axis=2, keepdims=True)
    check_all_coordinates(x, 1.0 / d, (d - 1) / (d**2 * (d + 1)), label, pooled_mean=False)


@pytest.mark.parametrize(
    ("d", "method", "thin"), [(3, "coordinate", 3), (3, "random", 3), (20, "random", 60)]
)
def test_exponential_cone_rescaled_is_dirichlet(d, method, thin):
    G, h = orthant(d)
    res = sample_exponential(G, h, np.ones(d), None, 4000, 4, method=method, thin=thin, seed=9)
    dirichlet_check(res, d, f"orthant d={d} {method}")
    assert res.n_infinite_chords.sum() > 0  # the cone is unbounded
    # the radial part is Gamma(d, 1)
    check_mean(res.draws.sum(axis=2), float(d), f"orthant d={d} {method} sum")


def test_exponential_cone_d100_coordinate():
    d = 100
    G, h = orthant(d)
    beta = 2.5  # the rescaled law does not depend on the rate
    res = sample_exponential(G, h, np.full(d, beta), None, 2000, 4, thin=d, seed=10)
    dirichlet_check(res, d, "orthant d=100 coordinate")
    print(f"d=100 exponential coordinate: {res.steps_per_second:.3g} steps/s")


def test_exponential_d100_random_rate():
    d = 100
    G, h = orthant(d)
    res = sample_exponential(G, h, np.ones(d), None, 300, 2, method="random", thin=d, seed=11)
    print(f"d=100 exponential random: {res.steps_per_second:.3g} steps/s")
    assert res.draws.shape == (2, 300, d)


def test_exponential_skewed_cone_against_exact_rejection():
    # 2-D cone {0 <= x_1 <= 2 x_0}: the angle of a draw is independent of the
    # scale for the rate c = (1, 0); compare the slice x_0 = 1 with its exact law
    G = sp.csr_array(np.array([[0.0, -1.0], [-2.0, 1.0]]))
    h = np.zeros(2)
    res = sample_exponential(G, h, np.array([1.0, 0.0]), None, 4000, 4, thin=2, seed=12)
    # rescaled to x_0 = 1, x_1 / x_0 is uniform on [0, 2]
    ratio = res.draws[:, :, 1] / res.draws[:, :, 0]
    check_mean(ratio, 1.0, "skewed cone ratio")
    check_mean(res.draws[:, :, 0], 2.0, "skewed cone x0 ~ Gamma(2)")


@pytest.mark.slow
def test_exponential_cone_d500():
    d = 500
    G, h = orthant(d)
    for method, thin, n in [("coordinate", d, 2000), ("random", 2 * d, 200)]:
        res = sample_exponential(G, h, np.ones(d), None, n, 4, method=method, thin=thin, seed=13)
        print(f"d=500 exponential {method}: {res.steps_per_second:.3g} steps/s")
        if method == "coordinate":
            dirichlet_check(res, d, "orthant d=500 coordinate")


@pytest.mark.parametrize(
    ("lo", "hi", "rate"),
    [
        (0.0, 1.0, 0.0),
        (0.0, 1.0, 1e-14),
        (-1.0, 2.0, 3.0),
        (0.0, np.inf, 2.0),
        (-np.inf, 0.5, -4.0),
        (0.0, 1.0, 1e6),
        (-2.0, 1.0, -1e300),
        (0.0, 1.0, 1e-8),
    ],
)
def test_chord_draw_inverse_cdf(lo, hi, rate):
    u = (np.arange(2000) + 0.5) / 2000
    t = np.array([_chord_draw(lo, hi, rate, ui, 1e-12)[0] for ui in u])
    assert np.all((t >= lo) & (t <= hi)) and np.all(np.isfinite(t))
    assert np.all(np.diff(t) >= 0)  # an inverse CDF is monotone
    # exact CDF of exp(-rate t) truncated to [lo, hi], evaluated stably
    k = abs(rate)
    if rate == 0.0 or k * (hi - lo) <= 1e-12:
        cdf = (t - lo) / (hi - lo)
    elif rate > 0:
        cdf = np.expm1(-k * (t - lo)) / np.expm1(-k * (hi - lo))
    else:
        cdf = np.expm1(-k * (hi - t)) / np.expm1(-k * (hi - lo))
        cdf = 1.0 - cdf
    if k < 1e100:
        np.testing.assert_allclose(cdf, u, atol=1e-9)
    else:  # all the mass at the end point
        np.testing.assert_allclose(t, lo if rate > 0 else hi)


def test_chord_draw_reports_bad_chords():
    assert _chord_draw(0.0, np.inf, 0.0, 0.3, 1e-12)[1] == 1  # uniform, unbounded
    assert _chord_draw(0.0, np.inf, -1.0, 0.3, 1e-12)[1] == 2  # density grows
    assert _chord_draw(-np.inf, 0.0, 1.0, 0.3, 1e-12)[1] == 2


# ------------------------------------------------------------------ options and bookkeeping


def test_rounding_matrix_on_a_thin_box():
    # a long thin box is hard for coordinate moves after a rotation; its own shape
    # matrix L = rot diag(widths) makes it the unit box again
    d = 4
    rot, _ = np.linalg.qr(np.random.default_rng(0).standard_normal((d, d)))
    widths = np.array([100.0, 1.0, 1.0, 0.1])
    Gb, hb = box(d, -1.0, 1.0)
    # x = rot diag(widths) z with z in the box: G_b diag(1/w) rot^T x <= h_b
    G = sp.csr_array(Gb @ (np.diag(1.0 / widths) @ rot.T))
    kw = dict(n_draws=2000, n_chains=4, thin=d, seed=14)
    plain = sample_uniform(G, hb, None, **kw)
    L = rot * widths
    rounded = sample_uniform(G, hb, None, rounding=L, **kw)
    assert plain.rounding is None and np.array_equal(rounded.rounding, L)
    z = rounded.draws @ (rot / widths)  # back to the unit box, z = diag(1/w) rot^T x
    for j in range(d):
        check_mean(z[:, :, j], 0.0, f"rounded thin box z[{j}]")
        check_mean(z[:, :, j] ** 2, 1.0 / 3.0, f"rounded thin box z[{j}]^2")
    ess_plain = summarize((plain.draws @ (rot / widths))[:, :, 0]).ess
    ess_round = summarize(z[:, :, 0]).ess
    print(f"thin box: ESS of z[0] plain {ess_plain:.0f}, rounded {ess_round:.0f}")
    assert ess_round > 2.0 * ess_plain


def test_rounding_with_exponential_cone():
    d = 5
    G, h = orthant(d)
    L = np.linalg.cholesky(np.eye(d) + 0.5)  # any non-singular map keeps the law
    res = sample_exponential(G, h, np.ones(d), np.full(d, 0.5), 3000, 4, thin=d, seed=15,
                             rounding=L)
    dirichlet_check(res, d, "orthant d=5 rounded")


def test_thinning_keeps_every_kth_step():
    G, h = simplex(4)
    full = sample_uniform(G, h, None, 60, 2, thin=1, seed=16)
    thin = sample_uniform(G, h, None, 12, 2, thin=5, seed=16, block_size=5)
    np.testing.assert_array_equal(thin.draws, full.draws[:, 4::5])
    assert np.all(thin.n_steps == 60)
    burned = sample_uniform(G, h, None, 10, 2, thin=5, burn=2, seed=16)
    np.testing.assert_array_equal(burned.draws, full.draws[:, 14::5][:, :10])


def test_seeding_is_deterministic():
    G, h = simplex(6)
    for method in ("coordinate", "random"):
        a = sample_uniform(G, h, None, 50, 3, method=method, seed=17)
        b = sample_uniform(G, h, None, 50, 3, method=method, seed=17)
        c = sample_uniform(G, h, None, 50, 3, method=method, seed=18)
        np.testing.assert_array_equal(a.draws, b.draws)
        assert not np.array_equal(a.draws, c.draws)
        assert not np.array_equal(a.draws[0], a.draws[1])  # chains differ
        more = sample_uniform(G, h, None, 50, 5, method=method, seed=17)
        np.testing.assert_array_equal(more.draws[:3], a.draws)  # worker-count free
    ss = a.seed_sequences
    assert len(ss) == 3 and ss[1].spawn_key == (1,)
    np.random.seed(0)  # noqa: NPY002 -- the legacy global state must not matter
    d1 = sample_uniform(G, h, None, 20, 1, seed=19).draws
    np.random.seed(1)  # noqa: NPY002
    np.testing.assert_array_equal(d1, sample_uniform(G, h, None, 20, 1, seed=19).draws)


def test_per_chain_starts_and_seed_record():
    G, h = simplex(3)
    x0 = np.array([[0.1, 0.1, 0.1], [0.2, 0.3, 0.1]])
    res = sample_uniform(G, h, x0, 5, 2, seed=None)
    again = sample_uniform(G, h, x0, 5, 2, seed=res.seed_entropy)
    np.testing.assert_array_equal(res.draws, again.draws)
    assert res.x_last.shape == (2, 3)
    with pytest.raises(ValueError, match=r"x0 \(chain 1\) is not strictly inside P: row 3"):
        sample_uniform(G, h, np.array([[0.1, 0.1, 0.1], [0.5, 0.5, 0.1]]), 5, 2)


def test_functionals_match_draws():
    d = 5
    G, h = simplex(d)
    F = np.arange(2 * d, dtype=float).reshape(2, d)
    kw = dict(n_draws=100, n_chains=2, seed=20, rounding=np.eye(d) + 0.1)
    full = sample_uniform(G, h, None, **kw)
    lin = sample_uniform(G, h, None, functional=F, **kw)
    one = sample_uniform(G, h, None, functional=F[1], **kw)
    cb = sample_uniform(G, h, None, functional=lambda X: X.sum(axis=1), block_size=7, **kw)
    np.testing.assert_allclose(lin.draws, full.draws @ F.T, atol=1e-12)
    np.testing.assert_allclose(one.draws, full.draws @ F[1], atol=1e-12)
    np.testing.assert_allclose(cb.draws, full.draws.sum(axis=2), atol=1e-12)
    assert one.summary().n_draws == 100 and full.summary(2).n_chains == 2


def test_out_of_bounds_start_is_counted_and_repaired():
    # start deliberately outside by 1e-6 (allowed by a negative interior_tol)
    G, h = box(2)
    x0 = np.array([-1e-6, 0.5])
    res = sample_uniform(G, h, x0, 200, 1, thin=2, seed=21, interior_tol=-1e-3)
    assert res.n_out_of_bounds[0] >= 1
    assert res.min_slack[0] < -1e-7
    # once x[0] has moved the chain is back inside and stays there
    assert np.all(res.draws[0, 5:] >= 0.0) and np.all(res.draws[0, 5:] <= 1.0)
    clean = sample_uniform(G, h, None, 200, 1, seed=21)
    assert clean.n_out_of_bounds[0] == 0 and clean.min_slack[0] >= 0.0


def test_slack_refresh_keeps_drift_small():
    G, h = simplex(30)
    res = sample_uniform(G, h, None, 2000, 2, method="random", thin=10, seed=22, refresh_every=50)
    assert np.all(res.max_drift < 1e-12) and np.all(res.max_drift > 0.0)
    assert np.all(res.n_out_of_bounds == 0)
    assert np.all(res.mean_chord > 0.0) and res.seconds > 0.0


# ------------------------------------------------------------------ start point and errors


def test_chebyshev_center():
    G, h = box(3, 0.0, 2.0)
    cc = chebyshev_center(G, h)
    np.testing.assert_allclose(cc.center, 1.0, atol=1e-9)
    assert cc.radius == pytest.approx(1.0) and not cc.capped
    G, h = simplex(2)
    cc = chebyshev_center(G, h)
    assert cc.radius == pytest.approx(1.0 / (2.0 + np.sqrt(2.0)))
    cone = chebyshev_center(*orthant(3), max_radius=0.5)
    assert cone.capped and cone.radius == pytest.approx(0.5)
    assert np.all(cone.center >= 0.5 - 1e-9)


def test_chebyshev_center_errors():
    G, h = box(2)
    with pytest.raises(ValueError, match="empty"):
        chebyshev_center(G, np.r_[h[:2], -2.0, -2.0])  # x <= 1 and x >= 2
    with pytest.raises(ValueError, match=r"not full-dimensional: rows \[0, 2\]"):
        chebyshev_center(G, np.array([0.0, 1.0, 0.0, 0.0]))  # x_0 = 0
    with pytest.raises(ValueError, match="too thin"):
        chebyshev_center(G, np.array([1e-7, 1.0, 0.0, 0.0]), min_radius=1e-6)


def test_bad_inputs_raise_named_errors():
    G, h = simplex(3)
    x0 = np.full(3, 0.2)
    with pytest.raises(ValueError, match="row 3"):
        sample_uniform(G, h, np.full(3, 0.4), 10)  # sum 1.2 > 1
    with pytest.raises(ValueError, match="row 1"):
        sample_uniform(G, h, np.array([0.2, 0.0, 0.2]), 10)  # on the facet x_1 = 0
    with pytest.raises(ValueError, match="n_draws"):
        sample_uniform(G, h, x0, 0)
    with pytest.raises(ValueError, match="thin"):
        sample_uniform(G, h, x0, 10, thin=0)
    with pytest.raises(ValueError, match="n_chains"):
        sample_uniform(G, h, x0, 10, n_chains=0)
    with pytest.raises(ValueError, match="x0 must have shape"):
        sample_uniform(G, h, np.full(4, 0.1), 10)
    with pytest.raises(ValueError, match="x0 has non-finite"):
        sample_uniform(G, h, np.array([0.2, np.nan, 0.2]), 10)
    with pytest.raises(ValueError, match="h must have shape"):
        sample_uniform(G, h[:3], x0, 10)
    with pytest.raises(ValueError, match="h has non-finite"):
        sample_uniform(G, np.r_[h[:3], np.inf], x0, 10)
    Gbad = G.copy()
    Gbad.data[0] = np.nan
    with pytest.raises(ValueError, match="G has non-finite"):
        sample_uniform(Gbad, h, x0, 10)
    with pytest.raises(ValueError, match="method"):
        sample_uniform(G, h, x0, 10, method="gibbs")
    with pytest.raises(ValueError, match="rounding"):
        sample_uniform(G, h, x0, 10, rounding="qr")
    with pytest.raises(ValueError, match="c must have shape"):
        sample_exponential(G, h, np.ones(2), x0, 10)
    with pytest.raises(ValueError, match="unbounded"):
        sample_uniform(*orthant(3), np.ones(3), 10)
    with pytest.raises(ValueError, match="not integrable"):
        sample_exponential(*orthant(3), np.array([1.0, -1.0, 1.0]), np.ones(3), 10)
    with pytest.raises(ValueError, match="seed must be None"):
        sample_uniform(G, h, x0, 10, seed=np.random.RandomState(0))  # the seed rule's


def test_unbounded_chord_caught_while_sampling():
    # zero rate along an unbounded coordinate: only the kernel sees it
    G, h = orthant(2)
    with pytest.raises(ValueError, match="not integrable along a sampled chord"):
        sample_exponential(G, h, np.array([1.0, 0.0]), np.ones(2), 100, 1, seed=0)
    with pytest.raises(ValueError, match="unbounded chord"):
        sample_uniform(G, h, np.ones(2), 100, 1, seed=0, check=False)


def test_child_seed_ignores_earlier_spawns():
    from polycone.seeds import child_seed, root_seed

    a = root_seed(123)
    b = root_seed(123)
    b.spawn(5)  # earlier spawns of the caller's sequence must not shift children
    state = [child_seed(r, k).generate_state(4) for r, k in ((a, 3), (b, 3), (a, 4))]
    assert np.array_equal(state[0], state[1])
    assert not np.array_equal(state[0], state[2])
