"""Per-sample tasks for :func:`ensembles.run_ensemble` (picklable, top level).

Every task builds its sample's network from :func:`polycone.seeds.network_seed` of the
sample's seed (the package's one seed rule), so the tables of different tasks with the
same root seed join sample by sample on the same networks; each record carries the
network's ``network_fingerprint`` to show it.
"""

from __future__ import annotations

import numpy as np

from ensembles.chains.store import network_fingerprint
from polycone.seeds import child_seed, network_seed

__all__ = ["eps_grid", "self_coupled_max_entropy", "self_coupled_max_slack",
           "self_coupled_network", "self_coupled_threshold", "yarn_threshold"]


def _record(r, net) -> dict:
    """The threshold's own record (:meth:`polycone.ThresholdResult.record`: which columns
    a threshold has is the result's business, not a task's), the network's fingerprint,
    and ``N_lam_c = N_mean lam_c``, the threshold in the paper's normalization."""
    return {"network_fingerprint": network_fingerprint(net), **r.record(),
            "N_lam_c": net.N_mean * r.lam}


def _threshold(net, params: dict):
    """:func:`polycone.threshold` of ``net``, with ``params['rtol']`` where a study gives
    one (else the function's own default: no second copy of it here)."""
    from polycone import threshold

    return threshold(net, **({"rtol": params["rtol"]} if "rtol" in params else {}))


def yarn_threshold(params: dict, seed: np.random.SeedSequence) -> dict:
    """Threshold of one abstract-yarn sample; ``params`` holds ``yarn``'s arguments."""
    from polycone import yarn

    keys = ("N", "m", "r", "sigma", "variant", "symmetrized", "distribution")
    net = yarn(**{k: params[k] for k in keys}, seed=network_seed(seed))
    return _record(_threshold(net, params), net)


def self_coupled_threshold(params: dict, seed: np.random.SeedSequence) -> dict:
    """Threshold of one self-coupled fiber; ``Lambda_c = N lam_c / 2`` is added."""
    net = self_coupled_network(params, seed)
    rec = _record(_threshold(net, params), net)
    rec["Lambda_c"] = rec["N_lam_c"] / 2
    return rec


def eps_grid(eps_lo: float, eps_hi: float, per_decade: int) -> np.ndarray:
    """Log grid from ``eps_lo`` to ``eps_hi`` with ``per_decade`` points a decade (ends
    included)."""
    n = int(round(np.log10(eps_hi / eps_lo) * per_decade)) + 1
    return np.logspace(np.log10(eps_lo), np.log10(eps_hi), max(n, 2))


def self_coupled_network(params: dict, seed: np.random.SeedSequence):
    """The self-coupled fiber of a sample: ``params`` ``N``, optional ``sigma`` and
    ``distribution``, built from ``network_seed(seed)`` (the same in every task)."""
    from polycone import self_coupled_fiber

    return self_coupled_fiber(params["N"], sigma=params.get("sigma", 0.0),
                              seed=network_seed(seed),
                              distribution=params.get("distribution", "uniform"))


def _self_coupled_at(params: dict, seed: np.random.SeedSequence):
    """The sample's fiber (:func:`self_coupled_network`) and the ``lam_c`` its epsilon
    refers to: its own threshold (``reference="own"``, the default) or the mean field's
    ``2 Lambda_c / N`` (``"mean_field"``, ``Lambda_c = 4 x0^2``)."""
    from polycone import theory, threshold

    N = params["N"]
    net = self_coupled_network(params, seed)
    if params.get("reference", "own") == "own":
        return net, threshold(net).lam
    return net, 2 * theory.Lambda_c() / N


def self_coupled_max_slack(params: dict, seed: np.random.SeedSequence) -> dict:
    """Max slack ``N<S>/<T>`` of one self-coupled fiber on a log grid of epsilon.

    ``params``: ``N``, ``sigma``, ``eps_lo``, ``eps_hi``, ``per_decade`` (see
    :func:`eps_grid`) and ``reference`` (as in :func:`_self_coupled_at`; with the mean
    field, points below the sample's threshold are NaN). The fiber is the one
    :func:`self_coupled_max_entropy` uses for the same sample. Values come back as
    ``order_parameter_<k>`` for grid point ``k`` (a record holds scalars only).
    """
    from polycone import LPError, MaxSlackLP

    net, lam_c = _self_coupled_at(params, seed)
    lp = MaxSlackLP(net)
    out: dict = {"network_fingerprint": network_fingerprint(net), "lam_c": lam_c,
                 "Lambda_c": params["N"] * lam_c / 2}
    for k, e in enumerate(eps_grid(params["eps_lo"], params["eps_hi"], params["per_decade"])):
        try:
            out[f"order_parameter_{k}"] = lp.solve(lam_c * (1 + e)).order_parameter
        except LPError:  # below this sample's threshold (mean-field reference only)
            out[f"order_parameter_{k}"] = float("nan")
    return out


#: the stopping-rule keys of ``params`` that :func:`self_coupled_max_entropy` passes on
_STOPPING = ("n_chains", "superchains", "min_ess", "min_draws")


def self_coupled_max_entropy(params: dict, seed: np.random.SeedSequence) -> dict:
    """Max-entropy ``N<S>/<T>`` of one self-coupled fiber at ``lam = lam_c (1 + eps)``.

    ``params``: ``N``, ``eps``, ``target`` (relative MCSE), ``budget`` (sampling seconds),
    optional ``sigma``, ``reference`` (which ``lam_c``, as in :func:`_self_coupled_at`)
    and ``threads`` (for the chains; default the sampler's), and the stopping rule's
    optional ``n_chains``, ``superchains``, ``min_ess`` and ``min_draws`` (default
    :func:`~ensembles.max_entropy_slack`'s; None keeps the default). The network is
    :func:`self_coupled_network`'s, the chains use the child ``(1,)`` of ``seed`` (by
    key, never by ``spawn``: the same on a fresh and a resumed run). A polytope that
    cannot be sampled gives ``status`` = the error, not a failure. The error-against-time
    trace comes back as a JSON string ``trace``.
    """
    from ensembles.chains.sampler import max_entropy_slack
    from polycone import PolytopeError

    net, lam_c = _self_coupled_at(params, seed)
    lam = lam_c * (1 + params["eps"])
    chain_seed = child_seed(seed, 1)
    base = {"network_fingerprint": network_fingerprint(net), "lam": lam, "lam_c": lam_c,
            "Lambda": net.N_mean * lam / 2, "Lambda_c": net.N_mean * lam_c / 2,
            "chain_seed": str(chain_seed.spawn_key)}
    rule = {k: params[k] for k in _STOPPING if params.get(k) is not None}
    try:
        r = max_entropy_slack(net, lam, target_rel_mcse=params["target"],
                              max_seconds=params["budget"], seed=chain_seed,
                              workers=params.get("threads"), **rule)
    except PolytopeError as exc:
        return {**base, "status": f"PolytopeError: {exc}"}
    rec = {k: v for k, v in r.record().items() if k not in ("lam", "seed")}
    return {**base, **rec, "status": "ok",
            "trace": r.trace.to_json(orient="records")}
