"""Supercritical states by LP: max slack and random extreme rays.

Cross-checks against exact enumeration by pycddlib (test-only dependency) on small cones,
against mean-field theory on long fibers, and stiff cases at both ends of epsilon.

Tolerances: LP rays (stored as verified, float64) match cdd's rays (both at
``<T> = 1``) to ``RAY_RTOL = 1e-8`` of ``max(T)``; slack values from the LP match exact
vertex enumeration to ``SLACK_RTOL = 1e-7`` (HiGHS feasibility tolerance 1e-10 on rows
with O(1) tensions, summed over ~10 contacts).
"""

import math

import numpy as np
import pytest

from polycone import LPError, self_coupled_fiber, tension_cone, threshold, yarn
from polycone.edges import EdgeSample, random_edges
from polycone.extremality import edge_rank
from polycone.maxslack import MaxSlackLP, max_slack, slack_bound
from polycone.theory import max_slack_curve

cdd = pytest.importorskip("cdd")

RAY_RTOL = 1e-8
SLACK_RTOL = 1e-7


def _cdd_generators(rows_eq: np.ndarray, rows_ineq: np.ndarray, b_eq: np.ndarray,
                    b_ineq: np.ndarray) -> np.ndarray:
    """Generators of ``{x : b_eq + A_eq x = 0, b_ineq + A_ineq x >= 0}`` (cdd rows)."""
    arr = np.vstack([np.column_stack([b_eq, rows_eq]), np.column_stack([b_ineq, rows_ineq])])
    mat = cdd.matrix_from_array(arr.tolist(), lin_set=set(range(rows_eq.shape[0])),
                                rep_type=cdd.RepType.INEQUALITY)
    gen = cdd.copy_generators(cdd.polyhedron_from_matrix(mat))
    assert not gen.lin_set  # the cone is pointed, the slice bounded
    return np.array(gen.array, dtype=float)


def cdd_rays(cone, lam: float) -> np.ndarray:
    """All extreme rays of the cone at ``lam``, exactly enumerated, at ``<T> = 1``."""
    free = np.flatnonzero(~cone.forced_zeros(lam))
    E, D, M = (x[:, free].toarray() for x in (cone.E, cone.D, cone.M))
    ineq = np.vstack([np.eye(free.size), lam * M - D, lam * M + D])
    G = _cdd_generators(E, ineq, np.zeros(E.shape[0]), np.zeros(ineq.shape[0]))
    assert np.all(G[:, 0] == 0)  # rays only (the apex 0 is implicit)
    R = np.zeros((G.shape[0], cone.n_elements))
    R[:, free] = G[:, 1:]
    return R / R.mean(axis=1, keepdims=True)


def cdd_max_slack(cone, lam: float) -> float:
    """Largest ``N<S>/<T>`` over the vertices of the lifted polytope
    ``{(T, S): T in cone, sum T = n_el, 0 <= S_c <= lam M_c T -+ D_c T}``."""
    free = np.flatnonzero(~cone.forced_zeros(lam))
    nf, nc = free.size, cone.n_contacts
    E, D, M = (x[:, free].toarray() for x in (cone.E, cone.D, cone.M))
    eye_c = np.eye(nc)
    eq = np.vstack([np.hstack([E, np.zeros((nc, nc))]), np.hstack([np.ones(nf), np.zeros(nc)])])
    ineq = np.vstack([
        np.hstack([np.eye(nf), np.zeros((nf, nc))]),
        np.hstack([np.zeros((nc, nf)), eye_c]),
        np.hstack([lam * M - D, -eye_c]),
        np.hstack([lam * M + D, -eye_c]),
    ])
    b_eq = np.concatenate([np.zeros(nc), [-cone.n_elements]])
    G = _cdd_generators(eq, ineq, b_eq, np.zeros(ineq.shape[0]))
    assert np.all(G[:, 0] == 1)  # vertices only: the slice is bounded
    total = G[:, 1 + nf:].sum(axis=1).max()
    return cone.net.N_mean * total / (2 * nc)


SMALL = [
    ("self_coupled N=8", lambda: self_coupled_fiber(8, seed=4)),
    ("self_coupled N=12 sigma=0.3", lambda: self_coupled_fiber(12, sigma=0.3, seed=2)),
    ("self_coupled N=14", lambda: self_coupled_fiber(14, seed=3)),
    ("yarn N=4 m=4 r=1", lambda: yarn(4, 4, 1, seed=3)),
]


def _locked(make):
    net = make()
    th = threshold(net)
    assert th.status == "locked", net.identity()
    return net, th.lam


@pytest.mark.parametrize("name,make", SMALL, ids=[s[0] for s in SMALL])
@pytest.mark.parametrize("eps", [0.01, 0.5, 5.0])
@pytest.mark.parametrize("start", ["warm", "ipm"])
def test_random_edges_are_exact_extreme_rays(name, make, eps, start):
    """Every returned edge is one of cdd's exactly enumerated rays, from either start."""
    net, lam_c = _locked(make)
    lam = (1 + eps) * lam_c
    cone = tension_cone(net)
    exact = cdd_rays(cone, lam)
    r = random_edges(net, lam, 150, seed=7, start=start)
    assert r.n_failed == 0 and r.start == start
    assert np.all(r.residual <= 1e-9)
    found = r.tensions.astype(float)
    scale = exact.max(axis=1)
    dist = np.abs(found[:, None, :] - exact[None, :, :]).max(axis=2) / scale[None, :]
    match = dist.argmin(axis=1)
    # every LP ray is one of the exact rays, and distinct LP rays are distinct exact rays
    assert np.all(dist[np.arange(len(found)), match] <= RAY_RTOL), dist.min(axis=1).max()
    assert len(set(match.tolist())) == r.n_distinct <= len(exact)
    # the per-draw slack is that of the matching exact ray
    exact_slack = np.array([cone.order_parameter(x, lam) for x in exact])
    assert np.allclose(r.order_parameter, exact_slack[match[r.ray]], rtol=1e-5, atol=1e-9)


@pytest.mark.parametrize("name,make", SMALL, ids=[s[0] for s in SMALL])
@pytest.mark.parametrize("eps", [1e-3, 0.5, 5.0, 100.0])
def test_max_slack_equals_exact_vertex_enumeration(name, make, eps):
    """The LP optimum is the best vertex of the lifted polytope (T, S). It is at least
    the best extreme ray's slack, and can be strictly more: sum_c S_c is concave in T,
    so its maximum may lie inside a face (where some D_c T = 0), not at a ray."""
    net, lam_c = _locked(make)
    lam = (1 + eps) * lam_c
    cone = tension_cone(net)
    r = max_slack(net, lam)
    assert r.check.ok and r.max_residual <= 1e-9
    assert abs(r.T.mean() - 1) <= 1e-12 and r.mean_error <= 1e-9
    exact = cdd_max_slack(cone, lam)
    assert abs(r.order_parameter - exact) <= SLACK_RTOL * max(exact, 1.0)
    assert abs(r.lp_order_parameter - r.order_parameter) <= SLACK_RTOL * max(exact, 1.0)
    ray_best = max(cone.order_parameter(x, lam) for x in cdd_rays(cone, lam))
    assert r.order_parameter >= ray_best - SLACK_RTOL * max(exact, 1.0)
    assert r.order_parameter <= r.bound * (1 + 1e-12)


def test_max_slack_can_beat_every_extreme_ray():
    """A case where the optimum is not at an extreme ray (cf. the test above)."""
    net, lam_c = _locked(SMALL[2][1])
    lam = 1.5 * lam_c
    cone = tension_cone(net)
    ray_best = max(cone.order_parameter(x, lam) for x in cdd_rays(cone, lam))
    assert max_slack(net, lam).order_parameter > 1.5 * ray_best


#: ``polycone.theory.max_slack_curve(1.0)`` (30 s to recompute on a loaded machine)
MF_AT_EPS1 = 5.099798


@pytest.mark.slow
def test_mean_field_reference_value():
    assert float(max_slack_curve(1.0)) == pytest.approx(MF_AT_EPS1, abs=1e-5)


def test_max_slack_near_mean_field_at_moderate_epsilon():
    """N = 500: N<S>/<T> at epsilon = 1 (own Lambda_c) is the mean-field 5.100 to 10%
    per sample and 3% on average over 3 samples (measured: 4.79, 5.50, 5.26)."""
    ref = MF_AT_EPS1
    vals = []
    for seed in range(3):
        net = self_coupled_fiber(500, seed=seed)
        lam_c = threshold(net).lam
        vals.append(max_slack(net, 2 * lam_c).order_parameter)
    ratio = np.array(vals) / ref
    assert np.all(np.abs(ratio - 1) < 0.10), ratio
    assert abs(ratio.mean() - 1) < 0.03, ratio


def test_slack_bound_at_large_lambda():
    """At epsilon = 1e6 every cap is loose: the LP piles tension on elements over-wrapped
    at both ends, beating the mean-field asymptote Lambda, within 2 Lambda (N+1)/N."""
    N = 500
    net = self_coupled_fiber(N, seed=1)
    lam = (1 + 1e6) * threshold(net).lam
    Lam = N * lam / 2
    cone = tension_cone(net)
    # some element is over-wrapped at both its contacts (so the bound is 2 Lambda (N+1)/N)
    assert np.asarray(cone.M.sum(axis=0)).max() == pytest.approx(1.0)
    assert slack_bound(cone, lam) == pytest.approx(2 * Lam * (N + 1) / N, rel=1e-12)
    r = max_slack(net, lam)
    assert r.check.ok
    assert 1.5 * Lam < r.order_parameter <= r.bound
    assert r.order_parameter / Lam == pytest.approx(1.8370, abs=1e-3)  # measured: 6.89928e6


def test_sweep_warm_equals_cold():
    net = self_coupled_fiber(200, sigma=0.2, seed=5)
    lam_c = threshold(net).lam
    lams = [(1 + e) * lam_c for e in (1e-4, 1e-2, 1.0, 1e2)]
    warm = MaxSlackLP(net).sweep(lams, warm=True)
    cold = [max_slack(net, lam) for lam in lams]
    for a, b in zip(warm, cold, strict=True):
        assert a.order_parameter == pytest.approx(b.order_parameter, rel=1e-8)
        assert a.check.ok and b.check.ok
    ops = [a.order_parameter for a in warm]
    assert ops == sorted(ops)  # monotone in lam


@pytest.mark.parametrize("net_fn,sigma", [
    (lambda s: self_coupled_fiber(1000, sigma=s, seed=11), 0.5),
    (lambda s: yarn(32, 6, 2, sigma=s, seed=12), 0.5),
    (lambda s: yarn(16, 6, 2, sigma=s, seed=13, symmetrized=True), 0.0),
])
@pytest.mark.parametrize("eps", [1e-6, 1e6])
def test_stiff_ends_solve_and_check(net_fn, sigma, eps):
    net = net_fn(sigma)
    lam_c = threshold(net).lam
    r = max_slack(net, (1 + eps) * lam_c)
    assert r.check.ok and r.max_residual <= 1e-9, r.check.worst
    assert r.mean_error <= 1e-9
    assert 0 < r.order_parameter <= r.bound
    assert abs(r.lp_order_parameter - r.order_parameter) <= 1e-7 * max(r.order_parameter, 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("sigma", [0.0, 0.5])
@pytest.mark.parametrize("eps", [1e-6, 1e6])
def test_stiff_self_coupled_N4000(sigma, eps):
    net = self_coupled_fiber(4000, sigma=sigma, seed=3)
    lam_c = threshold(net).lam
    r = max_slack(net, (1 + eps) * lam_c)
    assert r.check.ok and r.max_residual <= 1e-9, r.check.worst
    assert r.mean_error <= 1e-9


def test_below_threshold_raises_naming_network():
    net = self_coupled_fiber(40, seed=2)
    lam_c = threshold(net).lam
    with pytest.raises(LPError, match="self_coupled_fiber") as exc:
        max_slack(net, 0.9 * lam_c)
    assert "infeasible" in str(exc.value).lower()
    with pytest.raises(LPError, match="N=40"):
        random_edges(net, 0.9 * lam_c, 2, seed=0)


def test_warm_and_cold_find_the_same_rays():
    net = yarn(8, 6, 2, sigma=0.3, seed=5)
    lam = 1.2 * threshold(net).lam
    w = random_edges(net, lam, 40, seed=3, start="warm")
    c = random_edges(net, lam, 40, seed=3, start="cold")
    i = random_edges(net, lam, 40, seed=3, start="ipm")
    assert w.n_failed == c.n_failed == i.n_failed == 0
    for other in (c, i):
        np.testing.assert_array_equal(w.ray, other.ray)
        np.testing.assert_allclose(w.order_parameter, other.order_parameter, rtol=1e-7)
    assert w.n_distinct == c.n_distinct > 5
    assert (w.warm, c.warm, i.warm) == (True, False, True)
    assert np.all(i.start_time > 0) and np.all(w.start_time == 0)


@pytest.mark.parametrize("eps", [0.01, 1.0, 100.0])
def test_interior_point_start_draws_the_same_rays_on_a_yarn(eps):
    """At a size where 'auto' takes the interior-point start (yarn N = 64, 780
    elements; not at eps = 100, where no cap binds), it draws the warm start's rays
    draw by draw (same costs, same LP optimum), every one verified, in far fewer
    simplex pivots."""
    from polycone.edges import AUTO_IPM_ELEMENTS

    net = yarn(64, 6, 2, seed=3)
    lam = (1 + eps) * threshold(net).lam
    cone = tension_cone(net)
    assert np.sum(~cone.forced_zeros(lam)) >= AUTO_IPM_ELEMENTS
    w = random_edges(cone, lam, 12, seed=5, start="warm", keep_tensions=False)
    a = random_edges(cone, lam, 12, seed=5, keep_tensions=False)
    assert a.start == ("ipm" if eps < 100 else "warm") and a.record()["start"] == a.start
    assert w.n_failed == a.n_failed == 0
    np.testing.assert_array_equal(w.ray, a.ray)
    np.testing.assert_allclose(a.order_parameter, w.order_parameter, rtol=1e-9)
    if a.start == "ipm":
        assert np.median(a.iterations[1:]) < 0.5 * np.median(w.iterations[1:])
    # at eps = 100 no cap binds (lam xi > 2): 'auto' keeps the warm restart


def test_bad_start_name():
    net = self_coupled_fiber(12, seed=2)
    lam = 1.5 * threshold(net).lam
    with pytest.raises(ValueError, match=r"start must be one of \('auto', 'ipm', 'warm', 'cold'\)"):
        random_edges(net, lam, 2, start="hot")
    with pytest.raises(TypeError):
        random_edges(net, lam, 2, 0)  # options are keyword-only after the data


def test_warm_restart_without_refactoring_is_a_parameter():
    """``refactor=False`` (warm draws continue from HiGHS's own state, for benchmarks)
    is an argument, not a module switch: the default run is untouched by it."""
    net = yarn(8, 6, 2, sigma=0.3, seed=5)
    lam = 1.2 * threshold(net).lam
    first = random_edges(net, lam, 20, seed=3)
    old = random_edges(net, lam, 20, seed=3, refactor=False)
    again = random_edges(net, lam, 20, seed=3, refactor=True)
    assert old.n_failed == 0 and old.n_distinct > 3
    np.testing.assert_allclose(old.order_parameter, first.order_parameter, rtol=1e-7)
    for k in ("order_parameter", "ray", "iterations", "extreme"):
        np.testing.assert_array_equal(getattr(again, k), getattr(first, k), err_msg=k)


def test_objective_callable_and_dedup():
    net = self_coupled_fiber(12, seed=2)
    lam = 1.5 * threshold(net).lam
    fixed_cost = np.random.default_rng(0).standard_normal(net.n_elements)

    def same(rng, n):
        return fixed_cost

    r = random_edges(net, lam, 5, seed=0, objective=same)
    assert r.n_distinct == 1 and r.n == 5 and np.all(r.ray == 0)
    assert r.objective == "same" and r.tensions.shape == (1, net.n_elements)
    with pytest.raises(ValueError, match="gaussian"):
        random_edges(net, lam, 2, objective="uniform")


def test_edge_rank_rejects_non_extreme_points():
    net = self_coupled_fiber(12, seed=2)
    lam = 1.5 * threshold(net).lam
    cone = tension_cone(net)
    rays = cdd_rays(cone, lam)
    for x in rays:
        rank, n_s, _ = edge_rank(cone, x, lam)
        assert rank == n_s - 1
    mid = 0.5 * (rays[0] + rays[1])
    rank, n_s, _ = edge_rank(cone, mid, lam)
    assert rank < n_s - 1


def test_failed_draws_are_not_averaged():
    s = EdgeSample(lam=1.0, order_parameter=np.array([1.0, 3.0, 100.0]), ray=np.array([0, 1, 2]),
                   extreme=np.array([True, True, False]), residual=np.zeros(3),
                   iterations=np.zeros(3, int), support=np.ones(3, int),
                   solve_time=np.ones(3), mean_error=np.zeros(3), tensions=None,
                   seconds=1.0, solve_seconds=1.0, warm=True, objective="gaussian",
                   network="x")
    assert s.n_failed == 1 and s.n_distinct == 3
    assert s.mean == 2.0 and s.se == pytest.approx(math.sqrt(2) / math.sqrt(2))


def _inject(monkeypatch, lp_class, draws):
    """Make ``SliceLP.solve_checked`` return ``draws[k] = (T, check)`` on its k-th call
    (k >= 1; call 0 is solved for real), as a failed polish or a degenerate optimum would."""
    real = lp_class.solve_checked
    calls = {"k": 0}

    def fake(self, *args, **kwargs):
        out = real(self, *args, **kwargs)
        k = calls["k"]
        calls["k"] += 1
        if k in draws:
            T, chk = draws[k]
            return T.copy(), T.copy(), chk, out[3], 0
        return out

    monkeypatch.setattr(lp_class, "solve_checked", fake)


def _two_face_midpoint(cone, lam):
    """The midpoint of two exact rays that span a 2-face: on the cone, not extreme, and
    its active constraints have rank exactly ``n_support - 2``."""
    rays = cdd_rays(cone, lam)
    for i in range(len(rays)):
        for j in range(i + 1, len(rays)):
            mid = 0.5 * (rays[i] + rays[j])
            rank, n_s, _ = edge_rank(cone, mid, lam)
            if rank == n_s - 2:
                return mid
    raise AssertionError("no 2-face found")


def test_random_edges_rejects_a_point_on_a_two_face(monkeypatch):
    """A draw on a 2-face (rank n_support - 2) is not an extreme ray: a weakened
    extremality test (rank >= n_support - 2) would count it."""
    from polycone.slicelp import SliceLP

    net = self_coupled_fiber(12, seed=2)
    lam = 1.5 * threshold(net).lam
    cone = tension_cone(net)
    mid = _two_face_midpoint(cone, lam)
    chk = cone.check(mid, lam)
    assert chk.ok  # feasible: only the rank condition can reject it
    _inject(monkeypatch, SliceLP, {1: (mid, chk)})
    r = random_edges(net, lam, 3, seed=0)
    assert not r.extreme[1] and r.n_failed == 1
    assert r.extreme[0] and r.extreme[2]


def test_random_edges_rejects_a_draw_that_fails_the_cone_check(monkeypatch):
    """An exact extreme ray whose check failed (e.g. a polish that did not help) is
    counted failed: dropping the cone check from the verdict would count it."""
    from polycone.slicelp import SliceLP

    net = self_coupled_fiber(12, seed=2)
    lam = 1.5 * threshold(net).lam
    cone = tension_cone(net)
    ray = cdd_rays(cone, lam)[0]
    rank, n_s, _ = edge_rank(cone, ray, lam)
    assert rank == n_s - 1  # extreme: only the check can reject it
    bad = cone.check(ray, 0.5 * lam)  # a failing check, as solve_checked reports one
    assert not bad.ok
    _inject(monkeypatch, SliceLP, {1: (ray, bad)})
    r = random_edges(net, lam, 3, seed=0)
    assert not r.extreme[1] and r.n_failed == 1


def test_records_use_the_shared_vocabulary():
    from polycone import max_slack, random_edges, self_coupled_fiber, threshold

    net = self_coupled_fiber(40, seed=5)
    lam = 2 * threshold(net).lam
    ms = max_slack(net, lam)
    r = ms.record()
    assert r["order_parameter"] == ms.order_parameter and r["order_parameter_se"] == 0.0
    assert r["lam"] == lam and r["seconds"] == ms.seconds
    ed = random_edges(net, lam, 12, seed=3)
    e = ed.record()
    ok = ed.order_parameter[ed.extreme]
    assert e["n_edges"] == ok.size and e["order_parameter"] == pytest.approx(ok.mean())
    assert e["order_parameter_se"] == pytest.approx(ok.std(ddof=1) / np.sqrt(ok.size))
    assert e["order_parameter"] <= ms.order_parameter + 1e-9  # no edge beats the max-slack optimum


def test_kept_tensions_are_the_verified_rays():
    """Each kept ray passes the cone check and the dense extremality test again (rank
    ``n_support - 1``), as it did when drawn: no rounding on the way into the result."""
    net = yarn(16, 6, 2, seed=1)
    lam = 2 * threshold(net).lam
    cone = tension_cone(net)
    ed = random_edges(net, lam, 8, seed=0)
    assert ed.tensions.dtype == np.float64 and ed.extreme.all()
    for T in ed.tensions:
        rank, n_support, _ = edge_rank(cone, T, lam)
        assert rank == n_support - 1 and cone.check(T, lam).ok


def test_edge_sample_is_a_result_and_slack_is_deprecated():
    from polycone.results import Result
    from polycone.vocabulary import unknown_columns

    net = self_coupled_fiber(40, seed=5)
    ed = random_edges(net, 2 * threshold(net).lam, 6, seed=3)
    assert isinstance(ed, Result)
    assert ed.status == "verified" and ed.success and ed.message == ed.MESSAGES["verified"]
    rec = ed.record()
    assert list(rec)[:4] == ["status", "success", "seconds", "n_solves"]
    assert rec["n_solves"] == 6 and rec["seconds"] == ed.seconds and not unknown_columns(rec)
    with pytest.warns(DeprecationWarning, match="order_parameter"):
        assert ed.slack is ed.order_parameter
    # a failed draw makes it partial, all failed makes it failed
    import dataclasses

    some = dataclasses.replace(ed, extreme=np.array([True] * 5 + [False]))
    assert some.status == "partial" and some.success and some.n_failed == 1
    assert some.record()["n_edges"] == 5
    none = dataclasses.replace(ed, extreme=np.zeros(6, dtype=bool))
    assert none.status == "failed" and not none.success


# --- cost laws and the basis certificate ------------------------------------------------


def _exact_law(R: np.ndarray, law: str, m: int, seed: int) -> np.ndarray:
    """Probability of each exact ray (rows of ``R``, at ``<T> = 1``) under the cost law,
    by Monte Carlo over ``m`` cost vectors with direct enumeration: the ray minimizing
    ``c . r / sum(r)``, no LP involved."""
    rng = np.random.default_rng(seed)
    counts = np.zeros(len(R))
    for _ in range(m // 50_000):
        C = (rng.standard_normal((50_000, R.shape[1])) if law == "gaussian"
             else rng.standard_exponential((50_000, R.shape[1])))
        counts += np.bincount(np.argmin(C @ R.T, axis=1), minlength=len(R))
    return counts / counts.sum()


def _lp_law(net, lam, law: str, n: int, exact: np.ndarray) -> np.ndarray:
    """Frequency of each exact ray among ``n`` LP draws (LP rays matched to cdd's)."""
    r = random_edges(net, lam, n, seed=11, objective=law, keep_tensions=True)
    assert r.n_failed == 0 and r.objective == law and r.record()["objective"] == law
    found = r.tensions.astype(float)
    dist = np.abs(found[:, None, :] - exact[None, :, :]).max(axis=2) / exact.max(axis=1)
    match = dist.argmin(axis=1)
    assert np.all(dist[np.arange(len(found)), match] <= RAY_RTOL)
    return np.bincount(match[r.ray], minlength=len(exact)) / n


@pytest.mark.parametrize("make,n", [(lambda: self_coupled_fiber(8, seed=4), 4000),
                                    (lambda: self_coupled_fiber(14, seed=3), 3000)],
                         ids=["self_coupled N=8", "self_coupled N=14"])
def test_ray_frequencies_follow_the_cost_law(make, n):
    """Each ray is drawn with the cost law's measure of its normal cone: LP frequencies
    match an LP-free Monte Carlo over cdd's rays (per-ray z-scores and chi-square), and
    the two laws give measurably different distributions, so a sampler that ignored
    the law (or drew Gaussian costs for 'exponential') would fail."""
    net, lam_c = _locked(make)
    lam = 1.5 * lam_c
    exact = cdd_rays(tension_cone(net), lam)
    m = 400_000
    p = {law: _exact_law(exact, law, m, seed=5) for law in ("gaussian", "exponential")}
    for law in p:
        f = _lp_law(net, lam, law, n, exact)
        se = np.sqrt(p[law] * (1 - p[law]) * (1 / n + 1 / m))
        assert np.all(np.abs(f - p[law]) <= 4.5 * se + 1e-12), (law, f, p[law])
        chi2 = n * np.sum((f - p[law]) ** 2 / np.maximum(p[law], 1e-12))
        dof = int(np.sum(p[law] > 0)) - 1
        assert chi2 < dof + 6 * np.sqrt(2 * dof), (law, chi2, dof)
    se_diff = np.sqrt(p["gaussian"] * (1 - p["gaussian"]) / n)
    assert np.max(np.abs(p["gaussian"] - p["exponential"]) / se_diff) > 6


@pytest.mark.parametrize("name,make", SMALL, ids=[s[0] for s in SMALL])
def test_basis_certificate_agrees_with_the_dense_rank_test(name, make):
    """Same seed, both rank tests: the same rays, all extreme, every one proven by the
    sparse certificate (no dense fallback), and the dense test agrees ray by ray."""
    net, lam_c = _locked(make)
    lam = 1.5 * lam_c
    a = random_edges(net, lam, 60, seed=2, objective="exponential")
    b = random_edges(net, lam, 60, seed=2, objective="exponential", rank_test="svd")
    assert a.rank_test == "basis" and b.rank_test == "svd"
    assert a.n_dense_rank == 0 and b.n_dense_rank == b.n_distinct
    np.testing.assert_array_equal(a.ray, b.ray)
    np.testing.assert_array_equal(a.extreme, b.extreme)
    assert a.n_failed == 0
    assert a.record()["n_dense_rank"] == 0 and a.record()["rank_test"] == "basis"


def test_certificate_rejects_what_it_cannot_prove():
    """The certificate is sufficient only: a 2-face point, or a true ray with another
    vertex's basis, is not proven (and then the dense test decides)."""
    from polycone.extremality import active_set, certify, scaled_rows
    from polycone.slicelp import SliceLP

    net = self_coupled_fiber(12, seed=2)
    lam = 1.5 * threshold(net).lam
    cone = tension_cone(net)
    lp = SliceLP(cone)
    lp.set_lam(lam, cost=np.zeros(cone.n_elements), keep_basis=False)
    rows = scaled_rows(cone, lam)
    rng = np.random.default_rng(0)
    got = []
    for _ in range(2):
        lp.cold()
        lp.set_cost(rng.standard_normal(cone.n_elements))
        _, T, chk, _, _ = lp.solve_checked()
        assert chk.ok
        got.append((T, lp.nominated(lp.basis())))
    (T0, nom0), (T1, nom1) = got
    assert not np.allclose(T0, T1)

    def cert(T, nom):
        supp, act_p, act_m, _ = active_set(cone, T, lam, 1e-9, 1e-8)
        return certify(rows, T, supp, act_p, act_m, *nom, 1e-7)

    assert cert(T0, nom0) and cert(T1, nom1)
    assert not cert(T0, nom1) and not cert(T1, nom0)
    mid = _two_face_midpoint(cone, lam)
    assert not cert(mid, nom0) and not cert(mid, nom1)
    # a nominated block made singular (two copies of one row) is not proven either
    basic, tight = nom0
    tight2 = tight.copy()
    i, j = np.flatnonzero(tight)[:2]
    tight2[j] = False
    bad_rows = rows.tolil()
    bad_rows[j] = bad_rows[i]
    tight2[j] = True
    supp, act_p, act_m, _ = active_set(cone, T0, lam, 1e-9, 1e-8)
    assert not certify(bad_rows.tocsr(), T0, supp, act_p, act_m, basic, tight2, 1e-7)


def test_bad_law_and_rank_test_names():
    net = self_coupled_fiber(12, seed=2)
    lam = 1.5 * threshold(net).lam
    with pytest.raises(ValueError, match=r"objective must be one of 'gaussian', 'exponential'"):
        random_edges(net, lam, 2, objective="dirichlet")
    with pytest.raises(ValueError, match=r"rank_test must be one of \('basis', 'svd'\)"):
        random_edges(net, lam, 2, rank_test="qr")


def test_interior_point_start_falls_back_when_it_has_no_guess(monkeypatch):
    """A draw whose interior-point solve gives nothing starts from the previous basis
    (the first one cold): the same rays, every one verified."""
    import polycone._ipm_start as ipm_start

    net = yarn(8, 6, 2, sigma=0.3, seed=5)
    lam = 1.2 * threshold(net).lam
    ref = random_edges(net, lam, 10, seed=3, start="warm")
    monkeypatch.setattr(ipm_start.InteriorStart, "basis", lambda self, cost: None)
    r = random_edges(net, lam, 10, seed=3, start="ipm")
    assert r.n_failed == 0 and r.start == "ipm"
    np.testing.assert_array_equal(r.ray, ref.ray)
    np.testing.assert_array_equal(r.iterations, ref.iterations)  # the warm path itself


def test_interior_point_start_needs_the_edge_model():
    from polycone._ipm_start import InteriorStart
    from polycone.slicelp import SliceLP

    net = self_coupled_fiber(12, seed=2)
    lp = SliceLP(tension_cone(net), with_slack=True)
    lp.set_lam(1.5 * threshold(net).lam, cost=np.zeros(lp.n_col), keep_basis=False)
    with pytest.raises(ValueError, match="without slack columns"):
        InteriorStart(lp)
