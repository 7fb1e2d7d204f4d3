"""The Gibbs kernel's slot layouts: 'scan', 'blocks' and the segment tree ('tree').

The layouts differ only in how a range minimum, a range add and a point get/set are done
on the interleaved slot array, so they sample one law and, from one state and one
generator, take the same steps up to rounding. The draws of 'scan' and 'blocks' are
pinned bit for bit to ``data/gibbs_golden.npz``, written by the kernels as they were
before the tree was added (``python tests/test_kernel_layouts.py`` rewrites it; do that
only for a deliberate change of the draws, and say so in the commit).
"""

from pathlib import Path

import numpy as np
import pytest

from ensembles.chains._segtree import (
    n_leaves,
    tree_build,
    tree_get,
    tree_range_add,
    tree_range_min,
    tree_set,
)
from ensembles.chains.kernels import GibbsKernel, make_kernel
from polycone import self_coupled_fiber, tension_polytope, threshold, yarn
from polycone.moves import move_set

GOLDEN = Path(__file__).resolve().parent / "data" / "gibbs_golden.npz"


def golden_polytopes():
    """A self-coupled fibre (one range per move) and a yarn with an overcomplete move set."""
    out = {}
    net = self_coupled_fiber(60, seed=5)
    # the LP threshold and setup the pinned draws were made with (the Perron root differs
    # in its last bits, and a Perron setup starts the chains elsewhere)
    out["fiber"] = (tension_polytope(net, 2 * threshold(net, method="lp").lam, setup="lp"),
                    None)
    net = yarn(8, 4, 2, seed=3)
    poly = tension_polytope(net, 2 * threshold(net).lam)
    out["yarn"] = (poly, move_set(poly, seed=9))
    return out


def golden_runs(polys) -> dict[str, np.ndarray]:
    """Fixed-seed chains of 'scan' and 'blocks' (two block sizes): R and the last z."""
    out = {}
    for name, (poly, moves) in polys.items():
        starts = poly.starts(2, seed=17)
        for label, block in (("scan", 0), ("blocks4", 4), ("blocksD", None)):
            kern = GibbsKernel(poly, poly.dim / poly.n_elements, block=block, moves=moves)
            for k in range(2):
                st = kern.start(starts[k], np.random.default_rng(100 + k))
                R, z = kern.advance(st, 40, poly.dim, store_z=True)
                out[f"{name}_{label}_{k}_R"] = R
                out[f"{name}_{label}_{k}_z"] = z[-1]
    return out


@pytest.fixture(scope="module")
def polys():
    return golden_polytopes()


def test_scan_and_blocks_draws_are_pinned(polys):
    ref = np.load(GOLDEN)
    new = golden_runs(polys)
    assert sorted(new) == sorted(ref.files)
    for key in ref.files:
        np.testing.assert_array_equal(new[key], ref[key], err_msg=key)


# ---------------------------------------------------------------- tree primitives


def _random_ops(rng, n_slots, leaf, n_ops, integer):
    """Random range adds / mins, point sets / gets on the tree and on a plain array."""
    n = n_leaves(n_slots, leaf)
    V = (rng.integers(-50, 50, n_slots) if integer else rng.normal(size=n_slots)).astype(float)
    V[rng.random(n_slots) < 0.1] = np.inf  # slots without a cap hold +inf
    ref = V.copy()
    tag, tmin = np.zeros(2 * n), np.empty(2 * n)
    tree_build(V, tag, tmin, leaf)
    tol = 0.0 if integer else 1e-12
    for _ in range(n_ops):
        a, b = sorted(rng.integers(0, n_slots, 2))
        op = rng.integers(4)
        x = float(rng.integers(-5, 6)) if integer else rng.normal()
        if op == 0:
            tree_range_add(V, tag, tmin, leaf, a, b, x)
            ref[a:b + 1] += x
        elif op == 1:
            got, want = tree_range_min(V, tag, tmin, leaf, a, b), ref[a:b + 1].min()
            assert got == want or abs(got - want) <= tol, (a, b, got, want)
        elif op == 2:
            x = np.inf if rng.random() < 0.05 else 10 * x
            tree_set(V, tag, tmin, leaf, a, x)
            ref[a] = x
        else:
            got = tree_get(V, tag, leaf, a)
            assert got == ref[a] or abs(got - ref[a]) <= tol
    assert tree_range_min(V, tag, tmin, leaf, 0, n_slots - 1) == pytest.approx(ref.min(),
                                                                              abs=tol)


@pytest.mark.parametrize("leaf", [1, 2, 3, 8])
@pytest.mark.parametrize("n_slots", [1, 2, 5, 16, 17, 100, 999])
def test_tree_primitives_match_an_array_exactly(n_slots, leaf):
    # integer values: every sum is exact, so the tree must be exact too
    _random_ops(np.random.default_rng(1000 * n_slots + leaf), n_slots, leaf, 3000, True)


@pytest.mark.parametrize("leaf", [1, 8])
def test_tree_primitives_match_an_array_on_reals(leaf):
    _random_ops(np.random.default_rng(leaf), 777, leaf, 5000, False)


def test_tree_sizes_and_bad_leaves():
    assert [n_leaves(s, 8) for s in (1, 8, 9, 16, 17, 1000)] == [1, 1, 2, 2, 4, 128]
    with pytest.raises(ValueError, match="leaf"):
        n_leaves(10, 0)


# ---------------------------------------------------------------- the tree kernel


def _kernels(poly, moves, lookahead=None):
    beta = poly.dim / poly.n_elements
    return (GibbsKernel(poly, beta, block=0, moves=moves, lookahead=lookahead),
            GibbsKernel(poly, beta, block=3, moves=moves, tree=True, lookahead=lookahead))


@pytest.mark.parametrize("lookahead", [1, 2])
@pytest.mark.parametrize("name", ["fiber", "yarn"])
def test_tree_takes_the_scan_steps_to_rounding(polys, name, lookahead):
    """From one state and one generator the tree and the scan draw the same chain: the
    same moves, chords to rounding (the tree sums a slot's adds in another order), at
    either lookahead."""
    poly, moves = polys[name]
    scan, tree = _kernels(poly, moves, lookahead)
    z0 = poly.starts(2, seed=3)[1]
    outs = []
    for kern in (scan, tree):
        st = kern.start(z0, np.random.default_rng(7))
        R, z = kern.advance(st, 300, 1, store_z=True)  # every step, for 300 steps
        outs.append((R, z, kern.counters(st)))
    np.testing.assert_allclose(outs[1][0], outs[0][0], rtol=1e-9)
    np.testing.assert_allclose(outs[1][1], outs[0][1], rtol=1e-9, atol=1e-9)
    assert outs[1][2] == outs[0][2]
    assert np.ptp(outs[0][0]) > 0  # the chain moved


def test_tree_in_pieces_and_restored_is_one_run(polys):
    poly, moves = polys["yarn"]
    _, tree = _kernels(poly, moves)
    z0 = poly.starts(1, seed=4)[0]
    one = tree.start(z0, np.random.default_rng(11))
    R_one, z_one = tree.advance(one, 30, 7, store_z=True)
    st = tree.start(z0, np.random.default_rng(11))
    R1, z1 = tree.advance(st, 10, 7, store_z=True)
    saved, rng_state = st.arrays(), st.rng.bit_generator.state
    rng = np.random.default_rng()
    rng.bit_generator.state = rng_state
    back = tree.restore(saved, rng)  # as from a chain file
    R2, z2 = tree.advance(back, 13, 7, store_z=True)
    R3, z3 = tree.advance(back, 7, 7, store_z=True)
    np.testing.assert_array_equal(np.r_[R1, R2, R3], R_one)
    np.testing.assert_array_equal(np.vstack([z1, z2, z3]), z_one)
    assert tree.counters(back) == tree.counters(one)
    for k, v in one.arrays().items():
        np.testing.assert_array_equal(back.arrays()[k], v, err_msg=k)


def test_auto_picks_the_tree_for_long_ranges(polys, monkeypatch):
    import ensembles.chains.kernels as K

    poly, _ = polys["fiber"]
    beta = poly.dim / poly.n_elements
    assert K.mean_range_slots(poly) < K.TREE_MIN_SLOTS
    assert make_kernel(poly, "auto", beta).name == "blocks"
    monkeypatch.setattr(K, "TREE_MIN_SLOTS", 0.5 * K.mean_range_slots(poly))
    assert make_kernel(poly, "auto", beta).name == "tree"
    assert make_kernel(poly, "auto", beta, block=5).name == "blocks"  # a block size: blocks


def test_kernel_names(polys):
    poly, moves = polys["fiber"]
    beta = poly.dim / poly.n_elements
    k = make_kernel(poly, "tree", beta)
    assert k.name == "tree" and k.tree and k.block >= 1
    assert make_kernel(poly, "tree", beta, block=2).block == 2
    assert make_kernel(poly, "scan", beta).name == "scan"
    with pytest.raises(ValueError, match="kernel must be .*'tree'"):
        make_kernel(poly, "segtree", beta)
    with pytest.raises(ValueError, match="block"):
        GibbsKernel(poly, beta, block=0, tree=True)
    with pytest.raises(ValueError, match="block"):
        GibbsKernel(poly, beta, block=-2)


if __name__ == "__main__":
    GOLDEN.parent.mkdir(exist_ok=True)
    np.savez(GOLDEN, **golden_runs(golden_polytopes()))
    print(f"wrote {GOLDEN}")


def test_lookahead_defaults_and_bad_values(polys):
    poly, moves = polys["fiber"]
    scan, tree = _kernels(poly, moves)
    assert (scan.lookahead, tree.lookahead) == (1, 2)
    with pytest.raises(ValueError, match="lookahead must be 1 or 2"):
        GibbsKernel(poly, 1.0, tree=True, lookahead=3)


@pytest.mark.parametrize("name", ["fiber", "yarn"])
def test_two_ahead_in_pieces_is_one_run_and_reads_the_generator_otherwise(polys, name):
    """Two moves ahead, the moves drawn ahead are part of the state: a chain in pieces
    (and restored from its arrays, or from arrays saved before the lookahead existed) is
    the chain at once; with the same generator it is another chain than one ahead."""
    poly, moves = polys[name]
    _, tree = _kernels(poly, moves, 2)
    _, tree1 = _kernels(poly, moves, 1)
    z0 = poly.starts(1, seed=4)[0]
    one = tree.start(z0, np.random.default_rng(11))
    R_one, _ = tree.advance(one, 30, 7)
    st = tree.start(z0, np.random.default_rng(11))
    R1, _ = tree.advance(st, 13, 7)
    assert (st.work.ahead >= 0).all()
    again = tree.restore(st.arrays(), st.rng)
    R2, _ = tree.advance(again, 17, 7)
    assert np.array_equal(np.concatenate([R1, R2]), R_one)
    old = {k: v for k, v in tree.start(z0, np.random.default_rng(0)).arrays().items()
           if k != "ahead"}
    assert tree.restore(old, np.random.default_rng(0)).work.ahead.tolist() == [-1, -1]
    other = tree1.start(z0, np.random.default_rng(11))
    assert not np.array_equal(tree1.advance(other, 30, 7)[0], R_one)
