"""The Gibbs engine: numba steps along cycle moves on the interleaved slot array.

The layout of the slot array ``V``, the three ways of keeping it (range scans,
square-root blocks, the segment tree of :mod:`ensembles.chains._segtree`) and the
steps are described in :mod:`ensembles.chains.kernels`, whose :class:`GibbsKernel`
drives this engine. Arrays reach numba as NamedTuples (:class:`GibbsArrays`,
:class:`GibbsWork`).

Memory layout of a step
-----------------------
A step picks a move at random, so every table it reads by the move's index is a cache
miss once the tables outgrow the caches (N ~ 10^5 and beyond), and chains of them
(move -> its contact -> the contact's elements -> their slots) are misses in series.
So the step reads one *record* per move instead (:func:`pack_moves`): the integers it
needs (segment slot ranges, each moved contact with the slots of its two elements and
of its cap, the moved variables) as ``int32`` in ``rec_i``, the numbers (``g``,
segment coefficients, ``lam xi``, ``u / (lam xi)`` and ``h`` of each cap, variable
coefficients) in ``rec_f``, both in the order the step reads them, found from one row
of ``rec_off``. The same numbers as the flat tables, so the same steps bit for bit.
While a step draws and applies its move, the next move is drawn (the generator is
read in the same order as before) and its record, the slots at its range ends and (for
the tree) the nodes on the paths up from their leaves are prefetched, so that their
misses overlap the step's work.

Looking two moves ahead (``len(GibbsWork.ahead) == 2``, the tree's default: long
fibres, where every one of these reads misses), a step draws the move after next and
prefetches its record alone, and reads the record of the next move (fetched during the
step before) to prefetch what that move reads: its range ends, their paths up the
tree, its caps' element slots and its contact's variable. So no step waits on a record
to know what to prefetch. The moves drawn ahead are kept in the chain's state; the
generator is read in another order than one move ahead (each step: its ``t``, then the
move two steps on), so the chains differ bit for bit from one-ahead chains (the other
layouts' default) with the same seed, each being exact.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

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
    tree_get2,
    tree_range_add,
    tree_range_min,
    tree_set,
)
from polycone.cycles import MOVE_KEYS

__all__ = ["GibbsArrays", "GibbsWork", "gibbs_advance", "gibbs_arrays", "gibbs_refresh",
           "pack_moves"]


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
    rec_off: np.ndarray  # (n_moves + 1, 2) int32: start of each move's record (see _record)
    rec_i: np.ndarray  # int32 records (pack_moves)
    rec_f: np.ndarray  # float64 records


class GibbsWork(NamedTuple):
    """Working arrays of one Gibbs chain (updated in place by the kernel)."""

    z: np.ndarray
    V: np.ndarray
    lazy: np.ndarray
    bmin: np.ndarray
    T: np.ndarray
    counts: np.ndarray
    # its length is how many moves a step looks ahead (1 or 2); the moves drawn ahead
    # and not yet taken, -1 where none (with 1, none between calls): part of the state,
    # so that a chain advanced in pieces is one run
    ahead: np.ndarray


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
    seg_lo = (2 * t["seg_lo"] - fib_seg).astype(np.int64)
    seg_hi = (2 * t["seg_hi"] - fib_seg).astype(np.int64)
    lx = poly.lam * net.xi
    rec = pack_moves(t["seg_ptr"], seg_lo, seg_hi, t["seg_coef"], t["cap_ptr"], t["cap_c"],
                     t["cap_u"], t["cap_h"], t["mv_ptr"], t["mv_var"], t["mv_coef"], t["g"],
                     el_slot[cone.o0], el_slot[cone.o1], qslot, lx)
    return GibbsArrays(
        el_slot=el_slot.astype(np.int64),
        el_fiber_start=net.offsets[:-1][fib].astype(np.int64),
        var_pos=poly.var_pos, var_sgn=poly.var_sgn.astype(np.float64),
        o0=cone.o0.astype(np.int64), o1=cone.o1.astype(np.int64),
        lx=lx, qslot=qslot.astype(np.int64), zero=poly.zero,
        seg_ptr=t["seg_ptr"], seg_lo=seg_lo, seg_hi=seg_hi, seg_coef=t["seg_coef"],
        mv_ptr=t["mv_ptr"], mv_var=t["mv_var"], mv_coef=t["mv_coef"],
        cap_ptr=t["cap_ptr"], cap_c=t["cap_c"], cap_u=t["cap_u"], cap_h=t["cap_h"],
        g=t["g"], key_var=poly.key_var, project=not poly.self_loops,
        N_mean=float(net.N_mean), n_contacts=nc, rec_off=rec[0], rec_i=rec[1], rec_f=rec[2],
    )


#: the fixed parts of a move record: ``rec_i`` starts with the counts of segments, caps
#: and variables; then per segment (lo, hi) slots, per cap (contact, slot of o0, slot of
#: o1, cap slot), per variable its index. ``rec_f``: g, then per segment its coefficient,
#: per cap (lam xi, u / (lam xi), h), per variable its coefficient.
_I_HEAD, _I_SEG, _I_CAP, _I_MV = 3, 2, 4, 1
_F_HEAD, _F_SEG, _F_CAP, _F_MV = 1, 1, 3, 1


def pack_moves(seg_ptr, seg_lo, seg_hi, seg_coef, cap_ptr, cap_c, cap_u, cap_h, mv_ptr,
               mv_var, mv_coef, g, slot_o0, slot_o1, qslot, lx):
    """The move records ``(rec_off, rec_i, rec_f)`` of the flat move tables (slots)."""
    ns, nc, nv = np.diff(seg_ptr), np.diff(cap_ptr), np.diff(mv_ptr)
    size_i = _I_HEAD + _I_SEG * ns + _I_CAP * nc + _I_MV * nv
    size_f = _F_HEAD + _F_SEG * ns + _F_CAP * nc + _F_MV * nv
    off = np.zeros((g.size + 1, 2), dtype=np.int64)
    off[1:, 0], off[1:, 1] = np.cumsum(size_i), np.cumsum(size_f)
    if off[-1].max() >= 2**31 or slot_o1.size and max(slot_o0.max(), slot_o1.max()) >= 2**31:
        raise ValueError("move tables too large for 32-bit records")
    rec_i = np.empty(off[-1, 0], dtype=np.int32)
    rec_f = np.empty(off[-1, 1], dtype=np.float64)
    _pack(seg_ptr, seg_lo, seg_hi, seg_coef, cap_ptr, cap_c, cap_u, cap_h, mv_ptr, mv_var,
          mv_coef, g, slot_o0.astype(np.int64), slot_o1.astype(np.int64),
          qslot.astype(np.int64), lx, off, rec_i, rec_f)
    off = off.astype(np.int32)
    if g.size and np.all(size_i == size_i[0]) and np.all(size_f == size_f[0]):
        off[-1] = ~off[1]  # one size: marked (see _record)
    return off, rec_i, rec_f


@njit(cache=True)
def _pack(seg_ptr, seg_lo, seg_hi, seg_coef, cap_ptr, cap_c, cap_u, cap_h, mv_ptr, mv_var,
          mv_coef, g, slot_o0, slot_o1, qslot, lx, off, rec_i, rec_f):
    for m in range(g.shape[0]):
        i, f = off[m, 0], off[m, 1]
        rec_i[i] = seg_ptr[m + 1] - seg_ptr[m]
        rec_i[i + 1] = cap_ptr[m + 1] - cap_ptr[m]
        rec_i[i + 2] = mv_ptr[m + 1] - mv_ptr[m]
        rec_f[f] = g[m]
        i += _I_HEAD
        f += _F_HEAD
        for s in range(seg_ptr[m], seg_ptr[m + 1]):
            rec_i[i], rec_i[i + 1] = seg_lo[s], seg_hi[s]
            rec_f[f] = seg_coef[s]
            i += _I_SEG
            f += _F_SEG
        for p in range(cap_ptr[m], cap_ptr[m + 1]):
            c = cap_c[p]
            rec_i[i], rec_i[i + 1], rec_i[i + 2], rec_i[i + 3] = c, slot_o0[c], slot_o1[c], qslot[c]
            # u / lx once here is the same double as in every step
            rec_f[f], rec_f[f + 1], rec_f[f + 2] = lx[c], cap_u[p] / lx[c], cap_h[p]
            i += _I_CAP
            f += _F_CAP
        for p in range(mv_ptr[m], mv_ptr[m + 1]):
            rec_i[i] = mv_var[p]
            rec_f[f] = mv_coef[p]
            i += _I_MV
            f += _F_MV


@intrinsic
def _prefetch(typingctx, arr, idx):
    """Hint the CPU to fetch ``arr[idx]`` into the caches (LLVM's ``prefetch``; no effect
    on any value)."""
    sig = types.void(arr, idx)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]],
                                       wraparound=False)
        i32, i8p = ir.IntType(32), ir.IntType(8).as_pointer()
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]),
            "llvm.prefetch.p0")
        # read, keep in all caches, data (one declaration whatever the array's type)
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return sig, codegen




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
def _get2(V, lazy, B, i, j):
    """``(_get(i), _get(j))``, the tree's on one walk (:func:`tree_get2`)."""
    if B < 0:
        return tree_get2(V, lazy, -B, i, j)
    return _get(V, lazy, B, i), _get(V, lazy, B, j)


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
def _chord(i, f, rec_i, rec_f, B, z, V, lazy, bmin, counts):
    """The chord ``[lo, hi]`` through the current state of the move whose record starts
    at ``rec_i[i]``, ``rec_f[f]``."""
    lo = -np.inf
    hi = np.inf
    n_seg, n_cap = rec_i[i], rec_i[i + 1]
    i += _I_HEAD
    f += _F_HEAD
    for _ in range(n_seg):
        mn = _range_min(V, lazy, bmin, B, rec_i[i], rec_i[i + 1])
        if mn < 0.0:
            counts[N_OOB] += 1
            mn = 0.0  # rounding put it just outside: treat it as on the facet
        cf = rec_f[f]
        if cf > 0.0:
            lo = max(lo, -mn / cf)
        else:
            hi = min(hi, mn / -cf)
        i += _I_SEG
        f += _F_SEG
    for _ in range(n_cap):
        c = rec_i[i]
        t0, t1 = _get2(V, lazy, B, rec_i[i + 1], rec_i[i + 2])
        tm = 0.5 * (t0 + t1)
        d = z[c] / rec_f[f]
        u = rec_f[f + 1]
        h = rec_f[f + 2]
        # q(t) = tm + h t - |d + u t| >= 0 is two linear rows a + b t >= 0
        for sgn in (-1.0, 1.0):
            a = max(tm + sgn * d, 0.0)
            b = h + sgn * u
            if b > 0.0:
                lo = max(lo, -a / b)
            elif b < 0.0:
                hi = min(hi, a / -b)
        i += _I_CAP
        f += _F_CAP
    return lo, hi


@njit(cache=True, nogil=True)
def _move(i, f, t, rec_i, rec_f, B, z, V, lazy, bmin):
    """Apply the move of the record at ``i``, ``f`` by ``t``: range adds, variables, and
    the moved contacts' caps."""
    n_seg, n_cap, n_mv = rec_i[i], rec_i[i + 1], rec_i[i + 2]
    i += _I_HEAD
    f += _F_HEAD
    for _ in range(n_seg):
        _range_add(V, lazy, bmin, B, rec_i[i], rec_i[i + 1], rec_f[f] * t)
        i += _I_SEG
        f += _F_SEG
    ic, fc = i, f  # the caps come after the variables they read
    i += _I_CAP * n_cap
    f += _F_CAP * n_cap
    for _ in range(n_mv):
        z[rec_i[i]] += rec_f[f] * t
        i += _I_MV
        f += _F_MV
    for _ in range(n_cap):
        c = rec_i[ic]
        t0, t1 = _get2(V, lazy, B, rec_i[ic + 1], rec_i[ic + 2])
        tm = 0.5 * (t0 + t1)
        _set(V, lazy, bmin, B, rec_i[ic + 3], tm - abs(z[c]) / rec_f[fc])
        ic += _I_CAP
        fc += _F_CAP


@njit(cache=True, nogil=True)
def _record(rec_off, m):
    """Where move ``m``'s record starts in ``rec_i``, ``rec_f``. When all records have
    one size (one range, one cap, one variable a move: the self-coupled fibre), the
    last row of ``rec_off`` is that size with the sign bit set, and the start is
    computed instead of read, one cache miss less per step."""
    if rec_off[-1, 0] < 0:
        return m * ~rec_off[-1, 0], m * ~rec_off[-1, 1]
    return rec_off[m, 0], rec_off[m, 1]


@njit(cache=True, nogil=True)
def _prefetch_record(rec_off, rec_i, rec_f, m):
    """Start fetching move ``m``'s record (no read of it: nothing waits), to its last
    entry where all records have one size (a record may straddle two cache lines)."""
    i, f = _record(rec_off, m)
    _prefetch(rec_i, i)
    _prefetch(rec_f, f)
    if rec_off[-1, 0] < 0:
        _prefetch(rec_i, i + ~rec_off[-1, 0] - 1)
        _prefetch(rec_f, f + ~rec_off[-1, 1] - 1)


@njit(cache=True, nogil=True)
def _prefetch_targets(rec_off, rec_i, m, z, V, lazy, bmin, B):
    """Start fetching what move ``m`` reads, its record being cached: the slots at its
    range ends and those of its caps' elements, for the tree the nodes above their
    leaves, and its contacts' variables."""
    i, _ = _record(rec_off, m)
    n_seg, n_cap = rec_i[i], rec_i[i + 1]
    n = bmin.shape[0] // 2
    i += _I_HEAD
    for _ in range(n_seg):
        _prefetch_slot(V, lazy, bmin, B, n, rec_i[i])
        _prefetch_slot(V, lazy, bmin, B, n, rec_i[i + 1])
        i += _I_SEG
    for _ in range(n_cap):
        _prefetch(z, rec_i[i])
        # the two elements of the cap's T_m (its own slot is next to o1's)
        _prefetch_slot(V, lazy, bmin, B, n, rec_i[i + 1])
        _prefetch_slot(V, lazy, bmin, B, n, rec_i[i + 2])
        i += _I_CAP


@njit(cache=True, nogil=True)
def _prefetch_slot(V, lazy, bmin, B, n, e):
    """Start fetching slot ``e`` and, for the tree (``n`` leaves), the nodes above its
    leaf."""
    _prefetch(V, e)
    if B < 0:
        _prefetch_path(lazy, bmin, n + e // -B)


@njit(cache=True, nogil=True)
def _prefetch_move(rec_off, rec_i, rec_f, m, V, lazy, bmin, B):
    """Start fetching what move ``m``'s chord reads first: its record, the slots at the
    ends of its ranges and, for the tree, the leaves' nodes."""
    i, f = _record(rec_off, m)
    _prefetch(rec_i, i)
    _prefetch(rec_f, f)
    n_seg = rec_i[i]
    i += _I_HEAD
    for _ in range(n_seg):
        a, b = rec_i[i], rec_i[i + 1]
        _prefetch(V, a)
        _prefetch(V, b)
        if B < 0:
            n = bmin.shape[0] // 2
            _prefetch_path(lazy, bmin, n + a // -B)
            _prefetch_path(lazy, bmin, n + b // -B)
        i += _I_SEG


#: tree nodes below this index are prefetched on the way up from a leaf; the top ones
#: (2^12 nodes, 64 KB in the two arrays) are read by every step and stay cached
_PREFETCH_FROM = 4096


@njit(cache=True, nogil=True)
def _prefetch_path(tag, tmin, p):
    """Start fetching the tree nodes a walk up from leaf node ``p`` reads: each node's
    ``tmin`` (its sibling shares the line) and ``tag``, while below the cached top."""
    while p >= _PREFETCH_FROM:
        _prefetch(tmin, p)
        _prefetch(tag, p)
        p >>= 1


@njit(cache=True, nogil=True)
def gibbs_advance(a, w, B, beta, rng, out_R, out_z, thin, rate_tol, push):
    """Run ``out_R.shape[0] * thin`` Gibbs steps of one chain, storing every thin-th state.

    ``out_z`` has shape ``(len(out_R), n_var)`` to store the variables, or ``(0, n_var)``.
    ``push`` (one entry per move, or empty) turns the steps into a greedy walk for
    overdispersed starts: move ``m`` goes the fraction ``|push[m]|`` of the way to the
    chord's end on the side of ``sign(push[m])`` (not at all when that end is infinite).
    The next step's move is drawn as soon as this step's draws are done (the generator
    is read in the same order either way; the last step of a call draws none ahead, so
    a chain advanced in pieces is one run) and prefetched while this one is applied;
    with ``len(w.ahead) == 2``, two ahead, kept in ``w.ahead`` (module docstring).
    The arrays are unpacked into locals once: the step functions take plain arrays,
    which LLVM keeps in registers (a NamedTuple argument measured 0.7x as fast).
    """
    rec_off, rec_i, rec_f = a.rec_off, a.rec_i, a.rec_f
    z, V, lazy, bmin, counts = w.z, w.V, w.lazy, w.bmin, w.counts
    n_moves = rec_off.shape[0] - 1
    store_z = out_z.shape[0] > 0
    greedy = push.shape[0] > 0
    n_steps = out_R.shape[0] * thin
    deep = w.ahead.shape[0] == 2  # two moves ahead; else one
    if n_steps > 0:
        if w.ahead[0] < 0:
            w.ahead[0] = rng.integers(0, n_moves)
        if deep and w.ahead[1] < 0:
            w.ahead[1] = rng.integers(0, n_moves)
    m_next, m_after = w.ahead[0], w.ahead[-1]
    step = 0
    for k in range(out_R.shape[0]):
        for _ in range(thin):
            step += 1
            counts[N_STEPS] += 1
            m = m_next
            i, f = _record(rec_off, m)
            lo, hi = _chord(i, f, rec_i, rec_f, B, z, V, lazy, bmin, counts)
            if not lo < hi:
                counts[N_EMPTY] += 1
                if deep:
                    m_next, m_after = m_after, rng.integers(0, n_moves)
                elif step < n_steps:
                    m_next = rng.integers(0, n_moves)
                continue
            if greedy:
                t = push[m] * hi if push[m] > 0.0 else -push[m] * lo
            else:
                if not np.isfinite(hi - lo):
                    counts[N_INF] += 1
                t, status = truncated_exponential(lo, hi, beta * rec_f[f], rng.random(),
                                                  rate_tol)
                if status != OK:
                    counts[STATUS] = IMPROPER_CHORD
                    w.ahead[:] = -1
                    return
            if deep:
                m_next, m_after = m_after, rng.integers(0, n_moves)
                _prefetch_record(rec_off, rec_i, rec_f, m_after)
                _prefetch_targets(rec_off, rec_i, m_next, z, V, lazy, bmin, B)
            elif step < n_steps:
                m_next = rng.integers(0, n_moves)
                _prefetch_move(rec_off, rec_i, rec_f, m_next, V, lazy, bmin, B)
            if greedy and not np.isfinite(t):
                continue
            _move(i, f, t, rec_i, rec_f, B, z, V, lazy, bmin)
        out_R[k] = gibbs_refresh(a, w, B)
        if store_z:
            out_z[k, :] = z
    if deep and n_steps > 0:
        w.ahead[0], w.ahead[1] = m_next, m_after
    else:
        w.ahead[:] = -1
