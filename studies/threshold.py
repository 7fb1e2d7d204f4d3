"""Study: the critical ``N<lambda>`` of the abstract yarn model against N (paper Fig. 3c).

For each point (N, m, r, sigma, distribution, variant, symmetrized) it runs
per-sample thresholds through :func:`ensembles.run_ensemble` (resumable: samples
are kept in ``--out/samples/*.jsonl`` as they finish) and writes to ``--out``
(default ``results/threshold``):

* ``samples.parquet``: one row per sample (parameters, seed, ``N_lam_c``, LP solves, seconds);
* ``summary.parquet``: per point, the mean over locked samples with its standard error,
  the median with the SE of its distribution-free (order-statistic) 95% interval
  ``N_lam_c_lo95``, ``N_lam_c_hi95`` (also the interval of the 1/2 crossing of the locking
  probability),
  the fraction that never lock, sample count and wall seconds;
* ``threshold.png``: the statistics against N with the paper's 7.3 +- 0.2 and the
  mean-field ``N lambda_c = 2 Lambda_c`` (``polycone.theory.N_lambda_c()``, about
  6.83); the distribution of per-sample thresholds; the locking probability curves.

Run as ``python -m studies threshold [--quick]``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

from ensembles import locking_curve, run_ensemble, summarize_thresholds
from ensembles.disorder.tasks import yarn_threshold
from polycone import theory, yarn
from polycone.networks import XI_DISTRIBUTIONS
from studies._common import (
    Modes,
    check_builder,
    figure,
    grid_points,
    integer,
    mode_values,
    parser,
    point_key,
    real,
    report,
    save,
    save_table,
)

__all__ = ["MODES", "main", "points"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "N": ([4, 8, 16, 32, 64], [4, 8, 16, 32, 64, 128], "sizes N"),
    "samples": (150, 1000, "samples per point at N <= 64"),
    "samples_large": (150, 300, "samples per point at N > 64"),
    "variant_N": ([32], [32, 64], "sizes of the variant points"),
    "variant_samples": (25, 1000, "samples per variant point"),
}

PAPER = (7.3, 0.2)
#: the mean-field critical ``N lambda_c = 2 Lambda_c`` (``polycone.theory``), not a rounded copy
MEAN_FIELD = theory.N_lambda_c()


def points(quick: bool, Ns: list[int] | None, samples: int | None, m: int, r: int,
           sigma: float, distribution: str, variants: bool = True) -> list[dict]:
    """The parameter points of the study: baseline over N, variants at N = 32 (and 64)."""
    mode = mode_values(MODES, quick)
    base = {"m": m, "r": r, "sigma": sigma, "distribution": distribution,
            "variant": "baseline", "symmetrized": False}
    out = grid_points(base, ({"N": N} for N in Ns or mode["N"]), samples=samples,
                      default=lambda p: mode["samples" if p["N"] <= 64 else "samples_large"])
    for N in mode["variant_N"] if variants else []:
        out += grid_points(base, [{"N": N, "variant": "uniform"}, {"N": N, "symmetrized": True},
                                  {"N": N, "sigma": 0.3}, {"N": N, "m": 2 * m}],
                           samples=samples, default=mode["variant_samples"])
    return out


def _label(p: dict) -> str:
    tags = [p["variant"]] + (["symmetrized"] if p["symmetrized"] else [])
    return f"m={p['m']} r={p['r']} sigma={p['sigma']:g} " + " ".join(tags)


def _figure(summary: pd.DataFrame, samples: pd.DataFrame, path: Path) -> None:
    import seaborn as sns

    fig, axes = figure(3, (16, 6.2))
    ax = axes[0]
    for (lab, stat), sub in summary.groupby(["label", "statistic"]):
        sub = sub.sort_values("N")
        ax.errorbar(sub.N, sub.N_lam_c, yerr=sub.N_lam_c_se, marker="o", capsize=3, ls="-" if
                    stat == "median" else ":", label=f"{lab}: {stat}", alpha=0.85)
    ax.axhspan(PAPER[0] - PAPER[1], PAPER[0] + PAPER[1], color="grey", alpha=0.25,
               label="paper 7.3 +- 0.2")
    ax.axhline(MEAN_FIELD, color="k", ls="--", lw=1, label=f"mean field {MEAN_FIELD:.3f}")
    ax.set(xscale="log", xlabel="N", ylabel=r"$N\langle\lambda\rangle_c$",
           title="critical N<lambda> (locked samples: mean; all: median)")
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(0.0, -0.14), ncol=2)
    base = samples[(samples.variant == "baseline") & ~samples.symmetrized
                   & (samples.sigma == samples.sigma.min()) & (samples.m == samples.m.min())]
    fin = base[np.isfinite(base.N_lam_c)]
    sns.histplot(data=fin, x="N_lam_c", hue="N", log_scale=True, element="step", fill=False,
                 stat="density", common_norm=False, ax=axes[1], palette="viridis")
    axes[1].set(title="per-sample thresholds (baseline)", xlabel=r"$N\lambda_c$ per sample")
    grid = np.linspace(0, 20, 401)
    for N, sub in base.groupby("N"):
        lc = locking_curve(sub.N_lam_c.to_numpy(), grid)
        axes[2].plot(lc.N_lam_c, lc.P, label=f"N={N}")
    axes[2].axhline(0.5, color="k", lw=0.8)
    axes[2].set(xlabel=r"$N\langle\lambda\rangle$", ylabel="P(locked)",
                title="locking probability (baseline)")
    axes[2].legend(fontsize=7)
    save(fig, path)


def main(argv: list[str] | None = None) -> None:
    """Run the study (see the module docstring)."""
    ap = parser("threshold", __doc__)
    ap.add_argument("--quick", action="store_true", help="fewer N and samples (minutes)")
    ap.add_argument("--N", type=integer(2), nargs="+", help="fiber lengths (default by mode)")
    ap.add_argument("--samples", type=integer(1), help="samples per point (default by mode)")
    ap.add_argument("--m", type=integer(2, even=True), default=6)
    ap.add_argument("--r", type=integer(1), default=2)
    ap.add_argument("--sigma", type=real(0), default=0.0)
    ap.add_argument("--distribution", choices=XI_DISTRIBUTIONS, default="uniform")
    ap.add_argument("--no-variants", action="store_true",
                    help="skip the variant points (uniform, symmetrized, sigma, m) at N = 32, 64")
    ap.add_argument("--scheduler", default=None,
                    help="Dask scheduler address, e.g. tcp://host:8786 (default: "
                         "$DASK_SCHEDULER_ADDRESS if set, else local processes)")
    ap.add_argument("--workers", type=integer(1), default=None,
                    help="processes (default: all cores)")
    args = ap.parse_args(argv)
    check_builder(ap, yarn, {"sigma": "--sigma", "distribution": "--distribution"}, N=2,
                  m=args.m, r=args.r, sigma=args.sigma, distribution=args.distribution)
    t0 = time.perf_counter()
    (args.out / "samples").mkdir(parents=True, exist_ok=True)
    tables, rows = [], []
    for p in points(args.quick, args.N, args.samples, args.m, args.r, args.sigma,
                    args.distribution, variants=not args.no_variants):
        n = p.pop("n")
        key = point_key(p)
        t1 = time.perf_counter()
        df = run_ensemble(yarn_threshold, p, n, args.seed, path=args.out / "samples" /
                          f"{key}.jsonl", workers=args.workers, desc=f"N={p['N']} {_label(p)}",
                          scheduler=args.scheduler)
        wall = time.perf_counter() - t1
        tables.append(df)
        s = summarize_thresholds(df.N_lam_c.to_numpy(), seed=args.seed)
        common = {**p, "label": _label(p), "n": s.n, "never": s.never,
                  "task_seconds": float(df.seconds.sum()), "seconds": wall}
        rows.append({**common, "statistic": "mean", "N_lam_c": s.mean, "N_lam_c_se": s.se})
        rows.append({**common, "statistic": "median", "N_lam_c": s.median,
                     "N_lam_c_se": s.median_se,
                     "N_lam_c_lo95": s.crossing_lo, "N_lam_c_hi95": s.crossing_hi})
    samples = pd.concat(tables, ignore_index=True)
    summary = pd.DataFrame(rows)
    save_table(samples, args.out / "samples.parquet")
    save_table(summary, args.out / "summary.parquet")
    _figure(summary, samples, args.out / "threshold.png")
    cols = ["N", "label", "statistic", "N_lam_c", "N_lam_c_se", "n", "never", "task_seconds"]
    report(args.out, t0, ("", summary, cols),
           lines=(f"paper: N<lambda_c> = {PAPER[0]} +- {PAPER[1]} for N >~ 30; mean field "
                  f"{MEAN_FIELD:.4f}",))


if __name__ == "__main__":
    main()
