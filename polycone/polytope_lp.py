"""The LPs over the tension polytope's slice ``cone ∩ {sum T = n_elements}``, in tension
coordinates: the depth LP (a strictly interior point, the centre of
:func:`polycone.tension_polytope`), random vertices (chain starts), and the implicit
equalities (dead branches, and why a polytope is not full-dimensional). The polytope in
transfer coordinates, which these points are mapped into, is :mod:`polycone.polytope`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from polycone.cone import Cone

__all__ = ["PolytopeError", "implicit_equalities"]


class PolytopeError(ValueError):
    """The tension polytope is empty, not full-dimensional, or too thin to sample.

    Examples
    --------
    Below the threshold the cone is {0} and the slice is empty:

    >>> from polycone import PolytopeError, self_coupled_fiber, tension_polytope
    >>> from polycone import threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> try:
    ...     tension_polytope(net, 0.5 * threshold(net).lam)
    ... except PolytopeError as err:
    ...     print(type(err).__name__)
    PolytopeError
    """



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
    from polycone.lpmodel import HIGHS_DEFAULTS, LPError, LPInfeasible, LPModel, choose_backend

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
    blocks = [
        (sp.hstack([sp.vstack([rows_T, D - lam * M, -D - lam * M]),
                    sp.csr_array(s_col[:, None])]), -np.inf, 0.0),
        (sp.hstack([cone.E, sp.csr_array((nc, 1))]), 0.0, 0.0),
        (sp.csr_array(np.r_[np.ones(ne), 0.0][None, :]), float(ne), float(ne)),
    ]
    if depth:
        cost = np.zeros(ne + 1)
        cost[-1] = -1.0
        col_lo, col_hi = np.r_[np.zeros(ne), -s_max], np.r_[np.where(zero, 0.0, np.inf), s_max]
    else:
        cost = np.r_[objective, 0.0]
        col_lo, col_hi = np.zeros(ne + 1), np.r_[np.where(zero, 0.0, np.inf), 0.0]
    # HiGHS's own tolerances: the point starts chains (pinned draws), it is no state the
    # library returns (HIGHS_DEFAULTS)
    lp = LPModel.from_parts(cost, blocks, col_lo, col_hi, options=HIGHS_DEFAULTS,
                            what="polytope LP")
    try:
        # the depth LP wants a central point of its optimal face: no crossover
        rec = lp.solve(backend=choose_backend(ne, ipm_above) if depth else "highs-simplex",
                       crossover=False, where=f" at lam = {lam!r}")
    except LPInfeasible:
        raise PolytopeError(
            f"the cone at lam = {lam!r} holds no T != 0 (LP infeasible): below the "
            f"threshold? (network: {net.identity()})") from None
    except LPError as err:
        raise PolytopeError(f"{err} (network: {net.identity()})") from None
    return rec.x




def implicit_equalities(A_ub, b_ub, *, A_eq=None, b_eq=None, bounds=None,
                        eq_tol: float = 1e-9, candidates=None) -> np.ndarray:
    """Rows of ``A_ub x <= b_ub`` that hold with equality on the whole polyhedron.

    The polyhedron is ``{A_ub x <= b_ub, A_eq x = b_eq, bounds}`` (``bounds`` as for
    :func:`scipy.optimize.linprog`, default free). Repeatedly maximizes the sum of the
    candidate rows' slacks, each capped at 1 (so rows should be scaled alike), and drops
    the rows whose slack is above ``eq_tol``, until an LP frees no new row.
    ``candidates`` (row indices, default all) limits the rows tested; the others are
    constraints only.

    Returns
    -------
    ndarray of int
        The implicit equalities among the candidates (empty when none). Raises
        ValueError when an LP fails (an empty polyhedron, say).
    """
    from polycone.lpmodel import LPError, LPModel

    A = sp.csr_array(A_ub)
    m, d = A.shape
    bounds = [(None, None)] * d if bounds is None else list(bounds)
    cand = np.arange(m) if candidates is None else np.asarray(candidates, dtype=np.int64)
    while cand.size:
        k = cand.size
        S = sp.csr_array((np.ones(k), (cand, np.arange(k))), shape=(m, k))
        eq = {} if A_eq is None else {
            "A_eq": sp.hstack([sp.csr_array(A_eq), sp.csr_array((A_eq.shape[0], k))],
                              format="csr"), "b_eq": b_eq}
        lp = LPModel.from_linprog(np.r_[np.zeros(d), -np.ones(k)],
                                  A_ub=sp.hstack([A, S], format="csr"), b_ub=b_ub,
                                  bounds=bounds + [(0.0, 1.0)] * k,
                                  what="implicit-equality LP", **eq)
        try:
            x = lp.solve().x
        except LPError as err:
            raise ValueError(str(err)) from None
        freed = x[d:] > eq_tol
        if not np.any(freed):
            break
        cand = cand[~freed]
    return cand


def _implicit_equality_rows(cone: Cone, lam: float, zero: np.ndarray, active: np.ndarray,
                           eq_tol: float, elements: np.ndarray | None = None,
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Constraints that hold with equality on the whole slice, by kind.

    Returns ``(elements, cap_plus, cap_minus)``: elements (not in ``zero``) whose
    ``T >= 0`` is tight everywhere, and active contacts whose ``+`` / ``-`` cap is; None
    when an LP fails (reported as a thin polytope instead). With ``elements`` given, only
    their ``T >= 0`` rows are tested (no caps): far fewer LPs.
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
    A_eq = sp.vstack([cone.E, sp.csr_array(np.ones((1, ne)))], format="csr")
    bounds = [(0.0, 0.0) if zero[e] else (0.0, None) for e in range(ne)]
    cand = None if elements is None else np.searchsorted(free, elements)
    try:
        eq = implicit_equalities(A, np.zeros(A.shape[0]), A_eq=A_eq,
                                 b_eq=np.r_[np.zeros(nc), float(ne)], bounds=bounds,
                                 eq_tol=eq_tol, candidates=cand)
    except ValueError:
        return None
    k = eq[eq >= free.size] - free.size
    return free[eq[eq < free.size]], act[k[k < act.size]], act[k[k >= act.size] - act.size]


def _implicit_equality_names(cone: Cone, lam: float, zero: np.ndarray, active: np.ndarray,
                             eq_tol: float) -> list[str]:
    """Names of the constraints that hold with equality on the whole slice."""
    rows = _implicit_equality_rows(cone, lam, zero, active, eq_tol)
    if rows is None:
        return []  # reported as a thin polytope instead
    els, plus, minus = rows
    live = ~zero
    live[els] = False
    loaded = (cone.M @ live.astype(float)) > 0  # T_m,c > 0 somewhere: a locked contact

    def cap(sign: str, c: int) -> str:
        why = "locked: |delta_c| = lam xi_c T_m,c on the whole cone" if loaded[c] else "T_m = 0"
        return f"cap {sign} at contact {c} ({why})"

    return ([f"T >= 0 at element {e}" for e in els] + [cap("+", c) for c in plus]
            + [cap("-", c) for c in minus])
