"""The violation LP of a cone on HiGHS (highspy): one model, re-solved warm at each ``lam``.

At a trial ``lam`` (``mu = 1/lam``) the *violation LP*

    min s   s.t.   E T = 0,   f (+-mu D T - M T) - s <= 0,   sum T = n_elements,
                   T >= 0 (zero on free ends and on exact forced zeros),   s free,

with ``f = diag(f_c)``, ``f_c`` the power of two nearest ``1/xi_c`` (so that the LP's
coefficients are O(1) and ``mu/xi_c`` whatever decades ``xi`` spans), has an optimum
``s*`` that is positive exactly when the cone is {0}. :class:`ViolationLP` is the HiGHS
back end of the threshold search (:mod:`polycone.lpsearch`): its optimal basis gives
the pencil (:mod:`polycone.pencil`), its duals a Farkas certificate
(:meth:`ViolationLP.infeasibility_bound`), and :meth:`ViolationLP.exact_proof` the
rational proof where floating point has none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ._highs import new_highs, set_options
from .cone import Cone
from .farkas import farkas_verified
from .thresholds import LPError

__all__ = ["ViolationLP", "cap_scale"]


def cap_scale(cone: Cone) -> np.ndarray:
    """``f_c``, the power of two nearest ``1/xi_c``, by which every back end scales the
    cap rows of the violation LP (exact in floating point: the rational proofs see the
    same cone, and both back ends solve the same LP)."""
    return np.ldexp(1.0, -np.round(np.log2(cone.net.xi)).astype(int))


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
        f = self.f = cap_scale(cone)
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
        #: contacts whose caps are rows of the model (None: all): see keep_caps
        self.kept: np.ndarray | None = None
        self.n_cuts = 0  # contacts whose caps solve() put back into the model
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
        while st == hs.HighsModelStatus.kOptimal and self.kept is not None:
            # the relaxation's optimum is the full LP's once no free cap row exceeds s
            cut = self.above_s(np.asarray(self.h.getSolution().col_value), mu, zero)
            if not cut.any():
                break
            self.kept |= cut
            self.n_cuts += int(cut.sum())
            self._basis = self.h.getBasis()  # the cut rows' slacks are basic in it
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
        dead = self._tm_zero(zero)
        if self.kept is not None:
            dead = dead | ~self.kept
        dead = np.concatenate([dead] * 2)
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

    def warm_from(self, lam: float, zero: np.ndarray, T: np.ndarray, s: float,
                  u: np.ndarray, vp: np.ndarray, vm: np.ndarray, z_norm: float) -> bool:
        """Start the next solve at ``lam`` from a vertex found by HiGHS's crossover from
        an interior point of this LP (another back end's optimum: tensions ``T``,
        violation ``s``; multipliers ``u`` of balance, ``vp``/``vm`` of the unscaled
        caps, ``z_norm`` of the normalization, each ``>= 0`` on the caps). The
        interior point of a degenerate optimal face is no basis; crossover moves it
        to one, and the next :meth:`solve` at ``lam`` starts warm from it. True when
        crossover left a valid basis (the next solve decides the rest)."""
        hs = self._hs
        self.h.passModel(self._model(1.0 / lam, zero))
        x = np.append(np.where(zero, 0.0, T), s)
        A = sp.csc_matrix((self._v0 + self._v1 / lam, self._index, self._start),
                          shape=(self.n_row, self.n_col))
        if self.kept is not None:  # free rows carry no multiplier
            vp, vm = np.where(self.kept, vp, 0.0), np.where(self.kept, vm, 0.0)
        # HiGHS's row duals: minus the Lagrange multipliers, on the f-scaled cap rows
        y = -np.concatenate([u, vp / self.f, vm / self.f, [z_norm]])
        point = hs.HighsSolution()
        point.col_value, point.row_value = list(x), list(A @ x)
        point.col_dual, point.row_dual = list(self._cost - A.T @ y), list(y)
        point.value_valid = point.dual_valid = True
        self.h.crossover(point)
        basis = self.h.getBasis()
        self._basis = basis if basis.valid else None
        return self._basis is not None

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
        from .pencil import sparse_lu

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
            # COLAMD: B has the normalization's dense row and s's dense column, on which
            # MMD_ATA's B^T B is dense (measured: 43 s against 0.2 s at yarn N = 1024)
            y_B = sparse_lu(B, permc_spec="COLAMD").solve(c_B)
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
        if sol.status == "infeasible" or sol.support is None:
            return False  # no basis to prove it with (the forced zeros did not cover all)
        return self._exact_farkas(sol, 1 / lam_q, zero)

    def _exact_rows(self, mu_q) -> dict:
        """Every row of ``A0 + mu A1`` as ``{column: fmpq}``, exactly from the stored floats."""
        import flint

        q = lambda v: flint.fmpq(*float(v).as_integer_ratio())  # noqa: E731
        shape = (self.n_row, self.n_col)
        A0, A1 = (sp.csr_matrix(sp.csc_matrix((v, self._index, self._start), shape=shape))
                  for v in (self._v0, self._v1))
        rows: dict = {}
        for i in range(self.n_row):
            row: dict = {}
            for A, f in ((A0, flint.fmpq(1)), (A1, mu_q)):
                lo, hi = A.indptr[i], A.indptr[i + 1]
                for j, v in zip(A.indices[lo:hi], A.data[lo:hi], strict=True):
                    if v != 0:
                        row[int(j)] = row.get(int(j), flint.fmpq(0)) + f * q(v)
            rows[i] = row
        return rows

    def _exact_farkas(self, sol: _Solve, mu_q, zero: np.ndarray) -> bool:
        """The duals of ``sol``'s basis solved exactly at ``mu_q`` (``B^T y = c_B``) and
        their Farkas certificate evaluated exactly: caps' multipliers clipped to
        ``<= 0``, every reduced cost of a tension not in ``zero`` ``> 0``."""
        import flint

        rows = np.append(sol.tight, self.n_row - 1)
        cols = np.append(sol.support, self.n_col - 1)
        exact_rows = self._exact_rows(mu_q)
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
        nc = self.cone.n_contacts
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

    def keep_caps(self, contacts: np.ndarray | None) -> None:
        """Keep only the caps of ``contacts`` (a mask; None: all) as rows of the model.

        The model is then a relaxation: its Farkas certificates prove the full cone
        {0} as they stand (the free rows' multipliers are 0; every proof is verified on
        the full cone anyway), and :meth:`solve` puts back the caps of every contact
        whose free rows its optimum exceeds (:meth:`above_s`) and solves again, warm,
        until none does: the optimum it returns is then the full LP's."""
        self.kept = None if contacts is None else np.asarray(contacts, bool).copy()

    def above_s(self, x: np.ndarray, mu: float, zero: np.ndarray) -> np.ndarray:
        """Contacts outside the model whose scaled cap ``f (mu |D T| - M T)`` at the
        point ``x = (T, s)`` exceeds ``s`` (contacts whose ``T_m`` is forced to zero
        excepted: their caps read ``0 <= s``)."""
        c, T = self.cone, np.where(zero, 0.0, x[:-1])
        excess = self.f * (mu * np.abs(c.D @ T) - c.M @ T)
        return ~self.kept & ~self._tm_zero(zero) & (excess > x[-1])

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
        where the forced zeros change. Independent of the solver's own tolerances:
        the reach is computed in floating point and then verified where it ends (a
        float below the next breakpoint at most) by :func:`polycone.farkas.farkas_verified`
        (a rounding-error bound, exact rationals where floats cannot decide), else at
        ``lam`` itself; a proof at a ``lam`` proves every lower one.
        """
        bound = self._float_bound(y, mu, free)
        if bound == -math.inf:
            return bound
        lam = 1.0 / mu
        bps = self.cone.breakpoints
        nxt = float(np.min(bps[bps > lam], initial=math.inf))
        reach = min(bound * (1 - 1e-12), float(np.nextafter(nxt, 0.0)))
        for at in ([reach] if reach > lam else []) + [lam]:
            if self._verified(y, at, free):
                return bound if at == reach else lam
        return -math.inf

    def _verified(self, y: np.ndarray, lam: float, free: np.ndarray) -> bool:
        """:func:`farkas_verified` of the row duals ``y`` at ``lam``, in its form: the
        balance rows' ``u = -lam y``, the unscaled caps' ``v = -f y`` (``y <= 0``)."""
        nc = self.cone.n_contacts
        u = -lam * y[:nc]
        vp = -self.f * np.minimum(y[nc:2 * nc], 0.0)
        vm = -self.f * np.minimum(y[2 * nc:3 * nc], 0.0)
        return farkas_verified(self.cone, lam, ~free, u, vp, vm)

    def _float_bound(self, y: np.ndarray, mu: float, free: np.ndarray) -> float:
        """The reach of :meth:`infeasibility_bound` in floating point, unverified."""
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
