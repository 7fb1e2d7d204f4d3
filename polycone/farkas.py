"""The one Farkas verifier of the threshold routes, over the cone's own matrices.

A proof that the cone at ``lam`` is {0} is a set of multipliers ``(u, vp, vm)`` of
balance and of the ``+``/``-`` caps, ``vp, vm >= 0``, with

    w = E^T u + D^T (vp - vm) - lam M^T (vp + vm) > 0

on every element not forced to zero at ``lam``: then every ``T`` of the cone has
``w^T T <= 0`` and so ``T = 0``. Both back ends' duals are checked here
(:meth:`polycone.violation.ViolationLP.infeasibility_bound` for HiGHS, the
interior-point route of :mod:`polycone.ipm` for Clarabel): in floating point with a
bound on the rounding error, and, where ``w_j`` is within that bound, in exact
rational arithmetic (python-flint), so that the answer does not rest on rounding nor
on any solver's word.
"""

from __future__ import annotations

import math

import numpy as np

from .cone import Cone

__all__ = ["farkas_reach", "farkas_verified"]


def farkas_verified(cone: Cone, lam: float, zero: np.ndarray, u: np.ndarray,
                    vp: np.ndarray, vm: np.ndarray) -> bool:
    """True when ``(u, vp, vm)`` proves the cone at ``lam`` is {0}, for every lower ``lam``.

    Farkas: with ``vp, vm >= 0`` (clipped to that sign here), every ``T`` in the cone
    has ``w^T T <= 0`` for ``w = E^T u + D^T (vp - vm) - lam M^T (vp + vm)``, so
    ``w_j > 0`` on every element not forced to zero at ``lam`` leaves only ``T = 0``.
    ``w`` decreases with ``lam`` and the forced zeros only grow below it, so the proof
    covers every lower ``lam`` too. Each ``w_j`` is computed in floating point with a
    bound on its rounding error; where ``w_j`` is not above the bound it is recomputed
    exactly from the rationals of the stored floats (python-flint), so the answer does
    not rest on rounding. Independent of any solver.
    """
    lam = float(lam)
    vp, vm = np.maximum(vp, 0.0), np.maximum(vm, 0.0)
    free = ~np.asarray(zero, bool)
    if not np.all(np.isfinite(u)) or not np.all(np.isfinite(vp + vm)) or not free.any():
        return bool(not free.any())
    E, D, M = cone.E.T.tocsr(), cone.D.T.tocsr(), cone.M.T.tocsr()
    v_sum, v_dif = vp + vm, vp - vm
    w = E @ u + D @ v_dif - lam * (M @ v_sum)
    size = abs(E) @ np.abs(u) + abs(D) @ np.abs(v_dif) + lam * (M @ v_sum)
    # each w_j is a sum of at most k products; its rounding error is below k eps |terms|
    k = int(max(np.diff(E.indptr).max(), 1) + np.diff(D.indptr).max()
            + np.diff(M.indptr).max()) + 4
    margin = 4 * k * np.finfo(float).eps * size
    if np.any(w[free] < -margin[free]):
        return False
    doubt = np.flatnonzero(free & (w <= margin))
    return _exact_positive(doubt, E, D, M, lam, u, v_dif, v_sum) if doubt.size else True


def farkas_reach(cone: Cone, lam: float, u: np.ndarray, vp: np.ndarray, vm: np.ndarray,
                 max_breakpoints: int = 64) -> float:
    """The largest ``lam' >= lam`` at which ``(u, vp, vm)``, a proof at ``lam``, still
    proves the cone {0} (verified there by :func:`farkas_verified`, so at every lower
    ``lam`` too); ``lam`` where it reaches no further.

    ``w_j = a_j - lam b_j`` with ``b_j >= 0``: each element's reach is ``a_j/b_j``,
    over the elements free at ``lam'``, which grow at each breakpoint ``2/xi``. A
    reach that passes a breakpoint stops a float below it: the breakpoint itself,
    where a local lock is feasible, is not covered.
    """
    vp, vm = np.maximum(vp, 0.0), np.maximum(vm, 0.0)
    a = cone.E.T @ u + cone.D.T @ (vp - vm)
    b = cone.M.T @ (vp + vm)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(b > 0, a / b, np.where(a > 0, np.inf, -np.inf))
    bps = np.unique(cone.breakpoints)
    edge, cand = float(lam), float(lam)
    for nxt in list(bps[bps > lam][:max_breakpoints]) + [math.inf]:
        free = ~cone.forced_zeros(edge)
        lim = float(np.min(r[free])) if free.any() else math.inf
        if lim <= edge:
            break
        if lim < nxt:
            cand = lim * (1 - 1e-9)
            break
        cand, edge = float(np.nextafter(nxt, 0.0)), float(nxt)
        if not math.isfinite(nxt):
            break
    if cand > lam and math.isfinite(cand) and farkas_verified(
            cone, cand, cone.forced_zeros(cand), u, vp, vm):
        return cand
    return float(lam)


def _exact_positive(cols, E, D, M, lam, u, v_dif, v_sum) -> bool:
    """``w_j > 0`` in exact rational arithmetic for each ``j`` in ``cols`` (``E, D, M``
    transposed, CSR: row ``j`` lists element ``j``'s entries)."""
    import flint

    q = lambda v: flint.fmpq(*float(v).as_integer_ratio())  # noqa: E731
    lam_q = q(lam)
    for j in cols:
        total = flint.fmpq(0)
        for A, vec, f in ((E, u, None), (D, v_dif, None), (M, v_sum, lam_q)):
            lo, hi = A.indptr[j], A.indptr[j + 1]
            for i, a in zip(A.indices[lo:hi], A.data[lo:hi], strict=True):
                term = q(a) * q(vec[i])
                total += term if f is None else -f * term
        if total <= 0:
            return False
    return True
