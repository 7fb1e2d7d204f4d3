"""The slice polytope ``P(lam) = cone(lam) ∩ {sum T = n_elements}`` in one HiGHS model.

Both supercritical LPs run on this slice (``<T> = 1``): the max-slack LP
(:mod:`polycone.maxslack`, with one slack column per contact) and the random vertices
of :mod:`polycone.edges` (without). :class:`SliceLP` keeps the sparsity pattern fixed,
passes new values at each ``lam`` and keeps the basis between solves.

Numerics
--------
* Rows are scaled: cap rows of contact ``c`` are divided by ``1 + lam xi_c`` and its
  slack column multiplied by the same factor (``u_c = S_c / (1 + lam xi_c)``), so that
  every matrix entry is at most 1 in magnitude from ``lam xi ~ 1e-3`` (near threshold at
  ``N = 4000``) to ``lam xi ~ 1e4`` (``epsilon = 1e6``); the objective is divided by its
  largest coefficient.
* The model is an :class:`polycone.lpmodel.LPModel`: its tolerances (primal and dual
  feasibility ``1e-10``, on the scaled rows where tensions are ``O(1)``) are below the
  independent check's ``1e-9`` (relative to each contact's largest tension,
  :meth:`Cone.check`), which every returned state must pass; presolve is off so that
  bases carry over between solves; a solve without a verdict is retried by the
  layer's one rule (cold dual simplex, then interior point with crossover).
* Elements that every cone member has at zero (:meth:`Cone.forced_zeros`) are fixed to
  zero, and returned tensions below ``zero_rtol * max(T)`` are set to zero: a solver
  tolerance would otherwise seed spurious tension that contacts with ``lam xi`` near 2
  amplify.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from .cone import CERT_RTOL, EXACT_SCOPES, Cone, ConeCheck
from .lp import LPError
from .lpmodel import LPModel, LPSolve
from .networks import ContactNetwork

__all__ = ["POLISH_RTOL", "ZERO_RTOL", "SliceLP", "as_net"]

#: Returned tensions below this fraction of ``max(T)`` are solver round-off, set to 0.
ZERO_RTOL = 1e-9
#: Free tensions below this fraction of ``max(T)`` are fixed at zero when polishing an
#: answer that fails the independent check (:meth:`SliceLP.solve_checked`).
POLISH_RTOL = 1e-8


class SliceLP:
    """``cone(lam) ∩ {sum T = n_elements}`` in one highspy model (module docstring).

    Columns: the ``n_elements`` tensions, then (``with_slack``) one scaled slack column
    ``u_c = S_c / (1 + lam xi_c)`` per contact. Rows: balance (``n_c``), ``+`` caps
    (``n_c``), ``-`` caps (``n_c``), the normalization ``sum T = n_elements``. The
    sparsity pattern is fixed; :meth:`set_lam` passes new values and keeps the basis.

    Parameters
    ----------
    cone : Cone
    with_slack : bool
        Add the slack columns (the max-slack LP); without them the caps are plain rows.
    options : dict, optional
        HiGHS options overriding the defaults (:data:`polycone.lpmodel.DEFAULT_OPTIONS`:
        feasibility tolerances 1e-10, presolve off, dual simplex); an unknown option
        or a refused value raises ValueError naming it.
    time_limit : float, optional
        Seconds per solve; hitting it raises :class:`LPError`.
    exact_scope : {'global', 'local'}, optional
        Where :meth:`solve_checked`'s :meth:`Cone.check` decides the contacts floating
        point cannot (``'global'``, the default, is the sound one; ``'local'`` is fast
        on long yarns' rays and weaker, see :meth:`Cone.check`).

    Examples
    --------
    One HiGHS model of the slice, re-solved warm at a new ``lam`` and objective:

    >>> import numpy as np
    >>> from polycone import SliceLP, tension_cone, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> cone = tension_cone(net)
    >>> lp = SliceLP(cone)
    >>> cost = np.arange(cone.n_elements, dtype=float)
    >>> lp.set_lam(2 * threshold(net).lam, cost=cost)
    >>> x, T, check, iterations, _ = lp.solve_checked()
    >>> check.ok, round(float(T.mean()), 6)  # a vertex of the slice, at <T> = 1
    (True, 1.0)
    """

    def __init__(self, cone: Cone, with_slack: bool = False, options: dict | None = None,
                 time_limit: float | None = None, *, exact_scope: str = "global") -> None:
        import highspy  # deferred: keeps `import polycone` light

        self._hs = highspy
        if exact_scope not in EXACT_SCOPES:
            raise ValueError(f"exact_scope must be one of {EXACT_SCOPES}, got {exact_scope!r}")
        self.cone = cone
        self.exact_scope = exact_scope
        self.with_slack = bool(with_slack)
        nc, ne = cone.n_contacts, cone.n_elements
        self.n_T = ne
        E, D, M = (x.tocoo() for x in (cone.E, cone.D, cone.M))
        rows = [E.row, nc + D.row, nc + M.row, 2 * nc + D.row, 2 * nc + M.row,
                np.full(ne, 3 * nc)]
        cols = [E.col, D.col, M.col, D.col, M.col, np.arange(ne)]
        v0 = [E.data, D.data, 0 * M.data, -D.data, 0 * M.data, np.ones(ne)]
        v1 = [0 * E.data, 0 * D.data, -M.data, 0 * D.data, -M.data, np.zeros(ne)]
        n_col = ne + (nc if self.with_slack else 0)
        if self.with_slack:
            cidx = np.arange(nc)
            rows += [nc + cidx, 2 * nc + cidx]
            cols += [ne + cidx, ne + cidx]
            v0 += [np.ones(nc), np.ones(nc)]
            v1 += [np.zeros(nc), np.zeros(nc)]
        n_row = 3 * nc + 1
        r, c = np.concatenate(rows), np.concatenate(cols)
        key, inv = np.unique(c.astype(np.int64) * n_row + r, return_inverse=True)
        self._v0, self._v1 = np.zeros(key.size), np.zeros(key.size)
        np.add.at(self._v0, inv, np.concatenate(v0))
        np.add.at(self._v1, inv, np.concatenate(v1))
        self._index = (key % n_row).astype(np.int32)
        col_of = key // n_row
        self._start = np.searchsorted(col_of, np.arange(n_col + 1)).astype(np.int32)
        # row scaling applies to tension entries of cap rows; slack entries stay 1
        self._cap_contact = np.where((self._index >= nc) & (self._index < 3 * nc) &
                                     (col_of < ne), self._index % nc, -1)
        self.n_row, self.n_col = n_row, n_col
        pattern = sp.csc_array((self._v0 + self._v1, self._index, self._start),
                               shape=(n_row, n_col))
        self.model = LPModel(
            np.zeros(n_col), pattern,
            np.concatenate([np.zeros(nc), np.full(2 * nc, -np.inf), [ne]]),
            np.concatenate([np.zeros(nc), np.zeros(2 * nc), [ne]]),
            options=options, time_limit=time_limit, what="slice LP")
        self.options = self.model.options
        self.lam = math.nan
        self.zero = np.zeros(ne, dtype=bool)
        self._cost = np.zeros(n_col)
        self._maximize = False

    @property
    def h(self):
        """The HiGHS solver object of :attr:`model` (for bases set from outside)."""
        return self.model.h

    @property
    def n_solves(self) -> int:
        """HiGHS runs so far, retries included."""
        return self.model.n_solves

    @property
    def last(self) -> LPSolve | None:
        """The record of the last solve (:class:`polycone.lpmodel.LPSolve`)."""
        return self.model.last

    def row_scale(self, lam: float) -> np.ndarray:
        """Per-contact divisor ``1 + lam xi_c`` of the cap rows."""
        return 1.0 + float(lam) * self.cone.net.xi

    def set_lam(self, lam: float, cost: np.ndarray | None = None,
                maximize: bool = False, keep_basis: bool = True) -> None:
        """Pass the model at ``lam`` (forced zeros fixed), warm from the last basis."""
        lam = float(lam)
        if not (lam > 0 and math.isfinite(lam)):
            raise ValueError(f"lam must be finite and > 0, got {lam!r}")
        self.lam = lam
        self.zero = self.cone.forced_zeros(lam)
        scale = np.ones(self._v0.size)
        cap = self._cap_contact >= 0
        scale[cap] = 1.0 / self.row_scale(lam)[self._cap_contact[cap]]
        if cost is not None:
            self._cost = np.asarray(cost, dtype=float).copy()
        self._maximize = bool(maximize)
        upper = np.full(self.n_col, np.inf)
        upper[:self.n_T][self.zero] = 0.0
        self.model.set_values(scale * (self._v0 + lam * self._v1), cost=self._cost,
                              col_upper=upper, maximize=self._maximize,
                              keep_basis=keep_basis)

    def set_cost(self, cost: np.ndarray) -> None:
        """New objective on the same constraints; the current basis is kept (warm)."""
        self._cost = np.asarray(cost, dtype=float).copy()
        self.model.set_costs(self._cost)

    def cold(self) -> None:
        """Forget the basis: the next :meth:`run` starts from scratch."""
        self.model.cold()

    def basis(self):
        """The current simplex basis (a ``highspy.HighsBasis``), e.g. for :meth:`restart`."""
        return self.model.basis()

    def restart(self, basis) -> None:
        """Warm start from ``basis`` with a fresh factorization and fresh edge weights.

        Passing a basis back makes HiGHS refactor it and reset its pricing weights; on
        the yarn N = 128 slice this cuts the time per primal iteration by about a third
        against continuing from the solver's own state after a cost change (measured
        75-85 against 115-155 microseconds, same iteration counts).
        """
        self.model.set_basis(basis)

    def nominated(self, basis) -> tuple[np.ndarray, np.ndarray]:
        """``(basic_T, tight_rows)`` of ``basis``: basic tension columns (bool,
        ``n_elements``) and nonbasic balance and cap rows (bool, ``3 n_contacts``)."""
        basic = self._hs.HighsBasisStatus.kBasic
        cols = np.array(basis.col_status, dtype=object)[:self.n_T] == basic
        rows = np.array(basis.row_status, dtype=object)[:3 * self.cone.n_contacts] != basic
        return cols.astype(bool), rows.astype(bool)

    def run(self, strategy: int | None = None) -> tuple[np.ndarray, int]:
        """Solve; return the column values and the simplex iteration count.

        ``strategy`` sets the simplex strategy of the first attempt (1 dual, 4 primal).
        A solve without a verdict is retried by the layer's rule (cold dual simplex,
        then interior point with crossover; :data:`polycone.lpmodel.RETRIES`). Raises
        :class:`LPError` (an :class:`polycone.lpmodel.LPInfeasible` below the
        threshold; naming the network) unless the answer is optimal.
        """
        rec = self.model.solve(
            strategy=strategy, where=f" at lam = {self.lam!r}",
            note=f"; network: {self.cone.net.identity()}",
            hints={"infeasible": " (the cone is {0} here: lam below the sample's "
                                 "threshold?)"})
        return rec.x, rec.iterations

    def solve_checked(self, cert_rtol: float = CERT_RTOL, zero_rtol: float = ZERO_RTOL,
                      polish_rtol: float = POLISH_RTOL, max_polish: int = 3,
                      strategy: int | None = None
                      ) -> tuple[np.ndarray, np.ndarray, ConeCheck, int, int]:
        """Solve, clean and check; polish answers that fail the independent check.

        A basic solution within HiGHS's feasibility tolerance may carry tension of order
        1e-10 where the exact vertex has none; relative to the contact's own (tiny)
        tensions such seeds break the check, and contacts with ``lam xi`` near 2 amplify
        them along chains. Then the elements below ``polish_rtol * max(T)`` at the
        contacts that fail are fixed at zero and the LP re-solved (dual simplex from the
        current basis), up to ``max_polish`` times; the bounds are restored afterwards.
        If a polished LP fails, the unpolished answer is returned with its failed check
        (the caller raises or counts it).

        Returns
        -------
        x, T, check, iterations, polish_rounds
            Raw column values, tensions at ``<T> = 1`` (cleaned), their
            :meth:`Cone.check` at ``self.lam``, simplex iterations (all rounds), rounds.
        """
        x, iters = self.run(strategy)
        fixed = self.zero.copy()
        rounds = 0
        try:
            while True:
                T = self._normalized(x, zero_rtol)
                chk = self.cone.check(T, self.lam, cert_rtol, exact_scope=self.exact_scope)
                if chk.ok or rounds >= max_polish:
                    return x, T, chk, iters, rounds
                # only elements at the contacts that fail, and only near-zero ones
                at_bad = self.cone.elements_at(self._failing_contacts(T, cert_rtol))
                xT = x[:self.n_T]
                small = at_bad & (xT < polish_rtol * float(np.max(xT))) & ~fixed
                if not np.any(small):
                    return x, T, chk, iters, rounds
                fixed |= small
                idx = np.flatnonzero(small).astype(np.int32)
                self.model.set_col_bounds(idx, 0.0, 0.0)
                rounds += 1
                try:
                    x_new, it = self.run(strategy=1)
                except LPError:
                    # the near-zero tensions were needed (or HiGHS gave up): keep the
                    # unpolished answer; its failed check is reported, never hidden
                    return x, T, chk, iters, rounds
                x, iters = x_new, iters + it
        finally:
            extra = np.flatnonzero(fixed & ~self.zero).astype(np.int32)
            self.model.set_col_bounds(extra, 0.0, np.inf)

    def _normalized(self, x: np.ndarray, zero_rtol: float) -> np.ndarray:
        T = self.tensions(x, zero_rtol)
        return T / T.mean() if T.mean() > 0 else T

    def _failing_contacts(self, T: np.ndarray, rtol: float) -> np.ndarray:
        """Contacts whose balance or cap residual exceeds rtol (:meth:`Cone.failing_contacts`,
        the rule :class:`polycone.StrengthLP` polishes by too)."""
        return self.cone.failing_contacts(T, self.lam, rtol)

    def tensions(self, x: np.ndarray, zero_rtol: float = ZERO_RTOL) -> np.ndarray:
        """The tension part of ``x``, cleaned: forced zeros and round-off set to 0."""
        T = np.array(x[:self.n_T], dtype=float)
        T[self.zero] = 0.0
        T[T < zero_rtol * max(float(np.max(T)), 0.0)] = 0.0
        return T


def as_net(net: ContactNetwork) -> ContactNetwork:
    """``net`` itself, or a TypeError naming what was passed instead."""
    if not isinstance(net, ContactNetwork):
        raise TypeError(f"net must be a ContactNetwork or Cone, got {type(net).__name__}")
    return net
