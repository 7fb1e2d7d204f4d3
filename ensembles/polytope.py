"""The tension polytope ``P = cone ∩ {<T> = 1}`` in transfer coordinates, and its sampling.

Transfer coordinates
--------------------
Each contact ``c`` gets one variable ``delta_c = D_a``, the tension it passes to fiber
``a`` (fiber ``b`` loses it); a fiber with a loaded start gets one more, its ``T[f, 0]``.
Element tensions are prefix sums of these jumps along each fiber, so force balance holds
by construction. What is left:

* ``T >= 0`` and the caps ``|delta_c| <= lam xi_c T_m,c``;
* one *closure* row per fiber with a free end (its last element is zero). The closure
  rows are the incidence matrix of the multigraph whose nodes are fibers (all fibers
  with a loaded end merged into one unconstrained "ground" node) and whose edges are
  contacts (and loaded starts, edges to ground). The moves that keep closure are the
  graph's cycles: a self-loop (a contact of a fiber with itself: every contact of the
  self-coupled fiber) is a move by itself, and each non-tree edge of a breadth-first
  spanning forest closes one fundamental cycle. The cycle coefficients ``w`` are the
  full-dimensional coordinates of the cone, ``z = Z w``;
* forced zeros (``Cone.forced_zeros``): on each fiber they form a prefix and a suffix
  grown from the free ends (every propagation rule adds an element next to a zero one),
  so the contacts inside them pass nothing (``delta_c = 0``) and are removed, with the
  loaded starts that are forced to zero. No other equality is left.

A move along cycle ``m`` by ``t`` adds ``+-t`` to a few contiguous ranges of elements (one
per fiber on the cycle), the property the Gibbs kernels of :mod:`ensembles.gibbs` exploit:
a chord needs the minimum of ``T`` (and of the caps of contacts inside the ranges, which
change alike) over those ranges, plus the caps of the moved contacts themselves.

Sampling (the exponential trick)
--------------------------------
The whole cone is sampled with density ``exp(-beta sum T)`` and each draw is rescaled
to ``<T> = 1``: in polar form ``w = r y`` (``y`` on the slice) the density is
``r^(d-1) exp(-beta r n_el) dr dy``, so ``y`` is exactly uniform on the slice, and the
order parameter ``N<S>/<T>`` is scale-free, so it is evaluated on the unscaled draws.
Without the slice's equality a single cycle can move alone, and the coordinate step is
an exact Gibbs step: a truncated exponential on the chord.

Contents: :func:`tension_polytope` builds a :class:`TensionPolytope` (with a strictly
interior point by LP and chain starts spread towards LP vertices);
:func:`max_entropy_slack` runs chains until a target relative MCSE or a wall budget and
returns a :class:`MaxEntropyResult` record with the error-against-time trace.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
import pandas as pd
import scipy.sparse as sp
from scipy.optimize import linprog

from ensembles.seeds import child_seed, root_seed
from polycone.cone import Cone, tension_cone
from polycone.networks import ContactNetwork

__all__ = [
    "MaxEntropyResult",
    "PolytopeError",
    "TensionPolytope",
    "max_entropy_slack",
    "tension_polytope",
]

#: Default smallest depth of the interior point (min over facets of the slack, in units
#: of the mean tension; caps measured as ``S_c / (lam xi_c)``) accepted for sampling.
THIN_TOL = 1e-9


class PolytopeError(ValueError):
    """The tension polytope is empty, not full-dimensional, or too thin to sample."""


# --------------------------------------------------------------------------- polytope


@dataclass(frozen=True, eq=False)
class TensionPolytope:
    """The polytope ``cone ∩ {<T> = 1}`` of a network at ``lam``, in transfer coordinates.

    Attributes
    ----------
    cone : Cone
    lam : float
    n_var : int
        Transfer variables: one per contact (``z[c] = delta_c = D_a``), then one per
        fiber with a loaded start (its ``T[f, 0]``).
    var_pos, var_sgn : int arrays, (n_var, 2)
        Flat element index at which each variable's jump starts, and its sign (+1 on
        fiber a, -1 on fiber b; the second column of a loaded start has sign 0).
    active : bool array, (n_var,)
        Variables not forced to zero.
    zero : bool array, (n_elements,)
        Elements forced to zero (free ends included).
    seg_ptr, seg_lo, seg_hi, seg_coef : arrays
        Per move (CSR by ``seg_ptr``): element ranges ``[lo, hi]`` (flat, inclusive)
        whose tension changes by ``coef * t``.
    mv_ptr, mv_var, mv_coef : arrays
        Per move: the variables it changes, ``z[var] += coef * t``.
    cap_ptr, cap_c, cap_u, cap_h : arrays
        Per move: its moved contacts, with ``d delta_c / dt`` and ``d T_m,c / dt``.
    g : float array, (d,)
        ``d (sum T) / dt`` of each move.
    key_var : int array, (d,)
        A variable changed by move ``m`` only, with coefficient 1: ``w[m] = z[key_var[m]]``.
    self_loops : bool
        True when every move is a single variable (no closure coupling).
    center : float array, (n_var,)
        A strictly interior point with ``sum T = n_elements``.
    depth : float
        Its depth: the least slack of ``T >= 0`` and of the caps (as ``S_c / (lam xi_c)``),
        in units of the mean tension.
    seconds : float
        Wall time of the construction, interior-point LP included.
    """

    cone: Cone
    lam: float
    n_var: int
    var_pos: np.ndarray
    var_sgn: np.ndarray
    var_fiber: np.ndarray
    active: np.ndarray
    zero: np.ndarray
    seg_ptr: np.ndarray
    seg_lo: np.ndarray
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
    self_loops: bool
    center: np.ndarray
    depth: float
    seconds: float
    info: dict[str, Any] = field(default_factory=dict)

    # -- sizes ------------------------------------------------------------------------
    @property
    def net(self) -> ContactNetwork:
        return self.cone.net

    @property
    def dim(self) -> int:
        """Dimension of the cone (number of moves); the slice has ``dim - 1``."""
        return int(self.g.size)

    @property
    def n_elements(self) -> int:
        return self.cone.n_elements

    @property
    def segment_work(self) -> int:
        """Total length of all move ranges: the non-zeros of the dense-ish map ``T(w)``."""
        return int(np.sum(self.seg_hi - self.seg_lo + 1))

    # -- maps -------------------------------------------------------------------------
    def tensions(self, z: np.ndarray) -> np.ndarray:
        """Element tensions ``T`` of transfer variables ``z`` (shape (..., n_var)).

        Prefix sums of the jumps along each fiber; forced zeros are set exactly to 0, so
        that round-off in the closure does not show as tension on a free end.
        """
        z = np.asarray(z, dtype=float)
        lead = z.shape[:-1]
        z2 = z.reshape(-1, self.n_var)
        J = np.zeros((z2.shape[0], self.n_elements))
        for j in range(2):
            s = self.var_sgn[:, j]
            ok = s != 0
            np.add.at(J, (slice(None), self.var_pos[ok, j]), z2[:, ok] * s[ok])
        off = self.net.offsets
        T = np.empty_like(J)
        for f in range(self.net.n_fibers):
            T[:, off[f]:off[f + 1]] = np.cumsum(J[:, off[f]:off[f + 1]], axis=1)
        T[:, self.zero] = 0.0
        return T.reshape(*lead, self.n_elements)

    def order_parameter(self, z: np.ndarray) -> np.ndarray:
        """``N<S>/<T>`` of transfer variables ``z`` (shape (..., n_var)); scale-free."""
        T = self.tensions(z)
        c = self.cone
        lx = self.lam * self.net.xi
        if self.net.symmetrized:
            Tm = (T[..., c.o0] + T[..., c.o1] + T[..., c.p0] + T[..., c.p1]) / 4
        else:
            Tm = (T[..., c.o0] + T[..., c.o1]) / 2
        delta = np.asarray(z)[..., : self.net.n_contacts]
        S = lx * Tm - np.abs(delta)
        return self.net.N_mean * (S.sum(axis=-1) / (2 * self.net.n_contacts)) / T.mean(axis=-1)

    def to_w(self, z: np.ndarray) -> np.ndarray:
        """Cycle coordinates ``w`` of ``z`` (shape (..., n_var) -> (..., dim))."""
        return np.asarray(z)[..., self.key_var]

    def cycle_matrix(self) -> sp.csr_array:
        """``Z`` (n_var, dim), sparse: ``z = Z w``."""
        cols = np.repeat(np.arange(self.dim), np.diff(self.mv_ptr))
        return sp.csr_array((self.mv_coef, (self.mv_var, cols)), shape=(self.n_var, self.dim))

    def to_z(self, w: np.ndarray) -> np.ndarray:
        """Transfer variables of cycle coordinates (exactly on the closure subspace)."""
        w = np.asarray(w, dtype=float)
        return (self.cycle_matrix() @ w.reshape(-1, self.dim).T).T.reshape(
            *w.shape[:-1], self.n_var)

    def tension_map(self) -> sp.csr_array:
        """``BZ`` (n_elements, dim), sparse: ``T = BZ w``; its non-zeros are ``segment_work``."""
        lens = self.seg_hi - self.seg_lo + 1
        nnz = int(lens.sum())
        starts = np.repeat(self.seg_lo - np.concatenate([[0], np.cumsum(lens)[:-1]]), lens)
        rows = starts + np.arange(nnz)
        move_of_seg = np.repeat(np.arange(self.dim), np.diff(self.seg_ptr))
        cols = np.repeat(move_of_seg, lens)
        vals = np.repeat(self.seg_coef, lens)
        return sp.csr_array((vals, (rows, cols)), shape=(self.n_elements, self.dim))

    def inequalities(self) -> tuple[sp.csr_array, np.ndarray]:
        """``(G, c)`` in cycle coordinates: the cone is ``{G w <= 0}``, ``c = d(sum T)/dw``.

        For the generic samplers of :mod:`ensembles.hitrun`. Rows: ``-T_e`` on elements not
        forced to zero, then the ``+`` and ``-`` caps of active contacts (any ``T_m``).
        """
        BZ = self.tension_map()
        act = self.active[: self.net.n_contacts]
        keep = ~self.zero
        D, M = self.cone.D[act], self.cone.M[act]
        G = sp.vstack([-BZ[keep], (D - self.lam * M) @ BZ, (-D - self.lam * M) @ BZ],
                      format="csr")
        G.eliminate_zeros()
        return sp.csr_array(G), np.asarray(BZ.sum(axis=0)).ravel()

    def depth_of(self, z: np.ndarray) -> float:
        """Least slack of ``z`` (rescaled to ``<T> = 1``) over ``T >= 0`` and the caps."""
        return _depth(self, np.asarray(z, dtype=float))

    # -- starts -----------------------------------------------------------------------
    def vertex(self, rng: np.random.Generator) -> np.ndarray:
        """A vertex of the slice ``sum T = n_elements`` under a random linear objective."""
        res = _cone_lp(self.cone, self.lam, self.zero, self.active,
                       objective=rng.standard_normal(self.n_elements), depth=False)
        return _z_of_T(self, res[: self.n_elements])

    def starts(self, n_chains: int, seed: Any = None, spread: float = 0.9) -> np.ndarray:
        """Chain starts far apart: ``(1 - spread) center + spread vertex_k``, in ``z``.

        Chain 0 starts at the centre itself; the others at points pulled from the centre
        towards vertices of random LPs (strictly interior for ``spread < 1``).
        """
        if not 0.0 <= spread < 1.0:
            raise ValueError(f"spread must be in [0, 1), got {spread!r}")
        ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        rng = np.random.default_rng(ss)
        out = [self.center.copy()]
        for _ in range(1, n_chains):
            v = self.vertex(rng)
            out.append(self.to_z(self.to_w((1 - spread) * self.center + spread * v)))
        return np.array(out)


def _fiber_of_element(net: ContactNetwork) -> np.ndarray:
    return np.repeat(np.arange(net.n_fibers), net.N + 1)


def _cone_lp(cone: Cone, lam: float, zero: np.ndarray, active: np.ndarray, *,
             objective: np.ndarray | None = None, depth: bool = True,
             s_max: float = 1.0, ipm_above: int = 1500) -> np.ndarray:
    """Solve an LP over the cone in T space with ``sum T = n_elements`` (HiGHS).

    ``depth=True``: maximize ``s`` with ``T_e >= s`` (non-zero elements) and
    ``S_c^+- >= s lam xi_c`` (active contacts); else minimize ``objective . T`` (a vertex).
    Above ``ipm_above`` elements the depth LP runs HiGHS' interior-point solver without
    crossover: its point is central in the optimal face, and a vertex is not needed.
    Returns ``[T, s]``; raises :class:`PolytopeError` when HiGHS finds no optimum.
    """
    import highspy

    net = cone.net
    ne, nc = cone.n_elements, cone.n_contacts
    act = active[:nc]
    free = ~zero
    nf = int(free.sum())
    na = int(act.sum())
    rows_T = sp.csr_array((-np.ones(nf), (np.arange(nf), np.flatnonzero(free))), shape=(nf, ne))
    D, M = cone.D[act], cone.M[act]
    lx = lam * net.xi[act]
    s_col = np.concatenate([np.ones(nf), np.tile(lx, 2)]) if depth else np.zeros(nf + 2 * na)
    A = sp.vstack([
        sp.hstack([sp.vstack([rows_T, D - lam * M, -D - lam * M]), sp.csr_array(s_col[:, None])]),
        sp.hstack([cone.E, sp.csr_array((nc, 1))]),
        sp.csr_array(np.r_[np.ones(ne), 0.0][None, :]),
    ], format="csc")
    n_ub = nf + 2 * na
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    if depth and ne > ipm_above:
        h.setOptionValue("solver", "ipm")
        h.setOptionValue("run_crossover", "off")
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = ne + 1, A.shape[0]
    if depth:
        cost = np.zeros(ne + 1)
        cost[-1] = -1.0
        col_lo, col_hi = np.r_[np.zeros(ne), -s_max], np.r_[np.where(zero, 0.0, np.inf), s_max]
    else:
        cost = np.r_[objective, 0.0]
        col_lo, col_hi = np.zeros(ne + 1), np.r_[np.where(zero, 0.0, np.inf), 0.0]
    lp.col_cost_, lp.col_lower_, lp.col_upper_ = cost, col_lo, col_hi
    lp.row_lower_ = np.r_[np.full(n_ub, -np.inf), np.zeros(nc), float(ne)]
    lp.row_upper_ = np.r_[np.zeros(n_ub), np.zeros(nc), float(ne)]
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = ne + 1, A.shape[0]
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = A.indptr, A.indices, A.data
    h.passModel(lp)
    h.run()
    st = h.getModelStatus()
    if st == highspy.HighsModelStatus.kInfeasible:
        raise PolytopeError(
            f"the cone at lam = {lam!r} holds no T != 0 (LP infeasible): below the "
            f"threshold? (network: {net.identity()})")
    if st != highspy.HighsModelStatus.kOptimal:
        raise PolytopeError(f"the polytope LP at lam = {lam!r} ended '{h.modelStatusToString(st)}'"
                            f" (network: {net.identity()})")
    return np.asarray(h.getSolution().col_value, dtype=float)


def _z_of_T(poly: TensionPolytope, T: np.ndarray) -> np.ndarray:
    """Transfer variables of tensions ``T``, projected onto the closure subspace."""
    net = poly.cone.net
    z = np.zeros(poly.n_var)
    z[: net.n_contacts] = poly.cone.D @ T
    ls = poly.var_fiber >= 0
    z[np.flatnonzero(ls)] = T[net.offsets[:-1][poly.var_fiber[ls]]]
    z[~poly.active] = 0.0
    return poly.to_z(poly.to_w(z))


def _depth(poly: TensionPolytope, z: np.ndarray) -> float:
    T = poly.tensions(z)
    scale = T.mean()
    if not scale > 0:
        return -math.inf
    act = poly.active[: poly.cone.n_contacts]
    lx = poly.lam * poly.net.xi
    S = poly.lam * (poly.cone.M @ T) - np.abs(z[: poly.cone.n_contacts])
    return float(min(np.min(T[~poly.zero], initial=np.inf),
                     np.min((S / lx)[act], initial=np.inf)) / scale)


def _cycles(net: ContactNetwork, active: np.ndarray, var_fiber: np.ndarray,
            ) -> tuple[list[dict[int, int]], np.ndarray]:
    """Cycle basis of the closure multigraph: a list of ``{var: coef}`` and key variables.

    Nodes: fibers with a free end; every fiber with a loaded end is the ground node
    (no closure row). Edge of contact ``c``: head ``fiber_a`` (+1 in its closure row),
    tail ``fiber_b`` (-1); a loaded start of fiber ``f``: head ``f``, tail ground.
    """
    nc, nf = net.n_contacts, net.n_fibers
    ground = nf
    node = np.where(net.free_end, np.arange(nf), ground)
    head = np.concatenate([node[net.fiber_a], node[var_fiber[nc:]]]).astype(np.int64)
    tail = np.concatenate([node[net.fiber_b], np.full(var_fiber.size - nc, ground)])
    edges = np.flatnonzero(active)
    adj: list[list[int]] = [[] for _ in range(nf + 1)]
    cycles: list[dict[int, int]] = []
    keys: list[int] = []
    for e in edges:
        if head[e] == tail[e]:
            cycles.append({int(e): 1})  # a self-loop keeps closure alone
            keys.append(int(e))
        else:
            adj[head[e]].append(int(e))
            adj[tail[e]].append(int(e))
    # breadth-first spanning forest: short tree paths, hence short cycles
    parent_edge = np.full(nf + 1, -1)
    depth = np.full(nf + 1, -1)
    in_tree = np.zeros(active.size, dtype=bool)
    for root in [ground, *range(nf)]:
        if depth[root] >= 0 or not adj[root]:
            continue
        depth[root] = 0
        queue = deque([root])
        while queue:
            v = queue.popleft()
            for e in adj[v]:
                u = tail[e] if head[e] == v else head[e]
                if depth[u] < 0:
                    depth[u] = depth[v] + 1
                    parent_edge[u] = e
                    in_tree[e] = True
                    queue.append(u)

    def up(v: int) -> tuple[int, int]:
        e = parent_edge[v]
        return int(e), int(tail[e] if head[e] == v else head[e])

    for e in edges:
        if head[e] == tail[e] or in_tree[e]:
            continue
        # flow +1 along e from tail to head, then back from head to tail along the tree:
        # an edge traversed from p to q carries +1 if it points p -> q (tail p, head q)
        cyc = {int(e): 1}
        a, b = int(head[e]), int(tail[e])  # walk a (from head) and b (to tail) up to the LCA
        path_a, path_b = [], []
        while a != b:
            if depth[a] >= depth[b]:
                pe, pa = up(a)
                path_a.append((pe, a, pa))  # traversed a -> pa
                a = pa
            else:
                pe, pb = up(b)
                path_b.append((pe, pb, b))  # traversed pb -> b (towards the tail)
                b = pb
        for pe, p, q in path_a + path_b:
            cyc[pe] = 1 if (tail[pe] == p and head[pe] == q) else -1
        cycles.append(cyc)
        keys.append(int(e))
    return cycles, np.array(keys, dtype=np.int64)


def _move_tables(net: ContactNetwork, cone: Cone, var_pos: np.ndarray, var_sgn: np.ndarray,
                 cycles: list[dict[int, int]]) -> dict[str, np.ndarray]:
    """Element ranges, variables and moved caps of each cycle move."""
    off = net.offsets
    fib = _fiber_of_element(net)
    nc = net.n_contacts
    seg_ptr, seg_lo, seg_hi, seg_coef = [0], [], [], []
    mv_ptr, mv_var, mv_coef = [0], [], []
    cap_ptr, cap_c, cap_u, cap_h = [0], [], [], []
    g = []
    for cyc in cycles:
        jumps: dict[int, float] = {}
        for v, cf in cyc.items():
            mv_var.append(v)
            mv_coef.append(float(cf))
            for j in range(2):
                if var_sgn[v, j]:
                    p = int(var_pos[v, j])
                    jumps[p] = jumps.get(p, 0.0) + cf * var_sgn[v, j]
        by_fiber: dict[int, list[int]] = {}
        for p, val in jumps.items():
            if val != 0.0:
                by_fiber.setdefault(int(fib[p]), []).append(p)
        runs = []  # (lo, hi, coef): flat element ranges, inclusive
        for f, pts in sorted(by_fiber.items()):
            pts.sort()
            level = 0.0
            for i, p in enumerate(pts):
                level += jumps[p]
                hi = pts[i + 1] - 1 if i + 1 < len(pts) else off[f + 1] - 1  # open: loaded end
                if level != 0.0:
                    runs.append((p, hi, level))
        tot = 0.0
        for lo, hi, cf in runs:
            seg_lo.append(lo)
            seg_hi.append(hi)
            seg_coef.append(cf)
            tot += cf * (hi - lo + 1)
        g.append(tot)

        def dT(e: int, runs=runs) -> float:
            return sum(cf for lo, hi, cf in runs if lo <= e <= hi)

        for v, cf in cyc.items():
            if v < nc:
                cap_c.append(v)
                cap_u.append(float(cf))
                if net.symmetrized:
                    h = (dT(cone.o0[v]) + dT(cone.o1[v]) + dT(cone.p0[v]) + dT(cone.p1[v])) / 4
                else:
                    h = (dT(cone.o0[v]) + dT(cone.o1[v])) / 2
                cap_h.append(h)
        seg_ptr.append(len(seg_lo))
        mv_ptr.append(len(mv_var))
        cap_ptr.append(len(cap_c))
    i64 = np.int64
    return {
        "seg_ptr": np.array(seg_ptr, i64), "seg_lo": np.array(seg_lo, i64),
        "seg_hi": np.array(seg_hi, i64), "seg_coef": np.array(seg_coef, float),
        "mv_ptr": np.array(mv_ptr, i64), "mv_var": np.array(mv_var, i64),
        "mv_coef": np.array(mv_coef, float), "cap_ptr": np.array(cap_ptr, i64),
        "cap_c": np.array(cap_c, i64), "cap_u": np.array(cap_u, float),
        "cap_h": np.array(cap_h, float), "g": np.array(g, float),
    }


def _implicit_equalities(cone: Cone, lam: float, zero: np.ndarray, active: np.ndarray,
                         eq_tol: float) -> list[str]:
    """Names of the constraints that hold with equality on the whole slice.

    Repeatedly maximizes the sum of the candidates' slacks (each capped at 1) and drops
    the rows that become positive, until an LP frees no new row.
    """
    net = cone.net
    ne, nc = cone.n_elements, cone.n_contacts
    act = np.flatnonzero(active[:nc])
    free = np.flatnonzero(~zero)
    neg_T = sp.csr_array((-np.ones(free.size), (np.arange(free.size), free)),
                         shape=(free.size, ne))
    rows = [neg_T, (cone.D[act] - lam * cone.M[act]), (-cone.D[act] - lam * cone.M[act])]
    scale = np.r_[np.ones(free.size), np.tile(lam * net.xi[act], 2)]
    A = sp.csr_array(sp.diags_array(1.0 / scale) @ sp.vstack(rows, format="csr"))
    names = ([f"T >= 0 at element {e}" for e in free]
             + [f"cap + at contact {c}" for c in act] + [f"cap - at contact {c}" for c in act])
    cand = np.arange(A.shape[0])
    A_eq = sp.vstack([cone.E, sp.csr_array(np.ones((1, ne)))], format="csr")
    b_eq = np.r_[np.zeros(nc), float(ne)]
    while cand.size:
        k = cand.size
        S = sp.csr_array((np.ones(k), (cand, np.arange(k))), shape=(A.shape[0], k))
        A_ub = sp.hstack([A, S], format="csr")
        cost = np.r_[np.zeros(ne), -np.ones(k)]
        bounds = [(0.0, 0.0) if zero[e] else (0.0, None) for e in range(ne)] + [(0.0, 1.0)] * k
        res = linprog(cost, A_ub=A_ub, b_ub=np.zeros(A.shape[0]),
                      A_eq=sp.hstack([A_eq, sp.csr_array((A_eq.shape[0], k))], format="csr"),
                      b_eq=b_eq, bounds=bounds, method="highs")
        if res.status != 0:
            break
        freed = res.x[ne:] > eq_tol
        if not np.any(freed):
            break
        cand = cand[~freed]
    return [names[i] for i in cand]


def tension_polytope(
    net: ContactNetwork | Cone,
    lam: float,
    *,
    thin_tol: float = THIN_TOL,
    eq_tol: float = 1e-9,
) -> TensionPolytope:
    """The polytope ``cone ∩ {<T> = 1}`` at ``lam`` in transfer coordinates.

    Parameters
    ----------
    net : ContactNetwork or Cone
    lam : float
        Mean transfer coefficient (above the network's threshold).
    thin_tol : float, default 1e-9
        Smallest accepted depth of the interior point (least slack of ``T >= 0`` and of
        the caps as ``S_c / (lam xi_c)``, in units of ``<T>``).
    eq_tol : float, default 1e-9
        Slack below which a constraint counts as an implicit equality in the error.

    Returns
    -------
    TensionPolytope

    Raises
    ------
    PolytopeError
        The cone is {0} at ``lam``; or it has implicit equalities beyond the forced
        zeros (named); or its interior point is shallower than ``thin_tol``.
    """
    t0 = time.perf_counter()
    cone = net if isinstance(net, Cone) else tension_cone(net)
    net = cone.net
    lam = float(lam)
    if not (math.isfinite(lam) and lam > 0):
        raise ValueError(f"lam must be finite and > 0, got {lam!r}")
    nc, ne = net.n_contacts, net.n_elements
    off = net.offsets
    zero = cone.forced_zeros(lam)
    if np.all(zero):
        raise PolytopeError(f"every element is forced to zero at lam = {lam!r}: the cone is "
                            f"{{0}} (network: {net.identity()})")
    loaded = np.flatnonzero(~net.free_start)
    n_var = nc + loaded.size
    var_pos = np.zeros((n_var, 2), dtype=np.int64)
    var_sgn = np.zeros((n_var, 2), dtype=np.int64)
    var_pos[:nc, 0] = net.element(net.fiber_a, net.k_a)
    var_pos[:nc, 1] = net.element(net.fiber_b, net.k_b)
    var_sgn[:nc, 0], var_sgn[:nc, 1] = 1, -1
    var_pos[nc:, 0] = off[:-1][loaded]
    var_sgn[nc:, 0] = 1
    var_fiber = np.r_[np.full(nc, -1), loaded].astype(np.int64)
    # a jump at flat element p is D between elements p-1 and p: zero when both are zero
    before = np.r_[True, zero[:-1]]
    before[off[:-1]] = True  # element 0 has no neighbour before it on its own fiber
    jump_dead = zero & before
    active = np.ones(n_var, dtype=bool)
    active[:nc] = ~(jump_dead[var_pos[:nc, 0]] | jump_dead[var_pos[:nc, 1]])
    active[nc:] = ~zero[var_pos[nc:, 0]]
    cycles, keys = _cycles(net, active, var_fiber)
    if not cycles:
        raise PolytopeError(f"no move keeps closure at lam = {lam!r}: the cone is {{0}} "
                            f"(network: {net.identity()})")
    moves = _move_tables(net, cone, var_pos, var_sgn, cycles)
    # the maps need no interior point: build the polytope, fill in centre and depth below
    poly = TensionPolytope(
        cone=cone, lam=lam, n_var=n_var, var_pos=var_pos, var_sgn=var_sgn,
        var_fiber=var_fiber, active=active, zero=zero, **moves, key_var=keys,
        self_loops=all(len(c) == 1 for c in cycles), center=None, depth=math.nan,
        seconds=math.nan,
        info={"n_cycles": len(cycles), "n_active_contacts": int(active[:nc].sum()),
              "n_zero": int(zero.sum())})
    x = _cone_lp(cone, lam, zero, active, depth=True)
    s_star = float(x[-1])
    if s_star <= thin_tol:
        eq = _implicit_equalities(cone, lam, zero, active, eq_tol) if s_star <= eq_tol else []
        if eq:
            shown = "; ".join(eq[:10]) + (" ..." if len(eq) > 10 else "")
            raise PolytopeError(
                f"the tension polytope at lam = {lam!r} is not full-dimensional: {len(eq)} "
                f"constraint(s) hold with equality on all of it beyond the forced zeros "
                f"({shown}); at or below the threshold? (network: {net.identity()})")
        raise PolytopeError(
            f"the tension polytope at lam = {lam!r} is too thin to sample: its deepest point "
            f"has slack {s_star:.3g} <T> < thin_tol = {thin_tol:.3g} (too close to the "
            f"threshold; network: {net.identity()})")
    center = _z_of_T(poly, x[:ne])
    depth = _depth(poly, center)
    if not depth > 0:
        raise PolytopeError(
            f"the interior point of the tension polytope at lam = {lam!r} lost its depth "
            f"{s_star:.3g} in the transfer coordinates (depth {depth:.3g}): too thin for the "
            f"arithmetic (network: {net.identity()})")
    return replace(poly, center=center, depth=depth, seconds=time.perf_counter() - t0,
                   info={"lp_depth": s_star, **poly.info})


# --------------------------------------------------------------------------- max entropy


@dataclass(frozen=True)
class MaxEntropyResult:
    """Max-entropy order parameter ``N<S>/<T>`` of one network at one ``lam``.

    Attributes
    ----------
    value, mcse, ess, rhat : float
        Chain average over the kept draws (after warm-up), its Monte Carlo standard
        error, bulk ESS and split R-hat (:func:`ensembles.diagnostics.summarize`).
    converged : bool
        ``rhat < rhat_tol``, ``ess >= min_ess`` and ``mcse <= target_rel_mcse |value|``.
    n_draws, n_warmup : int
        Draws per chain stored, and discarded at its start.
    n_chains, n_steps : int
        Chains, and Gibbs steps over all chains.
    seconds_setup, seconds_starts, seconds_compile, seconds_sampling, seconds_total : float
        Polytope and interior-point LP; chain starts; first kernel call (numba
        compilation or cache load); sampling; all of it.
    kernel : str
        ``'scan'``, ``'blocks'`` or ``'generic'`` (:func:`ensembles.hitrun.sample_exponential`).
    trace : DataFrame
        Error against wall time: one row per check (``seconds`` since the call began,
        ``n_draws``, ``value``, ``mcse``, ``rel_mcse``, ``ess``, ``rhat``).
    draws : ndarray, (n_chains, n_draws)
        ``N<S>/<T>`` of every stored draw, warm-up included.
    """

    value: float
    mcse: float
    ess: float
    rhat: float
    converged: bool
    n_draws: int
    n_warmup: int
    n_chains: int
    n_steps: int
    seconds_setup: float
    seconds_starts: float
    seconds_compile: float
    seconds_sampling: float
    seconds_total: float
    kernel: str
    block: int
    thin: int
    lam: float
    dim: int
    depth: float
    seed: Any
    network: str
    trace: pd.DataFrame = field(repr=False)
    draws: np.ndarray = field(repr=False)
    starts_R: np.ndarray = field(repr=False)

    @property
    def rel_mcse(self) -> float:
        return self.mcse / abs(self.value) if self.value else math.inf

    def record(self) -> dict[str, Any]:
        """Flat dict for a tidy table (no arrays), in the shared record vocabulary:
        ``order_parameter`` (``N<S>/<T>``), ``order_parameter_se`` (its MCSE), ``seconds``
        (wall time of the whole call), ``seed`` (the root seed)."""
        out = {"order_parameter": self.value, "order_parameter_se": self.mcse,
               "rel_mcse": self.rel_mcse}
        out.update({k: getattr(self, k) for k in (
            "ess", "rhat", "converged", "n_draws", "n_warmup", "n_chains", "n_steps")})
        out["seconds"] = self.seconds_total
        out.update({k: getattr(self, k) for k in (
            "seconds_setup", "seconds_starts", "seconds_compile", "seconds_sampling", "kernel",
            "block", "thin", "lam", "dim", "depth", "network")})
        out["seed"] = self.seed if isinstance(self.seed, int) else str(self.seed)
        return out


_STARTS_KEY = 2**31 - 2  # child of the root seed used for chain starts


def _greedy_starts(poly: TensionPolytope, data, n_chains: int, rng: np.random.Generator,
                   block: int, sweeps: int, frac: tuple[float, float]) -> np.ndarray:
    """Starts pushed from the centre by greedy walks under random objectives."""
    from ensembles.gibbs import ChainState, run_chain

    out = [poly.center.copy()]
    for _ in range(1, n_chains):
        push = rng.choice([-1.0, 1.0], poly.dim) * rng.uniform(*frac, poly.dim)
        st = ChainState.start(data, poly.center, rng, block)
        _, z = run_chain(data, st, 0.0, 1, sweeps * poly.dim, store_z=True, push=push)
        out.append(z[-1])
    return np.array(out)


def max_entropy_slack(
    net: ContactNetwork | TensionPolytope,
    lam: float | None = None,
    target_rel_mcse: float | None = 1e-3,
    max_seconds: float = 120.0,
    n_chains: int = 4,
    seed: Any = None,
    *,
    kernel: Literal["auto", "scan", "blocks", "generic"] = "auto",
    block: int | None = None,
    thin: int | None = None,
    check_every: float = 2.0,
    max_draws: int | None = None,
    min_draws: int = 100,
    warmup_fraction: float = 0.2,
    rhat_tol: float = 1.01,
    min_ess: float = 400.0,
    starts: Literal["auto", "lp", "greedy"] = "auto",
    spread: float = 0.9,
    lp_starts_max: int = 3000,
    greedy_sweeps: int = 3,
    workers: int | None = None,
    thin_tol: float = THIN_TOL,
) -> MaxEntropyResult:
    """``N<S>/<T>`` under the uniform law on ``cone ∩ {<T> = 1}``, with honest MC errors.

    Gibbs sampling of ``exp(-beta sum T)`` on the cone in transfer coordinates (the
    exponential trick, module docstring); ``n_chains`` chains from one root seed, started
    far apart (the centre, and points pulled towards LP vertices or pushed by greedy walks),
    run until ``rhat < rhat_tol``, ``ess >= min_ess`` and the relative MCSE is at most
    ``target_rel_mcse``, or until ``max_seconds`` or ``max_draws``.

    Parameters
    ----------
    net : ContactNetwork or TensionPolytope
        With a polytope, ``lam`` is taken from it and its setup is not re-timed.
    lam : float
        Mean transfer coefficient (above the threshold).
    target_rel_mcse : float or None, default 1e-3
        Stop when ``mcse <= target_rel_mcse * |value|`` (with the R-hat and ESS
        conditions); None runs to ``max_draws`` or ``max_seconds``.
    max_seconds : float, default 120
        Wall budget for sampling (setup not included).
    n_chains : int, default 4
    seed : int or SeedSequence, optional
        Root seed: chain k uses its child ``(k,)``, the starts the child ``(2**31 - 2,)``.
    kernel : {'auto', 'scan', 'blocks', 'generic'}
        Gibbs kernel of :mod:`ensembles.gibbs` (range scan, or square-root blocks), or the
        coordinate hit-and-run of :func:`ensembles.hitrun.sample_exponential` on the sparse
        ``G`` in cycle coordinates. ``'auto'``: ``'blocks'``, ``'generic'`` if symmetrized.
    block : int, optional
        Block size of ``'blocks'`` (default :func:`ensembles.gibbs.default_block`).
    thin : int, optional
        Gibbs steps per stored draw (default: one sweep, ``dim`` steps).
    check_every : float, default 2
        Seconds of sampling between convergence checks (each adds a trace row).
    max_draws : int, optional
        Stored draws per chain at most; with ``target_rel_mcse=None`` the run is then
        deterministic given the seed.
    min_draws : int, default 100
        Draws per chain before the first check.
    warmup_fraction : float, default 0.2
        Fraction of each chain discarded at every check.
    rhat_tol, min_ess : float
        Convergence conditions (R-hat below, bulk ESS at least).
    starts : {'auto', 'lp', 'greedy'}
        Chain starts: the centre for chain 0; the others ``(1 - spread) centre + spread v``
        with ``v`` a vertex of a random LP (``'lp'``), or greedy walks of ``greedy_sweeps``
        sweeps under random objectives (``'greedy'``, no LP). ``'auto'``: LP up to
        ``lp_starts_max`` elements.
    workers : int, optional
        Threads running chains side by side (default ``min(n_chains, cpu count)``).
    thin_tol : float
        See :func:`tension_polytope`.

    Returns
    -------
    MaxEntropyResult
    """
    import os
    from concurrent.futures import ThreadPoolExecutor

    t_begin = time.perf_counter()
    if isinstance(net, TensionPolytope):
        poly = net
        t_setup = 0.0
    else:
        if lam is None:
            raise ValueError("lam is required with a network")
        poly = tension_polytope(net, lam, thin_tol=thin_tol)
        t_setup = time.perf_counter() - t_begin
    if not isinstance(n_chains, int | np.integer) or n_chains < 1:
        raise ValueError(f"n_chains must be an integer >= 1, got {n_chains!r}")
    if not 0.0 <= warmup_fraction < 1.0:
        raise ValueError(f"warmup_fraction must be in [0, 1), got {warmup_fraction!r}")
    if kernel == "auto":
        kernel = "generic" if poly.net.symmetrized else "blocks"
    if kernel not in ("scan", "blocks", "generic"):
        raise ValueError(f"kernel must be 'auto', 'scan', 'blocks' or 'generic', got {kernel!r}")
    root = root_seed(seed)
    thin = poly.dim if thin is None else int(thin)
    beta = poly.dim / poly.n_elements  # E[sum T] = dim / beta = n_elements: <T> near 1
    workers = min(n_chains, os.cpu_count() or 1) if workers is None else int(workers)

    # -- starts ---------------------------------------------------------------------------
    t0 = time.perf_counter()
    srng = np.random.default_rng(child_seed(root, _STARTS_KEY))
    if starts == "auto":
        starts = "lp" if poly.n_elements <= lp_starts_max or kernel == "generic" else "greedy"
    data = None
    blk = 0
    if kernel != "generic":
        from ensembles.gibbs import ChainState, default_block, gibbs_data, run_chain

        data = gibbs_data(poly)
        blk = 0 if kernel == "scan" else (default_block(data.n_slots) if block is None
                                          else int(block))
    if starts == "lp":
        z0 = poly.starts(n_chains, seed=child_seed(root, _STARTS_KEY), spread=spread)
    elif starts == "greedy":
        if data is None:
            raise ValueError("starts='greedy' needs a Gibbs kernel ('scan' or 'blocks')")
        z0 = _greedy_starts(poly, data, n_chains, srng, blk, greedy_sweeps, (0.5, spread))
    else:
        raise ValueError(f"starts must be 'auto', 'lp' or 'greedy', got {starts!r}")
    starts_R = poly.order_parameter(z0)
    t_starts = time.perf_counter() - t0

    # -- chains ---------------------------------------------------------------------------
    rngs = [np.random.default_rng(child_seed(root, k)) for k in range(n_chains)]
    chunks: list[list[np.ndarray]] = [[] for _ in range(n_chains)]
    t0 = time.perf_counter()
    if kernel == "generic":
        from ensembles.hitrun import _check_integrable, _make_problem, _run, _start_state

        G, gsum = poly.inequalities()
        prob = _make_problem(G, np.zeros(G.shape[0]), beta * gsum, None, None)
        _check_integrable(prob.G, prob.rate, 1e-12)
        # one persistent generator per chain: the draws do not depend on the block sizes
        hstates = [_start_state(prob, prob.to_y(w), rngs[k])
                   for k, w in enumerate(poly.to_w(z0))]
        kargs = (False, max(100, 10 * poly.dim), 1e-12, 1e-9, 1e-12)
        _run(prob, _start_state(prob, prob.to_y(poly.to_w(z0[0])), np.random.default_rng(0)),
             1, 1, *kargs)  # compiles (or loads the cache)

        def advance_fn(k: int, n: int) -> None:
            W = prob.to_x(_run(prob, hstates[k], n, thin, *kargs))
            chunks[k].append(poly.order_parameter(poly.to_z(W)))

        steps = hstates
    else:
        states = [ChainState.start(data, z0[k], rngs[k], blk) for k in range(n_chains)]
        probe = ChainState.start(data, z0[0], np.random.default_rng(0), blk)
        run_chain(data, probe, beta, 1, 1)  # compiles (or loads the cache)
        steps = None

        def advance_fn(k: int, n: int) -> None:
            R, _ = run_chain(data, states[k], beta, n, thin)
            chunks[k].append(R)

    t_compile = time.perf_counter() - t0

    from ensembles.diagnostics import summarize

    trace = []
    t_sample0 = time.perf_counter()
    n_done = 0
    block_draws = max(4, min_draws)
    summary = None
    converged = False
    with ThreadPoolExecutor(max_workers=workers) as pool:
        while True:
            n = block_draws if max_draws is None else min(block_draws, max_draws - n_done)
            t1 = time.perf_counter()
            list(pool.map(lambda k, n=n: advance_fn(k, n), range(n_chains)))
            dt = time.perf_counter() - t1
            n_done += n
            x = np.array([np.concatenate(c) for c in chunks])
            n_warm = int(warmup_fraction * n_done)
            kept = x[:, n_warm:]
            if kept.shape[1] >= 8:
                summary = summarize(kept)
                rel = summary.mcse / abs(summary.mean) if summary.mean else math.inf
                trace.append({"seconds": time.perf_counter() - t_begin,
                              "sampling_seconds": time.perf_counter() - t_sample0,
                              "n_draws": n_done, "value": summary.mean, "mcse": summary.mcse,
                              "rel_mcse": rel, "ess": summary.ess, "rhat": summary.rhat})
                converged = bool(
                    not summary.failed and summary.rhat < rhat_tol and summary.ess >= min_ess
                    and target_rel_mcse is not None and rel <= target_rel_mcse)
            elapsed = time.perf_counter() - t_sample0
            if converged or elapsed >= max_seconds or (max_draws is not None
                                                        and n_done >= max_draws):
                break
            # aim the next block at check_every seconds, within the remaining budget
            per_draw = dt / max(n, 1)
            budget = min(check_every, max_seconds - elapsed)
            block_draws = int(max(4, min(budget / max(per_draw, 1e-9), 4 * n_done)))
    t_sampling = time.perf_counter() - t_sample0
    x = np.array([np.concatenate(c) for c in chunks])
    n_steps = int(sum(s.counts[0] for s in (steps if steps is not None else states)))
    if summary is None:
        summary = summarize(x)
    return MaxEntropyResult(
        value=summary.mean, mcse=summary.mcse, ess=summary.ess, rhat=summary.rhat,
        converged=converged, n_draws=int(x.shape[1]), n_warmup=int(warmup_fraction * x.shape[1]),
        n_chains=n_chains, n_steps=n_steps, seconds_setup=t_setup, seconds_starts=t_starts,
        seconds_compile=t_compile, seconds_sampling=t_sampling,
        seconds_total=time.perf_counter() - t_begin, kernel=kernel, block=blk, thin=thin,
        lam=poly.lam, dim=poly.dim, depth=poly.depth,
        seed=root.entropy if not root.spawn_key else (root.entropy, root.spawn_key),
        network=poly.net.identity(), trace=pd.DataFrame(trace), draws=x, starts_R=starts_R)
