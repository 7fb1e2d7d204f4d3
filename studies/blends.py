"""Study: thresholds of yarns with fibre-length distributions and two-type blends.

Three scans of the abstract yarn (m rows of L = r N columns, baseline shuffling), each
point a set of per-sample thresholds run through :func:`ensembles.run_ensemble`
(resumable: ``--out/samples/*.jsonl``; on Dask with ``--scheduler``):

* ``cv``: fibre lengths lognormal or gamma with mean N and CV 0..1 (``yarn(length=,
  cv=)``);
* ``length``: a blend of fixed-length fibres N and ``--long-N`` (default 4N) at length
  (mass) fraction ``phi`` of the long ones (``yarn(blend=FiberType(4N), phi=)``), on
  rows that hold two long fibres (``r`` raised to ``2 long_N / N`` if needed: 8 by
  default);
* ``friction``: a blend of two types of length N whose contacts' ``xi`` are scaled by 1
  and ``--xi-scale`` (default 0.5; a mixed contact gets the geometric mean).

Per point: median of ``N_mean <lambda_c>`` (``N_mean`` the sample's mean fibre length)
with a bootstrap error, the 1/2 crossing of the locking probability with a 95%
interval, the mean over locked samples with its SE, the fraction that never lock; the
same for ``N <lambda_c>`` (in units of the short fibre, N fixed). Writes
``samples.parquet``, ``summary.parquet`` and ``blends.png`` to ``--out``.

``N_mean <lambda_c>`` constant in ``phi`` is the "proportional" rule: ``1/N_mean`` is
linear in the length fraction, so then ``<lambda_c>`` interpolates linearly between the
pure yarns. Below that line, long fibres lower the threshold more than proportionally.

Run as ``python -m studies blends [--quick]``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ensembles import locking_curve, run_ensemble, summarize_thresholds
from studies._common import (
    Modes,
    figure,
    grid_points,
    integer,
    mode_help,
    mode_values,
    parser,
    point_key,
    real,
    report,
    save,
    save_table,
)

__all__ = ["MODES", "blend_threshold", "main", "points"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "cv": ([0.0, 0.5, 1.0], [0.0, 0.25, 0.5, 0.75, 1.0], "length CVs"),
    "phi": ([0.0, 0.25, 0.5, 1.0], [0.0, 0.1, 0.25, 0.5, 0.75, 1.0], "blend fractions"),
    "samples": (20, 200, "samples per point"),
}


def blend_threshold(params: dict, seed: np.random.SeedSequence) -> dict:
    """Threshold of one blended yarn sample (``params``: the point, see :func:`points`)."""
    from polycone import FiberType, threshold, yarn
    from polycone.seeds import network_seed

    blend = None
    if params["scan"] != "cv":
        blend = FiberType(params["blend_N"], xi_scale=params["blend_xi_scale"])
    net = yarn(params["N"], params["m"], params["r"], sigma=params["sigma"],
               seed=network_seed(seed),
               length=params["length"], cv=params["cv"], blend=blend, phi=params["phi"])
    res = threshold(net)
    return {"lam_c": res.lam, "N_lam_c": net.N_mean * res.lam, "N1_lam_c": params["N"] * res.lam,
            "N_mean": net.N_mean, "n_fibers": net.n_fibers, "xi_mean": float(net.xi.mean()),
            "length_fraction": net.meta.get("length_fraction", 0.0), "status": res.status,
            "resolved": res.resolved, "lower": res.lower, "n_solves": res.n_solves}


def points(quick: bool, N: int, m: int, r: int, sigma: float, long_N: int, xi_scale: float,
           cvs: list[float] | None, phis: list[float] | None, laws: list[str],
           samples: int | None) -> list[dict]:
    """The parameter points of the three scans (``n``: samples per point)."""
    mode = mode_values(MODES, quick)
    cvs, phis = cvs or mode["cv"], phis or mode["phi"]
    base = {"N": N, "m": m, "r": r, "sigma": sigma, "length": "fixed", "cv": 0.0,
            "blend_N": N, "blend_xi_scale": 1.0, "phi": 0.0}
    # rows hold at least two long fibres, so that few of them are cut at the row's end
    r_long = max(r, -(-2 * long_N // N))
    scans = ([{"scan": "cv"}] if 0.0 in cvs else []) + [
        {"scan": "cv", "length": law, "cv": cv} for law in laws for cv in cvs if cv > 0]
    scans += [{"scan": "length", "r": r_long, "blend_N": long_N, "phi": p} for p in phis]
    scans += [{"scan": "friction", "blend_xi_scale": xi_scale, "phi": p} for p in phis]
    return grid_points(base, scans, samples=samples, default=mode["samples"])


def summarize(df: pd.DataFrame, seed: int) -> dict:
    """Threshold statistics of one point, in both normalizations."""
    row = {"n": len(df), "length_fraction": float(df.length_fraction.mean()),
           "N_mean": float(df.N_mean.mean()), "xi_mean": float(df.xi_mean.mean()),
           "unresolved": int((~df.resolved).sum()), "task_seconds": float(df.seconds.sum())}
    for col in ("N_lam_c", "N1_lam_c"):
        s = summarize_thresholds(df[col].to_numpy(), seed=seed)
        row.update({f"{col}_median": s.median, f"{col}_median_se": s.median_se,
                    f"{col}_lo95": s.crossing_lo, f"{col}_hi95": s.crossing_hi,
                    f"{col}_mean": s.mean, f"{col}_se": s.se})
        row["never"] = s.never
    return row


def _figure(summary: pd.DataFrame, samples: pd.DataFrame, path: Path) -> None:
    fig, axes = figure(4, (21, 5.2))
    cv = summary[summary.scan == "cv"]
    ax = axes[0]
    for law in ("lognormal", "gamma"):
        sub = pd.concat([cv[cv.cv == 0], cv[cv.length == law]]).sort_values("cv")
        if len(sub) > 1:
            ax.errorbar(sub.cv, sub.N_lam_c_median, yerr=sub.N_lam_c_median_se, marker="o",
                        capsize=3, label=f"{law}: median")
            ax.fill_between(sub.cv, sub.N_lam_c_lo95, sub.N_lam_c_hi95, alpha=0.15)
    ax.set(xlabel="CV of fibre length (mean N fixed)", ylabel=r"$N_{mean}\langle\lambda_c\rangle$",
           title="length distribution")
    ax.legend(fontsize=8)
    for ax, scan, what in ((axes[1], "length", "long fibres"),
                           (axes[2], "friction", "low-friction fibres")):
        sub = summary[summary.scan == scan].sort_values("phi")
        ax.errorbar(sub.phi, sub.N1_lam_c_median, yerr=sub.N1_lam_c_median_se, marker="o",
                    capsize=3, label=r"$N\langle\lambda_c\rangle$ (median, N short length)")
        ax.fill_between(sub.phi, sub.N1_lam_c_lo95, sub.N1_lam_c_hi95, alpha=0.15)
        ends = sub.iloc[[0, -1]]
        ax.plot(ends.phi, ends.N1_lam_c_median, "k:", label="linear between pure yarns")
        if scan == "length":
            ax.errorbar(sub.phi, sub.N_lam_c_median, yerr=sub.N_lam_c_median_se, marker="s",
                        capsize=3, label=r"$N_{mean}\langle\lambda_c\rangle$ (median)")
        else:
            ref = sub.N1_lam_c_median.iloc[0] * sub.xi_mean.iloc[0] / sub.xi_mean
            ax.plot(sub.phi, ref, "g--", label=r"$\propto 1/\langle\xi\rangle$")
        ax.set(xlabel=r"blend length fraction $\phi$", title=f"blend with {what}")
        ax.legend(fontsize=7)
    grid = np.linspace(0, 40, 801)
    for (scan, phi), sub in samples[samples.scan != "cv"].groupby(["scan", "phi"]):
        lc = locking_curve(sub.N1_lam_c.to_numpy(), grid)
        axes[3].plot(lc.N_lam_c, lc.P, ls="-" if scan == "length" else "--",
                     label=f"{scan} phi={phi:g}")
    axes[3].axhline(0.5, color="k", lw=0.8)
    axes[3].set(xlabel=r"$N\langle\lambda\rangle$", ylabel="P(locked)", xlim=(0, 30),
                title="locking probability (blends)")
    axes[3].legend(fontsize=6, ncol=2)
    save(fig, path)


def _args(argv):
    ap = parser("blends", __doc__)
    ap.add_argument("--quick", action="store_true", help="fewer points and samples (~2 min)")
    ap.add_argument("--samples", type=integer(1),
                    help=f"samples per point ({mode_help(MODES, 'samples')})")
    ap.add_argument("--N", type=integer(2), default=32, help="(mean) fibre length")
    ap.add_argument("--m", type=integer(2, even=True), default=6, help="rows (even)")
    ap.add_argument("--r", type=integer(1), default=4,
                    help="row length L = r N (the length scan: at least 2 long-N / N)")
    ap.add_argument("--sigma", type=real(0, 1 / math.sqrt(3)), default=0.0,
                    help="relative width of xi (uniform law)")
    ap.add_argument("--long-N", type=integer(2), default=None,
                    help="length of the long fibres (default 4 N)")
    ap.add_argument("--xi-scale", type=real(0, open_min=True), default=0.5,
                    help="xi scale of the second type in the friction blend")
    ap.add_argument("--cv", type=real(0), nargs="+",
                    help=f"length CVs ({mode_help(MODES, 'cv')})")
    ap.add_argument("--phi", type=real(0, 1), nargs="+",
                    help=f"blend fractions ({mode_help(MODES, 'phi')})")
    ap.add_argument("--laws", nargs="+", choices=("lognormal", "gamma"),
                    default=["lognormal", "gamma"], help="length laws of the CV scan")
    ap.add_argument("--scheduler", default=None,
                    help="Dask scheduler address (default: $DASK_SCHEDULER_ADDRESS if set, "
                         "else local processes)")
    ap.add_argument("--workers", type=integer(1), default=None,
                    help="processes (default: all cores)")
    args = ap.parse_args(argv)
    args.long_N = args.long_N or 4 * args.N
    return args


def main(argv: list[str] | None = None) -> None:
    """Run the study (see the module docstring)."""
    args = _args(argv)
    t0 = time.perf_counter()
    (args.out / "samples").mkdir(parents=True, exist_ok=True)
    tables, rows = [], []
    for p in points(args.quick, args.N, args.m, args.r, args.sigma, args.long_N,
                    args.xi_scale, args.cv, args.phi, args.laws, args.samples):
        n = p.pop("n")
        key = point_key(p)
        df = run_ensemble(blend_threshold, p, n, args.seed,
                          path=args.out / "samples" / f"{key}.jsonl", workers=args.workers,
                          desc=f"{p['scan']} {p['length']} cv={p['cv']:g} phi={p['phi']:g}",
                          scheduler=args.scheduler)
        tables.append(df)
        rows.append({**p, **summarize(df, args.seed)})
    samples = pd.concat(tables, ignore_index=True)
    summary = pd.DataFrame(rows)
    save_table(samples, args.out / "samples.parquet")
    save_table(summary, args.out / "summary.parquet")
    _figure(summary, samples, args.out / "blends.png")
    cols = ["scan", "length", "cv", "blend_N", "blend_xi_scale", "phi", "length_fraction",
            "N_lam_c_median", "N_lam_c_median_se", "N1_lam_c_median", "N1_lam_c_median_se",
            "N1_lam_c_lo95", "N1_lam_c_hi95", "N1_lam_c_mean", "N1_lam_c_se", "never", "n",
            "task_seconds"]
    with pd.option_context("display.width", 250, "display.precision", 4,
                           "display.max_columns", 30):
        print(summary[cols].to_string(index=False))
    report(args.out, t0)


if __name__ == "__main__":
    main()
