"""The closed forms at criticality (``psi = sgn(s' - s)``): ``x0``, ``Lambda_c``,
``N_lambda_c`` and the critical profile (:mod:`polycone.theory`).
"""

from __future__ import annotations

import functools

import numpy as np
from scipy import optimize, special

from ._checks import _check_unit

# ---------------------------------------------------------------------------------------
# Closed forms at criticality
# ---------------------------------------------------------------------------------------


@functools.cache
def x0() -> float:
    """Root of ``2 x F(x) = 1``, ``F`` Dawson's integral (``x0 ~ 0.924``, dimensionless)."""

    def g(x: float) -> float:
        return 2.0 * x * special.dawsn(x) - 1.0

    x = optimize.brentq(g, 0.5, 1.5, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    # A Newton polish removes brentq's last-ulp bias; F' = 1 - 2 x F gives g' exactly.
    for _ in range(2):
        F = special.dawsn(x)
        x -= g(x) / (2.0 * F + 2.0 * x * (1.0 - 2.0 * x * F))
    return float(x)


def Lambda_c() -> float:
    """Critical ``Lambda_c = 4 x0^2 ~ 3.416`` of eq. (2) with ``psi = sgn(s' - s)``."""
    return 4.0 * x0() ** 2


def N_lambda_c() -> float:
    """Critical ``N lambda_c = 2 Lambda_c ~ 6.83`` (``Lambda = N lambda / 2``)."""
    return 2.0 * Lambda_c()


def critical_profile(s: np.ndarray | float) -> np.ndarray:
    """Critical tension ``T(s) = 2 x0^2 [1 - 2 x F(x)]``, ``x = x0 (2 s - 1)``.

    Normalized to ``int_0^1 T ds = 1`` (since ``int T ds = x0 [F(x) + F(x0)]`` and
    ``2 x0 F(x0) = 1``); ``T(0) = T(1) = 0``.

    Parameters
    ----------
    s : array_like
        Fractional arc length, in ``[0, 1]``.
    """
    s = _check_unit(s, "s")
    x = x0() * (2.0 * s - 1.0)
    return 2.0 * x0() ** 2 * (1.0 - 2.0 * x * special.dawsn(x))


