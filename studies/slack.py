"""Study: supercritical slack by LP against departure from criticality (paper Fig. 5).

Two LP scenarios, written to ``--out`` (default ``results/slack``):

* **max slack** for ``--samples`` (default 3) self-coupled fibers (``N = 2000``; quick:
  500) at ``epsilon = 1e-6 .. 1e6``, ``epsilon`` relative to each sample's *own*
  ``Lambda_c = N lam_c / 2``; each sweep is one :class:`polycone.maxslack.MaxSlackLP`;
* **random edges** (extreme rays under Gaussian objectives, :func:`random_edges`) of
  abstract yarns (baseline, m = 6, r = 2) at several N, through the resumable
  :func:`ensembles.run_ensemble` (samples in ``--out/samples/*.jsonl``).

Outputs: ``slack.parquet`` (one row per sample and epsilon; per-row LP quality: the
largest constraint residual of that answer relative to the contact's largest tension,
its ``<T>`` error, and for edges the failed and distinct counts), ``summary.parquet``
(means over samples: edges with the standard error over edges and over samples),
``slack.png`` (log-log) and a printed ratio table.

Columns
-------
``Lambda_c``: the sample's own; ``eps_mf = Lambda / 3.416 - 1`` (the mean-field Lambda_c;
NaN where not positive); ``mf``: the exact mean-field max-slack curve
(:func:`polycone.theory.max_slack_curve`) at the own epsilon, ``mf_3416`` at ``eps_mf``
(cubic spline in log-log through 4 points per decade, quick: 1; measured largest
relative interpolation error 3e-5, quick 3e-3; ``mf`` is exact, its epsilons are grid
points); ``eq3``: paper eq. (3) at the own
epsilon; ``bound``: :func:`slack_bound`, ``N lam n_el max_j w_j / (2 n_c)``, which for a
self-coupled fiber with ``sigma = 0`` is ``2 Lambda (N+1) / N``.

Why the LP leaves the mean-field curve at both ends
---------------------------------------------------
* epsilon -> 0: at finite N the critical state already has slack on the contacts that
  do not bind, so ``N<S>/<T>`` tends to a positive constant of order ``N^-1/2`` (0.01 at
  N = 2000) instead of vanishing like ``sqrt(epsilon)``; and the sample's own
  ``Lambda_c`` differs from 3.416 by a few percent, which shifts the curve: at fixed
  ``Lambda`` the two epsilons differ (``eps_mf`` column). Both are finite-N effects.
* epsilon -> inf: every cap is loose (``lam xi >= 2``). Mean field spreads tension
  evenly, ``N<S> -> Lambda <T>``; the LP instead piles tension on elements whose fiber
  is over-wrapped at *both* contacts, where it counts in two caps, approaching the bound
  ``2 Lambda (N+1)/N`` (ratio to the mean-field curve -> about 1.8, ``slack / bound``
  about 0.9 at N = 2000).

Run as ``python -m studies slack [--quick]``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

from polycone import self_coupled_fiber
from polycone.seeds import sample_seed
from studies._common import (
    Modes,
    by_mode,
    check_builder,
    figure,
    integer,
    mode_values,
    parser,
    point_key,
    real,
    report,
    save,
    save_table,
)

__all__ = ["MODES", "edge_task", "main", "mean_field_table", "self_coupled_sweep"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "N": (500, 2000, "self-coupled N"),
    "eps_points": (7, 13, "max-slack epsilon points (1e-6..1e6)"),
    "yarn_N": ([8, 16], [8, 16, 32, 64], "yarn sizes N for random edges"),
    "yarn_eps": ([1e-2, 1.0, 1e2], [1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3], "yarn epsilons"),
    "yarn_samples": (2, 6, "yarn samples per point"),
    "edges": (12, 40, "edges per yarn sample"),
    "mf_per_decade": (1, 4, "mean-field table points a decade"),
}

LAMBDA_C_MF = 3.416  # rounded value of the paper; the exact one is theory.Lambda_c()


def self_coupled_sweep(N: int, sigma: float, eps: np.ndarray,
                       seed: np.random.SeedSequence, sample: int) -> list[dict]:
    """Max slack of one self-coupled fiber over ``eps`` (own Lambda_c); one row each.
    The fiber is built from ``network_seed(seed)`` (:mod:`polycone.seeds`)."""
    from polycone import self_coupled_fiber, threshold
    from polycone.maxslack import MaxSlackLP
    from polycone.seeds import network_seed

    net = self_coupled_fiber(N, sigma=sigma, seed=network_seed(seed))
    th = threshold(net)
    lp = MaxSlackLP(net)
    Lc = N * th.lam / 2
    rows = []
    for e in eps:
        r = lp.solve((1 + e) * th.lam, warm=False)
        rows.append({
            "scenario": "max_slack", "model": "self_coupled", "N": N, "sigma": sigma,
            "sample": sample, "eps": float(e), "Lambda_c": Lc, "Lambda": Lc * (1 + e),
            "order_parameter": r.order_parameter, "order_parameter_se": np.nan, "n_edges": 1,
            "n_failed": 0, "n_distinct": 1,
            "max_residual": r.max_residual, "mean_error": r.mean_error, "bound": r.bound,
            "iterations": r.iterations, "seconds": r.seconds, "network": r.network,
        })
    return rows


def edge_task(params: dict, seed: np.random.SeedSequence) -> dict:
    """One yarn sample: random-edge average at one epsilon (own lam_c); for run_ensemble."""
    from polycone import tension_cone, threshold, yarn
    from polycone.edges import random_edges
    from polycone.maxslack import slack_bound
    from polycone.seeds import child_seed, network_seed

    keys = ("N", "m", "r", "sigma", "variant")
    ss_net, ss_obj = network_seed(seed), child_seed(seed, 1)
    net = yarn(**{k: params[k] for k in keys}, seed=ss_net)
    th = threshold(net)
    if th.status != "locked":
        return {"Lambda_c": np.inf, "order_parameter": np.nan, "order_parameter_se": np.nan,
                "n_ok": 0,
                "n_failed": 0, "n_distinct": 0, "max_residual": np.nan, "mean_error": np.nan,
                "bound": np.nan}
    lam = (1 + params["eps"]) * th.lam
    r = random_edges(net, lam, params["n_edges"], seed=ss_obj, keep_tensions=False)
    ok = r.extreme
    return {"Lambda_c": net.N_mean * th.lam / 2, "order_parameter": r.mean,
            "order_parameter_se": r.se,
            "order_parameter_sd": (float(np.std(r.order_parameter[ok], ddof=1))
                                   if ok.sum() > 1 else np.nan),
            "n_ok": int(ok.sum()), "n_failed": r.n_failed, "n_distinct": r.n_distinct,
            "max_residual": float(r.residual.max()),
            "mean_error": float(r.mean_error.max()),
            "bound": slack_bound(tension_cone(net), lam), "rays_per_second": r.rays_per_second}


def mean_field_table(eps_lo: float, eps_hi: float, per_decade: int,
                     p: int = 8) -> pd.DataFrame:
    """The exact mean-field max-slack curve and eq. (3) on a log grid.

    ``p = 8`` nodes per panel agrees with the default ``p = 16`` to about 1e-9 relative
    (measured at epsilon = 1e-6, 1, 1e6) at a quarter of the cost.
    """
    from polycone.theory import eq3_max_slack, max_slack_curve

    n = int(round(np.log10(eps_hi / eps_lo) * per_decade)) + 1
    e = np.logspace(np.log10(eps_lo), np.log10(eps_hi), n)
    return pd.DataFrame({"eps": e, "mf": max_slack_curve(e, p=p), "eq3": eq3_max_slack(e)})


def _interp_loglog(x: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Cubic spline in log-log inside ``[xs[0], xs[-1]]``, NaN outside."""
    from scipy.interpolate import CubicSpline

    out = np.full(np.shape(x), np.nan)
    ok = (x >= xs[0]) & (x <= xs[-1])
    out[ok] = np.exp(CubicSpline(np.log(xs), np.log(ys))(np.log(x[ok])))
    return out


def _annotate(df: pd.DataFrame, mf: pd.DataFrame) -> pd.DataFrame:
    from polycone.theory import eq3_max_slack

    df = df.copy()
    df["eps_mf"] = np.where(df.Lambda / LAMBDA_C_MF - 1 > 0, df.Lambda / LAMBDA_C_MF - 1,
                            np.nan)
    df["mf"] = _interp_loglog(df.eps.to_numpy(), mf.eps.to_numpy(), mf.mf.to_numpy())
    df["mf_3416"] = _interp_loglog(df.eps_mf.to_numpy(), mf.eps.to_numpy(), mf.mf.to_numpy())
    df["eq3"] = eq3_max_slack(df.eps.to_numpy())
    df["ratio_mf"] = df.order_parameter / df.mf
    df["ratio_mf_3416"] = df.order_parameter / df.mf_3416
    df["ratio_Lambda"] = df.order_parameter / df.Lambda
    df["bound_over_Lambda"] = df.bound / df.Lambda
    df["ratio_bound"] = df.order_parameter / df.bound
    return df


def _figure(df: pd.DataFrame, mf: pd.DataFrame, path: Path) -> None:
    fig, axes = figure(2, (13, 5))
    ax = axes[0]
    ax.plot(mf.eps, mf.mf, "k-", lw=1.5, label="mean field, max slack (exact)")
    ax.plot(mf.eps, mf.eq3, "k--", lw=1, label="paper eq. (3)")
    ax.plot(mf.eps, LAMBDA_C_MF * (1 + mf.eps), ":", color="grey",
            label=r"asymptote $\Lambda$")
    ms = df[df.scenario == "max_slack"]
    for s, sub in ms.groupby("sample"):
        ax.plot(sub.eps, sub.order_parameter, "o", ms=4, alpha=0.8,
                label=f"LP max slack, N={sub.N.iloc[0]}, sample {s}")
    if len(ms):
        b = ms.groupby("eps").bound.mean()
        ax.plot(b.index, b.values, "-.", color="C3", lw=1,
                label=r"bound $2\Lambda(N+1)/N$ (self-coupled)")
    ed = df[df.scenario == "random_edges"]
    if len(ed):
        g = ed.groupby(["N", "eps"]).agg(op=("order_parameter", "mean"),
                                         se=("order_parameter", "sem"))
        for N, sub in g.groupby(level=0):
            sub = sub.droplevel(0)
            ax.errorbar(sub.index, sub.op, yerr=sub.se, marker="s", ms=3, capsize=2,
                        ls="-", lw=0.8, label=f"yarn random edges, N={N}")
    ax.set(xscale="log", yscale="log", xlabel=r"$\epsilon = (\Lambda-\Lambda_c)/\Lambda_c$"
           " (own $\\Lambda_c$)", ylabel=r"$N\langle S\rangle/\langle T\rangle$",
           title="supercritical slack")
    ax.legend(fontsize=6)
    ax = axes[1]
    for s, sub in ms.groupby("sample"):
        ax.plot(sub.eps, sub.ratio_mf, "o-", ms=3, label=f"sample {s}: / mf(own eps)")
        ax.plot(sub.eps, sub.ratio_mf_3416, "x:", ms=4, label=f"sample {s}: / mf(eps vs 3.416)")
    if len(ms):
        g = ms.groupby("eps")
        ax.plot(g.eps.first(), g.bound.mean() / g.mf.mean(), "-.", color="C3",
                label="bound / mf")
    ax.axhline(1, color="k", lw=0.8)
    ax.set(xscale="log", yscale="log", xlabel=r"$\epsilon$", ylabel="LP / mean field",
           title="max slack against the mean-field curve")
    ax.legend(fontsize=6)
    save(fig, path)


def _args(argv: list[str] | None):
    ap = parser("slack", __doc__)
    ap.add_argument("--quick", action="store_true",
                    help="N = 500, two epsilons per two decades, small yarns (about a minute)")
    ap.add_argument("--N", type=integer(2, even=True), default=None,
                    help="self-coupled fiber length "
                    "(default 2000; quick 500)")
    ap.add_argument("--samples", type=integer(1), default=3, help="self-coupled samples")
    ap.add_argument("--sigma", type=real(0), default=0.0)
    ap.add_argument("--yarn-N", type=integer(2), nargs="*", default=None,
                    help="yarn fiber lengths for random edges (default 8 16 32 64; quick 8 16)")
    ap.add_argument("--yarn-samples", type=integer(1), default=None, help="default 6; quick 2")
    ap.add_argument("--edges", type=integer(2), default=None, help="edges per yarn sample "
                    "(default 40; quick 12)")
    ap.add_argument("--workers", type=integer(1), default=1, help="processes for the yarn edges")
    args = ap.parse_args(argv)
    check_builder(ap, self_coupled_fiber, {"sigma": "--sigma"}, N=2, sigma=args.sigma)
    return by_mode(args, MODES)


def _edge_rows(args, y_eps: list[float], t0: float) -> list[dict]:
    """Random-edge rows of the yarns (resumable samples in ``--out/samples``)."""
    from ensembles import run_ensemble

    rows: list[dict] = []
    (args.out / "samples").mkdir(exist_ok=True)
    for Ny in args.yarn_N:
        for e in y_eps:
            p = {"N": Ny, "m": 6, "r": 2, "sigma": args.sigma, "variant": "baseline",
                 "eps": e, "n_edges": args.edges}
            df = run_ensemble(edge_task, p, args.yarn_samples, args.seed + 1,
                              workers=args.workers, progress=False,
                              path=args.out / "samples" / f"{point_key(p)}.jsonl")
            for j, rec in enumerate(df.to_dict("records")):
                rows.append({
                    "scenario": "random_edges", "model": "yarn m=6 r=2 baseline", "N": Ny,
                    "sigma": args.sigma, "sample": j, "eps": e, "Lambda_c": rec["Lambda_c"],
                    "Lambda": rec["Lambda_c"] * (1 + e), "n_edges": rec["n_ok"],
                    **{k: rec[k] for k in ("order_parameter", "order_parameter_se", "n_failed",
                                           "n_distinct", "max_residual", "mean_error",
                                           "bound")},
                    "seconds": rec["seconds"],
                })
        print(f"random edges: yarn N={Ny} done ({time.perf_counter() - t0:.1f} s)", flush=True)
    return rows


def _edge_summary(ed: pd.DataFrame) -> pd.DataFrame:
    """Means over yarn samples: the standard error over samples and over edges."""
    return ed.groupby(["N", "eps"]).agg(
        order_parameter=("order_parameter", "mean"),
        order_parameter_se=("order_parameter", "sem"),
        edge_se=("order_parameter_se",
                 lambda s: float(np.sqrt(np.nansum(s**2))) / max(len(s), 1)),
        n_samples=("order_parameter", "size"), n_edges=("n_edges", "sum"),
        n_failed=("n_failed", "sum"), n_distinct=("n_distinct", "sum"),
        max_residual=("max_residual", "max")).reset_index()


def main(argv: list[str] | None = None) -> None:
    """Run the study (see the module docstring)."""
    args = _args(argv)
    t0 = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    mode = mode_values(MODES, args.quick)
    eps = np.logspace(-6, 6, mode["eps_points"])
    rows: list[dict] = []
    for i in range(args.samples):
        rows += self_coupled_sweep(args.N, args.sigma, eps, sample_seed(args.seed, i), i)
        print(f"max slack: sample {i} done ({time.perf_counter() - t0:.1f} s)", flush=True)
    rows += _edge_rows(args, mode["yarn_eps"], t0)
    # the grid reaches 1e7 so that eps_mf (a few percent above eps) stays inside it
    mf = mean_field_table(1e-6, 1e7, mode["mf_per_decade"])
    table = _annotate(pd.DataFrame(rows), mf)
    save_table(table, args.out / "slack.parquet")
    summ = _edge_summary(table[table.scenario == "random_edges"])
    save_table(summ, args.out / "summary.parquet")
    _figure(table, mf, args.out / "slack.png")
    cols = ["sample", "eps", "Lambda_c", "order_parameter", "mf", "eq3", "ratio_mf",
            "ratio_mf_3416", "ratio_Lambda", "bound_over_Lambda", "ratio_bound",
            "max_residual", "mean_error"]
    report(args.out, t0,
           (f"max slack, self-coupled N={args.N} (each sample's own Lambda_c):",
            table[table.scenario == "max_slack"], cols),
           ("\nrandom edges, yarn (mean over samples; se over samples and over edges):",
            summ, None))

if __name__ == "__main__":
    main()
