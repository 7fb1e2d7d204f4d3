"""Study: the exponent beta of ``N<S>/<T> ~ epsilon^beta`` in the long-fibre limit.

Self-coupled fibres over N, for two scenarios on the same disorder samples (sample ``i``
of every N and scenario is built from ``network_seed(sample_seed(seed, i))``, see
:mod:`polycone.seeds`):

* **max entropy** (Gibbs hit-and-run, :func:`ensembles.max_entropy_slack`): one
  :func:`ensembles.run_ensemble` per (N, epsilon), resumable;
* **max slack** (LP), where theory says 1/2: the check of the method.

epsilon is relative to each sample's own threshold (``--reference own``, the default) or
to the mean-field ``Lambda_c = 4 x0^2`` (``--reference mean_field``). Per scenario and N:
the local exponent ``d ln(N<S>/<T>) / d ln epsilon`` of the disorder mean over three
consecutive grid points, with a bootstrap error over samples (which holds the MCSE too)
and its Monte Carlo part (:func:`ensembles.disorder.exponents.local_exponents`); the exponent over
fixed windows, extrapolated to N -> infinity as ``beta_inf + b N^-omega`` (omega fixed
to the collapse's ``1/nu``); for max entropy also the fixed-effects slope over each
window (one amplitude per sample, one exponent, weighted by the MCSE:
:func:`ensembles.disorder.fixed_effects.fit_power_law_fixed_effects`), quoted with its
statistical error and the window's model error (half the spread of the slopes of the
adjacent windows) apart, and extrapolated with both (``beta_inf_fe``); and a scaling
collapse ``N^(beta/nu) y`` against ``epsilon N^(1/nu)`` with both exponents fitted (nu
is *fitted*, not taken from the threshold width) and its quality ``S``.

Writes ``curves.parquet``, ``local.parquet``, ``windows.parquet``, ``beta.json`` and
``beta.png`` to ``--out`` (default ``results/beta``).
"""

from __future__ import annotations

import functools
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ensembles import collapse, collapsed_frame, run_ensemble
from ensembles.disorder.exponents import extrapolate_exponent, local_exponents
from ensembles.disorder.fixed_effects import fit_power_law_fixed_effects
from ensembles.disorder.tasks import eps_grid, self_coupled_max_entropy, self_coupled_max_slack
from polycone import theory
from polycone.vocabulary import FIT_COLUMNS
from studies._common import (
    Modes,
    by_mode,
    figure,
    integer,
    mode_help,
    mode_values,
    parser,
    real,
    report,
    save,
    save_table,
)

__all__ = ["MODES", "main"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "N": ([250, 500, 1000], [500, 1000, 2000, 5000, 20000], "sizes N"),
    "samples": (2, 8, "max-entropy samples per N"),
    "slack_samples": (8, 16, "max-slack samples per N"),
    "eps_lo": (1e-2, 1e-3, "smallest epsilon"),
    "per_decade": (2, 3, "epsilon points a decade"),
    "target": (1e-2, 3e-3, "max-entropy target relative MCSE"),
    "budget": (1.0, 120.0, "max-entropy sampling seconds per point"),
    "collapse_boot": (0, 30, "disorder bootstraps of the collapse's 1/nu"),
}

WINDOWS = ((1e-3, 1e-2), (1e-2, 1e-1), (1e-1, 1.0))
#: the curve tables' columns, as local_exponents reads them
COLUMNS = FIT_COLUMNS
THEORY = {"max_slack": 0.5, "max_entropy": 0.75}  # the paper's values


def _max_slack(args, Ns, grid) -> pd.DataFrame:
    frames = []
    for N in Ns:
        p = {"N": N, "sigma": 0.0, "eps_lo": args.eps_lo, "eps_hi": args.eps_hi,
             "per_decade": args.per_decade, "reference": args.reference}
        df = run_ensemble(self_coupled_max_slack, p, args.slack_samples, args.seed,
                          path=args.out / "samples" / f"max_slack_N{N}.jsonl",
                          workers=args.workers, scheduler=args.scheduler,
                          desc=f"max slack N={N}")
        cols = [f"order_parameter_{k}" for k in range(grid.size)]
        long = df.melt(id_vars=["sample", "Lambda_c"], value_vars=cols,
                       var_name="k", value_name="order_parameter")
        long["eps"] = grid[long.k.str.rsplit("_", n=1).str[1].astype(int)]
        frames.append(long.drop(columns="k").assign(N=N, order_parameter_se=0.0))
    return pd.concat(frames, ignore_index=True).assign(scenario="max_slack")


def _max_entropy(args, Ns, grid) -> pd.DataFrame:
    frames = []
    for N in Ns:
        n = args.samples if N < 10_000 else min(args.samples, args.samples_large)
        for e in grid:
            p = {"N": N, "sigma": 0.0, "eps": float(e), "reference": args.reference,
                 "target": args.target, "budget": args.budget}
            df = run_ensemble(self_coupled_max_entropy, p, n, args.seed,
                              path=args.out / "samples" / f"max_entropy_N{N}_eps{e:.4g}.jsonl",
                              workers=args.workers, scheduler=args.scheduler,
                              desc=f"max entropy N={N} eps={e:.3g}")
            frames.append(df)  # eps: a parameter column
    return pd.concat(frames, ignore_index=True).assign(scenario="max_entropy")


def _mean_curves(curves: pd.DataFrame) -> tuple[np.ndarray, ...]:
    """``(N, eps, mean, se)`` of the disorder-mean curves (positive means only)."""
    g = curves.groupby(["N", "eps"]).order_parameter
    m = g.mean().reset_index()
    n = g.count().to_numpy()
    sd = g.std(ddof=1).fillna(0.0).to_numpy()
    # error of the sample mean, floored at 1% so that one lucky sample cannot dominate
    se = np.maximum(sd / np.sqrt(n), 1e-2 * m.order_parameter.to_numpy())
    ok = np.isfinite(m.order_parameter.to_numpy()) & (m.order_parameter.to_numpy() > 0)
    return tuple(u[ok] for u in (m.N.to_numpy(float), m.eps.to_numpy(float),
                                 m.order_parameter.to_numpy(float), se))


def _collapse(curves: pd.DataFrame, beta0: float, *, n_boot: int = 0,
              seed: int = 0) -> tuple[dict, pd.DataFrame]:
    """Disorder-mean curves collapsed as ``N^a y`` against ``eps N^b`` (a = beta/nu,
    b = 1/nu, both fitted); a grid too short to overlap gives a note instead.

    ``b_se`` is the curvature error, which takes the points as independent: but every
    point of one N is measured on the same disorder samples, so it is a lower bound.
    With ``n_boot``, ``b_boot_se`` is the spread of ``b`` over refits with the samples
    of each N resampled (:func:`_boot_b`), the error to quote.
    """
    N, x, y, s = _mean_curves(curves)
    try:
        res = collapse(N, x, y, s, a0=beta0 * 0.7, b0=0.7)
    except ValueError as exc:
        return {"note": str(exc), "b": None}, pd.DataFrame()
    fit = {"a": res.a, "a_se": res.a_se, "b": res.b, "b_se": res.b_se, "S": res.S,
           "nu": 1 / res.b, "beta_from_collapse": res.a / res.b,
           "beta_from_collapse_se": abs(res.a / res.b) * np.hypot(res.a_se / res.a,
                                                                  res.b_se / res.b)}
    if n_boot:
        fit["b_boot_se"], fit["n_boot"] = _boot_b(curves, res, n_boot, seed)
    return fit, collapsed_frame(N, x, y, s, a=res.a, b=res.b)


def _boot_b(curves: pd.DataFrame, res, n_boot: int, seed: int) -> tuple[float, int]:
    """``(spread of b, refits)`` over ``n_boot`` resamplings of each N's disorder samples
    (whole samples, so that a sample's points stay together), each refitted from the
    collapse's optimum; NaN with fewer than two refits."""
    rng = np.random.default_rng(seed)
    by_N = [(h, h["sample"].unique()) for _, h in curves.groupby("N")]
    bs = []
    for _ in range(n_boot):
        parts = [h[h["sample"] == i].assign(sample=k) for h, ids in by_N
                 for k, i in enumerate(rng.choice(ids, ids.size))]
        try:
            bs.append(collapse(*_mean_curves(pd.concat(parts)), a0=res.a, b0=res.b).b)
        except ValueError:  # a resample that no longer overlaps: left out
            continue
    return (float(np.std(bs, ddof=1)) if len(bs) > 1 else float("nan")), len(bs)


def _fixed_effects(g: pd.DataFrame, lo: float, hi: float, seed: int) -> dict:
    """The common slope over the window of one N's samples, amplitudes per sample
    (:func:`ensembles.disorder.fixed_effects.fit_power_law_fixed_effects`, weighted by the
    MCSE), with its model error from the adjacent windows; empty where the points
    carry no errors (LP values) or too few samples."""
    if not (g[COLUMNS[3]] > 0).all() or g[COLUMNS[0]].nunique() < 1:
        return {}
    try:
        f = fit_power_law_fixed_effects(g, (lo * 0.999, hi * 1.001), columns=COLUMNS,
                                        scale_errors=True, n_boot=200 if
                                        g[COLUMNS[0]].nunique() >= 3 else 0, seed=seed)
    except ValueError:
        return {}
    return {"beta_fe": f.beta, "beta_fe_se": f.beta_se, "beta_fe_se_boot": f.beta_se_boot,
            "beta_fe_model_se": f.beta_model_se, "beta_fe_total_se": f.beta_total_se,
            "beta_fe_chi2_dof": f.chi2_dof, "beta_fe_samples_dropped": len(f.samples_dropped)}


def _windows(curves: pd.DataFrame, omega: float | None, seed: int
             ) -> tuple[pd.DataFrame, list]:
    """The exponent over each fixed window per N, and its extrapolation N -> infinity:
    the local exponent of the disorder mean (bootstrap error) and, for chains (points
    with an MCSE), the fixed-effects slope with its statistical and model errors."""
    rows, limits = [], []
    for lo, hi in WINDOWS:
        sub = curves[(curves.eps >= lo * 0.999) & (curves.eps <= hi * 1.001)]
        if sub.eps.nunique() < 2:
            continue
        mf = _mean_field_slope(np.unique(sub.eps))
        for N, g in sub.groupby("N"):
            loc = local_exponents(g, points=g.eps.nunique(), seed=seed, columns=COLUMNS)
            if len(loc):
                fe = _fixed_effects(curves[curves.N == N], lo, hi, seed)
                rows.append({"window": f"{lo:g}..{hi:g}", "N": N, **loc.iloc[0].to_dict(),
                             "mean_field": mf, **fe})
    table = pd.DataFrame(rows)
    for w, g in table.groupby("window", sort=False) if len(table) else []:
        err = np.where(np.isfinite(g.se), g.se, g.se_mc)
        if omega is not None and len(g) >= 3 and np.all(err > 0):
            ex = extrapolate_exponent(g.N, g.beta, err, omega=omega)
            lim = {"window": w, "beta_inf": ex.a, "beta_inf_se": ex.a_se,
                   "mean_field_max_slack": float(g.mean_field.iloc[0]),
                   "omega": omega, "chi2": ex.chi2, "dof": ex.dof,
                   "sizes": [int(v) for v in g.N]}
            if "beta_fe" in g and g.beta_fe.notna().all() and (g.beta_fe_se > 0).all():
                # the fixed-effects slopes: statistical (sample bootstrap where there is
                # one) and model (window drift) errors apart, and in quadrature
                stat = np.where(np.isfinite(g.beta_fe_se_boot), g.beta_fe_se_boot,
                                g.beta_fe_se)
                model = np.nan_to_num(g.beta_fe_model_se.to_numpy(float))
                fs = extrapolate_exponent(g.N, g.beta_fe, stat, omega=omega)
                ft = extrapolate_exponent(g.N, g.beta_fe, np.hypot(stat, model), omega=omega)
                lim.update({"beta_inf_fe": fs.a, "beta_inf_fe_se_stat": fs.a_se,
                            "beta_inf_fe_se_model": float(np.sqrt(max(
                                ft.a_se**2 - fs.a_se**2, 0.0))),
                            "beta_inf_fe_se": ft.a_se, "beta_inf_fe_total": ft.a})
            limits.append(lim)
    return table, limits


@functools.lru_cache(maxsize=64)
def _mean_field_slope_of(eps: tuple[float, ...]) -> float:
    # the same slope local_exponents takes of the data, on the exact curve
    curve = pd.DataFrame({"sample": 0, "eps": eps,
                          "order_parameter": theory.max_slack_curve(np.asarray(eps))})
    return float(local_exponents(curve, points=len(eps), columns=COLUMNS).beta.iloc[0])


def _mean_field_slope(eps: np.ndarray) -> float:
    """Least-squares slope of ln(N<S>/<T>) of the exact mean-field max-slack curve on
    these epsilon: what a max-slack window exponent must tend to as N -> infinity."""
    return _mean_field_slope_of(tuple(float(e) for e in eps))


def _figure(local: pd.DataFrame, summary: dict, windows: pd.DataFrame, path: Path) -> None:
    fig, axes = figure(3, (16, 4.4), style=None)
    eps = np.logspace(-3, 1, 9)  # each point of the exact curve is a few eigen-solves
    for ax, sc in zip(axes[:2], ("max_entropy", "max_slack"), strict=True):
        if sc not in set(local.scenario):
            ax.text(0.5, 0.5, f"{sc.replace('_', ' ')}: not run", ha="center",
                    transform=ax.transAxes)
            ax.set_axis_off()
            continue
        for N, g in local[local.scenario == sc].groupby("N"):
            err = np.where(np.isfinite(g.se), g.se, g.se_mc)
            ax.errorbar(g.eps, g.beta, yerr=err, fmt="o-", ms=3, label=f"N={int(N)}")
        ax.axhline(THEORY[sc], color="k", ls=":", label=f"paper {THEORY[sc]}")
        if sc == "max_slack":
            ax.plot(eps, theory.local_exponent("max_slack", eps), "k--", label="mean field")
        ax.set(xscale="log", xlabel=r"$\epsilon$", ylabel="local exponent",
               title=f"{sc.replace('_', ' ')}: d ln(N<S>/<T>) / d ln eps")
        ax.legend(fontsize=7)
    ax = axes[2]
    for (sc, w), g in windows.groupby(["scenario", "window"]) if len(windows) else []:
        err = np.where(np.isfinite(g.se), g.se, g.se_mc)
        line = ax.errorbar(1 / g.N, g.beta, yerr=err, fmt="o-", ms=3, label=f"{sc} {w}")
        lim = next((x for x in summary[sc]["beta_inf"] if x["window"] == w), None)
        if lim:  # the extrapolation N -> infinity, as a band
            lo, hi = lim["beta_inf"] - lim["beta_inf_se"], lim["beta_inf"] + lim["beta_inf_se"]
            ax.axhspan(lo, hi, color=line[0].get_color(), alpha=0.2,
                       label=f"N -> inf: {lim['beta_inf']:.3f} +- {lim['beta_inf_se']:.3f}")
    ax.set(xscale="log", xlabel="1 / N", ylabel="beta over the window",
           title="window exponents against 1/N, and their N -> infinity limits")
    ax.xaxis.set_minor_formatter("")  # minor labels of a short log axis overlap
    ax.legend(fontsize=7)
    save(fig, path)


def _args(argv: list[str] | None):
    ap = parser("beta", __doc__)
    ap.add_argument("--quick", action="store_true",
                    help="N <= 1000, 2 max-entropy samples, eps 1e-2..10 (about a minute)")
    ap.add_argument("--N", type=integer(4, even=True), nargs="+",
                    help=f"sizes ({mode_help(MODES, 'N')})")
    ap.add_argument("--samples", type=integer(1), default=None,
                    help=f"max-entropy samples per N ({mode_help(MODES, 'samples')})")
    ap.add_argument("--samples-large", type=integer(1), default=4,
                    help="max-entropy samples at N >= 10000 (default 4)")
    ap.add_argument("--slack-samples", type=integer(2), default=None,
                    help=f"max-slack samples per N ({mode_help(MODES, 'slack_samples')})")
    ap.add_argument("--slack-max-N", type=integer(4), default=5000,
                    help="largest N for max slack (default 5000)")
    ap.add_argument("--eps-lo", type=real(0, open_min=True), default=None,
                    help=f"smallest epsilon ({mode_help(MODES, 'eps_lo')})")
    ap.add_argument("--eps-hi", type=real(0, open_min=True), default=10.0)
    ap.add_argument("--per-decade", type=integer(1), default=None,
                    help=f"epsilon points a decade ({mode_help(MODES, 'per_decade')})")
    ap.add_argument("--reference", choices=("own", "mean_field"), default="own",
                    help="Lambda_c of epsilon: each sample's own, or 4 x0^2")
    ap.add_argument("--scenarios", nargs="+", choices=("max_entropy", "max_slack"),
                    default=["max_entropy", "max_slack"])
    ap.add_argument("--target", type=real(0, 1, open_min=True, open_max=True), default=None,
                    help=f"max-entropy target relative MCSE ({mode_help(MODES, 'target')})")
    ap.add_argument("--budget", type=real(0, open_min=True), default=None,
                    help=f"max-entropy sampling seconds per point ({mode_help(MODES, 'budget')})")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address")
    ap.add_argument("--workers", type=integer(1), default=None,
                    help="processes (default: all cores; quick 1, since starting a pool "
                         "per point costs more than a quick point)")
    args = by_mode(ap.parse_args(argv), MODES)
    if args.eps_lo >= args.eps_hi:
        ap.error(f"argument --eps-lo: must be below --eps-hi = {args.eps_hi:g}")
    args.workers = args.workers or (1 if args.quick else None)
    return args


def _analyse(curves: pd.DataFrame, seed: int, n_boot: int = 0):
    """Per scenario: the collapse, local exponents per N, window fits and beta(N -> inf);
    returns ``(summary, local, windows, collapse frames)``."""
    summary, local, windows, colls = {}, [], [], []
    for sc, g in curves.groupby("scenario"):
        g = g[np.isfinite(g.order_parameter)]
        fit, frame = _collapse(g, THEORY[sc], n_boot=n_boot, seed=seed)
        colls.append(frame.assign(scenario=sc))
        for N, h in g.groupby("N"):
            loc = local_exponents(h, seed=seed, columns=COLUMNS)
            local.append(loc.assign(scenario=sc, N=N))
        win, limits = _windows(g, fit["b"], seed)
        windows.append(win.assign(scenario=sc))
        summary[sc] = {"collapse": fit, "beta_inf": limits,
                       "samples_per_N": g.groupby("N")["sample"].nunique().to_dict()}
    return (summary, pd.concat(local, ignore_index=True), pd.concat(windows, ignore_index=True),
            pd.concat(colls, ignore_index=True))


def main(argv: list[str] | None = None) -> None:
    """Run the study (see the module docstring)."""
    args = _args(argv)
    Ns = sorted(args.N)
    t0 = time.perf_counter()
    (args.out / "samples").mkdir(parents=True, exist_ok=True)
    grid = eps_grid(args.eps_lo, args.eps_hi, args.per_decade)
    parts = []
    if "max_slack" in args.scenarios:
        parts.append(_max_slack(args, [N for N in Ns if N <= args.slack_max_N], grid))
    if "max_entropy" in args.scenarios:
        parts.append(_max_entropy(args, Ns, grid))
    curves = pd.concat(parts, ignore_index=True)
    save_table(curves, args.out / "curves.parquet")
    summary, local_t, win_t, coll_t = _analyse(
        curves, args.seed, mode_values(MODES, args.quick)["collapse_boot"])
    save_table(local_t, args.out / "local.parquet")
    save_table(win_t, args.out / "windows.parquet")
    save_table(coll_t, args.out / "collapse.parquet")
    summary["settings"] = {"reference": args.reference, "eps": grid.tolist(), "sizes": Ns,
                           "seconds": time.perf_counter() - t0}
    (args.out / "beta.json").write_text(json.dumps(summary, indent=2, default=float))
    _figure(local_t, summary, win_t, args.out / "beta.png")
    report(args.out, t0, ("", win_t, None), lines=(json.dumps(
        {k: v for k, v in summary.items() if k != "settings"}, indent=1, default=float),))


if __name__ == "__main__":
    main()
