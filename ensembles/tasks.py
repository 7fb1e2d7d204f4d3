"""Per-sample tasks for :func:`ensembles.run_ensemble` (picklable, top level)."""

from __future__ import annotations

import numpy as np

__all__ = ["yarn_threshold", "self_coupled_threshold"]


def _record(r, N_mean: float) -> dict:
    return {"lam": r.lam, "N_lam": N_mean * r.lam, "status": r.status, "n_solves": r.n_solves,
            "lower": r.lower, "n_unproven": r.n_unproven, "seconds": r.seconds}


def yarn_threshold(params: dict, seed: np.random.SeedSequence) -> dict:
    """Threshold of one abstract-yarn sample; ``params`` holds ``yarn``'s arguments."""
    from polycone import threshold, yarn

    keys = ("N", "m", "r", "sigma", "variant", "symmetrized", "distribution")
    net = yarn(**{k: params[k] for k in keys}, seed=seed)
    return _record(threshold(net, rtol=params.get("rtol", 1e-9)), net.N_mean)


def self_coupled_threshold(params: dict, seed: np.random.SeedSequence) -> dict:
    """Threshold of one self-coupled fiber; ``Lambda_c = N lam_c / 2`` is added."""
    from polycone import self_coupled_fiber, threshold

    net = self_coupled_fiber(params["N"], sigma=params.get("sigma", 0.0), seed=seed,
                             distribution=params.get("distribution", "uniform"))
    rec = _record(threshold(net, rtol=params.get("rtol", 1e-9)), net.N_mean)
    rec["Lambda_c"] = rec["N_lam"] / 2
    return rec
