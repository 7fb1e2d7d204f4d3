"""Percolation thresholds: :func:`threshold`, the one entry point of every route.

The threshold of a network is ``lam_c = inf{lam : the cone at lam holds a T != 0}``.
The routes: the LP search (:mod:`polycone.lpsearch`, on the HiGHS violation LP of
:mod:`polycone.violation`), the interior-point route (:mod:`polycone.ipm`, Clarabel)
and the Perron route (:mod:`polycone.perron`, one self-coupled fibre). Every result
carries a state that passes :meth:`Cone.check` and a proof that the cone is {0} below
its proven lower end.
"""

from __future__ import annotations

import math

from .cone import CERT_RTOL
from .lpsearch import _Search
from .networks import ContactNetwork
from .thresholds import LPError, ThresholdResult
from .violation import ViolationLP

__all__ = ["LPError", "ThresholdResult", "ViolationLP", "threshold"]


def threshold(
    net: ContactNetwork,
    *,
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
      networks of 2000 elements or more). The LP search's violation LP solved by
      Clarabel's sparse interior-point method (:mod:`polycone.ipm`); its optimal face
      gives the root, its duals a Farkas proof verified from the matrices, and its
      tensions a state that passes the cone check. Where it cannot prove the root, the
      LP search takes over, warm from what the interior point found.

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
        interior-point route (:mod:`polycone.ipm`: Clarabel) on other networks of
        ``IPM_MIN_ELEMENTS`` elements or more (where it was measured faster on yarns;
        ``IPM_MAX_ELEMENTS`` is unbounded) when no HiGHS ``options`` or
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
    ipm_fallback = handover = None
    if method == "ipm" or (method == "auto" and fallback is None and options is None
                           and time_limit is None
                           and IPM_MIN_ELEMENTS <= net.n_elements <= IPM_MAX_ELEMENTS):
        from .ipm import IPMUnresolved, ipm_threshold

        try:
            return ipm_threshold(net, rtol=float(rtol), cert_rtol=float(cert_rtol))
        except IPMUnresolved as exc:
            ipm_fallback, handover = f"{exc}"[:200], exc.handover
    search = _Search(net, float(rtol), float(cert_rtol), s_tol, s_clear, zero_floor,
                     time_limit, options, bool(exact))
    start = None if handover is None else search.seed(handover)
    res = search.run(int(max_solves), start=start)
    if fallback is not None:
        res.meta["perron_fallback"] = fallback
    if ipm_fallback is not None:
        res.meta["ipm_fallback"] = ipm_fallback
    return res



#: Networks (elements) on which ``method='auto'`` takes the interior-point route,
#: measured on yarn(N, 6, 2) (docs/benchmarks.md): equal cost at N = 64..128 (780..1548
#: elements), faster at N = 256..512; from N = 1024 (12300 elements) the interior
#: point's complementarity no longer names the optimal face and the route hands over
#: to HiGHS from a crossover basis (``meta['ipm_handover']``), still faster than
#: HiGHS from cold (5x at N = 1024); no upper end was measured.
IPM_MIN_ELEMENTS = 2000
IPM_MAX_ELEMENTS = math.inf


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
