"""The threshold search of the LP route: trials, the proven bracket, the pencil finish.

Each trial ``lam`` solves the violation LP (:class:`polycone.violation.ViolationLP`):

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
:func:`polycone.lp.threshold`). Trials the LP can neither certify nor prove never move
the proven bound; a result that no proof closes says ``resolved=False``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .cone import Cone, ConeCheck, tension_cone
from .networks import ContactNetwork
from .pencil import PencilRoot, eigs_between, pencil_root
from .thresholds import LPError, ThresholdResult
from .violation import ViolationLP, _Solve

__all__: list[str] = []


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
        self.handover: dict | None = None  # set by seed(): what the interior point passed
        self.hint = math.nan  # the interior point's Newton estimate of the root (seed())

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

    def seed(self, handover) -> float | None:
        """Start from what an unresolved interior-point search proved and found
        (:class:`polycone.ipm.Handover`): its proven bound, its certified state, and
        a warm basis by crossover from its solve nearest below the root, where the
        search then starts (returned; None without such a solve). The bound and the
        state were verified from the cone's matrices; the basis only steers."""
        br = self.bracket
        br.lower = max(br.lower, float(handover.lower))
        if handover.best is not None:
            T, own, chk = handover.best
            br.add(_Trial(own, "feasible", T=T, own_lam=own, check=chk))
        self.hint = float(handover.est)
        sol = handover.sol
        if sol is None:
            return None
        t = time.perf_counter()
        self.lp.warm_from(sol.lam, sol.zero, sol.T, sol.s, sol.u, sol.vp, sol.vm, sol.z_norm)
        self.handover = {"ipm_solves": handover.n_solves, "ipm_iterations": handover.iterations,
                         "crossover_s": time.perf_counter() - t}
        return sol.lam

    def run(self, max_solves: int, start: float | None = None) -> ThresholdResult:
        br = self.bracket
        lam = 0.5 * min(br.top, 7.3 / self.net.N_mean) if start is None else float(start)
        while len(self.trials) < max_solves:
            tr = self.evaluate(lam)
            if tr.kind == "infeasible" and not tr.newton == tr.newton and self.hint == self.hint:
                # no Newton step here (a degenerate vertex's duals): the interior
                # point's estimate, once, a hint that only places the next trial
                tr.newton, self.hint = self.hint, math.nan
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
            trials=self.trials,
            meta=dict(self.net.meta) | ({} if self.handover is None
                                        else {"ipm_handover": self.handover}),
        )



def _same_basis(first: _Trial, then: _Trial) -> bool:
    """``then`` was solved warm from ``first``'s basis in 0 iterations: that basis is
    optimal at both trials."""
    a, b = first.sol, then.sol
    return (a is not None and b is not None and a.support is not None
            and b.support is not None and b.iterations == 0
            and np.array_equal(a.support, b.support) and np.array_equal(a.tight, b.tight))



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
