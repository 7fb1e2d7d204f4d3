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
def interval_cover(lo, hi, size):
    """Canonical segment-tree cover of each ``[lo_c, hi_c)``: CSR ``(ptr, nodes)`` of
    heap indices ``h`` (``h >= size``: leaf element ``h - size``)."""
    nc = lo.size
    ptr = np.zeros(nc + 1, np.int64)
    for c in range(nc):
        left, right, k = lo[c] + size, hi[c] + size, 0
        while left < right:
            if left & 1:
                k += 1
                left += 1
            if right & 1:
                right -= 1
                k += 1
            left >>= 1
            right >>= 1
        ptr[c + 1] = ptr[c] + k
    nodes = np.empty(ptr[nc], np.int64)
    for c in range(nc):
        left, right, p = lo[c] + size, hi[c] + size, ptr[c]
        while left < right:
            if left & 1:
                nodes[p] = left
                p += 1
                left += 1
            if right & 1:
                right -= 1
                nodes[p] = right
                p += 1
            left >>= 1
            right >>= 1
    return ptr, nodes


@njit(cache=True, nogil=True)
def _neighbour(v, i, n, nc, size, base, ein_ptr, ein_c, cov_ptr, cov_nodes):
    """The ``i``-th successor of node ``v`` in the graph of ``A^T`` through the tree, or
    -1. Nodes: elements ``0..n-1``, contacts ``n..n+nc-1``, internal tree nodes
    ``base + h`` for heap index ``1 <= h < size``."""
    if v < n:  # element -> the contacts whose cap it enters
        p = ein_ptr[v] + i
        return n + ein_c[p] if p < ein_ptr[v + 1] else -1
    if v < base:  # contact -> its interval's cover
        c = v - n
        p = cov_ptr[c] + i
        if p >= cov_ptr[c + 1]:
            return -1
        h = cov_nodes[p]
    else:  # internal node -> its children
        if i > 1:
            return -1
        h = 2 * (v - base) + i
    if h >= size:
        return h - size if h - size < n else -2  # -2: a padding leaf, skip
    return base + h


@njit(cache=True, nogil=True)
def strong_components(n, nc, size, ein_ptr, ein_c, cov_ptr, cov_nodes):
    """Strongly connected components of ``A``'s graph restricted to the elements,
    by an iterative Tarjan search on the implicit graph of :func:`_neighbour`.
    Returns a component label per element (labels in reverse topological order)."""
    base = n + nc
    total = base + size
    index = np.full(total, -1, np.int64)
    low = np.zeros(total, np.int64)
    comp = np.full(total, -1, np.int64)
    on_stack = np.zeros(total, np.bool_)
    stack = np.empty(total, np.int64)
    call_v = np.empty(total, np.int64)
    call_i = np.empty(total, np.int64)
    sp = 0
    counter = 0
    n_comp = 0
    for root in range(n):
        if index[root] >= 0:
            continue
        depth = 0
        call_v[0] = root
        call_i[0] = 0
        index[root] = counter
        low[root] = counter
        counter += 1
        stack[sp] = root
        sp += 1
        on_stack[root] = True
        while depth >= 0:
            v = call_v[depth]
            i = call_i[depth]
            w = _neighbour(v, i, n, nc, size, base, ein_ptr, ein_c, cov_ptr, cov_nodes)
            if w != -1:
                call_i[depth] = i + 1
                if w == -2:
                    continue
                if index[w] < 0:
                    index[w] = counter
                    low[w] = counter
                    counter += 1
                    stack[sp] = w
                    sp += 1
                    on_stack[w] = True
                    depth += 1
                    call_v[depth] = w
                    call_i[depth] = 0
                elif on_stack[w] and index[w] < low[v]:
                    low[v] = index[w]
                continue
            if low[v] == index[v]:
                while True:
                    sp -= 1
                    w = stack[sp]
                    on_stack[w] = False
                    comp[w] = n_comp
                    if w == v:
                        break
                n_comp += 1
            depth -= 1
            if depth >= 0:
                u = call_v[depth]
                if low[v] < low[u]:
                    low[u] = low[v]
    return comp[:n], n_comp
