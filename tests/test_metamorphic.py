"""A threshold and a max-slack state are properties of the network, not of its tables.

Each sample is written otherwise (fibres relabelled, contact rows shuffled, a/b sides
swapped, every fibre read backwards, all at once) and with ``xi`` scaled; thresholds
and max slack must agree to 1e-12 relative. Samples cover plain roots, second-order
roots (2/3 splice-like locks, 2 (sqrt 5 - 2)), pinned local locks (lam = 2/xi),
disorder, the symmetrized and uniform variants and the self-coupled fiber.
"""

import math
import zlib

import numpy as np
import pytest

from polycone import max_slack, self_coupled_fiber, splice, tension_cone, threshold, yarn
from polycone.transforms import (
    disjoint_union,
    relabel_fibers,
    reverse_fibers,
    scale_xi,
    shuffle_contacts,
    swap_sides,
)

RTOL = 1e-12

SAMPLES = {
    **{f"yarn32-{s}": (lambda s=s: yarn(32, 6, 2, seed=s)) for s in (0, 3, 7, 11, 24, 96)},
    "yarn32-34 (2/3)": lambda: yarn(32, 6, 2, seed=34),
    "yarn32-138 (2/3, second order)": lambda: yarn(32, 6, 2, seed=138),
    "yarn32-88": lambda: yarn(32, 6, 2, seed=88),
    "yarn32-93": lambda: yarn(32, 6, 2, seed=93),
    "yarn16-113 (pinned at 2)": lambda: yarn(16, 4, 2, seed=113),
    "yarn8-sigma (pinned at 2/xi)": lambda: yarn(8, 4, 2, sigma=0.3, seed=1),
    "yarn16-sigma": lambda: yarn(16, 6, 2, sigma=0.3, seed=1),
    "yarn16-symmetrized": lambda: yarn(16, 6, 2, symmetrized=True, seed=2),
    "yarn16-uniform": lambda: yarn(16, 6, 2, variant="uniform", sigma=0.2, seed=4),
    "self32-25 (2(sqrt5-2), second order)": lambda: self_coupled_fiber(32, seed=25),
    **{f"self40-{s}": (lambda s=s: self_coupled_fiber(40, sigma=0.3, seed=s)) for s in (2, 5)},
}


def rewritten(net, rng):
    """(name, network, xi scale) for each way of writing ``net`` otherwise."""
    yield "relabel", relabel_fibers(net, rng.permutation(net.n_fibers))[0], 1.0
    yield "shuffle", shuffle_contacts(net, rng.permutation(net.n_contacts)), 1.0
    yield "swap", swap_sides(net, rng.random(net.n_contacts) < 0.5), 1.0
    yield "reverse", reverse_fibers(net)[0], 1.0
    every = relabel_fibers(net, rng.permutation(net.n_fibers))[0]
    every = swap_sides(shuffle_contacts(every, rng.permutation(every.n_contacts)))
    yield "all", reverse_fibers(every)[0], 1.0
    yield "scale", scale_xi(net, 2.5), 2.5
    yield "scale-small", scale_xi(net, 0.37), 0.37


def _rel(a, b):
    return abs(a - b) / abs(b)


@pytest.mark.parametrize("name", list(SAMPLES))
def test_threshold_and_max_slack_invariant(name):
    net = SAMPLES[name]()
    ref = threshold(net)
    # exact: a pencil eigenvalue or a breakpoint; a Perron root 1/rho is accurate to its
    # bracket only
    root = ref.method == "perron" and ref.meta["perron"]["local_lock"] < 0
    assert ref.status == "locked" and ref.resolved and ref.exact != root, (name, ref.proof)
    lam = 1.5 * ref.lam
    ms = max_slack(net, lam).order_parameter
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    for how, other, c in rewritten(net, rng):
        r = threshold(other)
        assert r.resolved and r.exact == ref.exact, (name, how, r.proof)
        assert _rel(r.lam * c, ref.lam) <= RTOL, (name, how, r.lam * c, ref.lam)
        assert _rel(max_slack(other, lam / c).order_parameter, ms) <= RTOL, (name, how)


@pytest.mark.parametrize("seed", range(8))
def test_many_yarn_seeds_invariant(seed):
    """Thresholds only (cheaper), on consecutive builder seeds and two families."""
    for net in (yarn(32, 6, 2, seed=seed), self_coupled_fiber(32, seed=seed)):
        ref = threshold(net)
        rng = np.random.default_rng(seed)
        for how, other, c in rewritten(net, rng):
            r = threshold(other)
            assert r.resolved and _rel(r.lam * c, ref.lam) <= RTOL, (seed, how)


def test_known_exact_values():
    """Closed forms to 1e-12: 2/3 (a splice of xi = 1: 1.5 t^2 + 2 t = 2), 2 (sqrt 5 - 2),
    the pinned local lock 2/xi, and the splice root of paper eq. 1."""
    cases = [(yarn(32, 6, 2, seed=34), 2 / 3), (yarn(32, 6, 2, seed=138), 2 / 3),
             (self_coupled_fiber(32, seed=25), 2 * (math.sqrt(5) - 2)),
             (yarn(16, 4, 2, seed=113), 2.0)]
    for xi1, xi2 in ((1.0, 1.0), (0.3, 2.0), (1e-3, 1.0)):
        a, b = 1.5 * xi1 * xi2, xi1 + xi2
        cases.append((splice(xi1, xi2), 4.0 / (b + math.sqrt(b * b + 8 * a))))
    for net, exact in cases:
        r = threshold(net)
        assert r.resolved and _rel(r.lam, exact) <= RTOL, (net.identity(), r.lam, exact)
    pinned = yarn(8, 4, 2, sigma=0.3, seed=1)
    r = threshold(pinned)
    assert r.lam in set(tension_cone(pinned).breakpoints)  # exactly 2/xi_c


@pytest.mark.parametrize("pair", [(0, 1), (34, 5), (113, 2), (25, 34)])
def test_disjoint_union_locks_at_the_smaller_threshold(pair):
    s1, s2 = pair
    first = self_coupled_fiber(32, seed=s1) if s1 == 25 else (
        yarn(16, 4, 2, seed=s1) if s1 == 113 else yarn(32, 6, 2, seed=s1))
    second = yarn(32, 6, 2, seed=s2)
    lam1, lam2 = threshold(first).lam, threshold(second).lam
    for u in (disjoint_union(first, second), disjoint_union(second, first)):
        r = threshold(u)
        assert r.resolved and _rel(r.lam, min(lam1, lam2)) <= RTOL
        assert tension_cone(u).check(r.T, r.lam).ok


def test_union_with_a_network_that_never_locks():
    never = yarn(4, 6, 2, seed=3)
    assert threshold(never).status == "never_locks"
    net = yarn(32, 6, 2, seed=1)
    assert _rel(threshold(disjoint_union(never, net)).lam, threshold(net).lam) <= RTOL


def test_element_maps_carry_certificates():
    """The transformations are the same network: a certificate mapped through the
    element map passes the check on the rewritten network, and fails there if the map
    is scrambled (so the test can fail)."""
    net = yarn(16, 6, 2, sigma=0.3, seed=1)
    r = threshold(net)
    rng = np.random.default_rng(1)
    for other, emap in (relabel_fibers(net, rng.permutation(net.n_fibers)),
                        reverse_fibers(net)):
        T = np.zeros(other.n_elements)
        T[emap] = r.T
        cone = tension_cone(other)
        assert cone.check(T, r.lam).ok
        assert not cone.check(T[rng.permutation(T.size)], r.lam).ok
