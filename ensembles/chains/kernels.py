"""Markov kernels for ``exp(-beta sum T)`` on tension cones, behind one protocol.

The protocol (:class:`Kernel`)
------------------------------
``kernel.start(z0, rng)`` makes a :class:`ChainState` (the kernel's working arrays and
the chain's own ``numpy.random.Generator``, which it keeps for its whole life);
``kernel.advance(state, n_draws, thin)`` runs ``n_draws * thin`` steps and returns the
order parameter ``N<S>/<T>`` of every ``thin``-th state (and the transfer variables
``z`` when asked); ``kernel.counters(state)`` reports steps, empty chords, points met
just outside a facet (out of range: treated as on it) and chords unbounded on one
side. A chain advanced in pieces is bit for bit the chain advanced at once: the state
holds everything the next step needs.

Kernels: :class:`GibbsKernel` (``'scan'``: range scans, ``'blocks'``: square-root
blocks, ``'tree'``: a segment tree) and :class:`CoordinateKernel` (``'generic'``:
coordinate hit-and-run on the sparse inequalities ``G w <= 0`` in cycle coordinates, for
symmetrized networks too).

Gibbs kernels
-------------
Each step picks a cycle move ``m`` at random (from the basis, or from an overcomplete
:class:`polycone.moves.MoveSet` whose first moves are the basis) and draws its
coefficient ``t`` from the exact conditional, a truncated exponential with rate ``beta
g_m`` on the chord. A move adds ``coef * t`` to a few contiguous element ranges, so the
state is kept in one *interleaved* array ``V`` per chain: slot ``2e - f`` holds the
tension of flat element ``e`` on fiber ``f``, and the slot just before it (between
elements ``e - 1`` and ``e``) holds, if that position is the over-wrapped side of a
contact, the contact's cap slack in tension units, ``q_c = T_m,c - |delta_c| / (lam
xi_c)`` (else ``+inf``; forced zeros are ``+inf`` too, since no move touches them). An
element range ``[i, j]`` is then the slot range ``[2i - f, 2j - f]``, which holds
exactly the caps of the contacts strictly inside it, whose ``T_m`` changes by the same
``coef * t``; the caps of the moved contacts (at the range ends) are handled one by one.
So a chord is a range minimum and a move a range add, and the three layouts of ``V``
differ only in these primitives (and a point get/set): ``block = 0`` scans the ranges
(O(range) per step, best for small N); ``block = B > 0`` keeps a lazy add and a minimum
per block of ``B`` slots (O(B + range / B) per step); ``tree=True`` keeps a segment tree
with lazy adds over leaves of ``B`` slots (:mod:`ensembles.chains._segtree`,
O(B + log n_slots) per range), for long ranges (the self-coupled fibre's are ~N/3).
Every stored draw recomputes ``T`` and ``V`` from ``z`` (prefix sums; for cycle moves
``z`` is re-projected onto the closure subspace), so that rounding cannot accumulate.
Non-symmetrized networks only (a symmetrized ``T_m`` mixes two fibers' ranges).

Shared numba pieces: :func:`truncated_exponential` (the one inverse CDF), the status
codes and counter slots, and the hit-and-run step of :mod:`ensembles.chains.hitrun`.
Arrays reach numba as NamedTuples (:class:`GibbsArrays`, :class:`GibbsWork`,
:class:`HitRunArrays`, :class:`HitRunWork`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from ensembles.chains._segtree import (
    n_leaves,
    tree_build,
    tree_get,
    tree_range_add,
    tree_range_min,
    tree_set,
)

__all__ = [
    "ChainState",
    "CoordinateKernel",
    "GibbsKernel",
    "Kernel",
    "TREE_LEAF",
    "TREE_MIN_SLOTS",
    "default_block",
    "range_block",
    "make_kernel",
    "mean_range_slots",
    "truncated_exponential",
]

# status codes of every kernel
OK = 0
UNBOUNDED_CHORD = 1  # uniform law on an unbounded chord
IMPROPER_CHORD = 2  # exponential density not integrable along the chord
# slots of the per-chain counters
N_STEPS, N_EMPTY, N_OOB, N_INF, STATUS = range(5)
COUNTER_NAMES = ("n_steps", "n_empty_chords", "n_out_of_range", "n_infinite_chords")


# --------------------------------------------------------------------------- shared


@njit(cache=True, nogil=True)
def truncated_exponential(lo, hi, rate, u, rate_tol):
    """``t`` on ``[lo, hi]`` with density ``∝ exp(-rate t)``, by inverse CDF of ``u``.

    ``rate = 0`` (or ``|rate| (hi - lo) <= rate_tol``) is the uniform law. Stable for
    huge and tiny rates and for infinite ends (``expm1``/``log1p``). Returns
    ``(t, status)``: :data:`UNBOUNDED_CHORD` or :data:`IMPROPER_CHORD` when the law
    does not exist on the chord.
    """
    length = hi - lo
    if rate == 0.0 or abs(rate) * length <= rate_tol:
        if not np.isfinite(length):
            return 0.0, UNBOUNDED_CHORD
        return lo + u * length, OK
    k = abs(rate)
    if rate > 0.0:
        if not np.isfinite(lo):
            return 0.0, IMPROPER_CHORD
        t = lo - np.log1p(u * np.expm1(-k * length)) / k
    else:
        if not np.isfinite(hi):
            return 0.0, IMPROPER_CHORD
        # 1 - u keeps t increasing in u, a true inverse CDF
        t = hi + np.log1p((1.0 - u) * np.expm1(-k * length)) / k
    return min(max(t, lo), hi), OK


def _new_counts() -> np.ndarray:
    return np.zeros(5, dtype=np.int64)


@dataclass
class ChainState:
    """One chain: the kernel's working arrays (a NamedTuple, updated in place) and its
    own generator. ``arrays()`` and ``rng.bit_generator.state`` are all a chain file
    needs to continue it bit for bit (:meth:`Kernel.restore`)."""

    work: Any
    rng: np.random.Generator

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.array(v) for k, v in self.work._asdict().items()}


class Kernel:
    """The protocol: ``start``, ``advance``, ``counters`` (and ``restore`` for files)."""

    name: str

    def start(self, z0: np.ndarray, rng: np.random.Generator) -> ChainState:
        raise NotImplementedError

    def advance(self, st: ChainState, n_draws: int, thin: int, store_z: bool = False
                ) -> tuple[np.ndarray, np.ndarray | None]:
        """Run ``n_draws * thin`` steps; ``(R, z)`` of every ``thin``-th state."""
        raise NotImplementedError

    def restore(self, arrays: dict[str, np.ndarray], rng: np.random.Generator) -> ChainState:
        """The chain whose :meth:`ChainState.arrays` were saved."""
        return ChainState(self._work_type(**{k: np.array(arrays[k])
                                             for k in self._work_type._fields}), rng)

    def counters(self, st: ChainState) -> dict[str, int]:
        c = st.work.counts
        return {name: int(c[i]) for i, name in enumerate(COUNTER_NAMES)}

    def _check(self, st: ChainState) -> None:
        status = int(st.work.counts[STATUS])
        if status != OK:
            raise ValueError("exp(-beta sum T) is not integrable along a chord: the cone has "
                             "a recession direction with sum T <= 0 (not pointed in T >= 0?)")


# --------------------------------------------------------------------------- Gibbs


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
    t = {k: getattr(poly, k) for k in _MOVE_KEYS} if moves is None else moves.tables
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


_MOVE_KEYS = ("seg_ptr", "seg_lo", "seg_hi", "seg_coef", "mv_ptr", "mv_var", "mv_coef",
              "cap_ptr", "cap_c", "cap_u", "cap_h", "g")


#: Mean range (slots) from which ``make_kernel(kernel='auto')`` picks the tree over
#: blocks. Measured on self-coupled fibres at eps = 1 (``python -m studies.bench_tree``),
#: tree / blocks steps per second: 0.81 at N = 1000, 0.83 at N = 4000, 0.86 at N = 10^4
#: (mean ranges ~670, ~2700, ~6700 slots). Beyond, the LP setup takes minutes, so the
#: rule is extrapolated from one step's primitives alone (same ranges, no LP): blocks /
#: tree time 1.0 at 6700 slots, 1.16 at 13000 (N = 2 10^4), 1.3 at N = 5 10^4, 1.9 at
#: N = 2 10^5; the kernel ran ~0.1 below that ratio at N = 10^4, so the tree from ~20000
#: slots (N ~ 3 10^4) on.
TREE_MIN_SLOTS = 20000

#: Slots per leaf of the ``'tree'`` layout: end scans of two cache lines, and a tree 8
#: times smaller than one leaf per slot (measured by ``python -m studies.bench_tree``).
TREE_LEAF = 8


def default_block(n_slots: int) -> int:
    """Block size of the square-root layout: ``~ sqrt(n_slots / 2)``, at least 16."""
    return max(16, int(math.sqrt(n_slots / 2)))


def range_block(moves) -> int:
    """Block size for a :class:`polycone.moves.MoveSet`: ``sqrt`` of its mean range in
    slots (``O(B + range / B)`` a range is least there); 0 (scan) below 8, where a scan
    measured as fast (yarn N = 32 to 256, ``python -m studies bench_moves``)."""
    t = moves.tables
    mean_slots = 2.0 * float(np.mean(t["seg_hi"] - t["seg_lo"] + 1)) if t["seg_lo"].size else 0
    b = int(math.sqrt(mean_slots))
    return b if b >= 8 else 0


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
def _refresh(a, w, B):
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
def _gibbs_advance(a, w, B, beta, rng, out_R, out_z, thin, rate_tol, push):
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
        out_R[k] = _refresh(a, w, B)
        if store_z:
            out_z[k, :] = z


class GibbsKernel(Kernel):
    """Exact Gibbs moves along cycles: ``'scan'`` (``block=0``), ``'blocks'`` or ``'tree'``.

    Parameters
    ----------
    poly : TensionPolytope
    beta : float
        Rate of ``exp(-beta sum T)``.
    block : int, optional
        Slots per block (0: scan; default :func:`default_block`); with ``tree``, slots
        per leaf of the tree (default :data:`TREE_LEAF`).
    rate_tol : float
        Chords with ``|rate| length <= rate_tol`` are drawn uniformly.
    moves : polycone.moves.MoveSet, optional
        Step directions (default: the basis alone); each step picks one uniformly.
    tree : bool, default False
        Keep the slots in a segment tree (:mod:`ensembles.chains._segtree`): a chord and
        a move cost ``O(leaf + log n_slots)`` per range instead of ``O(range)`` (scan) or
        ``O(block + range / block)`` (blocks). Same steps as the other layouts, to
        rounding.
    """

    _work_type = GibbsWork

    def __init__(self, poly, beta: float, block: int | None = None, rate_tol: float = 1e-12,
                 moves=None, tree: bool = False):
        self.arrays = gibbs_arrays(poly, moves)
        self.n_moves = int(self.arrays.g.size)
        self.n_slots = int(2 * poly.n_elements - poly.net.n_fibers)
        if tree:
            block = TREE_LEAF if block is None else int(block)
            if block < 1:
                raise ValueError(f"block (slots per tree leaf) must be >= 1, got {block!r}")
        elif block is None:
            block = default_block(self.n_slots) if moves is None else max(4, range_block(moves))
        elif int(block) < 0:
            raise ValueError(f"block must be >= 0 (0: scan), got {block!r}")
        self.block = int(block)
        self.tree = bool(tree)
        self.name = "tree" if tree else "scan" if self.block == 0 else "blocks"
        # the layout code of the numba primitives: 0 scan, B > 0 blocks, -leaf tree
        self._layout = -self.block if tree else self.block
        self.beta = float(beta)
        self.rate_tol = float(rate_tol)
        self._no_push = np.empty(0)

    def start(self, z0: np.ndarray, rng: np.random.Generator) -> ChainState:
        if self.tree:
            nb = 2 * n_leaves(self.n_slots, self.block)
        else:
            nb = 1 if self.block == 0 else -(-self.n_slots // self.block)
        w = GibbsWork(z=np.array(z0, dtype=float), V=np.empty(self.n_slots), lazy=np.zeros(nb),
                      bmin=np.empty(nb), T=np.empty(self.arrays.el_slot.size),
                      counts=_new_counts())
        _refresh(self.arrays, w, self._layout)
        return ChainState(w, rng)

    def advance(self, st, n_draws, thin, store_z=False, push=None):
        """See :meth:`Kernel.advance`; ``push``: a greedy walk (for starting points only)."""
        out_R = np.empty(int(n_draws))
        out_z = np.empty((int(n_draws) if store_z else 0, st.work.z.size))
        push = self._no_push if push is None else np.asarray(push, dtype=float)
        _gibbs_advance(self.arrays, st.work, self._layout, self.beta, st.rng, out_R, out_z,
                       int(thin), self.rate_tol, push)
        self._check(st)
        return out_R, (out_z if store_z else None)


# --------------------------------------------------------------------------- hit-and-run


class HitRunArrays(NamedTuple):
    """``{G y <= h}`` (rows unit norm) as CSR and CSC, and the rate of ``exp(-rate . y)``."""

    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    colptr: np.ndarray
    rowidx: np.ndarray
    cdata: np.ndarray
    h: np.ndarray
    rate: np.ndarray


class HitRunWork(NamedTuple):
    """Working arrays of one hit-and-run chain: the point, its slack, counters, sums."""

    y: np.ndarray
    r: np.ndarray
    counts: np.ndarray
    sums: np.ndarray  # chord length sum, step sum, least slack met, largest drift


CHORD_SUM, STEP_SUM, MIN_SLACK, MAX_DRIFT = range(4)


def hitrun_work(y0: np.ndarray, r0: np.ndarray) -> HitRunWork:
    return HitRunWork(np.array(y0, dtype=float), np.array(r0, dtype=float), _new_counts(),
                      np.array([0.0, 0.0, np.inf, 0.0]))


@njit(cache=True, nogil=True)
def _ratio_bound(slack, a, lo, hi, dir_tol, oob_tol):
    """Narrow the chord ``[lo, hi]`` by one row ``t a <= slack``; also: was it outside?"""
    out = slack < -oob_tol
    # a point that drifted slightly outside is treated as on the facet, so the chord
    # still contains t = 0 and the next steps move it back inside
    s = slack if slack > 0.0 else 0.0
    # |a| <= dir_tol: parallel to the facet within rounding, the ratio would be noise
    if a > dir_tol:
        t = s / a
        if t < hi:
            hi = t
    elif a < -dir_tol:
        t = s / a
        if t > lo:
            lo = t
    return lo, hi, out


@njit(cache=True, nogil=True)
def _refresh_slack(P, w, oob_tol):
    """Recompute ``r = h - G y`` from scratch; record drift and points outside."""
    outside = False
    for i in range(P.h.shape[0]):
        acc = P.h[i]
        for p in range(P.indptr[i], P.indptr[i + 1]):
            acc -= P.data[p] * w.y[P.indices[p]]
        drift = abs(acc - w.r[i])
        if drift > w.sums[MAX_DRIFT]:
            w.sums[MAX_DRIFT] = drift
        if acc < -oob_tol:
            outside = True
        w.r[i] = acc
    if outside:
        w.counts[N_OOB] += 1


@njit(cache=True, nogil=True)
def _coordinate_chord(colptr, rowidx, cdata, r, j, sums, dir_tol, oob_tol):
    """Chord along axis ``j`` (one sparse column); also: was the point outside a row?"""
    lo = -np.inf
    hi = np.inf
    outside = False
    for p in range(colptr[j], colptr[j + 1]):
        i = rowidx[p]
        lo, hi, bad = _ratio_bound(r[i], cdata[p], lo, hi, dir_tol, oob_tol)
        outside |= bad
        if r[i] < sums[MIN_SLACK]:
            sums[MIN_SLACK] = r[i]
    return lo, hi, outside


@njit(cache=True, nogil=True)
def _random_chord(indptr, indices, data, r, u, gu, sums, dir_tol, oob_tol):
    """Chord along the unit direction ``u`` (one sparse mat-vec, kept in ``gu``)."""
    lo = -np.inf
    hi = np.inf
    outside = False
    for i in range(r.shape[0]):
        a = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            a += data[p] * u[indices[p]]
        gu[i] = a
        lo, hi, bad = _ratio_bound(r[i], a, lo, hi, dir_tol, oob_tol)
        outside |= bad
        if r[i] < sums[MIN_SLACK]:
            sums[MIN_SLACK] = r[i]
    return lo, hi, outside


@njit(cache=True, nogil=True)
def _random_direction(u, rate, rng):
    """Fill ``u`` with a uniformly random unit vector; return the rate along it."""
    norm2 = 0.0
    for q in range(u.shape[0]):
        u[q] = rng.standard_normal()
        norm2 += u[q] * u[q]
    inv = 1.0 / np.sqrt(norm2)
    slope = 0.0
    for q in range(u.shape[0]):
        u[q] *= inv
        slope += rate[q] * u[q]
    return slope


@njit(cache=True, nogil=True)
def hitrun_advance(P, w, rng, out, thin, random_dir, refresh_every, dir_tol, oob_tol,
                   rate_tol):
    """Run ``out.shape[0] * thin`` hit-and-run steps, storing every thin-th ``y``.

    ``P.rate`` is all zeros for the uniform target. The slack is recomputed every
    ``refresh_every`` steps (counted over the chain's life, so pieces equal one run).
    The step functions take plain arrays (unpacked once), as in the Gibbs kernel.
    """
    y, r, counts, sums = w.y, w.r, w.counts, w.sums
    colptr, rowidx, cdata, rate = P.colptr, P.rowidx, P.cdata, P.rate
    d = y.shape[0]
    u = np.empty(d)
    gu = np.empty(r.shape[0])
    for k in range(out.shape[0]):
        for _ in range(thin):
            counts[N_STEPS] += 1
            if refresh_every > 0 and counts[N_STEPS] % refresh_every == 0:
                _refresh_slack(P, w, oob_tol)
            j = 0
            if random_dir:
                slope = _random_direction(u, rate, rng)
                lo, hi, outside = _random_chord(P.indptr, P.indices, P.data, r, u, gu, sums,
                                                dir_tol, oob_tol)
            else:
                j = rng.integers(0, d)
                slope = rate[j]
                lo, hi, outside = _coordinate_chord(colptr, rowidx, cdata, r, j, sums, dir_tol,
                                                    oob_tol)
            if outside:
                counts[N_OOB] += 1
            if not lo < hi:
                counts[N_EMPTY] += 1
            t, status = truncated_exponential(lo, hi, slope, rng.random(), rate_tol)
            if status != OK:
                counts[STATUS] = status
                return
            if np.isfinite(hi - lo):
                sums[CHORD_SUM] += hi - lo
            else:
                counts[N_INF] += 1
            sums[STEP_SUM] += abs(t)
            if random_dir:
                for q in range(d):
                    y[q] += t * u[q]
                for i in range(r.shape[0]):
                    r[i] -= t * gu[i]
            else:
                y[j] += t
                for p in range(colptr[j], colptr[j + 1]):
                    r[rowidx[p]] -= t * cdata[p]
        out[k, :] = y


def hitrun_arrays(Gn, Gc, hn: np.ndarray, rate: np.ndarray) -> HitRunArrays:
    return HitRunArrays(Gn.indptr, Gn.indices, Gn.data, Gc.indptr, Gc.indices, Gc.data,
                        hn, rate)


class CoordinateKernel(Kernel):
    """``'generic'``: coordinate hit-and-run on ``{G w <= 0}`` (the polytope's
    :meth:`~polycone.polytope.TensionPolytope.inequalities`, rows unit norm), target
    ``exp(-beta sum T)``; works for symmetrized networks too. Each step is an exact
    Gibbs step along one cycle coordinate, on the generic sparse rows."""

    name = "generic"
    _work_type = HitRunWork

    def __init__(self, poly, beta: float, refresh_every: int | None = None,
                 dir_tol: float = 1e-12, oob_tol: float = 1e-9, rate_tol: float = 1e-12):
        import scipy.sparse as sp

        from ensembles.chains.hitrun import _check_integrable, _normalized

        self.poly = poly
        G, gsum = poly.inequalities()
        Gn, hn, _ = _normalized(G, np.zeros(G.shape[0]))
        self.rate = float(beta) * gsum
        _check_integrable(Gn, self.rate, rate_tol)
        self.G = Gn
        self.P = hitrun_arrays(Gn, sp.csc_array(Gn), hn, self.rate)
        self.refresh_every = max(100, 10 * poly.dim) if refresh_every is None else refresh_every
        self.tols = (float(dir_tol), float(oob_tol), float(rate_tol))

    def start(self, z0, rng):
        y = self.poly.to_w(np.asarray(z0, dtype=float))
        return ChainState(hitrun_work(y, self.P.h - self.G @ y), rng)

    def advance(self, st, n_draws, thin, store_z=False):
        out = np.empty((int(n_draws), self.poly.dim))
        hitrun_advance(self.P, st.work, st.rng, out, int(thin), False, int(self.refresh_every),
                       *self.tols)
        self._check(st)
        z = self.poly.to_z(out)
        return self.poly.order_parameter(z), (z if store_z else None)


KERNELS = ("auto", "scan", "blocks", "tree", "generic")


def mean_range_slots(poly, moves=None) -> float:
    """Mean length in slots of the element ranges the Gibbs moves add to (of ``moves``,
    or of the basis): what one step's range minimum and range add cover."""
    lo, hi = ((poly.seg_lo, poly.seg_hi) if moves is None
              else (moves.tables["seg_lo"], moves.tables["seg_hi"]))
    return 2.0 * float(np.mean(hi - lo + 1)) if lo.size else 0.0


def make_kernel(poly, kernel: str, beta: float, block: int | None = None,
                moves=None) -> Kernel:
    """The kernel named ``kernel`` ('auto', 'scan', 'blocks', 'tree', 'generic') for ``poly``.

    ``'auto'``: ``'generic'`` for a symmetrized network; else, when ``block`` is not
    given, ``'tree'`` where the moves' mean range (:func:`mean_range_slots`) is at least
    :data:`TREE_MIN_SLOTS` slots, ``'scan'`` for a move set of short ranges
    (:func:`range_block`), and ``'blocks'`` in between (and whenever ``block`` is given).
    On the self-coupled fibre (a range of ~N/3 elements per move, ~2N/3 slots) this is
    the tree from N ~ 1.5 TREE_MIN_SLOTS ~ 3 10^4, where it is expected faster than
    blocks (see :data:`TREE_MIN_SLOTS`; ``python -m studies.bench_tree``). ``moves`` (a
    :class:`polycone.moves.MoveSet`) sets the Gibbs kernels' step directions; ``block``
    is the block size of ``'blocks'`` or the leaf size of ``'tree'``.
    """
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be 'auto', 'scan', 'blocks', 'tree' or 'generic', "
                         f"got {kernel!r}")
    if kernel == "auto":
        kernel = "generic" if poly.net.symmetrized else "blocks"
        if kernel == "blocks" and block is None:
            if mean_range_slots(poly, moves) >= TREE_MIN_SLOTS:
                kernel = "tree"  # long ranges: O(log n) beats O(sqrt(range))
            elif moves is not None and not range_block(moves):
                kernel = "scan"  # short moves: a range scan is as fast as blocks
    if kernel == "generic":
        return CoordinateKernel(poly, beta)
    if kernel == "tree":
        return GibbsKernel(poly, beta, block=block, moves=moves, tree=True)
    return GibbsKernel(poly, beta, block=0 if kernel == "scan" else block, moves=moves)
