"""The LP threshold search's observable results (the mutation pass's survivors in the
bracket's bookkeeping, the trial classification and the Farkas bound): the bracket is
as narrow as asked and holds the threshold, proven independently (an exact rational
Farkas certificate below ``lower``, the cone check at ``lam``, the Perron bracket on a
fibre); trial labels agree with the bracket; a dual bound proves below the threshold,
never above it; and the search takes few solves (Newton from below)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_exact_thresholds import exactly_zero

from polycone import self_coupled_fiber, tension_cone, threshold, yarn
from polycone.cone import CERT_RTOL
from polycone.transforms import scale_xi
from polycone.violation import ViolationLP

NETS = {
    "yarn16-sigma.5-s8": lambda: yarn(16, 4, 2, sigma=0.5, seed=8),
    "yarn16-sigma.3-s3": lambda: yarn(16, 6, 2, sigma=0.3, seed=3),
    "yarn24-sigma.4-s11": lambda: yarn(24, 4, 2, sigma=0.4, seed=11),
    "yarn16-s5": lambda: yarn(16, 4, 2, seed=5),  # sigma = 0: on a breakpoint
    "fibre40-sigma.5-s1": lambda: self_coupled_fiber(40, sigma=0.5, seed=1),
    # xi x 1000: lam_c near 1e-3, so a relative tolerance read as absolute shows
    "yarn16-sigma.3-s3-xi1e3": lambda: scale_xi(yarn(16, 6, 2, sigma=0.3, seed=3), 1e3),
    # sigma = 0, xi = 4: the threshold on the breakpoint 1/2 (< 1, so that a proof's reach
    # rounded towards 1 instead of towards 0 would pass the breakpoint)
    "yarn16-s5-xi4": lambda: scale_xi(yarn(16, 4, 2, seed=5), 4.0),
}


@pytest.fixture(scope="module", params=list(NETS))
def net(request):
    return NETS[request.param]()


@pytest.mark.parametrize("rtol", [1e-5, 1e-9])
def test_bracket_is_as_narrow_as_asked_and_holds_the_threshold(net, rtol):
    r = threshold(net, method="lp", rtol=rtol)
    assert r.resolved and r.status == "locked" and r.proof in ("farkas", "exact", "pencil")
    assert r.lower <= r.lam and r.lam - r.lower <= rtol * r.lam
    assert r.upper == r.lam and r.check.ok  # a certificate at the upper end
    assert tension_cone(net).check(r.T, r.lam).ok
    # the lower end is a proof: exactly nothing below it (unless it sits on lam itself,
    # a breakpoint: then just below it)
    assert exactly_zero(net, r.lower * (1 - 1e-12))
    assert r.n_solves <= 15  # Newton from below: a handful of solves here


def test_the_bracket_matches_the_perron_route_on_a_fibre():
    net = NETS["fibre40-sigma.5-s1"]()
    p = threshold(net, method="perron")
    for rtol in (1e-5, 1e-9):
        r = threshold(net, method="lp", rtol=rtol)
        assert r.lower <= p.lam * (1 + 1e-12) and r.lam >= p.lower * (1 - 1e-12)
        assert r.lam == pytest.approx(p.lam, rel=2 * rtol)


def test_trial_labels_agree_with_the_bracket(net):
    r = threshold(net, method="lp", rtol=1e-9)
    kinds = {k for _, k in r.trials}
    for lam, kind in r.trials:
        if kind == "feasible":  # certified to the check's tolerance: lam_c is about below
            assert lam >= r.lower * (1 - CERT_RTOL), (lam, kind)
        elif kind == "infeasible":  # proven empty: the threshold is above it
            assert lam <= r.lam, (lam, kind)
    assert "infeasible" in kinds  # the lower end came from a dual proof


@pytest.mark.parametrize("name", ["yarn16-sigma.3-s3", "yarn24-sigma.4-s11",
                                  "fibre40-sigma.5-s1"])
def test_farkas_bound_proves_below_never_above(name):
    net = NETS[name]()
    r = threshold(net, method="lp", rtol=1e-12)
    cone = tension_cone(net)
    lp = ViolationLP(cone)
    for f in (0.9, 1 - 1e-3, 1 - 1e-6):
        lam = r.lam * f
        sol = lp.solve(lam, cone.forced_zeros(lam))
        assert sol.s > 0, f  # the violation LP's optimum: positive below the threshold
        # the dual bound proves at lam and beyond it, but never past the threshold
        assert lam <= sol.proof <= r.lam * (1 + 1e-12), f
        assert sol.proof < lam * (1 + 2 * (1 - f)) + 1e-15, f  # and reaches about that far
    for f in (1 + 1e-6, 1 + 1e-3):
        lam = r.lam * f
        sol = lp.solve(lam, cone.forced_zeros(lam))
        assert sol.s < 0 and sol.proof == -math.inf, f  # above: no proof
    below = lp.solve(0.9 * r.lam, cone.forced_zeros(0.9 * r.lam))
    assert exactly_zero(net, float(np.nextafter(below.proof, 0.0)) * (1 - 1e-12))


def test_an_unverified_dual_bound_is_no_proof(monkeypatch):
    """Where the rational/rounding verification of a Farkas bound fails, the bound is
    not taken (no trial is 'infeasible' on its word): the search proves by its exact
    route instead, and the bracket still holds."""
    import polycone.violation as violation

    monkeypatch.setattr(violation, "farkas_verified", lambda *args, **kw: False)
    net = NETS["yarn16-sigma.3-s3"]()
    r = threshold(net, method="lp", max_solves=60)
    assert "infeasible" not in {k for _, k in r.trials}
    assert r.lower <= r.lam and r.proof != "farkas"
    assert exactly_zero(net, r.lower * (1 - 1e-12))
