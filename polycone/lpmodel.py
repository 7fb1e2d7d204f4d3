"""One LP model layer: the library's HiGHS LPs are built, solved and checked here.

The slice LP (:class:`polycone.SliceLP`: max slack and random edges), the strength LP
(:class:`polycone.StrengthLP`), the polytope's depth, vertex and implicit-equality LPs
(:mod:`polycone.polytope`) and the polyhedra checks (:mod:`ensembles.chains.polyhedra`)
use it; the threshold's violation LP (:mod:`polycone.violation`) still builds its own
model.

An :class:`LPModel` is built once from sparse data (costs, column bounds, row bounds and
a CSC matrix; :meth:`LPModel.from_parts` stacks the row blocks callers build,
:meth:`LPModel.from_linprog` takes :func:`scipy.optimize.linprog`'s form) and owns:

* **options**, checked: an unknown HiGHS option or a value HiGHS refuses raises
  :class:`ValueError` naming it (:func:`polycone._highs.set_options`);
* **one set of default tolerances** (:data:`DEFAULT_OPTIONS`): primal and dual
  feasibility ``1e-10`` instead of HiGHS's ``1e-7``. Every state the library returns
  must pass :meth:`polycone.Cone.check` at ``1e-9`` relative to each contact's largest
  tension; a vertex within ``1e-7`` of feasibility would not, so the solver's tolerance
  sits below the check's (the callers scale their rows so that entries are at most 1 and
  the values ``O(1)``, where absolute and relative tolerances agree). Presolve is off:
  bases carry over between solves (warm starts), and a one-shot LP loses little. The
  polytope's chain-start LPs keep HiGHS's own (:data:`HIGHS_DEFAULTS`);
* **one retry rule** (:data:`RETRIES`): a solve that ends without a verdict (a warm basis
  HiGHS could not use, an iteration or time limit, numerical trouble, an interior-point
  run that ended unknown) is retried cold by the dual simplex, then by the interior
  point with crossover; infeasible and unbounded are verdicts once a cold simplex says
  so. Every attempt is recorded in the :class:`LPSolve`;
* **statuses in words**: an answer that is not optimal raises an :class:`LPError`
  subclass (:class:`LPInfeasible`, :class:`LPUnbounded`, :class:`LPLimitReached`,
  :class:`LPSolverFailed`) whose message says what happened, never a raw HiGHS status,
  unless the caller accepts that status (``solve(accept=...)``);
* **warm starts**: :meth:`LPModel.basis`, :meth:`LPModel.set_basis`,
  :meth:`LPModel.set_costs`, :meth:`LPModel.set_col_bounds` and
  :meth:`LPModel.set_values` (new matrix values on the same sparsity pattern) keep the
  last basis; :meth:`LPModel.cold` forgets it.

Back ends (per call, or per model): ``'highs-simplex'`` (dual simplex by default, a
vertex) and ``'highs-ipm'`` (HiGHS's interior point, with or without crossover to a
vertex). :func:`choose_backend` picks by size where a caller has measured where the
interior point pays.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from ._highs import new_highs, set_options
from .results import Result
from .thresholds import LPError

__all__ = [
    "BACKENDS",
    "DEFAULT_OPTIONS",
    "FEASIBILITY_TOL",
    "HIGHS_DEFAULTS",
    "RETRIES",
    "LPInfeasible",
    "LPLimitReached",
    "LPModel",
    "LPSolve",
    "LPSolverFailed",
    "LPUnbounded",
    "choose_backend",
]

#: Primal and dual feasibility tolerance of every LP (module docstring: below the
#: independent check's 1e-9).
FEASIBILITY_TOL = 1e-10

#: Options every model starts from; a caller's ``options`` override them.
DEFAULT_OPTIONS: dict = {
    "output_flag": False,
    "presolve": "off",  # keeps bases valid between solves (warm starts)
    "primal_feasibility_tolerance": FEASIBILITY_TOL,
    "dual_feasibility_tolerance": FEASIBILITY_TOL,
    "simplex_strategy": 1,  # dual simplex: stays warm when bounds tighten
}

#: HiGHS's own presolve and tolerances (1e-7), for LPs whose answers are starting
#: points, never returned states: the polytope's depth and vertex LPs, whose points
#: start the samplers' chains. Those draws are pinned bit for bit, and the layer's
#: 1e-10 moves the start (another optimal point of a degenerate LP, or the same one
#: to round-off).
HIGHS_DEFAULTS: dict = {"presolve": "choose", "primal_feasibility_tolerance": 1e-7,
                        "dual_feasibility_tolerance": 1e-7}

#: The back ends a solve can name.
BACKENDS = ("highs-simplex", "highs-ipm")

#: The retries after a first attempt without a verdict, in order: (name, back end,
#: simplex strategy, crossover). Cold dual simplex first: the failures seen in the
#: library's LPs are warm bases HiGHS could not use; the interior point last, for a
#: simplex that stalls.
RETRIES = (("cold dual simplex", "highs-simplex", 1, True),
           ("interior point with crossover", "highs-ipm", None, True))

# HiGHS model status name -> (the layer's status, what happened, in words)
_STATUS = {
    "kOptimal": ("optimal", "is optimal"),
    "kInfeasible": ("infeasible", "is infeasible: no point satisfies its constraints"),
    "kUnbounded": ("unbounded",
                   "is unbounded: its objective improves without limit along a ray"),
    "kUnboundedOrInfeasible": ("failed", "is infeasible or unbounded, and the solver "
                               "could not tell which"),
    "kTimeLimit": ("limit", "stopped at its time limit before an optimum (option "
                   "time_limit)"),
    "kIterationLimit": ("limit", "stopped at its iteration limit before an optimum "
                        "(options simplex_iteration_limit, ipm_iteration_limit)"),
    "kObjectiveBound": ("limit", "stopped at its objective bound (option "
                        "objective_bound)"),
    "kObjectiveTarget": ("limit", "stopped at its objective target (option "
                         "objective_target)"),
    "kMemoryLimit": ("limit", "ran out of memory"),
    "kInterrupt": ("failed", "was interrupted"),
    "kHighsInterrupt": ("failed", "was interrupted"),
}
_UNKNOWN = ("failed", "ended without an answer (numerical trouble in the solver)")
_SHORT = {"optimal": "optimal", "infeasible": "infeasible", "unbounded": "unbounded",
          "limit": "limit reached", "failed": "no verdict"}


class _StatusError(LPError):
    """An LP ended with a status its caller did not accept; ``.solve`` is the
    :class:`LPSolve` (every attempt recorded)."""

    def __init__(self, message: str, solve: LPSolve | None = None) -> None:
        super().__init__(message)
        self.solve = solve


class LPInfeasible(_StatusError):
    """An LP has no feasible point (a cold simplex's verdict).

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> from polycone.lpmodel import LPInfeasible, LPModel
    >>> A = sp.csc_array(np.array([[1.0]]))  # x >= 0 and x <= -1
    >>> try:
    ...     LPModel(np.ones(1), A, [-np.inf], [-1.0], what="toy LP").solve()
    ... except LPInfeasible as err:
    ...     print(err)
    the toy LP is infeasible: no point satisfies its constraints
    """



class LPUnbounded(_StatusError):
    """An LP whose objective improves without limit (a cold simplex's verdict).

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> from polycone.lpmodel import LPModel, LPUnbounded
    >>> A = sp.csc_array(np.array([[1.0]]))  # min -x over x >= 1
    >>> try:
    ...     LPModel(-np.ones(1), A, [1.0], [np.inf], what="toy LP").solve()
    ... except LPUnbounded as err:
    ...     print(err)
    the toy LP is unbounded: its objective improves without limit along a ray
    """


class LPLimitReached(_StatusError):
    """An LP stopped at a time, iteration or memory limit on every attempt.

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> from polycone.lpmodel import LPLimitReached, LPModel
    >>> A = sp.csc_array(np.array([[1.0, 1.0]]))
    >>> lp = LPModel(-np.ones(2), A, [-np.inf], [1.0], options={"time_limit": 0.0})
    >>> try:
    ...     lp.solve()
    ... except LPLimitReached as err:
    ...     print(str(err).split(" (attempts")[0])
    ...     for attempt in err.solve.attempts:
    ...         print(attempt)
    the LP stopped at its time limit before an optimum (option time_limit)
    dual simplex: limit reached
    cold dual simplex: limit reached
    interior point with crossover: limit reached
    """


class LPSolverFailed(_StatusError):
    """An LP the solver ended without a verdict on every attempt (numerical trouble,
    an interrupt, or infeasible-or-unbounded undecided).

    Examples
    --------
    >>> from polycone.lpmodel import LPError, LPSolverFailed
    >>> issubclass(LPSolverFailed, LPError)
    True
    """


_ERRORS = {"infeasible": LPInfeasible, "unbounded": LPUnbounded, "limit": LPLimitReached,
           "failed": LPSolverFailed}


@dataclass(frozen=True)
class LPSolve(Result):
    """The record of one :meth:`LPModel.solve`, a :class:`~polycone.results.Result`.

    Attributes
    ----------
    status : str
        ``'optimal'``, ``'infeasible'``, ``'unbounded'``, ``'limit'`` or ``'failed'``
        (of the last attempt).
    lp_objective : float
        The objective value (NaN unless optimal).
    iterations, ipm_iterations : int
        Simplex (crossover included) and interior-point iterations, all attempts.
    seconds : float
        Wall time, all attempts.
    backend : str
        The back end of the last attempt.
    attempts : tuple of str
        Each attempt, ``'<how>: <status>'``; more than one when the retry rule ran.
    x : ndarray
        Column values of the last attempt.

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> from polycone.lpmodel import LPModel
    >>> A = sp.csc_array(np.array([[1.0, 1.0]]))  # max x0 + 2 x1, x0 + x1 <= 1
    >>> s = LPModel(np.array([1.0, 2.0]), A, [-np.inf], [1.0], maximize=True).solve()
    >>> s.status, s.lp_objective, s.x.tolist(), s.n_retries
    ('optimal', 2.0, [0.0, 1.0], 0)
    """

    status: str
    lp_objective: float
    iterations: int
    ipm_iterations: int
    seconds: float
    backend: str
    attempts: tuple[str, ...]
    x: np.ndarray = field(repr=False)

    MESSAGES = {"optimal": "optimal", "infeasible": "infeasible: no feasible point",
                "unbounded": "unbounded: the objective improves without limit",
                "limit": "stopped at a time, iteration or memory limit",
                "failed": "no verdict (numerical trouble, an interrupt, or infeasible "
                          "or unbounded undecided)"}
    SUCCESS = frozenset({"optimal"})

    @property
    def n_solves(self) -> int:
        return len(self.attempts)

    @property
    def n_retries(self) -> int:
        """Attempts after the first (the retry rule's)."""
        return len(self.attempts) - 1

    def _fields(self) -> dict:
        return {"lp_objective": self.lp_objective, "iterations": self.iterations,
                "ipm_iterations": self.ipm_iterations, "backend": self.backend,
                "n_retries": self.n_retries}


def choose_backend(n_col: int, ipm_above: int | None) -> str:
    """``'highs-ipm'`` above ``ipm_above`` columns (a size the caller measured the
    interior point faster from), else ``'highs-simplex'``.

    Examples
    --------
    >>> from polycone.lpmodel import choose_backend
    >>> choose_backend(100, 1500), choose_backend(2000, 1500), choose_backend(10**6, None)
    ('highs-simplex', 'highs-ipm', 'highs-simplex')
    """
    return "highs-ipm" if ipm_above is not None and n_col > ipm_above else "highs-simplex"


def _as_vector(v, n: int, default: float, name: str) -> np.ndarray:
    """``v`` as a float vector of length ``n`` (a scalar or None broadcast)."""
    a = np.full(n, default, dtype=float) if v is None else np.asarray(v, dtype=float)
    a = np.broadcast_to(a, (n,)) if a.ndim == 0 else a
    if a.shape != (n,):
        raise ValueError(f"{name} must have length {n}, got shape {a.shape}")
    if np.any(np.isnan(a)):
        raise ValueError(f"{name} has NaN entries (first at {int(np.argmax(np.isnan(a)))})")
    return np.array(a, dtype=float)


class LPModel:
    """One LP in one HiGHS model: minimize (or maximize) ``cost @ x`` subject to
    ``row_lower <= A x <= row_upper`` and ``col_lower <= x <= col_upper`` (module
    docstring).

    Parameters
    ----------
    cost : array, shape (n_col,)
    A : sparse matrix, shape (n_row, n_col)
        Converted to CSC once; :meth:`set_values` passes new values on its pattern.
    row_lower, row_upper : array, shape (n_row,)
        ``-inf`` / ``inf`` for one-sided rows.
    col_lower, col_upper : array or float, optional
        Default ``0`` and ``inf``.
    maximize : bool
    options : dict, optional
        HiGHS options over :data:`DEFAULT_OPTIONS`; an unknown name or a refused value
        raises ValueError naming it.
    time_limit : float, optional
        Seconds per attempt (the option ``time_limit``).
    backend : str
        Default back end of :meth:`solve` (:data:`BACKENDS`).
    what : str
        The LP's name in error messages (``'max-slack LP'``).

    Examples
    --------
    Solve, tighten a bound and re-solve warm from the last basis:

    >>> import numpy as np, scipy.sparse as sp
    >>> from polycone.lpmodel import LPModel
    >>> A = sp.csc_array(np.array([[1.0, 1.0]]))  # max x0 + 2 x1, x0 + x1 <= 1
    >>> lp = LPModel(np.array([1.0, 2.0]), A, [-np.inf], [1.0], maximize=True)
    >>> lp.solve().x.tolist()
    [0.0, 1.0]
    >>> lp.set_col_bounds([1], [0.0], [0.25])
    >>> s = lp.solve()
    >>> s.x.tolist(), s.lp_objective
    ([0.75, 0.25], 1.25)
    """

    def __init__(self, cost: ArrayLike, A, row_lower: ArrayLike, row_upper: ArrayLike,
                 col_lower: ArrayLike | None = None, col_upper: ArrayLike | None = None, *,
                 maximize: bool = False, options: dict | None = None,
                 time_limit: float | None = None, backend: str | None = None,
                 what: str = "LP") -> None:
        import highspy  # deferred: keeps `import polycone` light

        self._hs = highspy
        A = sp.csc_array(A, dtype=float)
        if not A.has_sorted_indices:
            A = A.sorted_indices()
        self.n_row, self.n_col = A.shape
        self.what = str(what)
        self._start = A.indptr.astype(np.int32)
        self._index = A.indices.astype(np.int32)
        self._value = np.asarray(A.data, dtype=float)
        self._cost = _as_vector(cost, self.n_col, 0.0, "cost")
        self._col_lower = _as_vector(col_lower, self.n_col, 0.0, "col_lower")
        self._col_upper = _as_vector(col_upper, self.n_col, np.inf, "col_upper")
        self._row_lower = _as_vector(row_lower, self.n_row, -np.inf, "row_lower")
        self._row_upper = _as_vector(row_upper, self.n_row, np.inf, "row_upper")
        self.maximize = bool(maximize)
        self.options = {**DEFAULT_OPTIONS, **(options or {})}
        if time_limit is not None:
            self.options["time_limit"] = float(time_limit)
        self.backend = self._check_backend(
            backend or ("highs-ipm" if self.options.get("solver") == "ipm"
                        else "highs-simplex"))
        self.h = new_highs()
        set_options(self.h, self.options)
        self.n_solves = 0
        self.last: LPSolve | None = None
        self._pass()

    # -- building ---------------------------------------------------------------------

    @classmethod
    def from_parts(cls, cost: ArrayLike, blocks: list[tuple], col_lower: ArrayLike | None = None,
                   col_upper: ArrayLike | None = None, **kwargs) -> LPModel:
        """A model whose rows are ``blocks``, stacked: each ``(matrix, lower, upper)``.

        Examples
        --------
        >>> import numpy as np
        >>> from polycone.lpmodel import LPModel
        >>> lp = LPModel.from_parts(  # max x0 + x1, x0 - x1 = 0, x0 + x1 <= 1
        ...     np.ones(2), [(np.array([[1.0, -1.0]]), 0.0, 0.0),
        ...                  (np.array([[1.0, 1.0]]), -np.inf, 1.0)], maximize=True)
        >>> lp.solve().x.tolist()
        [0.5, 0.5]
        """
        mats, lo, hi = [], [], []
        for M, lower, upper in blocks:
            M = sp.csr_array(M)
            mats.append(M)
            lo.append(np.broadcast_to(np.asarray(lower, dtype=float), (M.shape[0],)))
            hi.append(np.broadcast_to(np.asarray(upper, dtype=float), (M.shape[0],)))
        return cls(cost, sp.vstack(mats, format="csc"), np.concatenate(lo),
                   np.concatenate(hi), col_lower, col_upper, **kwargs)

    @classmethod
    def from_linprog(cls, c: ArrayLike, A_ub=None, b_ub: ArrayLike | None = None, A_eq=None,
                     b_eq: ArrayLike | None = None, bounds: list | tuple | None = None,
                     **kwargs) -> LPModel:
        """``min c . x  s.t.  A_ub x <= b_ub, A_eq x = b_eq, bounds`` in the form of
        :func:`scipy.optimize.linprog` (``bounds``: one ``(lo, hi)`` pair or one per
        column, ``None`` for no bound; default ``(0, None)``).

        Examples
        --------
        >>> import numpy as np
        >>> from polycone.lpmodel import LPModel
        >>> lp = LPModel.from_linprog(np.array([-1.0, -2.0]), A_ub=np.ones((1, 2)),
        ...                           b_ub=[1.0], bounds=[(0, None), (0, 0.5)])
        >>> lp.solve().x.tolist()
        [0.5, 0.5]
        """
        c = np.asarray(c, dtype=float)
        n = c.size
        blocks = []
        if A_ub is not None:
            blocks.append((A_ub, -np.inf, np.asarray(b_ub, dtype=float)))
        if A_eq is not None:
            b = np.asarray(b_eq, dtype=float)
            blocks.append((A_eq, b, b))
        if not blocks:
            blocks.append((sp.csr_array((0, n)), np.zeros(0), np.zeros(0)))
        pairs = [(0.0, None)] * n if bounds is None else list(bounds)
        if len(pairs) == 2 and not isinstance(pairs[0], (tuple, list)):
            pairs = [tuple(pairs)] * n
        if len(pairs) != n:
            raise ValueError(f"bounds must be one (lo, hi) pair or {n}, got {len(pairs)}")
        lo = np.array([-np.inf if p[0] is None else p[0] for p in pairs], dtype=float)
        hi = np.array([np.inf if p[1] is None else p[1] for p in pairs], dtype=float)
        return cls.from_parts(c, blocks, lo, hi, **kwargs)

    def _pass(self) -> None:
        """Pass the whole model to HiGHS (the solver's basis is kept by the caller)."""
        hs = self._hs
        lp = hs.HighsLp()
        lp.num_col_, lp.num_row_ = self.n_col, self.n_row
        lp.col_cost_, lp.col_lower_, lp.col_upper_ = (self._cost, self._col_lower,
                                                      self._col_upper)
        lp.row_lower_, lp.row_upper_ = self._row_lower, self._row_upper
        lp.sense_ = hs.ObjSense.kMaximize if self.maximize else hs.ObjSense.kMinimize
        lp.a_matrix_.format_ = hs.MatrixFormat.kColwise
        lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = self.n_col, self.n_row
        lp.a_matrix_.start_, lp.a_matrix_.index_ = self._start, self._index
        lp.a_matrix_.value_ = self._value
        self.h.passModel(lp)

    # -- changing it in place (warm) ----------------------------------------------------

    def set_options(self, options: dict) -> None:
        """Set HiGHS options (checked: ValueError naming a refused one)."""
        set_options(self.h, options)
        self.options.update(options)

    def set_costs(self, cost: ArrayLike, maximize: bool | None = None) -> None:
        """New objective; the basis is kept."""
        self._cost = _as_vector(cost, self.n_col, 0.0, "cost")
        self.h.changeColsCost(self.n_col, np.arange(self.n_col, dtype=np.int32), self._cost)
        if maximize is not None and bool(maximize) != self.maximize:
            self.maximize = bool(maximize)
            self.h.changeObjectiveSense(self._hs.ObjSense.kMaximize if self.maximize
                                        else self._hs.ObjSense.kMinimize)

    def set_col_bounds(self, cols: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> None:
        """New bounds of columns ``cols``; the basis is kept."""
        idx = np.asarray(cols, dtype=np.int32).ravel()
        if idx.size == 0:
            return
        lo = np.broadcast_to(np.asarray(lower, dtype=float), idx.shape).copy()
        hi = np.broadcast_to(np.asarray(upper, dtype=float), idx.shape).copy()
        self._col_lower[idx], self._col_upper[idx] = lo, hi
        self.h.changeColsBounds(idx.size, idx, lo, hi)

    def set_values(self, value: ArrayLike | None = None, *, cost: ArrayLike | None = None,
                   col_lower: ArrayLike | None = None, col_upper: ArrayLike | None = None,
                   row_lower: ArrayLike | None = None, row_upper: ArrayLike | None = None,
                   maximize: bool | None = None, keep_basis: bool = True) -> None:
        """Pass new matrix values on the same pattern (and any new costs or bounds);
        with ``keep_basis`` the last basis is set again, so the next solve is warm."""
        basis = self.h.getBasis() if keep_basis and self.n_solves else None
        if value is not None:
            value = np.asarray(value, dtype=float)
            if value.shape != self._value.shape:
                raise ValueError(f"value must have {self._value.size} entries (the "
                                 f"pattern's), got shape {value.shape}")
            self._value = value
        for name, v, n in (("_cost", cost, self.n_col), ("_col_lower", col_lower, self.n_col),
                           ("_col_upper", col_upper, self.n_col),
                           ("_row_lower", row_lower, self.n_row),
                           ("_row_upper", row_upper, self.n_row)):
            if v is not None:
                setattr(self, name, _as_vector(v, n, 0.0, name[1:]))
        if maximize is not None:
            self.maximize = bool(maximize)
        self._pass()
        if basis is not None and basis.valid:
            self.h.setBasis(basis)

    def basis(self):
        """The current basis (a ``highspy.HighsBasis``)."""
        return self.h.getBasis()

    def set_basis(self, basis) -> bool:
        """Start the next solve from ``basis`` (HiGHS refactors it and resets its pricing
        weights); False where HiGHS refused it."""
        return self.h.setBasis(basis) == self._hs.HighsStatus.kOk

    def cold(self) -> None:
        """Forget the basis: the next solve starts from scratch."""
        self.h.clearSolver()

    # -- solving ------------------------------------------------------------------------

    def solve(self, *, backend: str | None = None, strategy: int | None = None,
              crossover: bool = True, presolve: bool | None = None,
              accept: tuple[str, ...] = ("optimal",), where: str = "", note: str = "",
              hints: dict[str, str] | None = None) -> LPSolve:
        """Solve, retrying by :data:`RETRIES` where an attempt has no verdict.

        Parameters
        ----------
        backend : str, optional
            ``'highs-simplex'`` or ``'highs-ipm'`` for the first attempt (default the
            model's).
        strategy : int, optional
            Simplex strategy of the first attempt (1 dual, 4 primal; default the
            option ``simplex_strategy``).
        crossover : bool
            With ``'highs-ipm'``: cross over to a vertex (False: the interior point).
        presolve : bool, optional
            HiGHS's presolve for this solve's attempts (default the option
            ``presolve``, off; on pays for some cold solves, never for warm ones).
        accept : tuple of str
            Statuses returned rather than raised (``'infeasible'`` for a caller to whom
            infeasibility is an answer).
        where, note, hints : str, str, dict
            For an error message ``"the <what><where> <status in words><hint><note>"``:
            where the LP was solved (``' at lam = 0.5'``), what follows (``';
            network: ...'``), and per status a hint (``{'infeasible': ' (below the
            threshold?)'}``).

        Raises
        ------
        LPInfeasible, LPUnbounded, LPLimitReached, LPSolverFailed
            The final status, unless in ``accept``; the message names the LP, the
            status in words and every attempt.
        """
        t0 = time.perf_counter()
        plan = [(self._check_backend(backend or self.backend),
                 self.options["simplex_strategy"] if strategy is None else int(strategy),
                 bool(crossover))] + [r[1:] for r in RETRIES]
        names = [None] + [r[0] for r in RETRIES]
        attempts, it, ipm_it = [], 0, 0
        for k, (be, strat, cross) in enumerate(plan):
            if k:
                self.h.clearSolver()  # every retry is cold
            warm = be == "highs-simplex" and bool(self.h.getBasis().valid)
            status, words, simplex_it, ipm = self._attempt(be, strat, cross, presolve)
            it, ipm_it = it + simplex_it, ipm_it + ipm
            how = names[k] or ("warm " if warm else "") + _describe(be, strat, cross)
            attempts.append(f"{how}: {_SHORT[status]}")
            verdict = (status in ("infeasible", "unbounded") and be == "highs-simplex"
                       and not warm)
            if status == "optimal" or verdict:
                break
        self.n_solves += len(attempts)
        if presolve is not None:
            set_options(self.h, {"presolve": self.options["presolve"]})
        x = np.asarray(self.h.getSolution().col_value, dtype=float)
        obj = float(self.h.getInfo().objective_function_value) if status == "optimal" \
            else float("nan")
        rec = LPSolve(status=status, lp_objective=obj, iterations=it, ipm_iterations=ipm_it,
                      seconds=time.perf_counter() - t0, backend=be,
                      attempts=tuple(attempts), x=x)
        self.last = rec
        if status not in accept:
            msg = f"the {self.what}{where} {words}{(hints or {}).get(status, '')}{note}"
            if rec.n_retries:
                msg += f" (attempts: {'; '.join(attempts)})"
            raise _ERRORS[status](msg, rec)
        return rec

    def _attempt(self, backend: str, strategy: int, crossover: bool,
                 presolve: bool | None = None) -> tuple[str, str, int, int]:
        """One HiGHS run with the back end's options: (status, in words, simplex and
        crossover iterations, interior-point iterations)."""
        if backend == "highs-simplex":
            opts = {"solver": "simplex", "simplex_strategy": int(strategy)}
        else:
            opts = {"solver": "ipm", "run_crossover": "on" if crossover else "off"}
        if presolve is not None:
            opts["presolve"] = "on" if presolve else "off"
        set_options(self.h, opts)
        self.h.run()
        info = self.h.getInfo()
        status, words = _STATUS.get(self.h.getModelStatus().name, _UNKNOWN)
        return (status, words, max(int(info.simplex_iteration_count), 0)
                + max(int(info.crossover_iteration_count), 0),
                max(int(info.ipm_iteration_count), 0))

    @staticmethod
    def _check_backend(backend: str) -> str:
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        return backend

    # -- answers --------------------------------------------------------------------------

    def row_duals(self) -> np.ndarray:
        """Row duals of the last solve (HiGHS's sign: ``d objective / d row bound``)."""
        return np.asarray(self.h.getSolution().row_dual, dtype=float)

    def col_duals(self) -> np.ndarray:
        """Reduced costs of the last solve."""
        return np.asarray(self.h.getSolution().col_dual, dtype=float)


def _describe(backend: str, strategy: int, crossover: bool) -> str:
    if backend == "highs-simplex":
        return {1: "dual simplex", 4: "primal simplex"}.get(strategy,
                                                            f"simplex strategy {strategy}")
    return "interior point" + (" with crossover" if crossover else "")
