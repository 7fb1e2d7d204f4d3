"""Study: beta_ME, the max-entropy exponent, as eps -> 0 and N -> infinity.

Self-coupled fibres at N = 10^3, 10^4, 10^5 and 10^6 (default 16, 16, 8 and 4 fibres),
``lam = (1 + eps) lam_c`` with ``lam_c`` each fibre's own threshold, at eps = 1e-3,
2e-3, 5e-3, 0.01, 0.02, 0.05, 0.1, 0.3 and 1. Max entropy (Gibbs chains to a relative
MCSE ``--target`` with R-hat and ESS conditions, :func:`ensembles.max_entropy_slack`)
and max slack (LP, where the answer is 1/2: the control) run on the same fibres: sample
``i`` of every N, eps and scenario is the network of ``network_seed(sample_seed(seed,
i))`` (:mod:`polycone.seeds`).

Resumable: every (scenario, N, eps) point is one :func:`ensembles.run_ensemble` file in
``--out/samples``; fibres are added in rounds of ``--round`` over the whole eps grid
(the first round at every eps and in both scenarios, then the next), so that a run
stopped at any time leaves a balanced table, and running again continues where it
stopped. ``--collect`` runs nothing and analyses what is on disk (a local exponent
needs 2 fibres finished at every eps of its size).

Analysis, per scenario:

* the local exponent ``d ln <y> / d ln eps`` of the disorder mean ``<y>`` over three
  consecutive grid points, per N, with a bootstrap error over fibres
  (:func:`ensembles.disorder.exponents.local_exponents`);
* its N -> infinity limit at fixed eps, ``beta(N) = beta_inf + b N^(-1/nu)`` with nu = 2
  (the threshold widths' exponent), from the sizes whose window lies in the scaling
  region ``eps N^(1/nu) >= --x-min``;
* the eps -> 0 limit: one weighted fit ``beta = beta_0 + c1 eps + c2 N^(-1/nu)`` to every
  local exponent in that region with eps <= ``--eps-fit-max``;
* a finite-size-scaling collapse of ``<y>`` as ``N^(beta/nu) <y>`` against ``eps
  N^(1/nu)`` with both exponents fitted (as in :mod:`studies.beta`), as a check.

Writes ``curves.csv`` (disorder means per point), ``local.csv``, ``limits.csv``,
``beta_me.json`` (fits, timings per piece) and ``beta_me.png`` to ``--out`` (default
``results/beta_me``).

Run as ``python -m studies beta_me [--N 1000 10000] [--collect]``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from studies._common import figure, integer, parser, real, save, save_table

__all__ = ["EPS", "NU", "RULES", "SIZES", "analyse", "compare_rules", "main",
           "max_entropy_point", "max_slack_curve"]

#: the eps grid (relative to each fibre's own threshold)
EPS = (1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2, 0.1, 0.3, 1.0)
#: fibres per N
SIZES = {1000: 16, 10_000: 16, 100_000: 8, 1_000_000: 4}
#: the correlation-length exponent of the thresholds (width ~ N^(-1/2))
NU = 2.0
#: what theory (or the paper) says, per scenario
THEORY = {"max_entropy": 0.75, "max_slack": 0.5}
#: stopping rules of the max-entropy points, besides the relative MCSE ``--target`` (the
#: rule of a point is in its file's params): ``ess400``, 4 chains with R-hat < 1.01 and
#: ESS >= 400 (the first pieces); ``nested``, 8 chains in 4 superchains (2 chains from
#: each of 4 starts) with nested R-hat < 1.01 and ESS >= 100. Where a fibre has a point
#: under both, the first rule listed here is the one analysed (stored points stay).
RULES: dict[str, dict] = {
    "ess400": {},
    "nested": {"n_chains": 8, "superchains": 4, "min_ess": 100, "min_draws": 50},
}
_COLUMNS = ("sample", "eps", "order_parameter", "order_parameter_se")


def max_entropy_point(params: dict, seed: np.random.SeedSequence) -> dict:
    """:func:`ensembles.disorder.tasks.self_coupled_max_entropy` without its trace (a
    study's files stay small); ``params`` as there, with an optional ``stopping_rule``
    (a key of :data:`RULES`) whose settings are passed on."""
    from ensembles.disorder.tasks import self_coupled_max_entropy

    rule = RULES[params.get("stopping_rule", next(iter(RULES)))]
    rec = self_coupled_max_entropy(params | rule, seed)
    rec.pop("trace", None)
    return rec


def max_slack_curve(params: dict, seed: np.random.SeedSequence) -> dict:
    """Max slack ``N<S>/<T>`` of one self-coupled fibre at ``(1 + eps) lam_c`` (own
    threshold) for every eps of ``params['eps']`` (comma-separated), as
    ``order_parameter_<k>``; the fibre of :func:`max_entropy_point`'s same sample. A
    warm solve whose tensions fail the independent check (residuals ~1e-9 at N = 10^4,
    eps = 1e-3) is solved again cold and kept, with ``check_ok_<k>`` False if that
    fails the check too; ``max_residual`` is the largest relative residual met."""
    from ensembles.chains.store import network_fingerprint
    from ensembles.disorder.tasks import self_coupled_network
    from polycone import threshold

    net = self_coupled_network(params, seed)
    lam_c = threshold(net).lam
    out: dict = {"network_fingerprint": network_fingerprint(net), "lam_c": lam_c,
                 "Lambda_c": net.N_mean * lam_c / 2}
    return out | max_slack_sweep(net, lam_c, params["eps"])


def max_slack_sweep(net, lam_c: float, eps: str) -> dict:
    """``order_parameter_<k>``, ``check_ok_<k>`` and ``max_residual`` of max slack on
    ``net`` at ``(1 + eps_k) lam_c`` for the comma-separated ``eps`` (warm, then cold
    where a warm solve fails: :func:`max_slack_curve`)."""
    from polycone import LPError, MaxSlackLP

    lp = MaxSlackLP(net)
    out: dict = {}
    worst = 0.0
    for k, e in enumerate(float(x) for x in str(eps).split(",")):
        try:
            r = lp.solve(lam_c * (1 + e))
        except LPError:
            r = lp.solve(lam_c * (1 + e), warm=False, strict=False)
        out[f"order_parameter_{k}"] = r.order_parameter
        out[f"check_ok_{k}"] = bool(r.check.ok)
        worst = max(worst, float(r.check.max_residual))
    out["max_residual"] = worst
    return out


def _eps_text(eps) -> str:
    return ",".join(f"{e:g}" for e in eps)


def _run_point(args, fn, params: dict, n: int, path: Path) -> pd.DataFrame:
    from ensembles import run_ensemble

    return run_ensemble(fn, params, n, args.seed, path=path, workers=args.workers,
                        desc=path.stem, progress=False)


def collect_round(args, N: int, n: int, scenario: str) -> None:
    """Run (or resume) one size and scenario to ``n`` fibres at every eps."""
    samples = args.out / "samples"
    if scenario == "max_slack":
        _run_point(args, max_slack_curve, {"N": N, "eps": _eps_text(args.eps)}, n,
                   samples / f"max_slack_N{N}.jsonl")
        return
    for e in sorted(args.eps, reverse=True):  # the fast points (and the window) first
        p = {"N": N, "eps": float(e), "target": args.target, "budget": args.budget,
             "threads": 1}
        # the first rule's files keep their names and params (resumable as stored)
        tag = "" if args.rule == next(iter(RULES)) else f"_{args.rule}"
        if tag:
            p["stopping_rule"] = args.rule
        _run_point(args, max_entropy_point, p, n,
                   samples / f"max_entropy_N{N}_eps{e:g}{tag}.jsonl")


def run_in_rounds(args, N: int, n_total: int, run_round, unit: str = "fibres") -> None:
    """Run (or resume) one size to ``n_total`` samples: rounds of ``args.round``, each
    round ``run_round(args, N, n, scenario)`` over every scenario of ``args.scenarios``
    (all its eps to ``n`` samples), so that a stopped run leaves a balanced table; the
    wall seconds per scenario go to ``pieces/<scenario>_N<N>.json`` (summed over runs)."""
    for n in range(min(args.round, n_total), n_total + args.round, args.round):
        n = min(n, n_total)
        for sc in args.scenarios:
            # one file per size and scenario: runs of other sizes may go on beside
            path = args.out / "pieces" / f"{sc}_N{N}.json"
            t = json.loads(path.read_text()) if path.exists() else {}
            t0 = time.perf_counter()
            run_round(args, N, n, sc)
            key = f"{sc} N={N}"
            t[key] = t.get(key, 0.0) + time.perf_counter() - t0
            path.write_text(json.dumps(t, indent=1))
            print(f"{key}: {n} {unit} at every eps; {t[key]:.0f} wall s (all runs)",
                  flush=True)
        if n == n_total:
            break


def read_curves(out: Path, every_rule: bool = False) -> pd.DataFrame:
    """Every finished point on disk as one long table (scenario, N, sample, eps,
    order_parameter, order_parameter_se, seconds; max entropy also n_steps, converged
    and ``stopping_rule``, a key of :data:`RULES`). A max-entropy point stored under two
    rules is kept once, under the first rule of :data:`RULES`, unless ``every_rule``."""
    from ensembles import read_results

    frames = []
    for path in sorted((out / "samples").glob("*.jsonl")):
        _, df = read_results(path)
        if not len(df):
            continue
        if path.stem.startswith("max_slack"):
            eps = [float(x) for x in str(df.eps.iloc[0]).split(",")]
            cols = [f"order_parameter_{k}" for k in range(len(eps))]
            long = df.melt(id_vars=["sample", "N", "seconds"], value_vars=cols, var_name="k",
                           value_name="order_parameter")
            long["eps"] = np.asarray(eps)[long.k.str.rsplit("_", n=1).str[1].astype(int)]
            frames.append(long.drop(columns="k").assign(order_parameter_se=0.0,
                                                        scenario="max_slack"))
        else:
            keep = ["sample", "N", "eps", "order_parameter", "order_parameter_se", "seconds",
                    "converged", "n_steps"]
            rule = (df["stopping_rule"].iloc[0] if "stopping_rule" in df
                    else next(iter(RULES)))
            frames.append(df[[c for c in keep if c in df]]
                          .assign(scenario="max_entropy", stopping_rule=rule))
    if not frames:
        return pd.DataFrame(columns=["scenario", "N", *_COLUMNS, "seconds"])
    curves = pd.concat(frames, ignore_index=True)
    if every_rule or "stopping_rule" not in curves:
        return curves
    order = curves.stopping_rule.map({r: i for i, r in enumerate(RULES)}).fillna(-1)
    return (curves.assign(_order=order).sort_values("_order", kind="stable")
            .drop_duplicates(["scenario", "N", "eps", "sample"]).drop(columns="_order")
            .sort_values(["scenario", "N", "eps", "sample"]).reset_index(drop=True))


def compare_rules(curves: pd.DataFrame, seed: int = 2018) -> pd.DataFrame:
    """The first two stopping rules on the same fibres (``curves`` from
    ``read_curves(out, every_rule=True)``), one row per rule: per N and eps where they
    share fibres (``statistic`` 'point'), the mean, the kernel steps (sum over the
    fibres) and the largest difference of a fibre between the rules in units of its
    combined MCSE (``z_max``); per N and window of three consecutive eps where they
    share fibres at all three ('local_exponent'), the local exponent under each rule."""
    me = curves[curves.scenario == "max_entropy"]
    rules = [r for r in RULES if r in set(me.get("stopping_rule", ()))][:2]
    if len(rules) < 2:
        return pd.DataFrame()
    key = ["N", "eps", "sample"]
    a, b = (me[me.stopping_rule == r].set_index(key) for r in rules)
    both = a.merge(b, left_index=True, right_index=True, suffixes=("_a", "_b"))
    if not len(both):
        return pd.DataFrame()
    z = ((both.order_parameter_b - both.order_parameter_a).abs()
         / np.hypot(both.order_parameter_se_a, both.order_parameter_se_b))
    z_max = z.groupby(["N", "eps"]).max().rename("z_max")
    shared = both.reset_index()[key]
    grid = np.sort(me.eps.unique())  # windows of consecutive grid points only
    windows = set(zip(grid[:-2], grid[2:], strict=True))
    rows = []
    for r in rules:
        g = me[me.stopping_rule == r].merge(shared, on=key)
        pts = (g.groupby(["N", "eps"]).agg(order_parameter_mean=("order_parameter", "mean"),
                                           n_steps=("n_steps", "sum"),
                                           n_samples=("sample", "size"))
               .join(z_max).reset_index())
        rows.append(pts.assign(statistic="point", stopping_rule=r))
        t = _local(g, seed, mean_field=False)
        t = t[[w in windows for w in zip(t.eps_lo, t.eps_hi, strict=True)]] if len(t) else t
        if len(t):
            rows.append(t[["N", "eps", "eps_lo", "eps_hi", "beta", "se", "n_samples"]]
                        .assign(statistic="local_exponent", stopping_rule=r))
    return pd.concat(rows, ignore_index=True)


def _local(curves: pd.DataFrame, seed: int, mean_field: bool = True) -> pd.DataFrame:
    """Local exponents per scenario, N and window of three consecutive eps, over the
    fibres finished at all three (at least 2), with the slope the mean-field max-slack
    curve has over the same window (what max slack tends to as N -> infinity)."""
    from ensembles.disorder.exponents import local_exponents
    from studies.beta import _mean_field_slope

    rows = []
    for (sc, N), g in curves.groupby(["scenario", "N"]):
        g = g[np.isfinite(g.order_parameter)]
        # consecutive on the scenario's whole grid (every size), not on the eps this
        # size has so far: a gap must not make a wide window
        grid = np.sort(curves.eps[curves.scenario == sc].unique())
        for i in range(grid.size - 2):
            w = g[g.eps.isin(grid[i:i + 3])]
            have = w.groupby("sample").eps.nunique()
            w = w[w["sample"].isin(have.index[have == 3])]
            if w["sample"].nunique() < 2:
                continue
            loc = local_exponents(w, points=3, seed=seed, columns=_COLUMNS)
            mf = _mean_field_slope(grid[i:i + 3]) if mean_field else np.nan
            rows.append(loc.assign(scenario=sc, N=int(N), mean_field_max_slack=mf))
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame()


def _err(t: pd.DataFrame) -> np.ndarray:
    return np.where(np.isfinite(t.se), t.se, t.se_mc)


def _limits(local: pd.DataFrame, x_min: float) -> pd.DataFrame:
    """N -> infinity at each window, from the sizes inside the scaling region."""
    from ensembles.disorder.exponents import extrapolate_exponent

    rows = []
    for (sc, lo, hi), g in local.groupby(["scenario", "eps_lo", "eps_hi"]):
        row = {"scenario": sc, "eps_lo": lo, "eps_hi": hi, "eps": g.eps.iloc[0]}
        g = g[g.eps * g.N ** (1 / NU) >= x_min]
        err = _err(g)
        row["sizes"] = len(g)
        if len(g):
            row.update({"beta_largest_N": float(g.beta.iloc[-1]),
                        "beta_largest_N_se": float(err[-1]), "largest_N": int(g.N.iloc[-1])})
        if len(g) >= 2 and np.all(err > 0):
            ex = extrapolate_exponent(g.N, g.beta, err, omega=1 / NU)
            row.update({"beta_inf": ex.a, "beta_inf_se": ex.a_se, "chi2": ex.chi2,
                        "dof": ex.dof})
        rows.append(row)
    return pd.DataFrame(rows)


def _eps_to_zero(local: pd.DataFrame, x_min: float, eps_max: float) -> dict:
    """``beta = beta_0 + c1 eps + c2 N^(-1/nu)`` (weighted least squares) over the local
    exponents in the scaling region with eps <= ``eps_max``; the error is scaled by
    sqrt(chi2/dof) when that is above 1."""
    g = local[(local.eps * local.N ** (1 / NU) >= x_min) & (local.eps <= eps_max)]
    err = _err(g)
    g, err = g[err > 0], err[err > 0]
    sizes = g.N.nunique()
    cols = [np.ones(len(g)), g.eps.to_numpy()] + (
        [g.N.to_numpy(float) ** (-1 / NU)] if sizes >= 2 else [])
    if len(g) <= len(cols):
        return {"note": f"{len(g)} local exponents in the region: too few to fit"}
    X, w = np.column_stack(cols), 1 / err
    coef, *_ = np.linalg.lstsq(X * w[:, None], g.beta.to_numpy() * w, rcond=None)
    cov = np.linalg.inv((X * w[:, None] ** 2).T @ X)
    chi2 = float(np.sum(((X @ coef - g.beta.to_numpy()) * w) ** 2))
    dof = len(g) - len(cols)
    scale = max(1.0, np.sqrt(chi2 / dof))
    return {"beta_0": float(coef[0]), "beta_0_se": float(np.sqrt(cov[0, 0]) * scale),
            "c_eps": float(coef[1]), "c_N": float(coef[2]) if sizes >= 2 else None,
            "chi2": chi2, "dof": dof, "points": len(g), "sizes": sizes,
            "note": "N term left out (one size)" if sizes < 2 else ""}


def analyse(curves: pd.DataFrame, seed: int = 2018, x_min: float = 3.0,
            eps_fit_max: float = 0.1, mean_field: bool = True, collapse: bool = True
            ) -> tuple[dict, pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Local exponents, their limits and the collapse (see the module docstring):
    ``(summary, local, limits, collapsed)``. ``mean_field``: add the mean-field
    max-slack slope of each window (eigen-solves: slow); ``collapse``: fit the collapse."""
    from studies.beta import _collapse

    local = _local(curves, seed, mean_field)
    limits = _limits(local, x_min) if len(local) else pd.DataFrame()
    summary: dict = {}
    colls = []
    for sc, g in curves.groupby("scenario"):
        g = g[np.isfinite(g.order_parameter)]
        fit, frame = (_collapse(g, THEORY[sc]) if g.N.nunique() >= 2 and collapse else
                      ({"note": "one size (or not asked): no collapse"}, pd.DataFrame()))
        colls.append(frame.assign(scenario=sc))
        summary[sc] = {"collapse": fit, "fibres_per_N": g.groupby("N")["sample"].nunique()
                       .to_dict(), "theory": THEORY[sc]}
        if len(local) and sc in set(local.scenario):
            summary[sc]["eps_to_zero"] = _eps_to_zero(local[local.scenario == sc], x_min,
                                                      eps_fit_max)
    return summary, local, limits, pd.concat(colls, ignore_index=True)


def _figure(local: pd.DataFrame, limits: pd.DataFrame, coll: pd.DataFrame, summary: dict,
            path: Path) -> None:
    fig, axes = figure(3, (17, 5), style=None)
    for sc, mk in (("max_entropy", "o"), ("max_slack", "s")):
        for N, g in local[local.scenario == sc].groupby("N") if len(local) else []:
            axes[0].errorbar(g.eps, g.beta, yerr=_err(g), marker=mk, ms=3, capsize=2,
                             ls="-" if sc == "max_entropy" else ":",
                             label=f"{sc.replace('_', ' ')} N={int(N):.0e}")
        lim = limits[limits.scenario == sc] if len(limits) else limits
        if len(lim) and "beta_inf" in lim:
            ok = lim.beta_inf.notna()
            axes[1].errorbar(lim.eps[ok], lim.beta_inf[ok], yerr=lim.beta_inf_se[ok],
                             marker=mk, capsize=3, label=f"{sc.replace('_', ' ')}: N -> inf")
        c = coll[coll.scenario == sc] if len(coll) else coll
        for N, h in c.groupby("N") if len(c) else []:
            axes[2].errorbar(h.X, h.Y, yerr=h.Y_se, marker=mk, ms=3, ls="none",
                             label=f"{sc.replace('_', ' ')} N={int(N):.0e}")
    for ax in axes[:2]:
        for v in (0.75, 2 / 3, 0.5):
            ax.axhline(v, color="k", ls=":", lw=0.8)
        ax.set(xscale="log", xlabel=r"$\epsilon$", ylabel="local exponent")
    axes[0].set_title("local exponent of the disorder mean")
    axes[1].set_title(r"N $\to\infty$ at fixed $\epsilon$ ($\omega = 1/\nu = 1/2$)")
    ttl = ", ".join(f"{sc}: beta/nu {v['collapse'].get('a', np.nan):.3f}, 1/nu "
                    f"{v['collapse'].get('b', np.nan):.3f}" for sc, v in summary.items()
                    if isinstance(v, dict) and "collapse" in v and v["collapse"].get("b"))
    axes[2].set(xscale="log", yscale="log", xlabel=r"$\epsilon N^{1/\nu}$",
                ylabel=r"$N^{\beta/\nu} N\langle S\rangle/\langle T\rangle$",
                title=f"collapse ({ttl})" if ttl else "collapse")
    axes[2].title.set_fontsize(8)
    for ax in axes:
        ax.legend(fontsize=6)
    save(fig, path)


def main(argv: list[str] | None = None) -> None:
    """Run (or continue) the study and analyse what is on disk (module docstring)."""
    ap = parser("beta_me", __doc__)
    ap.add_argument("--N", type=integer(8, even=True), nargs="+", default=list(SIZES),
                    help="fibre lengths (default 1000 10000 100000 1000000)")
    ap.add_argument("--fibres", type=integer(2), nargs="+", default=None,
                    help="fibres per N, one value or one per N (default 16 16 8 4, or 8 "
                         "for another N)")
    ap.add_argument("--eps", type=real(0, open_min=True), nargs="+", default=list(EPS),
                    help="eps grid (default 1e-3 .. 1, nine points)")
    ap.add_argument("--scenarios", nargs="+", choices=("max_entropy", "max_slack"),
                    default=["max_entropy", "max_slack"])
    ap.add_argument("--round", type=integer(1), default=4,
                    help="fibres added at every eps before the next (default 4)")
    ap.add_argument("--target", type=real(0, 1, open_min=True, open_max=True), default=1e-2,
                    help="max-entropy target relative MCSE (default 0.01)")
    ap.add_argument("--budget", type=real(0, open_min=True), default=1800.0,
                    help="max-entropy sampling wall seconds per point at most (default "
                         "1800)")
    ap.add_argument("--rule", choices=tuple(RULES), default="nested",
                    help="max-entropy stopping rule of new points (RULES; default nested)")
    ap.add_argument("--x-min", type=real(0, open_min=True), default=3.0,
                    help="scaling region eps N^(1/nu) >= x-min (default 3)")
    ap.add_argument("--eps-fit-max", type=real(0, open_min=True), default=0.1,
                    help="largest eps of the eps -> 0 fit (default 0.1)")
    ap.add_argument("--workers", type=integer(1), default=1,
                    help="processes (default 1: one chain thread each)")
    ap.add_argument("--collect", action="store_true", help="analyse what is on disk only")
    args = ap.parse_args(argv)
    fibres = args.fibres or [SIZES.get(N, 8) for N in args.N]
    if len(fibres) not in (1, len(args.N)):
        ap.error(f"argument --fibres: give one value or one per N ({len(args.N)})")
    fibres = fibres * len(args.N) if len(fibres) == 1 else fibres
    args.eps = sorted(set(args.eps))
    if len(args.eps) < 3:
        ap.error("argument --eps: local exponents need at least 3 values")
    (args.out / "samples").mkdir(parents=True, exist_ok=True)
    (args.out / "pieces").mkdir(exist_ok=True)
    if not args.collect:
        for N, n in zip(args.N, fibres, strict=True):
            run_in_rounds(args, N, n, collect_round)
    timings = {}
    for path in sorted((args.out / "pieces").glob("*.json")):
        timings.update(json.loads(path.read_text()))
    report(args.out, args.seed, args.x_min, args.eps_fit_max, timings)


def _rules_text(rules: pd.Series) -> str:
    """The rules of a table cell's points with their counts ('nested:4 ess400:4')."""
    return " ".join(f"{r}:{n}" for r, n in rules.value_counts().items())


def report(out: Path, seed: int, x_min: float, eps_fit_max: float, timings: dict) -> dict:
    """Analyse the points on disk; write the tables, the figure and the summary."""
    curves = read_curves(out, every_rule=True)
    if not len(curves):
        print("no finished points yet")
        return {}
    rules = compare_rules(curves, seed)
    curves = read_curves(out)
    summary, local, limits, coll = analyse(curves, seed, x_min, eps_fit_max)
    if "stopping_rule" not in curves:
        curves["stopping_rule"] = None
    means = (curves.assign(stopping_rule=curves.stopping_rule.fillna("lp"))
             .groupby(["scenario", "N", "eps"])
             .agg(mean=("order_parameter", "mean"), sd=("order_parameter", "std"),
                  n_samples=("order_parameter", "size"), task_seconds=("seconds", "sum"),
                  n_steps=("n_steps", "sum"),
                  stopping_rule=("stopping_rule", _rules_text))
             .reset_index())
    for name, t in (("curves", means), ("local", local), ("limits", limits),
                    ("rules", rules)):
        save_table(t, out / f"{name}.csv")
    summary["settings"] = {"nu": NU, "x_min": x_min, "eps_fit_max": eps_fit_max,
                           "wall_seconds_per_piece": timings,
                           "sample_seconds": {f"{sc} N={N}": float(v) for (sc, N), v in
                                              means.groupby(["scenario", "N"]).task_seconds.sum()
                                              .items()}}
    (out / "beta_me.json").write_text(json.dumps(summary, indent=1, default=float))
    if len(local):
        _figure(local, limits, coll, summary, out / "beta_me.png")
    with pd.option_context("display.width", 200, "display.precision", 4):
        print(means.to_string(index=False))
        if len(local):
            print(local[["scenario", "N", "eps_lo", "eps_hi", "eps", "beta", "se",
                         "se_mc", "n_samples", "mean_field_max_slack"]].to_string(index=False))
        if len(limits):
            print(limits.to_string(index=False))
        if len(rules):
            print(rules.to_string(index=False))
    print(json.dumps({k: v for k, v in summary.items() if k != "settings"}, indent=1,
                     default=float))
    return summary


if __name__ == "__main__":
    main()
