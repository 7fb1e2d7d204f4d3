"""A starting basis for the slice LP's simplex, guessed by an interior-point solve.

:func:`polycone.edges.random_edges` draws each extreme ray as the optimum of
``min c . T`` over the slice ``P(lam) = cone(lam) ∩ {sum T = n_elements}``
(:class:`polycone.slicelp.SliceLP`). From the previous draw's optimal basis the primal
simplex needs about 1000 pivots at yarn N = 128 (the costs of successive draws are
independent, so the previous vertex is as far from the new optimum as any); here an
interior-point solve (Clarabel) of a *perturbed* slice guesses the new optimal basis,
and HiGHS finishes from that guess in a few dozen pivots.

Why a perturbation
------------------
The slice is highly degenerate: an optimal vertex has a few hundred more active
constraints than it needs (both caps of a contact whose over-wrapped tension is zero,
for instance). An interior-point method converges to the analytic centre of the
optimal face of the *dual*, which then is not a vertex, and the primal-dual ratio
``s / (s + z)`` of each bound names the vertex's support and active caps but not a
basis: a few hundred basic variables sit at zero. Relaxing every inequality by a small
fixed amount (``T_j >= -delta_j``, cap rows ``<= delta_c``, ``delta ~ 1e-3`` of the mean
tension, :data:`DELTA`) makes the slice nondegenerate, its optimal basis unique and
readable from the ratios; for a small enough relaxation that basis is also optimal for
the slice itself (it stays dual feasible, the costs being the same, and its basic
solution moves continuously back to the vertex).

What this changes and what not
------------------------------
Only the start of the simplex. HiGHS solves the *unperturbed* slice LP from the
guessed basis to its own optimality tolerances (repairing a singular guess and
pivoting where the guess is wrong), so the drawn ray is the same LP optimum as from any
other start, and the extremality test and cone check run on it unchanged. The
perturbation is a fixed pattern (no random numbers are drawn: the cost draws, and so
the rays, are those of the other starts). Where Clarabel does not return a solution,
the caller falls back to the previous basis.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from ._clarabel import new_settings

__all__ = ["DELTA", "InteriorStart"]

#: Relaxation of each inequality, relative to the mean tension 1 (measured at yarn
#: N = 128, eps = 1: 1e-4 left about 100 basic variables unnamed, 1e-2 a guess that
#: needed 100-240 pivots to repair; 1e-3 left 2-13 unnamed and 50-100 pivots).
DELTA = 1e-3

#: Clarabel settings of the guess: it only has to order the ratios, so tolerances are
#: loose and iterative refinement is off (measured: a third less time, the same guesses).
_SETTINGS = {"tol_gap_abs": 1e-8, "tol_gap_rel": 1e-8, "tol_feas": 1e-8,
             "iterative_refinement_enable": False, "max_iter": 200, "max_threads": 1}

_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


class InteriorStart:
    """Guessed optimal bases of one :class:`~polycone.slicelp.SliceLP` (``with_slack``
    False, after ``set_lam``) for costs ``c`` (module docstring).

    Parameters
    ----------
    lp : SliceLP
        The model the guesses are for; its ``lam`` and forced zeros are read once.
    delta : float
        Relaxation of each inequality (:data:`DELTA`).
    """

    def __init__(self, lp, delta: float = DELTA) -> None:
        import clarabel  # deferred: keeps `import polycone` light
        import highspy

        if lp.with_slack:
            raise ValueError("InteriorStart needs a SliceLP without slack columns")
        self._clarabel, self._hs = clarabel, highspy
        cone, lam = lp.cone, lp.lam
        nc = cone.n_contacts
        self.lp, self.free = lp, np.flatnonzero(~lp.zero)
        r = sp.diags(1.0 / lp.row_scale(lam))  # the LP's cap-row scaling
        caps = sp.vstack([r @ (cone.D - lam * cone.M), r @ (-cone.D - lam * cone.M)],
                         format="csc")[:, self.free]
        # a cap row with no free element is slack at every T: basic, not in the solve
        self.cap_rows = np.flatnonzero(np.diff(caps.tocsr().indptr) > 0)
        nf, nk = self.free.size, self.cap_rows.size
        eq = sp.vstack([cone.E, sp.csr_matrix(np.ones((1, cone.n_elements)))],
                       format="csc")[:, self.free]
        self._A = sp.vstack([eq, caps.tocsr()[self.cap_rows], -sp.eye(nf)], format="csc")
        self._b = np.zeros(self._A.shape[0])
        self._b[eq.shape[0] - 1] = cone.n_elements
        k = np.arange(nk + nf)  # a fixed, well spread pattern in [0.5, 1.5) delta
        self._b[eq.shape[0]:] = delta * (0.5 + (k * _GOLDEN) % 1.0)
        self._cones = [clarabel.ZeroConeT(eq.shape[0]), clarabel.NonnegativeConeT(nk + nf)]
        self._n_eq, self._nk = eq.shape[0], nk
        self._settings = new_settings(_SETTINGS)
        self._solver = None
        self.n_cap = 2 * nc

    def basis(self, cost: np.ndarray):
        """A ``highspy.HighsBasis`` guessed optimal for ``min cost . T``, or None where
        the interior-point solve did not finish (then the caller starts elsewhere)."""
        q = np.asarray(cost, dtype=float)[self.free]
        scale = float(np.max(np.abs(q))) if q.size else 0.0
        q = q / scale if scale > 0 else q
        if self._solver is None:
            P = sp.csc_matrix((self.free.size, self.free.size))
            self._solver = self._clarabel.DefaultSolver(P, q, self._A, self._b, self._cones,
                                                        self._settings)
        else:
            self._solver.update(q=q)
        sol = self._solver.solve()
        if str(sol.status) not in ("Solved", "AlmostSolved"):  # only a start: near is enough
            return None
        s, z = (np.asarray(v)[self._n_eq:] for v in (sol.s, sol.z))
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.nan_to_num(s / (s + z), nan=0.0)
        return self._as_highs(ratio)

    def apply(self, cost: np.ndarray) -> bool:
        """Pass :meth:`basis` for ``cost`` to the LP's HiGHS; False where there is none
        or HiGHS refused it (then the LP's basis is not touched)."""
        guess = self.basis(cost)
        return guess is not None and self.lp.h.setBasis(guess) == self._hs.HighsStatus.kOk

    def _as_highs(self, ratio: np.ndarray):
        """The basis whose basic variables are those with ratio above 1/2 (empty cap
        rows always basic; balance and normalization rows nonbasic), at most ``m``.

        Where fewer than ``m`` are named, HiGHS completes the basis with row logicals
        when it factors it (measured at yarn N = 128: 60-100 pivots from there, against
        190-350 when the ``m`` largest ratios are taken instead)."""
        lp, hs = self.lp, self._hs
        nk, nc = self._nk, lp.cone.n_contacts
        room = max(lp.n_row - (self.n_cap - nk), 0)
        basic = ratio > 0.5
        if basic.sum() > room:  # too many: keep the largest ratios
            basic = np.zeros(ratio.size, dtype=bool)
            basic[np.argsort(-ratio, kind="stable")[:room]] = True
        S = hs.HighsBasisStatus
        col = np.full(lp.n_col, S.kLower, dtype=object)
        col[self.free[basic[nk:]]] = S.kBasic
        cap = np.full(self.n_cap, S.kBasic, dtype=object)
        cap[self.cap_rows] = np.where(basic[:nk], S.kBasic, S.kUpper)
        row = np.concatenate([np.full(nc, S.kLower, dtype=object), cap, [S.kLower]])
        out = hs.HighsBasis()
        out.col_status, out.row_status = col.tolist(), row.tolist()
        out.valid = True
        return out
