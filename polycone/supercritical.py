"""Supercritical states of the tension cone by LP, under their old module name.

The module was split by what each part does; import from the new modules:

* :mod:`polycone.slicelp` — :class:`SliceLP`, the slice ``cone(lam) ∩ {sum T =
  n_elements}`` in one HiGHS model that both LPs below run on;
* :mod:`polycone.maxslack` — :func:`max_slack`, :class:`MaxSlackLP`,
  :class:`MaxSlackResult`, :func:`slack_bound`;
* :mod:`polycone.edges` — :func:`random_edges`, :class:`EdgeSample`, ``OBJECTIVES``;
* :mod:`polycone.extremality` — :func:`edge_rank` and the basis certificate.

This module only re-exports their public names, for old callers.
"""

from .edges import OBJECTIVES, EdgeSample, random_edges
from .extremality import edge_rank
from .maxslack import MaxSlackLP, MaxSlackResult, max_slack, slack_bound
from .slicelp import SliceLP

__all__ = [
    "EdgeSample",
    "MaxSlackLP",
    "MaxSlackResult",
    "OBJECTIVES",
    "SliceLP",
    "edge_rank",
    "max_slack",
    "random_edges",
    "slack_bound",
]
