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

Layers
------
This module holds the protocol, the kernel classes and the choice between them
(:func:`make_kernel`). Below it, and importing nothing from it: the Gibbs engine
(:mod:`ensembles.chains._gibbs`, over :mod:`ensembles.chains._segtree`), the
hit-and-run engine (:mod:`ensembles.chains._hitrun_engine`), the numba pieces both
share (:mod:`ensembles.chains._chord`: :func:`truncated_exponential`, the one inverse
CDF, the status codes and counter slots) and the numba-free polyhedron checks
(:mod:`ensembles.chains.polyhedra`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from ensembles.chains._chord import COUNTER_NAMES, OK, STATUS, new_counts, truncated_exponential
from ensembles.chains._gibbs import GibbsWork, gibbs_advance, gibbs_arrays, gibbs_refresh
from ensembles.chains._hitrun_engine import HitRunWork, hitrun_advance, hitrun_arrays, hitrun_work
from ensembles.chains._segtree import n_leaves
from ensembles.chains.polyhedra import check_integrable, normalized_rows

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


@dataclass
class ChainState:
    """One chain: the kernel's working arrays (a NamedTuple, updated in place) and its
    own generator. ``arrays()`` and ``rng.bit_generator.state`` are all a chain file
    needs to continue it bit for bit (:meth:`Kernel.restore`).

    Examples
    --------
    A chain's arrays and its generator's state continue it bit for bit:

    >>> import copy
    >>> import numpy as np
    >>> from ensembles import make_kernel
    >>> from polycone import self_coupled_fiber, tension_polytope, threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> P = tension_polytope(net, 2 * threshold(net).lam)
    >>> kernel = make_kernel(P, kernel="scan", beta=P.dim / P.n_elements)
    >>> st = kernel.start(P.center, np.random.default_rng(0))
    >>> saved = {k: v.copy() for k, v in st.arrays().items()}
    >>> rng = copy.deepcopy(st.rng)
    >>> R1, _ = kernel.advance(st, n_draws=100, thin=P.dim)
    >>> again = kernel.restore(saved, rng)
    >>> R2, _ = kernel.advance(again, n_draws=100, thin=P.dim)
    >>> bool((R1 == R2).all())
    True
    """

    work: Any
    rng: np.random.Generator

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.array(v) for k, v in self.work._asdict().items()}


class Kernel:
    """The protocol: ``start``, ``advance``, ``counters`` (and ``restore`` for files).

    Examples
    --------
    Every kernel that :func:`make_kernel` returns follows this protocol:

    >>> from ensembles import Kernel, make_kernel
    >>> from polycone import self_coupled_fiber, tension_polytope, threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> P = tension_polytope(net, 2 * threshold(net).lam)
    >>> names = ("scan", "blocks", "tree", "generic")
    >>> kernels = [make_kernel(P, kernel=name, beta=1.0) for name in names]
    >>> all(isinstance(k, Kernel) for k in kernels)
    True
    """

    name: str

    def start(self, z0: np.ndarray, rng: np.random.Generator) -> ChainState:
        raise NotImplementedError

    def advance(self, st: ChainState, n_draws: int, thin: int, store_z: bool = False
                ) -> tuple[np.ndarray, np.ndarray | None]:
        """Run ``n_draws * thin`` steps; ``(R, z)`` of every ``thin``-th state."""
        raise NotImplementedError

    def restore(self, arrays: dict[str, np.ndarray], rng: np.random.Generator) -> ChainState:
        """The chain whose :meth:`ChainState.arrays` were saved."""
        fields = {k: np.array(arrays[k]) for k in self._work_type._fields if k in arrays}
        if "ahead" in self._work_type._fields and "ahead" not in arrays:  # an older file
            fields["ahead"] = np.full(getattr(self, "lookahead", 1), -1, dtype=np.int64)
        return ChainState(self._work_type(**fields), rng)

    def counters(self, st: ChainState) -> dict[str, int]:
        c = st.work.counts
        return {name: int(c[i]) for i, name in enumerate(COUNTER_NAMES)}

    def _check(self, st: ChainState) -> None:
        status = int(st.work.counts[STATUS])
        if status != OK:
            raise ValueError("exp(-beta sum T) is not integrable along a chord: the cone has "
                             "a recession direction with sum T <= 0 (not pointed in T >= 0?)")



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
    lookahead : {1, 2}, optional
        Moves each step draws ahead, to prefetch what they read while the step runs
        (:mod:`ensembles.chains._gibbs`): 2 by default for the tree (long fibres, where
        each read misses the caches), 1 otherwise. The two read the generator in
        different orders, so their chains differ bit for bit; both are exact.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import GibbsKernel
    >>> from polycone import self_coupled_fiber, tension_polytope, threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> P = tension_polytope(net, 2 * threshold(net).lam)
    >>> k = GibbsKernel(P, beta=P.dim / P.n_elements, block=0)  # 'scan'
    >>> st = k.start(P.center, np.random.default_rng(0))
    >>> R, z = k.advance(st, n_draws=10, thin=P.dim, store_z=True)
    >>> R.shape, z.shape, k.counters(st)["n_steps"]  # N<S>/<T> and z per draw
    ((10,), (10, 50), 500)
    """

    _work_type = GibbsWork

    def __init__(self, poly, beta: float, block: int | None = None, rate_tol: float = 1e-12,
                 moves=None, tree: bool = False, lookahead: int | None = None):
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
        self.lookahead = (2 if self.tree else 1) if lookahead is None else lookahead
        if self.lookahead not in (1, 2):
            raise ValueError(f"lookahead must be 1 or 2, got {lookahead!r}")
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
                      counts=new_counts(),
                      ahead=np.full(self.lookahead, -1, dtype=np.int64))
        gibbs_refresh(self.arrays, w, self._layout)
        return ChainState(w, rng)

    def advance(self, st, n_draws, thin, store_z=False, push=None):
        """See :meth:`Kernel.advance`; ``push``: a greedy walk (for starting points only)."""
        out_R = np.empty(int(n_draws))
        out_z = np.empty((int(n_draws) if store_z else 0, st.work.z.size))
        push = self._no_push if push is None else np.asarray(push, dtype=float)
        gibbs_advance(self.arrays, st.work, self._layout, self.beta, st.rng, out_R, out_z,
                       int(thin), self.rate_tol, push)
        self._check(st)
        return out_R, (out_z if store_z else None)

class CoordinateKernel(Kernel):
    """``'generic'``: coordinate hit-and-run on ``{G w <= 0}`` (the polytope's
    :meth:`~polycone.polytope.TensionPolytope.inequalities`, rows unit norm), target
    ``exp(-beta sum T)``; works for symmetrized networks too. Each step is an exact
    Gibbs step along one cycle coordinate, on the generic sparse rows.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import CoordinateKernel
    >>> from polycone import self_coupled_fiber, tension_polytope, threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> P = tension_polytope(net, 2 * threshold(net).lam)
    >>> k = CoordinateKernel(P, beta=P.dim / P.n_elements)
    >>> st = k.start(P.center, np.random.default_rng(0))
    >>> R, z = k.advance(st, n_draws=10, thin=P.dim, store_z=True)
    >>> R.shape, k.counters(st)["n_steps"]  # 10 draws of one sweep each
    ((10,), 500)
    """

    name = "generic"
    _work_type = HitRunWork

    def __init__(self, poly, beta: float, refresh_every: int | None = None,
                 dir_tol: float = 1e-12, oob_tol: float = 1e-9, rate_tol: float = 1e-12):
        self.poly = poly
        G, gsum = poly.inequalities()
        Gn, hn, _ = normalized_rows(G, np.zeros(G.shape[0]))
        self.rate = float(beta) * gsum
        check_integrable(Gn, self.rate, rate_tol)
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

    Examples
    --------
    Two kernels on one polytope give the same max-entropy average, within their errors:

    >>> import numpy as np
    >>> from ensembles import make_kernel, summarize
    >>> from polycone import self_coupled_fiber, tension_polytope, threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> P = tension_polytope(net, 2 * threshold(net).lam)
    >>> def chains(name):
    ...     k = make_kernel(P, kernel=name, beta=P.dim / P.n_elements)
    ...     rngs = [np.random.default_rng(c) for c in range(4)]
    ...     starts = [k.start(P.center, rng) for rng in rngs]
    ...     runs = [k.advance(st, n_draws=1000, thin=P.dim)[0] for st in starts]
    ...     return summarize(np.array(runs)[:, 200:])
    >>> a, b = chains("scan"), chains("generic")
    >>> bool(abs(a.mean - b.mean) < 4 * np.hypot(a.mcse, b.mcse))
    True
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
