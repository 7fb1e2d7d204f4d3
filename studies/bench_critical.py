"""Benchmark: max-entropy chains on yarns near the threshold, to a convergence target.

Cases (``--cases``, ``N:eps:budget`` in CPU seconds; the defaults are the targets):
``yarn(N, 6, 2, seed=1000 + s)``, s = 0 .. ``--samples`` - 1 (``--first-seed``
moves the 1000), at ``lam = (1 + eps)
lam_c`` of each sample's own threshold. Each run is 4 chains on one core until R-hat <
1.01, ESS >= 400 and a relative MCSE <= 1% of ``N<S>/<T>`` (confirmed by the sampler's
second check), or until the budget. The budget counts **CPU seconds of this process**
(``time.process_time``) from the polytope on: polytope, move set, starts, compilation
or cache load, any pilot, sampling. The threshold that defines eps is the same for every
sampler and is timed apart (``threshold_seconds``). CPU seconds, not wall seconds, so
that a machine shared with other work does not shorten the budget; run it ``nice``.

Samplers (``--samplers``), each on the same samples in the same run:

* ``default``: :class:`ensembles.MaxEntropySampler` as it is (cycle move set, scan or
  blocks);
* ``augmented``: the same, after a pilot of ``--pilot`` draws per chain, with the
  ``--axes`` leading principal axes of the pilot added as dense Gibbs steps
  (:meth:`~ensembles.MaxEntropySampler.augment`, ``--n-dense`` dense steps per draw,
  default ``--axes``), the axes computed again after ``--refresh`` more draws;
* ``rounded``: the same with every principal axis (``dim`` of them, ``dim`` dense steps
  per draw): coordinate hit-and-run in the pilot's rounded frame, on top of the cycle
  sweep.

Prints one line per run and a table per case (converged, median CPU seconds over all
runs with an unconverged run counted at its budget, median ESS, median R-hat); writes
``bench_critical.parquet`` (one row per run, :func:`studies._common.save_table`) to
``--out`` (default ``results/bench_critical``).
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from studies._common import integer, parser, save_table

__all__ = ["CASES", "main", "run_one"]

#: the issue's targets: (N, eps, CPU-second budget)
CASES = ((64, 0.01, 60.0), (128, 0.01, 60.0), (64, 0.001, 120.0), (256, 0.01, 300.0),
         (512, 0.1, 300.0))
SAMPLERS = ("default", "augmented", "rounded")


def _case(text: str) -> tuple[int, float, float]:
    """``N:eps:budget`` (``N`` even >= 4, ``eps`` > 0, ``budget`` > 0 CPU seconds)."""
    import argparse

    try:
        n, e, b = text.split(":")
        N, eps, budget = int(n), float(e), float(b)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be N:eps:budget, got {text!r}") from None
    if N < 4 or N % 2 or not (np.isfinite(eps) and eps > 0) or not (
            np.isfinite(budget) and budget > 0):
        raise argparse.ArgumentTypeError(
            f"must be N:eps:budget with N an even integer >= 4, eps > 0 and budget > 0, "
            f"got {text!r}")
    return N, eps, budget


def run_one(net, lam: float, sampler: str, budget: float, seed: int, *, axes: int = 8,
            pilot: int = 500, refresh: int = 0, n_dense: int | None = None,
            target: float = 0.01) -> dict:
    """One run of ``sampler`` on ``net`` at ``lam`` within ``budget`` CPU seconds."""
    from ensembles import MaxEntropySampler
    from polycone import PolytopeError, tension_polytope

    t0 = time.process_time()
    try:
        poly = tension_polytope(net, lam)
    except PolytopeError as exc:
        return {"sampler": sampler, "converged": False, "status": str(exc)[:200],
                "cpu_time": time.process_time() - t0}
    s = MaxEntropySampler(poly, n_chains=4, seed=seed, keep_every=0, workers=1)
    if sampler != "default":
        k = poly.dim if sampler == "rounded" else min(axes, poly.dim)
        s.augment(k, pilot, refresh=0 if sampler == "rounded" else refresh,
                  n_dense=None if sampler == "rounded" else n_dense)
    t_setup = time.process_time() - t0
    s.run(budget - t_setup, target_rel_mcse=target, clock="cpu")
    cpu = time.process_time() - t0
    r = s.result()
    return {"sampler": sampler, "status": "ok", "order_parameter": r.value,
            "rel_mcse": r.mcse / abs(r.value), "ess": r.ess, "rhat": r.rhat,
            "converged": bool(r.converged and cpu <= budget), "cpu_time": cpu,
            "setup_cpu_time": t_setup, "n_draws": r.n_draws, "dim": poly.dim}


def _table(df: pd.DataFrame) -> str:
    rows = ["| case | sampler | converged | CPU s (median) | ESS (median) | R-hat (median) |",
            "|---|---|---|---|---|---|"]
    for (N, eps, budget, name), g in df.groupby(["N", "eps", "max_seconds", "sampler"],
                                                sort=False):
        secs = np.where(g.converged, g.cpu_time, budget)
        rows.append(f"| N = {N}, eps = {eps:g} ({budget:g} s) | {name} | "
                    f"{int(g.converged.sum())} of {len(g)} | {np.median(secs):.1f} | "
                    f"{np.nanmedian(g.ess.astype(float)):.0f} | "
                    f"{np.nanmedian(g.rhat.astype(float)):.3f} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> None:
    ap = parser("bench_critical", __doc__)
    ap.add_argument("--cases", type=_case, nargs="+",
                    default=[f"{N}:{eps:g}:{b:g}" for N, eps, b in CASES],
                    help="N:eps:budget (CPU seconds), default the five targets")
    ap.add_argument("--samples", type=integer(1), default=8,
                    help="samples per case: seeds first-seed .. first-seed + n - 1")
    ap.add_argument("--first-seed", type=integer(1000), default=1000,
                    help="first network seed (default 1000; chain seeds count from 0 there)")
    ap.add_argument("--samplers", nargs="+", choices=SAMPLERS, default=["default", "augmented"])
    ap.add_argument("--axes", type=integer(1), default=8, help="principal axes (augmented)")
    ap.add_argument("--pilot", type=integer(5), default=500, help="pilot draws per chain")
    ap.add_argument("--refresh", type=integer(0), default=0,
                    help="draws per chain after which the axes are computed again (0: never)")
    ap.add_argument("--n-dense", type=integer(0), default=None,
                    help="dense steps per draw (default --axes)")
    args = ap.parse_args(argv)
    cases = [_case(c) if isinstance(c, str) else c for c in args.cases]

    from polycone import threshold, yarn

    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for N, eps, budget in cases:
        for s in range(args.samples):
            net = yarn(N, 6, 2, seed=args.first_seed + s)
            t0 = time.process_time()
            lam = (1 + eps) * threshold(net).lam
            t_th = time.process_time() - t0
            for name in args.samplers:
                rec = run_one(net, lam, name, budget, args.first_seed - 1000 + s,
                              axes=args.axes, pilot=args.pilot, refresh=args.refresh,
                              n_dense=args.n_dense)
                rows.append({"N": N, "eps": eps, "max_seconds": budget,
                             "seed": args.first_seed + s, "threshold_seconds": t_th,
                             "axes": args.axes, "pilot": args.pilot, "refresh": args.refresh,
                             "n_dense": args.n_dense or args.axes, **rec})
                print({k: (round(v, 4) if isinstance(v, float) else v)
                       for k, v in rows[-1].items()}, flush=True)
                save_table(pd.DataFrame(rows), args.out / "bench_critical.parquet")
        df = pd.DataFrame(rows)
        print(_table(df[(df.N == N) & (df.eps == eps)]), flush=True)
    print("\nall cases (CPU seconds of one process, setup included, threshold apart):")
    print(_table(pd.DataFrame(rows)))
