"""Percolation thresholds by linear programming (HiGHS through highspy).

The threshold of a network is ``lam_c = inf{lam : the cone at lam holds a T != 0}``.
At each trial ``lam`` (``mu = 1/lam``) we solve the *violation LP*

    min s   s.t.   E T = 0,   +-mu D T - M T - s <= 0,   sum T = n_elements,
                   T >= 0 (zero on free ends and on exact forced zeros),   s free,

whose optimum ``s*`` (a violation relative to ``lam xi T_m``) is positive exactly
when the cone is {0}. Each solve gives, for free:

* feasible side: the LP's tensions, checked against every constraint independently
  of the solver (:meth:`Cone.check`, relative to each contact's own tension), certify
  ``lam_c <= lam`` (and ``<= own_lam(T)``);
* infeasible side: the row duals, turned into a Farkas certificate recomputed from the
  matrices (:meth:`ViolationLP.infeasibility_bound`), prove the cone is {0} at ``lam``
  and up to a larger value below the next breakpoint ``2/xi``;
* a Newton step on ``s*(mu)`` (envelope theorem: ``ds*/dmu = -y^T A1 x``), which
  converges quadratically from the infeasible side.

Trials follow Newton, nudged by ``rtol/4`` past the root so that a converged step
certifies, then one trial ``rtol/2`` below closes the bracket with a proof; a local
lock is tried exactly on its breakpoint; bisection is the safeguard. The returned
``lam`` is the certificate's own (or the proven bound, if the certificate undershoots
it by its tolerance). Trials the LP can neither certify nor prove (a root where
``s*`` vanishes to second order) never move the proven bound; the result then says
``resolved=False``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ._highs import new_highs
from .cone import CERT_RTOL, Cone, ConeCheck, tension_cone
from .networks import ContactNetwork

__all__ = ["LPError", "ThresholdResult", "ViolationLP", "threshold"]


class LPError(RuntimeError):
    """HiGHS returned a status that is not optimal where an optimum must exist."""


@dataclass(frozen=True)
class ThresholdResult:
    """Outcome of :func:`threshold`.

    Attributes
    ----------
    lam : float
        Critical mean transfer coefficient ``<lambda>_c`` (``inf`` if never locked).
    T : ndarray or None
        Tensions certified at ``lam`` (normalized to ``<T> = 1``), None if never locked.
    status : str
        ``'locked'`` or ``'never_locks'`` (the cone is {0} at every ``lam``).
    lower, upper : float
        Final bracket: proven ``lam_c >= lower``; ``upper`` is ``lam``.
    n_solves : int
        Number of LP solves.
    seconds : float
        Wall time.
    check : ConeCheck or None
        The independent check of ``T`` at ``lam``.
    n_unproven : int
        Trials the LP could neither certify nor prove infeasible (the optimum
        ``s*`` below ``s_clear`` yet the tensions fail the check), and trials taken as
        infeasible on the solver's word (``s* > s_clear``) without a dual proof.
    resolved : bool
        True when the proven bracket ``[lower, lam]`` is within ``rtol``; False when
        it was closed against an unproven trial (a root where ``s*`` vanishes to
        second order): ``lam`` is still certified, ``lower`` still proven.
    """

    lam: float
    T: np.ndarray | None
    status: str
    lower: float
    upper: float
    n_solves: int
    seconds: float
    check: ConeCheck | None
    n_unproven: int = 0
    network: str = ""
    resolved: bool = True
    trials: list[tuple[float, str]] = field(default_factory=list, repr=False)


@dataclass
class _Trial:
    lam: float
    kind: str  # 'feasible', 'infeasible', 'unproven'
    T: np.ndarray | None = None
    own_lam: float = math.inf
    check: ConeCheck | None = None
    proof: float = -math.inf  # lam_c >= proof (a dual proof, or the solver's word if 'trusted')
    newton: float = math.nan  # Newton estimate of lam_c from this trial
    s: float = math.nan  # the LP optimum s*(lam)


@dataclass
class _Solve:
    status: str
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    s: float = math.inf
    ds_dmu: float = math.nan
    proof: float = -math.inf


def _default_options() -> dict:
    return {
        "output_flag": False,
        "presolve": "off",
        "primal_feasibility_tolerance": 1e-10,
        "dual_feasibility_tolerance": 1e-10,
        "simplex_strategy": 4,  # primal simplex: measured fastest, cold and warm (bench_threshold)
        "run_crossover": "on",
    }


class ViolationLP:
    """The violation LP of a cone in one highspy model, re-solved warm at each ``lam``.

    Columns: the ``n_elements`` tensions, then ``s``. Rows: balance (n_c), ``+`` caps
    (n_c), ``-`` caps (n_c), the normalization ``sum T = n_elements``. The matrix is
    ``A0 + lam * A1`` on one fixed sparsity pattern, so a new ``lam`` is a new value
    array and a warm basis.

    Parameters
    ----------
    cone : Cone
    options : dict, optional
        HiGHS options overriding the defaults (tolerances 1e-10, dual simplex,
        presolve off so that the basis carries over).
    time_limit : float, optional
        Seconds per solve; hitting it raises :class:`LPError`.
    """

    def __init__(self, cone: Cone, options: dict | None = None,
                 time_limit: float | None = None) -> None:
        import highspy  # deferred: keeps `import polycone` light

        self._hs = highspy
        self.cone = cone
        nc, ne = cone.n_contacts, cone.n_elements
        self.n_el = ne
        E, D, M = (x.tocoo() for x in (cone.E, cone.D, cone.M))
        s_col = ne
        rows0 = [E.row, nc + M.row, 2 * nc + M.row, np.arange(nc, 3 * nc),
                 np.full(ne, 3 * nc)]
        cols0 = [E.col, M.col, M.col, np.full(2 * nc, s_col), np.arange(ne)]
        vals0 = [E.data, -M.data, -M.data, -np.ones(2 * nc), np.ones(ne)]
        rows1 = [nc + D.row, 2 * nc + D.row]
        cols1 = [D.col, D.col]
        vals1 = [D.data, -D.data]
        r = np.concatenate(rows0 + rows1)
        c = np.concatenate(cols0 + cols1)
        v0 = np.concatenate(vals0 + [np.zeros_like(x) for x in vals1])
        v1 = np.concatenate([np.zeros_like(x) for x in vals0] + vals1)
        n_row, n_col = 3 * nc + 1, ne + 1
        key, inv = np.unique(c.astype(np.int64) * n_row + r, return_inverse=True)
        self._v0 = np.zeros(key.size)
        self._v1 = np.zeros(key.size)
        np.add.at(self._v0, inv, v0)
        np.add.at(self._v1, inv, v1)
        self._index = (key % n_row).astype(np.int32)
        col_of = key // n_row
        self._start = np.searchsorted(col_of, np.arange(n_col + 1)).astype(np.int32)
        self._col_of = col_of
        self.n_row, self.n_col = n_row, n_col
        self._row_lower = np.concatenate([np.zeros(nc), np.full(2 * nc, -np.inf), [ne]])
        self._row_upper = np.concatenate([np.zeros(nc), np.zeros(2 * nc), [ne]])
        self._cost = np.zeros(n_col)
        self._cost[s_col] = 1.0
        # lam-independent pieces of the dual bound: alpha uses A0, beta uses A1
        self._is_T = col_of < ne
        self.h = new_highs()
        opts = _default_options()
        opts.update(options or {})
        if time_limit is not None:
            opts["time_limit"] = float(time_limit)
        for k, val in opts.items():
            self.h.setOptionValue(k, val)
        self._basis = None
        self.n_solves = 0
        #: cold solves of LPs with more columns than this use IPM with crossover
        self.ipm_above = 1500

    def solve(self, lam: float, zero: np.ndarray) -> _Solve:
        """Solve at ``lam`` with the elements in ``zero`` fixed at 0.

        Status ``'infeasible'`` means balance alone cannot be met (the cone is {0});
        statuses other than optimal/infeasible raise :class:`LPError`.
        """
        hs = self._hs
        mu = 1.0 / lam
        lp = hs.HighsLp()
        lp.num_col_, lp.num_row_ = self.n_col, self.n_row
        lp.col_cost_ = self._cost
        upper = np.full(self.n_col, np.inf)
        upper[:-1][zero] = 0.0
        lower = np.zeros(self.n_col)
        lower[-1] = -np.inf
        lp.col_lower_ = lower
        lp.col_upper_ = upper
        # caps of contacts whose T_m is forced to zero read 0 <= s (their D = 0 follows
        # from the zeros and balance): free them, so that s* < 0 measures strict
        # feasibility of the others
        dead = np.concatenate([self._tm_zero(zero)] * 2)
        row_upper = self._row_upper.copy()
        row_upper[self.cone.n_contacts:3 * self.cone.n_contacts][dead] = np.inf
        lp.row_lower_ = self._row_lower
        lp.row_upper_ = row_upper
        lp.a_matrix_.format_ = hs.MatrixFormat.kColwise
        lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = self.n_col, self.n_row
        lp.a_matrix_.start_ = self._start
        lp.a_matrix_.index_ = self._index
        lp.a_matrix_.value_ = self._v0 + mu * self._v1
        self.h.passModel(lp)
        if self._basis is not None:
            self.h.setBasis(self._basis)
            self.h.setOptionValue("solver", "simplex")
        else:
            self.h.setOptionValue("solver", "ipm" if self.n_col > self.ipm_above else "simplex")
        self.h.run()
        self.n_solves += 1
        st = self.h.getModelStatus()
        if st not in (hs.HighsModelStatus.kOptimal, hs.HighsModelStatus.kInfeasible):
            # a warm basis HiGHS could not use, or an interior-point run that ended
            # unknown (seen once in 10^4 yarn samples): a second opinion, cold simplex
            self._basis = None
            self.h.clearSolver()
            self.h.setOptionValue("solver", "simplex")
            self.h.run()
            self.n_solves += 1
            st = self.h.getModelStatus()
        if st == hs.HighsModelStatus.kInfeasible:
            self._basis = None
            return _Solve("infeasible")
        if st != hs.HighsModelStatus.kOptimal:
            self._basis = None
            raise LPError(f"HiGHS returned '{self.h.modelStatusToString(st)}' at lam = {lam!r}")
        self._basis = self.h.getBasis()
        sol = self.h.getSolution()
        x, y = np.asarray(sol.col_value), np.asarray(sol.row_dual)
        # d s*/d mu = -y^T A1 x (envelope theorem): the Newton direction in mu = 1/lam
        dmu = -float(y[self._index] @ (self._v1 * x[self._col_of]))
        return _Solve("optimal", x=x, y=y, s=float(x[-1]), ds_dmu=dmu,
                      proof=self.infeasibility_bound(y, mu, ~zero))

    def _tm_zero(self, zero: np.ndarray) -> np.ndarray:
        c = self.cone
        dead = zero[c.o0] & zero[c.o1]
        if c.net.symmetrized:
            dead &= zero[c.p0] & zero[c.p1]
        return dead

    def infeasibility_bound(self, y: np.ndarray, mu: float, free: np.ndarray) -> float:
        """Largest ``lam' >= lam`` below which the multipliers ``y`` prove the cone is {0}.

        Farkas: with cap multipliers ``y_cap <= 0`` (clipped to that sign), any
        multipliers on balance, and reduced costs ``r_j(mu') = -(A(mu')^T y)_j`` of the
        free tension columns, ``r_j > 0`` for every free ``j`` rules out any
        ``T >= 0, T != 0`` in the cone, since ``0 <= y^T A T = -sum_j r_j T_j < 0``.
        ``r_j`` is affine in ``mu' = 1/lam'``. Returns ``lam`` or more when ``y`` proves
        infeasibility at ``lam``, else ``-inf``; valid only up to the next breakpoint,
        where the forced zeros change. Independent of the solver's own tolerances.
        """
        nc = self.cone.n_contacts
        y = y.copy()
        y[nc:3 * nc] = np.minimum(y[nc:3 * nc], 0.0)
        y[-1] = 0.0
        yr = y[self._index]
        alpha = -np.bincount(self._col_of, weights=self._v0 * yr, minlength=self.n_col)[:-1]
        beta = -np.bincount(self._col_of, weights=self._v1 * yr, minlength=self.n_col)[:-1]
        alpha, beta = alpha[free], beta[free]
        if alpha.size == 0 or np.any(alpha + mu * beta <= 0):
            return -math.inf
        up = beta > 0  # lowering mu (raising lam) lowers these reduced costs
        if not np.any(up):
            return math.inf
        mu_low = float(np.max(-alpha[up] / beta[up]))
        return math.inf if mu_low <= 0 else 1.0 / mu_low


def threshold(
    net: ContactNetwork,
    rtol: float = 1e-9,
    cert_rtol: float = CERT_RTOL,
    max_solves: int = 200,
    s_tol: float = 1e-11,
    s_clear: float = 1e-7,
    zero_floor: float = 1e-12,
    time_limit: float | None = None,
    options: dict | None = None,
) -> ThresholdResult:
    """Percolation threshold ``<lambda>_c`` of a network, certified.

    Parameters
    ----------
    net : ContactNetwork
    rtol : float
        Relative width of the final bracket ``[lower, lam]`` (default 1e-9).
    cert_rtol : float
        Tolerance of the independent check of the returned tensions, relative to
        ``max(T)`` (default 1e-9).
    max_solves : int
        Give up (LPError) after this many LP solves.
    time_limit : float, optional
        Seconds per LP solve (LPError when hit).
    options : dict, optional
        Extra HiGHS options.

    Returns
    -------
    ThresholdResult
        ``lam = inf`` with ``status='never_locks'`` when the cone is {0} at every lam.

    Raises
    ------
    LPError
        A solve ended with a status other than optimal/infeasible, or no certificate
        was found; the message names the network.
    """
    if not (isinstance(net, ContactNetwork)):
        raise TypeError(f"net must be a ContactNetwork, got {type(net).__name__}")
    for name, val in (("rtol", rtol), ("cert_rtol", cert_rtol)):
        if not (0 < float(val) < 1):
            raise ValueError(f"{name} must be in (0, 1), got {val!r}")
    if int(max_solves) < 2:
        raise ValueError(f"max_solves must be >= 2, got {max_solves!r}")
    t0 = time.perf_counter()
    cone = tension_cone(net)
    lp = ViolationLP(cone, options=options, time_limit=time_limit)
    bps = np.unique(cone.breakpoints)
    trials: list[tuple[float, str]] = []

    def next_breakpoint(lam: float) -> float:
        i = int(np.searchsorted(bps, lam, side="right"))
        return float(bps[i]) if i < bps.size else math.inf

    def evaluate(lam: float) -> _Trial:
        zero = cone.forced_zeros(lam)
        bp = next_breakpoint(lam)
        if np.all(zero):
            tr = _Trial(lam, "infeasible", proof=bp, newton=bp, s=math.inf)
        else:
            try:
                sol = lp.solve(lam, zero)
            except LPError as exc:
                raise LPError(f"{exc} (network: {net.identity()})") from None
            if sol.status == "infeasible":
                tr = _Trial(lam, "infeasible", proof=bp, newton=bp, s=math.inf)
            else:
                mu = 1.0 / lam - sol.s / sol.ds_dmu if sol.ds_dmu > 0 else math.nan
                newton = (1.0 / mu if mu > 0 else math.inf) if mu == mu else math.nan
                T = sol.x[:-1].copy()
                T[zero | (T < zero_floor * np.max(T))] = 0.0  # round-off, not tension
                chk = cone.check(T, lam, cert_rtol)
                if sol.s > s_tol and sol.proof >= lam:
                    # a dual proof beats a certificate that only holds to cert_rtol
                    tr = _Trial(lam, "infeasible", proof=min(sol.proof, bp),
                                newton=min(newton, bp), s=sol.s)
                elif chk.ok:
                    own = min(lam, cone.own_lam(T, atol=1e-3 * cert_rtol * chk.scale))
                    tr = _Trial(lam, "feasible", T=T, own_lam=own,
                                check=cone.check(T, own, cert_rtol), newton=newton, s=sol.s)
                elif sol.s > s_clear:
                    tr = _Trial(lam, "trusted", proof=lam, newton=min(newton, bp), s=sol.s)
                else:
                    # near the root: neither certified nor proven; no bound is taken
                    tr = _Trial(lam, "unproven", s=sol.s)
        trials.append((lam, tr.kind))
        return tr

    def done(lower: float, best: _Trial | None, status: str) -> ThresholdResult:
        lam = best.own_lam if best is not None else math.inf
        if best is not None and lower > lam:
            # a certificate below the proven bound only by its tolerance (e.g. at a
            # breakpoint): caps loosen with lam, so it certifies the bound as well
            lam = lower
            best.check = cone.check(best.T, lam, cert_rtol)
        return ThresholdResult(
            lam=lam, T=None if best is None else best.T, status=status,
            lower=lower, upper=lam, n_solves=lp.n_solves,
            seconds=time.perf_counter() - t0,
            check=None if best is None else best.check,
            n_unproven=sum(k in ("unproven", "trusted") for _, k in trials),
            network=net.identity(), trials=trials,
            resolved=best is None or lam - lower <= rtol * lam,
        )

    # Above the top breakpoint 2/min(xi) no cap binds, so the cone is {0} there iff
    # balance alone is; that trial is only made if nothing below certifies.
    top = float(bps[-1])
    best: _Trial | None = None
    lower = 0.0
    lam = 0.5 * min(top, 7.3 / net.N_mean)
    n_down = 0  # feasible trials in a row just below the certified end
    n_unproven = 0  # unproven trials in a row
    # Highest trial below the certificate that the LP could neither certify nor prove
    # infeasible: near a root where s* vanishes to second order no proof is possible
    # in floating point, and the bracket is closed against this one instead.
    soft = 0.0
    while len(trials) < max_solves:
        tr = evaluate(lam)
        if tr.kind == "feasible":
            best = tr if best is None or tr.own_lam < best.own_lam else best
        elif tr.kind != "unproven":
            lower = max(lower, tr.proof)
            if lam >= top:
                return done(top, None, "never_locks")
        upper = top if best is None else best.own_lam
        if tr.kind == "unproven" and tr.lam < upper:
            soft = max(soft, tr.lam)
        floor = max(lower, soft)
        if best is not None and upper - floor <= rtol * upper:
            return done(lower, best, "locked")
        # Newton on s*(1/lam) from the infeasible side converges quadratically (the
        # optimum there is non-degenerate: s > 0 is basic). Each Newton point is
        # nudged up by rtol/4 so that a converged one certifies; then one trial
        # rtol/2 below the certificate closes the bracket with a dual proof.
        bp = next_breakpoint(tr.lam)
        n_unproven = n_unproven + 1 if tr.kind == "unproven" else 0
        if tr.kind == "unproven":
            # step up, ever wider, until a trial certifies (or proves)
            lam = tr.lam * (1 + max(rtol, 1e-9 * 10.0 ** n_unproven))
        elif tr.kind == "feasible":
            n_down += 1
            if floor == 0.0:
                lam = 0.5 * upper  # not yet below the threshold
            elif n_down <= 2:
                lam = upper * (1 - 0.5 * rtol)
            else:
                lam = 0.5 * (floor + upper)
        else:
            n_down = 0
            if tr.proof >= bp or tr.newton >= bp:
                lam = _first_open(cone, bps, bp) if np.isinf(tr.s) else bp
            else:
                lam = tr.newton * (1 + 0.25 * rtol)
        floor = max(lower, soft)
        if best is None and (lam >= top or not lam == lam or floor >= top * (1 - rtol)):
            lam = top
        elif not floor < lam < upper:
            lam = 0.5 * upper if floor == 0.0 else 0.5 * (floor + upper)
    raise LPError(
        f"threshold did not converge in {max_solves} LP solves (bracket [{lower!r}, "
        f"{top if best is None else best.own_lam!r}]; network: {net.identity()})"
    )



def _first_open(cone: Cone, bps: np.ndarray, start: float) -> float:
    """Smallest breakpoint ``>= start`` at which not every element is a forced zero
    (below it the cone is {0} without any LP); found by bisection on ``bps``."""
    lo = int(np.searchsorted(bps, start, side="left"))
    hi = bps.size - 1
    if lo >= hi:
        return float(bps[min(lo, hi)])
    while lo < hi:
        mid = (lo + hi) // 2
        if np.all(cone.forced_zeros(float(bps[mid]))):
            lo = mid + 1
        else:
            hi = mid
    return float(bps[lo])
