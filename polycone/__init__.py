"""Geometry of feasible-tension cones of friction-held fiber assemblies.

Contact networks and their builders (:mod:`polycone.networks`), the tension cone
(:mod:`polycone.cone`), thresholds by LP (:mod:`polycone.lp`), supercritical states
by LP — max slack and random extreme rays (:mod:`polycone.supercritical`) — the tension
polytope in transfer coordinates with its cycle basis and move tables
(:mod:`polycone.polytope`, sampled by :mod:`ensembles.chains`), a plain baseline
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
from .polytope import PolytopeError, TensionPolytope, tension_polytope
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
    "LPError",
    "MaxSlackLP",
    "MaxSlackResult",
    "NetworkError",
    "PolytopeError",
    "SliceLP",
    "TensionPolytope",
    "ThresholdResult",
    "draw_xi",
    "edge_rank",
    "max_slack",
    "naive_threshold",
    "random_edges",
    "read_network",
    "self_coupled_fiber",
    "slack_bound",
    "splice",
    "tension_cone",
    "tension_polytope",
    "threshold",
    "write_network",
    "yarn",
]
