"""Numba loops of :mod:`polycone.perron`: the product with ``A`` and the component search.

Kept apart so that importing :mod:`polycone` does not load numba; each is O(N) or
O(N log N) on the structure of fibres that couple only to themselves (contacts as
intervals of elements).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def interval_sums(lo, hi, d, f_start, f_stop, out):
    """``out[k] = sum of d_c over lo_c <= k < hi_c``.

    Each element is summed from the end of its fibre with the smaller absolute partial
    sum, so that a tension near a free end is accurate relative to itself, not to the
    fibre's total transfer (one-sided prefix sums lose ~N^2 eps there)."""
    n = out.size
    jump = np.zeros(n + 1)
    ajump = np.zeros(n + 1)
    for c in range(lo.size):
        jump[lo[c]] += d[c]
        jump[hi[c]] -= d[c]
        a = abs(d[c])
        ajump[lo[c]] += a
        ajump[hi[c]] += a
    for f in range(f_start.size):
        s, e = f_start[f], f_stop[f]
        total = 0.0
        for k in range(s, e):
            total += ajump[k]
        fw = 0.0
        head = 0.0
        for k in range(s, e):
            fw += jump[k]
            head += ajump[k]
            out[k] = fw
            ajump[k] = head  # from here on: absolute mass up to and including k
        bw = 0.0
        for k in range(e - 1, s - 1, -1):
            if ajump[k] > total - ajump[k]:
                out[k] = bw  # the backward side has less mass
            bw -= jump[k]
    return out


@njit(cache=True, nogil=True)
def cap_products(indptr, indices, data, x, out):
    """``out = M x`` for ``M`` in CSR arrays."""
    for c in range(out.size):
        acc = 0.0
        for p in range(indptr[c], indptr[c + 1]):
            acc += data[p] * x[indices[p]]
        out[c] = acc
    return out


@njit(cache=True, nogil=True)
def _find(nxt, k):
    """Next element ``>= k`` not yet visited (union-find with path halving)."""
    while nxt[k] != k:
        nxt[k] = nxt[nxt[k]]
        k = nxt[k]
    return k


@njit(cache=True, nogil=True)
def _prefix_argmax(tree, size, P):
    """Index of a largest leaf among leaves ``0..P-1`` of a max-tree (-1 if P = 0)."""
    best, arg = -1, -1
    left, right = size, size + P
    while left < right:
        if left & 1:
            if tree[left] > best:
                best, arg = tree[left], left
            left += 1
        if right & 1:
            right -= 1
            if tree[right] > best:
                best, arg = tree[right], right
        left >>= 1
        right >>= 1
    if arg < 0:
        return -1, -1
    while arg < size:  # down to the leaf holding that maximum
        arg = 2 * arg if tree[2 * arg] == best else 2 * arg + 1
    return arg - size, best


@njit(cache=True, nogil=True)
def strong_components(lo, hi, m_ptr, m_idx, t_ptr, t_idx, n):
    """Strongly connected components of ``A = B M``'s graph on the elements.

    Kosaraju's two searches on the bipartite graph elements -> contacts -> elements,
    never listing an interval's edges: the first search (on ``A^T``: an element feeds
    the contacts whose cap it enters, ``t_ptr/t_idx`` = ``M^T``; a contact reaches its
    interval ``[lo, hi)``) takes the next unvisited element of an interval from a
    union-find over the elements; the second (on ``A``: an element is covered by
    contacts, which its cap elements ``m_ptr/m_idx`` = ``M`` feed) takes an unvisited
    contact covering an element from a max-tree of ``hi`` indexed by ``lo``.
    O((n + nc) log n) in all. Returns ``(label per element, n_labels)``;
    labels count components of the bipartite graph, elements' labels are a subset.
    """
    order = _finish_order(lo, hi, t_ptr, t_idx, n)
    return _assign(lo, hi, m_ptr, m_idx, t_ptr, n, order)


@njit(cache=True, nogil=True)
def reach(lo, hi, t_ptr, t_idx, mask):
    """Elements reached from ``mask`` in the graph of ``A^T`` (an element feeds the
    contacts ``t_ptr/t_idx`` whose cap it enters; a contact reaches its interval),
    ``mask`` included; intervals are walked by a union-find over unvisited elements."""
    n = mask.size
    nxt = np.arange(n + 1)
    seen_c = np.zeros(lo.size, np.bool_)
    out = np.zeros(n, np.bool_)
    queue = np.empty(n, np.int64)
    tail = 0
    for e in range(n):
        if mask[e]:
            out[e] = True
            nxt[e] = e + 1
            queue[tail] = e
            tail += 1
    head = 0
    while head < tail:
        e = queue[head]
        head += 1
        for p in range(t_ptr[e], t_ptr[e + 1]):
            c = t_idx[p]
            if seen_c[c]:
                continue
            seen_c[c] = True
            k = _find(nxt, lo[c])
            while k < hi[c]:
                out[k] = True
                nxt[k] = k + 1
                queue[tail] = k
                tail += 1
                k = _find(nxt, k + 1)
    return out


@njit(cache=True, nogil=True)
def _finish_order(lo, hi, t_ptr, t_idx, n):
    """Kosaraju's first search, on ``A^T``: nodes in order of finishing."""
    nc = lo.size
    total = n + nc
    nxt = np.arange(n + 1)
    seen_c = np.zeros(nc, np.bool_)
    order = np.empty(total, np.int64)
    n_done = 0
    st_v = np.empty(total + 1, np.int64)
    st_i = np.empty(total + 1, np.int64)
    for root in range(n):
        if nxt[root] != root:
            continue
        nxt[root] = root + 1
        top = 0
        st_v[0], st_i[0] = root, 0
        while top >= 0:
            v = st_v[top]
            if v < n:  # element: the contacts it feeds
                p = t_ptr[v] + st_i[top]
                if p < t_ptr[v + 1]:
                    st_i[top] += 1
                    c = t_idx[p]
                    if not seen_c[c]:
                        seen_c[c] = True
                        top += 1
                        st_v[top], st_i[top] = n + c, lo[c]
                    continue
            else:  # contact: the next unvisited element of its interval
                c = v - n
                k = _find(nxt, st_i[top])
                if k < hi[c]:
                    nxt[k] = k + 1
                    st_i[top] = k + 1
                    top += 1
                    st_v[top], st_i[top] = k, 0
                    continue
            order[n_done] = v
            n_done += 1
            top -= 1
    return order[:n_done]


@njit(cache=True, nogil=True)
def _assign(lo, hi, m_ptr, m_idx, t_ptr, n, order):
    """Kosaraju's second search, on ``A``, in decreasing finish time: one component per
    search tree. The contacts still unassigned sit in a max-tree of ``hi`` indexed by
    ``lo``, so a contact covering ``k``
    is the largest ``hi`` among leaves ``0..k``, if it exceeds ``k``."""
    nc = lo.size
    total = n + nc
    size = 1
    while size < n:
        size *= 2
    tree = np.full(2 * size, -1, np.int64)
    contact_at = np.full(size, -1, np.int64)
    for c in range(nc):
        tree[size + lo[c]] = hi[c]
        contact_at[lo[c]] = c
    for h in range(size - 1, 0, -1):
        tree[h] = max(tree[2 * h], tree[2 * h + 1])
    comp = np.full(total, -1, np.int64)
    st_v = np.empty(total + 1, np.int64)
    st_i = np.empty(total + 1, np.int64)
    n_comp = 0
    for q in range(order.size - 1, -1, -1):
        root = order[q]
        if comp[root] >= 0:
            continue
        comp[root] = n_comp
        if root >= n:
            _remove(tree, size + lo[root - n])
        elif t_ptr[root] == t_ptr[root + 1]:
            n_comp += 1  # feeds no cap: nothing returns to it
            continue
        top = 0
        st_v[0], st_i[0] = root, 0
        while top >= 0:
            v = st_v[top]
            if v < n:  # element: an unvisited contact covering it
                r, best = _prefix_argmax(tree, size, v + 1)
                if r >= 0 and best > v:
                    _remove(tree, size + r)
                    c = contact_at[r]
                    comp[n + c] = n_comp
                    top += 1
                    st_v[top], st_i[top] = n + c, 0
                    continue
            else:  # contact: the elements of its cap
                c = v - n
                p = m_ptr[c] + st_i[top]
                if p < m_ptr[c + 1]:
                    st_i[top] += 1
                    e = m_idx[p]
                    if comp[e] < 0:
                        comp[e] = n_comp
                        top += 1
                        st_v[top], st_i[top] = e, 0
                    continue
            top -= 1
        n_comp += 1
    return comp[:n], n_comp


@njit(cache=True, nogil=True)
def _remove(tree, h):
    tree[h] = -1
    h >>= 1
    while h >= 1:
        tree[h] = max(tree[2 * h], tree[2 * h + 1])
        h >>= 1
