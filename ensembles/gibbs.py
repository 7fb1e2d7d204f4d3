"""Numba Gibbs kernels on tension cones in transfer coordinates (see :mod:`ensembles.polytope`).

Target: density ``exp(-beta sum T)`` on the cone; each step picks a cycle move ``m`` at
random and draws its coefficient ``t`` from the exact conditional, a truncated
exponential with rate ``beta g_m`` on the chord. A move adds ``coef * t`` to a few
contiguous element ranges, so the state is kept in one *interleaved* array ``V`` per
chain: slot ``2e - f`` holds the tension of flat element ``e`` on fiber ``f``, and the slot
just before it (between elements ``e - 1`` and ``e``) holds, if that position is the
over-wrapped side of a contact, the contact's cap slack in tension units,
``q_c = T_m,c - |delta_c| / (lam xi_c)`` (else ``+inf``; forced zeros are ``+inf`` too,
since no move touches them). An element range ``[i, j]`` is then the slot range
``[2i - f, 2j - f]``, which holds exactly the caps of the contacts strictly inside it,
whose ``T_m`` changes by the same ``coef * t``; the caps of the moved contacts (at the
range ends) are handled one by one. So a chord is a range minimum and a move a range add.

Two layouts of ``V``: ``block = 0`` scans the ranges (O(range) per step, best for small
N); ``block = B > 0`` keeps a lazy add and a minimum per block of ``B`` slots (square-root
decomposition, O(B + range / B) per step), for large N. Every stored draw recomputes
``T`` and ``V`` from the transfer variables (prefix sums), so that rounding cannot
accumulate, and for cycle moves it re-projects ``z`` onto the closure subspace.

Non-symmetrized networks only (a symmetrized ``T_m`` mixes two fibers' ranges); use
the generic sampler of :mod:`ensembles.hitrun` for those.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["GibbsData", "gibbs_data", "run_chain", "default_block"]

# status codes of the kernel
OK = 0
IMPROPER = 1  # density not integrable along a chord (an unbounded chord with rate <= 0)
# slots of the per-chain counters
N_STEPS, N_EMPTY, N_OOB, STATUS = range(4)


@dataclass(frozen=True, eq=False)
class GibbsData:
    """Kernel-ready arrays of a :class:`~ensembles.polytope.TensionPolytope`."""

    n_slots: int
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

    def args(self) -> tuple:
        return (self.el_slot, self.el_fiber_start, self.var_pos, self.var_sgn, self.o0,
                self.o1, self.lx, self.qslot, self.zero, self.seg_ptr, self.seg_lo,
                self.seg_hi, self.seg_coef, self.mv_ptr, self.mv_var, self.mv_coef,
                self.cap_ptr, self.cap_c, self.cap_u, self.cap_h, self.g, self.key_var,
                self.project, self.N_mean, self.n_contacts)


def gibbs_data(poly) -> GibbsData:
    """Kernel arrays of a ``TensionPolytope`` (raises for symmetrized networks)."""
    net = poly.net
    if net.symmetrized:
        raise ValueError("the Gibbs kernels need non-symmetrized caps (T_m on one fiber); "
                         "use kernel='generic' for a symmetrized network")
    fib = np.repeat(np.arange(net.n_fibers), net.N + 1)
    ne = net.n_elements
    el_slot = 2 * np.arange(ne) - fib
    cone = poly.cone
    nc = net.n_contacts
    qslot = np.where(poly.active[:nc], el_slot[cone.o1] - 1, -1)
    fib_seg = fib[poly.seg_lo]
    return GibbsData(
        n_slots=int(2 * ne - net.n_fibers), el_slot=el_slot.astype(np.int64),
        el_fiber_start=net.offsets[:-1][fib].astype(np.int64),
        var_pos=poly.var_pos, var_sgn=poly.var_sgn.astype(np.float64),
        o0=cone.o0.astype(np.int64), o1=cone.o1.astype(np.int64),
        lx=poly.lam * net.xi, qslot=qslot.astype(np.int64), zero=poly.zero,
        seg_ptr=poly.seg_ptr, seg_lo=(2 * poly.seg_lo - fib_seg).astype(np.int64),
        seg_hi=(2 * poly.seg_hi - fib_seg).astype(np.int64), seg_coef=poly.seg_coef,
        mv_ptr=poly.mv_ptr, mv_var=poly.mv_var, mv_coef=poly.mv_coef,
        cap_ptr=poly.cap_ptr, cap_c=poly.cap_c, cap_u=poly.cap_u, cap_h=poly.cap_h,
        g=poly.g, key_var=poly.key_var, project=not poly.self_loops,
        N_mean=float(net.N_mean), n_contacts=nc,
    )


def default_block(n_slots: int) -> int:
    """Block size of the square-root layout: ``~ sqrt(n_slots / 2)``, at least 16."""
    return max(16, int(math.sqrt(n_slots / 2)))


# --------------------------------------------------------------------------- kernels


# reassociation lets LLVM vectorize the min reductions; infinities stay valid (no 'ninf')
_FAST = {"nnan", "nsz", "reassoc", "arcp", "contract"}


@njit(cache=True, nogil=True, fastmath=_FAST)
def _range_min(V, lazy, bmin, B, a, b):
    """Minimum of the true values ``V[i] + lazy[i // B]`` over slots ``a..b``."""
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
    return V[i] + (lazy[i // B] if B > 0 else 0.0)


@njit(cache=True, nogil=True)
def _set(V, lazy, bmin, B, i, x):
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
def _refresh(z, V, lazy, bmin, B, T, el_slot, el_fiber_start, var_pos, var_sgn, o0, o1, lx,
             qslot, zero, mv_ptr, mv_var, mv_coef, key_var, project, N_mean, n_contacts):
    """Recompute ``T`` and ``V`` from ``z`` (re-projected on closure); return ``N<S>/<T>``."""
    n_var = z.shape[0]
    if project:
        w = np.empty(key_var.shape[0])
        for m in range(key_var.shape[0]):
            w[m] = z[key_var[m]]
        for v in range(n_var):
            z[v] = 0.0
        for m in range(key_var.shape[0]):
            for p in range(mv_ptr[m], mv_ptr[m + 1]):
                z[mv_var[p]] += mv_coef[p] * w[m]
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
    for c in range(n_contacts):
        tm = 0.5 * (T[o0[c]] + T[o1[c]])
        sum_S += lx[c] * tm - abs(z[c])
        if qslot[c] >= 0:
            V[qslot[c]] = tm - abs(z[c]) / lx[c]
    if B > 0:
        for k in range(lazy.shape[0]):
            lazy[k] = 0.0
            _block_min(V, bmin, B, k)
    return N_mean * (sum_S / (2.0 * n_contacts)) / (sum_T / ne)


@njit(cache=True, nogil=True)
def _truncated_exponential(lo, hi, k, u, rate_tol):
    """``t`` on ``[lo, hi]`` with density ``∝ exp(-k t)``, by inverse CDF; NaN if improper."""
    length = hi - lo
    if k == 0.0 or abs(k) * length <= rate_tol:
        if not np.isfinite(length):
            return np.nan
        return lo + u * length
    if k > 0.0:
        if not np.isfinite(lo):
            return np.nan
        t = lo - np.log1p(u * np.expm1(-k * length)) / k
    else:
        if not np.isfinite(hi):
            return np.nan
        t = hi + np.log1p((1.0 - u) * np.expm1(k * length)) / (-k)
    return min(max(t, lo), hi)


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
def _advance(el_slot, el_fiber_start, var_pos, var_sgn, o0, o1, lx, qslot, zero, seg_ptr,
             seg_lo, seg_hi, seg_coef, mv_ptr, mv_var, mv_coef, cap_ptr, cap_c, cap_u, cap_h,
             g, key_var, project, N_mean, n_contacts,
             beta, B, z, V, lazy, bmin, T, rng, out_R, out_z, thin, rate_tol, push, counts):
    """Run ``out_R.shape[0] * thin`` Gibbs steps of one chain, storing every thin-th state.

    ``out_z`` has shape ``(len(out_R), n_var)`` to store the variables, or ``(0, n_var)``.
    ``push`` (one entry per move, or empty) turns the steps into a greedy walk for
    overdispersed starts: move ``m`` goes the fraction ``|push[m]|`` of the way to the
    chord's end on the side of ``sign(push[m])`` (not at all when that end is infinite).
    """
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
                t = _truncated_exponential(lo, hi, beta * g[m], rng.random(), rate_tol)
                if np.isnan(t):
                    counts[STATUS] = IMPROPER
                    return
            _move(m, t, el_slot, o0, o1, lx, qslot, seg_ptr, seg_lo, seg_hi, seg_coef, mv_ptr,
                  mv_var, mv_coef, cap_ptr, cap_c, B, z, V, lazy, bmin)
        out_R[k] = _refresh(z, V, lazy, bmin, B, T, el_slot, el_fiber_start, var_pos, var_sgn,
                            o0, o1, lx, qslot, zero, mv_ptr, mv_var, mv_coef, key_var, project,
                            N_mean, n_contacts)
        if store_z:
            out_z[k, :] = z


# --------------------------------------------------------------------------- chain state


@dataclass
class ChainState:
    """State of one chain: variables, the interleaved array and its blocks, the stream."""

    z: np.ndarray
    V: np.ndarray
    lazy: np.ndarray
    bmin: np.ndarray
    T: np.ndarray
    rng: np.random.Generator
    block: int
    counts: np.ndarray

    @classmethod
    def start(cls, data: GibbsData, z0: np.ndarray, rng: np.random.Generator,
              block: int) -> ChainState:
        nb = 1 if block == 0 else -(-data.n_slots // block)
        st = cls(z=np.array(z0, dtype=float), V=np.empty(data.n_slots), lazy=np.zeros(nb),
                 bmin=np.empty(nb), T=np.empty(data.el_slot.size), rng=rng, block=int(block),
                 counts=np.zeros(4, dtype=np.int64))
        d = data
        _refresh(st.z, st.V, st.lazy, st.bmin, st.block, st.T, d.el_slot, d.el_fiber_start,
                 d.var_pos, d.var_sgn, d.o0, d.o1, d.lx, d.qslot, d.zero, d.mv_ptr, d.mv_var,
                 d.mv_coef, d.key_var, d.project, d.N_mean, d.n_contacts)
        return st


def run_chain(data: GibbsData, st: ChainState, beta: float, n_out: int, thin: int, *,
              store_z: bool = False, rate_tol: float = 1e-12,
              push: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Advance a chain by ``n_out * thin`` steps; return ``(R, z)`` of the stored draws.

    Releases the GIL, so chains can run in threads. ``push``: see ``_advance`` (a greedy
    walk, not a sampler: for starting points only).
    """
    out_R = np.empty(n_out)
    out_z = np.empty((n_out if store_z else 0, st.z.size))
    push = np.empty(0) if push is None else np.asarray(push, dtype=float)
    _advance(*data.args(), float(beta), st.block, st.z, st.V, st.lazy, st.bmin, st.T, st.rng,
             out_R, out_z, int(thin), float(rate_tol), push, st.counts)
    if st.counts[STATUS] == IMPROPER:
        raise ValueError("exp(-beta sum T) is not integrable along a chord: the cone has a "
                         "recession direction with sum T <= 0 (not a pointed cone in T >= 0?)")
    return out_R, out_z
