"""Study: finite-size scaling of thresholds, and the critical exponents beta.

* Self-coupled fibers: per-sample ``Lambda_c = N lam_c / 2`` over N (resumable samples
  in ``--out/samples``), the median's extrapolation ``a + b N^-omega`` to N -> infinity
  against the mean-field 3.416 (omega = 1/nu from the robust width IQR/1.349 of the
  threshold distribution against N, its error propagated into the limit).
* Yarns: the same extrapolation of the median ``N<lambda_c>`` from a threshold study's
  ``summary.parquet`` (``--threshold DIR``), against the mean-field 6.83.
* Scaling collapse of the max-slack curves of self-coupled fibers over N:
  ``N^a N<S>/<T>`` against ``epsilon N^b``, a and b fitted with errors.
* beta: power-law fits ``N<S>/<T> = A epsilon^beta`` with a bootstrap over samples,
  for max slack (a slack study's ``slack.parquet``, ``--slack DIR``) and stretch and
  slip (the exact theory curve); max entropy when ``--max-entropy DIR`` holds a table.

Writes ``fss.parquet`` (per N), ``extrapolation.json``, ``exponents.parquet`` (one row
per scenario and fit window) and ``fss.png`` to ``--out`` (default ``results/fss``).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ensembles import (
    bootstrap_power_law,
    collapse,
    collapsed_frame,
    compare,
    extrapolate,
    fit_power_law,
    fit_width,
    run_ensemble,
    summarize_thresholds,
    threshold_widths,
)
from ensembles.disorder.tasks import self_coupled_threshold
from polycone import MaxSlackLP, self_coupled_fiber, theory, threshold
from polycone.seeds import network_seed, sample_seed
from polycone.vocabulary import FIT_COLUMNS
from studies._common import (
    Modes,
    by_mode,
    existing_dir,
    figure,
    integer,
    mode_values,
    parser,
    report,
    save,
    save_table,
)

__all__ = ["MODES", "main"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "N": ([32, 64, 128, 256, 512], [32, 64, 128, 256, 512, 1024], "self-coupled sizes N"),
    "samples": (60, 300, "threshold samples per N"),
    "collapse_N": ([100, 200, 400, 800], [250, 500, 1000, 2000], "max-slack collapse sizes N"),
    "collapse_samples": (2, 4, "max-slack collapse samples per N"),
    "collapse_eps_points": (9, 13, "max-slack collapse epsilon points (1e-4..1)"),
}


def _self_coupled(out: Path, Ns: list[int], samples: int, seed: int, workers,
                  scheduler: str | None) -> pd.DataFrame:
    rows, tables = [], []
    for N in Ns:
        df = run_ensemble(self_coupled_threshold, {"N": N, "sigma": 0.0}, samples, seed,
                          path=out / "samples" / f"self_coupled_N{N}.jsonl", workers=workers,
                          desc=f"self-coupled N={N}", scheduler=scheduler)
        tables.append(df)
        s = summarize_thresholds(df.Lambda_c.to_numpy(), seed=seed)
        rows.append({"model": "self_coupled", "N": N, "n": s.n, "never": s.never,
                     "median": s.median, "median_se": s.median_se, "mean": s.mean,
                     "mean_se": s.se, "task_seconds": float(df.seconds.sum())})
    per_n = pd.DataFrame(rows)
    allv = pd.concat(tables)
    # robust width (IQR/1.349): a few samples far out (local locks) do not set it
    w = threshold_widths(allv.N.to_numpy(), allv.Lambda_c.to_numpy(), seed=seed, robust=True)
    w = w.rename(columns={"se": "width_se", "n": "n_width"})
    return per_n.merge(w[["N", "width", "width_se"]], on="N", how="left")


def _slack_collapse(Ns: list[int], samples: int, eps: np.ndarray, seed: int
                    ) -> tuple[pd.DataFrame, dict]:
    """Max slack of self-coupled fibers over N and epsilon (own threshold), averaged over
    samples, collapsed as ``N^a <S>`` against ``epsilon N^b`` (fitted a, b with errors)."""
    rows = []
    for N in Ns:
        for k in range(samples):  # the threshold ensemble's samples (one seed rule)
            net = self_coupled_fiber(N, seed=network_seed(sample_seed(seed, k)))
            lam_c = threshold(net).lam
            for e, r in zip(eps, MaxSlackLP(net).sweep(lam_c * (1 + eps)), strict=True):
                rows.append({"N": N, "sample": k, "eps": e,
                             "order_parameter": r.order_parameter})
    raw = pd.DataFrame(rows)
    g = raw.groupby(["N", "eps"]).order_parameter
    mean = g.mean().reset_index()
    # error of the sample mean, floored at 1% so that one lucky sample cannot dominate
    mean["se"] = np.maximum(g.std(ddof=1).to_numpy() / np.sqrt(samples),
                            1e-2 * mean.order_parameter)
    res = collapse(mean.N.to_numpy(), mean.eps.to_numpy(), mean.order_parameter.to_numpy(),
                   mean.se.to_numpy(), a0=0.25, b0=0.5)
    frame = collapsed_frame(mean.N.to_numpy(), mean.eps.to_numpy(),
                            mean.order_parameter.to_numpy(),
                            mean.se.to_numpy(), a=res.a, b=res.b)
    fit = {"a": res.a, "a_se": res.a_se, "b": res.b, "b_se": res.b_se, "S": res.S,
           "beta_from_collapse": res.a / res.b if res.b else float("nan"), "sizes": Ns,
           "samples": samples}
    return frame, fit


def _fit_extrapolation(per_n: pd.DataFrame, stat: str, reference: float,
                       omega: float | tuple[float, float] | None) -> dict:
    """``a + b N^-omega``; omega fixed, ``(value, se)`` (e.g. 1/nu from the width, its
    error propagated into the limit: ``limit_se`` holds ``limit_se_stat`` and
    ``limit_se_omega`` in quadrature) or fitted if None.

    Sizes whose value is not finite or whose error is not finite and > 0 cannot enter
    a weighted fit: they are listed under ``dropped`` (size and reason) and printed,
    never left out in silence."""
    val, err = per_n[stat].to_numpy(float), per_n[f"{stat}_se"].to_numpy(float)
    good = np.isfinite(val) & np.isfinite(err) & (err > 0)
    dropped = [{"N": int(N), "reason": ("value not finite" if not np.isfinite(v)
                                        else f"error {float(e)!r} not finite and > 0")}
               for N, v, e in zip(per_n.N, val, err, strict=True)
               if not (np.isfinite(v) and np.isfinite(e) and e > 0)]
    if dropped:
        print(f"extrapolation of the {stat}: dropped "
              + ", ".join(f"N={d['N']} ({d['reason']})" for d in dropped))
    ok = per_n[good]
    if len(ok) < (3 if omega is not None else 4):
        return {"note": f"too few sizes with errors ({len(ok)})", "dropped": dropped}
    ex = extrapolate(ok.N.to_numpy(), ok[stat].to_numpy(), ok[f"{stat}_se"].to_numpy(),
                     omega=omega)
    cmp = compare(ex.a, ex.a_se, reference)
    return {"statistic": stat, "limit": ex.a, "limit_se": ex.a_se,
            "limit_se_stat": ex.a_se_stat, "limit_se_omega": ex.a_se_omega, "omega": ex.omega,
            "omega_se": ex.omega_se, "chi2": ex.chi2, "dof": ex.dof, "p_value": ex.p_value,
            "reference": reference, "z": cmp.z, "sizes": ok.N.tolist(), "dropped": dropped}


def _beta_rows(slack_dir: Path | None, me_dir: Path | None, seed: int) -> list[dict]:
    rows = []
    # theory: the local exponent d log S / d log eps of the exact curves as eps -> 0; the
    # error quoted is its change over the last decade (the approach to the limit)
    for scenario, paper in (("stretch_slip", "2/3"), ("max_slack", "1/2")):
        b8, b7 = (float(theory.local_exponent(scenario, e)) for e in (1e-8, 1e-7))
        rows.append({"scenario": f"{scenario} (theory)", "window": "local at 1e-8",
                     "beta": b8, "beta_se": abs(b8 - b7), "paper": paper,
                     "source": "exact mean-field curve"})
    # and a plain fit over the window a simulation would use, for comparison
    eps = np.logspace(-3, -1, 9)
    y = theory.stretch_slip_curve(eps)
    f = fit_power_law(eps, y, 1e-6 * y, window=(1e-3, 1e-1))
    rows.append({"scenario": "stretch_slip (theory)", "window": "fit 1e-3..1e-1",
                 "beta": f.beta, "beta_se": float("nan"), "paper": "2/3",
                 "source": "exact curve: the window's own bias"})
    if slack_dir is not None and (slack_dir / "slack.parquet").is_file():
        d = pd.read_parquet(slack_dir / "slack.parquet")
        ms = d[d.scenario == "max_slack"]
        for lo, hi in ((1e-3, 1e-1), (1e-2, 1.0), (1e-4, 1.0)):
            sub = ms[(ms.eps >= lo) & (ms.eps <= hi)]
            if sub.eps.nunique() < 3 or sub["sample"].nunique() < 2:
                continue
            b = bootstrap_power_law(sub[["sample", "eps", "order_parameter"]], window=(lo, hi),
                                    seed=seed, n_boot=500, pool="mean")
            rows.append({"scenario": "max_slack (LP)", "window": f"{lo:g}..{hi:g}",
                         "beta": b.fit.beta, "beta_se": b.beta_se, "paper": "1/2",
                         "source": f"{sub['sample'].nunique()} samples, N={int(ms.N.iloc[0])}"})
    if me_dir is not None and (me_dir / "points.parquet").is_file():
        d = pd.read_parquet(me_dir / "points.parquet")
        d = d[d.status == "ok"]
        for lo, hi in ((1e-3, 1e-1), (1e-2, 1.0)):
            sub = d[(d.eps >= lo) & (d.eps <= hi)]
            if sub.eps.nunique() < 3:
                continue
            b = bootstrap_power_law(sub[list(FIT_COLUMNS)], window=(lo, hi), seed=seed,
                                    n_boot=500, pool="points")
            rows.append({"scenario": "max_entropy (Gibbs hit-and-run)",
                         "window": f"{lo:g}..{hi:g}", "beta": b.fit.beta,
                         "beta_se": b.beta_se, "paper": "0.75 +- 0.05",
                         "source": f"{sub['sample'].nunique()} samples, N={int(d.N.iloc[0])}"})
    return rows


def _figure(per_n: pd.DataFrame, ext: dict, coll: pd.DataFrame, cfit: dict,
            path: Path) -> None:
    fig, axes = figure(3, (16, 4.2), style=None)
    ax = axes[2]
    for N, g in coll.groupby("N"):
        ax.errorbar(g.X, g.Y, yerr=g.Y_se, fmt="o-", ms=3, label=f"N={int(N)}")
    ax.set(xscale="log", yscale="log", xlabel=r"$\epsilon N^{b}$",
           ylabel=r"$N^{a} N\langle S\rangle$",
           title=f"max-slack collapse: a = {cfit['a']:.3f} +- {cfit['a_se']:.3f},\n"
                 f"b = {cfit['b']:.3f} +- {cfit['b_se']:.3f}")
    ax.legend(fontsize=8)
    ax = axes[0]
    ax.errorbar(per_n.N, per_n["median"], yerr=per_n.median_se, fmt="o", label="median")
    if "limit" in ext:
        Ns = np.geomspace(per_n.N.min(), 1e5, 100)
        b = (per_n["median"].iloc[-1] - ext["limit"]) * per_n.N.iloc[-1] ** ext["omega"]
        ax.plot(Ns, ext["limit"] + b * Ns ** -ext["omega"], "-",
                label=f"a + b N^-w: a = {ext['limit']:.3f} +- {ext['limit_se']:.3f}")
    ax.axhline(theory.Lambda_c(), color="k", ls="--", label="mean field 3.416")
    ax.set(xscale="log", xlabel="N", ylabel=r"$\Lambda_c$", title="self-coupled fiber")
    ax.legend(fontsize=8)
    ax = axes[1]
    ax.errorbar(per_n.N, per_n.width, yerr=per_n.width_se, fmt="o")
    ax.set(xscale="log", yscale="log", xlabel="N", ylabel=r"width of $\Lambda_c$",
           title="threshold distribution width")
    ax.xaxis.set_minor_formatter("")  # minor labels of a short log axis overlap
    save(fig, path)


def main(argv: list[str] | None = None) -> None:
    ap = parser("fss", __doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--N", type=integer(4, even=True), nargs="+",
                    help="self-coupled sizes (default by mode)")
    ap.add_argument("--samples", type=integer(2), help="samples per size (default by mode)")
    ap.add_argument("--threshold", type=existing_dir, help="a threshold study's output folder")
    ap.add_argument("--slack", type=existing_dir, help="a slack study's output folder")
    ap.add_argument("--max-entropy", type=existing_dir, help="a max-entropy study's output folder")
    ap.add_argument("--scheduler", default=None,
                    help="Dask scheduler address, e.g. tcp://host:8786 (default: "
                         "$DASK_SCHEDULER_ADDRESS if set, else local processes)")
    ap.add_argument("--workers", type=integer(1), default=None)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    (args.out / "samples").mkdir(parents=True, exist_ok=True)
    by_mode(args, MODES)
    mode = mode_values(MODES, args.quick)
    Ns, samples = args.N, args.samples
    per_n = _self_coupled(args.out, Ns, samples, args.seed, args.workers, args.scheduler)
    # The shift of the threshold scales like its width, N^(-1/nu): the (robust) width
    # fit fixes the correction exponent of the extrapolation (fitting both from a few
    # sizes is ill-conditioned), with its error propagated into the limit. The yarn
    # borrows this omega from the self-coupled fibre (the same universality is assumed,
    # not measured: the limit's omega error is then a lower bound).
    ext: dict = {}
    omega = None
    ok = per_n[per_n.width_se > 0]
    if len(ok) >= 3:
        wf = fit_width(ok.N.to_numpy(), ok.width.to_numpy(), ok.width_se.to_numpy())
        ext["self_coupled_width"] = {"exponent": wf.exponent, "exponent_se": wf.exponent_se,
                                     "nu": wf.nu, "nu_se": wf.nu_se, "width": "IQR/1.349"}
        omega = (-wf.exponent, wf.exponent_se) if wf.exponent < 0 else None
    ext["self_coupled"] = _fit_extrapolation(per_n, "median", theory.Lambda_c(), omega)
    if args.threshold is not None and (args.threshold / "summary.parquet").is_file():
        s = pd.read_parquet(args.threshold / "summary.parquet")
        first = s.label.iloc[0]
        med = s[(s.label == first) & (s.statistic == "median") & (s.N >= 16)]
        yarn = pd.DataFrame({"N": med.N, "median": med.N_lam_c, "median_se": med.N_lam_c_se})
        ext["yarn"] = {**_fit_extrapolation(yarn, "median", theory.N_lambda_c(), omega),
                       "omega_from": "self-coupled width" if omega is not None else "fitted"}
    save_table(per_n, args.out / "fss.parquet")
    eps = np.logspace(-4, 0, mode["collapse_eps_points"])
    coll, ext["max_slack_collapse"] = _slack_collapse(mode["collapse_N"],
                                                      mode["collapse_samples"], eps, args.seed)
    save_table(coll, args.out / "collapse.parquet")
    (args.out / "extrapolation.json").write_text(json.dumps(ext, indent=2, default=float))
    betas = pd.DataFrame(_beta_rows(args.slack, args.max_entropy, args.seed))
    save_table(betas, args.out / "exponents.parquet")
    _figure(per_n, ext["self_coupled"], coll, ext["max_slack_collapse"],
            args.out / "fss.png")
    with pd.option_context("display.width", 160, "display.precision", 4):
        print(per_n.to_string(index=False))
        print(json.dumps(ext, indent=1, default=float))
        print(betas.to_string(index=False))
    report(args.out, t0)


if __name__ == "__main__":
    main()
