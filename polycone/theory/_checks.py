"""Input checks of :mod:`polycone.theory`.
"""

from __future__ import annotations

import numpy as np

# ---------------------------------------------------------------------------------------
# Input checks
# ---------------------------------------------------------------------------------------


def _check_unit(s: np.ndarray | float, name: str) -> np.ndarray:
    s = np.asarray(s, float)
    if np.any(~np.isfinite(s)) or np.any((s < 0) | (s > 1)):
        raise ValueError(f"{name} must lie in [0, 1]")
    return s


def _check_epsilon(epsilon: np.ndarray | float) -> np.ndarray:
    eps = np.asarray(epsilon, float)
    if np.any(~np.isfinite(eps)) or np.any(eps <= 0):
        raise ValueError("epsilon must be finite and > 0 (supercritical: Lambda > Lambda_c)")
    return eps


def _check_w(w: float, scenario: str) -> float:
    upper = {"max_slack": 1.0, "stretch_slip": 0.5}[scenario]
    w = float(w)
    if not (np.isfinite(w) and 0 <= w < upper):
        raise ValueError(f"w must lie in [0, {upper}) for {scenario}, got {w}")
    return w
