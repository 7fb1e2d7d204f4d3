"""Cycles of the closure multigraph of a network, and the move tables they give.

The closure rows of the tension polytope (:mod:`polycone.polytope`) are the incidence
matrix of a multigraph: its nodes are the fibers with a free end (all fibers with a
loaded end merged into one "ground" node), its edges the contacts (and loaded starts,
edges to ground). The moves that keep closure are its cycles: a self-loop is a move by
itself, and each non-tree edge of a breadth-first spanning forest closes one
fundamental cycle (:func:`closure_cycles`; :func:`closure_net` counts loaded ends that
are zero as free). A move along a cycle adds ``+-t`` to a few contiguous element ranges
(:func:`cycle_runs`); :func:`move_tables` lays those ranges, the moved variables and
the moved caps of a list of cycles out as flat CSR-like arrays, the tables the Gibbs
kernels of :mod:`ensembles.chains.kernels` step with (:data:`MOVE_KEYS` names them;
:func:`self_loop_tables` builds the same tables at once when every move is a
self-loop). Shared by :class:`polycone.polytope.TensionPolytope` (its basis) and
:class:`polycone.moves.MoveSet` (overcomplete sets). No numba here.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace

import numpy as np

from polycone.cone import Cone
from polycone.networks import ContactNetwork

__all__ = [
    "MOVE_KEYS",
    "closure_cycles",
    "closure_net",
    "cycle_runs",
    "fiber_of_element",
    "move_tables",
    "self_loop_tables",
]

#: The arrays of a set of move tables, by name: per move (CSR by ``seg_ptr``) the element
#: ranges ``seg_lo..seg_hi`` with their ``seg_coef``; (by ``mv_ptr``) the moved
#: variables ``mv_var`` with ``mv_coef``; (by ``cap_ptr``) the moved caps ``cap_c`` with
#: the rates ``cap_u`` of the contact's own variable and ``cap_h`` of its mean tension
#: ``T_m``; and ``g``, the rate
#: of ``sum T`` along each move. The tables are a dict of these arrays (the kernels and
#: :class:`polycone.moves.MoveSet` read them by key).
MOVE_KEYS = ("seg_ptr", "seg_lo", "seg_hi", "seg_coef", "mv_ptr", "mv_var", "mv_coef",
             "cap_ptr", "cap_c", "cap_u", "cap_h", "g")


def fiber_of_element(net: ContactNetwork) -> np.ndarray:
    return np.repeat(np.arange(net.n_fibers), net.N + 1)


def closure_cycles(net: ContactNetwork, active: np.ndarray, var_fiber: np.ndarray,
            rng: np.random.Generator | None = None) -> tuple[list[dict[int, int]], np.ndarray]:
    """Cycle basis of the closure multigraph: a list of ``{var: coef}`` and key variables.

    Nodes: fibers with a free end; every fiber with a loaded end is the ground node
    (no closure row). Edge of contact ``c``: head ``fiber_a`` (+1 in its closure row),
    tail ``fiber_b`` (-1); a loaded start of fiber ``f``: head ``f``, tail ground.
    With ``rng``, the edges and the roots are visited in a random order, giving the
    fundamental cycles of another breadth-first spanning forest (the extra moves of
    :func:`polycone.moves.move_set`); without, the order is the variables' own.
    """
    nc, nf = net.n_contacts, net.n_fibers
    ground = nf
    node = np.where(net.free_end, np.arange(nf), ground)
    head = np.concatenate([node[net.fiber_a], node[var_fiber[nc:]]]).astype(np.int64)
    tail = np.concatenate([node[net.fiber_b], np.full(var_fiber.size - nc, ground)])
    edges = np.flatnonzero(active)
    roots = [ground, *range(nf)]
    if rng is not None:
        edges = rng.permutation(edges)
        roots = [ground, *rng.permutation(nf).tolist()]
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
    parent_edge, depth, in_tree = _bfs_forest(adj, head, tail, roots, active.size)
    for e in edges:
        if head[e] == tail[e] or in_tree[e]:
            continue
        cycles.append(_fundamental_cycle(int(e), head, tail, parent_edge, depth))
        keys.append(int(e))
    return cycles, np.array(keys, dtype=np.int64)


def _bfs_forest(adj: list[list[int]], head: np.ndarray, tail: np.ndarray, roots: list[int],
                n_edges: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Breadth-first spanning forest of the multigraph ``adj`` (node -> its edges), roots
    tried in the order given: ``(parent_edge, depth, in_tree)`` per node, node, edge
    (breadth first: short tree paths, hence short cycles)."""
    parent_edge = np.full(len(adj), -1)
    depth = np.full(len(adj), -1)
    in_tree = np.zeros(n_edges, dtype=bool)
    for root in roots:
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
    return parent_edge, depth, in_tree


def _fundamental_cycle(e: int, head: np.ndarray, tail: np.ndarray, parent_edge: np.ndarray,
                       depth: np.ndarray) -> dict[int, int]:
    """The cycle that non-tree edge ``e`` closes in the forest, as ``{edge: +-1}``: flow
    +1 along ``e`` from tail to head, then back from head to tail along the tree (an edge
    traversed from p to q carries +1 if it points p -> q: tail p, head q)."""

    def up(v: int) -> tuple[int, int]:
        pe = parent_edge[v]
        return int(pe), int(tail[pe] if head[pe] == v else head[pe])

    cyc = {e: 1}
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
    return cyc


def cycle_runs(cyc: dict[int, int], var_pos: np.ndarray, var_sgn: np.ndarray,
                fib: np.ndarray, off: np.ndarray) -> list[tuple[int, int, float]]:
    """``(lo, hi, coef)``: the flat element ranges (inclusive) whose tension a move along
    cycle ``cyc`` changes, by ``coef`` per unit of the move, fiber by fiber."""
    jumps: dict[int, float] = {}
    for v, cf in cyc.items():
        for j in range(2):
            if var_sgn[v, j]:
                p = int(var_pos[v, j])
                jumps[p] = jumps.get(p, 0.0) + cf * var_sgn[v, j]
    by_fiber: dict[int, list[int]] = {}
    for p, val in jumps.items():
        if val != 0.0:
            by_fiber.setdefault(int(fib[p]), []).append(p)
    runs = []
    for f, pts in sorted(by_fiber.items()):
        pts.sort()
        level = 0.0
        for i, p in enumerate(pts):
            level += jumps[p]
            hi = pts[i + 1] - 1 if i + 1 < len(pts) else off[f + 1] - 1  # open: loaded end
            if level != 0.0:
                runs.append((p, hi, level))
    return runs


def move_tables(net: ContactNetwork, cone: Cone, var_pos: np.ndarray, var_sgn: np.ndarray,
                 cycles: list[dict[int, int]]) -> dict[str, np.ndarray]:
    """Element ranges, variables and moved caps of each cycle move."""
    off = net.offsets
    fib = fiber_of_element(net)
    nc = net.n_contacts
    seg_ptr, seg_lo, seg_hi, seg_coef = [0], [], [], []
    mv_ptr, mv_var, mv_coef = [0], [], []
    cap_ptr, cap_c, cap_u, cap_h = [0], [], [], []
    g = []
    for cyc in cycles:
        for v, cf in cyc.items():
            mv_var.append(v)
            mv_coef.append(float(cf))
        runs = cycle_runs(cyc, var_pos, var_sgn, fib, off)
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


def self_loop_tables(net: ContactNetwork, cone: Cone, var_pos: np.ndarray,
                      active: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """:func:`move_tables` where every active contact is a self-loop (one fibre, free
    ends): move ``c`` adds ``+-t`` to the elements between its two positions, the same
    tables entry for entry, built at once."""
    c = np.flatnonzero(active[: net.n_contacts])
    pa, pb = var_pos[c, 0], var_pos[c, 1]
    lo, hi = np.minimum(pa, pb), np.maximum(pa, pb) - 1
    coef = np.where(pa < pb, 1.0, -1.0)  # +1 jumps up at fiber a's position
    d = c.size
    ones = np.ones(d)

    def dT(e: np.ndarray) -> np.ndarray:
        return np.where((lo <= e) & (e <= hi), coef, 0.0)

    if net.symmetrized:
        h = (dT(cone.o0[c]) + dT(cone.o1[c]) + dT(cone.p0[c]) + dT(cone.p1[c])) / 4
    else:
        h = (dT(cone.o0[c]) + dT(cone.o1[c])) / 2
    ptr = np.arange(d + 1, dtype=np.int64)
    tables = {"seg_ptr": ptr, "seg_lo": lo.astype(np.int64), "seg_hi": hi.astype(np.int64),
              "seg_coef": coef, "mv_ptr": ptr.copy(), "mv_var": c.astype(np.int64),
              "mv_coef": ones, "cap_ptr": ptr.copy(), "cap_c": c.astype(np.int64),
              "cap_u": ones.copy(), "cap_h": h, "g": coef * (hi - lo + 1)}
    return tables, c.astype(np.int64)


def closure_net(net: ContactNetwork, zero: np.ndarray) -> ContactNetwork:
    """``net`` with every loaded end that is zero counted as free: it closes like one
    (the network whose closure multigraph the cycles are taken on)."""
    shut = zero[net.offsets[1:] - 1] & ~net.free_end
    return replace(net, free_end=net.free_end | shut) if shut.any() else net

