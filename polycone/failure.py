"""Strength of a locked network and its progressive failure, by LP (HiGHS through highspy).

Definitions (README, "Fibre blends, strength and progressive failure"):

* **Strength** at ``lam``: every element breaks at unit tension, and the strength is the
  largest mean tension the cone holds with no element above it,

      strength(lam) = max <T>   s.t.   T in cone(lam),   0 <= T <= 1,

  ``<T>`` the mean over all elements (docs/model.md, sec. 6), in units of the breaking tension. One
  LP; its optimum is the most even load the friction network can carry. It is 0 exactly
  when the cone is {0} (below the threshold), and otherwise at least ``1 / n_elements``
  (any member scaled to ``max T = 1``). For the periodic yarn the tension carried
  through every cross-section is the same, ``F = sum T / L`` (balance at each column),
  so ``load_per_row = sum T / sum_f N_f = F / m`` is the yarn's load per row.
* **Critical elements**: those at ``T = 1`` (to ``crit_tol``) in the LP's optimum.
* **Progressive failure** (:func:`progressive_failure`): break one critical element,
  chosen by ``rule`` (``'max_tension'``: an element of largest LP tension, i.e. a
  critical one) with a named tie-break (``'random'``: uniform among the ties from
  ``seed``, deterministic for a seed; ``'index'``: the lowest flat element index),
  recompute the strength, repeat until the cone is {0}. Breaking element ``e`` of fibre
  ``f`` cuts the fibre there into two fibres with free ends at the cut
  (:func:`break_element`); in the LP this is the same cone as fixing ``T_e = 0``
  (both new end elements carry nothing), so each recomputation changes one column bound
  (plus the exact zeros it forces, :meth:`Cone.forced_zeros`) and is warm-started by the
  dual simplex from the previous optimal basis, which stays dual feasible. Strengths
  after breaks stay means over the *unbroken* network's elements: a cut adds an element
  that carries nothing, and counting it would lower ``<T>`` with no change in the load
  ``sum T`` (``strength(break_element(net, e))`` is that mean over ``n_elements + 1``).

Every answer's tensions are checked against the cone independently of the solver
(:meth:`Cone.check`, relative to each contact's own tension); the collapse at the end is
proven by a Farkas certificate of the violation LP (:class:`polycone.lp.ViolationLP`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .cone import CERT_RTOL, Cone, ConeCheck, tension_cone
from .lp import LPError, ViolationLP
from .lpmodel import LPModel
from .networks import ContactNetwork
from .results import Result
from .seeds import as_generator

__all__ = [
    "BREAK_RULES",
    "TIE_BREAKS",
    "FailureResult",
    "StrengthLP",
    "StrengthResult",
    "break_element",
    "progressive_failure",
    "strength",
]

BREAK_RULES = ("max_tension",)
TIE_BREAKS = ("random", "index")
#: Elements with ``T >= 1 - CRIT_TOL`` in the LP optimum are critical.
CRIT_TOL = 1e-7
#: Returned tensions below this fraction of max(T) are solver round-off, set to 0 (well
#: below the check's 1e-9 relative to a contact's own tension). Relative, as in
#: :class:`polycone.SliceLP`: the optimum has max(T) = 1, the bound, so the values are
#: those of the tensions.
ZERO_RTOL = 1e-12
#: Tensions below this fraction of max(T) at contacts failing the check are fixed at 0
#: when polishing.
POLISH_RTOL = 1e-7


def _as_cone(net: ContactNetwork | Cone) -> Cone:
    if isinstance(net, Cone):
        return net
    if not isinstance(net, ContactNetwork):
        raise TypeError(f"net must be a ContactNetwork or Cone, got {type(net).__name__}")
    return tension_cone(net)


def _check_lam(lam: float) -> float:
    lam = float(lam)
    if not (math.isfinite(lam) and lam > 0):
        raise ValueError(f"lam must be finite and > 0, got {lam!r}")
    return lam


@dataclass(frozen=True)
class StrengthResult(Result):
    """Outcome of one strength LP (:func:`strength`, :meth:`StrengthLP.solve`), a
    :class:`~polycone.results.Result` (``status`` ``'locked'``: strength > 0, or
    ``'unlocked'``: the cone is {0}; ``n_solves`` 1).

    Attributes
    ----------
    lam : float
    strength : float
        ``max <T>`` over ``cone(lam) ∩ {T <= 1}`` (0 when the cone is {0}), of the
        checked tensions ``T``.
    lp_strength : float
        The raw LP optimum before polishing (:meth:`StrengthLP.solve`); ``strength`` is
        below it by at most the polished-away round-off.
    T : ndarray
        The optimal tensions (``0 <= T <= 1``), round-off below ``ZERO_RTOL max(T)`` set
        to 0.
    critical : ndarray of int
        Flat indices of the elements at ``T = 1`` (to ``CRIT_TOL``), ascending.
    load_per_row : float
        ``sum T / sum_f N_f``; for the periodic yarn the load per row ``F / m``.
    check : ConeCheck or None
        Independent residuals of ``T`` at ``lam`` (None when ``T = 0``).
    iterations : int
        Simplex iterations of this solve.
    seconds : float
    network : str

    Examples
    --------
    >>> from polycone import strength, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> s = strength(net, 1.5 * threshold(net).lam)
    >>> s.locked, bool(s.T.max() <= 1 + 1e-9), round(s.strength, 4)
    (True, True, 0.4706)
    """

    lam: float
    strength: float
    lp_strength: float
    T: np.ndarray = field(repr=False)
    critical: np.ndarray = field(repr=False)
    load_per_row: float
    check: ConeCheck | None
    iterations: int
    seconds: float
    network: str = ""

    MESSAGES = {"locked": "the network holds a load (strength > 0)",
                "unlocked": "the cone is {0}: no load is held"}
    SUCCESS = frozenset(MESSAGES)
    n_solves = 1

    @property
    def locked(self) -> bool:
        return self.strength > 0

    @property
    def status(self) -> str:
        return "locked" if self.locked else "unlocked"

    def _fields(self) -> dict:
        return {"lam": self.lam, "strength": self.strength, "load_per_row": self.load_per_row,
                "n_critical": int(self.critical.size),
                "max_residual": self.check.max_residual if self.check else 0.0,
                "iterations": self.iterations, "network": self.network}


class StrengthLP:
    """``max sum T`` over ``cone(lam) ∩ {0 <= T <= 1}`` in one highspy model.

    Columns: the element tensions, bounds ``[0, 1]`` (``[0, 0]`` on exact forced
    zeros and broken elements). Rows: balance (``n_c``, ``= 0``), ``+`` caps and ``-``
    caps (``<= 0``), each cap row divided by ``1 + lam xi_c`` so that entries are at
    most 1. :meth:`fix_zero` tightens bounds in place; the next :meth:`solve` starts
    from the last optimal basis.

    Examples
    --------
    >>> from polycone import StrengthLP, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> lp = StrengthLP(net, 1.5 * threshold(net).lam)
    >>> s0 = lp.solve()
    >>> broken = lp.fix_zero([int(s0.T.argmax())])  # the most loaded element
    >>> s1 = lp.solve()
    >>> round(s0.strength, 4), round(s1.strength, 4)
    (0.4706, 0.3137)
    """

    def __init__(self, net: ContactNetwork | Cone, lam: float, *, options: dict | None = None,
                 time_limit: float | None = None) -> None:
        self.cone = cone = _as_cone(net)
        self.lam = lam = _check_lam(lam)
        ne = cone.n_elements
        r = 1.0 / (1.0 + lam * cone.net.xi)
        G = cone.caps(lam)
        G = (G.multiply(np.concatenate([r, r])[:, None])).tocsr()
        self.n_T = ne
        self.broken = np.zeros(ne, dtype=bool)
        self.zero = cone.forced_zeros(lam)
        # the layer's defaults: feasibility 1e-10, presolve off, dual simplex (stays
        # warm when bounds tighten)
        self.model = LPModel.from_parts(
            np.ones(ne), [(cone.E, 0.0, 0.0), (G, -np.inf, 0.0)],
            np.zeros(ne), np.where(self.zero, 0.0, 1.0), maximize=True, options=options,
            time_limit=time_limit, what="strength LP")

    @property
    def h(self):
        """The HiGHS solver object of :attr:`model`."""
        return self.model.h

    @property
    def n_solves(self) -> int:
        """HiGHS runs so far, retries included."""
        return self.model.n_solves

    def fix_zero(self, elements: np.ndarray | list[int]) -> np.ndarray:
        """Break ``elements`` (hold them at 0) and fix the zeros that this forces.

        Returns the newly fixed elements (broken ones included)."""
        self.broken[np.asarray(elements, dtype=np.int64)] = True
        zero = self.cone.forced_zeros(self.lam, fixed=self.broken)
        new = np.flatnonzero(zero & ~self.zero).astype(np.int32)
        self.model.set_col_bounds(new, 0.0, 0.0)
        self.zero = zero
        return new

    def cold(self) -> None:
        """Forget the basis: the next :meth:`solve` starts from scratch."""
        self.model.cold()

    def solve(self, *, cert_rtol: float = CERT_RTOL, strict: bool = True,
              max_polish: int = 3) -> StrengthResult:
        """Solve (warm from the last basis) and check the tensions independently.

        A basic solution within HiGHS's tolerance may carry tensions of order 1e-10 where
        the exact vertex has none, which fail the contact-relative check; then the
        tensions below ``POLISH_RTOL max(T)`` at the failing contacts are fixed at 0 and the LP
        re-solved (up to ``max_polish`` rounds; bounds restored afterwards), as
        :meth:`polycone.slicelp.SliceLP.solve_checked` does. Polishing only removes
        states, so the certified strength is a lower bound of the raw optimum
        (``StrengthResult.lp_strength``). Raises :class:`LPError` unless optimal, or
        (``strict``) when the tensions still fail the check.
        """
        t0 = time.perf_counter()
        if np.all(self.zero):
            return self._result(np.zeros(self.n_T), None, 0, t0, 0.0)
        T, iters = self._run()
        lp_strength = float(T.mean())
        held = np.zeros(self.n_T, dtype=bool)
        chk = None
        try:
            for rounds in range(max_polish + 1):
                if T.mean() < 0.5 / self.n_T:  # no member: any has <T> >= 1/n at max T = 1
                    T[:] = 0.0
                    chk = None
                    break
                chk = self.cone.check(T, self.lam, cert_rtol)
                small = (self._at_failing(T, cert_rtol) & (T < POLISH_RTOL * float(T.max()))
                         & ~self.zero & ~held)
                if chk.ok or rounds == max_polish or not np.any(small):
                    break
                idx = np.flatnonzero(small).astype(np.int32)
                self.model.set_col_bounds(idx, 0.0, 0.0)
                held |= small
                T, it = self._run()
                # a basic column fixed at 0 may come back within the solver's tolerance
                # of 0 (1e-12 is feasible to HiGHS): it is 0
                T[held] = 0.0
                iters += it
        finally:
            self.model.set_col_bounds(np.flatnonzero(held), 0.0, 1.0)
        if strict and chk is not None and not chk.ok:
            raise LPError(f"strength tensions fail the independent check at lam = "
                          f"{self.lam!r}: {chk.worst}; network: {self.cone.net.identity()}")
        return self._result(T, chk, iters, t0, lp_strength)

    def _run(self) -> tuple[np.ndarray, int]:
        """One solve (the layer's retry rule where it has no verdict): cleaned tensions,
        simplex iterations."""
        rec = self.model.solve(where=f" at lam = {self.lam!r}",
                               note=f"; network: {self.cone.net.identity()}")
        T = np.clip(rec.x, 0.0, 1.0)
        T[self.zero | (T < ZERO_RTOL * float(T.max(initial=0.0)))] = 0.0
        return T, rec.iterations

    def _at_failing(self, T: np.ndarray, rtol: float) -> np.ndarray:
        """Elements at contacts whose balance or cap residual exceeds ``rtol``
        (:meth:`Cone.failing_contacts`, the rule :class:`polycone.SliceLP` polishes by)."""
        return self.cone.elements_at(self.cone.failing_contacts(T, self.lam, rtol))

    def _result(self, T: np.ndarray, chk: ConeCheck | None, iters: int,
                t0: float, lp_strength: float) -> StrengthResult:
        net = self.cone.net
        return StrengthResult(
            lam=self.lam, strength=float(T.mean()), lp_strength=lp_strength, T=T,
            critical=np.flatnonzero(T >= 1 - CRIT_TOL), load_per_row=float(T.sum() / net.N.sum()),
            check=chk, iterations=iters, seconds=time.perf_counter() - t0,
            network=net.identity())


def strength(net: ContactNetwork | Cone, lam: float, *, cert_rtol: float = CERT_RTOL,
             options: dict | None = None, time_limit: float | None = None) -> StrengthResult:
    """Strength of ``net`` at ``lam``: ``max <T>`` over ``cone(lam) ∩ {T <= 1}``.

    Unit breaking tension per element; ``<T>`` is the mean over all elements
    (docs/model.md, section 6).
    0 below the threshold (the cone is {0}). See the module docstring.

    Raises
    ------
    LPError
        HiGHS did not report optimal, or the tensions fail the independent check.

    Examples
    --------
    More in :doc:`/howto/blends_failure`.

    >>> from polycone import strength, threshold, yarn
    >>> net = yarn(32, 6, 2, seed=1)
    >>> s = strength(net, 1.5 * threshold(net).lam)
    >>> round(s.strength, 4), s.check.ok  # max mean tension with every element <= 1
    (0.5011, True)
    """
    return StrengthLP(net, lam, options=options, time_limit=time_limit).solve(cert_rtol=cert_rtol)


def break_element(net: ContactNetwork, element: int) -> ContactNetwork:
    """The network with element ``element`` (flat index) broken.

    Element ``e`` of fibre ``f`` (between its contacts ``e`` and ``e + 1``) is cut:
    contacts ``1..e`` stay on fibre ``f``, which gets a free end; contacts
    ``e+1..N_f`` move, renumbered from 1, to a new fibre ``n_fibers`` with a free start.
    An end element (``e = 0`` or ``N_f``) only frees that end. Other labels are kept.

    Examples
    --------
    More in :doc:`/howto/blends_failure`.

    >>> from polycone import break_element, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> cut = break_element(net, 5)  # an inner element of fibre 0: two fibres from one
    >>> net.n_fibers, cut.n_fibers, cut.n_contacts == net.n_contacts
    (12, 13, True)
    """
    el = int(element)
    if not 0 <= el < net.n_elements:
        raise ValueError(f"element must be in 0..{net.n_elements - 1}, got {element!r}")
    off = net.offsets
    f = int(np.searchsorted(off, el, side="right") - 1)
    e, Nf = el - int(off[f]), int(net.N[f])
    N, fs, fe = net.N.copy(), net.free_start.copy(), net.free_end.copy()
    fa, ka, fb, kb = (x.copy() for x in (net.fiber_a, net.k_a, net.fiber_b, net.k_b))
    if e == 0:
        fs[f] = True
    elif e == Nf:
        fe[f] = True
    else:
        new = net.n_fibers
        N[f] = e
        N = np.append(N, Nf - e)
        fs = np.append(fs, True)
        fe = np.append(fe, fe[f])
        fe[f] = True
        for fib, k in ((fa, ka), (fb, kb)):
            moved = (fib == f) & (k > e)
            fib[moved] = new
            k[moved] -= e
    meta = {**net.meta, "breaks": int(net.meta.get("breaks", 0)) + 1}
    return ContactNetwork(N=N, free_start=fs, free_end=fe, fiber_a=fa, k_a=ka, fiber_b=fb,
                          k_b=kb, over_a=net.over_a, xi=net.xi, symmetrized=net.symmetrized,
                          meta=meta)


@dataclass(frozen=True)
class FailureResult(Result):
    """Outcome of :func:`progressive_failure`, a :class:`~polycone.results.Result`
    (``status`` ``'collapsed'`` or ``'stopped'``).

    Attributes
    ----------
    lam : float
    rule, tie_break : str
        How each broken element was chosen.
    strengths : ndarray
        Strength before any break, then after each break (the last is 0 when collapsed).
    breaks : DataFrame
        One row per break, in order: ``step`` (1-based), ``element`` (flat index in the
        original network), ``fiber`` and ``e`` (original fibre and element), ``N_fiber``
        (its original length), ``position = e / N_fiber`` (0 and 1 are the ends),
        ``piece_position`` (the same along the piece between earlier breaks or ends),
        ``n_critical`` (ties at that step), ``strength`` (after the break),
        ``iterations`` (simplex iterations of the recomputation).
    collapsed : bool
        The cone ended {0}.
    proof : str
        How the final cone was shown {0}: ``'forced_zeros'`` (every element an exact
        zero), ``'farkas'`` (a dual certificate recomputed from the matrices),
        ``'solver'`` (HiGHS found balance alone infeasible), ``'unproven'``; ``''`` when
        not collapsed.
    n_elements, n_fibers : int
        Of the unbroken network.
    max_residual : float
        Worst residual of the independent check over all steps (:meth:`Cone.check`).
    n_unchecked : int
        Steps whose tensions failed the check (only with ``strict=False``).
    n_solves, iterations : int
        LP solves and simplex iterations, all steps.
    seconds : float
    network : str

    Examples
    --------
    >>> from polycone import progressive_failure, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> f = progressive_failure(net, 1.5 * threshold(net).lam, seed=0)
    >>> f.n_breaks, round(f.strength, 4), f.collapsed  # slides apart after 2
    (2, 0.4706, True)
    >>> list(f.breaks.columns)[:4]  # one row per break
    ['step', 'element', 'fiber', 'e']
    """

    lam: float
    rule: str
    tie_break: str
    strengths: np.ndarray
    breaks: pd.DataFrame = field(repr=False)
    collapsed: bool
    proof: str
    n_elements: int
    n_fibers: int
    max_residual: float
    n_unchecked: int
    n_solves: int
    iterations: int
    seconds: float
    network: str = ""

    @property
    def n_breaks(self) -> int:
        """Breaks until the cone was {0} (or until stopped)."""
        return int(len(self.breaks))

    @property
    def strength(self) -> float:
        """Strength of the unbroken network."""
        return float(self.strengths[0])

    MESSAGES = {"collapsed": "broken until the cone was {0}",
                "stopped": "stopped before the cone was {0}"}
    SUCCESS = frozenset(MESSAGES)

    @property
    def status(self) -> str:
        return "collapsed" if self.collapsed else "stopped"

    def _fields(self) -> dict:
        s = self.strengths
        return {
            "lam": self.lam, "rule": self.rule, "tie_break": self.tie_break,
            "strength": self.strength,
            "strength_1": float(s[1]) if s.size > 1 else math.nan,
            "n_breaks": self.n_breaks, "collapsed": self.collapsed, "proof": self.proof,
            "breaks_per_fiber": self.n_breaks / self.n_fibers,
            "mean_position": float(self.breaks.position.mean()) if self.n_breaks else math.nan,
            "n_elements": self.n_elements, "n_fibers": self.n_fibers,
            "max_residual": self.max_residual, "n_unchecked": self.n_unchecked,
            "iterations": self.iterations, "network": self.network,
        }


def _pick(candidates: np.ndarray, tie_break: str, rng: np.random.Generator) -> int:
    if tie_break == "index":
        return int(candidates[0])
    return int(candidates[rng.integers(candidates.size)])


def _collapse_proof(cone: Cone, lam: float, zero: np.ndarray) -> str:
    if np.all(zero):
        return "forced_zeros"
    sol = ViolationLP(cone).solve(lam, zero)
    if sol.status == "infeasible":
        return "solver"
    return "farkas" if sol.s > 0 and sol.proof >= lam else "unproven"


def progressive_failure(
    net: ContactNetwork | Cone,
    lam: float,
    *, rule: str = "max_tension",
    tie_break: str = "random",
    seed: int | np.random.SeedSequence | np.random.Generator | None = 0,
    max_breaks: int | None = None,
    warm: bool = True,
    cert_rtol: float = CERT_RTOL,
    strict: bool = True,
    options: dict | None = None,
) -> FailureResult:
    """Break critical elements one at a time until the cone at ``lam`` is {0}.

    Each step breaks an element of largest tension in the strength LP's optimum (all
    are at the unit breaking tension: the critical elements), chosen among ties by
    ``tie_break`` (``'random'``: uniform, from ``seed``; ``'index'``: lowest flat index),
    cuts its fibre there (:func:`break_element`; in the LP, ``T_e = 0`` and the zeros it
    forces) and recomputes the strength, warm from the previous basis (``warm=False``:
    cold solves, for comparison). Strength never increases (each break removes states).

    Parameters
    ----------
    net : ContactNetwork or Cone
    lam : float
        Mean transfer coefficient, held fixed during the failure.
    rule : str
        ``'max_tension'`` (the only rule so far; see ``BREAK_RULES``).
    tie_break : str
        ``'random'`` or ``'index'``.
    seed : int, SeedSequence or Generator
        For ``tie_break='random'``.
    max_breaks : int, optional
        Stop after this many breaks (default: no limit but the number of elements).
    strict : bool
        Raise :class:`LPError` when a step's tensions fail the independent check after
        polishing; with False such steps are counted (``n_unchecked``) and the worst
        residual kept (``max_residual``).

    Returns
    -------
    FailureResult

    Examples
    --------
    More in :doc:`/howto/blends_failure`.

    >>> from polycone import progressive_failure, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> f = progressive_failure(net, 1.5 * threshold(net).lam, seed=0)
    >>> f.collapsed, len(f.strengths), float(f.strengths[-1])  # strength after each break
    (True, 3, 0.0)
    """
    if rule not in BREAK_RULES:
        raise ValueError(f"rule must be one of {BREAK_RULES}, got {rule!r}")
    if tie_break not in TIE_BREAKS:
        raise ValueError(f"tie_break must be one of {TIE_BREAKS}, got {tie_break!r}")
    t0 = time.perf_counter()
    cone = _as_cone(net)
    lam = _check_lam(lam)
    limit = cone.n_elements if max_breaks is None else int(max_breaks)
    if limit < 0:
        raise ValueError(f"max_breaks must be >= 0, got {max_breaks!r}")
    rng = as_generator(seed)
    lp = StrengthLP(cone, lam, options=options)
    res = lp.solve(cert_rtol=cert_rtol, strict=strict)
    steps = [res]
    strengths, rows, iters = [res.strength], [], res.iterations
    off, Nf = cone.net.offsets, cone.net.N
    while res.strength > 0 and len(rows) < limit:
        el = _pick(res.critical, tie_break, rng)
        f = int(np.searchsorted(off, el, side="right") - 1)
        e = el - int(off[f])
        cuts = np.flatnonzero(lp.broken[off[f]:off[f + 1]])
        lo = int(cuts[cuts < e].max()) if np.any(cuts < e) else 0
        hi = int(cuts[cuts > e].min()) if np.any(cuts > e) else int(Nf[f])
        n_crit = int(res.critical.size)
        lp.fix_zero([el])
        if not warm:
            lp.cold()
        res = lp.solve(cert_rtol=cert_rtol, strict=strict)
        steps.append(res)
        iters += res.iterations
        strengths.append(res.strength)
        rows.append({"step": len(rows) + 1, "element": el, "fiber": f, "e": e,
                     "N_fiber": int(Nf[f]), "position": e / Nf[f],
                     "piece_position": (e - lo) / (hi - lo), "n_critical": n_crit,
                     "strength": res.strength, "iterations": res.iterations})
    collapsed = res.strength == 0
    proof = _collapse_proof(cone, lam, lp.zero) if collapsed else ""
    cols = ["step", "element", "fiber", "e", "N_fiber", "position", "piece_position",
            "n_critical", "strength", "iterations"]
    return FailureResult(
        lam=lam, rule=rule, tie_break=tie_break, strengths=np.array(strengths),
        breaks=pd.DataFrame(rows, columns=cols), collapsed=bool(collapsed), proof=proof,
        n_elements=cone.n_elements, n_fibers=cone.net.n_fibers,
        max_residual=max(r.check.max_residual if r.check else 0.0 for r in steps),
        n_unchecked=sum(r.check is not None and not r.check.ok for r in steps),
        n_solves=lp.n_solves + (proof in ("farkas", "solver", "unproven")),
        iterations=iters, seconds=time.perf_counter() - t0, network=cone.net.identity())
