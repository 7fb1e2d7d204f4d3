"""perron_root against a dense reference (the mutation pass's survivors in perron.py).

On small self-coupled fibres, ``A = B M`` is built column by column from
:meth:`PerronOperator.matvec`, and its strongly connected components, block roots and
reachability are computed independently (scipy's csgraph, dense eigenvalues, a dense
transitive closure). :func:`perron_root` must agree: the root and its proven bracket,
the count of blocks with a nonzero root, the dominant block (and, among tied blocks,
one that no other tied block rests on), the Perron vector's normalization and support,
and the contact of a local lock.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.csgraph import connected_components

from polycone import self_coupled_fiber, tension_cone, threshold
from polycone.perron import PerronOperator, perron_root
from polycone.transforms import scale_xi

#: (N, sigma, seed): Perron roots of blocks (sigma > 0) and tied local locks (sigma = 0)
CASES = [(40, 0.5, 0), (40, 0.5, 1), (60, 0.3, 2), (8, 0.0, 912442), (16, 0.0, 913055),
         (24, 0.0, 5), (30, 0.2, 7)]


def _dense(op: PerronOperator) -> np.ndarray:
    return np.column_stack([op.matvec(e) for e in np.eye(op.n)])


def _reference(A: np.ndarray):
    """Labels, block roots, and ``rests[i, j]``: block i's tension can rest on block j
    (a path from an element of i to one of j in the graph ``A[k, e] > 0``)."""
    n_comp, lab = connected_components(A > 0, directed=True, connection="strong")
    roots = np.zeros(n_comp)
    for c in range(n_comp):
        idx = np.flatnonzero(lab == c)
        sub = A[np.ix_(idx, idx)]
        roots[c] = sub[0, 0] if idx.size == 1 else np.max(np.linalg.eigvals(sub).real)
    reach = (A > 0) | np.eye(A.shape[0], dtype=bool)
    for _ in range(int(np.ceil(np.log2(A.shape[0]))) + 1):  # transitive closure
        reach = reach | ((reach.astype(int) @ reach.astype(int)) > 0)
    rests = np.zeros((n_comp, n_comp), dtype=bool)
    for i in range(n_comp):
        rests[i] = [reach[np.ix_(lab == i, lab == j)].any() for j in range(n_comp)]
    return lab, roots, rests


@pytest.fixture(scope="module", params=CASES, ids=[f"N{N}-s{s}-{seed}" for N, s, seed in CASES])
def case(request):
    N, sigma, seed = request.param
    net = self_coupled_fiber(N, sigma=sigma, seed=seed)
    op = PerronOperator(tension_cone(net))
    A = _dense(op)
    return net, op, A, perron_root(op), _reference(A)


def test_root_and_its_bracket(case):
    _, _, A, root, (_, roots, _) = case
    rho = float(np.max(roots))
    assert rho > 0
    assert root.rho == pytest.approx(rho, rel=1e-11)
    # the proven bracket holds the root (dense eigenvalues are good to ~1e-14 here)
    assert root.rho_lower <= rho * (1 + 1e-13) and root.rho_upper >= rho * (1 - 1e-13)
    assert root.rho_lower <= root.rho <= root.rho_upper
    assert root.rho_upper - root.rho_lower <= 1e-9 * rho  # and is narrow
    assert root.rho_upper <= rho * (1 + 1e-9)


def test_blocks_and_the_dominant_one(case):
    _, _, _, root, (lab, roots, rests) = case
    # the same partition into strongly connected components
    pairs = set(zip(root.labels.tolist(), lab.tolist(), strict=True))
    assert len(pairs) == len(set(lab.tolist())) == len(set(root.labels.tolist()))
    assert root.n_blocks == int(np.count_nonzero(roots > 0))
    mapping = dict(pairs)
    ours = np.array([roots[mapping[c]] for c in range(root.block_rho.size)])
    assert root.block_rho == pytest.approx(ours, rel=1e-11, abs=1e-300)
    dom = mapping[root.dominant]
    tied = np.flatnonzero(roots == roots[dom]) if root.block_size == 1 else [dom]
    assert roots[dom] == pytest.approx(np.max(roots), rel=1e-11)
    # among tied blocks, no other tied block's tension rests on the one chosen
    assert not any(rests[t, dom] for t in tied if t != dom)
    assert root.block_size == int(np.count_nonzero(lab == dom))


def test_perron_vector(case):
    _, _, A, root, _ = case
    v = root.v
    block = root.labels == root.dominant
    assert np.all(v >= 0) and np.max(v) == 1.0
    assert np.all(v[~block] == 0) and np.all(v[block] > 0)
    Av = A[np.ix_(block, block)] @ v[block]
    np.testing.assert_allclose(Av, root.rho * v[block], rtol=1e-9, atol=1e-12)


def test_local_lock_names_its_contact(case):
    net, op, A, root, _ = case
    if root.block_size != 1:
        assert root.local_lock == -1
        return
    k = int(np.flatnonzero(root.labels == root.dominant)[0])
    assert root.rho == A[k, k]
    c = root.local_lock
    assert 0 <= c < net.n_contacts
    # a local lock: the contact's cap alone feeds the element, lam_c = 2 / xi_c exactly
    assert root.rho == pytest.approx(net.xi[c] / 2, rel=1e-15)
    assert threshold(net, method="perron").lam == 2.0 / net.xi[c]


@pytest.mark.parametrize(("scale", "tol"), [(1e4, 1e-12), (1e-4, 1e-12), (1.0, 1e-6)])
def test_bracket_holds_at_any_scale_and_tolerance(scale, tol):
    """A -> c A (xi -> c xi) scales the bracket with it, rounding margin included; a
    looser ``tol`` leaves a wider bracket that must still hold the root."""
    net = scale_xi(self_coupled_fiber(40, sigma=0.5, seed=0), scale)
    op = PerronOperator(tension_cone(net))
    root = perron_root(op, tol=tol)
    _, roots, _ = _reference(_dense(op))
    rho = float(np.max(roots))
    assert root.rho_lower <= rho * (1 + 1e-13) and root.rho_upper >= rho * (1 - 1e-13)
    assert root.rho_upper - root.rho_lower <= max(tol, 1e-9) * rho


class _Tied:
    """A stand-in operator (what :func:`perron_root` reads): three 1x1 blocks with the
    same root, the tension of block 1 resting on blocks 0 and 2, nothing on block 1."""

    diag = np.array([0.5, 0.5, 0.5])
    diag_contact = np.array([4, 5, 6])
    n, n_products = 3, 0

    def components(self):
        return 3, np.arange(3)

    def reach(self, mask):
        # elements from which mask is reached: block 1 reaches blocks 0 and 2
        mask = np.asarray(mask, bool)
        return mask | np.array([False, bool(mask[0] or mask[2]), False])


def test_tied_blocks_give_the_one_no_other_rests_on():
    r = perron_root(_Tied())
    assert r.dominant == 1 and r.local_lock == 5 and r.rho == 0.5


def test_caps_are_the_cap_matrix_product():
    net = self_coupled_fiber(30, sigma=0.4, seed=3)
    op = PerronOperator(tension_cone(net))
    x = np.random.default_rng(0).uniform(0.1, 1.0, op.n)
    caps = op.caps(x)
    assert caps.shape == (op.M.shape[0],)
    np.testing.assert_allclose(caps, op.M @ x, rtol=1e-14)
