"""The max-slack state of the tension cone by LP (paper Fig. 5, docs/model.md section 8).

Above a sample's threshold the cone at ``lam`` holds many tension states; the max-slack
one maximizes the total slack on the slice ``P(lam) = cone(lam) ∩ {sum T = n_elements}``
(``<T> = 1``) by the LP

    max sum_c S_c   s.t.   E T = 0,   S_c <= lam M_c T -+ D_c T,   S >= 0,
                           sum T = n_elements,   T >= 0 (0 on forced zeros),

one slack column per contact; at the optimum ``S_c = lam xi_c T_m,c - |D_c T|``, and
``S >= 0`` is what enforces the caps. :func:`max_slack` solves it once,
:class:`MaxSlackLP` re-solves it along a sweep of ``lam``; the model and its numerics
are those of :class:`polycone.slicelp.SliceLP`. :func:`slack_bound` bounds the result
from above.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .cone import CERT_RTOL, Cone, ConeCheck, tension_cone
from .lp import LPError
from .networks import ContactNetwork
from .results import Result
from .slicelp import POLISH_RTOL, ZERO_RTOL, SliceLP, as_net

__all__ = ["MaxSlackLP", "MaxSlackResult", "max_slack", "slack_bound"]


@dataclass(frozen=True)
class MaxSlackResult(Result):
    """Outcome of :func:`max_slack` (a :class:`~polycone.results.Result`).

    Attributes
    ----------
    lam : float
        Mean transfer coefficient of the cone.
    T : ndarray
        The max-slack tensions, normalized to ``<T> = 1``.
    S : ndarray
        Per-contact slack ``S_c`` of ``T`` (recomputed from ``T``, not the LP's columns).
    order_parameter : float
        ``N<S>/<T>`` of ``T`` (:meth:`Cone.order_parameter`). Formerly ``slack``
        (deprecated alias).
    lp_order_parameter : float
        The same from the LP objective; ``|lp_order_parameter - order_parameter|``
        measures solver error. Formerly ``lp_slack`` (deprecated alias).
    bound : float
        :func:`slack_bound` at ``lam``, an upper bound on ``order_parameter``.
    status : str
        ``'optimal'`` (anything else raises).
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

    Examples
    --------
    >>> from polycone import max_slack, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> ms = max_slack(net, 2 * threshold(net).lam)
    >>> ms.status, ms.check.ok, ms.T.shape, ms.S.shape  # per element, per contact
    ('optimal', True, (204,), (96,))
    """

    MESSAGES = {"optimal": "the max-slack LP is optimal and its tensions pass the check"}
    SUCCESS = frozenset({"optimal"})

    lam: float
    T: np.ndarray
    S: np.ndarray
    order_parameter: float
    lp_order_parameter: float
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

    @property
    def n_solves(self) -> int:
        """The solve and its polishing re-solves."""
        return 1 + self.polish_rounds

    @property
    def slack(self) -> float:
        """Deprecated alias of :attr:`order_parameter` (``slack`` is the per-contact
        ``S_c``)."""
        warnings.warn("MaxSlackResult.slack is deprecated: use .order_parameter",
                      DeprecationWarning, stacklevel=2)
        return self.order_parameter

    @property
    def lp_slack(self) -> float:
        """Deprecated alias of :attr:`lp_order_parameter`."""
        warnings.warn("MaxSlackResult.lp_slack is deprecated: use .lp_order_parameter",
                      DeprecationWarning, stacklevel=2)
        return self.lp_order_parameter

    def _fields(self) -> dict:
        # an LP value: its standard error is 0
        return {"order_parameter": self.order_parameter, "order_parameter_se": 0.0,
                "lam": self.lam, "lp_order_parameter": self.lp_order_parameter,
                "bound": self.bound, "max_residual": self.max_residual,
                "mean_error": self.mean_error, "iterations": self.iterations,
                "polish_rounds": self.polish_rounds, "network": self.network}


def slack_bound(cone: Cone, lam: float) -> float:
    """Upper bound on ``N<S>/<T>`` over the cone at ``lam``, from ``S_c <= lam xi_c T_m,c``.

    ``N<S>/<T> <= N lam n_el max_j w_j / (2 n_c)`` with ``w_j`` the column sum of ``M``
    over elements not forced to zero: all tension piled on the element whose fiber is
    over-wrapped at the most (largest ``xi``) contacts. For the self-coupled fiber with
    ``sigma = 0`` and an element over-wrapped at both its contacts this is
    ``lam (N + 1) = 2 Lambda (N + 1) / N``, twice the mean-field asymptote ``Lambda``.

    Examples
    --------
    >>> from polycone import max_slack, slack_bound, tension_cone, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> lam = 2 * threshold(net).lam
    >>> bool(max_slack(net, lam).order_parameter <= slack_bound(tension_cone(net), lam))
    True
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

    Examples
    --------
    A sweep in ``lam`` on one model, each solve warm from the last:

    >>> from polycone import MaxSlackLP, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> lam_c = threshold(net).lam
    >>> lp = MaxSlackLP(net)
    >>> results = lp.sweep([1.5 * lam_c, 2 * lam_c, 3 * lam_c])
    >>> [round(float(r.order_parameter), 3) for r in results]
    [5.125, 8.272, 14.709]
    """

    def __init__(self, net: ContactNetwork | Cone, *, cert_rtol: float = CERT_RTOL,
                 zero_rtol: float = ZERO_RTOL, polish_rtol: float = POLISH_RTOL,
                 max_polish: int = 3, options: dict | None = None,
                 time_limit: float | None = None) -> None:
        self.cone = net if isinstance(net, Cone) else tension_cone(as_net(net))
        self.cert_rtol = float(cert_rtol)
        self.zero_rtol = float(zero_rtol)
        self.polish_rtol = float(polish_rtol)
        self.max_polish = int(max_polish)
        self.lp = SliceLP(self.cone, with_slack=True, options=options, time_limit=time_limit)

    def solve(self, lam: float, *, warm: bool = True, strict: bool = True) -> MaxSlackResult:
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
            lam=float(lam), T=T, S=cone.slack(T, lam),
            order_parameter=cone.order_parameter(T, lam),
            lp_order_parameter=cone.net.N_mean * S_lp / (2 * nc), bound=slack_bound(cone, lam),
            status="optimal", check=chk, mean_error=mean_err, iterations=iters,
            polish_rounds=rounds, seconds=time.perf_counter() - t0, network=cone.net.identity(),
        )

    def sweep(self, lams: Sequence[float], *, warm: bool = False,
              strict: bool = True) -> list[MaxSlackResult]:
        """Solve at each ``lam`` in turn (``warm``: from the previous ``lam``'s basis).

        Warm starts pay between close ``lam`` (measured at N = 2000: 11 iterations from
        epsilon 1e-6 to 1e-4 against 4200 cold) but not across decades at large epsilon
        (the basis is then neither primal nor dual feasible; the decade sweep 1e-6..1e6
        took 6.5 s warm and 3.9 s cold), hence the default.
        """
        return [self.solve(lam, warm=warm, strict=strict) for lam in lams]


def max_slack(net: ContactNetwork, lam: float, *, cert_rtol: float = CERT_RTOL,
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

    Examples
    --------
    More in :doc:`/tutorials/02_supercritical`.

    >>> from polycone import max_slack, threshold, yarn
    >>> net = yarn(32, 6, 2, seed=1)
    >>> lam_c = threshold(net).lam
    >>> ms = max_slack(net, 2 * lam_c)  # eps = 1 above the sample's own threshold
    >>> round(float(ms.order_parameter), 3), ms.check.ok, bool(ms.order_parameter <= ms.bound)
    (7.684, True, True)
    """
    return MaxSlackLP(net, cert_rtol=cert_rtol, zero_rtol=zero_rtol, polish_rtol=polish_rtol,
                      max_polish=max_polish, options=options,
                      time_limit=time_limit).solve(lam, warm=False, strict=strict)
