"""Geometry of feasible-tension cones of friction-held fiber assemblies.

Contact networks and their builders (:mod:`polycone.networks`), the tension cone
(:mod:`polycone.cone`), thresholds by LP (:mod:`polycone.lp`), a plain baseline
(:mod:`polycone.naive`) and the mean-field theory (:mod:`polycone.theory`).
Importing this package loads neither numba, dask nor seaborn.
"""

from .cone import Cone, ConeCheck, tension_cone
from .lp import LPError, ThresholdResult, threshold
from .naive import naive_threshold
from .networks import (
    ContactNetwork,
    NetworkError,
    draw_xi,
    read_network,
    self_coupled_fiber,
    splice,
    write_network,
    yarn,
)

__all__ = [
    "Cone",
    "ConeCheck",
    "ContactNetwork",
    "LPError",
    "NetworkError",
    "ThresholdResult",
    "draw_xi",
    "naive_threshold",
    "read_network",
    "self_coupled_fiber",
    "splice",
    "tension_cone",
    "threshold",
    "write_network",
    "yarn",
]
