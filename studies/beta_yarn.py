"""Study: the yarn's own exponents, beta_ME and the max-slack beta, as eps -> 0 and N grows.

Yarns ``yarn(N, 6, 2)`` at N = 32, 64, 128, 256 and 512 (16 samples each by default),
``lam = (1 + eps) lam_c`` with ``lam_c`` each sample's own threshold, at eps = 1e-3 ..
10 (eleven points). Max entropy (Gibbs chains to a relative MCSE ``--target`` with the
R-hat and ESS conditions, within ``--budget`` CPU seconds of sampling,
:func:`ensembles.max_entropy_slack`; at eps <= ``--augment-eps`` with the dense steps
along a pilot's ``--axes`` leading principal axes, ``docs/explanation/sampling.md``)
and max slack (LP) run on the same samples: sample ``i`` of every N, eps and scenario
is the network of ``network_seed(sample_seed(seed, i))`` (:mod:`polycone.seeds`).

Resumable as :mod:`studies.beta_me` is: every (scenario, N, eps) point is one
:func:`ensembles.run_ensemble` file in ``--out/samples``, samples are added in rounds
of ``--round`` over the whole eps grid, and running again continues where it stopped;
``--collect`` runs nothing and analyses what is on disk. The analysis is beta_me's
(:func:`studies.beta_me.analyse`: local exponents over three consecutive eps with a
bootstrap error over samples, their N -> infinity limit at fixed eps from the sizes
with ``eps N^(1/nu) >= --x-min``, nu = 2, and the eps -> 0 fit), without the
self-coupled fibre's mean-field slopes.

A finite yarn's max slack does not vanish at its threshold (contacts that do not bind
there keep their slack; :func:`critical_point`), so the same analysis is also run on
the increments ``y - y_c`` of each sample's max-slack curve over its value at ``lam_c``
(``local_increment.parquet``, ``limits_increment.parquet``, ``"increments"`` in the json).

Writes ``curves.parquet`` (disorder means per point, with the fraction of converged
chains), ``local.parquet``, ``limits.parquet``, ``beta_yarn.json`` (fits, timings) and
``beta_yarn.png`` to ``--out`` (default ``results/beta_yarn``).

Run as ``python -m studies beta_yarn [--N 32 64] [--collect]``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from studies._common import integer, parser, real, save_table

__all__ = ["EPS", "SIZES", "critical_point", "increments", "main", "max_entropy_point",
           "max_slack_curve", "report", "yarn_network"]

#: the eps grid (relative to each sample's own threshold)
EPS = (1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2, 0.1, 0.3, 1.0, 3.0, 10.0)
#: samples per N
SIZES = {32: 16, 64: 16, 128: 16, 256: 16, 512: 16}


def yarn_network(params: dict, seed: np.random.SeedSequence):
    """The yarn of a sample, ``yarn(N, m, r)`` (``params``; ``m`` = 6, ``r`` = 2 unless
    given) from ``network_seed(seed)``, and its own threshold ``lam_c``."""
    from polycone import threshold, yarn
    from polycone.seeds import network_seed

    net = yarn(params["N"], params.get("m", 6), params.get("r", 2), seed=network_seed(seed))
    return net, threshold(net).lam


def max_entropy_point(params: dict, seed: np.random.SeedSequence) -> dict:
    """Max-entropy ``N<S>/<T>`` of one yarn at ``(1 + eps) lam_c``.

    ``params``: ``N``, ``eps``, ``target`` (relative MCSE), ``budget`` (CPU seconds of
    sampling), ``axes`` and ``pilot`` (0 axes: no dense steps). The chains use the child
    ``(1,)`` of ``seed``. A polytope that cannot be sampled gives ``status`` = the error.
    """
    from ensembles.chains.sampler import max_entropy_slack
    from ensembles.chains.store import network_fingerprint
    from polycone import PolytopeError
    from polycone.seeds import child_seed

    net, lam_c = yarn_network(params, seed)
    lam = lam_c * (1 + params["eps"])
    base = {"network_fingerprint": network_fingerprint(net), "lam": lam, "lam_c": lam_c,
            "N_lam_c": net.N_mean * lam_c}
    augment = ({"k": int(params["axes"]), "pilot": int(params["pilot"])}
               if params.get("axes") else None)
    try:
        r = max_entropy_slack(net, lam, target_rel_mcse=params["target"],
                              max_seconds=params["budget"], seed=child_seed(seed, 1),
                              workers=1, augment=augment, clock="cpu")
    except PolytopeError as exc:
        return {**base, "status": f"PolytopeError: {exc}"}
    rec = {k: v for k, v in r.record().items() if k not in ("lam", "seed", "trace")}
    return {**base, **rec, "status": "ok"}


def max_slack_curve(params: dict, seed: np.random.SeedSequence) -> dict:
    """Max slack ``N<S>/<T>`` of one yarn at ``(1 + eps) lam_c`` for every eps of
    ``params['eps']`` (comma-separated), as ``order_parameter_<k>``; the yarn of
    :func:`max_entropy_point`'s same sample. A warm solve that fails is solved again
    cold; ``check_ok_<k>`` records the independent check of the tensions."""
    from ensembles.chains.store import network_fingerprint
    from studies.beta_me import max_slack_sweep

    net, lam_c = yarn_network(params, seed)
    out: dict = {"network_fingerprint": network_fingerprint(net), "lam_c": lam_c,
                 "N_lam_c": net.N_mean * lam_c}
    return out | max_slack_sweep(net, lam_c, params["eps"])


def critical_point(params: dict, seed: np.random.SeedSequence) -> dict:
    """Max slack ``N<S>/<T>`` of the yarn at ``lam_c`` itself: the eps -> 0 limit of its
    max-slack curve. Unlike the self-coupled fibre's, a finite yarn's is not 0
    (contacts that do not bind at the threshold keep their slack), and the cone at
    ``lam_c`` need not be one ray, so it is not max entropy's limit (measured on tiny
    yarns: max entropy at eps = 0.1 below it). ``params``: ``N`` (and ``m``, ``r``)."""
    from ensembles.chains.store import network_fingerprint
    from polycone import LPError, MaxSlackLP

    net, lam_c = yarn_network(params, seed)
    lp = MaxSlackLP(net)
    for eps in (0.0, 1e-9, 1e-7):  # at lam_c itself HiGHS may not decide (N = 128)
        try:
            r = lp.solve(lam_c * (1 + eps), warm=False, strict=False)
            break
        except LPError:
            continue
    else:
        return {"network_fingerprint": network_fingerprint(net), "lam_c": lam_c,
                "status": "LPError at lam_c (1 + eps), eps = 0, 1e-9, 1e-7"}
    return {"network_fingerprint": network_fingerprint(net), "lam_c": lam_c, "eps": eps,
            "order_parameter": r.order_parameter, "max_residual": float(r.check.max_residual),
            "status": "ok"}


def _run(args, fn, params: dict, n: int, path: Path) -> None:
    from ensembles import run_ensemble

    run_ensemble(fn, params, n, args.seed, path=path, workers=1, desc=path.stem,
                 progress=False)


def collect_round(args, N: int, n: int, scenario: str) -> None:
    """Run (or resume) one size and scenario to ``n`` samples at every eps (the large
    eps first)."""
    samples = args.out / "samples"
    if scenario == "max_slack":
        _run(args, max_slack_curve, {"N": N, "eps": ",".join(f"{e:g}" for e in args.eps)},
             n, samples / f"max_slack_N{N}.jsonl")
        _run(args, critical_point, {"N": N}, n, args.out / "critical" / f"critical_N{N}.jsonl")
        return
    for e in sorted(args.eps, reverse=True):
        near = e <= args.augment_eps
        p = {"N": N, "eps": float(e), "target": args.target, "budget": args.budget,
             "axes": args.axes if near else 0, "pilot": args.pilot if near else 0}
        _run(args, max_entropy_point, p, n, samples / f"max_entropy_N{N}_eps{e:g}.jsonl")


def increments(curves: pd.DataFrame, out: Path) -> pd.DataFrame:
    """Max slack's ``y - y_c`` per sample (``y_c``: :func:`critical_point`, from
    ``out/critical``), for the samples whose critical value is on disk; empty if none
    is. Max entropy's limit at ``lam_c`` is not known, so it has no increments."""
    from ensembles import read_results

    frames = [read_results(p)[1] for p in sorted((out / "critical").glob("*.jsonl"))]
    frames = [f[["N", "sample", "order_parameter"]].dropna() for f in frames if len(f)
              and "order_parameter" in f]
    if not frames:
        return pd.DataFrame()
    yc = pd.concat(frames).rename(columns={"order_parameter": "y_c"})
    inc = curves[curves.scenario == "max_slack"].merge(yc, on=["N", "sample"])
    inc["order_parameter"] = inc.order_parameter - inc.y_c
    return inc.drop(columns="y_c")


def report(out: Path, seed: int, x_min: float, eps_fit_max: float) -> dict:
    """Analyse the points on disk with :func:`studies.beta_me.analyse`; write the
    tables, the figure and the summary."""
    from studies.beta_me import _figure, analyse, read_curves

    curves = read_curves(out)
    if not len(curves):
        print("no finished points yet")
        return {}
    if "converged" not in curves:
        curves["converged"] = np.nan
    curves["converged"] = curves.converged.astype(float)
    summary, local, limits, coll = analyse(curves, seed, x_min, eps_fit_max, mean_field=False)
    inc = increments(curves, out)
    if len(inc):  # the same analysis of y - y_c, sample by sample
        s_inc, l_inc, lim_inc, _ = analyse(inc, seed, x_min, eps_fit_max, mean_field=False,
                                           collapse=False)
        summary["increments"] = s_inc
        for name, t in (("local_increment", l_inc), ("limits_increment", lim_inc)):
            if len(t):
                save_table(t, out / f"{name}.parquet")
    means = (curves.groupby(["scenario", "N", "eps"])
             .agg(order_parameter_mean=("order_parameter", "mean"),
                  order_parameter_sd=("order_parameter", "std"),
                  n_samples=("order_parameter", "size"), converged_frac=("converged", "mean"),
                  task_seconds=("seconds", "sum"))
             .reset_index())
    save_table(means, out / "curves.parquet")
    for name, t in (("local", local), ("limits", limits)):
        if len(t):
            save_table(t, out / f"{name}.parquet")
    timings: dict = {}
    for path in sorted((out / "pieces").glob("*.json")):
        timings.update(json.loads(path.read_text()))
    summary["settings"] = {"x_min": x_min, "eps_fit_max": eps_fit_max,
                           "wall_seconds_per_piece": timings,
                           "sample_seconds": {f"{sc} N={N}": float(v) for (sc, N), v in
                                              means.groupby(["scenario", "N"]).task_seconds
                                              .sum().items()}}
    (out / "beta_yarn.json").write_text(json.dumps(summary, indent=1, default=float))
    if len(local):
        _figure(local, limits, coll, summary, out / "beta_yarn.png")
    with pd.option_context("display.width", 200, "display.precision", 4):
        print(means.to_string(index=False))
        if len(local):
            print(local[["scenario", "N", "eps_lo", "eps_hi", "eps", "beta", "se", "se_mc",
                         "n_samples"]].to_string(index=False))
        if len(limits):
            print(limits.to_string(index=False))
    print(json.dumps({k: v for k, v in summary.items() if k != "settings"}, indent=1,
                     default=float))
    return summary


def main(argv: list[str] | None = None) -> None:
    """Run (or continue) the study and analyse what is on disk (module docstring)."""
    ap = parser("beta_yarn", __doc__)
    ap.add_argument("--N", type=integer(4, even=True), nargs="+", default=list(SIZES),
                    help="yarn lengths (default 32 64 128 256 512)")
    ap.add_argument("--samples", type=integer(2), default=16, help="samples per N (default 16)")
    ap.add_argument("--eps", type=real(0, open_min=True), nargs="+", default=list(EPS),
                    help="eps grid (default 1e-3 .. 10, eleven points)")
    ap.add_argument("--scenarios", nargs="+", choices=("max_entropy", "max_slack"),
                    default=["max_slack", "max_entropy"])
    ap.add_argument("--round", type=integer(1), default=4,
                    help="samples added at every eps before the next (default 4)")
    ap.add_argument("--target", type=real(0, 1, open_min=True, open_max=True), default=1e-2,
                    help="max-entropy target relative MCSE (default 0.01)")
    ap.add_argument("--budget", type=real(0, open_min=True), default=60.0,
                    help="max-entropy CPU seconds of sampling per point at most (default 60)")
    ap.add_argument("--augment-eps", type=real(0), default=0.1,
                    help="dense steps along pilot axes at eps <= this (default 0.1; 0: never)")
    ap.add_argument("--axes", type=integer(1), default=8, help="pilot axes (default 8)")
    ap.add_argument("--pilot", type=integer(5), default=500,
                    help="pilot draws per chain (default 500)")
    ap.add_argument("--x-min", type=real(0, open_min=True), default=3.0,
                    help="scaling region eps N^(1/nu) >= x-min (default 3)")
    ap.add_argument("--eps-fit-max", type=real(0, open_min=True), default=0.1,
                    help="largest eps of the eps -> 0 fit (default 0.1)")
    ap.add_argument("--collect", action="store_true", help="analyse what is on disk only")
    args = ap.parse_args(argv)
    args.eps = sorted(set(args.eps))
    if len(args.eps) < 3:
        ap.error("argument --eps: local exponents need at least 3 values")
    (args.out / "samples").mkdir(parents=True, exist_ok=True)
    (args.out / "pieces").mkdir(exist_ok=True)
    (args.out / "critical").mkdir(exist_ok=True)
    if not args.collect:
        from studies.beta_me import run_in_rounds

        for N in args.N:
            run_in_rounds(args, N, args.samples, collect_round, unit="samples")
    report(args.out, args.seed, args.x_min, args.eps_fit_max)


if __name__ == "__main__":
    main()
