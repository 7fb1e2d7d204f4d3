"""The Perron route (polycone.perron): thresholds of fibres that couple only to
themselves, against the LP route, a dense eigen-solve and exact local locks."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from polycone import (
    disjoint_union,
    naive_threshold,
    reverse_fibers,
    self_coupled_fiber,
    shuffle_contacts,
    swap_sides,
    tension_cone,
    threshold,
    yarn,
)
from polycone.perron import PerronOperator, applies, perron_root


def _dense_A(net):
    """``A = B M`` built densely, with no code of polycone.perron: ``B[k, c] = 1`` for
    ``min(k_a, k_b) <= k < max(k_a, k_b)`` on the contact's fibre."""
    cone = tension_cone(net)
    B = np.zeros((net.n_elements, net.n_contacts))
    off = net.offsets
    for c in range(net.n_contacts):
        i, j = sorted((int(net.k_a[c]), int(net.k_b[c])))
        B[off[net.fiber_a[c]] + i: off[net.fiber_a[c]] + j, c] = 1.0
    return B @ cone.M.toarray()


def _local_lock_bound(net):
    """``2 / xi_c`` of the contacts between adjacent positions (each holds its element
    alone there), min over them; inf if none."""
    adj = np.abs(net.k_a - net.k_b) == 1
    return float(np.min(2.0 / net.xi[adj])) if np.any(adj) else math.inf


def _samples():
    out = []
    for s in range(66):
        out.append(self_coupled_fiber(8, sigma=(0.0, 0.3, 0.5)[s % 3], seed=s))
    for N, n in ((12, 30), (16, 30), (32, 30), (64, 20), (128, 14), (256, 8)):
        for s in range(n):
            net = self_coupled_fiber(N, sigma=0.3 * (s % 2), seed=100 + s)
            out.append(replace(net, symmetrized=bool(s % 3 == 0)))
    for s in range(4):
        out.append(self_coupled_fiber(2000, sigma=0.2, seed=s))
    return out


SAMPLES = _samples()


def test_sample_count_and_applies():
    assert len(SAMPLES) >= 200
    assert all(applies(net) for net in SAMPLES)
    assert not applies(yarn(8, 4, 1, seed=0))


def _exact_rho(A: np.ndarray) -> float:
    """Largest real part of the roots of the characteristic polynomial, in rational
    arithmetic (python-flint): exact also for the repeated roots of local locks."""
    flint = pytest.importorskip("flint")
    from fractions import Fraction

    n = A.shape[0]
    entries = [flint.fmpq(f.numerator, f.denominator)
               for f in (Fraction(float(a)) for a in A.ravel())]
    roots = flint.fmpq_mat(n, n, entries).charpoly().complex_roots()
    return max(float(r.real.mid()) for r, _ in roots)


@pytest.mark.parametrize("k", range(0, 240, 30))
def test_agrees_with_dense_eigenvalues(k):
    """rho from the matrix-free operator, its components and ARPACK equals the Perron
    root of the dense matrix: exactly (rational charpoly) for small samples, where local
    locks make repeated roots that a floating-point eigen-solve gets only to sqrt(eps);
    by a dense eigen-solve where the top root is simple."""
    for net in SAMPLES[k: k + 30]:
        if net.n_elements > 300:
            continue
        A = _dense_A(net)
        if net.n_elements <= 17:
            rho_ref = _exact_rho(A)
        else:
            ev = np.sort(np.linalg.eigvals(A).real)
            if ev[-1] - ev[-2] < 1e-6 * ev[-1]:
                continue  # repeated top root: no floating-point reference
            rho_ref = float(ev[-1])
        r = perron_root(PerronOperator(tension_cone(net)))
        assert r.rho == pytest.approx(rho_ref, rel=1e-10, abs=1e-14)
        assert r.rho_lower <= r.rho <= r.rho_upper
        assert (r.rho_upper - r.rho_lower) <= 1e-11 * r.rho


def test_components_match_a_dense_graph():
    for net in SAMPLES[::7]:
        if net.n_elements > 300:
            continue
        A = _dense_A(net)
        n_ref, ref = connected_components(sp.csr_matrix(A > 0), directed=True,
                                          connection="strong")
        n, lab = PerronOperator(tension_cone(net)).components()
        assert n == n_ref
        # the same partition: labels correspond one to one
        pairs = set(zip(lab.tolist(), ref.tolist(), strict=True))
        assert len(pairs) == n


def test_agrees_with_the_lp_route():
    """On >= 200 samples (N = 8..2000, sigma in {0, 0.3, 0.5}, symmetrized, forced zeros
    and local locks) the two routes agree to 1e-10 wherever the LP route is right (it
    obeys the exact local-lock bound and is resolved)."""
    n_compared = 0
    for net in SAMPLES:
        p = threshold(net)
        assert p.method == "perron" and p.status == "locked" and p.check.ok
        assert p.lower <= p.lam and p.resolved and p.proof == "perron"
        bound = _local_lock_bound(net)
        assert p.lam <= bound
        q = threshold(net, method="lp", rtol=1e-12)
        if q.resolved and q.lam <= bound * (1 + 1e-12):
            assert p.lam == pytest.approx(q.lam, rel=1e-10), net.identity()
            n_compared += 1
    assert n_compared >= 190


def test_local_locks_are_exact():
    """An element that only one contact's cap feeds back to itself (a 1x1 block: e.g.
    the element between adjacent positions) locks at exactly that contact's breakpoint
    2 / xi_c: where it is the lowest root (many small samples, with sigma = 0 several
    at once: a degenerate root), the Perron route returns that breakpoint to the bit."""
    n_exact = 0
    for s in range(200):
        net = self_coupled_fiber(8, sigma=0.0 if s % 2 else 0.4, seed=s)
        r = threshold(net)
        bound = _local_lock_bound(net)
        assert r.lam <= bound
        if r.meta["perron"]["local_lock"] >= 0:
            c = r.meta["perron"]["local_lock"]
            assert r.lam == 2.0 / net.xi[c]
            assert r.lam == pytest.approx(1 / _exact_rho(_dense_A(net)), rel=1e-12)
            n_exact += 1
    assert n_exact >= 20


def test_two_positions():
    """N = 2: one contact between positions 1 and 2, so lam_c = 2 / xi exactly."""
    net = self_coupled_fiber(2, sigma=0.3, seed=4)
    r = threshold(net)
    assert r.lam == 2.0 / net.xi[0] and r.T[1] > 0 and r.T[0] == r.T[2] == 0


def test_agrees_with_naive_bisection_small():
    for s in range(12):
        net = self_coupled_fiber(10, sigma=0.3, seed=500 + s)
        assert threshold(net).lam == pytest.approx(naive_threshold(net, rtol=1e-11).lam,
                                                   rel=1e-8)


def test_invariant_under_rewriting():
    """Reversed, reordered and side-swapped copies give the same threshold (the
    network's, not its labels')."""
    rng = np.random.default_rng(0)
    for s in range(12):
        net = self_coupled_fiber(64, sigma=0.3, seed=700 + s)
        lam = threshold(net).lam
        others = [reverse_fibers(net)[0],
                  shuffle_contacts(net, rng.permutation(net.n_contacts)),
                  swap_sides(net, rng.random(net.n_contacts) < 0.5)]
        for other in others:
            assert threshold(other).lam == pytest.approx(lam, rel=1e-13, abs=0)


def test_union_locks_at_the_smaller_threshold():
    a = self_coupled_fiber(40, sigma=0.3, seed=1)
    b = self_coupled_fiber(60, sigma=0.3, seed=2)
    u = disjoint_union(a, b)
    assert applies(u)
    r = threshold(u)
    assert r.method == "perron"
    assert r.lam == pytest.approx(min(threshold(a).lam, threshold(b).lam), rel=1e-12)


def test_tensions_accurate_near_free_ends():
    """B delta summed from the nearer end: every tension agrees with an exact sum
    (math.fsum over its covering contacts) to 1e-13 relative to itself."""
    net = self_coupled_fiber(4000, seed=3)
    op = PerronOperator(tension_cone(net))
    delta = np.random.default_rng(1).random(net.n_contacts)
    T = op.tensions(delta)
    lo, hi = op.lo, op.hi
    ks = np.r_[np.arange(1, 40), np.arange(net.n_elements - 40, net.n_elements - 1),
               np.arange(1000, 1040)]
    for k in ks:
        exact = math.fsum(delta[(lo <= k) & (k < hi)])
        assert T[k] == pytest.approx(exact, rel=1e-13, abs=0)
    assert T[0] == 0 and T[-1] == 0


def test_long_fiber_near_mean_field_and_fast():
    r = threshold(self_coupled_fiber(20000, seed=1))
    Lambda = 20000 * r.lam / 2
    assert r.method == "perron" and r.check.ok and r.resolved
    assert (r.lam - r.lower) <= 1e-11 * r.lam
    assert abs(Lambda - 3.416) < 0.08  # mean field 4 x0^2 = 3.41613; width ~N^-1/2
    assert r.n_solves == 0


def test_method_argument():
    with pytest.raises(ValueError, match="method"):
        threshold(self_coupled_fiber(8, seed=0), method="simplex")
    with pytest.raises(ValueError, match="perron"):
        threshold(yarn(8, 4, 1, seed=0), method="perron")
    assert threshold(yarn(8, 4, 1, seed=0)).method == "lp"
    rec = threshold(self_coupled_fiber(8, seed=0)).record()
    assert rec["method"] == "perron" and rec["n_solves"] == 0


# ----------------------------------------------------------------------- the setup


def _setups(net, lam):
    from polycone import tension_polytope

    return (tension_polytope(net, lam, setup="perron"), tension_polytope(net, lam, setup="lp"))


def test_perron_setup_matches_the_lp_setup():
    """Zeros (forced and dead), active contacts and dead counts from the Perron structure
    equal those the LPs find; the centre and every start lie strictly inside."""
    from polycone.perron import perron_interior

    n_dead, n_cases = 0, 0
    for s in range(40):
        N = (16, 32, 64, 128, 512)[s % 5]
        net = self_coupled_fiber(N, sigma=0.3 * (s % 2), seed=900 + s)
        net = replace(net, symmetrized=bool(s % 4 == 3))
        lam_c = threshold(net).lam
        for eps in (0.01, 1.0):
            lam = (1 + eps) * lam_c
            if perron_interior(tension_cone(net), lam) is None:
                continue
            p, q = _setups(net, lam)
            assert p.info["setup"] == "perron" and q.info["setup"] == "lp"
            assert np.array_equal(p.zero, q.zero), net.identity()
            assert np.array_equal(p.active, q.active)
            assert p.info["n_dead_elements"] == q.info["n_dead_elements"]
            assert p.info["n_dead_contacts"] == q.info["n_dead_contacts"]
            assert p.depth > 0 and tension_cone(net).check(p.tensions(p.center), lam).ok
            for z in p.starts(4, seed=s):
                assert p.depth_of(z) > 0
            n_dead += p.info["n_dead_elements"] > 0
            n_cases += 1
    assert n_cases >= 60


def test_perron_setup_dead_branch_by_hand():
    """Two fibres that couple only to themselves: the one with the higher threshold is
    a dead branch just above the lower one's threshold, and the Perron setup removes it
    exactly as the LPs do."""
    a = self_coupled_fiber(40, sigma=0.3, seed=1)
    b = self_coupled_fiber(60, sigma=0.3, seed=2)
    la, lb = threshold(a).lam, threshold(b).lam
    u = disjoint_union(a, b) if la < lb else disjoint_union(b, a)
    lam = 1.001 * min(la, lb)
    p, q = _setups(u, lam)
    first = int(u.N[0]) + 1
    assert np.all(p.zero[first:]) and not np.all(p.zero[:first])
    assert np.array_equal(p.zero, q.zero)
    assert p.info["n_dead_elements"] == q.info["n_dead_elements"] > 0


def test_perron_setup_arguments():
    from polycone import PolytopeError, tension_polytope

    net = self_coupled_fiber(64, seed=3)
    lam_c = threshold(net).lam
    with pytest.raises(ValueError, match="setup"):
        tension_polytope(net, 2 * lam_c, setup="simplex")
    y = yarn(8, 4, 1, seed=0)
    lam_y = 1.5 * threshold(y).lam
    with pytest.raises(ValueError, match="perron"):
        tension_polytope(y, lam_y, setup="perron")
    with pytest.raises(PolytopeError, match="threshold"):
        tension_polytope(net, 0.99 * lam_c, setup="perron")
    assert tension_polytope(y, lam_y).info["setup"] == "lp"


def test_perron_setup_samples_the_same_law():
    """Max entropy from the Perron setup (centre and starts) and from the LP setup agree
    within errors on a small fibre (the law does not depend on where chains start)."""
    from ensembles import max_entropy_slack

    net = self_coupled_fiber(40, sigma=0.3, seed=11)
    lam = 1.5 * threshold(net).lam
    p, q = _setups(net, lam)
    rp = max_entropy_slack(p, target_rel_mcse=3e-3, max_seconds=20, seed=5)
    rq = max_entropy_slack(q, target_rel_mcse=3e-3, max_seconds=20, seed=6)
    assert rp.converged and rq.converged
    assert abs(rp.value - rq.value) <= 4 * math.hypot(rp.mcse, rq.mcse)


def test_self_loop_tables_equal_the_general_ones():
    """The move tables built at once for self-loops equal the cycle-by-cycle tables entry
    for entry (plain, symmetrized, a union of fibres; lam below and above breakpoints)."""
    from polycone.cycles import closure_cycles, closure_net, move_tables, self_loop_tables
    from polycone.polytope import _variables

    nets = [self_coupled_fiber(200, seed=1),
            replace(self_coupled_fiber(64, sigma=0.3, seed=2), symmetrized=True),
            disjoint_union(self_coupled_fiber(30, seed=3), self_coupled_fiber(40, seed=4))]
    for net in nets:
        cone = tension_cone(net)
        for lam in (0.05, 0.5, 3.0):
            zero = cone.forced_zeros(lam)
            pos, sgn, fib, act = _variables(net, zero)
            cycles, keys = closure_cycles(closure_net(net, zero), act, fib)
            general = move_tables(net, cone, pos, sgn, cycles)
            fast, fast_keys = self_loop_tables(net, cone, pos, act)
            assert np.array_equal(keys, fast_keys)
            for k, v in general.items():
                assert v.dtype == fast[k].dtype and np.array_equal(v, fast[k]), k


def test_a_failed_perron_check_falls_back_to_the_lp():
    """self_coupled_fiber(32, seed=196): the Perron state's far-upstream tensions fall to
    ~1e-16 of the mean, below the check's floor, and its exact part finds no rational
    state there; 'auto' then takes the LP (recorded), which agrees with the Perron root."""
    from polycone.perron import PerronError, perron_root

    net = self_coupled_fiber(32, seed=196)
    with pytest.raises(PerronError, match="cone check"):
        threshold(net, method="perron")
    r = threshold(net)
    assert r.method == "lp" and "perron_fallback" in r.meta and r.check.ok and r.resolved
    rho = perron_root(PerronOperator(tension_cone(net))).rho
    assert r.lam == pytest.approx(1 / rho, rel=1e-9)


class _Diagonal:
    """A stand-in :class:`PerronOperator` of a diagonal matrix: every element its own
    strongly connected component (labelled in order), each a local lock at contact
    ``contacts[k]``; what :func:`perron_root` reads of an operator, nothing more."""

    def __init__(self, diag, contacts):
        self.diag = np.asarray(diag, float)
        self.diag_contact = np.asarray(contacts, np.int64)
        self.n = self.diag.size
        self.n_products = 0

    def components(self):
        return self.n, np.arange(self.n)

    def reach(self, mask):  # a diagonal matrix: each element reaches only itself
        return np.asarray(mask, bool)


@pytest.mark.parametrize("diag", [[0.5], [0.5, 0.2], [0.2, 0.5, 0.1]])
def test_local_lock_is_reported_whatever_its_block_label(diag):
    """The dominant 1x1 block is a local lock, also when its label is 0 (in networks the
    label 0 goes to a free-end element, so only an operator like this one reaches it)."""
    contacts = [7, 3, 5][:len(diag)]
    r = perron_root(_Diagonal(diag, contacts))
    k = int(np.argmax(diag))
    assert r.dominant == k and r.block_size == 1
    assert r.rho == max(diag) and r.local_lock == contacts[k]
    assert r.rho_lower <= r.rho <= r.rho_upper
    assert r.v[k] == 1.0 and np.count_nonzero(r.v) == 1
