"""Study: the paper's yarn claim in Fig. 5: do edge averages approach max entropy at large N?

The Fig. 5 caption: "the lassoed rainbow data sets are from the yarn models of Fig. 3,
averaged over edges of their solution cone: these are consistent with approaching the
max-entropy results at large N". This study puts that to the test with statistics.

Yarn grid (baseline, ``m = 6``, ``r = 2``, ``sigma = 0``): ``--N`` (default 32 64 128
256), ``--samples`` disorder samples per N, ``--eps`` relative to each sample's *own*
threshold (``lam = (1 + eps) lam_c``). Per sample and ``eps`` (:func:`yarn_point`,
through the resumable :func:`ensembles.run_ensemble`; samples in ``--out/samples``):

* the random-edge mean of ``N<S>/<T>`` over ``--edges`` verified extreme rays for each
  objective law of ``--laws`` (:func:`polycone.random_edges`), with its SE over edges;
* the max-entropy value (:func:`ensembles.max_entropy_slack`) with MCSE, ESS and R-hat
  (``--me-seconds`` of sampling at most, ``--me-target`` relative MCSE);
* max slack (:class:`polycone.MaxSlackLP`).

The same sample index is the same network at every ``eps`` (``run_ensemble`` gives
sample ``i`` the seed child ``i`` of ``--seed``). Disorder averages carry the standard
error over samples. **The answer** is the ratio ``q = edges / max entropy`` (per sample,
then averaged) as a function of N at each ``eps`` and law, with its trend in N from
:func:`ensembles.disorder.scaling.extrapolate` (``q = q_inf + b N^-omega``, omega
fixed at ``--omega``): the claim holds where ``q_inf`` is consistent with 1.

The combined Fig. 5 (``fig5.png``) is laid out as the paper's: max slack of three
self-coupled fibers (``--sc-N``, LP), max entropy of two, the mean-field max-slack
curve, eq. (3), stretch and slip and the asymptote ``Lambda_c (1 + eps)``, and the yarn
sets, one colour per N. Outputs: ``yarn.parquet`` (per sample and eps),
``summary.parquet`` (per N, eps), ``ratio.parquet`` (the answer), ``self_coupled.parquet``
and ``fig5.png``.

Long yarns: ``--long`` takes N = 256 and 512 (unless ``--N``) with the full mode's 16
samples and 9 eps, and keeps the two parts of each point in separate resumable files
(``--parts``: ``edges``, the edges and max slack; ``me``, the max-entropy chains), so
that the edges (fast since the interior-point start of :func:`polycone.random_edges`)
can run first and the chains, which near ``eps = 0.01`` may not converge in their
budget, later; a part not run now is read back from its file if there and merged by
sample. ``--no-self-coupled`` leaves Fig. 5's self-coupled sets out.

Run as ``python -m studies yarn_slack [--quick]`` or
``python -m studies yarn_slack --long [--parts edges]``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

from studies._common import Modes, by_mode, figure, integer, parser, point_key, real, save

__all__ = ["MODES", "answer", "main", "sample_network", "summarize", "verdict", "yarn_point"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "N": ([16, 32], [32, 64, 128, 256], "yarn sizes N"),
    "samples": ([3], [16], "disorder samples per N"),
    "eps": ([0.1, 1.0, 10.0], [float(e) for e in np.logspace(-2, 2, 9)], "epsilons"),
    "edges": (20, 100, "verified edges per law"),
    "me_seconds": (1.0, 30.0, "max-entropy seconds per point"),
    "sc_N": (300, 2000, "self-coupled N"),
    "sc_me_eps": ([0.1, 10.0], [0.01, 0.1, 1.0, 10.0, 100.0], "self-coupled max-entropy epsilons"),
}

LAWS = ("gaussian", "exponential")
#: the yarn sizes of ``--long``
LONG_N = (256, 512)


PARTS = ("edges", "me")
#: The columns each part of :func:`yarn_point` records (besides the threshold's).
ME_COLUMNS = ("order_parameter", "order_parameter_se", "ess", "rhat", "converged", "dim",
              "seconds_max_entropy", "n_dead_elements", "n_dead_contacts")


def yarn_point(params: dict, seed: np.random.SeedSequence) -> dict:
    """One yarn sample at one ``eps``: edges per law, max entropy and max slack.

    ``params``: ``N, m, r, sigma, eps``; for the edges ``n_edges, laws``
    (comma-separated); for max entropy ``me_seconds, me_target``; and ``part``:
    ``'edges'`` (edges and max slack), ``'me'`` (max entropy) or, if absent, both.
    The network is the seed's child ``(0,)`` (the same at every ``eps`` and in both
    parts); the edges of law ``k`` use the child ``(1, k)``, the chains ``(2,)``. The
    network and its threshold are computed once per sample and process
    (:func:`sample_network`), not once per ``eps``.
    """
    net, th = sample_network(params, seed)
    out: dict = {"lam_c": th.lam, "N_lam_c": net.N_mean * th.lam}
    if th.status != "locked":
        return {**out, "status": f"threshold {th.status}"}
    lam = (1 + params["eps"]) * th.lam
    out["lam"] = lam
    part = params.get("part")
    if part in (None, "edges"):
        out.update(_edges_part(net, lam, params, seed))
    if part == "edges":
        return {**out, "status": "ok"}
    return {**out, **_me_part(net, lam, params, seed)}


#: The last few samples' networks and thresholds (:func:`sample_network`).
_SAMPLES: dict = {}
_SAMPLES_KEPT = 64


def sample_network(params: dict, seed: np.random.SeedSequence):
    """``(net, threshold(net))`` of one sample, cached in this process by the network's
    parameters and seed: the grid visits each sample once per ``eps``, and the
    threshold (seconds at N = 512) does not depend on ``eps``."""
    from polycone import threshold, yarn
    from polycone.seeds import network_seed

    nseed = network_seed(seed)
    key = (params["N"], params["m"], params["r"], params["sigma"], nseed.entropy,
           tuple(nseed.spawn_key))
    if key not in _SAMPLES:
        if len(_SAMPLES) >= _SAMPLES_KEPT:
            _SAMPLES.pop(next(iter(_SAMPLES)))
        net = yarn(params["N"], params["m"], params["r"], sigma=params["sigma"], seed=nseed)
        _SAMPLES[key] = (net, threshold(net))
    return _SAMPLES[key]


def _edges_part(net, lam: float, params: dict, seed: np.random.SeedSequence) -> dict:
    from polycone import MaxSlackLP, random_edges
    from polycone.seeds import child_seed

    out = {"max_slack": MaxSlackLP(net).solve(lam).order_parameter}
    for k, law in enumerate(params["laws"].split(",")):
        e = random_edges(net, lam, params["n_edges"], seed=child_seed(child_seed(seed, 1), k),
                         objective=law, keep_tensions=False)
        out.update({f"edges_{law}": e.mean, f"edges_{law}_se": e.se,
                    f"edges_{law}_n": int(e.extreme.sum()),
                    f"edges_{law}_seconds": e.seconds})
    return out


def _me_part(net, lam: float, params: dict, seed: np.random.SeedSequence) -> dict:
    from ensembles import max_entropy_slack
    from polycone import PolytopeError
    from polycone.seeds import child_seed

    out: dict = {}
    try:
        r = max_entropy_slack(net, lam, target_rel_mcse=params["me_target"],
                              max_seconds=params["me_seconds"], seed=child_seed(seed, 2),
                              workers=1)
    except PolytopeError as exc:
        return {**out, "status": f"PolytopeError: {exc}"}
    rec = r.record()
    out.update({"order_parameter": rec["order_parameter"],
                "order_parameter_se": rec["order_parameter_se"], "ess": rec["ess"],
                "rhat": rec["rhat"], "converged": rec["converged"], "dim": rec["dim"],
                "seconds_max_entropy": rec["seconds"]})
    for key in ("n_dead_elements", "n_dead_contacts"):
        if key in rec:
            out[key] = rec[key]
    return {**out, "status": "ok"}


def _mean_se(x: pd.Series) -> tuple[float, float]:
    """Mean over samples (NaN left out) and its standard error."""
    v = x.dropna().to_numpy(dtype=float)
    if not v.size:
        return np.nan, np.nan
    return float(v.mean()), float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else np.nan


def summarize(df: pd.DataFrame, laws: list[str]) -> pd.DataFrame:
    """Disorder averages per ``(N, eps)``: max entropy, max slack, edges per law and the
    per-sample ratio ``edges / max entropy``, each with its SE over samples."""
    rows = []
    for (N, eps), g in df[df.status == "ok"].groupby(["N", "eps"]):
        need = [*ME_COLUMNS, "max_slack", *(f"edges_{law}" for law in laws)]
        g = g.reindex(columns=list(dict.fromkeys([*g.columns, *need])))  # a part missing
        row = {"N": N, "eps": eps, "n_samples": len(g),
               "n_max_entropy": int(g.order_parameter.notna().sum()),
               "n_converged": int(g.converged.eq(True).sum()),
               "rhat_max": float(g.rhat.max())}
        for name, col in [("max_entropy", "order_parameter"), ("max_slack", "max_slack")] + [
                (f"edges_{law}", f"edges_{law}") for law in laws]:
            row[name], row[f"{name}_se"] = _mean_se(g[col])
        for law in laws:
            q = g[f"edges_{law}"] / g.order_parameter
            row[f"ratio_{law}"], row[f"ratio_{law}_se"] = _mean_se(q)
        rows.append(row)
    return pd.DataFrame(rows)


def answer(summary: pd.DataFrame, laws: list[str], omega: float) -> pd.DataFrame:
    """Per law and ``eps``: the ratio's trend in N, ``q = q_inf + b N^-omega``."""
    from ensembles.disorder.scaling import extrapolate

    rows = []
    for eps, g in summary.groupby("eps"):
        g = g.sort_values("N")
        for law in laws:
            q, se = g[f"ratio_{law}"].to_numpy(), g[f"ratio_{law}_se"].to_numpy()
            ok = np.isfinite(q) & np.isfinite(se) & (se > 0)
            row = {"eps": eps, "law": law, "N": list(g.N[ok]), "ratio": list(np.round(q[ok], 4)),
                   "ratio_se": list(np.round(se[ok], 4))}
            if ok.sum() >= 2:  # weighted slope d q / d ln N, with its standard error
                X = np.c_[np.ones(ok.sum()), np.log(g.N.to_numpy()[ok])]
                cov = np.linalg.inv(X.T @ (X / se[ok, None] ** 2))
                coef = cov @ (X.T @ (q[ok] / se[ok] ** 2))
                row.update({"slope_lnN": coef[1], "slope_lnN_se": float(np.sqrt(cov[1, 1]))})
            if ok.sum() >= 3:
                ex = extrapolate(g.N.to_numpy()[ok], q[ok], se[ok], "power", omega=omega)
                row.update({"ratio_inf": ex.a, "ratio_inf_se": ex.a_se,
                            "z_from_1": (ex.a - 1) / ex.a_se if ex.a_se > 0 else np.nan,
                            "chi2_dof": ex.chi2_dof})
            rows.append(row)
    return pd.DataFrame(rows)


def verdict(ans: pd.DataFrame) -> list[str]:
    """One plain sentence per law and ``eps``: does the edge average approach max entropy
    as N grows (ratio -> 1), drift apart, or is it undecided at 2 standard errors?"""
    out = []
    for r in ans.itertuples():
        if len(r.N) < 2 or not np.isfinite(getattr(r, "slope_lnN", np.nan)):
            out.append(f"- {r.law}, eps = {r.eps:g}: fewer than two sizes, no trend")
            continue
        toward = r.slope_lnN * (1 - r.ratio[-1]) > 0
        sig = abs(r.slope_lnN) > 2 * r.slope_lnN_se
        q_inf = getattr(r, "ratio_inf", np.nan)
        ext = (f"; extrapolated ratio_inf = {q_inf:.3f} +- {r.ratio_inf_se:.3f} "
               f"({r.z_from_1:+.1f} SE from 1)" if np.isfinite(q_inf) else "")
        if sig and not toward:
            word = "drifts away from max entropy as N grows"
        elif np.isfinite(q_inf) and abs(r.z_from_1) < 2:
            word = "approaches max entropy"
        elif sig:
            word = "moves towards max entropy" + (
                ", but its extrapolated limit is not 1" if np.isfinite(q_inf) else "")
        else:
            word = "no significant trend"
        out.append(f"- {r.law}, eps = {r.eps:g}: ratio {r.ratio[0]:.3f} (N = {r.N[0]}) -> "
                   f"{r.ratio[-1]:.3f} (N = {r.N[-1]}), slope d ratio / d ln N = "
                   f"{r.slope_lnN:+.3f} +- {r.slope_lnN_se:.3f}{ext}: **{word}**")
    return out


def _self_coupled(args, eps: np.ndarray) -> pd.DataFrame:
    """Fig. 5's self-coupled sets: max slack (LP, three samples), max entropy (two)."""
    from ensembles import run_ensemble
    from ensembles.disorder.tasks import self_coupled_max_entropy
    from polycone import LPError, MaxSlackLP, self_coupled_fiber, threshold
    from polycone.seeds import network_seed, sample_seed

    rows = []
    for s in range(3):
        net = self_coupled_fiber(args.sc_N, seed=network_seed(sample_seed(args.seed, s)))
        lam_c, lp = threshold(net).lam, MaxSlackLP(net)
        for e in eps:
            try:
                value, note = lp.solve((1 + e) * lam_c, warm=False).order_parameter, ""
            except LPError as exc:  # an answer that fails the independent check is no point
                value, note = np.nan, str(exc)[:160]
            rows.append({"scenario": "max_slack", "sample": s, "eps": float(e),
                         "order_parameter": value, "order_parameter_se": 0.0, "note": note})
    for e in args.sc_me_eps:
        p = {"N": args.sc_N, "eps": e, "target": 1e-2, "budget": args.me_seconds,
             "threads": 1}
        df = run_ensemble(self_coupled_max_entropy, p, 2, args.seed, workers=args.workers,
                          path=args.out / "samples" / f"sc_{point_key(p)}.jsonl",
                          desc=f"self-coupled max entropy eps={e:g}")
        for r in df.itertuples():
            rows.append({"scenario": "max_entropy", "sample": r.sample, "eps": e,
                         "order_parameter": r.order_parameter,
                         "order_parameter_se": r.order_parameter_se, "note": ""})
    return pd.DataFrame(rows)


def _figure(sc: pd.DataFrame, summary: pd.DataFrame, laws: list[str], path: Path) -> None:
    from polycone.theory import Lambda_c, eq3_max_slack, max_slack_curve, stretch_slip_curve

    fig, axes = figure(2, (14, 5.5))
    ax = axes[0]
    lo, hi = (sc.eps.min(), sc.eps.max()) if len(sc) else (summary.eps.min(), summary.eps.max())
    e = np.logspace(np.log10(lo), np.log10(hi), 60)
    ax.plot(e, max_slack_curve(e, p=8), "k-", lw=1.5, label="mean field, max slack")
    ax.plot(e, eq3_max_slack(e), "k--", lw=1, label="eq. (3)")
    ax.plot(e, stretch_slip_curve(e), "-.", color="grey", lw=1, label="stretch and slip")
    ax.plot(e, Lambda_c() * (1 + e), ":", color="grey", label=r"$\Lambda_c(1+\epsilon)$")
    for (scen, s), g in sc.groupby(["scenario", "sample"]):
        mk = "o" if scen == "max_slack" else "D"
        ax.plot(g.eps, g.order_parameter, mk, ms=3.5, mfc="none",
                color="C7" if scen == "max_slack" else "C3",
                label=f"self-coupled {scen.replace('_', ' ')}" if s == 0 else None)
    for i, (N, g) in enumerate(summary.groupby("N")):
        col = f"C{i}"
        for law, mk in zip(laws, ("s", "^", "v"), strict=False):
            ax.errorbar(g.eps, g[f"edges_{law}"], yerr=g[f"edges_{law}_se"], fmt=mk, ms=4,
                        color=col, capsize=2, label=f"yarn N={N}: edges ({law})")
        ax.errorbar(g.eps, g.max_entropy, yerr=g.max_entropy_se, fmt="*", ms=7, color=col,
                    mfc="none", label=f"yarn N={N}: max entropy")
    ax.set(xscale="log", yscale="log", xlabel=r"$\epsilon$ (own threshold)",
           ylabel=r"$N\langle S\rangle/\langle T\rangle$", title="Fig. 5, combined")
    ax.legend(fontsize=6, ncol=2)
    ax = axes[1]
    for j, law in enumerate(laws):
        for i, (eps, g) in enumerate(summary.groupby("eps")):
            g = g[np.isfinite(g[f"ratio_{law}"])]  # no max entropy yet: no ratio
            if g.empty:
                continue
            ax.errorbar(g.N * (1 + 0.03 * j), g[f"ratio_{law}"], yerr=g[f"ratio_{law}_se"],
                        marker="os^"[j % 3], color=f"C{i}", capsize=2, ls="-" if j == 0 else ":",
                        label=f"eps={eps:g} ({law})")
    ax.axhline(1, color="k", lw=0.8)
    ax.set(xscale="log" if ax.lines[1:] else "linear", xlabel="N (yarn fibre length)",
           ylabel="edges / max entropy",
           title="the claim: ratio -> 1 as N grows?")
    if ax.lines[1:]:  # no ratio without max entropy (an edges-only run)
        ax.legend(fontsize=6, ncol=2)
    save(fig, path)


def _args(argv):
    ap = parser("yarn_slack", __doc__)
    ap.add_argument("--quick", action="store_true", help="small sizes, few samples (< 1 min)")
    ap.add_argument("--N", type=integer(4), nargs="+", help="yarn fibre lengths")
    ap.add_argument("--samples", type=integer(2), nargs="+",
                    help="disorder samples per N: one value or one per --N (16; quick 3)")
    ap.add_argument("--eps", type=real(0, open_min=True), nargs="+",
                    help="epsilon grid, own threshold (default 1e-2..1e2, 2 a decade)")
    ap.add_argument("--edges", type=integer(2), help="verified edges per law (100; quick 20)")
    ap.add_argument("--laws", nargs="+", choices=LAWS, default=list(LAWS))
    ap.add_argument("--me-seconds", type=real(0, open_min=True),
                    help="max-entropy sampling budget per point (30 s; quick 1 s)")
    ap.add_argument("--me-target", type=real(0, open_min=True), default=1e-2,
                    help="max-entropy relative MCSE target")
    ap.add_argument("--omega", type=real(0, open_min=True), default=0.5,
                    help="correction exponent of the ratio's trend in N")
    ap.add_argument("--sc-N", type=integer(4, even=True), help="self-coupled N (2000; quick 300)")
    ap.add_argument("--sc-me-eps", type=real(0, open_min=True), nargs="+",
                    help="eps of the self-coupled max-entropy points")
    ap.add_argument("--long", action="store_true",
                    help="the long-yarn grid: N = 256 512 (unless --N), 16 samples, the 9 eps, "
                         "parts in separate files")
    ap.add_argument("--parts", nargs="+", choices=PARTS, default=None,
                    help="run only these parts, each in its own resumable file (edges: edges "
                         "and max slack; me: max entropy); a part not run is read back "
                         "from its file if there")
    ap.add_argument("--no-self-coupled", dest="self_coupled", action="store_false",
                    help="leave Fig. 5's self-coupled sets out")
    ap.add_argument("--m", type=integer(2, even=True), default=6)
    ap.add_argument("--r", type=integer(1), default=2)
    ap.add_argument("--workers", type=integer(1), default=None, help="processes")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address")
    a = ap.parse_args(argv)
    if a.long and a.quick:
        ap.error("argument --long: not with --quick")
    if a.long and a.N is None:
        a.N = list(LONG_N)
    a = by_mode(a, MODES)
    a.split = a.long or a.parts is not None
    a.parts = a.parts or list(PARTS)
    if len(a.samples) == 1:
        a.samples = a.samples * len(a.N)
    if len(a.samples) != len(a.N):
        ap.error(f"argument --samples: give one value or {len(a.N)} (one per --N)")
    return a


def _point(args, run_ensemble, N: int, n_samples: int, eps: float) -> pd.DataFrame:
    """One ``(N, eps)`` point: both parts in one record each (``--parts`` both, the
    default) or each part in its own resumable file, merged by sample (a part not run
    now is read back if its file is there)."""
    base = {"N": N, "m": args.m, "r": args.r, "sigma": 0.0, "eps": eps}
    own = {"edges": {"n_edges": args.edges, "laws": ",".join(args.laws)},
           "me": {"me_seconds": args.me_seconds, "me_target": args.me_target}}

    def run(p: dict, what: str) -> pd.DataFrame:
        return run_ensemble(yarn_point, p, n_samples, args.seed,
                            path=args.out / "samples" / f"{point_key(p)}.jsonl",
                            workers=args.workers, scheduler=args.scheduler,
                            desc=f"yarn N={N} eps={eps:g}{what}")

    if not args.split:
        return run({**base, **own["edges"], **own["me"]}, "")
    parts = {}
    for part in PARTS:
        p = {**base, **own[part], "part": part}
        if part in args.parts:
            parts[part] = run(p, f" ({part})")
        elif (args.out / "samples" / f"{point_key(p)}.jsonl").is_file():
            from ensembles import read_results

            parts[part] = read_results(args.out / "samples" / f"{point_key(p)}.jsonl")[1]
    df = parts.get("edges")
    me = parts.get("me")
    if df is None:
        return me
    if me is not None:
        keep = ["sample", *[c for c in ME_COLUMNS if c in me.columns]]
        df = df.merge(me[keep], on="sample", how="left")
    return df


def main(argv: list[str] | None = None) -> None:
    """Run the study (see the module docstring)."""
    args = _args(argv)
    t0 = time.perf_counter()
    from ensembles import run_ensemble

    (args.out / "samples").mkdir(parents=True, exist_ok=True)
    tables = []
    for N, n_samples in zip(args.N, args.samples, strict=True):
        for eps in args.eps:
            tables.append(_point(args, run_ensemble, N, n_samples, float(eps)))
    df = pd.concat(tables, ignore_index=True)
    summary = summarize(df, args.laws)
    ans = answer(summary, args.laws, args.omega)
    eps_sc = np.logspace(np.log10(min(args.eps)) - 1, np.log10(max(args.eps)) + 1, 13)
    sc = (_self_coupled(args, eps_sc) if args.self_coupled else
          pd.DataFrame(columns=["scenario", "sample", "eps", "order_parameter",
                                "order_parameter_se", "note"]))
    df.to_parquet(args.out / "yarn.parquet", index=False)
    summary.to_parquet(args.out / "summary.parquet", index=False)
    ans.to_parquet(args.out / "ratio.parquet", index=False)
    sc.to_parquet(args.out / "self_coupled.parquet", index=False)
    _figure(sc, summary, args.laws, args.out / "fig5.png")
    with pd.option_context("display.width", 250, "display.precision", 4,
                           "display.max_columns", 40):
        cols = ["N", "eps", "n_samples", "n_max_entropy", "n_converged", "rhat_max", "max_entropy",
                "max_entropy_se", "max_slack"] + [c for law in args.laws for c in (
                    f"edges_{law}", f"ratio_{law}", f"ratio_{law}_se")]
        print(summary[cols].to_string(index=False))
        print("\n".join(verdict(ans)))
    print(f"wrote {args.out} in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
