"""Percolation thresholds by linear programming (HiGHS through highspy).

The threshold of a network is ``lam_c = inf{lam : the cone at lam holds a T != 0}``.
At each trial ``lam`` (``mu = 1/lam``) we solve the *violation LP*

    min s   s.t.   E T = 0,   f (+-mu D T - M T) - s <= 0,   sum T = n_elements,
                   T >= 0 (zero on free ends and on exact forced zeros),   s free,

with ``f = diag(f_c)``, ``f_c`` the power of two nearest ``1/xi_c`` (so that the LP's
coefficients are O(1) and ``mu/xi_c`` whatever decades ``xi`` spans), whose optimum
``s*`` (each cap's violation ``|D T| - lam xi T_m`` over ``lam xi_c``, to that power of
two) is positive exactly when the cone is {0}. Each solve gives, for free:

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
lock is tried exactly on its breakpoint; bisection is the safeguard (:class:`_Bracket`).
Near the root the trials hand over to the *pencil* of the LP's optimal basis
(:mod:`polycone.pencil`): its eigenvalue is the threshold to rounding, its null vector
the certificate, and one LP a hair below proves it (or, where ``s*`` vanishes to
second order and no floating-point proof exists, the pencil itself does; see
:func:`threshold`). Trials the LP can neither certify nor prove never move the proven
bound; a result that no proof closes says ``resolved=False``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ._highs import new_highs, set_options
from .cone import CERT_RTOL, Cone, ConeCheck, tension_cone
from .networks import ContactNetwork
from .pencil import PencilRoot, eigs_between, pencil_root
from .thresholds import LPError, ThresholdResult

__all__ = ["LPError", "ThresholdResult", "ViolationLP", "threshold"]


@dataclass
class _Trial:
    lam: float
    kind: str  # 'feasible', 'infeasible', 'trusted', 'unproven'
    T: np.ndarray | None = None
    own_lam: float = math.inf
    check: ConeCheck | None = None
    proof: float = -math.inf  # lam_c >= proof (a dual proof, or the solver's word if 'trusted')
    proof_open: bool = False  # proof is a breakpoint the proof reached: itself not covered
    newton: float = math.nan  # Newton estimate of lam_c from this trial
    s: float = math.nan  # the LP optimum s*(lam)
    sol: _Solve | None = field(default=None, repr=False)


@dataclass
class _Solve:
    status: str
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    s: float = math.inf
    ds_dmu: float = math.nan
    proof: float = -math.inf
    support: np.ndarray | None = None  # basic tension columns (when s is basic)
    tight: np.ndarray | None = None  # rows whose slack is nonbasic, normalization excluded
    iterations: int = 0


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
        # cap rows divided by xi_c, rounded to a power of two (exact in floating point,
        # so the rational proofs see the same cone): the caps' coefficients become
        # O(1) and mu / xi_c, whatever the decades xi spans (the model is homogeneous
        # in xi: with all xi scaled by a power of two and lam by its inverse the LP is
        # the same to the bit), and s measures each violation relative to T_m
        f = np.ldexp(1.0, -np.round(np.log2(cone.net.xi)).astype(int))
        rows0 = [E.row, nc + M.row, 2 * nc + M.row, np.arange(nc, 3 * nc),
                 np.full(ne, 3 * nc)]
        cols0 = [E.col, M.col, M.col, np.full(2 * nc, s_col), np.arange(ne)]
        vals0 = [E.data, -M.data * f[M.row], -M.data * f[M.row], -np.ones(2 * nc),
                 np.ones(ne)]
        rows1 = [nc + D.row, 2 * nc + D.row]
        cols1 = [D.col, D.col]
        vals1 = [D.data * f[D.row], -D.data * f[D.row]]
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
        set_options(self.h, opts)
        self._basis = None
        self._A = None
        self.n_solves = 0
        #: cold solves of LPs with more columns than this use IPM with crossover
        self.ipm_above = 1800  # measured: simplex at yarn N = 128 (1549), IPM at N = 2000
        #: cold solves run HiGHS's presolve
        self.cold_presolve = True

    def solve(self, lam: float, zero: np.ndarray) -> _Solve:
        """Solve at ``lam`` with the elements in ``zero`` fixed at 0.

        Status ``'infeasible'`` means balance alone cannot be met (the cone is {0});
        statuses other than optimal/infeasible raise :class:`LPError`.
        """
        hs = self._hs
        mu = 1.0 / lam
        self.h.passModel(self._model(mu, zero))
        st = self._run()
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
        support, tight = self._basis_sets(self._basis)
        return _Solve("optimal", x=x, y=y, s=float(x[-1]), ds_dmu=dmu,
                      proof=self.infeasibility_bound(y, mu, ~zero), support=support,
                      tight=tight, iterations=int(self.h.getInfo().simplex_iteration_count))

    def _model(self, mu: float, zero: np.ndarray):
        """The violation LP at ``mu = 1/lam`` as a ``HighsLp``."""
        hs = self._hs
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
        return lp

    def _run(self):
        """Run HiGHS on the passed model (warm from the last basis if any); returns the
        model status after at most one cold retry."""
        hs = self._hs
        warm = self._basis is not None
        if warm:
            self.h.setBasis(self._basis)
            self.h.setOptionValue("solver", "simplex")
        else:
            self.h.setOptionValue("solver", "ipm" if self.n_col > self.ipm_above else "simplex")
        # presolve only for cold solves (measured faster there); warm ones need the basis
        self.h.setOptionValue("presolve", "off" if warm or not self.cold_presolve else "on")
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
        return st

    def _basis_sets(self, basis) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Basic tension columns and nonbasic (tight) rows of ``basis``, or Nones when
        ``s`` is nonbasic or the two sets differ in size (no square pencil)."""
        basic = self._hs.HighsBasisStatus.kBasic
        cols = np.fromiter((st == basic for st in basis.col_status), bool, self.n_col)
        rows = np.fromiter((st == basic for st in basis.row_status), bool, self.n_row)
        support, tight = np.flatnonzero(cols[:-1]), np.flatnonzero(~rows[:-1])
        if not cols[-1] or support.size != tight.size:
            return None, None
        return support, tight

    def pencil(self, sol: _Solve) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """``(P0, P1)``: the LP matrix ``A0 + mu A1`` on the tight rows and the support
        of ``sol``'s basis, a square pencil in ``mu = 1/lam`` (:mod:`polycone.pencil`)."""
        if self._A is None:
            shape = (self.n_row, self.n_col)
            self._A = tuple(sp.csr_matrix(sp.csc_matrix((v, self._index, self._start),
                                                        shape=shape)) for v in (self._v0, self._v1))
        return tuple(a[sol.tight][:, sol.support].tocsc() for a in self._A)

    def basis_proof(self, sol: _Solve, lam: float, zero: np.ndarray) -> float:
        """:meth:`infeasibility_bound` at ``lam`` of the duals of ``sol``'s basis
        re-evaluated at ``lam`` (no LP solve): ``y`` solves ``B(mu)^T y = c_B`` on the
        basis's tight rows. Valid whatever basis it comes from, since the bound
        recomputes the Farkas certificate from the matrices; ``-inf`` if it proves
        nothing."""
        from scipy.sparse.linalg import splu

        if sol.support is None:
            return -math.inf
        mu = 1.0 / lam
        rows = np.append(sol.tight, self.n_row - 1)  # tight rows and the normalization
        cols = np.append(sol.support, self.n_col - 1)  # basic tensions and s
        self.pencil(sol)  # builds self._A
        B = (self._A[0][rows][:, cols] + mu * self._A[1][rows][:, cols]).T.tocsc()
        c_B = np.zeros(cols.size)
        c_B[-1] = 1.0  # the cost of s
        try:
            y_B = splu(B, permc_spec="MMD_ATA").solve(c_B)
        except RuntimeError:  # singular: no basis there
            return -math.inf
        y = np.zeros(self.n_row)
        y[rows] = y_B
        return self.infeasibility_bound(y, mu, ~zero) if np.all(np.isfinite(y)) else -math.inf

    def exact_proof(self, lam: float, basis_lam: float | None = None) -> bool:
        """Prove the cone {0} at ``lam`` in exact rational arithmetic (python-flint).

        Solves the violation LP at ``lam`` in floating point for its optimal basis
        only; the duals of that basis are then solved exactly (``B^T y = c_B`` with the
        exact rationals of the stored floats), and the Farkas certificate of
        :meth:`infeasibility_bound` is evaluated exactly: caps' multipliers clipped to
        ``<= 0``, every reduced cost of a tension not forced to zero ``> 0``. The
        forced zeros are taken from :meth:`Cone.forced_zeros` after checking that each
        of its comparisons ``lam < 2/xi`` agrees with the exact ``lam xi < 2``. True
        is a proof; False proves nothing (the floating-point basis may just not be
        optimal in exact arithmetic). With ``basis_lam`` the basis is the optimum
        there instead (same forced zeros), evaluated at ``lam``: next to a local lock
        the floating-point optimum is lost in the amplified round-off, while the basis
        of a trial a little further below stays optimal up to the root.
        """
        import flint

        cone = self.cone
        lam_q = flint.fmpq(*float(lam).as_integer_ratio())
        two = flint.fmpq(2)
        tight = [lam_q * flint.fmpq(*float(x).as_integer_ratio()) < two for x in cone.net.xi]
        if not np.array_equal(np.array(tight, bool), float(lam) < cone.breakpoints):
            return False  # lam within rounding of a breakpoint: the zeros are not exact
        zero = cone.forced_zeros(lam)
        if np.all(zero):
            return True  # balance alone: every element forced to zero, exactly
        at = float(lam) if basis_lam is None else float(basis_lam)
        if not np.array_equal(cone.forced_zeros(at), zero):
            return False
        # cold: a warm start from a nearby degenerate optimum lands on another optimal
        # basis, often not optimal in exact arithmetic; a cold one is reproducible
        self._basis = None
        self.h.clearSolver()
        sol = self.solve(at, zero)
        if sol.status == "infeasible":
            return False  # no basis to prove it with (the forced zeros did not cover all)
        if sol.support is None:
            return False
        rows = np.append(sol.tight, self.n_row - 1)
        cols = np.append(sol.support, self.n_col - 1)
        self.pencil(sol)  # builds self._A
        mu_q = 1 / lam_q
        q = lambda v: flint.fmpq(*float(v).as_integer_ratio())  # noqa: E731
        A0 = self._A[0].tocsr()
        A1 = self._A[1].tocsr()

        def exact_row(i: int) -> dict:
            row: dict = {}
            for A, f in ((A0, flint.fmpq(1)), (A1, mu_q)):
                lo, hi = A.indptr[i], A.indptr[i + 1]
                for j, v in zip(A.indices[lo:hi], A.data[lo:hi], strict=True):
                    if v != 0:
                        row[int(j)] = row.get(int(j), flint.fmpq(0)) + f * q(v)
            return row

        exact_rows = {int(i): exact_row(int(i)) for i in range(self.n_row - 1)}
        exact_rows[self.n_row - 1] = exact_row(self.n_row - 1)
        pos = {int(j): k for k, j in enumerate(cols)}
        Bt = flint.fmpq_mat(cols.size, rows.size)  # B^T: columns of B are rows of A
        for k, i in enumerate(rows):
            for j, v in exact_rows[int(i)].items():
                if j in pos:
                    Bt[pos[j], k] = v
        c_B = flint.fmpq_mat(cols.size, 1)
        c_B[cols.size - 1, 0] = 1
        try:
            yb = Bt.solve(c_B)
        except ZeroDivisionError:
            return False  # singular in exact arithmetic
        nc = cone.n_contacts
        red = [flint.fmpq(0)] * (self.n_col - 1)
        for k, i in enumerate(rows[:-1]):  # the normalization's multiplier is dropped
            y = yb[k, 0]
            if nc <= i < 3 * nc and y > 0:
                y = flint.fmpq(0)  # a cap's multiplier must be <= 0
            if y == 0:
                continue
            for j, v in exact_rows[int(i)].items():
                if j < self.n_col - 1:
                    red[j] -= y * v
        return all(red[j] > 0 for j in np.flatnonzero(~zero))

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


@dataclass
class _Bracket:
    """What the trials prove: ``lam_c >= lower`` (dual proofs), ``lam_c <= upper`` (the
    best certificate), and where to try next.

    ``soft`` is the highest trial below the certificate that the LP could neither
    certify nor prove infeasible: near a root where ``s*`` vanishes to second order no
    floating-point proof exists, and the bracket is closed against it instead
    (``resolved=False``), but only once the proven bracket is narrower than
    ``soft_gap``: such a trial is also what a state feasible only to the solver's
    tolerance gives (e.g. a local lock a hair above it), no evidence of a root.

    ``lower_open``: ``lower`` is a breakpoint ``2/xi`` that a proof reached but does
    not cover (the forced zeros change there), so ``lam = lower`` itself is still to
    be tried: a local lock is feasible exactly on its breakpoint.
    """

    top: float  # 2/min(xi): above it no cap binds
    rtol: float
    lower: float = 0.0
    soft: float = 0.0
    best: _Trial | None = None
    n_down: int = 0  # feasible trials in a row just below the certified end
    n_unproven: int = 0  # unproven trials in a row
    lower_open: bool = False
    soft_gap: float = 1e-4

    @property
    def upper(self) -> float:
        return self.top if self.best is None else self.best.own_lam

    @property
    def floor(self) -> float:
        if self.upper - self.lower > self.soft_gap * self.upper:
            return self.lower  # soft evidence closes only a bracket already proven narrow
        return max(self.lower, self.soft)

    def add(self, tr: _Trial) -> None:
        if tr.kind == "feasible":
            if self.best is None or tr.own_lam < self.best.own_lam:
                self.best = tr
        elif tr.kind != "unproven":
            if tr.proof > self.lower:
                self.lower, self.lower_open = tr.proof, tr.proof_open
            elif tr.proof == self.lower:
                self.lower_open &= tr.proof_open
        elif tr.lam < self.upper:
            self.soft = max(self.soft, tr.lam)

    def closed(self) -> bool:
        if self.best is None:
            return False
        if self.lower_open and self.lower >= self.floor and self.upper > self.lower:
            return False  # the breakpoint at lower is untried: it may be the threshold
        return self.upper - self.floor <= self.rtol * self.upper

    def proven(self) -> bool:
        return self.best is not None and self.upper - self.lower <= self.rtol * self.upper

    def next_lam(self, tr: _Trial, bp: float, first_open) -> float:
        """The next trial after ``tr`` (``bp``: the breakpoint above ``tr.lam``).

        Newton on ``s*(1/lam)`` from the infeasible side converges quadratically (the
        optimum there is non-degenerate: ``s > 0`` is basic); each Newton point is
        nudged up by ``rtol/4`` so that a converged one certifies, then one trial
        ``rtol/2`` below the certificate closes the bracket with a dual proof. A proof
        reaching a breakpoint moves the trial onto it; bisection is the safeguard.
        """
        rtol, upper, floor = self.rtol, self.upper, self.floor
        self.n_unproven = self.n_unproven + 1 if tr.kind == "unproven" else 0
        if tr.kind == "unproven":  # step up, ever wider, until a trial certifies or proves
            lam = tr.lam * (1 + max(rtol, 1e-9 * 10.0 ** self.n_unproven))
        elif tr.kind == "feasible":
            self.n_down += 1
            if floor == 0.0:
                lam = 0.5 * upper  # not yet below the threshold
            elif self.n_down <= 2:
                lam = upper * (1 - 0.5 * rtol)
            else:
                lam = 0.5 * (floor + upper)
        else:
            self.n_down = 0
            if tr.proof >= bp or tr.newton >= bp:
                lam = first_open(bp) if np.isinf(tr.s) else bp
            else:
                lam = tr.newton * (1 + 0.25 * rtol)
        if self.best is None and (lam >= self.top or not lam == lam
                                  or floor >= self.top * (1 - rtol)):
            return self.top
        if self.lower_open and self.lower >= floor and lam <= self.lower < upper:
            return self.lower  # a proof up to a breakpoint: the breakpoint itself next
        if not floor < lam < upper:
            return 0.5 * upper if floor == 0.0 else 0.5 * (floor + upper)
        return lam


class _Search:
    """One threshold search: the LP, the bracket, the trials (see :func:`threshold`)."""

    def __init__(self, net: ContactNetwork, rtol: float, cert_rtol: float, s_tol: float,
                 s_clear: float, zero_floor: float, time_limit: float | None,
                 options: dict | None, exact: bool) -> None:
        self.t0 = time.perf_counter()
        self.net, self.cone = net, tension_cone(net)
        self.lp = ViolationLP(self.cone, options=options, time_limit=time_limit)
        self.rtol, self.cert_rtol, self.zero_floor = rtol, cert_rtol, zero_floor
        self.s_tol, self.s_clear, self.use_pencil = s_tol, s_clear, exact
        self.bps = np.unique(self.cone.breakpoints)
        self.bracket = _Bracket(top=float(self.bps[-1]), rtol=rtol)
        self.trials: list[tuple[float, str]] = []
        self.proof = ""  # set when the pencil settles the threshold
        self.on_pencil = False  # the best certificate is the pencil's null vector
        self._rejected: set[float] = set()  # candidates certified but not proven
        self._proven: list[float] = []  # trials with a dual proof and a basis
        self.n_exact = 0  # attempts at an exact proof
        self.numerical = False  # a pencil proof rested on the solver's nearest eigenvalue
        #: exact (rational) proofs only for networks up to this many elements
        self.exact_max_elements = 2000
        #: try a pencil only where Newton's next step is below this (relative)
        self.pencil_near = 0.05
        #: a certificate this close below a breakpoint may be a root tied to it, passing
        #: the check only by its tolerance (:meth:`breakpoint_close`): about the reach
        #: ``cert_rtol ** (1/3)`` of a triple root's tolerance certificates
        self.bp_window = 1e-3
        self._bp_tried = False

    def next_breakpoint(self, lam: float) -> float:
        i = int(np.searchsorted(self.bps, lam, side="right"))
        return float(self.bps[i]) if i < self.bps.size else math.inf

    def first_open(self, start: float) -> float:
        return _first_open(self.cone, self.bps, start)

    def evaluate(self, lam: float) -> _Trial:
        """One LP trial at ``lam``, classified by what it proves."""
        zero = self.cone.forced_zeros(lam)
        bp = self.next_breakpoint(lam)
        sol = None
        if not np.all(zero):
            try:
                sol = self.lp.solve(lam, zero)
            except LPError as exc:
                raise LPError(f"{exc} (network: {self.net.identity()})") from None
        if sol is None or sol.status == "infeasible":
            tr = _Trial(lam, "infeasible", proof=bp, newton=bp, s=math.inf,
                        proof_open=math.isfinite(bp))
        else:
            tr = self._classify(lam, sol, zero, bp)
        self.trials.append((lam, tr.kind))
        return tr

    def _classify(self, lam: float, sol: _Solve, zero: np.ndarray, bp: float) -> _Trial:
        mu = 1.0 / lam - sol.s / sol.ds_dmu if sol.ds_dmu > 0 else math.nan
        newton = (1.0 / mu if mu > 0 else math.inf) if mu == mu else math.nan
        T = sol.x[:-1].copy()
        T[zero | (T < self.zero_floor * np.max(T))] = 0.0  # round-off, not tension
        chk = self.cone.check(T, lam, self.cert_rtol)
        if sol.s > self.s_tol and sol.proof >= lam:
            # a dual proof beats a certificate that only holds to cert_rtol
            return _Trial(lam, "infeasible", proof=min(sol.proof, bp), newton=min(newton, bp),
                          s=sol.s, sol=sol, proof_open=sol.proof >= bp)
        if chk.ok:
            own = min(lam, self.cone.own_lam(T, atol=1e-3 * self.cert_rtol * chk.scale))
            own_chk = self.cone.check(T, own, self.cert_rtol) if own < lam else chk
            if not own_chk.ok:  # certified at lam, not at its own value: keep lam
                own, own_chk = lam, chk
            return _Trial(lam, "feasible", T=T, own_lam=own, newton=newton, s=sol.s, sol=sol,
                          check=own_chk)
        if sol.s > self.s_clear:
            return _Trial(lam, "trusted", proof=lam, newton=min(newton, bp), s=sol.s, sol=sol)
        return _Trial(lam, "unproven", s=sol.s, sol=sol)  # near the root: no bound taken

    def run(self, max_solves: int) -> ThresholdResult:
        br = self.bracket
        lam = 0.5 * min(br.top, 7.3 / self.net.N_mean)
        while len(self.trials) < max_solves:
            tr = self.evaluate(lam)
            if tr.kind in ("infeasible", "trusted") and lam >= br.top:
                br.lower = br.top  # above 2/min(xi) no cap binds: balance alone fails
                return self.result("never_locks")
            br.add(tr)
            if tr.kind == "infeasible" and tr.sol is not None:
                self._proven.append(tr.lam)
            if br.closed() or self.settle(tr):
                if not self.breakpoint_close() and not (br.proven() or self.proof):
                    self.exact_close()
                return self.result("locked")
            if tr.kind == "unproven" and br.n_unproven >= 2 and self.exact_close():
                return self.result("locked")
            lam = br.next_lam(tr, self.next_breakpoint(tr.lam), self.first_open)
        raise LPError(
            f"threshold did not converge in {max_solves} LP solves (bracket [{br.lower!r}, "
            f"{br.upper!r}]; network: {self.net.identity()})")

    def exact_close(self) -> bool:
        """Close the bracket by a Farkas proof in rational arithmetic
        (:meth:`ViolationLP.exact_proof`), where floating point has none: next to a
        local lock the certificate's multipliers grow by ``(1 + lam xi/2)/(1 - lam xi/2)``
        per contact and no floating-point proof exists within ``rtol`` of the root.

        The candidates are, in turn, the breakpoint just above the certificate
        (:meth:`breakpoint_close`), the lowest breakpoint ``2/xi`` in the bracket at
        which the best certificate passes the check (a local lock), else the
        certificate's own value; each is proven a hair (``rtol/2``) below
        (:meth:`_prove_below`). True when that closes the bracket.
        """
        br = self.bracket
        if (br.best is None or self.n_exact >= 3
                or self.cone.n_elements > self.exact_max_elements):
            return False
        self.n_exact += 1
        if self.breakpoint_close():
            return True
        T, up = br.best.T, br.upper
        lam, chk = up, br.best.check
        for bp in self.bps[(self.bps >= br.lower) & (self.bps <= up * (1 + 2 * self.cert_rtol))]:
            c = self.cone.check(T, float(bp), self.cert_rtol)
            if c.ok:
                lam, chk = float(bp), c
                break
        return self._prove_below(lam, T, chk, exact_only=True)

    def breakpoint_close(self) -> bool:
        """Try the breakpoint ``bp = 2/xi`` just above the best certificate (within
        ``bp_window``) as the threshold. Where a root of ``s*`` is tied to a breakpoint
        (a local lock upstream of another, as on fibres with equal ``xi``), ``s*``
        vanishes there to order ``k > 1`` and LP tensions pass the check (to
        ``cert_rtol``) up to about ``cert_rtol ** (1/k)`` below it, where the cone is
        exactly {0}: such a certificate is no upper bound. The certificate's tensions
        pass the check at ``bp`` too (caps loosen with ``lam``), so one proof that the
        cone is {0} a hair below ``bp`` makes ``bp`` the threshold, placed exactly.
        Tried once per search; True when it closes the bracket there."""
        br = self.bracket
        if br.best is None or self._bp_tried:
            return False
        up = br.upper
        bp = self.next_breakpoint(up)
        if up in self.bps or not bp <= up * (1 + self.bp_window):
            return False
        self._bp_tried = True
        chk = self.cone.check(br.best.T, bp, self.cert_rtol)
        return chk.ok and self._prove_below(bp, br.best.T, chk)

    def _prove_below(self, lam: float, T: np.ndarray, chk: ConeCheck,
                     exact_only: bool = False) -> bool:
        """Prove the cone {0} a hair (``rtol/2``) below ``lam`` and take ``(lam, T)`` as
        the certificate: by one LP there (a floating-point Farkas proof, unless
        ``exact_only``), else in rational arithmetic (networks up to
        ``exact_max_elements``). True when proven."""
        br = self.bracket
        hair = lam * (1 - 0.5 * self.rtol)
        if hair <= br.lower:
            return False
        if not exact_only:
            below = self.evaluate(hair)
            if below.kind == "infeasible" and below.proof >= hair:
                br.add(below)
                self._take_certificate(lam, T, chk, "")
                return True
        if self.cone.n_elements > self.exact_max_elements:
            return False
        # bases: the hair's own, then from trials ever further below it (a ladder, and
        # the highest proven trials), each solved cold: the first one optimal in exact
        # arithmetic at the hair proves it. Next to a local lock the optimum is
        # degenerate and the float basis near the root is often not exactly optimal,
        # while one from further below is (any basis will do: the proof is recomputed
        # exactly, so the ladder may reach below the proven bound).
        ladder = [lam * (1 - 10.0 ** -k) for k in range(8, 0, -1)]
        tries = [None, *(x for x in ladder if x < hair),
                 *sorted(self._proven, reverse=True)[:4]]
        for at in tries:
            if self.lp.exact_proof(hair, at):
                br.add(_Trial(hair, "infeasible", proof=hair))
                self._take_certificate(lam, T, chk, "exact")
                return True
        return False

    def _take_certificate(self, lam: float, T: np.ndarray, chk: ConeCheck,
                          proof: str) -> None:
        """``(lam, T)`` becomes the best certificate (replacing a pencil's, whose proof
        the new one supersedes)."""
        self.bracket.best = _Trial(lam, "feasible", T=T, own_lam=lam, check=chk)
        self.on_pencil, self.proof = False, proof

    def settle(self, tr: _Trial) -> bool:
        """Try the pencil of ``tr``'s basis: its eigenvalue, certified by its null vector
        and proven by one LP a hair below (or by the pencil). True when that closes
        the bracket."""
        br = self.bracket
        cand = self._candidate(tr)
        if cand is None:
            return False
        lam, T, chk, root = cand
        if lam in self._rejected:
            return False  # this candidate was tried and could not be proven
        pencil_best = _Trial(lam, "feasible", T=T, own_lam=lam, check=chk)
        hair = lam * (1 - 0.5 * self.rtol)
        if hair > br.lower:  # first the trial's own basis, re-evaluated at the hair
            proof = self.lp.basis_proof(tr.sol, hair, self.cone.forced_zeros(hair))
            if proof >= hair:
                bp = self.next_breakpoint(hair)
                br.add(_Trial(hair, "infeasible", proof=min(proof, bp), proof_open=proof >= bp))
        below = None if hair <= br.lower else self.evaluate(hair)
        if below is None or (below.kind == "infeasible" and below.proof >= hair):
            if below is not None:
                br.add(below)
            self._take(pencil_best)
            return True
        if self._pencil_proof(lam, tr, root, below):
            # a lower LP 'certificate' passes the check only by its tolerance: on the
            # proven gap the violation of one basis is positive
            self._take(pencil_best)
            self.proof = ("" if br.proven() else
                          "pencil-numerical" if self.numerical else "pencil")
            return True
        br.add(below)
        self._rejected.add(lam)
        if lam <= br.upper:
            self._take(pencil_best)
        return br.closed()

    def _take(self, best: _Trial) -> None:
        self.bracket.best = best
        self.on_pencil = True

    def _candidate(self, tr: _Trial):
        """``(lam, T, check, root)`` from the pencil of ``tr``'s basis, or None."""
        sol, br = tr.sol, self.bracket
        if (not self.use_pencil or sol is None or sol.support is None
                or tr.proof >= self.next_breakpoint(tr.lam)
                or abs(tr.newton - tr.lam) > self.pencil_near * tr.lam):
            return None  # far from the root, the basis changes before it (cheap test)
        root = pencil_root(*self.lp.pencil(sol), 1.0 / tr.lam, nonneg=True)
        if root is None:
            return None
        lam = 1.0 / root.mu
        # above the best LP certificate by more than its tolerance can move it: no root
        if not br.lower * (1 - 1e-12) <= lam <= br.upper * (1 + math.sqrt(self.cert_rtol)):
            return None
        near = float(self.bps[np.argmin(np.abs(self.bps - lam))])
        if abs(near - lam) <= 1e-12 * lam:
            lam = near  # a root on a breakpoint 2/xi (a local lock), placed exactly
        T = self._tensions(sol.support, root.x)
        if T is None or np.any(T[self.cone.forced_zeros(lam)] > 0):
            return None  # not >= 0, or tension where the cone at lam has exact zeros
        chk = self.cone.check(T, lam, self.cert_rtol)
        return (lam, T, chk, root) if chk.ok else None

    def _pencil_proof(self, lam: float, tr: _Trial, root: PencilRoot, below: _Trial) -> bool:
        """No floating-point dual proof a hair below ``lam`` (``s*`` vanishes to second
        order): prove the gap by one basis instead. An *anchor* trial below ``lam`` has a
        dual proof; its basis's pencil, shifted at the anchor, has ``lam`` as its nearest
        eigenvalue; and that basis is optimal at the hair too (solved warm from it in 0
        iterations, same support). Then ``s = n det P / det B`` of that one basis has no
        root on the gap and is positive at the anchor, so the cone is {0} there."""
        if (_same_basis(tr, below) and tr.kind == "infeasible" and tr.proof >= tr.lam
                and root.nearest and self._no_eig_between(tr, lam)):
            return True  # tr is the anchor
        anchor = self.evaluate(max(self.bracket.lower, lam * (1 - 1e-4)))
        self.bracket.add(anchor)
        if anchor.kind != "infeasible" or anchor.sol is None or anchor.sol.support is None:
            return False
        again = pencil_root(*self.lp.pencil(anchor.sol), 1.0 / anchor.lam)
        if (again is None or not again.nearest or abs(1.0 / again.mu - lam) > 1e-9 * lam
                or not self._no_eig_between(anchor, lam)):
            return False
        if _same_basis(below, anchor):
            return True
        hair = self.evaluate(below.lam)  # warm from the anchor's basis
        if hair.kind == "infeasible":
            self.bracket.add(hair)  # a dual proof after all
        return _same_basis(anchor, hair)

    def _no_eig_between(self, anchor: _Trial, lam: float) -> bool:
        """No eigenvalue of ``anchor``'s pencil between it and ``lam``: counted by a
        dense solve (:func:`polycone.pencil.eigs_between`) where the pencil is small
        enough; above that the shift-invert solver's word is taken and the proof is
        called ``'pencil-numerical'``."""
        n = eigs_between(*self.lp.pencil(anchor.sol), 1.0 / anchor.lam, 1.0 / lam)
        if n is None:
            self.numerical = True
            return True
        return n == 0

    def _tensions(self, support: np.ndarray, x: np.ndarray) -> np.ndarray | None:
        """The pencil's null vector as tensions at ``<T> = 1``, or None if not >= 0."""
        T = np.zeros(self.cone.n_elements)
        T[support] = x * self.cone.n_elements
        top = float(np.max(T))
        if not top > 0 or float(np.min(T)) < -1e-12 * top:
            return None
        T[T < self.zero_floor * top] = 0.0
        return T

    def result(self, status: str) -> ThresholdResult:
        br, cone = self.bracket, self.cone
        best = br.best if status == "locked" else None
        lam = best.own_lam if best is not None else math.inf
        lower = br.lower
        if best is not None and lower > lam:
            if self.on_pencil:
                lower = lam  # a proof past the eigenvalue only by rounding
            else:
                # a certificate below the proven bound only by its tolerance (e.g. at a
                # breakpoint): caps loosen with lam, so it certifies the bound as well
                lam = lower
                best.check = cone.check(best.T, lam, self.cert_rtol)
        resolved = (best is None or lam - lower <= self.rtol * lam
                    or self.proof in ("pencil", "pencil-numerical"))
        if not resolved and (self.use_pencil or not lam - br.soft <= self.rtol * lam):
            # never hand out the upper end of an open bracket as the threshold
            raise LPError(
                f"threshold not resolved: proven bracket [{lower!r}, {lam!r}] and no trial "
                f"with s* > 0 within rtol below it (network: {self.net.identity()})")
        proof = self.proof or ("farkas" if resolved else "none")
        exact = best is not None and (self.on_pencil or bool(np.any(self.bps == lam)))
        return ThresholdResult(
            lam=lam, T=None if best is None else best.T, status=status, lower=lower,
            upper=lam, n_solves=self.lp.n_solves, seconds=time.perf_counter() - self.t0,
            check=None if best is None else best.check,
            n_unproven=sum(k in ("unproven", "trusted") for _, k in self.trials),
            network=self.net.identity(), resolved=resolved, proof=proof, exact=exact,
            trials=self.trials, meta=dict(self.net.meta),
        )


def _same_basis(first: _Trial, then: _Trial) -> bool:
    """``then`` was solved warm from ``first``'s basis in 0 iterations: that basis is
    optimal at both trials."""
    a, b = first.sol, then.sol
    return (a is not None and b is not None and a.support is not None
            and b.support is not None and b.iterations == 0
            and np.array_equal(a.support, b.support) and np.array_equal(a.tight, b.tight))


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
    exact: bool = True,
    method: str = "auto",
) -> ThresholdResult:
    r"""The threshold :math:`\lambda_c` of a network (the paper's
    :math:`\langle\lambda\rangle_c`), certified and proven.

    The threshold is the smallest mean transfer coefficient ``lam`` at which the
    network's tension cone holds a state other than :math:`T = 0`: below it the network
    slides apart, above it it is *locked* (:doc:`/model`, section 4). The result carries
    a certified tension state at ``lam`` and a proven lower end ``lower`` of the
    bracket. Three routes (``method``); :doc:`/explanation/thresholds` explains the
    first two.

    * **LP search** (any network). Each trial ``lam`` solves one LP whose optimum
      ``s*`` is the largest relative violation of the caps over the normalized
      tensions: ``s* > 0`` proves the cone is :math:`\{0\}` there (a Farkas certificate
      from the duals, recomputed from the matrices), otherwise the LP tensions are a
      certified locked state. After each trial that proves :math:`\{0\}`, the
      *pencil* of its optimal basis, the square matrix pencil
      :math:`P(\mu) = P_0 + \mu P_1` (:math:`\mu = 1/\lambda`) of the basis's tight
      rows on its support, whose eigenvalues are where that basis's violation
      vanishes (:mod:`polycone.pencil`), gives a candidate root: its eigenvalue nearest
      the trial. The candidate is taken when its null vector passes the independent
      cone check there and the cone is proven :math:`\{0\}` ``rtol/2`` below it.
    * **Perron route** (every contact on one fibre, free ends: the self-coupled
      fibre). :math:`\lambda_c = 1/\rho(BM)`, the inverse Perron root of a
      matrix-free operator, O(N) per product (:mod:`polycone.perron`). The root is
      bracketed by the *Collatz-Wielandt* bounds
      :math:`\min_i (Ax)_i/x_i \le \rho \le \max_i (Ax)_i/x_i` of any positive vector
      :math:`x`, and the result is resolved when that bracket is within ``rtol``.
    * **Interior point** (``method='ipm'``; any network, taken by ``'auto'`` on
      mid-sized ones). The LP search's violation LP solved by Clarabel's sparse
      interior-point method (:mod:`polycone.ipm`), about O(N) per solve on yarns; its
      optimal face gives the root, its duals a Farkas proof verified from the
      matrices, and its tensions a state that passes the cone check. Where it cannot
      prove the root, the LP search takes over.

    Parameters
    ----------
    net : ContactNetwork
        The network (from :func:`yarn`, :func:`self_coupled_fiber`, :func:`splice`,
        :func:`read_network`, ...). It is not modified.
    rtol : float
        Relative width of the final bracket ``[lower, lam]`` (default 1e-9).
    cert_rtol : float
        Tolerance of the independent check of the returned tensions, relative to
        each contact's largest tension (default 1e-9).
    max_solves : int
        Give up (LPError) after this many LP trials.
    s_tol, s_clear, zero_floor : float
        An LP optimum ``s*`` above ``s_tol`` with a dual proof is infeasible; above
        ``s_clear`` it is taken as infeasible on the solver's word; LP tensions below
        ``zero_floor * max(T)`` are round-off, set to 0.
    time_limit : float, optional
        Seconds per LP solve (LPError when hit).
    options : dict, optional
        Extra HiGHS options.
    exact : bool
        Use the pencil (default); False gives the LP bracket alone (``rtol``-accurate).
    method : {'auto', 'lp', 'perron', 'ipm'}
        ``'auto'`` (default) takes the Perron route wherever it applies, the
        interior-point route (:mod:`polycone.ipm`: Clarabel, about O(N) per solve on
        yarns) on other networks of ``IPM_MIN_ELEMENTS`` to ``IPM_MAX_ELEMENTS``
        elements (where it was measured faster) when no HiGHS ``options`` or
        ``time_limit`` are given, and the HiGHS LP search elsewhere; ``'lp'``,
        ``'perron'`` and ``'ipm'`` force one (``'perron'`` raises ValueError where it
        does not apply). Where the interior-point route cannot prove the threshold
        (``ipm.IPMUnresolved``: e.g. a root on a breakpoint ``2/xi``) the LP search
        takes over, and ``meta['ipm_fallback']`` says why. The Perron result is
        resolved when its Collatz-Wielandt bracket (widened by a rigorous bound on its
        rounding) is within ``rtol``; a bracket within ``PERRON_SOFT_GAP`` (1e-6) but
        not ``rtol`` is returned with ``resolved=False`` (on networks of up to
        ``PERRON_FALLBACK_MAX`` elements ``'auto'`` takes the LP instead), as the LP
        route returns a bracket closed only to its soft gap; a wider one raises
        :class:`polycone.perron.PerronError`. ``s_tol``, ``s_clear``, ``time_limit``,
        ``options`` and ``exact`` concern the LP only.

    Returns
    -------
    ThresholdResult
        ``lam = inf`` with ``status='never_locks'`` when the cone is {0} at every lam.

    Raises
    ------
    LPError
        A solve ended with a status other than optimal/infeasible, no certificate was
        found, or (``exact=True``) the proven bracket did not close: an unresolved
        bracket is never returned as its upper end. The message names the network.

    Notes
    -----
    Where ``s*`` vanishes to second order at the root, no Farkas proof a hair below
    the candidate exists in floating point; the candidate is then proven by the
    pencil (``proof='pencil'``) when (i) the trial it came from has a dual proof,
    (ii) no eigenvalue of the pencil lies between that trial and the candidate (the
    first shift-invert round, shifted at the trial, found the candidate nearest), and
    (iii) the trial's basis is still optimal a hair below the candidate (the LP there
    takes 0 iterations from it, same support), so the violation is
    :math:`s = n \det P / \det B` of one basis on the whole gap, and its only root is
    the candidate (assumed: the basis stays optimal in between, checked at both ends).
    Condition (ii) is counted by a dense eigen-solve of the pencil up to
    ``polycone.pencil.DENSE_COUNT_MAX`` rows; above that it rests on the solver's
    convergence and the proof is called ``'pencil-numerical'``.

    Where floating point has no proof near the root (next to a local lock the
    certificate's multipliers grow by :math:`(1 + \lambda\xi/2) / (1 - \lambda\xi/2)`
    per contact), the bracket is closed by a Farkas certificate verified in rational
    arithmetic (``proof='exact'``, :meth:`ViolationLP.exact_proof`; networks up to
    2000 elements). A proof that reaches a breakpoint :math:`2/\xi` leaves the
    breakpoint itself untested, and it is the next trial: a local lock is feasible
    exactly there.

    Examples
    --------
    >>> from polycone import self_coupled_fiber, tension_cone, threshold, yarn
    >>> r = threshold(yarn(16, 6, 2, seed=1))
    >>> r.status, r.method, r.resolved, r.check.ok
    ('locked', 'lp', True, True)
    >>> q = threshold(yarn(16, 6, 2, seed=1), method="ipm")
    >>> q.method, bool(abs(q.lam - r.lam) <= 1e-9 * r.lam)
    ('ipm', True)
    >>> net = self_coupled_fiber(1000, seed=1)
    >>> p = threshold(net)  # one fibre with free ends: the Perron route
    >>> p.method, p.proof, tension_cone(net).check(p.T, p.lam).ok
    ('perron', 'perron', True)
    >>> bool(p.lam - p.lower <= 1e-12 * p.lam)
    True
    """
    if not (isinstance(net, ContactNetwork)):
        raise TypeError(f"net must be a ContactNetwork, got {type(net).__name__}")
    for name, val in (("rtol", rtol), ("cert_rtol", cert_rtol)):
        if not (0 < float(val) < 1):
            raise ValueError(f"{name} must be in (0, 1), got {val!r}")
    if int(max_solves) < 2:
        raise ValueError(f"max_solves must be >= 2, got {max_solves!r}")
    if method not in ("auto", "lp", "perron", "ipm"):
        raise ValueError(f"method must be 'auto', 'lp', 'perron' or 'ipm', got {method!r}")
    fallback = None
    if method != "lp":
        from .perron import PerronError, applies

        if applies(net):
            # a Perron state whose far-upstream tensions fall below the check's floor can
            # fail its exact part, and a bracket can stay wider than rtol: small networks
            # then take the LP (recorded); forced or large, the Perron answer stands
            keep = method == "perron" or net.n_elements > PERRON_FALLBACK_MAX
            try:
                res = _perron_result(net, float(rtol), float(cert_rtol))
            except PerronError as exc:
                if keep:
                    raise
                fallback = f"{exc}"[:200]
            else:
                if res.resolved or keep:
                    return res
                fallback = (f"Collatz-Wielandt bracket [{res.lower!r}, {res.lam!r}] wider "
                            f"than rtol = {rtol!r}")
        elif method == "perron":
            raise ValueError("method='perron' needs every contact on one fibre and every "
                             f"fibre's ends free (network: {net.identity()})")
    ipm_fallback = None
    if method == "ipm" or (method == "auto" and fallback is None and options is None
                           and time_limit is None
                           and IPM_MIN_ELEMENTS <= net.n_elements <= IPM_MAX_ELEMENTS):
        from .ipm import IPMUnresolved, ipm_threshold

        try:
            return ipm_threshold(net, rtol=float(rtol), cert_rtol=float(cert_rtol))
        except IPMUnresolved as exc:
            ipm_fallback = f"{exc}"[:200]
    search = _Search(net, float(rtol), float(cert_rtol), s_tol, s_clear, zero_floor,
                     time_limit, options, bool(exact))
    res = search.run(int(max_solves))
    if fallback is not None:
        res.meta["perron_fallback"] = fallback
    if ipm_fallback is not None:
        res.meta["ipm_fallback"] = ipm_fallback
    return res


#: Networks (elements) on which ``method='auto'`` takes the interior-point route,
#: measured on yarn(N, 6, 2) (docs/benchmarks.md): equal cost at N = 64..128 (780..1548
#: elements), faster at N = 256..512; at N = 1024 (12300 elements) the interior
#: point's complementarity no longer names the optimal face and the route falls back.
IPM_MIN_ELEMENTS = 2000
IPM_MAX_ELEMENTS = 7000


#: Largest network (elements) on which ``method='auto'`` falls back to the LP when the
#: Perron state fails the independent check (rare: 1 in 200 self-coupled fibres at
#: N = 32, none in 3000 at N >= 1000).
PERRON_FALLBACK_MAX = 20_000
#: Widest relative Collatz-Wielandt bracket that the Perron route returns (with
#: ``resolved=False`` when it is wider than ``rtol``); wider raises PerronError.
PERRON_SOFT_GAP = 1e-6


def _perron_result(net: ContactNetwork, rtol: float, cert_rtol: float) -> ThresholdResult:
    """:func:`threshold` by the Perron route, as a :class:`ThresholdResult`."""
    from .perron import perron_threshold

    pt = perron_threshold(net, tol=min(1e-12, rtol), cert_rtol=cert_rtol)
    root = pt.root
    locked = math.isfinite(pt.lam)
    resolved = not locked or pt.lam - pt.lower <= rtol * pt.lam
    if not resolved and pt.lam - pt.lower > PERRON_SOFT_GAP * pt.lam:
        # as the LP route: a bracket open wider than the soft gap is never handed out
        from .perron import PerronError

        raise PerronError(f"threshold not resolved: the Collatz-Wielandt bracket "
                          f"[{pt.lower!r}, {pt.lam!r}] is wider than rtol = {rtol!r} "
                          f"(network: {net.identity()})")
    # within the soft gap but not rtol (the rigorous rounding bound of long fibres whose
    # signed sums cancel): returned with resolved=False, as the LP route returns a
    # bracket closed by proof only to its soft gap; lam is certified, lower proven
    # exact: only a local lock's breakpoint 2/xi is placed exactly; 1/rho is accurate
    # to the bracket, not to rounding
    return ThresholdResult(
        lam=pt.lam, T=pt.T, status="locked" if locked else "never_locks", lower=pt.lower,
        upper=pt.lam, n_solves=0, seconds=pt.seconds, check=pt.check, network=net.identity(),
        resolved=resolved, proof="perron", exact=locked and root.local_lock >= 0,
        method="perron",
        meta=dict(net.meta) | {"perron": {"n_products": root.n_products,
                                          "block_size": root.block_size,
                                          "n_blocks": root.n_blocks,
                                          "local_lock": root.local_lock}})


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
