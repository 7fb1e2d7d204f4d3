"""Study: strength and progressive failure of the abstract yarn, against fibre bundles.

For yarns m = 6, r = 2 (baseline, sigma = 0) at each N, each sample's threshold
``lam_c`` is computed, then at ``lam = f lam_c`` for each factor f (1.5 and 3):

* the strength ``max <T>`` over ``cone(lam) ∩ {T <= 1}`` (unit breaking tension per
  element; :func:`polycone.failure`), and the load per row ``sum T / sum N``;
* progressive failure (:func:`polycone.progressive_failure`): break a critical element
  (largest LP tension; ties uniform at random from the sample's seed), cut the fibre
  there, recompute (warm), until the cone is {0}; the strength after each break, the
  number of breaks to collapse, the break positions along the fibres.

Samples run through :func:`ensembles.run_ensemble` (resumable: ``--out/samples/*.jsonl``;
on Dask with ``--scheduler``); the same root seed gives the same yarns at every factor.

Writes ``samples.parquet`` (one row per sample and factor; the failure curve and break
positions as JSON lists), ``summary.parquet`` (per N and factor: strength mean, SE, CV,
Weibull shape and scale by maximum likelihood with bootstrap errors, breaks to collapse,
breaks per fibre, first-break drop, mean break position) and ``failure.png`` (Weibull
plot, failure curves, breaks to collapse against N, break positions).

Equal-load-sharing (ELS) fibre bundle with the same number of elements ``n`` and the
same unit strengths: it holds ``<T> = 1`` (every element at its strength), and since the
load of a broken element is shared by all others, the first break overloads them all:
under load control it collapses in one avalanche of ``n`` breaks; broken one at a time
(the residual-strength curve, comparable to the yarn's) its strength after ``k`` breaks
is ``1 - k/n`` and it takes ``n`` breaks to collapse.

Run as ``python -m studies failure [--quick]``.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ensembles import run_ensemble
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
    save,
    save_table,
)

__all__ = ["MODES", "els_curve", "main", "points", "weibull_fit", "yarn_failure"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "samples": (20, 100, "samples per point at N <= 64"),
    "samples_large": (8, 100, "samples per point at N > 64"),
}
#: fibre lengths of both modes
SIZES = [32, 64, 128]


def yarn_failure(params: dict, seed: np.random.SeedSequence) -> dict:
    """Threshold, strength and progressive failure of one yarn sample at ``factor lam_c``."""
    from polycone import progressive_failure, threshold, yarn
    from polycone.seeds import child_seed, network_seed

    net = yarn(params["N"], params["m"], params["r"], sigma=params["sigma"],
               variant=params["variant"], seed=network_seed(seed))
    thr = threshold(net)
    if not math.isfinite(thr.lam):
        return {"lam_c": thr.lam, "N_lam_c": math.inf, "collapsed": False, "n_breaks": 0}
    # the tie-break stream is the sample's child (1,): the same at every factor
    tie = np.random.default_rng(child_seed(seed, 1))
    # strict=False: a step whose tensions fail the check even after polishing is counted
    # (n_unchecked, max_residual; reported in the summary) rather than losing the sample
    fr = progressive_failure(net, params["factor"] * thr.lam, tie_break=params["tie_break"],
                             seed=tie, strict=False)
    rec = fr.record()
    for key in ("rule", "tie_break", "seconds"):
        rec.pop(key)
    return {"lam_c": thr.lam, "N_lam_c": net.N_mean * thr.lam, **rec,
            "load_per_row": fr.strength * fr.n_elements / float(net.N.sum()),
            "curve": json.dumps([round(float(s), 12) for s in fr.strengths]),
            "positions": json.dumps([round(float(x), 6) for x in fr.breaks.position]),
            "piece_positions": json.dumps([round(float(x), 6)
                                           for x in fr.breaks.piece_position]),
            "failure_seconds": fr.seconds}


def els_curve(n: int, k: np.ndarray) -> np.ndarray:
    """Residual strength (per element) of an ELS bundle of ``n`` unit-strength elements
    after ``k`` elements are broken one at a time: ``1 - k/n`` (0 beyond ``n``)."""
    return np.clip(1 - np.asarray(k, dtype=float) / n, 0, None)


def weibull_fit(x: np.ndarray, n_boot: int = 200, seed: int = 0) -> dict:
    """Two-parameter Weibull fit ``F(s) = 1 - exp(-(s/scale)^shape)`` by maximum
    likelihood (location 0), with bootstrap standard errors over the samples."""
    import warnings

    from scipy.stats import weibull_min

    x = np.asarray(x, dtype=float)
    x = x[x > 0]
    if x.size < 3 or np.ptp(x) == 0:
        return {"shape": math.nan, "shape_se": math.nan, "scale": math.nan,
                "scale_se": math.nan}
    rng = np.random.default_rng(seed)
    with warnings.catch_warnings():  # resamples of few distinct values warn in the start
        warnings.simplefilter("ignore", RuntimeWarning)
        shape, _, scale = weibull_min.fit(x, floc=0)
        boot = np.array([weibull_min.fit(rng.choice(x, x.size), floc=0)[::2]
                         for _ in range(n_boot)])
    return {"shape": shape, "shape_se": float(boot[:, 0].std(ddof=1)), "scale": scale,
            "scale_se": float(boot[:, 1].std(ddof=1))}


def points(quick: bool, Ns: list[int] | None, factors: list[float], samples: int | None,
           m: int, r: int, sigma: float, tie_break: str) -> list[dict]:
    """One point per (N, factor); ``n`` samples per point."""
    mode = mode_values(MODES, quick)
    base = {"m": m, "r": r, "sigma": sigma, "variant": "baseline", "tie_break": tie_break}
    return grid_points(base, ({"N": N, "factor": f} for N in Ns or SIZES for f in factors),
                       samples=samples,
                       default=lambda p: mode["samples" if p["N"] <= 64 else "samples_large"])


def summarize(df: pd.DataFrame, seed: int) -> dict:
    """Strength statistics, Weibull fit and failure counts of one point."""
    ok = df[np.isfinite(df.lam_c)]
    s = ok.strength.to_numpy()
    nb = ok.n_breaks.to_numpy(dtype=float)
    drop1 = 1 - ok.strength_1 / ok.strength
    row = {"n": len(df), "never": int((~np.isfinite(df.lam_c)).sum()),
           "strength_mean": s.mean(), "strength_se": s.std(ddof=1) / math.sqrt(s.size),
           "strength_cv": s.std(ddof=1) / s.mean(), "load_per_row": ok.load_per_row.mean(),
           **weibull_fit(s, seed=seed),
           "n_breaks_mean": nb.mean(), "n_breaks_se": nb.std(ddof=1) / math.sqrt(nb.size),
           "n_breaks_median": float(np.median(nb)),
           "breaks_per_fiber": float(ok.breaks_per_fiber.mean()),
           "n_elements": float(ok.n_elements.mean()), "n_fibers": float(ok.n_fibers.mean()),
           "first_break_drop": float(drop1.mean()),
           "first_break_collapse": float((ok.n_breaks == 1).mean()),
           "mean_position": float(np.mean(np.concatenate(
               [json.loads(p) for p in ok.positions]))),
           "all_proven": bool(ok.proof.isin(["forced_zeros", "farkas", "solver"]).all()),
           "n_unchecked": int(ok.n_unchecked.sum()), "max_residual": float(ok.max_residual.max()),
           "task_seconds": float(df.seconds.sum())}
    return row


def _curves(df: pd.DataFrame) -> np.ndarray:
    """Failure curves normalized by the unbroken strength, padded with 0 after collapse."""
    cs = [np.array(json.loads(c)) for c in df.curve]
    K = max(len(c) for c in cs)
    out = np.zeros((len(cs), K))
    for i, c in enumerate(cs):
        out[i, :len(c)] = c / c[0]
    return out


def _figure(summary: pd.DataFrame, samples: pd.DataFrame, path: Path) -> None:
    fig, axes = figure(4, (22, 5.4))
    ax = axes[0]
    for (N, f), sub in samples.groupby(["N", "factor"]):
        s = np.sort(sub.strength.to_numpy())
        F = (np.arange(1, s.size + 1) - 0.3) / (s.size + 0.4)  # median ranks
        line = ax.plot(np.log(s), np.log(-np.log(1 - F)), "o", ms=3,
                       label=f"N={N}, {f:g} lam_c")[0]
        w = summary[(summary.N == N) & (summary.factor == f)].iloc[0]
        grid = np.linspace(s.min(), s.max(), 50)
        if np.isfinite(w["shape"]):  # ln(-ln(1 - F)) = shape (ln s - ln scale)
            ax.plot(np.log(grid), w["shape"] * (np.log(grid) - math.log(w["scale"])),
                    color=line.get_color(), lw=1)
    ax.set(xlabel="ln strength (max <T>, unit element strength)",
           ylabel="ln(-ln(1 - F))", title="Weibull plot (lines: ML fits)")
    ax.legend(fontsize=6)
    ax = axes[1]
    for (N, f), sub in samples.groupby(["N", "factor"]):
        c = _curves(sub)
        k = np.arange(c.shape[1])
        ax.plot(k, c.mean(axis=0), marker=".", label=f"N={N}, {f:g} lam_c")
    n_el = samples.n_elements.min()
    kk = np.arange(0, int(samples.n_breaks.max()) + 2)
    ax.plot(kk, els_curve(int(n_el), kk), "k--", label=f"ELS, n = {int(n_el)} elements")
    ax.set(xlabel="breaks k", ylabel="strength after k breaks / unbroken strength",
           title="failure curves (mean over samples)")
    ax.legend(fontsize=6)
    ax = axes[2]
    for f, sub in summary.groupby("factor"):
        ax.errorbar(sub.N, sub.n_breaks_mean, yerr=sub.n_breaks_se, marker="o", capsize=3,
                    label=f"yarn, {f:g} lam_c")
    ax.plot(summary.N, summary.n_fibers, "k:", label="number of fibres m r")
    ax.set(xscale="log", yscale="log", xlabel="N", ylabel="breaks to collapse",
           title="breaks to collapse (ELS: n = (N+1) m r, off the scale)")
    ax.legend(fontsize=7)
    ax = axes[3]
    pos = samples.assign(p=samples.positions.map(json.loads)).explode("p").dropna(subset="p")
    for f, sub in pos.groupby("factor"):
        ax.hist(sub.p.astype(float), bins=20, range=(0, 1), histtype="step", density=True,
                label=f"{f:g} lam_c")
    ax.set(xlabel="break position along the fibre (e / N)", ylabel="density",
           title="where the breaks sit")
    ax.legend(fontsize=7)
    save(fig, path)


def _args(argv):
    ap = parser("failure", __doc__)
    ap.add_argument("--quick", action="store_true", help="fewer samples (~2 min)")
    ap.add_argument("--N", type=integer(4), nargs="+",
                    help=f"fibre lengths ({' '.join(map(str, SIZES))})")
    ap.add_argument("--samples", type=integer(3),
                    help=f"samples per point (at N <= 64: {mode_help(MODES, 'samples')}; "
                         f"at N > 64: {mode_help(MODES, 'samples_large')})")
    ap.add_argument("--factors", type=real(1, open_min=True), nargs="+",
                    default=[1.5, 3.0], help="lam / lam_c of each sample (> 1)")
    ap.add_argument("--m", type=integer(2, even=True), default=6, help="rows (even)")
    ap.add_argument("--r", type=integer(1), default=2, help="fibres per row")
    ap.add_argument("--sigma", type=real(0, 1 / math.sqrt(3)), default=0.0)
    ap.add_argument("--tie-break", choices=("random", "index"), default="random",
                    help="among critical elements (default: uniform, from the sample seed)")
    ap.add_argument("--scheduler", default=None,
                    help="Dask scheduler address (default: $DASK_SCHEDULER_ADDRESS if set, "
                         "else local processes)")
    ap.add_argument("--workers", type=integer(1), default=None,
                    help="processes (default: all cores)")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> None:
    """Run the study (see the module docstring)."""
    args = _args(argv)
    t0 = time.perf_counter()
    (args.out / "samples").mkdir(parents=True, exist_ok=True)
    tables, rows = [], []
    for p in points(args.quick, args.N, args.factors, args.samples, args.m, args.r,
                    args.sigma, args.tie_break):
        n = p.pop("n")
        key = point_key(p)
        t1 = time.perf_counter()
        df = run_ensemble(yarn_failure, p, n, args.seed, path=args.out / "samples" /
                          f"{key}.jsonl", workers=args.workers,
                          desc=f"N={p['N']} lam={p['factor']:g} lam_c",
                          scheduler=args.scheduler)
        tables.append(df)
        rows.append({**p, **summarize(df, args.seed), "seconds": time.perf_counter() - t1})
    samples = pd.concat(tables, ignore_index=True)
    summary = pd.DataFrame(rows)
    save_table(samples, args.out / "samples.parquet")
    save_table(summary, args.out / "summary.parquet")
    _figure(summary, samples, args.out / "failure.png")
    cols = ["N", "factor", "n", "strength_mean", "strength_se", "strength_cv",
            "load_per_row", "shape", "shape_se", "scale", "n_breaks_mean", "n_breaks_se",
            "n_breaks_median", "breaks_per_fiber", "first_break_drop", "first_break_collapse",
            "mean_position", "n_elements", "all_proven", "n_unchecked", "max_residual",
            "task_seconds"]
    with pd.option_context("display.width", 250, "display.precision", 4,
                           "display.max_columns", 30):
        print(summary[cols].to_string(index=False))
    print("ELS bundle, same n elements, unit strengths: strength 1 per element; one at a "
          "time it collapses after n breaks (1 - k/n); under load control the first "
          f"break takes all n. Wrote {args.out} in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
