"""Random extreme rays of the tension cone by LP (paper Fig. 5, docs/model.md section 8).

Above a sample's threshold the cone at ``lam`` holds many tension states;
:func:`random_edges` draws extreme rays as optimal vertices of the slice
``P(lam) = cone(lam) ∩ {sum T = n_elements}`` (``<T> = 1``,
:class:`polycone.slicelp.SliceLP`) under random linear objectives ``min c . T``. A
vertex of the slice of a pointed cone is a point on one of its extreme rays, and every
extreme ray meets the slice in a vertex. Each distinct ray is proven extreme
independently of the solver (:mod:`polycone.extremality`); rays that fail are counted
(``EdgeSample.n_failed``), never averaged in.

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
"""

from __future__ import annotations

import contextlib
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ._ipm_start import InteriorStart
from .cone import CERT_RTOL, Cone, tension_cone
from .extremality import ACTIVE_RTOL, RANK_RTOL, active_set, certify, dense_rank, scaled_rows
from .lp import LPError
from .networks import ContactNetwork
from .results import Result
from .seeds import as_generator
from .slicelp import POLISH_RTOL, ZERO_RTOL, SliceLP, as_net

__all__ = ["AUTO_IPM_ELEMENTS", "OBJECTIVES", "STARTS", "EdgeSample", "random_edges"]

Objective = Callable[[np.random.Generator, int], np.ndarray]


@dataclass(frozen=True)
class EdgeSample(Result):
    """Outcome of :func:`random_edges`: ``n`` draws of extreme rays at one ``lam``.

    A :class:`polycone.results.Result`: ``status`` is ``'verified'`` (every draw a
    verified extreme ray), ``'partial'`` (some draws failed, counted in
    :attr:`n_failed` and left out of :attr:`mean`) or ``'failed'`` (none passed);
    ``n_solves`` is the number of draws; ``record()`` gives the mean
    ``order_parameter`` over the verified draws with its standard error.

    Attributes
    ----------
    lam : float
    order_parameter : ndarray, (n,)
        ``N<S>/<T>`` of each draw's ray (``slack`` is its deprecated alias).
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
        The distinct rays at ``<T> = 1``, if kept: the verified float64 tensions
        themselves, so that they pass :meth:`Cone.check` and
        :func:`polycone.extremality.edge_rank` again (float32, as once stored, rounds
        away the tight caps: ``edge_rank`` then finds rank 105 of 114 at yarn N = 16).
    seconds : float
        Wall time, extremality tests included; ``solve_seconds`` is HiGHS alone.
    warm : bool
        The draws were warm-started (``start`` other than ``'cold'``).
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
    start : str
        How each draw's simplex started: ``'ipm'``, ``'warm'`` or ``'cold'``
        (:func:`random_edges`; ``'auto'`` resolved).
    start_time : ndarray or None, (n,)
        Wall seconds of each draw's interior-point guess (in ``solve_time``; 0 where
        none was made).

    Examples
    --------
    >>> from polycone import random_edges, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> e = random_edges(net, 2 * threshold(net).lam, n=8, seed=0)
    >>> e.n, e.n_failed, e.tensions.shape  # 8 verified extreme rays, one per row
    (8, 0, (8, 204))
    >>> e.status, e.success, e.n_solves
    ('verified', True, 8)
    >>> bool(e.mean > 0), bool(e.se > 0)  # mean N<S>/<T> over the rays, its error
    (True, True)
    """

    MESSAGES = {
        "verified": "every draw is an extreme ray that passed the cone check",
        "partial": "some draws failed the extremality test, the cone check or the LP "
                   "(counted in n_failed, left out of the mean)",
        "failed": "no draw passed the extremality test and the cone check",
    }
    SUCCESS = frozenset({"verified", "partial"})

    lam: float
    order_parameter: np.ndarray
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
    start: str = "warm"
    start_time: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.order_parameter.size)

    @property
    def status(self) -> str:
        n_ok = self.n - self.n_failed
        return "verified" if n_ok == self.n else "partial" if n_ok > 0 else "failed"

    @property
    def n_solves(self) -> int:
        """One LP per draw (its polishing re-solves not counted)."""
        return self.n

    @property
    def slack(self) -> np.ndarray:
        """Deprecated alias of :attr:`order_parameter` (``slack`` is the per-contact
        ``S_c``, :meth:`Cone.slack`)."""
        warnings.warn("EdgeSample.slack is deprecated: use .order_parameter",
                      DeprecationWarning, stacklevel=2)
        return self.order_parameter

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
        ok = self.order_parameter[self.extreme]
        return float(ok.mean()) if ok.size else math.nan

    @property
    def se(self) -> float:
        """Standard error of :attr:`mean` (draws are independent given the sample)."""
        ok = self.order_parameter[self.extreme]
        return float(ok.std(ddof=1) / math.sqrt(ok.size)) if ok.size > 1 else math.nan

    @property
    def rays_per_second(self) -> float:
        return self.n / self.seconds if self.seconds > 0 else math.inf

    def _fields(self) -> dict:
        """``order_parameter`` (the mean over the verified draws) with
        ``order_parameter_se``, ``n_edges`` (verified draws), ``lam``, plus own fields
        (``objective``: the cost law's name)."""
        return {"order_parameter": self.mean, "order_parameter_se": self.se,
                "n_edges": int(np.sum(self.extreme)), "n_failed": self.n_failed,
                "n_distinct": self.n_distinct, "lam": self.lam, "objective": self.objective,
                "warm": self.warm, "start": self.start, "rank_test": self.rank_test,
                "n_dense_rank": self.n_dense_rank, "solve_seconds": self.solve_seconds,
                "network": self.network}


def _gaussian(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.standard_normal(n)


def _exponential(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.standard_exponential(n)


#: The named cost laws of :func:`random_edges` (module docstring: the ray distributions).
OBJECTIVES: dict[str, Objective] = {"gaussian": _gaussian, "exponential": _exponential}
RANK_TESTS = ("basis", "svd")
STARTS = ("auto", "ipm", "warm", "cold")
#: ``start='auto'`` takes the interior-point guess from this many free elements on,
#: where most caps can bind (``lam xi_c < 2``): below that size, and where no cap
#: binds (the warm restart's pivots are then cheap), the warm restart was as fast or
#: faster (measured: docs/benchmarks.md, "Random edges").
AUTO_IPM_ELEMENTS = 700


def random_edges(
    net: ContactNetwork | Cone,
    lam: float,
    n: int,
    *,
    seed: int | np.random.SeedSequence | np.random.Generator | None = None,
    objective: str | Objective = "gaussian",
    start: str = "auto",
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
    refactor: bool = True,
) -> EdgeSample:
    """Draw ``n`` extreme rays of the cone at ``lam`` as optimal vertices of its slice.

    Each draw minimizes ``c . T`` over ``cone(lam) ∩ {sum T = n_elements}`` for a fresh
    random ``c`` (i.i.d. over draws) by HiGHS's simplex, from one of three starts
    (``start``): a basis guessed by an interior-point solve of a slightly relaxed slice
    (``'ipm'``, :mod:`polycone._ipm_start`; tens of pivots instead of about a thousand
    at yarn N = 128), the previous optimal basis (``'warm'``, still primal feasible;
    refactored, :meth:`SliceLP.restart`), or none (``'cold'``, the dual simplex). The
    start changes the time only: every draw is the LP optimum for its own costs, so the
    same seed gives the same rays whatever the start (their tensions agree to the
    solver's round-off, not bit for bit). Ray ``r`` is drawn with probability equal to
    the cost law's measure of the set of ``c`` for which ``c . r / sum(r)`` is smallest
    at ``r`` (its normal cone): module docstring, "Which rays are drawn".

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
    start : 'auto', 'ipm', 'warm' or 'cold'
        The simplex start of each draw (above). ``'auto'`` (default): ``'ipm'`` on
        cones of at least :data:`AUTO_IPM_ELEMENTS` free elements where at least half
        the contacts have ``lam xi_c < 2`` (caps that can bind), else ``'warm'``
        (measured: :data:`AUTO_IPM_ELEMENTS`). A draw whose interior-point solve fails
        starts ``'warm'``.
    keep_tensions : bool
        Keep each distinct ray's tensions (float64, as verified) in the result.
    verify : bool
        Run the extremality test on each distinct ray (``rank_test``). If False every
        draw passing the cone check is counted extreme.
    cert_rtol : float
        Tolerance of the cone check (default 1e-9, per contact).
    zero_rtol, active_rtol, rank_rtol : float
        Tolerances of the extremality test (defaults 1e-9, 1e-8, 1e-7; see
        :func:`polycone.extremality.edge_rank`; with ``'basis'`` the certificate's
        condition-number bound is ``1 / rank_rtol``).
    polish_rtol : float
        Near-zero level for polishing draws that fail the check (default 1e-8; see
        :meth:`SliceLP.solve_checked`).
    options : dict, optional
        HiGHS options (see :class:`SliceLP`).
    time_limit : float, optional
        Seconds per solve.
    rank_test : 'basis' or 'svd'
        ``'basis'`` (default): sparse certificate from the optimal basis's square block of
        active rows (a few ms), the dense SVD of :func:`polycone.extremality.edge_rank`
        where it fails; ``'svd'``: the dense SVD on every distinct ray
        (``O(n_support^3)``: 0.4-0.8 s at ``yarn(128)``). See :mod:`polycone.extremality`.
    refactor : bool
        With ``'warm'``: restart each draw from the previous optimal basis passed back to
        HiGHS, refactored with fresh pricing weights (default, :meth:`SliceLP.restart`);
        False continues from the solver's own state after the cost change (the older
        behaviour, kept for benchmarks: ``studies/bench_edges.py``).

    Returns
    -------
    EdgeSample

    Examples
    --------
    More in :doc:`/tutorials/02_supercritical`.

    >>> from polycone import random_edges, threshold, yarn
    >>> net = yarn(32, 6, 2, seed=1)
    >>> edges = random_edges(net, 2 * threshold(net).lam, n=5, seed=0)
    >>> len(edges.order_parameter), bool(edges.extreme.all()), bool(edges.residual.max() < 1e-9)
    (5, True, True)
    >>> edges.tensions.shape  # one verified extreme ray per row, mean tension 1
    (5, 396)
    """
    t0, n = time.perf_counter(), int(n)
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n!r}")
    if rank_test not in RANK_TESTS:
        raise ValueError(f"rank_test must be one of {RANK_TESTS}, got {rank_test!r}")
    if start not in STARTS:
        raise ValueError(f"start must be one of {STARTS}, got {start!r}")
    draw, obj_name = _objective(objective)
    rng = as_generator(seed)
    cone = net if isinstance(net, Cone) else tension_cone(as_net(net))
    lp = _edge_lp(cone, lam, options, time_limit)
    rays = _Rays(cone, float(lam), verify, keep_tensions, zero_rtol, active_rtol, rank_rtol,
                 rank_test)
    starter, log = _Starter(lp, start, refactor), _DrawLog(n)
    with _one_blas_thread():
        for i in range(n):
            c = np.asarray(draw(rng, cone.n_elements), dtype=float)
            if c.shape != (cone.n_elements,):
                raise ValueError(f"objective returned shape {c.shape}, need ({cone.n_elements},)")
            t1 = time.perf_counter()
            out = _solve_draw(lp, c, starter, first=i == 0, cert_rtol=cert_rtol,
                              zero_rtol=zero_rtol, polish_rtol=polish_rtol)
            if out is None:
                log.failed(i, time.perf_counter() - t1, starter.seconds)
                continue
            x, T, chk, iters = out
            basis = starter.basis = lp.basis()
            t2 = time.perf_counter()
            nominated = lp.nominated(basis) if rays.rows is not None else None
            ray, extreme, supp = rays.classify(T, nominated)
            log.store(i, seconds=t2 - t1, verify_seconds=time.perf_counter() - t2,
                      start_seconds=starter.seconds,
                      iterations=iters, ray=ray, ok=extreme and chk.ok,
                      residual=chk.max_residual, support=supp, slack=cone.order_parameter(T, lam),
                      mean_error=abs(float(np.sum(x[:cone.n_elements])) / cone.n_elements - 1))
    return log.sample(lam=float(lam), tensions=rays.tensions(), seconds=time.perf_counter() - t0,
                      warm=starter.start != "cold", start=starter.start, objective=obj_name,
                      network=cone.net.identity(), rank_test=rank_test,
                      n_dense_rank=rays.n_dense)


def _edge_lp(cone: Cone, lam: float, options: dict | None, time_limit: float | None) -> SliceLP:
    """The slice LP of ``random_edges`` at ``lam``, with the local exact check."""
    # the whole-support exact fit stalls on long yarns' rays (N = 512: no answer in
    # 600 s); an edge's exact check is local (Cone.check, exact_scope='local')
    lp = SliceLP(cone, with_slack=False, options=options, time_limit=time_limit,
                 exact_scope="local")
    lp.set_lam(lam, cost=np.zeros(cone.n_elements), keep_basis=False)
    return lp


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


class _Starter:
    """Where each draw's simplex starts (``random_edges``'s ``start``, ``'auto'``
    resolved): sets HiGHS's basis for costs ``c`` and names the simplex to run."""

    def __init__(self, lp: SliceLP, start: str, refactor: bool) -> None:
        if start == "auto":
            n_free = int(np.sum(~lp.zero))
            binding = float(np.mean(lp.lam * lp.cone.net.xi < 2.0))
            start = "ipm" if n_free >= AUTO_IPM_ELEMENTS and binding >= 0.5 else "warm"
        self.lp, self.start, self.refactor = lp, start, refactor
        self.guess = InteriorStart(lp) if start == "ipm" else None
        self.basis = None  # the previous draw's optimal basis (None after a failure)
        self.seconds = 0.0  # the last interior-point guess's wall time

    def prepare(self, c: np.ndarray, first: bool) -> int:
        """Set the start for costs ``c``; return the simplex strategy (1 dual, 4 primal)."""
        self.seconds = 0.0
        if self.guess is not None:
            t = time.perf_counter()
            ok = self.guess.apply(c)
            self.seconds = time.perf_counter() - t
            if ok:
                return 4
        if self.start == "cold" or first or self.basis is None:
            self.lp.cold()
            return 1
        if self.refactor:
            self.lp.restart(self.basis)
        return 4


def _solve_draw(lp: SliceLP, c: np.ndarray, starter: _Starter, first: bool,
                cert_rtol: float, zero_rtol: float, polish_rtol: float):
    """One draw: ``(x, T, check, iterations)``, or None where HiGHS gave up on this
    objective (a failed draw, counted, not averaged; the next draw starts without the
    previous basis). A failure on the first draw is the cone's own (e.g. {0} below
    threshold) and raises."""
    strategy = starter.prepare(c, first)
    lp.set_cost(c)
    try:
        x, T, chk, iters, _ = lp.solve_checked(cert_rtol, zero_rtol, polish_rtol,
                                               strategy=strategy)
    except LPError:
        if first:
            raise
        lp.cold()
        starter.basis = None
        return None
    return x, T, chk, iters


class _Rays:
    """The distinct rays seen so far, each tested for extremality once.

    A ray is known by its signature (support and active caps,
    :func:`polycone.extremality.edge_rank`); it is extreme when the constraints active on
    its support have rank ``n_support - 1`` (exactly: a ray on a 2-face has rank
    ``n_support - 2``), proven
    by the basis certificate (:func:`polycone.extremality.certify`) or, where that fails
    or ``rank_test='svd'``, decided by the dense SVD
    (:func:`polycone.extremality.dense_rank`).
    """

    def __init__(self, cone: Cone, lam: float, verify: bool, keep: bool, zero_rtol: float,
                 active_rtol: float, rank_rtol: float, rank_test: str = "basis") -> None:
        self.cone, self.lam, self.verify, self.keep = cone, lam, verify, keep
        self.zero_rtol, self.active_rtol, self.rank_rtol = zero_rtol, active_rtol, rank_rtol
        self.rank_test = rank_test
        self.rows = scaled_rows(cone, lam) if verify and rank_test == "basis" else None
        self.seen: dict[bytes, tuple[int, bool]] = {}
        self.kept: list[np.ndarray] = []
        self.n_dense = 0  # distinct rays that went to the dense SVD test

    def classify(self, T: np.ndarray, nominated: tuple[np.ndarray, np.ndarray] | None = None
                 ) -> tuple[int, bool, int]:
        """``(ray index, extreme, support size)`` of the draw ``T``; ``nominated`` is
        :meth:`SliceLP.nominated` of the basis that produced it (None: dense test)."""
        supp, act_p, act_m, sig = active_set(self.cone, T, self.lam, self.zero_rtol,
                                          self.active_rtol)
        n_supp = int(supp.sum())
        if sig not in self.seen:  # the rank test runs once per distinct ray
            self.seen[sig] = (len(self.seen), self._extreme(T, supp, act_p, act_m, nominated))
            if self.keep:
                self.kept.append(T.copy())
        ray, extreme = self.seen[sig]
        return ray, extreme, n_supp

    def _extreme(self, T, supp, act_p, act_m, nominated) -> bool:
        if not self.verify:
            return True
        if (self.rows is not None and nominated is not None
                and certify(self.rows, T, supp, act_p, act_m, *nominated, self.rank_rtol)):
            return True
        self.n_dense += 1
        return dense_rank(self.cone, self.lam, supp, act_p, act_m, self.rank_rtol) == supp.sum() - 1

    def tensions(self) -> np.ndarray | None:
        return np.array(self.kept) if self.keep else None


class _DrawLog:
    """Per-draw arrays of :class:`EdgeSample`, filled draw by draw."""

    def __init__(self, n: int) -> None:
        self.slack, self.residual, self.times, self.merr, self.vtimes, self.stimes = (
            np.empty(n) for _ in range(6))
        self.ray, self.iters, self.supp = (np.empty(n, dtype=np.int64) for _ in range(3))
        self.ok = np.empty(n, dtype=bool)

    def failed(self, i: int, seconds: float, start_seconds: float) -> None:
        self.slack[i], self.ray[i], self.ok[i], self.residual[i] = np.nan, -1, False, np.inf
        self.supp[i], self.merr[i], self.iters[i], self.times[i] = 0, np.nan, -1, seconds
        self.vtimes[i], self.stimes[i] = 0.0, start_seconds

    def store(self, i: int, *, seconds: float, verify_seconds: float, start_seconds: float,
              iterations: int,
              ray: int, ok: bool, residual: float, support: int, slack: float,
              mean_error: float) -> None:
        self.times[i], self.iters[i], self.ray[i], self.ok[i] = seconds, iterations, ray, ok
        self.residual[i], self.supp[i], self.slack[i] = residual, support, slack
        self.merr[i], self.vtimes[i], self.stimes[i] = mean_error, verify_seconds, start_seconds

    def sample(self, **fields) -> EdgeSample:
        return EdgeSample(order_parameter=self.slack, ray=self.ray, extreme=self.ok,
                          residual=self.residual, iterations=self.iters, support=self.supp,
                          solve_time=self.times, mean_error=self.merr,
                          solve_seconds=float(self.times.sum()), verify_time=self.vtimes,
                          start_time=self.stimes, **fields)


def _one_blas_thread() -> contextlib.AbstractContextManager:
    """Limit BLAS to one thread for the small dense SVDs of the extremality test: on a
    shared machine a multi-threaded LAPACK is 5-20x slower on these sizes (measured,
    400 x 320: 9 ms single-threaded, 55 ms with 2 threads under load)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # optional: only speed is at stake
        return contextlib.nullcontext()
    return threadpool_limits(1, user_api="blas")
