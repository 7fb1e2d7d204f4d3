"""Disorder statistics: samples over processes or a cluster, thresholds, fits, scaling.

``runner``: :func:`run_ensemble` (seeds by key from one root seed, resumable files);
``tasks``: per-sample functions for it; ``quenched``: threshold statistics;
``fitting``: power laws with errors; ``exponents``: local exponents of disorder-mean
curves and their extrapolation in N; ``scaling``: finite-size scaling.
"""

from .exponents import extrapolate_exponent, local_exponents
from .fitting import BootstrapFit, PowerLawFit, bootstrap_power_law, fit_power_law, window_scan
from .quenched import (
    ThresholdSummary,
    locking_curve,
    median_interval,
    median_se_from_interval,
    summarize_thresholds,
)
from .runner import read_results, run_ensemble
from .scaling import (
    CollapseResult,
    Comparison,
    ExtrapolationResult,
    WidthFit,
    collapse,
    collapse_quality,
    collapsed_frame,
    compare,
    extrapolate,
    fit_width,
    threshold_widths,
)

__all__ = [
    "BootstrapFit",
    "CollapseResult",
    "Comparison",
    "ExtrapolationResult",
    "PowerLawFit",
    "ThresholdSummary",
    "WidthFit",
    "bootstrap_power_law",
    "collapse",
    "collapse_quality",
    "collapsed_frame",
    "compare",
    "extrapolate",
    "extrapolate_exponent",
    "fit_power_law",
    "fit_width",
    "local_exponents",
    "locking_curve",
    "median_interval",
    "median_se_from_interval",
    "read_results",
    "run_ensemble",
    "summarize_thresholds",
    "threshold_widths",
    "window_scan",
]
