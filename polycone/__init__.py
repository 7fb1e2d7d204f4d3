"""Geometry of feasible-tension cones of friction-held fiber assemblies.

Contact networks and their builders (:mod:`polycone.networks`), the tension cone
(:mod:`polycone.cone`), thresholds by LP (:mod:`polycone.lp`), strength and
progressive failure by LP (:mod:`polycone.failure`), supercritical states
by LP — max slack and random extreme rays (:mod:`polycone.supercritical`) — a plain baseline
(:mod:`polycone.naive`) and the mean-field theory (:mod:`polycone.theory`).
Importing this package loads neither numba, dask nor seaborn.
"""

from .cone import Cone, ConeCheck, tension_cone
from .failure import (
    FailureResult,
    StrengthLP,
    StrengthResult,
    break_element,
    progressive_failure,
    strength,
)
from .lp import LPError, ThresholdResult, threshold
from .naive import naive_threshold
from .networks import (
    ContactNetwork,
    FiberType,
    NetworkError,
    draw_lengths,
    draw_xi,
    length_pmf,
    read_network,
    self_coupled_fiber,
    splice,
    write_network,
    yarn,
)
from .supercritical import (
    EdgeSample,
    MaxSlackLP,
    MaxSlackResult,
    SliceLP,
    edge_rank,
    max_slack,
    random_edges,
    slack_bound,
)

__all__ = [
    "Cone",
    "ConeCheck",
    "ContactNetwork",
    "EdgeSample",
    "FailureResult",
    "FiberType",
    "LPError",
    "MaxSlackLP",
    "MaxSlackResult",
    "NetworkError",
    "SliceLP",
    "StrengthLP",
    "StrengthResult",
    "ThresholdResult",
    "break_element",
    "draw_lengths",
    "draw_xi",
    "edge_rank",
    "length_pmf",
    "max_slack",
    "naive_threshold",
    "progressive_failure",
    "random_edges",
    "read_network",
    "self_coupled_fiber",
    "slack_bound",
    "splice",
    "strength",
    "tension_cone",
    "threshold",
    "write_network",
    "yarn",
]
