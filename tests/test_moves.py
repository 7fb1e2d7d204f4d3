"""Move sets of the Gibbs samplers: every move a closure cycle, the set spans the cycle
space, its first moves are the polytope's basis, and it is reproducible from its seed."""

import numpy as np
import pytest

from polycone import self_coupled_fiber, tension_polytope, threshold, yarn
from polycone.moves import move_set, short_cycle_basis, short_cycles


def _poly(net):
    return tension_polytope(net, 2 * threshold(net).lam)


@pytest.fixture(scope="module", params=[(8, 4, 2, 3), (16, 6, 2, 5), (12, 4, 1, 0)],
                ids=lambda p: f"yarn{p}")
def poly(request):
    N, m, r, seed = request.param
    return _poly(yarn(N, m, r, seed=seed))


def _jumps(poly, tables, k):
    """Jumps of move ``k`` per element (tension change at each element boundary)."""
    T = np.zeros(poly.n_elements)
    for s in range(tables["seg_ptr"][k], tables["seg_ptr"][k + 1]):
        T[tables["seg_lo"][s]:tables["seg_hi"][s] + 1] += tables["seg_coef"][s]
    return T


def test_every_move_is_a_cycle_and_the_set_spans(poly):
    ms = move_set(poly, trees=2, local=3, seed=1)
    t = ms.tables
    d = poly.dim
    assert ms.n_basis == d and list(ms.kinds[:d]) == ["basis"] * d
    assert (ms.kinds == "tree").sum() == 2 * d and (ms.kinds == "local").sum() == 3 * d
    assert (ms.kinds == "window").sum() > 0
    # the first moves are the polytope's own basis, table for table
    for key in ("seg_lo", "seg_hi", "seg_coef", "mv_var", "mv_coef", "cap_c", "cap_h"):
        n = getattr(poly, key).size
        np.testing.assert_array_equal(t[key][:n], getattr(poly, key))
    # each move changes transfers z by a vector of the cycle space: its tension change,
    # the prefix sum of its jumps, ends at zero on every free end (closure) ...
    Z = np.zeros((ms.n_moves, poly.n_var))
    off = poly.net.offsets
    for k in range(ms.n_moves):
        Z[k, t["mv_var"][t["mv_ptr"][k]:t["mv_ptr"][k + 1]]] = \
            t["mv_coef"][t["mv_ptr"][k]:t["mv_ptr"][k + 1]]
        dT = _jumps(poly, t, k)
        assert np.allclose(dT[off[1:] - 1][poly.net.free_end], 0.0)
        np.testing.assert_allclose(t["g"][k], dT.sum(), atol=1e-9)
        np.testing.assert_allclose(dT, poly.tensions(Z[k]) - poly.tensions(0 * Z[k]),
                                   atol=1e-9)
    # ... and the set spans exactly the basis's space
    B = Z[:d]
    assert np.linalg.matrix_rank(B) == d == np.linalg.matrix_rank(Z)
    assert np.linalg.matrix_rank(np.vstack([B, Z[d:]])) == d


def test_short_basis_is_a_shorter_basis(poly):
    local = short_cycle_basis(poly)
    assert len(local) == poly.dim
    Z = np.zeros((len(local), poly.n_var))
    for k, cyc in enumerate(local):
        for v, cf in cyc.items():
            Z[k, v] = cf
    assert np.linalg.matrix_rank(Z) == poly.dim
    ms = move_set(poly, seed=0)
    assert ms.segment_work("local") < ms.segment_work("window") < ms.segment_work("basis")
    # a shortest cycle through a contact is never longer than its basis cycle
    assert all(w >= 0 for w, _ in short_cycles(poly))


def test_reproducible_and_seeded(poly):
    a, b, c = move_set(poly, seed=3), move_set(poly, seed=3), move_set(poly, seed=4)
    for key in a.tables:
        np.testing.assert_array_equal(a.tables[key], b.tables[key])
    assert any(a.tables[k].shape != c.tables[k].shape or not np.array_equal(a.tables[k],
               c.tables[k]) for k in a.tables)
    assert a.spec == {"trees": 0, "local": 4, "windows": [0.125, 0.25, 0.5], "seed": 3}


def test_self_coupled_keeps_its_basis_and_bad_trees_are_named():
    p = _poly(self_coupled_fiber(40, seed=2))
    ms = move_set(p, trees=16)
    assert ms.n_moves == p.dim and (ms.kinds == "basis").all()
    with pytest.raises(ValueError, match="trees"):
        move_set(p, trees=-1)
    with pytest.raises(ValueError, match="local"):
        move_set(p, local=True)
    with pytest.raises(ValueError, match="windows"):
        move_set(p, windows=(0.0,))


def test_sampler_records_its_moves(poly):
    from ensembles import max_entropy_slack

    r = max_entropy_slack(poly, target_rel_mcse=None, max_draws=50, seed=1, workers=1)
    assert r.record()["n_moves"] == r.n_moves > poly.dim
    r0 = max_entropy_slack(poly, target_rel_mcse=None, max_draws=50, seed=1, workers=1,
                           moves="basis")
    assert r0.n_moves == poly.dim
    with pytest.raises(ValueError, match="moves"):
        max_entropy_slack(poly, target_rel_mcse=None, max_draws=5, seed=1, moves="all")


def test_moves_leave_dead_branches_alone():
    p = _poly(yarn(64, 6, 2, seed=1000))  # 18 dead elements (tests/test_dead_branches.py)
    assert p.info["n_dead_elements"] > 0
    ms = move_set(p, trees=2, seed=0)
    for k in range(ms.n_moves):
        assert not np.any(_jumps(p, ms.tables, k)[p.zero])
