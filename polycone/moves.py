"""Move sets for the Gibbs samplers: the cycle basis plus overcomplete cycles.

A Gibbs step of :mod:`ensembles.chains.kernels` moves the state along one cycle of the
closure multigraph (:mod:`polycone.polytope`). Any fixed set of cycles that spans the
cycle space gives a valid sampler when each step picks one at random, independently
of the state; which set is used decides how fast the chain mixes.

Why a basis alone mixes slowly on yarns (measured, ``python -m studies bench_moves``):
in the fundamental cycles of one spanning tree every cycle runs through the tree's few
edges (11 contacts for the 12 fibres of ``yarn(N, 6, 2)``), so the caps of those
contacts bound *sums* of many coordinates: thin slabs across the coordinate axes. The
caps of tree contacts end 36-45% of the chord ends of coordinate steps (about 7% of
the rows), and a chord is about half a standard deviation of its coordinate. A basis of
short cycles alone removes the slabs but makes transport diffusive. What mixes is the
union of cycles at every length scale:

* ``local``: copies of a short cycle basis (:func:`short_cycle_basis`: short cycles
  by segment work, the number of elements whose tension a move changes, taken greedily
  while independent);
* ``windows``: the fundamental cycles of spanning forests of *windows*, balls of a given
  radius along the fibres (:func:`window_cycles`), at radii 1/8, 1/4 and 1/2 of the
  mean fibre length, so no contact carries every cycle and every scale has moves;
* ``trees`` (optional): the cycles of more whole spanning forests in random orders
  (:func:`tree_cycles`), the first remedy tried; they add little once windows are in.

On ``yarn(N, 6, 2, seed=3)`` at eps = 1 the ESS of ``N<S>/<T>`` per sweep went from
0.019 / 0.014 / 0.002 (basis) to 0.22 / 0.16 / 0.15 (basis, 4 short bases and windows)
at N = 32 / 64 / 128, at a similar or lower cost per sweep. The self-coupled fiber's
cycles are self-loops (one contact each): its basis is the only sensible set, and
:func:`move_set` returns it alone.

The first ``dim`` moves of a :class:`MoveSet` are always the polytope's own basis, so
the kernels' key variables and closure projection still refer to them.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from polycone.cycles import (
    closure_cycles,
    closure_net,
    cycle_runs,
    fiber_of_element,
    move_tables,
)
from polycone.polytope import TensionPolytope

__all__ = ["MoveSet", "move_set", "short_cycle_basis", "short_cycles", "tree_cycles",
           "window_cycles"]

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
        ``'basis'``, ``'tree'``, ``'local'`` or ``'window'``.
    spec : dict
        The arguments that built it (``trees``, ``local``, ``windows``, ``seed``): a
        chain file records them.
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
    cycles, _ = closure_cycles(closure_net(poly.net, poly.zero), poly.active, poly.var_fiber,
                               rng=rng)
    return cycles


def _jump_graph(poly: TensionPolytope) -> dict[tuple[int, int], list[tuple[tuple[int, int], int]]]:
    """Neighbours of each jump point ``(contact, side)`` along its fiber, with distance."""
    net = poly.net
    nc = net.n_contacts
    fib = fiber_of_element(net)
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


def _segment_work(poly: TensionPolytope, cycle: Cycle, fib: np.ndarray) -> int:
    """Elements whose tension a move along ``cycle`` changes (``fib``: fiber of each
    element)."""
    runs = cycle_runs(cycle, poly.var_pos, poly.var_sgn, fib, poly.net.offsets)
    return sum(hi - lo + 1 for lo, hi, _ in runs)


def short_cycle_basis(poly: TensionPolytope) -> list[Cycle]:
    """A cycle basis of short cycles, taken greedily by segment work while linearly
    independent from :func:`short_cycles`, the cycles of small windows
    (:func:`window_cycles`, radii 1/16 and 1/8 of the mean fibre length) and, last, the
    polytope's own basis (so that it is complete)."""
    basis, _ = closure_cycles(closure_net(poly.net, poly.zero), poly.active, poly.var_fiber)
    rng = np.random.default_rng(0)
    fib = fiber_of_element(poly.net)
    cands = [(w, 0, cyc) for w, cyc in short_cycles(poly)]
    cands += [(_segment_work(poly, cyc, fib), 1, cyc) for r in (1 / 16, 1 / 8)
              for cyc in window_cycles(poly, r * poly.net.N_mean, rng)]
    cands += [(_segment_work(poly, cyc, fib), 2, cyc) for cyc in basis]
    cands.sort(key=lambda x: (x[0], x[1]))
    pivots: dict[int, dict[int, float]] = {}  # pivot variable -> reduced vector
    order: dict[int, int] = {}  # pivot variable -> when it became one
    chosen: list[Cycle] = []
    for _, _, cyc in cands:
        v = {k: float(x) for k, x in cyc.items()}
        while True:  # reduce by the pivots found so far (sparse elimination)
            # the oldest pivot first: a pivot's vector holds no older pivot, so each
            # pivot is eliminated at most once
            hit = min((k for k in v if k in pivots), key=order.__getitem__, default=None)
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
            key = max(v, key=lambda k: abs(v[k]))
            pivots[key], order[key] = v, len(order)
            chosen.append(cyc)
            if len(chosen) == poly.dim:
                break
    return chosen


def _ball(c0: int, radius: float, nbr) -> set[int]:
    """Contacts with a jump point within ``radius`` elements of contact ``c0``'s jump
    points (Dijkstra along fibers; crossing a contact is free)."""
    dist = {(c0, 0): 0, (c0, 1): 0}
    heap = [(0, (c0, 0)), (0, (c0, 1))]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        for v, w in [*nbr.get(u, []), ((u[0], 1 - u[1]), 0)]:
            if d + w <= radius and d + w < dist.get(v, np.inf):
                dist[v] = d + w
                heapq.heappush(heap, (d + w, v))
    return {c for c, _ in dist}


def window_cycles(poly: TensionPolytope, radius: float, rng: np.random.Generator
                  ) -> list[Cycle]:
    """Fundamental cycles of spanning forests of windows: balls of ``radius`` elements
    (:func:`_ball`) around centres that cover every contact within ``radius / 2``
    (centres taken in a random order), each ball's own contacts only. Every window
    gives cycles of its size, so a set of radii gives moves at every length scale."""
    nc = poly.net.n_contacts
    nbr = _jump_graph(poly)
    net = closure_net(poly.net, poly.zero)
    live = np.flatnonzero(poly.active[:nc])
    covered = np.zeros(nc, dtype=bool)
    out: list[Cycle] = []
    for c0 in rng.permutation(live):
        if covered[c0]:
            continue
        covered[list(_ball(int(c0), radius / 2, nbr))] = True
        act = np.zeros_like(poly.active)
        act[list(_ball(int(c0), radius, nbr))] = True
        out += closure_cycles(net, act & poly.active, poly.var_fiber, rng=rng)[0]
    return out


def move_set(poly: TensionPolytope, trees: int = 0, local: int = 4,
             windows: tuple[float, ...] = (0.125, 0.25, 0.5), seed: int = 0) -> MoveSet:
    """The basis plus overcomplete cycles: spanning forests, short cycles and windows.

    Parameters
    ----------
    poly : TensionPolytope
    trees : int, default 0
        Extra spanning forests in random orders (:func:`tree_cycles`); measured to add
        little once the windows are there, so none by default.
    local : int, default 4
        Copies of :func:`short_cycle_basis` (the weight of short moves; 0: none).
    windows : tuple of float, default (1/8, 1/4, 1/2)
        Radii of :func:`window_cycles`, in units of the mean fibre length (empty: none).
    seed : int
        Seed of the random orders (a move set is part of a chain's definition).

    The defaults are the best of those measured by ``python -m studies bench_moves`` on
    ``yarn(N, 6, 2)``, N = 32 to 128. A polytope whose moves are all self-loops (the
    self-coupled fiber) gets its basis only: every spanning forest gives the same cycles.
    """
    for name, v in (("trees", trees), ("local", local)):
        if not (isinstance(v, int | np.integer) and not isinstance(v, bool) and v >= 0):
            raise ValueError(f"{name} must be an integer >= 0, got {v!r}")
    windows = tuple(float(w) for w in windows)
    if not all(np.isfinite(w) and w > 0 for w in windows):
        raise ValueError(f"windows must be radii > 0 (units of the mean fibre length), "
                         f"got {windows!r}")
    basis, _ = closure_cycles(closure_net(poly.net, poly.zero), poly.active, poly.var_fiber)
    cycles: list[Cycle] = list(basis)
    kinds = ["basis"] * len(basis)
    if not poly.self_loops:
        rng = np.random.default_rng(seed)
        extra: list[tuple[str, list[Cycle]]] = [("tree", tree_cycles(poly, rng))
                                                for _ in range(int(trees))]
        if local:
            extra += [("local", short_cycle_basis(poly))] * int(local)
        extra += [("window", window_cycles(poly, w * poly.net.N_mean, rng)) for w in windows]
        for kind, cyc in extra:
            cycles += cyc
            kinds += [kind] * len(cyc)
    tables = move_tables(poly.net, poly.cone, poly.var_pos, poly.var_sgn, cycles)
    spec = {"trees": int(trees), "local": int(local), "windows": list(windows),
            "seed": int(seed)}
    return MoveSet(tables, np.array(kinds), spec)
