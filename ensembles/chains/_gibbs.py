"""The Gibbs engine: numba steps along cycle moves on the interleaved slot array.

The layout of the slot array ``V``, the three ways of keeping it (range scans,
square-root blocks, the segment tree of :mod:`ensembles.chains._segtree`) and the
steps are described in :mod:`ensembles.chains.kernels`, whose :class:`GibbsKernel`
drives this engine. Arrays reach numba as NamedTuples (:class:`GibbsArrays`,
:class:`GibbsWork`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ensembles.chains._chord import (
    IMPROPER_CHORD,
    N_EMPTY,
    N_INF,
    N_OOB,
    N_STEPS,
    OK,
    STATUS,
    truncated_exponential,
)
from ensembles.chains._segtree import (
    tree_build,
    tree_get,
    tree_range_add,
    tree_range_min,
    tree_set,
)
from polycone.cycles import MOVE_KEYS

__all__ = ["GibbsArrays", "GibbsWork", "gibbs_advance", "gibbs_arrays", "gibbs_refresh"]


class GibbsArrays(NamedTuple):
    """Kernel-ready tables of a :class:`~polycone.polytope.TensionPolytope` (slots)."""

    el_slot: np.ndarray  # slot of each flat element
    el_fiber_start: np.ndarray  # flat index of element 0 of the element's fiber
    var_pos: np.ndarray
    var_sgn: np.ndarray
    o0: np.ndarray
    o1: np.ndarray
    lx: np.ndarray  # lam * xi per contact
    qslot: np.ndarray  # slot of each active contact's cap, -1 when inactive
    zero: np.ndarray
    seg_ptr: np.ndarray
    seg_lo: np.ndarray  # slots
    seg_hi: np.ndarray
    seg_coef: np.ndarray
    mv_ptr: np.ndarray
    mv_var: np.ndarray
    mv_coef: np.ndarray
    cap_ptr: np.ndarray
    cap_c: np.ndarray
    cap_u: np.ndarray
    cap_h: np.ndarray
    g: np.ndarray
    key_var: np.ndarray
    project: bool
    N_mean: float
    n_contacts: int


class GibbsWork(NamedTuple):
    """Working arrays of one Gibbs chain (updated in place by the kernel)."""

    z: np.ndarray
    V: np.ndarray
    lazy: np.ndarray
    bmin: np.ndarray
    T: np.ndarray
    counts: np.ndarray


def gibbs_arrays(poly, moves=None) -> GibbsArrays:
    """Kernel tables of a ``TensionPolytope`` (raises for symmetrized networks).

    ``moves``: a :class:`polycone.moves.MoveSet` whose moves replace the basis as step
    directions (its first ``dim`` moves are the basis, used for the closure projection).
    """
    net = poly.net
    if net.symmetrized:
        raise ValueError("the Gibbs kernels need non-symmetrized caps (T_m on one fiber); "
                         "use kernel='generic' for a symmetrized network")
    fib = np.repeat(np.arange(net.n_fibers), net.N + 1)
    el_slot = 2 * np.arange(net.n_elements) - fib
    cone = poly.cone
    nc = net.n_contacts
    qslot = np.where(poly.active[:nc], el_slot[cone.o1] - 1, -1)
    t = {k: getattr(poly, k) for k in MOVE_KEYS} if moves is None else moves.tables
    fib_seg = fib[t["seg_lo"]]
    return GibbsArrays(
        el_slot=el_slot.astype(np.int64),
        el_fiber_start=net.offsets[:-1][fib].astype(np.int64),
        var_pos=poly.var_pos, var_sgn=poly.var_sgn.astype(np.float64),
        o0=cone.o0.astype(np.int64), o1=cone.o1.astype(np.int64),
        lx=poly.lam * net.xi, qslot=qslot.astype(np.int64), zero=poly.zero,
        seg_ptr=t["seg_ptr"], seg_lo=(2 * t["seg_lo"] - fib_seg).astype(np.int64),
        seg_hi=(2 * t["seg_hi"] - fib_seg).astype(np.int64), seg_coef=t["seg_coef"],
        mv_ptr=t["mv_ptr"], mv_var=t["mv_var"], mv_coef=t["mv_coef"],
        cap_ptr=t["cap_ptr"], cap_c=t["cap_c"], cap_u=t["cap_u"], cap_h=t["cap_h"],
        g=t["g"], key_var=poly.key_var, project=not poly.self_loops,
        N_mean=float(net.N_mean), n_contacts=nc,
    )




# reassociation lets LLVM vectorize the min reductions; infinities stay valid (no 'ninf')
_FAST = {"nnan", "nsz", "reassoc", "arcp", "contract"}


# The slot layouts. ``B`` selects one in every primitive below, and the primitives are
# all that differs between them (the Gibbs step calls nothing else on ``V``): ``B = 0``
# scans ``V``; ``B > 0`` keeps a lazy add ``lazy[k]`` and the minimum ``bmin[k]`` of
# ``V`` per block of ``B`` slots; ``B < 0`` is the segment tree of :mod:`._segtree`
# with leaves of ``-B`` slots, whose per-node tags and minima live in ``lazy`` and
# ``bmin`` (length ``2 n_leaves``). One branch per call keeps the step functions
# shared (numba has no cheap function-valued arguments to plug a layout in instead).


@njit(cache=True, nogil=True, fastmath=_FAST)
def _range_min(V, lazy, bmin, B, a, b):
    """Minimum of the true values (``V[i] + lazy[i // B]`` for blocks) over slots ``a..b``."""
    if B < 0:
        return tree_range_min(V, lazy, bmin, -B, a, b)
    mn = np.inf
    if B == 0:
        for i in range(a, b + 1):
            mn = min(mn, V[i])
        return mn
    ba = a // B
    bb = b // B
    if ba == bb:
        for i in range(a, b + 1):
            mn = min(mn, V[i])
        return mn + lazy[ba]
    m1 = np.inf
    for i in range(a, (ba + 1) * B):
        m1 = min(m1, V[i])
    mn = m1 + lazy[ba]
    for k in range(ba + 1, bb):
        x = bmin[k] + lazy[k]
        if x < mn:
            mn = x
    m2 = np.inf
    for i in range(bb * B, b + 1):
        m2 = min(m2, V[i])
    m2 += lazy[bb]
    return mn if mn < m2 else m2


@njit(cache=True, nogil=True, fastmath=_FAST)
def _block_min(V, bmin, B, k):
    end = min((k + 1) * B, V.shape[0])
    mn = np.inf
    for i in range(k * B, end):
        mn = min(mn, V[i])
    bmin[k] = mn


@njit(cache=True, nogil=True)
def _range_add(V, lazy, bmin, B, a, b, x):
    """Add ``x`` to the true values of slots ``a..b``."""
    if B < 0:
        tree_range_add(V, lazy, bmin, -B, a, b, x)
        return
    if B == 0:
        for i in range(a, b + 1):
            V[i] += x
        return
    ba = a // B
    bb = b // B
    if ba == bb:
        for i in range(a, b + 1):
            V[i] += x
        _block_min(V, bmin, B, ba)
        return
    for i in range(a, (ba + 1) * B):
        V[i] += x
    _block_min(V, bmin, B, ba)
    for k in range(ba + 1, bb):
        lazy[k] += x
    for i in range(bb * B, b + 1):
        V[i] += x
    _block_min(V, bmin, B, bb)


@njit(cache=True, nogil=True)
def _get(V, lazy, B, i):
    if B < 0:
        return tree_get(V, lazy, -B, i)
    return V[i] + (lazy[i // B] if B > 0 else 0.0)


@njit(cache=True, nogil=True)
def _set(V, lazy, bmin, B, i, x):
    if B < 0:
        tree_set(V, lazy, bmin, -B, i, x)
        return
    if B == 0:
        V[i] = x
        return
    k = i // B
    old = V[i]
    V[i] = x - lazy[k]
    if V[i] < bmin[k]:
        bmin[k] = V[i]
    elif old == bmin[k]:
        _block_min(V, bmin, B, k)


@njit(cache=True, nogil=True)
def gibbs_refresh(a, w, B):
    """Recompute ``T`` and ``V`` from ``z`` (re-projected on closure); return ``N<S>/<T>``."""
    z, V, T = w.z, w.V, w.T
    key_var, mv_ptr, mv_var, mv_coef = a.key_var, a.mv_ptr, a.mv_var, a.mv_coef
    var_pos, var_sgn, el_fiber_start, zero, el_slot = (a.var_pos, a.var_sgn, a.el_fiber_start,
                                                       a.zero, a.el_slot)
    o0, o1, lx, qslot = a.o0, a.o1, a.lx, a.qslot
    n_var = z.shape[0]
    if a.project:
        cw = np.empty(key_var.shape[0])
        for m in range(key_var.shape[0]):
            cw[m] = z[key_var[m]]
        for v in range(n_var):
            z[v] = 0.0
        for m in range(key_var.shape[0]):
            for p in range(mv_ptr[m], mv_ptr[m + 1]):
                z[mv_var[p]] += mv_coef[p] * cw[m]
    ne = T.shape[0]
    for e in range(ne):
        T[e] = 0.0
    for v in range(n_var):
        for j in range(2):
            if var_sgn[v, j] != 0.0:
                T[var_pos[v, j]] += var_sgn[v, j] * z[v]
    for e in range(ne):
        if e > el_fiber_start[e]:
            T[e] += T[e - 1]
    sum_T = 0.0
    for e in range(ne):
        if zero[e]:
            T[e] = 0.0
        sum_T += T[e]
    for i in range(V.shape[0]):
        V[i] = np.inf
    for e in range(ne):
        if not zero[e]:
            V[el_slot[e]] = T[e]
    sum_S = 0.0
    for c in range(a.n_contacts):
        tm = 0.5 * (T[o0[c]] + T[o1[c]])
        sum_S += lx[c] * tm - abs(z[c])
        if qslot[c] >= 0:
            V[qslot[c]] = tm - abs(z[c]) / lx[c]
    if B > 0:
        for k in range(w.lazy.shape[0]):
            w.lazy[k] = 0.0
            _block_min(V, w.bmin, B, k)
    elif B < 0:
        tree_build(V, w.lazy, w.bmin, -B)
    return a.N_mean * (sum_S / (2.0 * a.n_contacts)) / (sum_T / ne)


@njit(cache=True, nogil=True)
def _chord(m, el_slot, o0, o1, lx, seg_ptr, seg_lo, seg_hi, seg_coef, cap_ptr, cap_c, cap_u,
           cap_h, B, z, V, lazy, bmin, counts):
    """The chord ``[lo, hi]`` of move ``m`` through the current state."""
    lo = -np.inf
    hi = np.inf
    for s in range(seg_ptr[m], seg_ptr[m + 1]):
        mn = _range_min(V, lazy, bmin, B, seg_lo[s], seg_hi[s])
        if mn < 0.0:
            counts[N_OOB] += 1
            mn = 0.0  # rounding put it just outside: treat it as on the facet
        cf = seg_coef[s]
        if cf > 0.0:
            lo = max(lo, -mn / cf)
        else:
            hi = min(hi, mn / -cf)
    for p in range(cap_ptr[m], cap_ptr[m + 1]):
        c = cap_c[p]
        tm = 0.5 * (_get(V, lazy, B, el_slot[o0[c]]) + _get(V, lazy, B, el_slot[o1[c]]))
        d = z[c] / lx[c]
        u = cap_u[p] / lx[c]
        h = cap_h[p]
        # q(t) = tm + h t - |d + u t| >= 0 is two linear rows a + b t >= 0
        for sgn in (-1.0, 1.0):
            a = max(tm + sgn * d, 0.0)
            b = h + sgn * u
            if b > 0.0:
                lo = max(lo, -a / b)
            elif b < 0.0:
                hi = min(hi, a / -b)
    return lo, hi


@njit(cache=True, nogil=True)
def _move(m, t, el_slot, o0, o1, lx, qslot, seg_ptr, seg_lo, seg_hi, seg_coef, mv_ptr, mv_var,
          mv_coef, cap_ptr, cap_c, B, z, V, lazy, bmin):
    """Apply move ``m`` by ``t``: range adds, variables, and the moved contacts' caps."""
    for s in range(seg_ptr[m], seg_ptr[m + 1]):
        _range_add(V, lazy, bmin, B, seg_lo[s], seg_hi[s], seg_coef[s] * t)
    for p in range(mv_ptr[m], mv_ptr[m + 1]):
        z[mv_var[p]] += mv_coef[p] * t
    for p in range(cap_ptr[m], cap_ptr[m + 1]):
        c = cap_c[p]
        tm = 0.5 * (_get(V, lazy, B, el_slot[o0[c]]) + _get(V, lazy, B, el_slot[o1[c]]))
        _set(V, lazy, bmin, B, qslot[c], tm - abs(z[c]) / lx[c])


@njit(cache=True, nogil=True)
def gibbs_advance(a, w, B, beta, rng, out_R, out_z, thin, rate_tol, push):
    """Run ``out_R.shape[0] * thin`` Gibbs steps of one chain, storing every thin-th state.

    ``out_z`` has shape ``(len(out_R), n_var)`` to store the variables, or ``(0, n_var)``.
    ``push`` (one entry per move, or empty) turns the steps into a greedy walk for
    overdispersed starts: move ``m`` goes the fraction ``|push[m]|`` of the way to the
    chord's end on the side of ``sign(push[m])`` (not at all when that end is infinite).
    The tables are unpacked into locals once: the step functions take plain arrays,
    which LLVM keeps in registers (a NamedTuple argument measured 0.7x as fast).
    """
    el_slot, o0, o1, lx, qslot = a.el_slot, a.o0, a.o1, a.lx, a.qslot
    seg_ptr, seg_lo, seg_hi, seg_coef = a.seg_ptr, a.seg_lo, a.seg_hi, a.seg_coef
    mv_ptr, mv_var, mv_coef = a.mv_ptr, a.mv_var, a.mv_coef
    cap_ptr, cap_c, cap_u, cap_h, g = a.cap_ptr, a.cap_c, a.cap_u, a.cap_h, a.g
    z, V, lazy, bmin, counts = w.z, w.V, w.lazy, w.bmin, w.counts
    n_moves = g.shape[0]
    store_z = out_z.shape[0] > 0
    greedy = push.shape[0] > 0
    for k in range(out_R.shape[0]):
        for _ in range(thin):
            counts[N_STEPS] += 1
            m = rng.integers(0, n_moves)
            lo, hi = _chord(m, el_slot, o0, o1, lx, seg_ptr, seg_lo, seg_hi, seg_coef, cap_ptr,
                            cap_c, cap_u, cap_h, B, z, V, lazy, bmin, counts)
            if not lo < hi:
                counts[N_EMPTY] += 1
                continue
            if greedy:
                t = push[m] * hi if push[m] > 0.0 else -push[m] * lo
                if not np.isfinite(t):
                    continue
            else:
                if not np.isfinite(hi - lo):
                    counts[N_INF] += 1
                t, status = truncated_exponential(lo, hi, beta * g[m], rng.random(), rate_tol)
                if status != OK:
                    counts[STATUS] = IMPROPER_CHORD
                    return
            _move(m, t, el_slot, o0, o1, lx, qslot, seg_ptr, seg_lo, seg_hi, seg_coef, mv_ptr,
                  mv_var, mv_coef, cap_ptr, cap_c, B, z, V, lazy, bmin)
        out_R[k] = gibbs_refresh(a, w, B)
        if store_z:
            out_z[k, :] = z

