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
  ``min(tmin[2p], tmin[2p + 1]) + tag[p]`` (padding leaves beyond the last slot: ``inf``).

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
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["n_leaves", "tree_build", "tree_get", "tree_range_add", "tree_range_min",
           "tree_set"]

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
        if q != p:
            tmin[q] = min(tmin[2 * q], tmin[2 * q + 1]) + tag[q]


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


@njit(cache=True, nogil=True)
def tree_range_min(V, tag, tmin, L, a, b):
    """Minimum of the true values of slots ``a..b`` (inclusive, ``a <= b``)."""
    n = tmin.shape[0] // 2
    ka = a // L
    kb = b // L
    if ka == kb:
        return _scan_min(V, a, b) + tag[n + ka] + _above(tag, n + ka)
    # resl: min over what was met on the left, all of it under node l - 1, with the tags
    # of l - 1 and below; resr: likewise under node r (the range is [l, r) in nodes)
    resl = _scan_min(V, a, (ka + 1) * L - 1) + tag[n + ka]
    resr = _scan_min(V, kb * L, b) + tag[n + kb]
    l = n + ka + 1
    r = n + kb
    while l < r:
        if l & 1:  # l is a right child: its sibling l - 1 holds resl, same ancestors
            resl = min(resl, tmin[l])
            l += 1
        if r & 1:  # r - 1 is a left child, sibling of r
            r -= 1
            resr = min(resr, tmin[r])
        l >>= 1
        r >>= 1
        resl += tag[l - 1]
        resr += tag[r]
    pl = l - 1
    pr = r
    while pl != pr:  # climb both sides to their common ancestor, adding the tags met
        pl >>= 1
        pr >>= 1
        resl += tag[pl]
        resr += tag[pr]
    return min(resl, resr) + _above(tag, pl)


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
        _pull(tag, tmin, n + ka, n + ka)
        return
    for i in range(a, (ka + 1) * L):
        V[i] += x
    _leaf_min(V, tag, tmin, L, ka)
    for i in range(kb * L, b + 1):
        V[i] += x
    _leaf_min(V, tag, tmin, L, kb)
    l = n + ka + 1
    r = n + kb
    while l < r:  # the canonical nodes of the leaves strictly between ka and kb
        if l & 1:
            tag[l] += x
            tmin[l] += x
            l += 1
        if r & 1:
            r -= 1
            tag[r] += x
            tmin[r] += x
        l >>= 1
        r >>= 1
    # every node that overlaps the range only in part is an ancestor of leaf ka or kb
    _pull(tag, tmin, n + ka, n + kb)


@njit(cache=True, nogil=True)
def tree_get(V, tag, L, i):
    """The true value of slot ``i``."""
    p = tag.shape[0] // 2 + i // L
    return V[i] + tag[p] + _above(tag, p)


@njit(cache=True, nogil=True)
def tree_set(V, tag, tmin, L, i, x):
    """Set the true value of slot ``i`` to ``x``."""
    k = i // L
    p = tmin.shape[0] // 2 + k
    V[i] = x - (tag[p] + _above(tag, p))
    _leaf_min(V, tag, tmin, L, k)
    _pull(tag, tmin, p, p)
