"""Generic polyhedra ``{x : G x <= h}``: the checks and set-up every sampler needs.

Row normalisation (:func:`normalized_rows`: rows of unit norm, so slacks are
distances to the facets), the Chebyshev centre (:func:`chebyshev_center`, with the
implicit equalities of a polyhedron that is not full-dimensional named by
:func:`polycone.polytope.implicit_equalities`), and the LP checks that the uniform law
exists (:func:`check_bounded`: no ray, no line) or that ``exp(-c . x)`` is integrable
(:func:`check_integrable`). Plain numpy, scipy and HiGHS: no numba here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from polycone.lpmodel import LPError, LPModel, LPSolve
from polycone.polytope import implicit_equalities

__all__ = [
    "ChebyshevCenter",
    "as_csr",
    "as_vector",
    "chebyshev_center",
    "check_bounded",
    "check_integrable",
    "normalized_rows",
]


def _solve(c, what: str, accept: tuple[str, ...], **linprog_form) -> LPSolve:
    """One LP in :func:`scipy.optimize.linprog`'s form on the library's LP layer
    (:class:`polycone.lpmodel.LPModel`: its tolerances and retry rule); a status not in
    ``accept`` raises ValueError in words."""
    try:
        return LPModel.from_linprog(c, what=what, **linprog_form).solve(accept=accept)
    except LPError as err:
        raise ValueError(str(err)) from None


def as_csr(G, name: str = "G") -> sp.csr_array:
    if sp.issparse(G):
        A = sp.csr_array(G, dtype=float)
    else:
        arr = np.asarray(G, dtype=float)
        if arr.ndim != 2:
            raise ValueError(f"{name} must be a 2-D matrix, got shape {arr.shape}")
        A = sp.csr_array(arr)
    A.sum_duplicates()
    if not np.all(np.isfinite(A.data)):
        raise ValueError(f"{name} has non-finite entries")
    return A


def as_vector(v, n: int, name: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = int(np.flatnonzero(~np.isfinite(a))[0])
        raise ValueError(f"{name} has non-finite entries (first at index {bad})")
    return a


def normalized_rows(G: sp.csr_array, h: np.ndarray) -> tuple[sp.csr_array, np.ndarray, np.ndarray]:
    """Scale rows to unit norm and drop zero rows (raising if one is infeasible).

    Returns the scaled matrix and right-hand side and the kept row indices.
    """
    norms = np.sqrt(np.asarray(G.multiply(G).sum(axis=1)).ravel())
    zero = norms == 0.0
    if np.any(zero & (h < 0.0)):
        i = int(np.flatnonzero(zero & (h < 0.0))[0])
        raise ValueError(f"row {i} of G is zero but h[{i}] = {h[i]:.6g} < 0: P is empty")
    keep = np.flatnonzero(~zero)
    if keep.size == 0:
        raise ValueError("G has no non-zero rows: P is the whole space")
    Gn = sp.csr_array(sp.diags_array(1.0 / norms[keep]) @ G[keep])
    return Gn, h[keep] / norms[keep], keep


@dataclass(frozen=True)
class ChebyshevCenter:
    """Centre and radius of the largest ball inside ``{x : G x <= h}``.

    Attributes
    ----------
    center : ndarray, shape (d,)
    radius : float
        Radius of the ball; capped at ``max_radius`` when P is unbounded.
    capped : bool
        True when the radius hit the cap (P contains arbitrarily large balls).

    Examples
    --------
    On an unbounded set (the quadrant ``x >= 0``) the radius is capped:

    >>> import numpy as np
    >>> from ensembles import chebyshev_center
    >>> c = chebyshev_center(-np.eye(2), np.zeros(2), max_radius=1.0)
    >>> c.capped, round(c.radius, 9), c.center.round(9).tolist()
    (True, 1.0, [1.0, 1.0])
    """

    center: np.ndarray
    radius: float
    capped: bool


def chebyshev_center(
    G,
    h,
    *,
    min_radius: float = 1e-9,
    max_radius: float = 1.0,
    eq_tol: float = 1e-9,
) -> ChebyshevCenter:
    """Strictly interior point of ``{x : G x <= h}``: its Chebyshev centre, by LP.

    Parameters
    ----------
    G : sparse or dense matrix, shape (m, d)
    h : array, shape (m,)
    min_radius : float, default 1e-9
        Smaller inscribed radii (in units of x) raise: P is empty, too thin, or
        not full-dimensional.
    max_radius : float, default 1.0
        Cap on the radius used only when P is unbounded (a cone, say), where the
        LP would have no optimum; any ball of this radius inside P is returned.
    eq_tol : float, default 1e-9
        Slack below which a row counts as an implicit equality in the error.

    Returns
    -------
    ChebyshevCenter

    Raises
    ------
    ValueError
        Empty P (LP infeasible), implicit equalities (named rows), or a radius
        below ``min_radius``.

    Examples
    --------
    The rectangle ``[0, 2] x [0, 1]``: the largest ball has radius 1/2 and its centre at
    height 1/2:

    >>> import numpy as np
    >>> from ensembles import chebyshev_center
    >>> G = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]])
    >>> c = chebyshev_center(G, np.array([2.0, 0, 1, 0]))
    >>> round(c.radius, 9), round(float(c.center[1]), 9), c.capped
    (0.5, 0.5, False)
    """
    A = as_csr(G)
    m, d = A.shape
    hv = as_vector(h, m, "h")
    Gn, hn, keep = normalized_rows(A, hv)
    # rows are unit norm, so G_i x + rho <= h_i puts a ball of radius rho inside row i
    A_ub = sp.hstack([Gn, sp.csr_array(np.ones((Gn.shape[0], 1)))], format="csr")
    cost = np.zeros(d + 1)
    cost[-1] = -1.0
    bounds = [(None, None)] * d + [(0.0, None)]
    res = _solve(cost, "Chebyshev-centre LP", ("optimal", "infeasible", "unbounded"),
                 A_ub=A_ub, b_ub=hn, bounds=bounds)
    capped = False
    if res.status == "unbounded":  # arbitrarily large balls fit
        bounds[-1] = (0.0, max_radius)
        res = _solve(cost, "Chebyshev-centre LP", ("optimal", "infeasible"), A_ub=A_ub,
                     b_ub=hn, bounds=bounds)
        capped = True
    if res.status == "infeasible":
        raise ValueError("the polyhedron {G x <= h} is empty (Chebyshev LP infeasible)")
    radius = float(res.x[-1])
    if radius < min_radius:
        eq = keep[implicit_equalities(Gn, hn, eq_tol=eq_tol)]
        if eq.size:
            shown = ", ".join(str(i) for i in eq[:20]) + (" ..." if eq.size > 20 else "")
            raise ValueError(
                f"the polyhedron is not full-dimensional: rows [{shown}] of G x <= h hold "
                f"with equality everywhere (inscribed radius {radius:.3g}); eliminate them "
                "by a reparametrization before sampling"
            )
        raise ValueError(
            f"the polyhedron is too thin: inscribed radius {radius:.3g} < min_radius "
            f"= {min_radius:.3g}"
        )
    return ChebyshevCenter(center=res.x[:d].copy(), radius=radius, capped=capped)


def check_integrable(Gn: sp.csr_array, c: np.ndarray, tol: float) -> None:
    """Raise if ``exp(-c x)`` grows along a recession direction of P."""
    d = Gn.shape[1]
    # u = 0 is feasible and the box bounds u: always optimal
    res = _solve(c, "integrability LP", ("optimal",), A_ub=Gn, b_ub=np.zeros(Gn.shape[0]),
                 bounds=[(-1.0, 1.0)] * d)
    if res.lp_objective < -tol:
        raise ValueError(
            f"c: exp(-c . x) is not integrable on P, it grows along the recession "
            f"direction u (|u|_inf <= 1) with c . u = {res.lp_objective:.3g} < 0"
        )


def check_bounded(Gn: sp.csr_array, max_dense: int) -> None:
    """Raise if ``{u : G u <= 0}`` contains a ray (Stiemke: no w > 0 with G^T w = 0)."""
    m, d = Gn.shape
    # maximize s subject to G^T w = 0, s <= w_i <= 1; P bounded on rays iff s > 0
    A_eq = sp.hstack([sp.csr_array(Gn.T), sp.csr_array((d, 1))], format="csr")
    A_ub = sp.hstack([-sp.eye_array(m), sp.csr_array(np.ones((m, 1)))], format="csr")
    cost = np.zeros(m + 1)
    cost[-1] = -1.0
    # w = 0, s = 0 is feasible and s <= w_i <= 1 bounds it: an optimum exists
    res = _solve(cost, "Stiemke LP", ("optimal",), A_ub=A_ub, b_ub=np.zeros(m),
                 A_eq=A_eq, b_eq=np.zeros(d), bounds=[(0.0, 1.0)] * m + [(None, None)])
    if res.x[-1] <= 1e-12:
        raise ValueError(
            "the polyhedron {G x <= h} is unbounded (it contains a ray); the uniform "
            "target needs a bounded polytope, see sample_exponential for cones"
        )
    # lines (G u = 0) need full column rank; checked densely when cheap
    if m * d <= max_dense and np.linalg.matrix_rank(Gn.toarray()) < d:
        raise ValueError("the polyhedron {G x <= h} contains a line (G has rank < d)")
