"""Study: the self-coupled fibre's threshold and critical profile as N -> infinity.

The mean-field theory (paper eq. 2) is a theory of long fibres, and the paper
"speculates the theory becomes exact in the limit of long fibers". Thresholds by the
Perron route (:mod:`polycone.perron`: O(N) per product, no LP) reach N = 10^6. For each
N this study draws self-coupled fibres (``--sigma``, default 0), computes each sample's
``Lambda_c = N lam_c / 2`` with its proven bracket, and its critical state (the Perron
vector), binned along the fibre; then

* per N: the mean and the median of ``Lambda_c`` with errors (order-statistic 95%
  interval for the median), the SD and a robust width (IQR / 1.349) with bootstrap
  errors; the width exponent ``width ~ N^p``;
* the N -> infinity limit of the mean and of the median, ``a + b N^-omega``, with omega
  from the widths (``omega = -p``, its error propagated) and with omega free, set against
  the mean-field ``Lambda_c = 4 x0^2 = 3.416131``, in units of the error;
* the disorder-averaged critical profile against the mean-field ``T(s) = 2 x0^2 [1 - 2 x
  F(x)]`` (both at unit mean over the fibre; bins of equal length in ``s``): the rms
  distance against N, with a bootstrap error and with the noise floor of the average
  subtracted, and its decay exponent.

Outputs in ``--out`` (default ``results/long_fibre``): ``samples.parquet`` (one row a
sample), ``summary.parquet`` (per N), ``profile.parquet`` (per N and bin),
``long_fibre.png`` and ``long_fibre.json`` (the fits and the answer). Samples are kept
in ``--out/samples/*.jsonl`` as they finish: an interrupted run resumes, and a larger
``--samples`` extends it.

Run as ``python -m studies long_fibre [--quick]``.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from studies._common import (
    Modes,
    by_mode,
    figure,
    integer,
    parser,
    point_key,
    real,
    report,
    save,
    save_table,
)

__all__ = ["MODES", "main", "perron_sample", "profile_distance"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "N": ([1000, 10_000, 100_000], [1000, 10_000, 100_000, 1_000_000], "sizes N"),
    "samples": ([200, 100, 20], [1000], "samples per N"),
}

#: Elements per bin below which a bin is too coarse to compare (the smallest N).
MIN_PER_BIN = 4


def perron_sample(params: dict, seed: np.random.SeedSequence) -> dict:
    """One self-coupled fibre by the Perron route: ``Lambda_c``, its bracket, timing,
    and the critical state ``T / <T>`` averaged in ``params['bins']`` equal bins of
    ``s = (e + 1/2) / (N + 1)`` (columns ``profile_k``)."""
    from polycone import self_coupled_fiber, threshold
    from polycone.seeds import network_seed

    N, bins = int(params["N"]), int(params["bins"])
    net = self_coupled_fiber(N, sigma=params.get("sigma", 0.0), seed=network_seed(seed))
    t0 = time.perf_counter()
    r = threshold(net, method="perron")
    seconds = time.perf_counter() - t0
    T = r.T / r.T.mean()
    s = (np.arange(N + 1) + 0.5) / (N + 1)
    k = np.minimum((s * bins).astype(int), bins - 1)
    prof = np.bincount(k, weights=T, minlength=bins) / np.bincount(k, minlength=bins)
    rec = {"Lambda_c": N * r.lam / 2, "Lambda_c_lower": N * r.lower / 2,
           "rel_bracket": (r.lam - r.lower) / r.lam, "resolved": bool(r.resolved),
           "seconds": seconds,
           "block_size": r.meta["perron"]["block_size"], "n_products": r.meta["perron"][
               "n_products"]}
    rec.update({f"profile_{i}": float(v) for i, v in enumerate(prof)})
    return rec


def _mean_field_bins(bins: int, per_bin: int = 400) -> np.ndarray:
    """The mean-field critical profile averaged over each bin (unit mean over [0, 1])."""
    from polycone import theory

    s = (np.arange(bins * per_bin) + 0.5) / (bins * per_bin)
    return theory.critical_profile(s).reshape(bins, per_bin).mean(axis=1)


def profile_distance(P: np.ndarray, ref: np.ndarray, rng: np.random.Generator,
                     n_boot: int = 400) -> dict:
    """rms distance between the sample mean of the rows of ``P`` and ``ref``: the plain
    value, its bootstrap error over samples, and the value with the average's own noise
    ``sum_k se_k^2 / bins`` subtracted (a distance that sampling noise alone cannot
    make)."""
    n, bins = P.shape
    mean = P.mean(axis=0)
    d = float(np.sqrt(np.mean((mean - ref) ** 2)))
    idx = rng.integers(0, n, size=(n_boot, n))
    boot = np.sqrt(np.mean((P[idx].mean(axis=1) - ref) ** 2, axis=1))
    noise = float(np.mean(P.var(axis=0, ddof=1) / n))
    return {"rms": d, "rms_se": float(np.std(boot, ddof=1)),
            "rms_debiased": float(np.sqrt(max(d * d - noise, 0.0))), "noise_rms": math.sqrt(noise)}


def _summary(df: pd.DataFrame, rng: np.random.Generator, n_boot: int = 400) -> dict:
    from ensembles import summarize_thresholds

    x = df.Lambda_c.to_numpy()
    s = summarize_thresholds(x, n_boot=n_boot, seed=int(rng.integers(2**31)))
    iqr = lambda v: (np.quantile(v, 0.75, axis=-1) - np.quantile(v, 0.25, axis=-1)) / 1.349  # noqa: E731
    boot = rng.choice(x, size=(n_boot, x.size))
    return {"n": x.size, "mean": s.mean, "mean_se": s.se, "median": s.median,
            "median_se": s.median_se, "median_lo95": s.crossing_lo,
            "median_hi95": s.crossing_hi, "sd": float(np.std(x, ddof=1)),
            "sd_se": float(np.std(np.std(boot, axis=1, ddof=1), ddof=1)),
            "width": float(iqr(x)), "width_se": float(np.std(iqr(boot), ddof=1)),
            "rel_bracket_max": float(df.rel_bracket.max()),
            "seconds_median": float(df.seconds.median()), "task_seconds": float(df.seconds.sum())}


def _extrapolations(summary: pd.DataFrame) -> dict:
    """Mean and median to N -> infinity with omega from the widths (error propagated by
    refitting at omega +- its error) and with omega free (when the sizes allow)."""
    from ensembles import extrapolate, fit_width
    from polycone import theory

    out: dict = {"Lambda_c_mean_field": theory.Lambda_c()}
    N = summary.N.to_numpy(float)
    wf = fit_width(N, summary.width.to_numpy(), summary.width_se.to_numpy())
    om, om_se = -wf.exponent, wf.exponent_se
    out["width_exponent"], out["width_exponent_se"] = wf.exponent, wf.exponent_se
    for stat in ("mean", "median"):
        v, se = summary[stat].to_numpy(), summary[f"{stat}_se"].to_numpy()
        fit = extrapolate(N, v, se, omega=om)
        shifts = [extrapolate(N, v, se, omega=o).a for o in (om - om_se, om + om_se)
                  if o > 0]
        a_om = max((abs(a - fit.a) for a in shifts), default=0.0)
        a_se = math.hypot(fit.a_se, a_om)
        rec = {"a": fit.a, "b": fit.b, "a_se_stat": fit.a_se, "a_se_omega": a_om, "a_se": a_se,
               "omega": om, "chi2_dof": fit.chi2_dof,
               "z_mean_field": (fit.a - theory.Lambda_c()) / a_se}
        if N.size >= 4:
            free = extrapolate(N, v, se)
            rec.update({"a_free": free.a, "a_free_se": free.a_se, "omega_free": free.omega,
                        "omega_free_se": free.omega_se})
        out[stat] = rec
    return out


def _answer(fits: dict, dist: pd.DataFrame) -> str:
    ref = fits["Lambda_c_mean_field"]
    m = fits["mean"]
    verdict = ("consistent with the mean field" if abs(m["z_mean_field"]) < 2 else
               "different from the mean field")
    within = dist.N[dist.rms_debiased <= 0]
    noise = (f"within the noise of the average from N = {int(within.min())} on"
             if len(within) else "above the noise of the average at every N")
    return (f"Lambda_c(N -> inf) = {m['a']:.5f} +- {m['a_se']:.5f} (mean), "
            f"{fits['median']['a']:.5f} +- {fits['median']['a_se']:.5f} (median) against "
            f"4 x0^2 = {ref:.6f}: {verdict} ({m['z_mean_field']:+.1f} SE); the critical "
            f"profile's rms distance from the mean field falls from {dist.rms.iloc[0]:.2g} "
            f"at N = {int(dist.N.iloc[0])} to {dist.rms.iloc[-1]:.2g} at N = "
            f"{int(dist.N.iloc[-1])}, {noise}.")


def _figure(summary: pd.DataFrame, prof: pd.DataFrame, dist: pd.DataFrame, fits: dict,
            path: Path) -> None:
    fig, axes = figure(3, (17, 5.2))
    ax = axes[0]
    om = fits["mean"]["omega"]
    t = summary.N.to_numpy(float) ** -om
    for stat, mk in (("mean", "o"), ("median", "s")):
        ax.errorbar(t, summary[stat], yerr=summary[f"{stat}_se"], marker=mk, ls="none",
                    capsize=3, label=stat)
        grid = np.linspace(0, t.max() * 1.05, 50)
        f = fits[stat]
        ax.plot(grid, f["a"] + f["b"] * grid, lw=0.8, alpha=0.6)
    ax.axhline(fits["Lambda_c_mean_field"], color="k", ls="--", lw=1, label="4 x0^2 = 3.4161")
    ax.set(xlabel=rf"$N^{{-\omega}}$, $\omega = {om:.3f}$", ylabel=r"$\Lambda_c$",
           title="self-coupled fibre: threshold against size")
    ax.legend(fontsize=8)
    ax = axes[1]
    for N, sub in prof.groupby("N"):
        ax.plot(sub.s, sub.T_mean, label=f"N = {int(N):.0e}", lw=1)
    ref = prof[prof.N == prof.N.max()]
    ax.plot(ref.s, ref.mean_field, "k--", lw=1.2, label="mean field")
    ax.set(xlabel="s", ylabel=r"$T / \langle T\rangle$", title="critical profile (Perron)")
    ax.legend(fontsize=8)
    ax = axes[2]
    ax.errorbar(dist.N, dist.rms, yerr=dist.rms_se, marker="o", capsize=3, label="rms")
    ax.plot(dist.N, dist.rms_debiased.where(dist.rms_debiased > 0), "s:",
            label="rms, noise removed (none left: not drawn)")
    ax.plot(dist.N, dist.noise_rms, "x:", color="grey", label="noise of the average")
    ax.set(xscale="log", yscale="log", xlabel="N", ylabel="rms distance",
           title="profile against mean field")
    ax.legend(fontsize=8)
    save(fig, path)


def main(argv: list[str] | None = None) -> None:
    """Run the study (see the module docstring)."""
    ap = parser("long_fibre", __doc__)
    ap.add_argument("--quick", action="store_true", help="N to 10^5, fewer samples (~30 s)")
    ap.add_argument("--N", type=integer(8, even=True), nargs="+",
                    help="fibre lengths (default 10^3..10^6; quick 10^3..10^5)")
    ap.add_argument("--samples", type=integer(3), nargs="+",
                    help="samples per N, one value or one per N (default 1000; quick "
                         "200 100 20)")
    ap.add_argument("--sigma", type=real(0, 3 ** -0.5), default=0.0)
    ap.add_argument("--bins", type=integer(4), default=40, help="profile bins (default 40)")
    ap.add_argument("--workers", type=integer(1), default=None,
                    help="processes (default: all cores)")
    args = by_mode(ap.parse_args(argv), MODES)
    Ns, counts = args.N, args.samples
    if len(counts) not in (1, len(Ns)):
        ap.error(f"argument --samples: give one value or one per N ({len(Ns)})")
    counts = counts * len(Ns) if len(counts) == 1 else counts
    if min(Ns) < MIN_PER_BIN * args.bins:
        ap.error(f"argument --bins: {args.bins} bins need N >= {MIN_PER_BIN * args.bins}")
    run(args.out, Ns, counts, args.sigma, args.bins, args.seed, args.workers)


def run(out: Path, Ns: list[int], counts: list[int], sigma: float, bins: int, seed: int,
        workers: int | None) -> dict:
    """The study's computation and outputs; returns the fits and the answer."""
    from ensembles import run_ensemble

    t0 = time.perf_counter()
    (out / "samples").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    ref = _mean_field_bins(bins)
    tables, rows, prows, drows = [], [], [], []
    for N, n in zip(Ns, counts, strict=True):
        p = {"N": int(N), "sigma": float(sigma), "bins": int(bins)}
        t1 = time.perf_counter()
        df = run_ensemble(perron_sample, p, n, seed, workers=workers, desc=f"N={N}",
                          path=out / "samples" / f"{point_key(p)}.jsonl")
        wall = time.perf_counter() - t1
        tables.append(df)
        rows.append({"N": N, **_summary(df, rng), "seconds": wall})
        P = df[[f"profile_{i}" for i in range(bins)]].to_numpy()
        se = P.std(axis=0, ddof=1) / math.sqrt(P.shape[0])
        s_mid = (np.arange(bins) + 0.5) / bins
        prows.append(pd.DataFrame({"N": N, "bin": np.arange(bins), "s": s_mid,
                                   "T_mean": P.mean(axis=0), "T_se": se, "mean_field": ref}))
        drows.append({"N": N, **profile_distance(P, ref, rng)})
    summary, dist = pd.DataFrame(rows), pd.DataFrame(drows)
    prof = pd.concat(prows, ignore_index=True)
    fits = _extrapolations(summary) if len(Ns) >= 3 else {}
    if len(Ns) >= 2:
        from ensembles import fit_power_law

        d = fit_power_law(dist.N.to_numpy(float), dist.rms.to_numpy(), dist.rms_se.to_numpy(),
                          window=(0.0, np.inf), names=("N", "rms", "rms_se"))
        fits["profile_rms_exponent"], fits["profile_rms_exponent_se"] = d.beta, d.beta_se
    fits["answer"] = _answer(fits, dist) if len(Ns) >= 3 else ""
    samples = pd.concat(tables, ignore_index=True)
    save_table(samples, out / "samples.parquet")
    save_table(summary.merge(dist, on="N"), out / "summary.parquet")
    save_table(prof, out / "profile.parquet")
    (out / "long_fibre.json").write_text(json.dumps(fits, indent=2, default=float))
    if len(Ns) >= 3:
        _figure(summary, prof, dist, fits, out / "long_fibre.png")
    cols = ["N", "n", "mean", "mean_se", "median", "median_se", "width", "width_se",
            "rel_bracket_max", "seconds_median"]
    with pd.option_context("display.width", 200, "display.precision", 6):
        print(summary[cols].to_string(index=False))
        print(dist.to_string(index=False))
    for k in ("mean", "median"):
        if k in fits:
            print(f"{k}: {json.dumps(fits[k], default=float)}")
    if "width_exponent" in fits:
        print(f"width exponent p = {fits['width_exponent']:.4f} +- "
              f"{fits['width_exponent_se']:.4f}; profile rms exponent "
              f"{fits.get('profile_rms_exponent', float('nan')):.3f} +- "
              f"{fits.get('profile_rms_exponent_se', float('nan')):.3f}")
    print(fits["answer"])
    report(out, t0)
    return fits


if __name__ == "__main__":
    main()
