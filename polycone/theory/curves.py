"""The supercritical curves: max slack through the general solver, paper eq. (3),
local exponents and the scenario tables (:mod:`polycone.theory`).
"""

from __future__ import annotations

import functools

import numpy as np
from scipy import optimize

from ._checks import _check_epsilon
from .critical import Lambda_c
from .solver import MeanFieldSolution, max_slack_kernel, solve_mean_field
from .stretch_slip import _delta_of_epsilon, _stretch_slip_from_delta

SCENARIOS = ("max_slack", "stretch_slip")

# ---------------------------------------------------------------------------------------
# Max slack: exact curve through the general solver
# ---------------------------------------------------------------------------------------


def eq3_max_slack(epsilon: np.ndarray | float) -> np.ndarray:
    """Paper eq. (3): ``N<S>/<T> = 2 sqrt((Lambda/Lambda_c)(Lambda - Lambda_c))``
    ``= 2 sqrt(Lambda_c epsilon (1 + epsilon))`` (small-``w`` perturbation theory)."""
    eps = _check_epsilon(epsilon)
    return 2.0 * np.sqrt(Lambda_c() * eps * (1.0 + eps))


def max_slack_point(w: float, *, p: int = 16, estimate_error: bool = True) -> MeanFieldSolution:
    """Max-slack solution at band half-width ``w`` in ``(0, 1)`` (general solver)."""
    return solve_mean_field(max_slack_kernel(w), p=p, estimate_error=estimate_error)


def _logit(w: np.ndarray) -> np.ndarray:
    return np.log(w / (1 - w))


def _expit(y: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-y))


@functools.cache
def _max_slack_table(p: int) -> tuple[np.ndarray, np.ndarray]:
    """Coarse table ``log epsilon -> logit w`` of the max-slack curve (starting guesses)."""
    y = np.linspace(_logit(1e-4), _logit(1 - 1e-4), 13)
    le = [np.log(max_slack_point(float(_expit(t)), p=p, estimate_error=False).epsilon)
          for t in y]
    return np.array(le), y


def _max_slack_w(epsilon: float, p: int) -> float:
    """Band half-width ``w`` at which the max-slack ``epsilon(w)`` equals ``epsilon``."""
    le, y = _max_slack_table(p)
    target = np.log(epsilon)
    # Outside the table continue with the asymptotic slope: log epsilon ~ 2 |logit w|
    # (epsilon ~ Lambda_c w^2 as w -> 0, epsilon ~ 0.65 / (1 - w)^2 as w -> 1).
    y0 = float(np.interp(target, le, y))
    y0 += (min(target - le[0], 0.0) + max(target - le[-1], 0.0)) / 2

    def g(t: float) -> float:
        sol = max_slack_point(float(_expit(t)), p=p, estimate_error=False)
        return float(np.log(sol.epsilon)) - target

    # Secant on the smooth, monotone g(logit w); brentq as the safety net.
    a, b = y0, y0 + 1e-3
    ga, gb = g(a), g(b)
    for _ in range(30):
        if gb == ga:
            break
        a, b, ga = b, b - gb * (b - a) / (gb - ga), gb
        gb = g(b)
        if abs(gb) < 1e-13 or abs(b - a) < 1e-13:
            return float(_expit(b))
    lo, hi = y0 - 1.0, y0 + 1.0
    while g(lo) > 0:
        lo -= 1.0
    while g(hi) < 0:
        hi += 1.0
    return float(_expit(optimize.brentq(g, lo, hi, xtol=1e-13)))


def max_slack_curve(epsilon: np.ndarray | float, *, p: int = 16) -> np.ndarray:
    """Exact max-slack order parameter ``N<S>/<T>`` at ``epsilon`` (vectorized).

    Each value solves ``epsilon(w) = epsilon`` for the band half-width ``w`` with the
    general solver (a fraction of a second per value); accurate to about ``1e-10``
    relative from ``epsilon = 1e-6`` to ``1e6``.
    """
    eps = _check_epsilon(epsilon)
    out = [max_slack_point(_max_slack_w(float(e), p), p=p, estimate_error=False).slack
           for e in eps.ravel()]
    return np.array(out).reshape(eps.shape)


def _max_slack_exponent(w: float, p: int = 16, step: float = 2e-3) -> float:
    # Fourth-order central differences in y = logit w: truncation ~ step^4, rounding
    # ~ 1e-13 / step, both far below the 1e-3 needed to resolve exponents.
    y = float(_logit(w))
    pts = [max_slack_point(float(_expit(y + k * step)), p=p, estimate_error=False)
           for k in (-2, -1, 1, 2)]
    ls = np.log([r.slack for r in pts])
    le = np.log([r.epsilon for r in pts])

    def d(v: np.ndarray) -> float:
        return (v[0] - 8 * v[1] + 8 * v[2] - v[3]) / (12 * step)

    return d(ls) / d(le)


def local_exponent(scenario: str, epsilon: np.ndarray | float) -> np.ndarray:
    """Local exponent ``d log(N<S>) / d log(epsilon)`` along a scenario's exact curve.

    Parameters
    ----------
    scenario : {"max_slack", "stretch_slip"}
        Stretch and slip is differentiated analytically (implicit function theorem on
        ``P(X) = q(xi)``); max slack by fourth-order central differences in
        ``y = logit w``: ``d log S / d log epsilon = (d log S / dy) / (d log epsilon / dy)``.
    epsilon : array_like
        ``epsilon > 0``.
    """
    return scenario_table(scenario, epsilon)["local_exponent"]


def scenario_table(scenario: str, epsilon: np.ndarray | float) -> dict[str, np.ndarray]:
    """Exact curve of a supercritical scenario at ``epsilon`` (arrays of ``epsilon``'s shape).

    Parameters
    ----------
    scenario : {"max_slack", "stretch_slip"}
    epsilon : array_like
        ``(Lambda - Lambda_c) / Lambda_c > 0``.

    Returns
    -------
    dict
        ``eps``, ``Lambda``, ``w`` (band or core half-width), ``order_parameter``
        (``N<S>/<T>``), ``order_parameter_error`` (error estimate; max slack: solver
        difference ``p`` vs ``p - 4``; stretch and slip: ``0``, closed form to rounding)
        and ``local_exponent``.
    """
    eps = _check_epsilon(epsilon)
    flat = eps.ravel()
    if scenario == "stretch_slip":
        d = _stretch_slip_from_delta(_delta_of_epsilon(flat))
        cols = dict(eps=flat, Lambda=d["Lambda"], w=d["w"], order_parameter=d["slack"],
                    order_parameter_error=np.zeros_like(flat),
                    local_exponent=d["local_exponent"])
    elif scenario == "max_slack":
        rows = []
        for e in flat:
            w = _max_slack_w(float(e), 16)
            sol = max_slack_point(w)
            rows.append((e, sol.Lambda, w, sol.slack, sol.slack_err, _max_slack_exponent(w)))
        arr = np.array(rows, float).reshape(-1, 6)
        cols = dict(zip(("eps", "Lambda", "w", "order_parameter", "order_parameter_error",
                         "local_exponent"),
                        arr.T, strict=True))
    else:
        raise ValueError(f"scenario must be one of {SCENARIOS}, got {scenario!r}")
    return {k: np.asarray(v, float).reshape(eps.shape) for k, v in cols.items()}


