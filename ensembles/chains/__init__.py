"""Markov chains on tension polytopes: kernels, the sampler object, diagnostics.

``kernels``: the kernel protocol (``start`` / ``advance`` / ``counters``) and its
numba kernels (Gibbs scan and blocks, coordinate hit-and-run); ``hitrun``: generic
hit-and-run on ``{G x <= h}``; ``sampler``: :class:`MaxEntropySampler` and
:func:`max_entropy_slack`; ``store``: chain files; ``diagnostics``: R-hat, ESS, MCSE.
Importing this package loads numba (``import ensembles`` does not, until used).
"""

from .diagnostics import ChainSummary, ess_bulk, ess_mean, mcse_mean, split_rhat, summarize

#: names of the numba-backed modules, imported on first use
_LAZY = {
    "hitrun": {"ChebyshevCenter", "HitRunResult", "chebyshev_center", "sample_exponential",
               "sample_uniform"},
    "kernels": {"ChainState", "CoordinateKernel", "GibbsKernel", "Kernel", "make_kernel"},
    "sampler": {"MaxEntropyResult", "MaxEntropySampler", "Observable", "max_entropy_slack"},
}

__all__ = [
    "ChainSummary",
    "ess_bulk",
    "ess_mean",
    "mcse_mean",
    "split_rhat",
    "summarize",
    *sorted(set().union(*_LAZY.values())),
]


def __getattr__(name: str):
    import importlib

    for module, names in _LAZY.items():
        if name in names:
            return getattr(importlib.import_module(f".{module}", __name__), name)
    raise AttributeError(f"module 'ensembles.chains' has no attribute {name!r}")
