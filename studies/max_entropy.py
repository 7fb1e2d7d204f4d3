"""Study: the max-entropy order parameter ``N<S>/<T>`` of self-coupled fibers (paper Fig. 5).

For each of ``--samples`` self-coupled fibers of ``--N`` contacts (networks by the
seed rule of :mod:`polycone.seeds` from ``--seed``) and each ``epsilon`` (relative to
the sample's own threshold), the uniform law on ``cone ∩ {<T> = 1}`` is sampled by
:func:`ensembles.max_entropy_slack` (Gibbs chains in transfer coordinates, exponential
trick) until a target relative MCSE or a wall budget. Every point goes through
:func:`ensembles.run_ensemble` (task
:func:`ensembles.disorder.tasks.self_coupled_max_entropy`, seeds by key from ``--seed``), one
resumable file per epsilon under ``--out/runs``: an interrupted run resumes where it
stopped, with the seeds a fresh run would use. Writes to ``--out`` (default
``results/max_entropy``):

* ``points.parquet``: one row per (sample, epsilon): ``order_parameter``,
  ``order_parameter_se`` (MCSE), ESS, R-hat, converged (a confirmed pass) and the
  criteria apart (``converged_rhat``, ``converged_ess``, ``converged_mcse``), wall
  ``seconds`` (and setup,
  starts, compile, sampling), ``chain_seed``, ``status`` (``ok`` or the error);
* ``trace.parquet``: error against wall time of every run;
* ``fit.parquet``: the power law ``N<S>/<T> = A_s epsilon^beta`` on the points with
  ``epsilon <= --fit-max``: one exponent, one amplitude per sample (fixed effects,
  weighted by the MCSE: :func:`fit_beta`), its statistical and window (model) errors;
* ``max_entropy.png``: the points with MCSE bars over the max-slack and stretch-and-slip
  theory curves, and the relative MCSE of every run against its wall time.

Run as ``python -m studies max_entropy [--quick]``.
"""

from __future__ import annotations

import io
import time
from pathlib import Path

import numpy as np
import pandas as pd

from studies._common import Modes, by_mode, figure, integer, parser, real, report, save, save_table

#: the sampler trace's names -> the vocabulary's (polycone.vocabulary)
TRACE_NAMES = {"value": "order_parameter", "mcse": "order_parameter_se"}

__all__ = ["MODES", "fit_beta", "main"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "N": (200, 2000, "fibre length N"),
    "eps": ([1e-2, 1e-1, 1.0, 10.0], [float(e) for e in np.logspace(-3, 2, 11)], "epsilons"),
    "target": (3e-3, 1e-3, "target relative MCSE"),
    "budget": (8.0, 90.0, "sampling seconds per point"),
}

PAPER_BETA = (0.75, 0.05)


def fit_beta(eps: np.ndarray, value: np.ndarray, mcse: np.ndarray,
             sample: np.ndarray | None = None, *,
             window: tuple[float, float] | None = None) -> dict:
    """``N<S>/<T> = A_s epsilon^beta``: one exponent, one amplitude per disorder sample.

    With ``sample`` (the sample of each point): the fixed-effects fit
    :func:`ensembles.disorder.fixed_effects.fit_power_law_fixed_effects`, weighted by the MCSE,
    its error scaled by ``sqrt(chi2/dof)`` only where that exceeds 1, with the window's
    model error (half the spread of the slopes of the adjacent windows, on the grid of
    all points given) beside it. A pooled fit with one amplitude reads the spread of
    the samples' amplitudes as noise and inflates its error by ``sqrt(chi2/dof)`` (tens)
    while biasing the slope. Without ``sample`` (one sample): the plain weighted fit.
    ``window``: the epsilon range fitted (default all points). ``A``: the geometric
    mean of the amplitudes (for a line on the figure)."""
    from ensembles.disorder.fitting import fit_power_law
    from ensembles.disorder.fixed_effects import fit_power_law_fixed_effects

    eps, value, mcse = (np.asarray(v, dtype=float) for v in (eps, value, mcse))
    window = (float(np.min(eps)), float(np.max(eps))) if window is None else window
    if sample is None or np.unique(np.asarray(sample)).size < 2:
        f = fit_power_law(eps, value, mcse, window=window, scale_errors=True)
        return {"beta": f.beta, "beta_se": f.beta_se, "beta_model_se": float("nan"),
                "A": f.A, "chi2_red": f.chi2_dof, "n_points": f.n_points,
                "method": "single sample"}
    table = pd.DataFrame({"sample": np.asarray(sample), "eps": eps, "order_parameter": value,
                          "order_parameter_se": mcse})
    f = fit_power_law_fixed_effects(table, (window[0] * 0.999, window[1] * 1.001),
                                    scale_errors=True)
    amps = np.fromiter(f.amplitudes.values(), float)
    return {"beta": f.beta, "beta_se": f.beta_se, "beta_model_se": f.beta_model_se,
            "beta_total_se": f.beta_total_se, "A": float(np.exp(np.mean(np.log(amps)))),
            "chi2_red": f.chi2_dof, "n_points": f.n_points, "n_samples": f.n_samples,
            "samples_dropped": len(f.samples_dropped), "method": "fixed effects"}


def _figure(points: pd.DataFrame, trace: pd.DataFrame, fit: dict | None, path: Path) -> None:
    from polycone.theory import max_slack_curve, stretch_slip_curve

    fig, axes = figure(2, (13, 5))
    ax = axes[0]
    ok = points[points.status == "ok"]
    for s, sub in ok.groupby("sample"):
        sub = sub.sort_values("eps")
        ax.errorbar(sub.eps, sub.order_parameter, yerr=sub.order_parameter_se, marker="o",
                    ls="none", capsize=3,
                    label=f"max entropy, sample {s} (N={int(sub.N.iloc[0])})")
    grid = np.logspace(np.log10(points.eps.min()) - 0.3, np.log10(points.eps.max()) + 0.3,
                       12)
    from polycone.theory import Lambda_c

    # p = 8 nodes a panel: within 1e-10 of the default p = 16 here (measured), 9x cheaper
    ax.plot(grid, max_slack_curve(grid, p=8), "k-", lw=1, label="max slack (theory)")
    ax.plot(grid, stretch_slip_curve(grid), "k--", lw=1, label="stretch and slip (theory)")
    ax.plot(grid, Lambda_c() * (1 + grid), "k:", lw=1, label=r"asymptote $\Lambda$")
    if fit is not None:
        sel = grid <= fit["fit_max"]
        ax.plot(grid[sel], fit["A"] * grid[sel] ** fit["beta"], "r-", lw=1.5,
                label=rf"fit $\beta$ = {fit['beta']:.3f} $\pm$ {fit['beta_se']:.3f}")
    ax.set(xscale="log", yscale="log", xlabel=r"$\epsilon = \lambda/\lambda_c - 1$ (own threshold)",
           ylabel=r"$N\langle S\rangle / \langle T\rangle$",
           title=f"max entropy (paper: beta = {PAPER_BETA[0]} +- {PAPER_BETA[1]})")
    ax.legend(fontsize=7)
    ax = axes[1]
    for (s, e), sub in trace.groupby(["sample", "eps"]):
        ax.plot(sub.seconds, sub.rel_mcse, marker=".", lw=0.8, alpha=0.8,
                label=f"s{s} eps={e:.3g}")
    ax.set(xscale="log", yscale="log", xlabel="wall seconds (setup included)",
           ylabel="relative MCSE", title="error against run time")
    ax.legend(fontsize=5, ncol=2)
    save(fig, path)


def main(argv: list[str] | None = None) -> None:
    """Run the study (see the module docstring)."""
    ap = parser("max_entropy", __doc__)
    ap.add_argument("--quick", action="store_true", help="N = 200, 4 epsilons (~2 minutes)")
    ap.add_argument("--N", type=integer(4, even=True), default=None,
                    help="fiber length (default 2000; quick 200)")
    ap.add_argument("--samples", type=integer(1), default=2)
    ap.add_argument("--eps", type=real(0, open_min=True), nargs="+",
                    help="epsilons (default by mode)")
    ap.add_argument("--target", type=real(0, 1, open_min=True, open_max=True), default=None,
                    help="target relative MCSE (default 1e-3; quick 3e-3)")
    ap.add_argument("--budget", type=real(0, open_min=True), default=None,
                    help="sampling seconds per point (default 90; quick 8)")
    ap.add_argument("--fit-max", type=real(0, open_min=True), default=0.1,
                    help="fit points with eps <= this")
    args = ap.parse_args(argv)

    from ensembles import run_ensemble
    from ensembles.disorder.tasks import self_coupled_max_entropy

    by_mode(args, MODES)
    N, eps_grid, target, budget = args.N, args.eps, args.target, args.budget
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    tables = []
    for eps in eps_grid:
        # one resumable file per epsilon: sample s gets the same network at every epsilon
        params = {"N": N, "eps": float(eps), "target": target, "budget": budget}
        tables.append(run_ensemble(self_coupled_max_entropy, params, args.samples, args.seed,
                                   path=args.out / f"runs/eps={eps:.6g}.jsonl", workers=1,
                                   progress=True, desc=f"max entropy eps={eps:.3g}"))
    table = pd.concat(tables, ignore_index=True)
    for r in table[table.status == "ok"].itertuples():
        print(f"sample {r.sample} eps={r.eps:.3g}: N<S>/<T> = {r.order_parameter:.5g} +- "
              f"{r.order_parameter_se:.2g} (ESS {r.ess:.0f}, R-hat {r.rhat:.4f}, "
              f"{r.seconds:.1f} s, {'converged' if r.converged else 'budget'})")
    # the sampler trace's value, mcse in the vocabulary's names
    traces = [pd.read_json(io.StringIO(r.trace), orient="records").rename(columns=TRACE_NAMES)
              .assign(sample=r.sample, eps=r.eps) for r in table.itertuples()
              if isinstance(r.trace, str)]
    rows = table.drop(columns="trace", errors="ignore").to_dict("records")
    points = pd.DataFrame(rows)
    trace = pd.concat(traces, ignore_index=True) if traces else pd.DataFrame()
    good = points[points.status == "ok"]
    ok = good[good.eps <= args.fit_max]
    fit = None
    if len(ok) >= 2 and ok.eps.nunique() >= 2:
        # all good points go in: the window picks the fitted ones, and the adjacent
        # windows of the model error may reach beyond it
        fit = {**fit_beta(good.eps.to_numpy(), good.order_parameter.to_numpy(),
                          good.order_parameter_se.to_numpy(), good["sample"].to_numpy(),
                          window=(float(ok.eps.min()), float(args.fit_max))),
               "fit_max": args.fit_max, "N": N, "samples": args.samples}
        save_table(pd.DataFrame([fit]), args.out / "fit.parquet")
        print(f"power-law fit ({fit['method']}) on eps <= {args.fit_max}: beta = "
              f"{fit['beta']:.3f} +- {fit['beta_se']:.3f} (stat) +- "
              f"{fit['beta_model_se']:.3f} (window) (chi2/dof {fit['chi2_red']:.2f}; paper "
              f"{PAPER_BETA[0]} +- {PAPER_BETA[1]})")
    save_table(points, args.out / "points.parquet")
    save_table(trace, args.out / "trace.parquet")
    _figure(points, trace, fit, args.out / "max_entropy.png")
    report(args.out, t0)


if __name__ == "__main__":
    main()
