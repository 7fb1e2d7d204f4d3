"""Statistics on feasible-tension cones: ensembles of disorder samples, chains, fits.

``runner`` spreads samples over workers with per-sample seeds and resumable
files; ``quenched`` summarizes per-sample thresholds; ``fitting`` fits exponents
with errors; ``scaling`` does finite-size scaling; ``diagnostics`` gives ESS,
MCSE and R-hat; ``hitrun`` holds the numba hit-and-run kernels and ``polytope`` the
max-entropy sampler on tension polytopes (both imported on first use, so that
``import ensembles`` does not load numba).
"""

from .diagnostics import ChainSummary, ess_bulk, ess_mean, mcse_mean, split_rhat, summarize
from .fitting import BootstrapFit, PowerLawFit, bootstrap_power_law, fit_power_law, window_scan
from .quenched import ThresholdSummary, locking_curve, summarize_thresholds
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

#: names of the numba-backed modules, imported on first use
_LAZY = {
    "hitrun": {"ChebyshevCenter", "HitRunResult", "chebyshev_center", "sample_exponential",
               "sample_uniform"},
    "polytope": {"MaxEntropyResult", "PolytopeError", "TensionPolytope", "max_entropy_slack",
                 "tension_polytope"},
}

__all__ = [
    "BootstrapFit",
    "ChainSummary",
    "CollapseResult",
    "Comparison",
    "ExtrapolationResult",
    "PowerLawFit",
    "WidthFit",
    "bootstrap_power_law",
    "collapse",
    "collapse_quality",
    "collapsed_frame",
    "compare",
    "extrapolate",
    "fit_power_law",
    "fit_width",
    "threshold_widths",
    "window_scan",
    "ThresholdSummary",
    "ess_bulk",
    "ess_mean",
    "locking_curve",
    "mcse_mean",
    "read_results",
    "run_ensemble",
    "split_rhat",
    "summarize",
    "summarize_thresholds",
    *sorted(set().union(*_LAZY.values())),
]


def __getattr__(name: str):
    import importlib

    for module, names in _LAZY.items():
        if name in names:
            return getattr(importlib.import_module(f".{module}", __name__), name)
    raise AttributeError(f"module 'ensembles' has no attribute {name!r}")
