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
  loaded starts that are forced to zero;
* dead branches: some networks have elements that are zero on the whole cone though no
  forced-zero rule sees it (balance alone cancels their jumps, or a tangle of fiber ends
  can only be loaded through caps that do not let tension in). When the depth LP finds
  depth ~0, :func:`implicit_equalities` names them; they join the zeros, the contacts
  between two zeros are removed, and the polytope is built again (``info`` counts them).
  Every move must leave every zero at zero (checked): a zero loaded end gets a closure
  row like a free end. A cap tight on the whole cone with ``T_m > 0`` (a *locked*
  contact: at the threshold) is not removed but raises, named.

A move along cycle ``m`` by ``t`` adds ``+-t`` to a few contiguous ranges of elements (one
per fiber on the cycle), the property the Gibbs kernels of :mod:`ensembles.chains.kernels` exploit:
a chord needs the minimum of ``T`` (and of the caps of contacts inside the ranges, which
change alike) over those ranges, plus the caps of the moved contacts themselves.

Contents: :func:`tension_polytope` builds a :class:`TensionPolytope` (with a strictly
interior point by LP, chain starts spread towards LP vertices, and the move tables the
samplers of :mod:`ensembles.chains` use, from the cycles of :mod:`polycone.cycles`);
:func:`implicit_equalities` finds the inequalities that hold with equality on a whole
polyhedron (shared with :func:`ensembles.chains.polyhedra.chebyshev_center`). The LPs over
the slice (depth, vertices, implicit equalities) are in :mod:`polycone.polytope_lp`, which
this module re-exports them from. No numba here.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import scipy.sparse as sp

from polycone.cone import Cone, tension_cone
from polycone.cycles import closure_cycles, closure_net, move_tables, self_loop_tables
from polycone.networks import ContactNetwork
from polycone.polytope_lp import (
    PolytopeError,
    _cone_lp,
    _implicit_equality_names,
    _implicit_equality_rows,
    implicit_equalities,
)
from polycone.seeds import as_generator

__all__ = ["PolytopeError", "TensionPolytope", "implicit_equalities", "tension_polytope"]

#: Default smallest depth of the interior point (min over facets of the slack, in units
#: of the mean tension; caps measured as ``S_c / (lam xi_c)``) accepted for sampling.
THIN_TOL = 1e-9

#: Depth-LP value at or below which dead branches are looked for (interior-point solves
#: of a degenerate polytope end a few 1e-9 either side of 0).
DEAD_TOL = 1e-7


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
        Variables not forced to zero (nor removed with a dead branch).
    zero : bool array, (n_elements,)
        Elements forced to zero (free ends included), and dead ones: zero on the whole
        cone (``info['n_dead_elements']`` of them beyond the forced zeros).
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
    info : dict
        ``n_cycles``, ``n_active_contacts``, ``n_zero`` (``zero.sum()``), ``lp_depth``,
        and the dead branches removed: ``n_dead_elements`` (elements zero on the whole
        cone beyond the forced zeros), ``n_dead_contacts`` (contacts that pass nothing,
        ``delta_c = 0``, because of them), ``n_implicit_equalities`` (constraints that
        held with equality on the whole polytope before; 0 when none), and ``setup``:
        ``'lp'`` (the depth LP gave the centre) or ``'perron'`` (Perron vectors gave the
        centre, the zeros and the starts: :mod:`polycone.perron`).
    perron : PerronInterior or None
        The Perron interior the centre and the starts come from (``setup='perron'``).

    Examples
    --------
    >>> import numpy as np
    >>> from polycone import self_coupled_fiber, tension_polytope, threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> P = tension_polytope(net, 2 * threshold(net).lam)
    >>> T = P.tensions(P.center)  # the centre's element tensions, mean 1
    >>> T.shape, round(float(T.mean()), 6), bool(P.depth_of(P.center) > 0)
    ((101,), 1.0, True)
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
    perron: Any = field(default=None, repr=False)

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
        """``N<S>/<T>`` of transfer variables ``z`` (shape (..., n_var)); scale-free.

        Sums run left to right along each row (``cumsum``), so that a draw's value does
        not depend on how many draws are evaluated with it (``ndarray.sum`` changes its
        summation order with the array's shape, by one ulp or so).
        """
        T = self.tensions(z)
        c = self.cone
        lx = self.lam * self.net.xi
        if self.net.symmetrized:
            Tm = (T[..., c.o0] + T[..., c.o1] + T[..., c.p0] + T[..., c.p1]) / 4
        else:
            Tm = (T[..., c.o0] + T[..., c.o1]) / 2
        delta = np.asarray(z)[..., : self.net.n_contacts]
        S = lx * Tm - np.abs(delta)
        sum_S = np.cumsum(S, axis=-1)[..., -1]
        sum_T = np.cumsum(T, axis=-1)[..., -1]
        return self.net.N_mean * (sum_S / (2 * self.net.n_contacts)) / (sum_T / self.n_elements)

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

        For the generic samplers of :mod:`ensembles.chains.hitrun`. Rows: ``-T_e`` on elements not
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
        towards vertices of random LPs (strictly interior for ``spread < 1``). With a
        Perron setup, no LP: chain ``k`` starts at the Perron state of random weights
        ``w_c = lam_c + spread u_c (lam - lam_c)``, ``u_c`` uniform on [0, 1]
        (:meth:`polycone.perron.PerronInterior.state`).
        """
        if not 0.0 <= spread < 1.0:
            raise ValueError(f"spread must be in [0, 1), got {spread!r}")
        rng = as_generator(seed)
        out = [self.center.copy()]
        pi = self.perron
        for _ in range(1, n_chains):
            if pi is not None:
                w = pi.lam_c + spread * rng.random(self.cone.n_contacts) * (pi.lam - pi.lam_c)
                out.append(_z_of_T(self, pi.state(w)))
                continue
            v = self.vertex(rng)
            out.append(self.to_z(self.to_w((1 - spread) * self.center + spread * v)))
        return np.array(out)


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
    """Least slack of ``z`` over ``T >= 0`` and the active caps, in units of ``<T>``: a
    distance to the facets for chain starts, not a residual (the residual rule is
    :meth:`polycone.Cone.residuals`); ``z`` carries the transfers ``D T`` itself."""
    T = poly.tensions(z)
    scale = T.mean()
    if not scale > 0:
        return -math.inf
    act = poly.active[: poly.cone.n_contacts]
    lx = poly.lam * poly.net.xi
    S = poly.lam * (poly.cone.M @ T) - np.abs(z[: poly.cone.n_contacts])
    return float(min(np.min(T[~poly.zero], initial=np.inf),
                     np.min((S / lx)[act], initial=np.inf)) / scale)


def tension_polytope(
    net: ContactNetwork | Cone,
    lam: float,
    *,
    thin_tol: float = THIN_TOL,
    eq_tol: float = 1e-9,
    setup: str = "auto",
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
    setup : {'auto', 'lp', 'perron'}
        How the centre, the zeros and the chain starts are found: ``'lp'`` by the depth
        LP (dead branches by further LPs), ``'perron'`` by Perron vectors without any LP
        (:func:`polycone.perron.perron_interior`; fibres that couple only to themselves,
        with one supercritical block), ``'auto'`` (default) the Perron route wherever it
        applies.

    Returns
    -------
    TensionPolytope
        Its ``info`` holds ``n_dead_elements`` and ``n_dead_contacts``: the elements
        beyond the forced zeros that are zero on the whole cone anyway (a *dead
        branch*: part of the network that carries no tension at this ``lam``), and the
        contacts that pass nothing because of them (``delta_c = 0`` on the whole cone).
        They are removed like the forced zeros (``zero``, ``active``) and the polytope
        is sampled in its affine hull; both counts are 0 for most networks, and
        ``n_implicit_equalities`` counts the constraints that were tight on the whole
        polytope before their removal.

    Raises
    ------
    PolytopeError
        The cone is {0} at ``lam``; or it has implicit equalities not explained by
        forced zeros or dead branches (a *locked* contact, whose cap holds with equality
        on the whole cone: at the threshold, named); or its interior point is shallower
        than ``thin_tol``.

    Examples
    --------
    More in :doc:`/tutorials/03_max_entropy` and :doc:`/explanation/sampling`.

    >>> from polycone import self_coupled_fiber, tension_polytope, threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> P = tension_polytope(net, 2 * threshold(net).lam)
    >>> P.dim, P.info["setup"], P.info["n_dead_elements"]  # one transfer per contact
    (50, 'perron', 0)
    """
    t0 = time.perf_counter()
    cone = net if isinstance(net, Cone) else tension_cone(net)
    net = cone.net
    lam = float(lam)
    if not (math.isfinite(lam) and lam > 0):
        raise ValueError(f"lam must be finite and > 0, got {lam!r}")
    if setup not in ("auto", "lp", "perron"):
        raise ValueError(f"setup must be 'auto', 'lp' or 'perron', got {setup!r}")
    zero = cone.forced_zeros(lam)
    if np.all(zero):
        raise PolytopeError(f"every element is forced to zero at lam = {lam!r}: the cone is "
                            f"{{0}} (network: {net.identity()})")
    if setup != "lp":
        poly = _perron_polytope(cone, lam, zero, thin_tol, setup == "perron")
        if poly is not None:
            return replace(poly, seconds=time.perf_counter() - t0)
    poly = _assemble(cone, lam, zero)
    x = _cone_lp(cone, lam, poly.zero, poly.active, depth=True)
    names = None
    if x[-1] <= max(eq_tol, DEAD_TOL):  # flat? drop dead branches (rare; a few LPs)
        poly, x, names = _without_dead_branches(poly, x, eq_tol)
    center, depth, s_star = _interior_point(poly, x, thin_tol, eq_tol, names)
    return replace(poly, center=center, depth=depth, seconds=time.perf_counter() - t0,
                   info={"lp_depth": s_star, **poly.info, "setup": "lp"})


def _perron_polytope(cone: Cone, lam: float, forced: np.ndarray, thin_tol: float,
                     required: bool) -> TensionPolytope | None:
    """The polytope with its centre, zeros and starts from Perron vectors, or None where
    the Perron route does not apply (raises instead when ``required``)."""
    from polycone import perron

    net = cone.net
    why = None
    if not perron.applies(net):
        why = "needs every contact on one fibre and free ends"
    else:
        try:
            pi = perron.perron_interior(cone, lam)
        except ValueError as exc:  # at or below the threshold: the LP path names why
            if required:
                raise PolytopeError(str(exc)) from None
            return None
        if pi is None:
            why = "another block than the dominant one is supercritical at this lam"
    if why is not None:
        if required:
            raise ValueError(f"setup='perron' {why} (network: {net.identity()})")
        return None
    if np.any(forced & pi.live):
        raise PolytopeError(f"a forced zero is live by the Perron structure at lam = {lam!r} "
                            f"(network: {net.identity()})")
    zero = forced | ~pi.live
    poly = _assemble(cone, lam, zero)
    center = _z_of_T(poly, pi.T)
    depth = _depth(poly, center)
    if not depth > thin_tol:
        raise PolytopeError(
            f"the Perron interior point of the tension polytope at lam = {lam!r} has depth "
            f"{depth:.3g} <T> < thin_tol = {thin_tol:.3g} (network: {net.identity()})")
    dead = (_dead_counts(poly, forced, _variables(net, forced)[3][: net.n_contacts])
            if np.any(zero & ~forced) else {})
    info = {**poly.info, "lp_depth": math.nan, "setup": "perron", **dead}
    return replace(poly, center=center, depth=depth, info=info, perron=pi)


def _dead_counts(poly: TensionPolytope, forced: np.ndarray, active0: np.ndarray) -> dict:
    """``info``'s dead-branch counts of ``poly`` against its forced zeros ``forced`` and
    the contacts ``active0`` active before the dead branches were removed."""
    nc = poly.net.n_contacts
    dead_caps = active0 & ((poly.cone.M @ (~poly.zero).astype(float)) == 0)  # T_m = 0: 2 caps
    n_dead = int((poly.zero & ~forced).sum())
    return {"n_dead_elements": n_dead,
            "n_dead_contacts": int((active0 & ~poly.active[:nc]).sum()),
            "n_implicit_equalities": n_dead + 2 * int(dead_caps.sum())}


def _assemble(cone: Cone, lam: float, zero: np.ndarray) -> TensionPolytope:
    """Variables, cycles and move tables with elements ``zero`` removed (no centre yet)."""
    net = cone.net
    var_pos, var_sgn, var_fiber, active = _variables(net, zero)
    if np.all(net.fiber_a == net.fiber_b) and np.all(net.free_end):
        # every move a self-loop: the tables at once (long self-coupled fibres)
        moves, keys = self_loop_tables(net, cone, var_pos, active)
        n_cycles, self_loops = int(keys.size), True
    else:
        cycles, keys = closure_cycles(closure_net(net, zero), active, var_fiber)
        moves = move_tables(net, cone, var_pos, var_sgn, cycles)
        n_cycles, self_loops = len(cycles), all(len(c) == 1 for c in cycles)
    if not n_cycles:
        raise PolytopeError(f"no move keeps closure at lam = {lam!r}: the cone is {{0}} "
                            f"(network: {net.identity()})")
    return TensionPolytope(
        cone=cone, lam=lam, n_var=var_pos.shape[0], var_pos=var_pos, var_sgn=var_sgn,
        var_fiber=var_fiber, active=active, zero=zero, **moves, key_var=keys,
        self_loops=self_loops, center=None, depth=math.nan,
        seconds=math.nan,
        info={"n_cycles": n_cycles, "n_active_contacts": int(active[:net.n_contacts].sum()),
              "n_zero": int(zero.sum()), "n_dead_elements": 0, "n_dead_contacts": 0,
              "n_implicit_equalities": 0})


def _without_dead_branches(poly: TensionPolytope, x: np.ndarray, eq_tol: float,
                           max_rounds: int = 3, hint_tol: float = 1e-6):
    """Remove the elements that are zero on the whole cone beyond the forced zeros.

    Candidates are the elements at most ``hint_tol <T>`` at a central point of the
    polytope (the depth LP by interior point without crossover: at depth 0 its optimal
    face is the whole polytope); LPs (:func:`implicit_equalities` on their ``T >= 0``
    rows) keep those zero on the whole slice. They join ``zero`` (with the zeros they
    force by :meth:`Cone.forced_zeros`'s rules), contacts whose jump lies between two
    zeros become inactive, and variables, cycles, moves and the depth LP ``x`` are
    redone, until the depth is positive or nothing new is dead. Returns ``(poly, x,
    names)``: ``names`` is [] when an LP failed (the polytope is then reported as thin),
    else None (:func:`_interior_point` names what is left, locked caps, if the depth is
    still ~0). Raises :class:`PolytopeError` when a dead stretch is not zero in the
    transfer coordinates by itself (a move would change it).
    """
    cone, lam, net = poly.cone, poly.lam, poly.net
    nc = net.n_contacts
    forced, active0 = poly.zero, poly.active[:nc]
    names = None
    for _ in range(max_rounds):
        T = _cone_lp(cone, lam, poly.zero, poly.active, depth=True, ipm_above=0)[:-1]
        cand = np.flatnonzero(~poly.zero & (T <= hint_tol))
        rows = _implicit_equality_rows(cone, lam, poly.zero, poly.active, eq_tol, cand)
        if rows is None or rows[0].size == 0:
            names = [] if rows is None else None
            break
        fixed = poly.zero.copy()
        fixed[rows[0]] = True
        zero = cone.forced_zeros(lam, fixed=fixed)
        if np.all(zero):
            raise PolytopeError(f"every element is zero on the whole cone at lam = {lam!r} "
                                f"(dead branches): at or below the threshold? "
                                f"(network: {net.identity()})")
        poly = _assemble(cone, lam, zero)
        _check_dead_fixed(poly)
        x = _cone_lp(cone, lam, poly.zero, poly.active, depth=True)
        if x[-1] > eq_tol:
            break
    return replace(poly, info={**poly.info, **_dead_counts(poly, forced, active0)}), x, names


def _check_dead_fixed(poly: TensionPolytope) -> None:
    """Raise unless every move leaves every zero element at zero.

    A dead element is zero in transfer coordinates when it lies in a zero prefix or
    suffix (closure) or when balance alone cancels its jumps; a dead stretch inside a
    fiber that tension could enter and leave would need an extra equality the cycle
    moves do not keep.
    """
    n_zero_before = np.r_[0, np.cumsum(poly.zero)]
    bad = n_zero_before[poly.seg_hi + 1] > n_zero_before[poly.seg_lo]
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        lo, hi = int(poly.seg_lo[i]), int(poly.seg_hi[i])
        e = lo + int(np.flatnonzero(poly.zero[lo:hi + 1])[0])
        f = int(np.searchsorted(poly.net.offsets, e, side="right") - 1)
        raise PolytopeError(
            f"element {e - int(poly.net.offsets[f])} of fiber {f} is zero on the whole cone at "
            f"lam = {poly.lam!r}, but a closure move would change it (a dead stretch inside a "
            f"fiber): not supported (network: {poly.net.identity()})")


def _variables(net: ContactNetwork, zero: np.ndarray):
    """Transfer variables: jump positions and signs, fiber of each loaded start, and the
    variables not forced to zero."""
    nc = net.n_contacts
    off = net.offsets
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
    return var_pos, var_sgn, var_fiber, active


def _interior_point(poly: TensionPolytope, x: np.ndarray, thin_tol: float, eq_tol: float,
                    names: list[str] | None = None):
    """``(center, depth, lp_depth)`` from the depth LP's ``x``; PolytopeError naming why not
    (``names``: the implicit equalities, when already known)."""
    cone, lam, net = poly.cone, poly.lam, poly.net
    s_star = float(x[-1])
    if s_star <= thin_tol:
        if names is None and s_star <= eq_tol:
            names = _implicit_equality_names(cone, lam, poly.zero, poly.active, eq_tol)
        eq = names or []
        if eq:
            shown = "; ".join(eq[:10]) + (" ..." if len(eq) > 10 else "")
            dead = poly.info.get("n_dead_elements", 0)
            raise PolytopeError(
                f"the tension polytope at lam = {lam!r} is not full-dimensional: {len(eq)} "
                f"constraint(s) hold with equality on all of it beyond the forced zeros"
                f"{f' and {dead} dead element(s)' if dead else ''} "
                f"({shown}); at or below the threshold? (network: {net.identity()})")
        raise PolytopeError(
            f"the tension polytope at lam = {lam!r} is too thin to sample: its deepest point "
            f"has slack {s_star:.3g} <T> < thin_tol = {thin_tol:.3g} (too close to the "
            f"threshold; network: {net.identity()})")
    center = _z_of_T(poly, x[:poly.n_elements])
    depth = _depth(poly, center)
    if not depth > 0:
        raise PolytopeError(
            f"the interior point of the tension polytope at lam = {lam!r} lost its depth "
            f"{s_star:.3g} in the transfer coordinates (depth {depth:.3g}): too thin for the "
            f"arithmetic (network: {net.identity()})")
    return center, depth, s_star
