"""Benchmark: the toolkit's threshold against cold linprog bisection, same samples.

For each network family it draws samples from one seed, times ``polycone.threshold``
and ``polycone.naive_threshold`` (cold ``scipy.optimize.linprog`` bisection at the same
``rtol``) on each sample in one run, and prints per-sample medians, their ratio and
the largest relative disagreement, the LP solves (median, max) and the samples whose
threshold is not proven (``resolved=False``). Run as ``python -m studies.bench_threshold``.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from polycone import naive_threshold, self_coupled_fiber, threshold, yarn
from polycone.seeds import network_seed, sample_seed
from studies._common import integer, parser, real

FAMILIES = {
    "yarn N=32 m=6 r=2": lambda s: yarn(32, 6, 2, seed=s),
    "yarn N=128 m=6 r=2": lambda s: yarn(128, 6, 2, seed=s),
    "self-coupled N=128": lambda s: self_coupled_fiber(128, seed=s),
    "self-coupled N=2000": lambda s: self_coupled_fiber(2000, seed=s),
}


def bench(name: str, n: int, seed: int, naive: bool, rtol: float) -> dict:
    ours, ref, solves, diffs, unresolved = [], [], [], [], 0
    for s in range(seed, seed + n):
        net = FAMILIES[name](s)
        t = time.perf_counter()
        r = threshold(net, rtol=rtol)
        ours.append(time.perf_counter() - t)
        solves.append(r.n_solves)
        unresolved += not r.resolved
        if naive:
            t = time.perf_counter()
            nv = naive_threshold(net, rtol=rtol)
            ref.append(time.perf_counter() - t)
            if np.isfinite(r.lam) and r.lam < 1.0:  # away from local locks (see README)
                diffs.append(abs(r.lam - nv.lam) / nv.lam)
    row = {"family": name, "samples": n, "toolkit_median_s": float(np.median(ours)),
           "median_solves": float(np.median(solves)), "max_solves": int(max(solves)),
           "unresolved": unresolved}
    if naive:
        row.update(naive_median_s=float(np.median(ref)),
                   ratio=float(np.median(ref) / np.median(ours)),
                   max_rel_diff=float(max(diffs)) if diffs else float("nan"))
    return row


def unresolved(k: int, seed: int = 2018) -> pd.DataFrame:
    """Unresolved thresholds on the threshold study's full grid (its points and seeds:
    sample ``i`` of a point gets ``network_seed(sample_seed(seed, i))``), the first ``k``
    samples of each point, with the pencil and with the LP bracket alone (``exact=False``)."""
    from studies.threshold import points

    keys = ("N", "m", "r", "sigma", "variant", "symmetrized", "distribution")
    rows = []
    for p in points(False, None, None, 6, 2, 0.0, "uniform"):
        seeds = [network_seed(sample_seed(seed, i)) for i in range(min(k, p["n"]))]
        row = {key: p[key] for key in keys} | {"samples": len(seeds)}
        for exact in (True, False):
            res = [threshold(yarn(**{key: p[key] for key in keys}, seed=sd), exact=exact)
                   for sd in seeds]
            tag = "pencil" if exact else "lp_only"
            row[f"unresolved_{tag}"] = sum(not r.resolved for r in res)
            row[f"median_solves_{tag}"] = float(np.median([r.n_solves for r in res]))
        rows.append(row)
        print(pd.DataFrame(rows[-1:]).to_string(index=False, header=len(rows) == 1), flush=True)
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> None:
    ap = parser("bench_threshold", __doc__, out=False)
    ap.add_argument("--samples", type=integer(1), default=20)
    ap.add_argument("--rtol", type=real(0, 1, open_min=True, open_max=True), default=1e-9)
    ap.add_argument("--quick", action="store_true", help="fewer samples, skip N = 2000 naive")
    ap.add_argument("--unresolved", type=int, default=0, metavar="K",
                    help="instead: count unresolved samples on the threshold study's grid, "
                         "first K samples per point, pencil against LP bracket alone")
    args = ap.parse_args(argv)
    if args.unresolved:
        df = unresolved(args.unresolved)
        print()
        print(df.sum(numeric_only=True)[[c for c in df if c.startswith(("samples", "unres"))]]
              .to_string())
        return
    # load highspy and scipy.sparse.linalg (the pencil) before timing
    threshold(yarn(8, 6, 2, seed=0))
    threshold(yarn(16, 6, 2, seed=1))
    rows = []
    for name in FAMILIES:
        big = "2000" in name
        n = max(2, args.samples // (5 if big else 1) // (2 if args.quick else 1))
        rows.append(bench(name, n, args.seed, naive=not (big and args.quick), rtol=args.rtol))
        print(pd.DataFrame(rows[-1:]).to_string(index=False), flush=True)
    print()
    with pd.option_context("display.width", 160, "display.precision", 4):
        print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
