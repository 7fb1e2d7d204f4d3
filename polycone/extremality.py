"""Extremality of a tension state, proven independently of the solver that found it.

``T`` spans an extreme ray of the cone at ``lam`` iff the constraints active at ``T``
(balance, caps with residual at most ``active_rtol`` times the contact's largest
tension, and ``T_j = 0`` off the support) have rank ``n_support - 1`` on the support.
Rank ``<= n_support - 1`` holds because ``T != 0`` satisfies them; the tests prove
``>=``. Two of them:

* the **basis certificate** (:func:`certify`), sparse: an optimal simplex basis of the
  slice LP (:class:`polycone.slicelp.SliceLP`) *nominates* a square set of rows (its
  nonbasic rows) and columns (its basic columns minus ``argmax T``); the verifier
  rebuilds that matrix from the cone's own ``E``, ``D``, ``M`` at ``lam`` (cap rows
  scaled as in the LP, :func:`scaled_rows`), checks that every nominated cap is active
  at ``T`` and that every element outside the nominated columns is zero, and factors it
  (SuperLU): it must be nonsingular with estimated 1-norm condition number
  (Hager-Higham ``onenormest``) below ``1 / rank_rtol``. A nonsingular square block of
  active rows proves rank ``>= n_support - 1``. About 5 ms at ``yarn(128)`` against
  0.4-0.8 s for the dense SVD. It is sufficient only: False means "not proven";
* the **dense test** (:func:`edge_rank`, :func:`dense_rank`): the rank of the active
  rows by SVD, singular values below ``rank_rtol * sigma_max`` counting as zero. It
  decides.

:func:`polycone.edges.random_edges` runs the certificate on each distinct ray and the
dense test where it fails (or on every ray with ``rank_test='svd'``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .cone import Cone
from .slicelp import ZERO_RTOL

__all__ = [
    "ACTIVE_RTOL",
    "RANK_RTOL",
    "active_set",
    "certify",
    "dense_rank",
    "edge_rank",
    "scaled_rows",
]

#: A cap counts as active when its residual is below this fraction of the contact's
#: largest tension (well above the solver's 1e-10, well below any real slack).
ACTIVE_RTOL = 1e-8
#: Singular values of the active constraints below this fraction of the largest count
#: as zero in the extremality test.
RANK_RTOL = 1e-7


def active_set(cone: Cone, T: np.ndarray, lam: float, zero_rtol: float,
            active_rtol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, bytes]:
    """Support of ``T``, its active ``+`` and ``-`` caps, and their signature."""
    supp = T > zero_rtol * float(np.max(T))
    act_p, act_m = cone.residuals(T, lam).active(active_rtol)  # as every check has them
    sig = np.packbits(np.concatenate([supp, act_p, act_m])).tobytes()
    return supp, act_p, act_m, sig


def dense_rank(cone: Cone, lam: float, supp: np.ndarray, act_p: np.ndarray, act_m: np.ndarray,
          rank_rtol: float) -> int:
    if supp.sum() <= 1:
        return 0
    r = 1.0 / (1.0 + lam * cone.net.xi)  # the LP's row scaling: entries <= 1
    Dm, Mm = cone.D[:, supp], cone.M[:, supp]
    A = np.vstack([
        cone.E[:, supp].toarray(),
        (Dm - lam * Mm)[act_p].toarray() * r[act_p, None],
        (-Dm - lam * Mm)[act_m].toarray() * r[act_m, None],
    ])
    A = A[np.any(A != 0, axis=1)]
    if A.shape[0] == 0:
        return 0
    sv = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(sv > rank_rtol * sv[0]))


def scaled_rows(cone: Cone, lam: float) -> sp.csr_matrix:
    """Balance rows, then ``+`` and ``-`` cap rows divided by ``1 + lam xi_c`` (as in
    :class:`SliceLP`): ``(3 n_contacts, n_elements)``, rebuilt from the cone's matrices."""
    r = sp.diags(1.0 / (1.0 + lam * cone.net.xi))
    return sp.vstack([cone.E, r @ (cone.D - lam * cone.M), r @ (-cone.D - lam * cone.M)],
                     format="csr")


def certify(rows_all: sp.csr_matrix, T: np.ndarray, supp: np.ndarray, act_p: np.ndarray,
             act_m: np.ndarray, basic: np.ndarray, tight: np.ndarray, rank_rtol: float) -> bool:
    """True when the nominated square block proves rank ``>= n_support - 1`` (module
    docstring): nominated caps active at ``T``, ``T`` zero off the nominated
    columns, and the block (columns minus ``argmax T``) nonsingular with estimated
    1-norm condition number below ``1 / rank_rtol``. False means "not proven" only."""
    nc = act_p.size
    if np.any(supp & ~basic) or np.any(tight[nc:] & ~np.concatenate([act_p, act_m])):
        return False
    cols = np.flatnonzero(basic)
    cols = cols[cols != int(np.argmax(T))]
    rows = np.flatnonzero(tight)
    if rows.size != cols.size or cols.size == 0:
        return False
    B = sp.csc_matrix(rows_all[rows][:, cols])
    try:
        lu = spla.splu(B)
    except RuntimeError:  # exactly singular
        return False
    inv = spla.LinearOperator(B.shape, matvec=lu.solve, dtype=float,
                              rmatvec=lambda v: lu.solve(v, trans="T"))
    with np.errstate(all="ignore"):
        kappa = spla.onenormest(inv) * spla.norm(B, 1)
    return bool(np.isfinite(kappa) and kappa * rank_rtol < 1.0)


def edge_rank(cone: Cone, T: np.ndarray, lam: float, zero_rtol: float = ZERO_RTOL,
              active_rtol: float = ACTIVE_RTOL,
              rank_rtol: float = RANK_RTOL) -> tuple[int, int, bytes]:
    """Rank of the constraints active at ``T`` on its support, independently of any solver.

    ``T`` spans an extreme ray of the cone iff ``rank == n_support - 1`` (the active
    constraints of all ``n_free`` free elements then have rank ``n_free - 1``: the
    bounds ``T_j = 0`` off the support contribute one each). Active: every balance row,
    caps with residual ``<= active_rtol`` (default 1e-8) times the contact's largest
    tension, and ``T_j = 0`` for ``T_j <= zero_rtol * max(T)`` (default 1e-9).
    Singular values below ``rank_rtol * sigma_max`` (default 1e-7) count as zero; cap
    rows are divided by ``1 + lam xi_c`` first, as in the LP.

    Returns
    -------
    rank, n_support, signature
        ``signature`` (support and active caps as bytes) identifies the ray's face:
        draws of the same ray have the same signature.

    Examples
    --------
    A vertex of the slice ``sum T = n_elements`` (here the max-slack state) spans an
    extreme ray; the midpoint of two such states does not:

    >>> from polycone import edge_rank, max_slack, tension_cone, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> cone, lam_c = tension_cone(net), threshold(net).lam
    >>> T1, T2 = max_slack(net, 2 * lam_c).T, max_slack(net, 3 * lam_c).T
    >>> rank, n_support, _ = edge_rank(cone, T1, 2 * lam_c)
    >>> rank == n_support - 1
    True
    >>> rank, n_support, _ = edge_rank(cone, T1 + T2, 3 * lam_c)
    >>> rank < n_support - 1
    True
    """
    T = np.asarray(T, dtype=float)
    lam = float(lam)
    supp, act_p, act_m, sig = active_set(cone, T, lam, zero_rtol, active_rtol)
    return dense_rank(cone, lam, supp, act_p, act_m, rank_rtol), int(supp.sum()), sig
