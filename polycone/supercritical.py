"""Supercritical states of the tension cone by LP: max slack and random extreme rays.

Above a sample's threshold the cone at ``lam`` holds many tension states; this module
picks two kinds of them (paper Fig. 5, docs/model.md section 8), both on the slice
``P(lam) = cone(lam) ∩ {sum T = n_elements}`` (``<T> = 1``):

* **max slack** (:func:`max_slack`, :class:`MaxSlackLP`): the LP

      max sum_c S_c   s.t.   E T = 0,   S_c <= lam M_c T -+ D_c T,   S >= 0,
                             sum T = n_elements,   T >= 0 (0 on forced zeros),

  one slack column per contact; at the optimum ``S_c = lam xi_c T_m,c - |D_c T|``, and
  ``S >= 0`` is what enforces the caps;
* **random extreme rays** (:func:`random_edges`): optimal vertices of ``P(lam)`` under
  random linear objectives ``min c . T``. A vertex of the slice of a pointed cone is a
  point on one of its extreme rays, and every extreme ray meets the slice in a vertex.

Which rays are drawn
--------------------
Each draw minimizes ``c . T`` over ``P`` for i.i.d. costs ``c``. Ray ``r`` (meeting the
slice at ``v_r = n_elements r / sum(r)``) is drawn exactly when ``c . v_r < c . v_s`` for
every other ray ``s``, i.e. when ``-c`` lies in the normal cone ``N_r`` of ``P`` at
``v_r`` (taken in the full cost space ``R^n_elements``: it contains the directions
normal to the cone's span). So each ray is drawn with probability equal to the measure
of ``-N_r`` under the cost law; ties have probability 0. The named laws
(``objective=``):

* ``'gaussian'``: i.i.d. ``N(0, 1)`` costs, an isotropic direction. Ray ``r`` has
  probability equal to the *solid angle* of its normal cone (as a fraction of the unit
  sphere of cost directions). That is **not** the uniform distribution over rays:
  sharp vertices, whose normal cones are wide, are favoured; in a thin polytope near
  criticality the few vertices at its far ends take most of the mass.
* ``'exponential'``: i.i.d. ``Exp(1)`` costs, all positive. Since ``c / sum(c)`` is then
  uniform on the probability simplex ``Delta`` of cost vectors and the optimal ray does
  not change when ``c`` is scaled, ray ``r`` has probability
  ``vol({c in Delta : c . v_r / n_el < c . v_s / n_el for all s}) / vol(Delta)``: the
  share of the simplex whose mean cost weighted by the ray's tension profile,
  ``c . r / sum(r)``, is smallest at ``r``. Dirichlet(1, ..., 1) costs are that same
  law (the scale drops out), so it has no name of its own. With positive costs the LP
  prefers rays whose tension sits on few, cheap elements and avoids elements whose
  costs are large; a ray spread evenly over many elements has ``c . r / sum(r)`` close
  to the mean cost 1 (law of large numbers) and rarely wins. Gaussian costs can be
  negative, so they also reward tension *on* elements with negative cost: the two laws
  weight the same rays differently (compare them with ``EdgeSample.record()['objective']``).

A callable ``objective(rng, n_elements) -> costs`` sets any other law (its name is
recorded as the callable's ``__name__``). The paper's "random edge" is not pinned down
further.

Numerics
--------
* Rows are scaled: cap rows of contact ``c`` are divided by ``1 + lam xi_c`` and its
  slack column multiplied by the same factor (``u_c = S_c / (1 + lam xi_c)``), so that
  every matrix entry is at most 1 in magnitude from ``lam xi ~ 1e-3`` (near threshold at
  ``N = 4000``) to ``lam xi ~ 1e4`` (``epsilon = 1e6``); the objective is divided by its
  largest coefficient.
* HiGHS tolerances (primal and dual feasibility ``1e-10``, on the scaled rows where
  tensions are ``O(1)``) are chosen below the independent check's ``1e-9`` (relative to
  each contact's largest tension, :meth:`Cone.check`), which every returned state must
  pass; presolve is off so that bases carry over between solves.
* Elements that every cone member has at zero (:meth:`Cone.forced_zeros`) are fixed to
  zero, and returned tensions below ``zero_rtol * max(T)`` are set to zero: a solver
  tolerance would otherwise seed spurious tension that contacts with ``lam xi`` near 2
  amplify.
* Extremality of each ray is checked independently of the solver's claims, once per
  distinct ray (:class:`_Rays`). ``T`` spans an extreme ray iff the constraints active at
  ``T`` (balance, caps with residual at most ``active_rtol`` times the contact's largest
  tension, and ``T_j = 0`` off the support) have rank ``n_support - 1`` on the support.
  Rank ``<= n_support - 1`` holds because ``T != 0`` satisfies them; the test proves
  ``>=``. Default (``rank_test='basis'``), a sparse certificate: the optimal simplex basis
  *nominates* a square set of rows (its nonbasic rows) and columns (its basic columns
  minus ``argmax T``); the verifier rebuilds that matrix from the cone's own ``E``,
  ``D``, ``M`` at ``lam`` (cap rows scaled as in the LP), checks that every nominated cap
  is active at ``T`` and that every element outside the nominated columns is zero, and
  factors it (SuperLU): it must be nonsingular with estimated 1-norm condition number
  (Hager-Higham ``onenormest``) below ``1 / rank_rtol``. A nonsingular square block of
  active rows proves rank ``>= n_support - 1``. About 5 ms at ``yarn(128)`` against
  0.4-0.8 s for the dense SVD. A ray whose certificate fails (a stale basis, a bad
  conditioning, a point that is not a vertex) goes to the dense test
  (:func:`edge_rank`: singular values below ``rank_rtol * sigma_max`` count as zero),
  which decides; ``rank_test='svd'`` runs the dense test on every ray. Rays that fail
  are counted (``EdgeSample.n_failed``), never averaged in.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ._highs import new_highs
from .cone import CERT_RTOL, Cone, ConeCheck, tension_cone
from .lp import LPError
from .networks import ContactNetwork

__all__ = [
    "EdgeSample",
    "MaxSlackLP",
    "MaxSlackResult",
    "OBJECTIVES",
    "SliceLP",
    "edge_rank",
    "max_slack",
    "random_edges",
    "slack_bound",
]

#: Returned tensions below this fraction of ``max(T)`` are solver round-off, set to 0.
ZERO_RTOL = 1e-9
#: Free tensions below this fraction of ``max(T)`` are fixed at zero when polishing an
#: answer that fails the independent check (:meth:`SliceLP.solve_checked`).
POLISH_RTOL = 1e-8
#: A cap counts as active when its residual is below this fraction of the contact's
#: largest tension (well above the solver's 1e-10, well below any real slack).
ACTIVE_RTOL = 1e-8
#: Singular values of the active constraints below this fraction of the largest count
#: as zero in the extremality test.
RANK_RTOL = 1e-7

Objective = Callable[[np.random.Generator, int], np.ndarray]


def _default_options() -> dict:
    return {
        "output_flag": False,
        "presolve": "off",  # keeps bases valid between solves (warm starts)
        "primal_feasibility_tolerance": 1e-10,
        "dual_feasibility_tolerance": 1e-10,
        "simplex_strategy": 1,  # dual simplex for cold solves
    }


# ---------------------------------------------------------------------------------------
# The slice polytope in one highspy model
# ---------------------------------------------------------------------------------------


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
        HiGHS options overriding the defaults (feasibility tolerances 1e-10, presolve
        off, dual simplex).
    time_limit : float, optional
        Seconds per solve; hitting it raises :class:`LPError`.
    """

    def __init__(self, cone: Cone, with_slack: bool = False, options: dict | None = None,
                 time_limit: float | None = None) -> None:
        import highspy  # deferred: keeps `import polycone` light

        self._hs = highspy
        self.cone = cone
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
        self._row_lower = np.concatenate([np.zeros(nc), np.full(2 * nc, -np.inf), [ne]])
        self._row_upper = np.concatenate([np.zeros(nc), np.zeros(2 * nc), [ne]])
        self.h = new_highs()
        opts = _default_options()
        opts.update(options or {})
        if time_limit is not None:
            opts["time_limit"] = float(time_limit)
        self.options = opts
        for k, val in opts.items():
            self.h.setOptionValue(k, val)
        self.lam = math.nan
        self.zero = np.zeros(ne, dtype=bool)
        self._cost = np.zeros(n_col)
        self._maximize = False
        self.n_solves = 0

    def row_scale(self, lam: float) -> np.ndarray:
        """Per-contact divisor ``1 + lam xi_c`` of the cap rows."""
        return 1.0 + float(lam) * self.cone.net.xi

    def set_lam(self, lam: float, cost: np.ndarray | None = None,
                maximize: bool = False, keep_basis: bool = True) -> None:
        """Pass the model at ``lam`` (forced zeros fixed), warm from the last basis."""
        hs = self._hs
        lam = float(lam)
        if not (lam > 0 and math.isfinite(lam)):
            raise ValueError(f"lam must be finite and > 0, got {lam!r}")
        basis = self.h.getBasis() if keep_basis and self.n_solves else None
        self.lam = lam
        self.zero = self.cone.forced_zeros(lam)
        scale = np.ones(self._v0.size)
        cap = self._cap_contact >= 0
        scale[cap] = 1.0 / self.row_scale(lam)[self._cap_contact[cap]]
        if cost is not None:
            self._cost = np.asarray(cost, dtype=float).copy()
        self._maximize = bool(maximize)
        lp = hs.HighsLp()
        lp.num_col_, lp.num_row_ = self.n_col, self.n_row
        lp.col_cost_ = self._cost
        upper = np.full(self.n_col, np.inf)
        upper[:self.n_T][self.zero] = 0.0
        lp.col_lower_ = np.zeros(self.n_col)
        lp.col_upper_ = upper
        lp.row_lower_ = self._row_lower
        lp.row_upper_ = self._row_upper
        lp.sense_ = hs.ObjSense.kMaximize if self._maximize else hs.ObjSense.kMinimize
        lp.a_matrix_.format_ = hs.MatrixFormat.kColwise
        lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = self.n_col, self.n_row
        lp.a_matrix_.start_ = self._start
        lp.a_matrix_.index_ = self._index
        lp.a_matrix_.value_ = scale * (self._v0 + lam * self._v1)
        self.h.passModel(lp)
        if basis is not None and basis.valid:
            self.h.setBasis(basis)

    def set_cost(self, cost: np.ndarray) -> None:
        """New objective on the same constraints; the current basis is kept (warm)."""
        cost = np.asarray(cost, dtype=float)
        self._cost = cost.copy()
        self.h.changeColsCost(self.n_col, np.arange(self.n_col, dtype=np.int32), cost)

    def cold(self) -> None:
        """Forget the basis: the next :meth:`run` starts from scratch."""
        self.h.clearSolver()

    def basis(self):
        """The current simplex basis (a ``highspy.HighsBasis``), e.g. for :meth:`restart`."""
        return self.h.getBasis()

    def restart(self, basis) -> None:
        """Warm start from ``basis`` with a fresh factorization and fresh edge weights.

        Passing a basis back makes HiGHS refactor it and reset its pricing weights; on
        the yarn N = 128 slice this cuts the time per primal iteration by about a third
        against continuing from the solver's own state after a cost change (measured
        75-85 against 115-155 microseconds, same iteration counts).
        """
        self.h.setBasis(basis)

    def nominated(self, basis) -> tuple[np.ndarray, np.ndarray]:
        """``(basic_T, tight_rows)`` of ``basis``: basic tension columns (bool,
        ``n_elements``) and nonbasic balance and cap rows (bool, ``3 n_contacts``)."""
        basic = self._hs.HighsBasisStatus.kBasic
        cols = np.array(basis.col_status, dtype=object)[:self.n_T] == basic
        rows = np.array(basis.row_status, dtype=object)[:3 * self.cone.n_contacts] != basic
        return cols.astype(bool), rows.astype(bool)

    def run(self, strategy: int | None = None) -> tuple[np.ndarray, int]:
        """Solve; return the column values and the simplex iteration count.

        ``strategy`` overrides the simplex strategy for this run (1 dual, 4 primal).
        Raises :class:`LPError` (naming the network) unless HiGHS reports optimal.
        """
        hs = self._hs
        if strategy is not None:
            self.h.setOptionValue("simplex_strategy", int(strategy))
        status = self.h.run()
        self.n_solves += 1
        st = self.h.getModelStatus()
        if status != hs.HighsStatus.kOk or st != hs.HighsModelStatus.kOptimal:
            # a warm basis HiGHS could not use: one cold retry before giving up
            self.h.clearSolver()
            self.h.setOptionValue("simplex_strategy", 1)
            self.h.run()
            self.n_solves += 1
            st = self.h.getModelStatus()
        if strategy is not None:
            self.h.setOptionValue("simplex_strategy", self.options["simplex_strategy"])
        if st != hs.HighsModelStatus.kOptimal:
            what = self.h.modelStatusToString(st)
            hint = (" (the cone is {0} here: lam below the sample's threshold?)"
                    if st == hs.HighsModelStatus.kInfeasible else "")
            raise LPError(f"HiGHS returned '{what}' at lam = {self.lam!r}{hint}; "
                          f"network: {self.cone.net.identity()}")
        x = np.asarray(self.h.getSolution().col_value)
        return x, int(self.h.getInfo().simplex_iteration_count)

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
                chk = self.cone.check(T, self.lam, cert_rtol)
                if chk.ok or rounds >= max_polish:
                    return x, T, chk, iters, rounds
                # only elements at the contacts that fail, and only near-zero ones
                c = self.cone
                bad = self._failing_contacts(T, cert_rtol)
                at_bad = np.zeros(self.n_T, dtype=bool)
                for arr in (c._a0, c._a0 + 1, c._b0, c._b0 + 1):
                    at_bad[arr[bad]] = True
                xT = x[:self.n_T]
                small = at_bad & (xT < polish_rtol * float(np.max(xT))) & ~fixed
                if not np.any(small):
                    return x, T, chk, iters, rounds
                fixed |= small
                idx = np.flatnonzero(small).astype(np.int32)
                self.h.changeColsBounds(idx.size, idx, np.zeros(idx.size), np.zeros(idx.size))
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
            if extra.size:
                self.h.changeColsBounds(extra.size, extra, np.zeros(extra.size),
                                        np.full(extra.size, np.inf))

    def _normalized(self, x: np.ndarray, zero_rtol: float) -> np.ndarray:
        T = self.tensions(x, zero_rtol)
        return T / T.mean() if T.mean() > 0 else T

    def _failing_contacts(self, T: np.ndarray, rtol: float) -> np.ndarray:
        """Contacts whose balance or cap residual (as in :meth:`Cone.check`) exceeds rtol."""
        c = self.cone
        local = np.maximum.reduce([T[c._a0], T[c._a0 + 1], T[c._b0], T[c._b0 + 1]])
        local = np.where(local > 0, local, max(float(np.max(T)), 1e-300))
        bal = np.abs(c.E @ T) / local
        cap = (np.abs(c.D @ T) - self.lam * (c.M @ T)) / local
        return (bal > rtol) | (cap > rtol)

    def tensions(self, x: np.ndarray, zero_rtol: float = ZERO_RTOL) -> np.ndarray:
        """The tension part of ``x``, cleaned: forced zeros and round-off set to 0."""
        T = np.array(x[:self.n_T], dtype=float)
        T[self.zero] = 0.0
        T[T < zero_rtol * max(float(np.max(T)), 0.0)] = 0.0
        return T


# ---------------------------------------------------------------------------------------
# Max slack
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MaxSlackResult:
    """Outcome of :func:`max_slack`.

    Attributes
    ----------
    lam : float
        Mean transfer coefficient of the cone.
    T : ndarray
        The max-slack tensions, normalized to ``<T> = 1``.
    S : ndarray
        Per-contact slack ``S_c`` of ``T`` (recomputed from ``T``, not the LP's columns).
    slack : float
        ``N<S>/<T>`` of ``T`` (:meth:`Cone.order_parameter`).
    lp_slack : float
        The same from the LP objective; ``|lp_slack - slack|`` measures solver error.
    bound : float
        :func:`slack_bound` at ``lam``, an upper bound on ``slack``.
    status : str
        HiGHS model status (always ``'Optimal'``: anything else raises).
    check : ConeCheck
        Independent residuals of ``T`` against the cone at ``lam``.
    mean_error : float
        ``|<T> - 1|`` of the LP's tensions (before cleaning and renormalization).
    iterations : int
        Simplex iterations of this solve.
    polish_rounds : int
        Re-solves with near-zero tensions fixed at 0 (:meth:`SliceLP.solve_checked`).
    seconds : float
        Wall time of this solve.
    network : str
        ``net.identity()``.
    """

    lam: float
    T: np.ndarray
    S: np.ndarray
    slack: float
    lp_slack: float
    bound: float
    status: str
    check: ConeCheck
    mean_error: float
    iterations: int
    polish_rounds: int
    seconds: float
    network: str

    @property
    def max_residual(self) -> float:
        return self.check.max_residual

    def record(self) -> dict:
        """A flat record in the shared vocabulary: ``order_parameter`` (``N<S>/<T>``, an LP
        value, so ``order_parameter_se`` is 0), ``lam``, ``seconds``, plus own fields."""
        return {"order_parameter": self.slack, "order_parameter_se": 0.0, "lam": self.lam,
                "lp_order_parameter": self.lp_slack, "bound": self.bound,
                "max_residual": self.max_residual, "mean_error": self.mean_error,
                "iterations": self.iterations, "polish_rounds": self.polish_rounds,
                "seconds": self.seconds, "network": self.network}


def slack_bound(cone: Cone, lam: float) -> float:
    """Upper bound on ``N<S>/<T>`` over the cone at ``lam``, from ``S_c <= lam xi_c T_m,c``.

    ``N<S>/<T> <= N lam n_el max_j w_j / (2 n_c)`` with ``w_j`` the column sum of ``M``
    over elements not forced to zero: all tension piled on the element whose fiber is
    over-wrapped at the most (largest ``xi``) contacts. For the self-coupled fiber with
    ``sigma = 0`` and an element over-wrapped at both its contacts this is
    ``lam (N + 1) = 2 Lambda (N + 1) / N``, twice the mean-field asymptote ``Lambda``.
    """
    free = ~cone.forced_zeros(lam)
    if not np.any(free):
        return 0.0
    w = np.asarray(cone.M.sum(axis=0)).ravel()[free]
    return float(cone.net.N_mean * lam * cone.n_elements * w.max() / (2 * cone.n_contacts))


class MaxSlackLP:
    """The max-slack LP of one network, re-solved warm at each ``lam`` (a sweep).

    Parameters
    ----------
    net : ContactNetwork or Cone
    cert_rtol : float
        Tolerance of the independent check of each answer (default ``CERT_RTOL = 1e-9``,
        relative to each contact's largest tension).
    zero_rtol : float
        Returned tensions below ``zero_rtol * max(T)`` are set to 0 (default 1e-9).
    polish_rtol, max_polish : float, int
        Polishing of answers that fail the check (defaults 1e-8, 3 rounds; see
        :meth:`SliceLP.solve_checked`).
    options : dict, optional
        HiGHS options (see :class:`SliceLP`).
    time_limit : float, optional
        Seconds per solve.
    """

    def __init__(self, net: ContactNetwork | Cone, cert_rtol: float = CERT_RTOL,
                 zero_rtol: float = ZERO_RTOL, polish_rtol: float = POLISH_RTOL,
                 max_polish: int = 3, options: dict | None = None,
                 time_limit: float | None = None) -> None:
        self.cone = net if isinstance(net, Cone) else tension_cone(_as_net(net))
        self.cert_rtol = float(cert_rtol)
        self.zero_rtol = float(zero_rtol)
        self.polish_rtol = float(polish_rtol)
        self.max_polish = int(max_polish)
        self.lp = SliceLP(self.cone, with_slack=True, options=options, time_limit=time_limit)

    def solve(self, lam: float, warm: bool = True, strict: bool = True) -> MaxSlackResult:
        """Max-slack state at ``lam``; warm from the previous ``lam``'s basis if ``warm``.

        Raises
        ------
        LPError
            HiGHS did not report optimal (e.g. ``lam`` below the threshold), or
            (``strict``) the returned tensions fail the independent check; the message
            names the network.
        """
        t0 = time.perf_counter()
        cone, lp = self.cone, self.lp
        nc, ne = cone.n_contacts, cone.n_elements
        scale = lp.row_scale(lam)
        cost = np.zeros(lp.n_col)
        cost[ne:] = scale / scale.max()
        lp.set_lam(lam, cost=cost, maximize=True, keep_basis=warm)
        if not warm:
            lp.cold()
        x, T, chk, iters, rounds = lp.solve_checked(self.cert_rtol, self.zero_rtol,
                                                    self.polish_rtol, self.max_polish)
        mean_err = abs(float(np.sum(x[:ne])) / ne - 1.0)
        if not T.mean() > 0:
            raise LPError(f"max slack LP returned T = 0 at lam = {lam!r}; "
                          f"network: {cone.net.identity()}")
        if strict and not chk.ok:
            raise LPError(
                f"max slack tensions fail the independent check at lam = {lam!r} "
                f"(rtol {self.cert_rtol:g}): {chk.worst}; network: {cone.net.identity()}")
        S_lp = float(np.sum(x[ne:] * scale))
        return MaxSlackResult(
            lam=float(lam), T=T, S=cone.slack(T, lam), slack=cone.order_parameter(T, lam),
            lp_slack=cone.net.N_mean * S_lp / (2 * nc), bound=slack_bound(cone, lam),
            status="Optimal", check=chk, mean_error=mean_err, iterations=iters,
            polish_rounds=rounds, seconds=time.perf_counter() - t0, network=cone.net.identity(),
        )

    def sweep(self, lams: Sequence[float], warm: bool = False,
              strict: bool = True) -> list[MaxSlackResult]:
        """Solve at each ``lam`` in turn (``warm``: from the previous ``lam``'s basis).

        Warm starts pay between close ``lam`` (measured at N = 2000: 11 iterations from
        epsilon 1e-6 to 1e-4 against 4200 cold) but not across decades at large epsilon
        (the basis is then neither primal nor dual feasible; the decade sweep 1e-6..1e6
        took 6.5 s warm and 3.9 s cold), hence the default.
        """
        return [self.solve(lam, warm=warm, strict=strict) for lam in lams]


def max_slack(net: ContactNetwork, lam: float, cert_rtol: float = CERT_RTOL,
              zero_rtol: float = ZERO_RTOL, polish_rtol: float = POLISH_RTOL,
              max_polish: int = 3, options: dict | None = None,
              time_limit: float | None = None, strict: bool = True) -> MaxSlackResult:
    """The state of maximal total slack ``sum_c S_c`` in the cone at ``lam``, ``<T> = 1``.

    Parameters
    ----------
    net : ContactNetwork
    lam : float
        Mean transfer coefficient; must be above the network's threshold (else the
        cone is {0} and :class:`LPError` is raised). Tested from ``lam = (1 + 1e-6)
        lam_c`` to ``(1 + 1e6) lam_c``.
    cert_rtol, zero_rtol, polish_rtol, max_polish, options, time_limit, strict
        See :class:`MaxSlackLP` and :meth:`MaxSlackLP.solve`.

    Returns
    -------
    MaxSlackResult
    """
    return MaxSlackLP(net, cert_rtol, zero_rtol, polish_rtol, max_polish, options,
                      time_limit).solve(
        lam, warm=False, strict=strict)


# ---------------------------------------------------------------------------------------
# Random extreme rays
# ---------------------------------------------------------------------------------------


def _active(cone: Cone, T: np.ndarray, lam: float, zero_rtol: float,
            active_rtol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, bytes]:
    """Support of ``T``, its active ``+`` and ``-`` caps, and their signature."""
    supp = T > zero_rtol * float(np.max(T))
    a0, b0 = cone._a0, cone._b0
    local = np.maximum.reduce([T[a0], T[a0 + 1], T[b0], T[b0 + 1]])
    dT, mT = cone.D @ T, lam * (cone.M @ T)
    act_p = mT - dT <= active_rtol * local
    act_m = mT + dT <= active_rtol * local
    sig = np.packbits(np.concatenate([supp, act_p, act_m])).tobytes()
    return supp, act_p, act_m, sig


def _rank(cone: Cone, lam: float, supp: np.ndarray, act_p: np.ndarray, act_m: np.ndarray,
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


def _scaled_rows(cone: Cone, lam: float) -> sp.csr_matrix:
    """Balance rows, then ``+`` and ``-`` cap rows divided by ``1 + lam xi_c`` (as in
    :class:`SliceLP`): ``(3 n_contacts, n_elements)``, rebuilt from the cone's matrices."""
    r = sp.diags(1.0 / (1.0 + lam * cone.net.xi))
    return sp.vstack([cone.E, r @ (cone.D - lam * cone.M), r @ (-cone.D - lam * cone.M)],
                     format="csr")


def _certify(rows_all: sp.csr_matrix, T: np.ndarray, supp: np.ndarray, act_p: np.ndarray,
             act_m: np.ndarray, basic: np.ndarray, tight: np.ndarray, rank_rtol: float) -> bool:
    """True when the nominated square block proves rank ``>= n_support - 1`` (module
    docstring, Numerics): nominated caps active at ``T``, ``T`` zero off the nominated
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
    """
    T = np.asarray(T, dtype=float)
    lam = float(lam)
    supp, act_p, act_m, sig = _active(cone, T, lam, zero_rtol, active_rtol)
    return _rank(cone, lam, supp, act_p, act_m, rank_rtol), int(supp.sum()), sig


@dataclass(frozen=True)
class EdgeSample:
    """Outcome of :func:`random_edges`: ``n`` draws of extreme rays at one ``lam``.

    Attributes
    ----------
    lam : float
    slack : ndarray, (n,)
        ``N<S>/<T>`` of each draw's ray.
    ray : ndarray of int, (n,)
        Index of each draw's distinct ray (0..n_distinct-1, in order of first draw);
        -1 where HiGHS failed on that draw's objective (counted in ``n_failed``).
    extreme : ndarray of bool, (n,)
        The draw's ray passed the extremality test and the cone check.
    residual : ndarray, (n,)
        Largest residual of the draw's tensions against the cone (:meth:`Cone.check`).
    iterations : ndarray of int, (n,)
        Simplex iterations of each draw.
    support : ndarray of int, (n,)
        Number of elements with tension on the draw's ray.
    solve_time : ndarray, (n,)
        HiGHS wall seconds of each draw (polishing and basis read-out included; the
        extremality test is in ``verify_time``).
    mean_error : ndarray, (n,)
        ``|<T> - 1|`` of each draw's LP tensions before cleaning and renormalization.
    tensions : ndarray or None, (n_distinct, n_elements)
        The distinct rays at ``<T> = 1`` (float32 to save memory), if kept.
    seconds : float
        Wall time, extremality tests included; ``solve_seconds`` is HiGHS alone.
    warm : bool
        Each draw was warm-started from the previous basis.
    objective : str
        Name of the cost law (``'gaussian'``, ``'exponential'`` or a callable's name;
        which distribution over rays each gives: module docstring).
    network : str
    verify_time : ndarray or None, (n,)
        Wall seconds of each draw's cone check and extremality test.
    rank_test : str
        ``'basis'`` (certificate, dense fallback) or ``'svd'`` (dense on every ray).
    n_dense_rank : int
        Distinct rays decided by the dense SVD test (with ``'basis'``: those whose
        certificate failed).
    """

    lam: float
    slack: np.ndarray
    ray: np.ndarray
    extreme: np.ndarray
    residual: np.ndarray
    iterations: np.ndarray
    support: np.ndarray
    solve_time: np.ndarray
    mean_error: np.ndarray
    tensions: np.ndarray | None
    seconds: float
    solve_seconds: float
    warm: bool
    objective: str
    network: str
    verify_time: np.ndarray | None = None
    rank_test: str = "basis"
    n_dense_rank: int = 0

    @property
    def n(self) -> int:
        return int(self.slack.size)

    @property
    def n_failed(self) -> int:
        """Draws whose ray failed the extremality test or the cone check."""
        return int(np.sum(~self.extreme))

    @property
    def n_distinct(self) -> int:
        return int(self.ray.max()) + 1 if self.ray.size else 0

    @property
    def mean(self) -> float:
        """Mean ``N<S>/<T>`` over the draws that passed (each draw counts, repeats too)."""
        ok = self.slack[self.extreme]
        return float(ok.mean()) if ok.size else math.nan

    @property
    def se(self) -> float:
        """Standard error of :attr:`mean` (draws are independent given the sample)."""
        ok = self.slack[self.extreme]
        return float(ok.std(ddof=1) / math.sqrt(ok.size)) if ok.size > 1 else math.nan

    @property
    def rays_per_second(self) -> float:
        return self.n / self.seconds if self.seconds > 0 else math.inf

    def record(self) -> dict:
        """A flat record in the shared vocabulary: ``order_parameter`` (the mean over the
        verified draws) with ``order_parameter_se``, ``n_edges`` (verified draws),
        ``lam``, ``seconds``, plus own fields (``objective``: the cost law's name)."""
        return {"order_parameter": self.mean, "order_parameter_se": self.se,
                "n_edges": int(np.sum(self.extreme)), "n_failed": self.n_failed,
                "n_distinct": self.n_distinct, "lam": self.lam, "objective": self.objective,
                "warm": self.warm, "rank_test": self.rank_test,
                "n_dense_rank": self.n_dense_rank, "solve_seconds": self.solve_seconds,
                "seconds": self.seconds, "network": self.network}


def _gaussian(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.standard_normal(n)


def _exponential(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.standard_exponential(n)


#: The named cost laws of :func:`random_edges` (module docstring: the ray distributions).
OBJECTIVES: dict[str, Objective] = {"gaussian": _gaussian, "exponential": _exponential}
RANK_TESTS = ("basis", "svd")


def random_edges(
    net: ContactNetwork | Cone,
    lam: float,
    n: int,
    seed: int | np.random.SeedSequence | np.random.Generator | None = None,
    objective: str | Objective = "gaussian",
    warm: bool = True,
    keep_tensions: bool = True,
    verify: bool = True,
    cert_rtol: float = CERT_RTOL,
    zero_rtol: float = ZERO_RTOL,
    polish_rtol: float = POLISH_RTOL,
    active_rtol: float = ACTIVE_RTOL,
    rank_rtol: float = RANK_RTOL,
    options: dict | None = None,
    time_limit: float | None = None,
    rank_test: str = "basis",
) -> EdgeSample:
    """Draw ``n`` extreme rays of the cone at ``lam`` as optimal vertices of its slice.

    Each draw minimizes ``c . T`` over ``cone(lam) ∩ {sum T = n_elements}`` for a fresh
    random ``c`` (i.i.d. over draws); with ``warm`` the primal simplex restarts from the
    previous optimal basis (still primal feasible; refactored, :meth:`SliceLP.restart`),
    otherwise each draw is solved cold by the dual simplex. Warm starts pay near
    criticality, where successive vertices are close (measured, ``studies/bench_edges.py``:
    4-13x at ``epsilon = 0.01``), and can lose far above it (0.26x on the self-coupled
    N = 500 at ``epsilon = 100``). Ray ``r`` is drawn with probability equal to the
    cost law's measure of the set of ``c`` for which ``c . r / sum(r)`` is smallest at
    ``r`` (its normal cone): module docstring, "Which rays are drawn".

    Parameters
    ----------
    net : ContactNetwork or Cone
    lam : float
        Above the network's threshold.
    n : int
        Number of draws.
    seed : int, SeedSequence or Generator, optional
    objective : 'gaussian', 'exponential' or callable
        The cost law. ``'gaussian'``: i.i.d. N(0, 1) costs (rays drawn with the solid
        angle of their normal cones). ``'exponential'``: i.i.d. Exp(1) costs (rays drawn
        with the uniform-simplex measure of their normal cones; Dirichlet(1) costs give
        the same law). A callable ``objective(rng, n_elements) -> costs`` sets another.
    warm : bool
        Warm starts (default) or cold solves (for benchmarks).
    keep_tensions : bool
        Keep each distinct ray's tensions (float32) in the result.
    verify : bool
        Run the extremality test on each distinct ray (``rank_test``). If False every
        draw passing the cone check is counted extreme.
    cert_rtol : float
        Tolerance of the cone check (default 1e-9, per contact).
    zero_rtol, active_rtol, rank_rtol : float
        Tolerances of the extremality test (defaults 1e-9, 1e-8, 1e-7; see
        :func:`edge_rank`; with ``'basis'`` the certificate's condition-number bound is
        ``1 / rank_rtol``).
    polish_rtol : float
        Near-zero level for polishing draws that fail the check (default 1e-8; see
        :meth:`SliceLP.solve_checked`).
    options : dict, optional
        HiGHS options (see :class:`SliceLP`).
    time_limit : float, optional
        Seconds per solve.
    rank_test : 'basis' or 'svd'
        ``'basis'`` (default): sparse certificate from the optimal basis's square block of
        active rows (a few ms), the dense SVD of :func:`edge_rank` where it fails;
        ``'svd'``: the dense SVD on every distinct ray (``O(n_support^3)``: 0.4-0.8 s
        at ``yarn(128)``). Module docstring, Numerics.

    Returns
    -------
    EdgeSample
    """
    t0 = time.perf_counter()
    n = int(n)
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n!r}")
    if rank_test not in RANK_TESTS:
        raise ValueError(f"rank_test must be one of {RANK_TESTS}, got {rank_test!r}")
    draw, obj_name = _objective(objective)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    cone = net if isinstance(net, Cone) else tension_cone(_as_net(net))
    lp = SliceLP(cone, with_slack=False, options=options, time_limit=time_limit)
    lp.set_lam(lam, cost=np.zeros(cone.n_elements), keep_basis=False)
    rays = _Rays(cone, float(lam), verify, keep_tensions, zero_rtol, active_rtol, rank_rtol,
                 rank_test)
    log, basis = _DrawLog(n), None
    with _one_blas_thread():
        for i in range(n):
            c = np.asarray(draw(rng, cone.n_elements), dtype=float)
            if c.shape != (cone.n_elements,):
                raise ValueError(f"objective returned shape {c.shape}, need ({cone.n_elements},)")
            t1 = time.perf_counter()
            out = _solve_draw(lp, c, first=i == 0, basis=basis, warm=warm, cert_rtol=cert_rtol,
                              zero_rtol=zero_rtol, polish_rtol=polish_rtol)
            if out is None:
                basis = None
                log.failed(i, time.perf_counter() - t1)
                continue
            x, T, chk, iters = out
            basis = lp.basis()
            t2 = time.perf_counter()
            nominated = lp.nominated(basis) if rays.rows is not None else None
            ray, extreme, supp = rays.classify(T, nominated)
            log.store(i, seconds=t2 - t1, verify_seconds=time.perf_counter() - t2,
                      iterations=iters, ray=ray, ok=extreme and chk.ok,
                      residual=chk.max_residual, support=supp, slack=cone.order_parameter(T, lam),
                      mean_error=abs(float(np.sum(x[:cone.n_elements])) / cone.n_elements - 1))
    return log.sample(lam=float(lam), tensions=rays.tensions(), seconds=time.perf_counter() - t0,
                      warm=bool(warm), objective=obj_name, network=cone.net.identity(),
                      rank_test=rank_test, n_dense_rank=rays.n_dense)


def _objective(objective: str | Objective) -> tuple[Objective, str]:
    """The cost sampler and its name for ``random_edges``'s ``objective`` argument."""
    allowed = ", ".join(repr(k) for k in OBJECTIVES)
    if isinstance(objective, str):
        if objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {allowed} or a callable "
                             f"objective(rng, n_elements), got {objective!r}")
        return OBJECTIVES[objective], objective
    if callable(objective):
        return objective, getattr(objective, "__name__", repr(objective))
    raise TypeError(f"objective must be one of {allowed} or a callable, got {objective!r}")


def _solve_draw(lp: SliceLP, c: np.ndarray, first: bool, basis, warm: bool,
                cert_rtol: float, zero_rtol: float, polish_rtol: float):
    """One draw: ``(x, T, check, iterations)``, or None where HiGHS gave up on this
    objective (a failed draw, counted, not averaged). ``basis``: the previous draw's
    optimal basis (None after a failure: then cold). A failure on the first draw is
    the cone's own (e.g. {0} below threshold) and raises."""
    warm = warm and not first and basis is not None
    if not warm:
        lp.cold()
    elif _WARM_REFACTOR:
        lp.restart(basis)
    lp.set_cost(c)
    try:
        x, T, chk, iters, _ = lp.solve_checked(cert_rtol, zero_rtol, polish_rtol,
                                               strategy=4 if warm else 1)
    except LPError:
        if first:
            raise
        lp.cold()
        return None
    return x, T, chk, iters


#: Warm draws restart from the previous basis passed back to HiGHS (:meth:`SliceLP.restart`);
#: False continues from the solver's own state (the behaviour before; for benchmarks).
_WARM_REFACTOR = True


class _Rays:
    """The distinct rays seen so far, each tested for extremality once.

    A ray is known by its signature (support and active caps, :func:`edge_rank`); it
    is extreme when the constraints active on its support have rank
    ``n_support - 1`` (exactly: a ray on a 2-face has rank ``n_support - 2``), proven
    by the basis certificate (:func:`_certify`) or, where that fails or
    ``rank_test='svd'``, decided by the dense SVD (:func:`_rank`).
    """

    def __init__(self, cone: Cone, lam: float, verify: bool, keep: bool, zero_rtol: float,
                 active_rtol: float, rank_rtol: float, rank_test: str = "basis") -> None:
        self.cone, self.lam, self.verify, self.keep = cone, lam, verify, keep
        self.zero_rtol, self.active_rtol, self.rank_rtol = zero_rtol, active_rtol, rank_rtol
        self.rank_test = rank_test
        self.rows = _scaled_rows(cone, lam) if verify and rank_test == "basis" else None
        self.seen: dict[bytes, tuple[int, bool]] = {}
        self.kept: list[np.ndarray] = []
        self.n_dense = 0  # distinct rays that went to the dense SVD test

    def classify(self, T: np.ndarray, nominated: tuple[np.ndarray, np.ndarray] | None = None
                 ) -> tuple[int, bool, int]:
        """``(ray index, extreme, support size)`` of the draw ``T``; ``nominated`` is
        :meth:`SliceLP.nominated` of the basis that produced it (None: dense test)."""
        supp, act_p, act_m, sig = _active(self.cone, T, self.lam, self.zero_rtol,
                                          self.active_rtol)
        n_supp = int(supp.sum())
        if sig not in self.seen:  # the rank test runs once per distinct ray
            self.seen[sig] = (len(self.seen), self._extreme(T, supp, act_p, act_m, nominated))
            if self.keep:
                self.kept.append(T.astype(np.float32))
        ray, extreme = self.seen[sig]
        return ray, extreme, n_supp

    def _extreme(self, T, supp, act_p, act_m, nominated) -> bool:
        if not self.verify:
            return True
        if (self.rows is not None and nominated is not None
                and _certify(self.rows, T, supp, act_p, act_m, *nominated, self.rank_rtol)):
            return True
        self.n_dense += 1
        return _rank(self.cone, self.lam, supp, act_p, act_m, self.rank_rtol) == supp.sum() - 1

    def tensions(self) -> np.ndarray | None:
        return np.array(self.kept) if self.keep else None


class _DrawLog:
    """Per-draw arrays of :class:`EdgeSample`, filled draw by draw."""

    def __init__(self, n: int) -> None:
        self.slack, self.residual, self.times, self.merr, self.vtimes = (
            np.empty(n) for _ in range(5))
        self.ray, self.iters, self.supp = (np.empty(n, dtype=np.int64) for _ in range(3))
        self.ok = np.empty(n, dtype=bool)

    def failed(self, i: int, seconds: float) -> None:
        self.slack[i], self.ray[i], self.ok[i], self.residual[i] = np.nan, -1, False, np.inf
        self.supp[i], self.merr[i], self.iters[i], self.times[i] = 0, np.nan, -1, seconds
        self.vtimes[i] = 0.0

    def store(self, i: int, *, seconds: float, verify_seconds: float, iterations: int,
              ray: int, ok: bool, residual: float, support: int, slack: float,
              mean_error: float) -> None:
        self.times[i], self.iters[i], self.ray[i], self.ok[i] = seconds, iterations, ray, ok
        self.residual[i], self.supp[i], self.slack[i] = residual, support, slack
        self.merr[i], self.vtimes[i] = mean_error, verify_seconds

    def sample(self, **fields) -> EdgeSample:
        return EdgeSample(slack=self.slack, ray=self.ray, extreme=self.ok,
                          residual=self.residual, iterations=self.iters, support=self.supp,
                          solve_time=self.times, mean_error=self.merr,
                          solve_seconds=float(self.times.sum()), verify_time=self.vtimes,
                          **fields)


def _one_blas_thread() -> contextlib.AbstractContextManager:
    """Limit BLAS to one thread for the small dense SVDs of the extremality test: on a
    shared machine a multi-threaded LAPACK is 5-20x slower on these sizes (measured,
    400 x 320: 9 ms single-threaded, 55 ms with 2 threads under load)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # optional: only speed is at stake
        return contextlib.nullcontext()
    return threadpool_limits(1, user_api="blas")


def _as_net(net: ContactNetwork) -> ContactNetwork:
    if not isinstance(net, ContactNetwork):
        raise TypeError(f"net must be a ContactNetwork or Cone, got {type(net).__name__}")
    return net
