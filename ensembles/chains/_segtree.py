"""A segment tree over the Gibbs kernel's slot array: range add and range min in O(log n).

The engine of the ``'tree'`` layout of :class:`ensembles.chains.kernels.GibbsKernel`
(see that module for the slot array ``V``). The slots are cut into *leaves* of ``L``
consecutive slots, and a perfect binary tree of ``n`` (a power of two) leaves is kept in
two flat arrays of length ``2 n``, heap-ordered (node ``p`` has children ``2p`` and
``2p + 1``, the leaves are nodes ``n .. 2n - 1``, node 0 is unused and stays 0):

* ``tag[p]``: an add applied to every slot under node ``p`` and not pushed down (never
  pushed: no operation moves a tag, so there is no push step and no recursion);
* ``tmin[p]``: the minimum of the slots under ``p`` *including* the tags of ``p`` and
  of its descendants, excluding those of its strict ancestors. For a leaf ``k`` that is
  ``min(V[kL .. kL + L - 1]) + tag[n + k]``; for an inner node
  ``min(tmin[2p], tmin[2p + 1]) + tag[p]`` (padding leaves beyond the last slot, and node
  0, read for "no node", hold ``inf``).

The true value of slot ``i`` is ``V[i]`` plus the tags of leaf ``i // L`` and of all its
ancestors. A range operation scans the (at most two) partial leaves at its ends, in
O(L), and walks the O(log n) canonical nodes between them bottom-up; a query combines
two nodes only when they are siblings, so that their pending ancestor tags are the same
(added on the way up). ``L = 1`` is the plain segment tree; ``L`` of a few cache lines
keeps the end scans vectorized and the tree ``L`` times smaller.

Floating point: the true value is summed in another order than a scan's ``V[i]``, so a
chain on the tree agrees with the same chain on a scan to rounding, not bit for bit; a
chain on the tree is bit for bit itself, whatever pieces it is advanced in (the arrays
hold everything). All functions are ``@njit(cache=True, nogil=True)``.

Numba's cache checks only the file of the function it compiled: the kernels' cached
step functions carry a copy of this code, so after editing this module touch
``kernels.py`` too (or clear ``__pycache__``), or they run the old tree.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["n_leaves", "tree_build", "tree_get", "tree_get2", "tree_range_add",
           "tree_range_min", "tree_set"]

# as in the kernels: reassociation lets LLVM vectorize the leaf scans (min is exact in any
# order); infinities stay valid (no 'ninf')
_FAST = {"nnan", "nsz", "reassoc", "arcp", "contract"}


def n_leaves(n_slots: int, leaf: int) -> int:
    """Leaves of the perfect tree over ``n_slots`` slots, ``leaf`` per leaf: the least
    power of two ``>= ceil(n_slots / leaf)``. The tree arrays have ``2 n_leaves`` entries."""
    if leaf < 1:
        raise ValueError(f"leaf must be an integer >= 1, got {leaf!r}")
    need = max(1, -(-int(n_slots) // int(leaf)))
    return 1 << (need - 1).bit_length()


@njit(cache=True, nogil=True, fastmath=_FAST)
def _scan_min(V, a, b):
    mn = np.inf
    for i in range(a, b + 1):
        mn = min(mn, V[i])
    return mn


@njit(cache=True, nogil=True)
def _leaf_min(V, tag, tmin, L, k):
    """Recompute ``tmin`` of leaf ``k`` from its slots (the last leaf may be short)."""
    n = tmin.shape[0] // 2
    tmin[n + k] = _scan_min(V, k * L, min((k + 1) * L, V.shape[0]) - 1) + tag[n + k]


@njit(cache=True, nogil=True)
def _pull(tag, tmin, p, q):
    """Recompute ``tmin`` on the paths from nodes ``p`` and ``q`` (one level) to the root."""
    while p > 1:
        p >>= 1
        q >>= 1
        tmin[p] = min(tmin[2 * p], tmin[2 * p + 1]) + tag[p]
        tmin[q] = min(tmin[2 * q], tmin[2 * q + 1]) + tag[q]  # (p again, once they meet)


@njit(cache=True, nogil=True)
def _pull1(tag, tmin, p):
    """Recompute ``tmin`` on the path from node ``p`` (one level up) to the root."""
    while p > 1:
        p >>= 1
        tmin[p] = min(tmin[2 * p], tmin[2 * p + 1]) + tag[p]


@njit(cache=True, nogil=True)
def _above(tag, p):
    """The sum of the tags of the strict ancestors of node ``p``."""
    s = 0.0
    while p > 1:
        p >>= 1
        s += tag[p]
    return s


@njit(cache=True, nogil=True)
def tree_build(V, tag, tmin, L):
    """Make the tree of the slot values ``V`` (all tags 0)."""
    n = tmin.shape[0] // 2
    n_used = -(-V.shape[0] // L)
    for p in range(2 * n):
        tag[p] = 0.0
    for k in range(n):
        if k < n_used:
            _leaf_min(V, tag, tmin, L, k)
        else:
            tmin[n + k] = np.inf
    for p in range(n - 1, 0, -1):
        tmin[p] = min(tmin[2 * p], tmin[2 * p + 1])
    tmin[0] = np.inf


@njit(cache=True, nogil=True, fastmath=_FAST)
def tree_range_min(V, tag, tmin, L, a, b):
    """Minimum of the true values of slots ``a..b`` (inclusive, ``a <= b``)."""
    n = tmin.shape[0] // 2
    ka = a // L
    kb = b // L
    if ka == kb:
        return _scan_min(V, a, b) + tag[n + ka] + _above(tag, n + ka)
    # pl, pr: the ancestors of leaves ka and kb at the current level; resl (resr) is the
    # least value met under pl (pr), with the tags of pl (pr) and below. While pl + 1 <
    # pr, the nodes between them are the range: a right sibling pl + 1 lies in it (same
    # ancestors as pl, so it joins resl), likewise a left sibling pr - 1.
    resl = _scan_min(V, a, (ka + 1) * L - 1) + tag[n + ka]
    resr = _scan_min(V, kb * L, b) + tag[n + kb]
    pl = n + ka
    pr = n + kb
    # Up to the root whatever the range, without a branch: whether a side takes its
    # sibling is a coin flip per level, which a branch (or the select LLVM turns into
    # one) mispredicts half the time. A sibling not taken is read as node 0, whose tmin
    # is +inf (measured 3x faster than branches). pl + 1 and pr - 1 are valid nodes.
    while pl > 1:
        inside = np.int64(pl + 1 < pr)
        resl = min(resl, tmin[(pl + 1) * (inside & (1 - (pl & 1)))])
        resr = min(resr, tmin[(pr - 1) * (inside & pr & 1)])
        pl >>= 1
        pr >>= 1
        resl += tag[pl]
        resr += tag[pr]
    return min(resl, resr)


@njit(cache=True, nogil=True)
def tree_range_add(V, tag, tmin, L, a, b, x):
    """Add ``x`` to the true values of slots ``a..b`` (inclusive, ``a <= b``)."""
    n = tmin.shape[0] // 2
    ka = a // L
    kb = b // L
    if ka == kb:
        for i in range(a, b + 1):
            V[i] += x
        _leaf_min(V, tag, tmin, L, ka)
        _pull1(tag, tmin, n + ka)
        return
    for i in range(a, (ka + 1) * L):
        V[i] += x
    _leaf_min(V, tag, tmin, L, ka)
    for i in range(kb * L, b + 1):
        V[i] += x
    _leaf_min(V, tag, tmin, L, kb)
    # the nodes strictly between the paths of leaves ka and kb get the add as a tag (as
    # in tree_range_min, branch-free: a node not in the range gets + x * 0.0, which
    # changes nothing, x being finite); the nodes on the two paths are the ones that overlap the
    # range in part, recomputed from their children on the way up
    pl = n + ka
    pr = n + kb
    while pl > 1:
        inside = np.int64(pl + 1 < pr)
        xl = x * float(inside & (1 - (pl & 1)))
        tag[pl + 1] += xl
        tmin[pl + 1] += xl
        xr = x * float(inside & pr & 1)
        tag[pr - 1] += xr
        tmin[pr - 1] += xr
        pl >>= 1
        pr >>= 1
        tmin[pl] = min(tmin[2 * pl], tmin[2 * pl + 1]) + tag[pl]
        tmin[pr] = min(tmin[2 * pr], tmin[2 * pr + 1]) + tag[pr]


@njit(cache=True, nogil=True)
def tree_get(V, tag, L, i):
    """The true value of slot ``i``."""
    p = tag.shape[0] // 2 + i // L
    return V[i] + tag[p] + _above(tag, p)


@njit(cache=True, nogil=True)
def tree_get2(V, tag, L, i, j):
    """The true values of slots ``i`` and ``j``, as two :func:`tree_get` (the same
    doubles), on one walk up: the two leaves are at the same depth, so the two sums of
    ancestor tags go up side by side and their loads overlap."""
    p0 = tag.shape[0] // 2 + i // L
    q0 = tag.shape[0] // 2 + j // L
    p, q = p0, q0
    sp = 0.0
    sq = 0.0
    while p > 1:
        p >>= 1
        q >>= 1
        sp += tag[p]
        sq += tag[q]
    return V[i] + tag[p0] + sp, V[j] + tag[q0] + sq


@njit(cache=True, nogil=True)
def tree_set(V, tag, tmin, L, i, x):
    """Set the true value of slot ``i`` to ``x``."""
    k = i // L
    p = tmin.shape[0] // 2 + k
    V[i] = x - (tag[p] + _above(tag, p))
    _leaf_min(V, tag, tmin, L, k)
    _pull1(tag, tmin, p)
