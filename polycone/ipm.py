"""Yarn thresholds by a sparse interior-point method (Clarabel), certified and proven.

The violation LP of :mod:`polycone.violation` at ``mu = 1/lam`` (the same LP as the
HiGHS back end's, caps scaled by the same powers of two ``f``),

    min s   s.t.   E T = 0,   sum T = n_elements,   f (+-mu D T - M T) - s <= 0,   T >= 0,

is solved by Clarabel's interior-point method, whose sparse LDL factorization with a
fill-reducing ordering costs about O(N) on a yarn (its constraint graph is
quasi-1D), where the simplex of HiGHS costs about N^2.6. An interior-point answer is
approximate; the threshold is made exact and proven as follows.

* **Search.** ``s*(mu) > 0`` exactly when the cone is {0}. Newton's step on ``s*``
  (envelope theorem: ``ds*/dmu = z^T (dA/dmu) x``) from the highest trial below the
  root, aimed a little below its estimate, brings a trial close below the root; a
  trial whose interior-point duals pass :func:`farkas_verified` raises the proven
  bound (as far as :func:`farkas_reach` carries it across breakpoints). The
  solver's word only steers.
* **Face.** The interior-point optimum is strictly complementary: each tension is
  either clearly positive or has a clearly positive reduced cost, each cap either
  clearly slack or has a clearly positive multiplier. That names the optimal face
  (:class:`Face`), on which the LP's optimum is a linear system solved to rounding:
  its root (where the face's optimum vanishes) is the threshold.
* **Proof.** The interior-point duals, moved onto the face's equations at
  ``root (1 - rtol/4)``, are a Farkas certificate that the cone is {0} there (and
  at every lower ``lam``); :func:`farkas_verified` recomputes it from the cone's
  matrices in floating point with a rounding-error bound and decides the elements
  that floating point cannot in exact rational arithmetic.
* **Certificate.** The interior point's tensions, moved onto the face's rows at the
  root, must pass the independent :meth:`Cone.check <polycone.cone.Cone.check>` at
  ``root (1 + rtol/4)`` (a trial's own state, moved onto balance, may also certify).

Whatever this route cannot certify and prove within ``max_solves`` (a face that the
interior point's complementarity does not name cleanly, as on yarns of more than
about 7000 elements; a double root or a root on a breakpoint ``2/xi`` it cannot
settle) raises :class:`IPMUnresolved`; :func:`polycone.lp.threshold` then takes the
HiGHS route and records why. It does not start cold: the exception's
:class:`Handover` carries the proven bound, any certified state, and the highest
trial below the root, from whose interior point HiGHS's crossover finds a vertex
(:meth:`polycone.violation.ViolationLP.warm_from`) for the LP search's first trial
there (``meta['ipm_handover']``). Above ``FACE_MAX_ELEMENTS`` no face is tried: the
route hands over from its first proven trial near the root.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ._clarabel import new_settings
from .cone import Cone
from .farkas import farkas_reach, farkas_verified
from .thresholds import ThresholdResult
from .violation import cap_scale

__all__ = ["Face", "IPMUnresolved", "IPMViolationLP", "balanced_state", "farkas_reach",
           "farkas_verified", "ipm_threshold"]


class IPMUnresolved(RuntimeError):
    """The interior-point route (``ipm_threshold``) could not certify and prove this
    threshold; ``threshold`` falls back to the HiGHS route on it.

    ``handover`` (:class:`Handover`, or None) is what the route had proven and found,
    for the HiGHS route to start from.

    Examples
    --------
    >>> from polycone import IPMUnresolved, ipm_threshold, yarn
    >>> try:
    ...     ipm_threshold(yarn(16, 6, 2, seed=1), max_solves=1)
    ... except IPMUnresolved as err:
    ...     print(type(err).__name__)
    IPMUnresolved
    """

    def __init__(self, message: str, handover: Handover | None = None) -> None:
        super().__init__(message)
        self.handover = handover


@dataclass
class Handover:
    """What an unresolved interior-point search passes to the HiGHS route: ``lower``,
    a bound proven by a verified Farkas certificate; ``best``, a certified state
    ``(T, own lam, check)`` or None; ``sol``, the highest solve with ``s* > 0`` (the
    nearest below the root by the solver's word), from whose interior point HiGHS's
    crossover finds a vertex; ``n_solves`` and ``iterations`` of the interior point;
    ``est``, Newton's estimate of the root (nan if none), a hint only."""

    lower: float
    best: tuple | None
    sol: IPMSolve | None
    n_solves: int
    iterations: int
    est: float = math.nan


@dataclass
class IPMSolve:
    """One interior-point solve of the violation LP at ``lam``.

    ``T`` is the full tension vector (zero on the forced zeros); ``u``, ``vp``,
    ``vm`` the multipliers of balance and of the ``+``/``-`` caps (one per contact,
    zero where a row was not in the model), in the LP's ``mu`` form; ``z_norm`` the
    normalization's multiplier, ``slack_p``/``slack_m`` the caps' slacks (``inf``
    where a cap was not in the model) and ``zT`` the tensions' reduced costs (``inf``
    on the removed elements ``zero``): with ``T``, ``vp`` and ``vm`` they classify the
    optimal face by strict complementarity (:func:`polished_farkas`).
    """

    lam: float
    status: str
    s: float
    ds_dmu: float
    T: np.ndarray
    u: np.ndarray
    vp: np.ndarray
    vm: np.ndarray
    iterations: int
    seconds: float
    zero: np.ndarray | None = None
    z_norm: float = math.nan
    slack_p: np.ndarray | None = None
    slack_m: np.ndarray | None = None
    zT: np.ndarray | None = None


class IPMViolationLP:
    """The violation LP of a cone, built at each ``lam`` for Clarabel.

    Parameters
    ----------
    cone : Cone
    options : dict, optional
        Clarabel settings over :data:`polycone._clarabel.DEFAULT_SETTINGS` (an unknown
        name raises ``ValueError``).
    """

    def __init__(self, cone: Cone, options: dict | None = None) -> None:
        self.cone = cone
        self.settings = new_settings(options)
        self.E, self.D, self.M = (sp.csc_matrix(x) for x in (cone.E, cone.D, cone.M))
        # the caps scaled as in the HiGHS model: both back ends solve the same LP, so
        # that an interior point here is a point of that model (ViolationLP.warm_from)
        self.f = cap_scale(cone)
        self.n_solves = 0
        self.iterations = 0

    def live_caps(self, zero: np.ndarray) -> np.ndarray:
        """Contacts whose cap can bind: ``T_m`` not forced to zero (a dead cap reads
        ``0 <= s`` and would pin ``s* >= 0``)."""
        c = self.cone
        dead = zero[c.o0] & zero[c.o1]
        if c.net.symmetrized:
            dead &= zero[c.p0] & zero[c.p1]
        return ~dead

    def solve(self, lam: float, zero: np.ndarray) -> IPMSolve:
        """Solve at ``lam`` with the elements in ``zero`` removed."""
        import clarabel

        t0 = time.perf_counter()
        mu = 1.0 / lam
        free = np.flatnonzero(~zero)
        nf = free.size
        E, D, M = self.E[:, free], self.D[:, free], self.M[:, free]
        bal = np.flatnonzero(np.diff(E.tocsr().indptr) > 0)
        live = np.flatnonzero(self.live_caps(zero))
        nb, nl = bal.size, live.size
        fl = sp.diags(self.f[live])
        Dl, Ml = fl @ D[live], fl @ M[live]
        col_s = sp.csc_matrix(np.concatenate([np.zeros(nb + 1), -np.ones(2 * nl),
                                              np.zeros(nf)])[:, None])
        A = sp.hstack([sp.vstack([E[bal], sp.csr_matrix(np.ones((1, nf))), mu * Dl - Ml,
                                  -mu * Dl - Ml, -sp.identity(nf)]), col_s], format="csc")
        b = np.zeros(A.shape[0])
        b[nb] = self.cone.n_elements
        q = np.zeros(nf + 1)
        q[-1] = 1.0
        cones = [clarabel.ZeroConeT(nb + 1), clarabel.NonnegativeConeT(2 * nl + nf)]
        P = sp.csc_matrix((nf + 1, nf + 1))
        sol = clarabel.DefaultSolver(P, q, A, b, cones, self.settings).solve()
        self.n_solves += 1
        self.iterations += int(sol.iterations)
        status = str(sol.status)
        x, z, sl = (np.asarray(v, dtype=float) for v in (sol.x, sol.z, sol.s))
        n0 = nb + 1
        zp, zm = z[n0:n0 + nl], z[n0 + nl:n0 + 2 * nl]
        slack_p, slack_m = np.full(self.cone.n_contacts, np.inf), np.full(self.cone.n_contacts,
                                                                             np.inf)
        f = self.f[live]  # multipliers and slacks of the unscaled caps
        slack_p[live], slack_m[live] = sl[n0:n0 + nl] / f, sl[n0 + nl:n0 + 2 * nl] / f
        zT = np.full(self.cone.n_elements, np.inf)
        zT[free] = z[n0 + 2 * nl:]
        Tf = x[:-1]
        # d s*/d mu = z^T (dA/dmu) x: the cap rows' mu D part (envelope theorem)
        dTf = Dl @ Tf
        ds = float(zp @ dTf - zm @ dTf)
        ne, nc = self.cone.n_elements, self.cone.n_contacts
        T = np.zeros(ne)
        T[free] = Tf
        u, vp, vm = np.zeros(nc), np.zeros(nc), np.zeros(nc)
        u[bal] = z[:nb]
        vp[live], vm[live] = zp * f, zm * f
        return IPMSolve(
            lam=float(lam), status=status, s=float(x[-1]), ds_dmu=ds, T=T, u=u, vp=vp, vm=vm,
            iterations=int(sol.iterations), seconds=time.perf_counter() - t0,
            zero=np.asarray(zero, bool).copy(), z_norm=float(z[nb]), slack_p=slack_p,
            slack_m=slack_m, zT=zT)


class Face:
    """The optimal face of the violation LP that an interior-point solve below the
    threshold shows, named by strict complementarity.

    The tight caps (slack below ``cap_ratio`` times the multiplier) carry the
    multipliers; on the support (tension above ``col_ratio`` times its reduced
    cost) the reduced costs vanish. On that face the LP's optimum is a linear
    system, solved here to rounding, where the interior point is accurate only to
    its tolerance.

    Parameters
    ----------
    cone : Cone
    sol : IPMSolve
        A solve with ``s* > 0`` (below the threshold).
    """

    def __init__(self, cone: Cone, sol: IPMSolve, cap_ratio: float = 1.0,
                 col_ratio: float = 1.0) -> None:
        self.cone, self.sol, self.zero = cone, sol, sol.zero
        free = ~sol.zero
        self.bal = np.flatnonzero(np.diff(sp.csr_matrix(cone.E[:, free]).indptr) > 0)
        self.tp = np.flatnonzero(sol.slack_p < cap_ratio * sol.vp)
        self.tm = np.flatnonzero(sol.slack_m < cap_ratio * sol.vm)
        on = sol.T > col_ratio * sol.zT
        self.supp, self.rest = np.flatnonzero(free & on), np.flatnonzero(free & ~on)
        self._E, self._D, self._M = (sp.csr_matrix(x) for x in (cone.E, cone.D, cone.M))

    def rows(self, lam: float) -> sp.csc_matrix:
        """The face's rows of the LP matrix at ``mu = 1/lam``: balance, ``+``, ``-`` caps."""
        mu, tp, tm = 1.0 / float(lam), self.tp, self.tm
        E, D, M = self._E, self._D, self._M
        return sp.vstack([E[self.bal], mu * D[tp] - M[tp], -mu * D[tm] - M[tm]], format="csc")

    def farkas(self, lam: float, rho: float = 1e6):
        """``(u, vp, vm, z_norm)``: Farkas multipliers at ``lam`` (lam form, for
        :func:`farkas_verified`) and the normalization's multiplier, ``-s/n`` of the
        face's optimum (``< 0`` below the threshold, linear in ``mu``).

        The interior-point duals are moved onto the face's equations at ``lam``,
        ``(A(mu)^T z)_j + z_norm = 0`` on the support and the caps' multipliers
        summing to 1, by the correction that least changes them and the other
        elements' reduced costs (weight ``rho``), so that those stay positive; the
        support then keeps the margin ``-z_norm`` to rounding. A candidate only:
        :func:`farkas_verified` decides. None where the system is singular.
        """

        sol, bal, tp, tm = self.sol, self.bal, self.tp, self.tm
        AR = self.rows(lam)
        nb, nz = bal.size, bal.size + tp.size + tm.size + 1
        # the s column: the multipliers of the (f-scaled) caps sum to 1
        f = cap_scale(self.cone)
        caps = sp.csr_matrix(np.concatenate([np.zeros(nb), 1.0 / f[tp], 1.0 / f[tm], [0.0]]))
        Ks = sp.vstack([sp.hstack([AR[:, self.supp].T, np.ones((self.supp.size, 1))]), caps],
                       format="csc")
        Kn = sp.hstack([AR[:, self.rest].T, np.ones((self.rest.size, 1))], format="csc")
        r = np.zeros(Ks.shape[0])
        r[-1] = 1.0
        z = np.concatenate([sol.u[bal], sol.vp[tp], sol.vm[tm], [sol.z_norm]])
        H = sp.identity(nz) + rho * (Kn.T @ Kn)
        z = _refined_min_change(H, Ks, r, z)
        if z is None:
            return None
        nc = self.cone.n_contacts
        u, vp, vm = np.zeros(nc), np.zeros(nc), np.zeros(nc)
        u[bal] = z[:nb] * float(lam)  # the mu form's balance rows, in lam form
        vp[tp], vm[tm] = z[nb:nb + tp.size], z[nb + tp.size:nz - 1]
        return u, vp, vm, float(z[-1])

    def root(self, lam_a: float, lam_b: float, rounds: int = 12) -> float:
        """The ``lam`` where the face's optimum vanishes (``z_norm = 0``, linear in
        ``mu`` at a simple root), by secant steps from ``lam_a`` and ``lam_b``; at a
        double root (the secant then converges linearly, steps shrinking by a
        constant ratio) the steps are extrapolated (Aitken). nan if not found."""
        pts = []
        for lam in (lam_a, lam_b):
            f = self.farkas(lam)
            if f is None:
                return math.nan
            pts.append((1.0 / lam, f[3]))
        steps: list[float] = []
        for _ in range(rounds):
            (m0, z0), (m1, z1) = pts[-2], pts[-1]
            if z1 == z0:
                break
            mu = m1 - z1 * (m1 - m0) / (z1 - z0)
            steps.append(mu - m1)
            if len(steps) >= 2 and steps[-2] != 0:
                ratio = steps[-1] / steps[-2]
                if 0.2 < ratio < 0.9:  # linear convergence: a double root
                    mu = mu + steps[-1] * ratio / (1 - ratio)
            if not mu > 0:
                return math.nan
            f = self.farkas(1.0 / mu)
            if f is None:
                return math.nan
            pts.append((mu, f[3]))
            if abs(mu - m1) <= 1e-15 * mu:
                break
        return 1.0 / pts[-1][0]

    def state(self, lam: float) -> np.ndarray | None:
        """The interior point's tensions moved onto the face's rows at ``lam`` held at
        zero (balance, and the tight caps at equality): the least change on the
        support, normalized to ``<T> = 1``. Only at the face's root (:meth:`root`)
        can such a state be ``> 0`` (the face's Farkas multipliers are ``> 0`` on
        the support elsewhere); there its caps hold strictly at any larger ``lam``.
        A candidate only: :meth:`Cone.check` decides."""
        rows, supp = self.rows(lam), self.supp
        for _ in range(4):  # elements the projection sends to zero leave the support
            # in relative terms (x = t0 y, each row scaled to 1): tensions span decades
            # along a fibre, and the state is checked relative to each contact's own
            t0 = self.sol.T[supp]
            P = rows[:, supp] @ sp.diags(t0)
            scale = np.asarray(abs(P).max(axis=1).todense()).ravel()
            P = sp.diags(1.0 / np.where(scale > 0, scale, 1.0)) @ P
            y = _refined_min_change(sp.identity(supp.size), P.tocsc(), np.zeros(P.shape[0]),
                                    np.ones(supp.size))
            if y is None:
                return None
            x = t0 * y
            keep = x > 1e-12 * float(np.max(x))
            if keep.all():
                break
            supp = supp[keep]
        else:
            return None
        T = np.zeros(self.cone.n_elements)
        T[supp] = x
        return T * (self.cone.n_elements / T.sum())


def _refined_min_change(H: sp.spmatrix, K: sp.spmatrix, r: np.ndarray, x0: np.ndarray):
    """``x`` with ``K x = r`` nearest ``x0`` in the metric ``H`` (``H`` positive
    definite): the augmented system ``[[H, K^T], [K, -eps]]`` (``eps`` tiny: ``K`` may
    have dependent rows), refined until ``K x = r`` to rounding. None if singular."""
    from .pencil import sparse_lu

    n, m = H.shape[0], K.shape[0]
    aug = sp.bmat([[H, K.T], [K, -1e-14 * sp.identity(m)]], format="csc")
    try:
        # quasi-definite: symmetric mode, diagonal pivots (measured: 0.08 s against
        # 2.2 s for the default partial pivoting at yarn N = 512, a tenth of the fill)
        lu = sparse_lu(aug, permc_spec="COLAMD",
                  options={"SymmetricMode": True, "DiagPivotThresh": 0.0})
    except RuntimeError:
        return None
    x = np.array(x0, dtype=float)
    for _ in range(4):
        x = x + lu.solve(np.concatenate([np.zeros(n), r - K @ x]))[:n]
    return x if np.all(np.isfinite(x)) else None


def balanced_state(cone: Cone, T: np.ndarray, zero: np.ndarray,
                   floor: float = 1e-10) -> np.ndarray | None:
    """``T`` (an interior-point state, balance met to the solver's tolerance) moved
    onto the balance rows exactly: the least-squares correction on its support
    ``T > floor max(T)``, ``T - E_S^T (E_S E_S^T)^{-1} E_S T``, normalized to
    ``<T> = 1``. None if the correction leaves a tension ``<= 0`` or the rows are
    dependent."""
    from .pencil import sparse_lu

    T = np.where(zero, 0.0, np.maximum(T, 0.0))
    top = float(np.max(T)) if T.size else 0.0
    if not top > 0:
        return None
    supp = np.flatnonzero(T > floor * top)
    Es = sp.csr_matrix(cone.E[:, supp])
    Es = Es[np.flatnonzero(np.diff(Es.indptr) > 0)]
    out = np.zeros_like(T)
    out[supp] = T[supp]
    try:
        corr = sparse_lu(sp.csc_matrix(Es @ Es.T)).solve(Es @ T[supp])
    except RuntimeError:
        return None
    out[supp] -= Es.T @ corr
    if np.any(out[supp] <= 0):
        return None
    return out * (cone.n_elements / out.sum())


#: Trials whose violation ``s*`` is below this try to certify their state (a local
#: lock is feasible exactly on its breakpoint, where ``s* = 0``).
S_CERTIFY = 1e-7
#: A trial's face is tried for the root when Newton's step from it is below this.
FACE_NEAR = 1e-2
#: Faces of trials this close below the root (relative Newton step) that give no
#: proof and state, at most ``max_faces`` of them, before the route hands over to
#: HiGHS (measured on yarn(N, 6, 2, seed=3): the face closes at the second or third
#: such trial up to N = 512; at N = 1024 no face closes, the interior point's
#: complementarity no longer names it).
FACE_CLOSE = 1e-4
#: Networks above this many elements try no faces (``max_faces=0`` by default): the
#: route hands over to HiGHS from its first proven trial within ``HANDOVER_NEAR`` of
#: Newton's estimate (measured: on yarn(1024, 6, 2, seed=3), 12300 elements, no face
#: closes, each costs 2-4 s).
FACE_MAX_ELEMENTS = 7000
HANDOVER_NEAR = 2e-2


@dataclass
class _Trial:
    lam: float
    kind: str  # 'proven', 'certified', 'open'
    sol: IPMSolve | None = None
    newton: float = math.nan
    own: float = math.inf  # certified: the state's own lam; proven: the proof's reach
    T: np.ndarray | None = None
    check: object = None


class IPMSearch:
    """One interior-point threshold search (see :func:`ipm_threshold`)."""

    def __init__(self, net, rtol: float, cert_rtol: float, max_solves: int,
                 options: dict | None, max_faces: int = 3) -> None:
        from .cone import tension_cone

        self.t0 = time.perf_counter()
        self.net, self.cone = net, tension_cone(net)
        self.lp = IPMViolationLP(self.cone, options)
        self.rtol, self.cert_rtol, self.max_solves = rtol, cert_rtol, max_solves
        self.max_faces = max_faces
        self.bps = np.unique(self.cone.breakpoints)
        self.top = float(self.bps[-1])
        self.lower = 0.0
        self.best: _Trial | None = None  # the certified trial of lowest own lam
        self.below: list[IPMSolve] = []  # solves with s* > 0, for the polished proof
        self.trials: list[tuple[float, str]] = []
        self.down_gap = 1e-6  # relative step below the estimate for a closer face
        self.est, self.est_from = math.nan, -math.inf  # Newton's estimate, from the trial at
        self.est_above = math.inf  # Newton's estimate from the trials above the root
        self._tried: set[float] = set()
        self._finished: set[float] = set()  # below-trials whose face was tried
        self.root = math.nan  # the root of the last face that had one
        self.n_face_failed = 0  # faces near the root that gave no proof and state
        self.proven: list[IPMSolve] = []  # solves whose own duals were a verified proof

    def next_breakpoint(self, lam: float) -> float:
        i = int(np.searchsorted(self.bps, lam, side="right"))
        return float(self.bps[i]) if i < self.bps.size else math.inf

    def trial(self, lam: float) -> _Trial:
        """One interior-point solve at ``lam``: proven, certified or open."""
        zero = self.cone.forced_zeros(lam)
        if np.all(zero):  # balance alone: every element forced to zero, exactly
            tr = _Trial(lam, "proven", newton=self.next_breakpoint(lam))
        else:
            tr = self._classify(lam, zero, self.lp.solve(lam, zero))
        if tr.kind == "proven":  # own: how far the proof reaches (lam at least)
            self.lower = max(self.lower, lam, tr.own if tr.own < math.inf else lam)
        elif tr.kind == "certified" and (self.best is None or tr.own < self.best.own):
            self.best = tr
        self.trials.append((lam, tr.kind))
        self._tried.add(lam)
        return tr

    def _classify(self, lam: float, zero: np.ndarray, sol: IPMSolve) -> _Trial:
        if sol.status not in ("Solved", "AlmostSolved"):
            return _Trial(lam, "open")  # e.g. balance alone infeasible: nothing read
        newton = math.nan
        if sol.ds_dmu > 0:
            mu = 1.0 / lam - sol.s / sol.ds_dmu
            newton = 1.0 / mu if mu > 0 else math.inf
        if sol.s > 0:
            self.below.append(sol)
            if farkas_verified(self.cone, lam, zero, sol.u * lam, sol.vp, sol.vm):
                reach = farkas_reach(self.cone, lam, sol.u * lam, sol.vp, sol.vm)
                self.proven.append(sol)
                return _Trial(lam, "proven", sol, newton, own=reach)
        if sol.s < S_CERTIFY:  # the check decides, whatever the solver's sign
            T = balanced_state(self.cone, sol.T, zero)
            tr = None if T is None else self._certify(lam, T)
            if tr is not None:
                tr.sol, tr.newton = sol, newton
                return tr
        return _Trial(lam, "open", sol, newton)

    def finish(self) -> bool:
        """Close the bracket on the face of the highest trial below the threshold
        (:class:`Face`): the face's root ``lam*`` by secant steps, a Farkas proof
        verified at ``lam* (1 - rtol/4)`` and a state certified at
        ``lam* (1 + rtol/4)``. True when both hold."""
        sol = max(self.below, key=lambda b: b.lam, default=None)
        if (self.max_faces == 0 or sol is None or sol.lam in self._finished
                or not self.est == self.est
                or self.est - sol.lam > FACE_NEAR * self.est):
            return False  # far below, the face changes before the root
        self._finished.add(sol.lam)
        if sol.ds_dmu > 0 and sol.s <= FACE_CLOSE * sol.ds_dmu / sol.lam:
            # close by its own Newton step (the estimate may be a far trial's)
            self.n_face_failed += 1  # undone below when the face closes the bracket
        face = Face(self.cone, sol)
        root = face.root(sol.lam, min(self.est, 0.5 * (sol.lam + self.top)))
        if not (root == root and sol.lam < root < self.top):
            return False
        low, high = root * (1 - 0.25 * self.rtol), root * (1 + 0.25 * self.rtol)
        zero = self.cone.forced_zeros(low)
        if not (np.array_equal(zero, sol.zero) and self.next_breakpoint(sol.lam) > high):
            return False  # a breakpoint on the way: the face's zeros change there
        mult = face.farkas(low)
        if mult is None or not farkas_verified(self.cone, low, zero, *mult[:3]):
            return False
        self.lower = max(self.lower, low)
        self.trials.append((low, "proven"))
        self.root = root  # proven to rtol/4: the trials for a state go just below it
        # exact on the face at the root, the state's caps hold strictly above it
        T = face.state(root)
        tr = None if T is None else self._certify(high, T)
        if tr is not None and (self.best is None or tr.own < self.best.own):
            self.best = tr
            self.trials.append((tr.own, "certified"))
        if self.closed():
            self.n_face_failed = 0
            return True
        return False

    def closed(self) -> bool:
        return self.best is not None and self.best.own - self.lower <= self.rtol * self.best.own

    def _certify(self, lam: float, T: np.ndarray) -> _Trial | None:
        """``T`` checked at its own ``lam`` (at most ``lam``), or None."""
        own = min(lam, self.cone.own_lam(T, atol=1e-3 * self.cert_rtol * float(np.max(T))))
        chk = self.cone.check(T, own, self.cert_rtol)
        if not chk.ok and own < lam:
            own, chk = lam, self.cone.check(T, lam, self.cert_rtol)
        return _Trial(lam, "certified", own=own, T=T, check=chk) if chk.ok else None

    def next_lam(self, tr: _Trial) -> float:
        """Newton on ``s*(mu)``, from the highest trial below the root and from the
        lowest above it (on both sides the step lands above the root), aimed
        ``1e-6`` below the lower of the two estimates (or at 1% of the step while it
        is large), so that the next trial is a close face below the root; once the
        root is proven, trials ever closer below it, for a state."""
        lo = self.lower
        up = self.top if self.best is None else self.best.own
        sol = tr.sol
        reliable = tr.kind == "proven" or (sol is not None and sol.status == "Solved")
        if (reliable and sol is not None and sol.s > 0 and tr.lam < up
                and 0 < tr.newton < math.inf and not tr.lam < self.est_from):
            self.est, self.est_from = tr.newton, tr.lam
        if (sol is not None and sol.s <= 0 and max(lo, self.est_from) < tr.newton < tr.lam
                and tr.lam - tr.newton <= FACE_NEAR * tr.lam):
            self.est_above = min(self.est_above, tr.newton)  # only from close: s* flattens
        if self.root == self.root:
            # the face's root is proven: a trial just below it, whose state is close to
            # a critical one (a far trial's state projects onto the face off the cone)
            self.down_gap *= 0.1
            return self.root * (1 - 10 * self.down_gap)  # below the proof: for a state
        if not self.est == self.est:
            bp = self.next_breakpoint(max(tr.lam, lo))
            lam = min(2.0 * tr.lam, self.est_above, bp if lo >= np.nextafter(bp, 0.0) else math.inf)
        else:
            est = self.est if self.est_above <= self.est_from else min(self.est, self.est_above)
            step = 1.0 - self.est_from / est
            lam = est * (1 - min(1e-6, 0.01 * step))
            bp = self.next_breakpoint(max(tr.lam, lo))
            # a breakpoint the estimate or the proof reaches: a local lock is feasible
            # exactly on it, and the forced zeros change there
            lam = bp if est >= bp or lo >= np.nextafter(bp, 0.0) else lam
        if not lo < lam < up:
            lam = 0.5 * (lo + up) if lo > 0 else 0.5 * up
        for _ in range(60):  # never the same trial twice: it would decide nothing new
            if lam not in self._tried:
                return min(lam, self.top)
            lam = 0.5 * (lam + lo)
        return math.nan

    def run(self):
        lam = 0.5 * min(self.top, 7.3 / self.net.N_mean)
        while self.lp.n_solves < self.max_solves:
            tr = self.trial(lam)
            if tr.kind == "proven" and lam >= self.top:
                return self.result("never_locks")
            if self.finish() or self.closed():
                return self.result("locked")
            lam = self.next_lam(tr)
            if not lam == lam or self.n_face_failed >= max(self.max_faces, 1):
                break
            if self.max_faces == 0 and self.near_proven():
                break  # no faces: hand over from the proven trial near the root
        up = math.inf if self.best is None else self.best.own
        raise IPMUnresolved(f"interior-point route: no proof within rtol below the certificate "
                            f"in {self.lp.n_solves} solves (bracket [{self.lower!r}, {up!r}]; "
                            f"network: {self.net.identity()})", self.handover())

    def near_proven(self) -> bool:
        """A trial with a verified proof within ``HANDOVER_NEAR`` below Newton's
        estimate of the root: its basis, by crossover, is close to the root's."""
        lam = max((s.lam for s in self.proven), default=-math.inf)
        return self.est == self.est and self.est - lam <= HANDOVER_NEAR * self.est

    def handover(self) -> Handover:
        """What this search proved and found (:class:`Handover`)."""
        # the highest trial the interior point put below the root (its sign unproven:
        # the HiGHS route decides it), the closest to the root's basis
        sol = max(self.below, key=lambda b: b.lam, default=None)
        best = None if self.best is None else (self.best.T, self.best.own, self.best.check)
        return Handover(self.lower, best, sol, self.lp.n_solves, self.lp.iterations,
                        self.est)

    def result(self, status: str):
        best = self.best if status == "locked" else None
        lam = best.own if best is not None else math.inf
        if best is not None and lam < self.lower:
            # a certificate below the proof only by the check's tolerance: caps loosen
            # with lam, so it certifies the proven bound as well (as the LP route does)
            lam, best.check = self.lower, self.cone.check(best.T, self.lower, self.cert_rtol)
        lower = self.top if best is None else self.lower
        return ThresholdResult(
            lam=lam, T=None if best is None else best.T, status=status, lower=lower,
            upper=lam, n_solves=self.lp.n_solves, seconds=time.perf_counter() - self.t0,
            check=None if best is None else best.check, network=self.net.identity(),
            resolved=True, proof="farkas", exact=False, method="ipm", trials=self.trials,
            meta=dict(self.net.meta) | {"ipm": {"iterations": self.lp.iterations}})


def ipm_threshold(net, *, rtol: float = 1e-9, cert_rtol: float | None = None,
                  max_solves: int = 24, max_faces: int | None = None,
                  options: dict | None = None):
    """The threshold of ``net`` by interior-point trials, certified and proven.

    Newton on the violation ``s*(mu)`` from below steers Clarabel's trials; the
    optimal face that a trial below the root shows (strict complementarity) is a
    linear system whose root is the threshold. The proof is a Farkas certificate at
    ``root (1 - rtol/4)``, the interior-point duals moved onto the face's equations
    and verified from the cone's matrices (rounding-error bound, exact rationals
    where floats cannot decide); the certificate is the interior point's state moved
    onto the face at the root, which must pass ``Cone.check`` at
    ``root (1 + rtol/4)``. So ``proof='farkas'``, ``exact=False`` (``lam`` is the
    certificate's own value, within ``rtol`` of the threshold). See
    ``polycone.ipm`` for the pieces.

    Parameters
    ----------
    net : ContactNetwork
    rtol : float
        Width of the proven bracket relative to ``lam`` (default 1e-9).
    cert_rtol : float, optional
        Tolerance of the state check (default 1e-9, as ``threshold``).
    max_solves : int
        Interior-point solves at most before giving up (``IPMUnresolved``).
    max_faces : int, optional
        Faces of trials close below the root (``FACE_CLOSE``) that may fail to give a
        proof and a state before giving up (``IPMUnresolved``, whose ``handover``
        lets :func:`polycone.lp.threshold` finish on HiGHS from there). Default 3, and
        0 above ``FACE_MAX_ELEMENTS`` elements: no face is tried, and the route hands
        over from its first proven trial within ``HANDOVER_NEAR`` of the root.
    options : dict, optional
        Clarabel settings over the toolkit's (an unknown name raises ``ValueError``).

    Returns
    -------
    ThresholdResult
        ``method='ipm'``; ``meta['ipm']`` has the interior-point iterations.

    Raises
    ------
    IPMUnresolved
        No proof and certificate within ``rtol`` in ``max_solves`` solves (a face
        the complementarity does not name cleanly, a double root or a root on a
        breakpoint ``2/xi``): ``threshold`` then takes the HiGHS route.

    Examples
    --------
    >>> from polycone import ipm_threshold, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> r = ipm_threshold(net)
    >>> lam_lp = threshold(net, method="lp").lam
    >>> r.method, r.resolved, bool(abs(r.lam - lam_lp) < 1e-9 * r.lam)
    ('ipm', True, True)
    """
    from .cone import CERT_RTOL

    cert = CERT_RTOL if cert_rtol is None else float(cert_rtol)
    if max_faces is None:
        max_faces = 0 if net.n_elements > FACE_MAX_ELEMENTS else 3
    return IPMSearch(net, float(rtol), cert, int(max_solves), options, int(max_faces)).run()
