"""Markov chains on tension polytopes: kernels, the sampler object, diagnostics.

``kernels``: the kernel protocol (``start`` / ``advance`` / ``counters``) and its
kernels (Gibbs scan, blocks and tree; coordinate hit-and-run), over the private numba
engines ``_gibbs`` (with ``_segtree``), ``_hitrun_engine`` and their shared chord draw
``_chord``; ``augmented``: Gibbs chains with dense steps along a pilot's principal
axes (engine ``_dense``); ``polyhedra``: numba-free checks of ``{G x <= h}`` (row normalisation,
Chebyshev centre, boundedness, integrability); ``hitrun``: the public hit-and-run
sampler on ``{G x <= h}``; ``sampler``: :class:`MaxEntropySampler` and
:func:`max_entropy_slack`; ``results``: what they return; ``store``: chain files;
``diagnostics``: R-hat (split and nested), ESS, MCSE.
Importing this package loads numba (``import ensembles`` does not, until used).
"""

from .diagnostics import (
    ChainSummary,
    ess_bulk,
    ess_mean,
    mcse_mean,
    nested_rhat,
    split_rhat,
    summarize,
)

#: names of the numba-backed modules (and of ``polyhedra``, which loads HiGHS and
#: :mod:`polycone.polytope`), imported on first use
_LAZY = {
    "polyhedra": {"ChebyshevCenter", "chebyshev_center"},
    "hitrun": {"HitRunResult", "sample_exponential", "sample_uniform"},
    "kernels": {"ChainState", "CoordinateKernel", "GibbsKernel", "Kernel", "make_kernel"},
    "augmented": {"AugmentedKernel", "DenseDirections", "principal_axes"},
    "sampler": {"AUTO_AUGMENT", "MaxEntropyResult", "MaxEntropySampler", "Observable",
                "max_entropy_slack"},
}

__all__ = [
    "ChainSummary",
    "ess_bulk",
    "ess_mean",
    "mcse_mean",
    "nested_rhat",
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
