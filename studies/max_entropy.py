"""Study: the max-entropy order parameter ``N<S>/<T>`` of self-coupled fibers (paper Fig. 5).

For each of ``--samples`` self-coupled fibers of ``--N`` contacts (seeds spawned from
``--seed``) and each ``epsilon`` (relative to the sample's own threshold), the uniform
law on ``cone ∩ {<T> = 1}`` is sampled by :func:`ensembles.polytope.max_entropy_slack`
(Gibbs chains in transfer coordinates, exponential trick) until a target relative MCSE
or a wall budget. Writes to ``--out`` (default ``results/max_entropy``):

* ``points.parquet``: one row per (sample, epsilon): value, mcse, ESS, R-hat, converged,
  wall seconds (setup, starts, compile, sampling), ``status`` (``ok`` or the error);
* ``trace.parquet``: error against wall time of every run;
* ``fit.parquet``: a first power-law fit ``N<S>/<T> = A epsilon^beta`` (weighted least
  squares in log space on the points with ``epsilon <= --fit-max``);
* ``max_entropy.png``: the points with MCSE bars over the max-slack and stretch-and-slip
  theory curves, and the relative MCSE of every run against its wall time.

Run as ``python -m studies max_entropy [--quick]``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

from studies._common import figure, integer, parser, real, save

__all__ = ["fit_beta", "main"]

PAPER_BETA = (0.75, 0.05)


def _resume(out: Path, N: int, seed: int) -> tuple[list[dict], list[pd.DataFrame]]:
    """Points (and their traces) already finished in ``out`` for the same N and seed."""
    pts, tr = out / "points.parquet", out / "trace.parquet"
    if not pts.is_file():
        return [], []
    prev = pd.read_parquet(pts)
    if "root_seed" not in prev or len(prev) == 0:
        return [], []
    keep = prev[(prev.N == N) & (prev.root_seed == seed) & (prev.status == "ok")]
    if len(keep):
        print(f"resuming: {len(keep)} finished point(s) kept from {pts}")
    traces = []
    if tr.is_file() and len(keep):
        t = pd.read_parquet(tr)
        idx = pd.MultiIndex.from_frame(keep[["sample", "epsilon"]])
        traces = [t[pd.MultiIndex.from_frame(t[["sample", "epsilon"]]).isin(idx)]]
    return keep.to_dict("records"), traces


def fit_beta(eps: np.ndarray, value: np.ndarray, mcse: np.ndarray) -> dict:
    """``N<S>/<T> = A epsilon^beta`` by :func:`ensembles.fitting.fit_power_law` (weighted
    least squares in log space), errors scaled by the reduced chi-square: two disorder
    samples differ by far more than their MCSE."""
    from ensembles.fitting import fit_power_law

    f = fit_power_law(eps, value, mcse, window=(float(np.min(eps)), float(np.max(eps))),
                      scale_errors=True)
    return {"beta": f.beta, "beta_se": f.beta_se, "A": f.A, "chi2_red": f.chi2_dof,
            "n_points": f.n_points}


def _figure(points: pd.DataFrame, trace: pd.DataFrame, fit: dict | None, path: Path) -> None:
    from polycone.theory import max_slack_curve, stretch_slip_curve

    fig, axes = figure(2, (13, 5))
    ax = axes[0]
    ok = points[points.status == "ok"]
    for s, sub in ok.groupby("sample"):
        sub = sub.sort_values("epsilon")
        ax.errorbar(sub.epsilon, sub.value, yerr=sub.mcse, marker="o", ls="none", capsize=3,
                    label=f"max entropy, sample {s} (N={int(sub.N.iloc[0])})")
    grid = np.logspace(np.log10(points.epsilon.min()) - 0.3, np.log10(points.epsilon.max()) + 0.3,
                       12)  # the max-slack curve costs ~1 s per value
    from polycone.theory import Lambda_c

    ax.plot(grid, max_slack_curve(grid), "k-", lw=1, label="max slack (theory)")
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
    for (s, e), sub in trace.groupby(["sample", "epsilon"]):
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
    ap.add_argument("--seed", type=integer(0), default=2018, help="root seed")
    args = ap.parse_args(argv)

    from ensembles.polytope import PolytopeError, max_entropy_slack
    from polycone import self_coupled_fiber, threshold

    N = args.N or (200 if args.quick else 2000)
    eps_grid = args.eps or ([1e-2, 1e-1, 1.0, 10.0] if args.quick
                            else list(np.logspace(-3, 2, 11)))
    target = args.target or (3e-3 if args.quick else 1e-3)
    budget = args.budget or (8.0 if args.quick else 90.0)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    root = np.random.SeedSequence(args.seed)
    rows, traces = _resume(args.out, N, args.seed)
    done = {(r["sample"], r["epsilon"]) for r in rows}
    for s, child in enumerate(root.spawn(args.samples)):
        net_seed, run_seed = child.spawn(2)
        net = self_coupled_fiber(N, seed=net_seed)
        thr = threshold(net)
        for i, eps in enumerate(eps_grid):
            lam = thr.lam * (1 + eps)
            if (s, eps) in done:
                continue  # finished in an earlier, interrupted run
            base = {"sample": s, "N": N, "epsilon": eps, "lam": lam, "lam_c": thr.lam,
                    "Lambda": N * lam / 2, "Lambda_c": N * thr.lam / 2, "root_seed": args.seed}
            try:
                r = max_entropy_slack(net, lam, target_rel_mcse=target, max_seconds=budget,
                                      seed=run_seed.spawn(len(eps_grid))[i])
            except PolytopeError as exc:
                rows.append({**base, "status": f"PolytopeError: {exc}"})
                print(f"sample {s} eps={eps:.3g}: {exc}")
                continue
            rows.append({**base, **r.record(), "status": "ok"})
            traces.append(r.trace.assign(sample=s, epsilon=eps))
            pd.concat(traces, ignore_index=True).to_parquet(args.out / "trace.parquet",
                                                            index=False)
            print(f"sample {s} eps={eps:.3g}: N<S>/<T> = {r.value:.5g} +- {r.mcse:.2g} "
                  f"(ESS {r.ess:.0f}, R-hat {r.rhat:.4f}, {r.seconds_total:.1f} s, "
                  f"{'converged' if r.converged else 'budget'})", flush=True)
            pd.DataFrame(rows).to_parquet(args.out / "points.parquet", index=False)
    points = pd.DataFrame(rows)
    trace = pd.concat(traces, ignore_index=True) if traces else pd.DataFrame()
    ok = points[(points.status == "ok") & (points.epsilon <= args.fit_max)]
    fit = None
    if len(ok) >= 2 and ok.epsilon.nunique() >= 2:
        fit = {**fit_beta(ok.epsilon.to_numpy(), ok.value.to_numpy(), ok.mcse.to_numpy()),
               "fit_max": args.fit_max, "N": N, "samples": args.samples}
        pd.DataFrame([fit]).to_parquet(args.out / "fit.parquet", index=False)
        print(f"power-law fit on eps <= {args.fit_max}: beta = {fit['beta']:.3f} +- "
              f"{fit['beta_se']:.3f} (chi2/dof {fit['chi2_red']:.2f}; paper "
              f"{PAPER_BETA[0]} +- {PAPER_BETA[1]})")
    points.to_parquet(args.out / "points.parquet", index=False)
    trace.to_parquet(args.out / "trace.parquet", index=False)
    _figure(points, trace, fit, args.out / "max_entropy.png")
    print(f"wrote {args.out} in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
