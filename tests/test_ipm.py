"""The interior-point threshold route (polycone.ipm) against the HiGHS route, its
certificates, and the LP option layers refusing unknown options."""

from __future__ import annotations

import numpy as np
import pytest

from polycone import FiberType, LPError, tension_cone, threshold, yarn
from polycone.ipm import Face, IPMUnresolved, IPMViolationLP, farkas_verified, ipm_threshold
from polycone.lpsearch import _Search
from polycone.transforms import relabel_fibers, reverse_fibers, shuffle_contacts
from polycone.violation import ViolationLP

KINDS = [
    dict(),
    dict(sigma=0.3),
    dict(sigma=0.5),
    dict(variant="uniform"),
    dict(sigma=0.3, length="lognormal", cv=0.4),
    dict(length="gamma", cv=0.5),
    dict(blend=True, phi=0.3),
    dict(sigma=0.3, symmetrized=True),
]


def _samples(n_min: int, n_max: int, count: int, seed0: int):
    """Yarn samples over sigma 0, 0.3, 0.5, the variants, length laws and blends."""
    rng = np.random.default_rng(seed0)
    for i in range(count):
        N = int(rng.integers(n_min, n_max + 1))
        kw = dict(KINDS[i % len(KINDS)])
        if kw.pop("blend", False):
            kw["blend"] = FiberType(2 * N, xi_scale=0.5)
        yield yarn(N, 6, 2, seed=seed0 + i, **kw)


def _compare(nets) -> dict:
    """The interior-point threshold against the HiGHS one on each network: equal to
    1e-9 relative (both within their rtol = 1e-9 of the threshold, each certificate
    to the check's 1e-9), its state checked independently; the ones the route
    leaves to the HiGHS route counted."""
    out = {"n": 0, "unresolved": 0, "worst": 0.0, "lp_unresolved": 0}
    for net in nets:
        out["n"] += 1
        try:
            r = ipm_threshold(net)
        except IPMUnresolved:
            out["unresolved"] += 1
            r = None
        try:
            ref = threshold(net, method="lp")
        except LPError:  # the HiGHS route's own open brackets (a known rare case)
            out["lp_unresolved"] += 1
            if r is not None and r.T is not None:
                assert tension_cone(net).check(r.T, r.lam).ok, net.identity()
            continue
        if r is None:
            continue
        assert r.status == ref.status, net.identity()
        if ref.status == "never_locks":
            continue
        rel = abs(r.lam - ref.lam) / ref.lam
        out["worst"] = max(out["worst"], rel)
        assert rel <= 1e-9, (net.identity(), r.lam, ref.lam)
        assert r.lower <= r.lam and r.lam - r.lower <= 1e-9 * r.lam
        assert tension_cone(net).check(r.T, r.lam).ok, net.identity()
    return out


def test_ipm_matches_highs_on_small_yarns():
    out = _compare(_samples(8, 32, 16, 100))
    # the route proves most samples itself (the rest go to HiGHS in threshold())
    assert out["unresolved"] <= 0.25 * out["n"], out


@pytest.mark.slow
def test_ipm_matches_highs_on_200_yarns():
    out = _compare(_samples(8, 64, 200, 100))
    assert out["unresolved"] <= 0.25 * out["n"], out


@pytest.mark.slow
def test_ipm_matches_highs_to_n256():
    out = _compare(_samples(64, 256, 40, 5000))
    assert out["unresolved"] <= 0.25 * out["n"], out


def test_threshold_dispatch_records_the_route():
    net = yarn(256, 6, 2, seed=3)  # 3084 elements: 'auto' takes the interior point
    r = threshold(net)
    assert r.method == "ipm" and r.proof == "farkas" and r.resolved
    assert abs(r.lam - threshold(net, method="lp").lam) <= 1e-9 * r.lam
    small = yarn(16, 6, 2, seed=3)
    assert threshold(small).method == "lp"  # below IPM_MIN_ELEMENTS
    forced = threshold(small, method="ipm")
    assert forced.method in ("ipm", "lp")
    assert (forced.method == "lp") == ("ipm_fallback" in forced.meta)
    with pytest.raises(ValueError, match="'ipm'"):
        threshold(small, method="interior")


def test_certificates_fail_when_perturbed():
    net = yarn(128, 6, 2, seed=3)
    cone = tension_cone(net)
    r = ipm_threshold(net)
    assert cone.check(r.T, r.lam).ok
    assert not cone.check(r.T, r.lam * (1 - 1e-6)).ok  # below its own lam
    T = r.T.copy()
    T[np.argmax(T)] *= 1 + 1e-6  # balance broken at one element
    assert not cone.check(T, r.lam).ok
    # the polished Farkas certificate proves the cone {0} just below; perturbed, not
    lam = r.trials[1][0]  # a trial below the threshold
    sol = IPMViolationLP(cone).solve(lam, cone.forced_zeros(lam))
    face = Face(cone, sol)
    low = r.lower
    zero = cone.forced_zeros(low)
    u, vp, vm, z_norm = face.farkas(low)
    assert z_norm < 0 and farkas_verified(cone, low, zero, u, vp, vm)
    assert not farkas_verified(cone, low, zero, -u, vp, vm)
    assert not farkas_verified(cone, low, zero, u, vm, vp)
    k = int(np.argmax(vp))
    bumped = vp.copy()
    bumped[k] *= 1 + 1e-6
    assert not farkas_verified(cone, low, zero, u, bumped, vm)
    # no certificate proves the cone {0} above the threshold (r.lam is a certified
    # state's own lam: within the check's tolerance of it)
    for lam_up in (r.lam * (1 + 1e-9), r.lam * (1 + 1e-6)):
        f = face.farkas(lam_up)
        assert not farkas_verified(cone, lam_up, cone.forced_zeros(lam_up), *f[:3])
    # a certificate that is exactly zero on some element is decided exactly: no proof
    nc = cone.n_contacts
    assert not farkas_verified(cone, low, zero, np.zeros(nc), np.zeros(nc), np.zeros(nc))


def test_invariant_under_rewritings():
    rng = np.random.default_rng(4)
    for seed in (11, 12, 13):
        net = yarn(48, 6, 2, sigma=0.3, seed=seed)
        try:
            base = ipm_threshold(net).lam
        except IPMUnresolved:
            base = threshold(net, method="lp").lam
        perm = rng.permutation(net.n_fibers)
        for other in (relabel_fibers(net, perm)[0], reverse_fibers(net)[0],
                      shuffle_contacts(net, rng.permutation(net.n_contacts))):
            r = threshold(other, method="ipm")
            assert abs(r.lam - base) <= 1e-9 * base, (seed, r.method)


def test_option_layers_refuse_unknown_options():
    net = yarn(8, 6, 2, seed=1)
    with pytest.raises(ValueError, match="primal_feasibilty_tolerance"):
        threshold(net, method="lp", options={"primal_feasibilty_tolerance": 1e-9})
    with pytest.raises(ValueError, match="'presolve' = 'bogus'"):
        threshold(net, method="lp", options={"presolve": "bogus"})
    with pytest.raises(ValueError, match="tol_gap"):
        IPMViolationLP(tension_cone(net), {"tol_gap": 1e-9})
    with pytest.raises(ValueError, match="max_iter"):
        IPMViolationLP(tension_cone(net), {"max_iter": "many"})


def test_handover_to_highs_gives_the_same_threshold():
    # no faces: the route stops at its first proven trial near the root and passes
    # its proven bound and that trial's interior point to HiGHS, which starts there
    # from a crossover basis; the result is the cold HiGHS route's
    for seed in (3, 4):
        net = yarn(32, 6, 2, seed=seed)
        ref = threshold(net, method="lp")
        with pytest.raises(IPMUnresolved) as info:
            ipm_threshold(net, max_faces=0)
        h = info.value.handover
        assert h is not None and h.sol is not None and 0 < h.lower <= ref.lam
        search = _Search(net, 1e-9, 1e-9, 1e-11, 1e-7, 1e-12, None, None, True)
        start = search.seed(h)
        assert start == h.sol.lam
        r = search.run(200, start=start)
        assert r.trials[0][0] == start and "ipm_handover" in r.meta
        assert abs(r.lam - ref.lam) <= 1e-9 * ref.lam, (seed, r.lam, ref.lam)
        assert r.lower <= r.lam and tension_cone(net).check(r.T, r.lam).ok


def test_crossover_from_the_interior_point_is_an_optimal_basis():
    net = yarn(48, 6, 2, sigma=0.3, seed=5)  # xi spans a power of two: scaled caps
    cone = tension_cone(net)
    lam = 0.98 * threshold(net, method="lp").lam
    zero = cone.forced_zeros(lam)
    sol = IPMViolationLP(cone).solve(lam, zero)
    cold = ViolationLP(cone).solve(lam, zero)
    lp = ViolationLP(cone)
    assert lp.warm_from(lam, zero, sol.T, sol.s, sol.u, sol.vp, sol.vm, sol.z_norm)
    warm = lp.solve(lam, zero)
    # the same LP for both back ends: the interior point's optimum is HiGHS's
    assert abs(sol.s - cold.s) <= 1e-6 * cold.s
    assert abs(warm.s - cold.s) <= 1e-9 * cold.s and warm.proof >= lam
    assert warm.iterations <= 0.2 * max(cold.iterations, 1)
