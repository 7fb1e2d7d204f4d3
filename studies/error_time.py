"""Study: error reached against wall seconds spent, for each estimator.

* quenched threshold mean (yarn N = 32, m = 6, r = 2): running standard error of the
  median-free mean over samples against the cumulative per-sample seconds;
* random-edge average (yarn N = 32 at epsilon = 1): running standard error over edges
  against cumulative LP seconds;
* max-slack LP (self-coupled N = 500 at epsilon = 1): tolerance-limited error, the
  independent residual check of the answer, against its seconds (one point per solve);
* theory solver (critical kernel): |Lambda - 4 x0^2| / Lambda against seconds over grids;
* hit-and-run mean slack: when a max-entropy study's ``trace.parquet`` exists
  (``--max-entropy DIR``), the MCSE of one of its runs against seconds.

Monte Carlo estimators should fall like ``t^(-1/2)``; the figure shows that slope.
Writes ``error_time.parquet`` and ``error_time.png`` to ``--out``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

from ensembles import run_ensemble
from ensembles.disorder.tasks import yarn_threshold
from polycone import max_slack, random_edges, self_coupled_fiber, theory, threshold, yarn
from studies._common import (
    Modes,
    existing_dir,
    figure,
    mode_values,
    parser,
    report,
    save,
    save_table,
)

__all__ = ["MODES", "main", "running_se"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "thresholds": (60, 400, "yarn thresholds"),
    "edges": (60, 300, "random edges"),
    "fibre_N": (200, 500, "self-coupled fibre length N of the max-slack LP"),
}


def running_se(values: np.ndarray, seconds: np.ndarray, min_n: int = 5) -> pd.DataFrame:
    """Standard error of the running mean against cumulative seconds."""
    x = np.asarray(values, dtype=float)
    t = np.cumsum(np.asarray(seconds, dtype=float))
    n = np.arange(1, x.size + 1)
    mean = np.cumsum(x) / n
    var = (np.cumsum(x * x) - n * mean**2) / np.maximum(n - 1, 1)
    keep = n >= min_n
    return pd.DataFrame({"seconds": t[keep], "error": np.sqrt(np.maximum(var, 0) / n)[keep],
                         "n": n[keep], "value": mean[keep]})


def main(argv: list[str] | None = None) -> None:
    ap = parser("error_time", __doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--max-entropy", type=existing_dir, help="a max-entropy study's output folder")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    frames = []
    mode = mode_values(MODES, args.quick)
    n_thr = mode["thresholds"]
    p = {"N": 32, "m": 6, "r": 2, "sigma": 0.0, "variant": "baseline", "symmetrized": False,
         "distribution": "uniform"}
    df = run_ensemble(yarn_threshold, p, n_thr, args.seed, path=args.out / "thresholds.jsonl",
                      workers=1, desc="thresholds")
    frames.append(running_se(df.N_lam_c.to_numpy(), df.seconds.to_numpy())
                  .assign(estimator="threshold mean (yarn N=32)"))
    net = yarn(32, 6, 2, seed=args.seed)
    lam = 2 * threshold(net).lam
    edges = random_edges(net, lam, mode["edges"], seed=args.seed)
    ok = np.asarray(edges.extreme, dtype=bool)
    frames.append(running_se(np.asarray(edges.order_parameter)[ok],
                             np.asarray(edges.solve_time)[ok])
                  .assign(estimator="random-edge mean slack (yarn N=32, eps=1)"))
    fib = self_coupled_fiber(mode["fibre_N"], seed=args.seed)
    lam_c = threshold(fib).lam
    rows = []
    for rep in range(3):
        r = max_slack(fib, 2 * lam_c)
        rows.append({"seconds": r.seconds, "error": max(r.max_residual, 1e-16), "n": rep + 1,
                     "value": r.order_parameter})
    frames.append(pd.DataFrame(rows).assign(estimator="max-slack LP residual (self-coupled)"))
    exact = theory.Lambda_c()
    rows = []
    theory.solve_mean_field(theory.critical_kernel(), p=2, panels=1, estimate_error=False)
    for pp in (2, 3, 4, 6, 8, 12):
        sols = [theory.solve_mean_field(theory.critical_kernel(), p=pp, panels=1,
                                        estimate_error=False) for _ in range(5)]
        sol = sols[0]
        rows.append({"seconds": float(np.median([x.seconds for x in sols])),
                     "error": max(abs(sol.Lambda - exact) / exact, 1e-17), "n": sol.n,
                     "value": sol.Lambda})
    frames.append(pd.DataFrame(rows).assign(estimator="theory solver (critical Lambda_c)"))
    if args.max_entropy is not None and (args.max_entropy / "trace.parquet").is_file():
        me = pd.read_parquet(args.max_entropy / "trace.parquet")
        if len(me):  # one run: the first sample's smallest epsilon
            one = me[(me["sample"] == me["sample"].min()) & (me.eps == me.eps.min())]
            frames.append(pd.DataFrame({"seconds": one.seconds, "error": one.order_parameter_se,
                                        "n": one.n_draws, "value": one.order_parameter})
                          .assign(estimator="hit-and-run mean slack (max entropy)"))
    table = pd.concat(frames, ignore_index=True)
    save_table(table, args.out / "error_time.parquet")
    _figure(table, args.out / "error_time.png")
    last = table.groupby("estimator").tail(1)
    with pd.option_context("display.width", 160, "display.precision", 4):
        print(last[["estimator", "n", "seconds", "error", "value"]].to_string(index=False))
    report(args.out, t0)


def _figure(table: pd.DataFrame, path: Path) -> None:
    fig, ax = figure(1, (7.5, 5), style=None)
    for name, g in table.groupby("estimator"):
        ax.plot(g.seconds, g.error, "o-" if len(g) < 20 else "-", ms=3, label=name)
        if len(g) >= 20:  # a t^(-1/2) guide through the Monte Carlo curve's last point
            t = np.geomspace(g.seconds.iloc[len(g) // 4], g.seconds.iloc[-1], 10)
            ax.plot(t, g.error.iloc[-1] * (t / t[-1]) ** -0.5, "k:", lw=0.8)
    ax.set(xscale="log", yscale="log", xlabel="wall seconds", ylabel="error (SE, MCSE, residual)",
           title="error against run time (dotted: t^-1/2)")
    ax.legend(fontsize=7)
    save(fig, path)


if __name__ == "__main__":
    main()
