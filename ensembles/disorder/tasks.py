"""Per-sample tasks for :func:`ensembles.run_ensemble` (picklable, top level)."""

from __future__ import annotations

import numpy as np

__all__ = ["self_coupled_max_entropy", "self_coupled_threshold", "yarn_threshold"]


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


def self_coupled_max_entropy(params: dict, seed: np.random.SeedSequence) -> dict:
    """Max-entropy ``N<S>/<T>`` of one self-coupled fiber at ``lam = lam_c (1 + eps)``.

    ``params``: ``N``, ``eps``, ``target`` (relative MCSE), ``budget`` (sampling seconds),
    optional ``sigma``. The network uses the child ``(0,)`` of ``seed``, the chains the
    child ``(1,)`` (by key, never by ``spawn``: the same on a fresh and a resumed run).
    A polytope that cannot be sampled gives ``status`` = the error, not a failure. The
    error-against-time trace comes back as a JSON string ``trace``.
    """
    from ensembles.chains.sampler import max_entropy_slack
    from ensembles.seeds import child_seed
    from polycone import PolytopeError, self_coupled_fiber, threshold

    net = self_coupled_fiber(params["N"], sigma=params.get("sigma", 0.0),
                             seed=child_seed(seed, 0))
    thr = threshold(net)
    lam = thr.lam * (1 + params["eps"])
    chain_seed = child_seed(seed, 1)
    base = {"lam": lam, "lam_c": thr.lam, "Lambda": net.N_mean * lam / 2,
            "Lambda_c": net.N_mean * thr.lam / 2, "chain_seed": str(chain_seed.spawn_key)}
    try:
        r = max_entropy_slack(net, lam, target_rel_mcse=params["target"],
                              max_seconds=params["budget"], seed=chain_seed)
    except PolytopeError as exc:
        return {**base, "status": f"PolytopeError: {exc}"}
    rec = {k: v for k, v in r.record().items() if k not in ("lam", "seed")}
    return {**base, **rec, "status": "ok",
            "trace": r.trace.to_json(orient="records")}
