"""Benchmark: random extreme rays per second, warm-started against cold solves.

On each network and ``epsilon`` (own threshold), :func:`random_edges` draws the same
rays twice in one run, with the same Gaussian objectives (same seed): **warm** (costs
changed in place, primal simplex from the previous optimal basis) and **cold** (the
solver's state cleared before each draw, dual simplex from scratch). Rays per second
count HiGHS time only (``solve_time``, the extremality test excluded, since it is the
same for both); the medians are of per-draw times. The table also checks that both
modes found the same rays.

Run as ``python -m studies bench_edges [--quick]``; writes ``--out/bench_edges.parquet``.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from studies._common import integer, parser, real

__all__ = ["main"]


def _networks(quick: bool) -> list[tuple[str, object]]:
    from polycone import self_coupled_fiber, yarn

    nets = [("yarn N=32 m=6 r=2", yarn(32, 6, 2, seed=1)),
            ("self-coupled N=500", self_coupled_fiber(500, seed=1))]
    if not quick:
        nets.append(("yarn N=64 m=6 r=2 sigma=0.3", yarn(64, 6, 2, sigma=0.3, seed=2)))
    return nets


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark (see the module docstring)."""
    from polycone import threshold
    from polycone.supercritical import random_edges

    ap = parser("bench_edges", __doc__)
    ap.add_argument("--quick", action="store_true", help="fewer rays and networks")
    ap.add_argument("--rays", type=integer(1), default=None,
                    help="rays per mode (default 60; quick 15)")
    ap.add_argument("--eps", type=real(0, open_min=True), nargs="+", default=[1e-2, 1.0, 1e2])
    ap.add_argument("--seed", type=integer(0), default=7)
    args = ap.parse_args(argv)
    n = args.rays or (15 if args.quick else 60)
    rows = []
    t0 = time.perf_counter()
    for name, net in _networks(args.quick):
        lam_c = threshold(net).lam
        for eps in args.eps:
            lam = (1 + eps) * lam_c
            res = {mode: random_edges(net, lam, n, seed=args.seed, warm=(mode == "warm"),
                                      keep_tensions=False)
                   for mode in ("warm", "cold")}
            w, c = res["warm"], res["cold"]
            same = bool(np.array_equal(w.ray, c.ray))
            rows.append({
                "network": name, "n_elements": net.n_elements, "eps": eps, "rays": n,
                "warm_rays_per_s": n / w.solve_seconds, "cold_rays_per_s": n / c.solve_seconds,
                "warm_median_ms": 1e3 * float(np.median(w.solve_time)),
                "cold_median_ms": 1e3 * float(np.median(c.solve_time)),
                "speedup_median": float(np.median(c.solve_time) / np.median(w.solve_time)),
                "speedup_total": c.solve_seconds / w.solve_seconds,
                "warm_iters_median": float(np.median(w.iterations[1:])),
                "cold_iters_median": float(np.median(c.iterations[1:])),
                "same_rays": same, "distinct": w.n_distinct,
                "failed": w.n_failed + c.n_failed,
            })
    df = pd.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    df.to_parquet(args.out / "bench_edges.parquet", index=False)
    with pd.option_context("display.width", 200, "display.precision", 3,
                           "display.max_columns", 30):
        print(df.to_string(index=False))
    print(f"median over rows of the warm/cold speedup (per-draw medians): "
          f"{df.speedup_median.median():.2f}x; wrote {args.out} in "
          f"{time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
