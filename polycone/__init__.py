"""Geometry of feasible-tension cones of friction-held fiber assemblies.

Contact networks (:mod:`polycone.networks`), their builders (:mod:`polycone.builders`)
and file format (:mod:`polycone.netfiles`), the tension cone
(:mod:`polycone.cone`), thresholds by LP (:mod:`polycone.lp`, exact roots from the
locked support's pencil in :mod:`polycone.pencil`), strength and progressive failure by
LP (:mod:`polycone.failure`), supercritical states by LP on the slice ``<T> = 1``
(:mod:`polycone.slicelp`) — max slack (:mod:`polycone.maxslack`) and random extreme rays
(:mod:`polycone.edges`), each proven extreme (:mod:`polycone.extremality`) — the tension
polytope in transfer coordinates with its cycle basis and move tables
(:mod:`polycone.polytope`, sampled by :mod:`ensembles.chains`), a plain baseline
(:mod:`polycone.naive`), the mean-field theory (:mod:`polycone.theory`) and ways of
rewriting a network without changing it (:mod:`polycone.transforms`, for metamorphic
tests). The slice, strength and polytope LPs are built and solved by one LP layer
(:mod:`polycone.lpmodel`).
Importing this package loads neither numba, dask nor seaborn.
"""

from ._version import version as __version__
from .builders import (
    FiberType,
    draw_lengths,
    draw_xi,
    length_pmf,
    self_coupled_fiber,
    splice,
    yarn,
)
from .cone import Cone, ConeCheck, ContactResiduals, tension_cone
from .edges import EdgeSample, random_edges
from .extremality import edge_rank
from .failure import (
    FailureResult,
    StrengthLP,
    StrengthResult,
    break_element,
    progressive_failure,
    strength,
)
from .ipm import IPMUnresolved, ipm_threshold
from .lp import LPError, ThresholdResult, threshold
from .lpmodel import (
    LPInfeasible,
    LPLimitReached,
    LPModel,
    LPSolve,
    LPSolverFailed,
    LPUnbounded,
)
from .maxslack import MaxSlackLP, MaxSlackResult, max_slack, slack_bound
from .naive import NaiveThresholdResult, naive_threshold
from .netfiles import read_network, write_network
from .networks import ContactNetwork, NetworkError
from .polytope import PolytopeError, TensionPolytope, tension_polytope
from .results import Result
from .slicelp import SliceLP
from .transforms import (
    disjoint_union,
    relabel_fibers,
    reverse_fibers,
    scale_xi,
    shuffle_contacts,
    swap_sides,
)

__all__ = [
    "__version__",
    "Cone",
    "ConeCheck",
    "ContactResiduals",
    "ContactNetwork",
    "EdgeSample",
    "FailureResult",
    "FiberType",
    "IPMUnresolved",
    "LPError",
    "LPInfeasible",
    "LPLimitReached",
    "LPModel",
    "LPSolve",
    "LPSolverFailed",
    "LPUnbounded",
    "MaxSlackLP",
    "MaxSlackResult",
    "NaiveThresholdResult",
    "NetworkError",
    "PolytopeError",
    "Result",
    "SliceLP",
    "StrengthLP",
    "StrengthResult",
    "TensionPolytope",
    "ThresholdResult",
    "break_element",
    "draw_lengths",
    "disjoint_union",
    "draw_xi",
    "edge_rank",
    "ipm_threshold",
    "length_pmf",
    "max_slack",
    "naive_threshold",
    "progressive_failure",
    "random_edges",
    "read_network",
    "relabel_fibers",
    "reverse_fibers",
    "scale_xi",
    "self_coupled_fiber",
    "shuffle_contacts",
    "slack_bound",
    "splice",
    "strength",
    "swap_sides",
    "tension_cone",
    "tension_polytope",
    "threshold",
    "write_network",
    "yarn",
]
