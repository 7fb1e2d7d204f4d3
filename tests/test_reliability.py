"""Stiff and extreme cases, and solver trouble: each works or raises a clear error."""

import math

import numpy as np
import pytest

from polycone import (
    ContactNetwork,
    LPError,
    NetworkError,
    max_slack,
    self_coupled_fiber,
    splice,
    tension_cone,
    threshold,
    yarn,
)
from polycone.networks import XI_RANGE


def test_sigma_at_its_upper_limit():
    net = yarn(16, 6, 2, sigma=1 / math.sqrt(3), seed=3)
    assert np.all(net.xi > 0)
    r = threshold(net)
    assert r.status == "locked" and r.check.ok


def test_many_rows():
    r = threshold(yarn(8, 100, 1, seed=4))
    assert r.status in ("locked", "never_locks")
    if r.status == "locked":
        assert r.check.ok


@pytest.mark.parametrize("lam", [1e-8, 1e8])
def test_tiny_and_huge_lambda(lam):
    """The cone's quantities stay finite; at lam = 1e8 every cap is loose, at 1e-8 the
    caps of the contacts that transfer tension (those at the fiber ends) are violated."""
    net = self_coupled_fiber(40, seed=5)
    cone = tension_cone(net)
    T = np.ones(net.n_elements)
    T[cone.fixed] = 0
    assert np.isfinite(cone.order_parameter(T, lam))
    S = cone.slack(T, lam)
    assert np.all(np.isfinite(S))
    assert (cone.check(T, lam).cap == 0) == (lam > 1)
    assert np.all(S >= 0) == (lam > 1)


def test_max_slack_far_above_threshold():
    net = self_coupled_fiber(200, seed=6)
    lam_c = threshold(net).lam
    r = max_slack(net, lam_c * (1 + 1e6))
    assert r.check.ok and r.order_parameter <= r.bound * (1 + 1e-9)


def test_time_limit_hit_is_an_error_naming_the_sample():
    net = self_coupled_fiber(2000, seed=7)
    with pytest.raises(LPError, match="seed=7"):
        threshold(net, time_limit=1e-6, method="lp")


def test_splice_extreme_ratios():
    """At the ends of XI_RANGE the threshold is still the closed form; beyond, refused."""
    lo, hi = XI_RANGE
    for xi1, xi2 in ((lo, 1.0), (1.0, hi), (lo, hi)):
        r = threshold(splice(xi1, xi2))
        t = r.lam
        assert t * (xi1 + xi2) + 1.5 * t * t * xi1 * xi2 == pytest.approx(2.0, rel=1e-8)
    for xi1 in (lo / 10, hi * 10):
        with pytest.raises(NetworkError, match=r"xi1 must be a finite number in \[1e-05"):
            splice(xi1, 1.0)


@pytest.mark.parametrize("xi", [1e-6, 1e6, 9.2e18])
def test_xi_outside_its_range_is_refused_up_front(xi):
    """A single contact beyond XI_RANGE made threshold fail (no convergence at 1e-6 and
    1e-7, 'Unbounded' from 1e7, 'Empty' from 10**15.5): the network is refused instead."""
    net = yarn(8, 4, 1, seed=0)
    contacts, fibers = net.to_frames()
    contacts.loc[3, "xi"] = xi
    with pytest.raises(NetworkError, match=r"contacts.xi must hold numbers in XI_RANGE.*row 3"):
        ContactNetwork.from_frames(contacts, fibers)


def test_bad_builder_parameters_name_themselves():
    for kwargs, name in (({"N": 1, "m": 6, "r": 2}, "N"), ({"N": 8, "m": 5, "r": 2}, "m"),
                         ({"N": 8, "m": 6, "r": 0}, "r"),
                         ({"N": 8, "m": 6, "r": 2, "sigma": 0.6}, "sigma")):
        with pytest.raises(NetworkError, match=name):
            yarn(**kwargs)


@pytest.mark.slow
def test_long_fiber_N4000():
    r = threshold(self_coupled_fiber(4000, seed=8))
    assert r.status == "locked" and r.check.ok
    assert 3.0 < 4000 * r.lam / 2 < 3.8


def test_unknown_interior_point_status_gets_a_second_opinion():
    """This sample's cold interior-point solve ends 'Unknown' in HiGHS 1.16; the LP is
    re-solved by cold simplex instead of failing the sample."""
    net = yarn(64, 12, 2, seed=np.random.SeedSequence(2018).spawn(63)[62])
    r = threshold(net)
    assert r.status == "locked" and r.check.ok
