"""Move sets for the Gibbs samplers: the cycle basis plus overcomplete cycles.

A Gibbs step of :mod:`ensembles.chains.kernels` moves the state along one cycle of the
closure multigraph (:mod:`polycone.polytope`). Any fixed set of cycles that spans the
cycle space gives a valid sampler when each step picks one at random, independently
of the state; which set is used decides how fast the chain mixes.

Why a basis alone mixes slowly on yarns (measured, ``python -m studies bench_moves``):
in the fundamental cycles of one spanning tree every cycle runs through the tree's few
edges (11 contacts for the 12 fibres of ``yarn(N, 6, 2)``), so the caps of those
contacts bound *sums* of many coordinates: thin slabs across the coordinate axes. Of
the chords of a coordinate step, the tree contacts' caps cut most (at N = 32, 15 of 682
rows cut 44% of the chord ends, almost all tree caps through 25 to 92 moves each), and
the chords are half a standard deviation of their coordinate. A basis of short cycles
alone (each contact in two or three cycles) removes the slabs but makes transport
diffusive (0.002 ESS a sweep against 0.02). The remedy measured best is the union of

* ``trees``: the fundamental cycles of several breadth-first spanning forests visited
  in random orders (:func:`tree_cycles`), so that no contact carries every cycle; and
* ``local``: a short cycle basis (:func:`short_cycle_basis`): the shortest cycle
  through each contact, by segment work (the number of elements whose tension it
  changes), chosen greedily by length while independent, completed by the basis.

On ``yarn(N, 6, 2, seed=3)`` at eps = 1 this took the ESS of ``N<S>/<T>`` per sweep from
0.005 to 0.09 at N = 64 and from 0.003 to 0.1 at N = 128 (sweeps cost about the same).
The self-coupled fiber's cycles are self-loops (one contact each): its basis is
already the only sensible set, and :func:`move_set` returns it alone.

The first ``dim`` moves of a :class:`MoveSet` are always the polytope's own basis, so
the kernels' key variables and closure projection still refer to them.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from polycone.polytope import (
    TensionPolytope,
    _closure_net,
    _cycles,
    _fiber_of_element,
    _move_tables,
)

__all__ = ["MoveSet", "move_set", "short_cycle_basis", "short_cycles", "tree_cycles"]

Cycle = dict[int, float]


@dataclass(frozen=True, eq=False)
class MoveSet:
    """Move tables (as :class:`~polycone.polytope.TensionPolytope`'s) of a set of cycles.

    Attributes
    ----------
    tables : dict of arrays
        ``seg_ptr, seg_lo, seg_hi, seg_coef, mv_ptr, mv_var, mv_coef, cap_ptr, cap_c,
        cap_u, cap_h, g`` over all moves; moves ``0 .. n_basis - 1`` are the basis.
    kinds : ndarray of str, (n_moves,)
        ``'basis'``, ``'tree'`` or ``'local'``.
    spec : dict
        The arguments that built it (``trees``, ``local``, ``seed``): a chain file
        records them.
    """

    tables: dict[str, np.ndarray]
    kinds: np.ndarray
    spec: dict

    @property
    def n_moves(self) -> int:
        return int(self.tables["g"].size)

    @property
    def n_basis(self) -> int:
        return int(np.sum(self.kinds == "basis"))

    def segment_work(self, kind: str | None = None) -> float:
        """Mean number of elements a move changes (over moves of ``kind``, or all)."""
        t = self.tables
        move_of_seg = np.repeat(np.arange(self.n_moves), np.diff(t["seg_ptr"]))
        per = np.bincount(move_of_seg, weights=t["seg_hi"] - t["seg_lo"] + 1,
                          minlength=self.n_moves)
        sel = np.ones(self.n_moves, bool) if kind is None else self.kinds == kind
        return float(per[sel].mean()) if sel.any() else 0.0


def tree_cycles(poly: TensionPolytope, rng: np.random.Generator) -> list[Cycle]:
    """The fundamental cycles of a breadth-first spanning forest in a random order."""
    cycles, _ = _cycles(_closure_net(poly.net, poly.zero), poly.active, poly.var_fiber, rng=rng)
    return cycles


def _jump_graph(poly: TensionPolytope) -> dict[tuple[int, int], list[tuple[tuple[int, int], int]]]:
    """Neighbours of each jump point ``(contact, side)`` along its fiber, with distance."""
    net = poly.net
    nc = net.n_contacts
    fib = _fiber_of_element(net)
    on_fiber: dict[int, list[tuple[int, int, int]]] = {}
    for c in np.flatnonzero(poly.active[:nc]):
        for j in range(2):
            p = int(poly.var_pos[c, j])
            on_fiber.setdefault(int(fib[p]), []).append((p, int(c), j))
    nbr: dict[tuple[int, int], list[tuple[tuple[int, int], int]]] = {}
    for pts in on_fiber.values():
        pts.sort()
        for (p1, c1, j1), (p2, c2, j2) in zip(pts, pts[1:], strict=False):
            nbr.setdefault((c1, j1), []).append(((c2, j2), p2 - p1))
            nbr.setdefault((c2, j2), []).append(((c1, j1), p2 - p1))
    return nbr


def _shortest_cycle(c: int, nbr) -> tuple[float, Cycle] | None:
    """Shortest cycle through contact ``c`` (Dijkstra from its side-a jump point to its
    side-b one, along fibers and across other contacts, never across ``c``)."""
    src, dst = (c, 0), (c, 1)
    dist = {src: 0}
    prev: dict[tuple[int, int], tuple[int, int]] = {}
    heap = [(0, src)]
    while heap:
        d, u = heapq.heappop(heap)
        if u == dst:
            break
        if d > dist[u]:
            continue
        steps = list(nbr.get(u, []))
        if u[0] != c:
            steps.append(((u[0], 1 - u[1]), 0))  # across contact u[0] to its other side
        for v, w in steps:
            if d + w < dist.get(v, np.inf):
                dist[v] = d + w
                prev[v] = u
                heapq.heappush(heap, (d + w, v))
    if dst not in dist:
        return None
    # +1 on c moves tension into fiber a; the path carries it back from a to b: a
    # contact crossed from its side-a point (j = 0) to side b takes -1, the reverse +1
    cycle: Cycle = {c: 1.0}
    u = dst
    while u != src:
        p = prev[u]
        if p[0] == u[0] and p[0] != c:
            cycle[p[0]] = cycle.get(p[0], 0.0) + (-1.0 if p[1] == 0 else 1.0)
        u = p
    return float(dist[dst]), {k: v for k, v in cycle.items() if v != 0.0}


def short_cycles(poly: TensionPolytope) -> list[tuple[float, Cycle]]:
    """``(length, cycle)``: the shortest cycle through each active contact (jumps of the
    loaded starts are left out: their cycles run through the ground node)."""
    nbr = _jump_graph(poly)
    out = []
    for c in np.flatnonzero(poly.active[: poly.net.n_contacts]):
        found = _shortest_cycle(int(c), nbr)
        if found is not None:
            out.append(found)
    return out


def _segment_work(poly: TensionPolytope, cycle: Cycle) -> int:
    t = _move_tables(poly.net, poly.cone, poly.var_pos, poly.var_sgn, [cycle])
    return int(np.sum(t["seg_hi"] - t["seg_lo"] + 1))


def short_cycle_basis(poly: TensionPolytope) -> list[Cycle]:
    """A cycle basis of short cycles: :func:`short_cycles` and the polytope's own basis,
    taken greedily by segment work while linearly independent (so it is complete)."""
    basis, _ = _cycles(_closure_net(poly.net, poly.zero), poly.active, poly.var_fiber)
    cands = [(w, 0, cyc) for w, cyc in short_cycles(poly)]
    cands += [(_segment_work(poly, cyc), 1, cyc) for cyc in basis]
    cands.sort(key=lambda x: (x[0], x[1]))
    pivots: dict[int, dict[int, float]] = {}  # pivot variable -> reduced vector
    chosen: list[Cycle] = []
    for _, _, cyc in cands:
        v = {k: float(x) for k, x in cyc.items()}
        while True:  # reduce by the pivots found so far (sparse elimination)
            hit = next((k for k in v if k in pivots), None)
            if hit is None:
                break
            f = v[hit] / pivots[hit][hit]
            for k, x in pivots[hit].items():
                y = v.get(k, 0.0) - f * x
                if abs(y) < 1e-9:
                    v.pop(k, None)
                else:
                    v[k] = y
        if v:
            pivots[max(v, key=lambda k: abs(v[k]))] = v
            chosen.append(cyc)
            if len(chosen) == poly.dim:
                break
    return chosen


def move_set(poly: TensionPolytope, trees: int = 16, local: bool = True,
             seed: int = 0) -> MoveSet:
    """The basis, ``trees`` more random spanning-forest cycle sets and a short basis.

    Parameters
    ----------
    poly : TensionPolytope
    trees : int, default 16
        Extra spanning forests (0: none).
    local : bool, default True
        Add :func:`short_cycle_basis`.
    seed : int
        Seed of the random visiting orders (a move set is part of a chain's definition).

    A polytope whose moves are all self-loops (the self-coupled fiber) gets its basis
    only: every spanning forest gives the same cycles.
    """
    if not (isinstance(trees, int | np.integer) and trees >= 0):
        raise ValueError(f"trees must be an integer >= 0, got {trees!r}")
    basis, _ = _cycles(_closure_net(poly.net, poly.zero), poly.active, poly.var_fiber)
    cycles: list[Cycle] = list(basis)
    kinds = ["basis"] * len(basis)
    if not poly.self_loops:
        rng = np.random.default_rng(seed)
        for _ in range(int(trees)):
            extra = tree_cycles(poly, rng)
            cycles += extra
            kinds += ["tree"] * len(extra)
        if local:
            extra = short_cycle_basis(poly)
            cycles += extra
            kinds += ["local"] * len(extra)
    tables = _move_tables(poly.net, poly.cone, poly.var_pos, poly.var_sgn, cycles)
    return MoveSet(tables, np.array(kinds), {"trees": int(trees), "local": bool(local),
                                              "seed": int(seed)})
