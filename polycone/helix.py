"""Table I of the paper: the fiber turning angle of a plied thread from a helix model.

The ply centerline is modelled as a helix of diameter ``d/2`` (radius ``d/4``) and
pitch length ``3 lambda_p`` (three plies), where ``d`` is the thread diameter and
``lambda_p`` its apparent pitch. A helix of radius ``a`` and pitch ``P`` has
curvature ``kappa = a / (a^2 + c^2)`` with ``c = P / (2 pi)``; the total turning
angle of a fiber of length ``l`` is estimated as ``Theta ~ kappa l``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["helix_curvature", "table1"]


def helix_curvature(diameter: float | np.ndarray, apparent_pitch: float | np.ndarray
                    ) -> float | np.ndarray:
    """Curvature (1/length, in the inverse unit of the inputs) of the ply centerline."""
    d = np.asarray(diameter, dtype=float)
    p = np.asarray(apparent_pitch, dtype=float)
    if np.any(d <= 0) or np.any(p <= 0):
        raise ValueError("diameter and apparent_pitch must be > 0")
    a, c = d / 4, 3 * p / (2 * math.pi)
    return a / (a * a + c * c)


def table1(*, diameter=(0.23, 0.27), apparent_pitch=(0.30, 0.39), fiber_length=(20.0, 30.0),
           n: int = 200_001, seed: int = 0) -> dict:
    """Ranges of Table I (mm): ``kappa`` and ``Theta = kappa l`` from the 10–90 percentile
    ranges of diameter and pitch (and the fiber length range), as the 10–90 percentiles
    of the derived quantity under independent uniform draws over those ranges, and
    as the extremes over the range corners."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(*diameter, n)
    p = rng.uniform(*apparent_pitch, n)
    ll = rng.uniform(*fiber_length, n)
    k = helix_curvature(d, p)
    corners = [helix_curvature(x, y) for x in diameter for y in apparent_pitch]
    theta = k * ll
    return {
        "kappa_p10_p90": tuple(np.quantile(k, [0.1, 0.9])),
        "kappa_corners": (min(corners), max(corners)),
        "Theta_p10_p90": tuple(np.quantile(theta, [0.1, 0.9])),
        "Theta_corners": (min(corners) * fiber_length[0], max(corners) * fiber_length[1]),
        "paper": {"kappa": (1.7, 2.5), "Theta": (30, 70)},
    }
