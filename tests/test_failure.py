"""Strength and progressive failure (polycone.failure): answers worked out by hand,
an independent solver, invariances, and the cut = bound equivalence."""

import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import linprog

from polycone import (
    ContactNetwork,
    StrengthLP,
    break_element,
    progressive_failure,
    splice,
    strength,
    tension_cone,
    threshold,
    yarn,
)


def splice_lam_c(xi1, xi2):
    # docs/model.md, section 5: locked exactly when
    # lam1 + lam2 + (3/2) lam1 lam2 >= 2, lam_i = lam xi_i
    a, b = 1.5 * xi1 * xi2, xi1 + xi2
    return (-b + math.sqrt(b * b + 8 * a)) / (2 * a)


# ------------------------------------------------------------------ the splice toy
#
# Elements: fibre 0 = (T0, T1, 0), fibre 1 = (0, T2, T3); balance gives
# T0 = T3 = T1 + T2 =: Z, so T1, T2 <= Z and sum T = 3 Z over 6 elements: <T> = Z / 2.
# Above lam_c the cone holds Z > 0, scaled to max T = Z = 1: strength = 1/2 exactly; the
# critical elements are the rope ends T0 and T3 (flat 0 and 5). T1 = Z needs T2 = 0, i.e.
# the contact-2 cap T1 <= lam xi2 (T2 + T3)/2 at T1 = T3: lam xi2 >= 2 (likewise T2 = Z
# needs lam xi1 >= 2), so below those the rope ends are the only critical elements.
# Breaking T0 frees fibre 0's start: Z = T0 = 0 and the cone is {0}.


@pytest.mark.parametrize(("xi1", "xi2"), [(1.0, 0.5), (1.0, 1.0), (0.3, 2.0)])
def test_splice_strength_by_hand(xi1, xi2):
    net = splice(xi1, xi2)
    lc = splice_lam_c(xi1, xi2)
    assert strength(net, lc * (1 - 1e-6)).strength == 0.0
    for f in (1 + 1e-6, 1.3, 1.9 / (lc * max(xi1, xi2))):
        if f <= 1:
            continue
        res = strength(net, lc * f)
        assert res.strength == pytest.approx(0.5, abs=1e-12)
        np.testing.assert_array_equal(res.critical, [0, 5])
        assert res.check.ok
        assert res.T[0] == pytest.approx(1) and res.T[5] == pytest.approx(1)
        assert res.T[1] + res.T[4] == pytest.approx(1, abs=1e-12)  # T1 + T2 = Z
    # far above, T1 (or T2) may reach Z too; the strength stays 1/2
    assert strength(net, 10 / min(xi1, xi2)).strength == pytest.approx(0.5, abs=1e-12)


@pytest.mark.parametrize("tie_break", ["index", "random"])
def test_splice_one_break_unlocks(tie_break):
    net = splice(1.0, 0.5)
    fr = progressive_failure(net, 1.5 * splice_lam_c(1.0, 0.5), tie_break=tie_break, seed=3)
    np.testing.assert_allclose(fr.strengths, [0.5, 0.0], atol=1e-12)
    assert fr.n_breaks == 1 and fr.collapsed and fr.proof == "forced_zeros"
    assert fr.breaks.element.iloc[0] in (0, 5)
    if tie_break == "index":
        assert fr.breaks.element.iloc[0] == 0 and fr.breaks.position.iloc[0] == 0.0
    # the broken network itself: fibre 0's start is now free and nothing is held
    broken = break_element(net, 0)
    assert broken.free_start[0] and strength(broken, 10.0).strength == 0.0


# ------------------------------------------------------------------ a two-fibre ring
#
# Two rows of one fibre each, N = 4, L = 4 (periodic), fibre 1 shifted by 2 columns;
# fibre 0 = (0, a1, a2, a3, 0), fibre 1 = (0, b1, b2, b3, 0). Columns 0..3 pair
# (f0 k1, f1 k3), (f0 k2, f1 k4), (f0 k3, f1 k1), (f0 k4, f1 k2), over-wrapped by
# f1, f0, f0, f1. The load F through every cross-section is a1 + b3 = a2 = a3 + b1 = b2,
# so sum T = 4 F over 10 elements. With F = 1, a1 = x, a3 = y the caps read
# x <= lam (2 - x)/2, 1 - x <= lam (1 + x)/2 (and the same for y):
# (2 - lam)/(2 + lam) <= x <= 2 lam/(2 + lam), feasible iff lam >= 2/3 = lam_c.
# For 2/3 <= lam < 2: strength = 4/10, and 0 < x, y < 1, so the only critical elements are
# the middles a2 and b2 (flat 2 and 7); breaking either sets F = 0: one break unlocks.
# Breaking a1 also unlocks there (x > 0 is needed), but not at lam >= 2, where the caps
# hold for every T >= 0 and F = 1 survives with a1 = 0.


def ring() -> ContactNetwork:
    return ContactNetwork(
        N=[4, 4], free_start=[True, True], free_end=[True, True],
        fiber_a=[0, 0, 0, 0], k_a=[1, 2, 3, 4], fiber_b=[1, 1, 1, 1], k_b=[3, 4, 1, 2],
        over_a=[False, True, True, False], xi=[1.0, 1.0, 1.0, 1.0], meta={"builder": "ring"})


def test_ring_threshold_by_hand():
    res = threshold(ring())
    assert res.lam == pytest.approx(2 / 3, rel=1e-9)


@pytest.mark.parametrize("lam", [2 / 3 * (1 + 1e-6), 1.0, 1.9])
def test_ring_strength_and_critical_by_hand(lam):
    res = strength(ring(), lam)
    assert res.strength == pytest.approx(0.4, abs=1e-12)
    np.testing.assert_array_equal(res.critical, [2, 7])
    x, y = res.T[1], res.T[3]
    assert (2 - lam) / (2 + lam) - 1e-9 <= x <= 2 * lam / (2 + lam) + 1e-9
    assert (2 - lam) / (2 + lam) - 1e-9 <= y <= 2 * lam / (2 + lam) + 1e-9
    assert res.T[1] + res.T[8] == pytest.approx(1) and res.T[3] + res.T[6] == pytest.approx(1)
    assert strength(ring(), 2 / 3 * (1 - 1e-6)).strength == 0.0


@pytest.mark.parametrize("tie_break", ["index", "random"])
def test_ring_one_break_in_the_middle_unlocks(tie_break):
    fr = progressive_failure(ring(), 1.0, tie_break=tie_break, seed=0)
    np.testing.assert_allclose(fr.strengths, [0.4, 0.0], atol=1e-12)
    assert fr.n_breaks == 1 and fr.collapsed and fr.proof in ("forced_zeros", "farkas")
    assert fr.breaks.position.iloc[0] == 0.5 and fr.breaks.n_critical.iloc[0] == 2
    rec = fr.record()
    assert rec["n_breaks"] == 1 and rec["strength"] == pytest.approx(0.4)
    assert rec["breaks_per_fiber"] == 0.5 and rec["lam"] == 1.0 and "seconds" in rec


def test_ring_break_elsewhere_by_hand():
    net = ring()
    assert strength(break_element(net, 2), 1.0).strength == 0.0
    assert strength(break_element(net, 1), 1.0).strength == 0.0  # x > 0 is needed
    # a cut adds an (empty) element: the mean over 11 elements, the same load 4 F = 4
    assert strength(break_element(net, 1), 2.5).strength == pytest.approx(4 / 11, abs=1e-12)
    assert strength(break_element(net, 1), 2.5).load_per_row == pytest.approx(0.5, abs=1e-12)
    assert strength(break_element(net, 7), 2.5).strength == 0.0
    cut = break_element(net, 2)
    np.testing.assert_array_equal(cut.N, [2, 4, 2])
    assert cut.free_end[0] and cut.free_start[2]
    np.testing.assert_array_equal(cut.fiber_a, [0, 0, 2, 2])
    np.testing.assert_array_equal(cut.k_a, [1, 2, 1, 2])


# ------------------------------------------------------------------ yarns


def small_yarns():
    out = []
    for seed in range(6):
        net = yarn(10 + 2 * (seed % 3), 4 + 2 * (seed % 2), 2, sigma=0.3, seed=seed)
        lc = threshold(net).lam
        out.append((net, lc))
    return out


@pytest.fixture(scope="module")
def yarns():
    return small_yarns()


def linprog_strength(net, lam):
    """The same LP by scipy's linprog from the cone's matrices (another model build)."""
    c = tension_cone(net)
    A_ub = sp.vstack([c.D - lam * c.M, -c.D - lam * c.M]).tocsr()
    bounds = [(0, 0) if z else (0, 1) for z in c.fixed]
    r = linprog(-np.ones(c.n_elements), A_ub=A_ub, b_ub=np.zeros(A_ub.shape[0]),
                A_eq=c.E, b_eq=np.zeros(c.n_contacts), bounds=bounds, method="highs")
    assert r.status == 0
    return -r.fun / c.n_elements


def test_strength_agrees_with_linprog(yarns):
    for net, lc in yarns:
        for f in (1.2, 2.0, 5.0):
            ours = strength(net, f * lc)
            assert ours.check.ok
            assert ours.strength == pytest.approx(linprog_strength(net, f * lc), abs=1e-8)


def test_load_is_the_same_through_every_cross_section(yarns):
    # balance at every contact: the tension through each column boundary is F
    for net, lc in yarns:
        m = net.meta["m"]
        res = strength(net, 1.5 * lc)
        col_of = np.repeat(np.arange(net.n_contacts // (m // 2)), m // 2)
        L = col_of.max() + 1
        col = {}
        for c in range(net.n_contacts):
            col[(net.fiber_a[c], net.k_a[c])] = col_of[c]
            col[(net.fiber_b[c], net.k_b[c])] = col_of[c]
        F = np.zeros(L)
        for f in range(net.n_fibers):
            for e in range(1, net.N[f]):  # element e spans the boundary after contact e
                F[col[(f, e)]] += res.T[net.element(f, e)]
        np.testing.assert_allclose(F, F[0], atol=1e-9)
        assert F[0] / m == pytest.approx(res.load_per_row, abs=1e-12)
        assert res.T.sum() == pytest.approx(L * F[0], abs=1e-8)


def relabel(net, perm_f, perm_c, swap, reverse):
    """The same network written otherwise: fibres renumbered by ``perm_f`` (new id of
    old fibre i is perm_f[i]), contacts reordered by ``perm_c`` and their sides swapped
    where ``swap``, and (``reverse``) every fibre read backwards (k -> N + 1 - k, ends
    swapped): the yarn seen from its other end. (Reversing only some fibres is another
    network: balance ``D_a + D_b = 0`` takes every fibre along the same axis.)"""
    N = np.empty_like(net.N)
    N[perm_f] = net.N
    rev = np.full(net.n_fibers, bool(reverse))
    fs, fe = np.where(rev, net.free_end, net.free_start), np.where(rev, net.free_start,
                                                                   net.free_end)
    FS, FE = np.empty_like(fs), np.empty_like(fe)
    FS[perm_f], FE[perm_f] = fs, fe

    def side(fib, k):
        return perm_f[fib], np.where(rev[fib], net.N[fib] + 1 - k, k)

    fa, ka = side(net.fiber_a, net.k_a)
    fb, kb = side(net.fiber_b, net.k_b)
    over_a = net.over_a.copy()
    fa, fb = np.where(swap, fb, fa), np.where(swap, fa, fb)
    ka, kb = np.where(swap, kb, ka), np.where(swap, ka, kb)
    over_a = np.where(swap, ~over_a, over_a)
    p = perm_c
    return ContactNetwork(N=N, free_start=FS, free_end=FE, fiber_a=fa[p], k_a=ka[p],
                          fiber_b=fb[p], k_b=kb[p], over_a=over_a[p], xi=net.xi[p],
                          symmetrized=net.symmetrized)


def test_strength_invariant_under_relabelling(yarns):
    rng = np.random.default_rng(42)
    for net, lc in yarns:
        for reverse in (False, True, True):
            other = relabel(net, rng.permutation(net.n_fibers), rng.permutation(net.n_contacts),
                            rng.random(net.n_contacts) < 0.5, reverse)
            for f in (1.1, 3.0):
                assert strength(other, f * lc).strength == pytest.approx(
                    strength(net, f * lc).strength, abs=1e-9)


def test_cutting_the_fibre_is_fixing_the_element_at_zero(yarns):
    rng = np.random.default_rng(7)
    for net, lc in yarns:
        lam = 2 * lc
        for _ in range(3):
            interior = np.flatnonzero(~tension_cone(net).fixed)
            el = int(rng.choice(interior))
            cut = break_element(net, el)
            assert cut.n_fibers == net.n_fibers + 1 and cut.N.sum() == net.N.sum()
            lp = StrengthLP(net, lam)
            lp.solve()
            lp.fix_zero([el])
            # the same load (sum T), over one more (empty) element in the cut network
            assert lp.solve().strength * net.n_elements == pytest.approx(
                strength(cut, lam).strength * cut.n_elements, abs=1e-8)


def test_failure_is_monotone_and_ends_proven(yarns):
    for net, lc in yarns:
        for f in (1.5, 3.0):
            fr = progressive_failure(net, f * lc, seed=1)
            assert fr.collapsed and fr.proof in ("forced_zeros", "farkas", "solver")
            assert fr.strengths[-1] == 0 and fr.strengths[0] > 0
            assert np.all(np.diff(fr.strengths) <= 1e-9)
            assert fr.n_breaks == len(fr.strengths) - 1 >= 1
            assert fr.breaks.position.between(0, 1).all()
            assert fr.breaks.piece_position.between(0, 1).all()
            # replaying the breaks on the network itself gives the same strengths
            cur = net
            for k, row in enumerate(fr.breaks.itertuples(), start=1):
                # the k-th broken element, re-indexed in the cut network
                el = _reindex(net, cur, row.fiber, row.e)
                cur = break_element(cur, el)
                # strengths stay means over the original elements (same load)
                assert strength(cur, f * lc).strength * cur.n_elements == pytest.approx(
                    fr.strengths[k] * net.n_elements, abs=1e-8)


def _reindex(orig, cur, fiber, e):
    """Flat index in ``cur`` of element ``e`` of original fibre ``fiber``: the pieces of
    a fibre are ``fiber`` (its first part) and later fibres, in the order they were cut;
    find the piece whose contacts hold original positions around ``e``."""
    # map original (fiber, k) -> (piece, k') through the contacts, which keep their order
    for c in range(orig.n_contacts):
        for side in ("a", "b"):
            if getattr(orig, f"fiber_{side}")[c] == fiber and getattr(orig, f"k_{side}")[c] == e:
                piece, k = getattr(cur, f"fiber_{side}")[c], getattr(cur, f"k_{side}")[c]
                return int(cur.element(piece, k))  # the element after contact e
    raise AssertionError("element 0 of a fibre is never critical in a yarn")


def test_warm_and_cold_agree_on_the_unbroken_strength(yarns):
    net, lc = yarns[0]
    warm = progressive_failure(net, 2 * lc, tie_break="index")
    cold = progressive_failure(net, 2 * lc, tie_break="index", warm=False)
    assert warm.strengths[0] == pytest.approx(cold.strengths[0], abs=1e-12)
    assert warm.collapsed and cold.collapsed


def test_bad_arguments():
    net = splice(1.0, 1.0)
    with pytest.raises(ValueError, match="lam must be finite and > 0"):
        strength(net, 0.0)
    with pytest.raises(ValueError, match="rule must be one of"):
        progressive_failure(net, 1.0, rule="weakest")
    with pytest.raises(ValueError, match="tie_break must be one of"):
        progressive_failure(net, 1.0, tie_break="first")
    with pytest.raises(ValueError, match="element must be in 0..5"):
        break_element(net, 6)
    with pytest.raises(TypeError, match="ContactNetwork or Cone"):
        strength("net", 1.0)


def test_no_banner_on_stdout():
    code = ("from polycone import yarn, progressive_failure\n"
            "progressive_failure(yarn(8, 4, 2, seed=1), 2.0)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout == ""


@pytest.mark.slow
def test_round_off_tensions_are_polished_away():
    # a failure run at N = 128 where a basic column fixed at 0 came back as 1.3e-12,
    # failing the contact-relative balance check (1.3e-6) until polished to exact 0
    seed = np.random.SeedSequence(2018).spawn(100)[31]
    net = yarn(128, 6, 2, seed=seed)
    tie = np.random.default_rng(np.random.SeedSequence(seed.entropy, spawn_key=(31, 1)))
    fr = progressive_failure(net, 3 * threshold(net).lam, seed=tie, strict=True)
    assert fr.collapsed and fr.n_unchecked == 0 and fr.max_residual < 1e-9
