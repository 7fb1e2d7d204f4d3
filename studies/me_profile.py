"""Study: the max-entropy mean tension profile ``T(s)`` against the scenarios.

For the self-coupled fiber (default ``N = 2000``) and the baseline yarn (default
``N = 64``, ``m = 6``, ``r = 2``), at each ``--eps`` (``lam = (1 + eps) lam_c``,
``lam_c`` the sample's own threshold), the uniform law on ``cone ∩ {<T> = 1}`` is
sampled by :class:`ensembles.MaxEntropySampler` (4 chains, ``--seconds`` of sampling
for the fiber, ``--yarn-seconds`` for the yarn) and the mean tension profile is
compared with

* ``critical``: the mean-field critical profile :func:`polycone.theory.critical_profile`;
* ``stretch_slip``: :func:`polycone.theory.stretch_slip_profile` at the core half-width
  ``w`` of the same ``eps`` (``scenario_table("stretch_slip", eps)["w"]``). The theory is
  parametrized by the *relative* distance ``eps = Lambda / Lambda_c - 1`` to its own
  threshold, and the sample's ``eps`` is relative to the sample's own ``lam_c``, so the
  two are matched at equal relative distance and no ``Lambda_c`` of the sample enters
  (``eps_abs = N lam / (2 Lambda_c^MF) - 1``, the other possible matching, is recorded);
* ``max_slack``: the LP max-slack state of the same sample at the same ``lam``
  (:func:`polycone.max_slack`; left out above ``--max-slack-max-N``, where the LP's cost
  grows as ~N^2.8 on the self-coupled fibre);
* ``own_critical``: the sample's own critical state, the certificate of its threshold
  (for the self-coupled fibre its Perron vector, :mod:`polycone.perron`; for a yarn the
  LP's certified state at ``lam_c``). Near the threshold every scenario falls onto the
  sample's own critical state, so a comparison with the mean-field curves alone would
  favour the scenario that stays closest to it (max slack); this one does not.

Position and normalization as in ``studies/profile.py``: element ``e = 0..N`` of a
fiber sits at ``s = (e + 1/2) / (N + 1)``; the profile is the mean over fibers, and
every curve is divided by its mean over the ``N + 1`` points (unit mean) before the rms
distance ``sqrt(mean_e (T_ME - T_scenario)^2)`` is taken on that grid. The max-entropy
profile's band is its MCSE per point (a function of ``T`` given to
:meth:`~ensembles.MaxEntropySampler.observable`, so MCSE, ESS and R-hat are per point
of the fiber-mean profile). ``noise_rms`` (the rms of the MCSE) says how far from
zero a distance can be by sampling error alone.

Every case goes through :func:`ensembles.run_ensemble` (``--samples`` per case, default
one: the issue asks for one sample per case; seeds by key from ``--seed``, one resumable
file per case under ``--out/runs``). With several samples the profiles are averaged and
the MCSE combined as ``sqrt(sum MCSE^2) / n``.

Outputs in ``--out`` (default ``results/me_profile``): ``distances.parquet`` and
``distances.json`` (one row per case: the three rms distances, ``closest``,
``noise_rms``, the profile's worst R-hat and least ESS, ``order_parameter`` with its
MCSE, ``seconds``), ``profile.parquet`` (one row per case and ``e``),
``element_tension.parquet`` (the distribution of ``T_e / <T>`` over the elements not
forced to zero, as densities on bins of width 1/8 on ``[0, 8]``: max entropy with its
MCSE, and ``beyond`` its fraction above 8; max slack, whose exact zeros, a finite
fraction ``max_slack_zero``, are counted apart as in Fig. 4's inset),
and ``me_profile_<model>.png`` (one panel per eps, and the distributions).

Run as ``python -m studies me_profile [--quick]``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from studies._common import (
    Modes,
    by_mode,
    check_builder,
    figure,
    integer,
    parser,
    real,
    report,
    save,
    save_table,
)

__all__ = ["MODES", "SCENARIOS", "case_task", "closest", "main", "rms_distance", "unit_mean"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "N": (200, 2000, "self-coupled N"),
    "yarn_N": (16, 64, "yarn N"),
    "eps": ([0.1, 1.0], [0.01, 0.1, 1.0], "epsilons"),
    "seconds": (4.0, 45.0, "sampling seconds per fibre case"),
    "yarn_seconds": (4.0, 120.0, "sampling seconds per yarn case"),
}

SCENARIOS = ("critical", "own_critical", "stretch_slip", "max_slack")
#: bin edges of the element-tension distribution (T_e / <T>)
EDGES = np.linspace(0.0, 8.0, 65)


def unit_mean(y: np.ndarray) -> np.ndarray:
    """``y`` divided by its mean over the points (the profile normalization)."""
    y = np.asarray(y, float)
    return y / y.mean()


def rms_distance(a: np.ndarray, b: np.ndarray) -> float:
    """``sqrt(mean((a - b)^2))`` of two curves on the same grid (same shape, finite)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape or a.size == 0:
        raise ValueError(f"rms_distance: curves must have one non-empty shape, got "
                         f"{a.shape} and {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("rms_distance: curves must be finite")
    return float(np.sqrt(np.mean((a - b) ** 2)))


def closest(distances: dict[str, float]) -> str:
    """The scenario at the least distance."""
    return min(distances, key=distances.__getitem__)


def _network(params: dict, seed):
    from polycone import self_coupled_fiber, yarn

    if params["model"] == "yarn":
        return yarn(params["N"], params["m"], params["r"], seed=seed)
    return self_coupled_fiber(params["N"], seed=seed)


def case_task(params: dict, seed: np.random.SeedSequence) -> dict:
    """One sample of one case for :func:`ensembles.run_ensemble`.

    ``params``: ``model`` (``yarn`` or ``self_coupled``), ``N`` (and ``m``, ``r``),
    ``eps``, ``budget`` (sampling seconds), ``n_chains``, ``keep_every``. The network
    uses the child ``(0,)`` of ``seed``, the chains ``(1,)``. Vectors (fiber-mean
    profiles, histograms) come back as JSON strings.
    """
    from ensembles import MaxEntropySampler
    from polycone import max_slack, theory, threshold
    from polycone.seeds import child_seed, network_seed

    t0 = time.perf_counter()
    net = _network(params, network_seed(seed))
    N, eps = params["N"], params["eps"]
    th = threshold(net, rtol=min(1e-6, 1e-3 * eps))
    if th.status != "locked":
        return {"status": f"threshold: {th.status}"}
    lam = (1 + eps) * th.lam
    nf, ne = net.n_fibers, N + 1
    if params.get("max_slack", True):
        ms = max_slack(net, lam)
        T_ms, ms_slack = ms.T / ms.T.mean(), float(ms.order_parameter)
    else:  # past the LP's reach (long fibres): the curve is left out
        T_ms, ms_slack = np.full(net.n_elements, np.nan), float("nan")
    smp = MaxEntropySampler(net, lam, params["n_chains"], seed=child_seed(seed, 1),
                            keep_every=params["keep_every"])
    if smp.poly.n_elements != nf * ne:
        raise ValueError(f"case_task: fibers of unequal length ({smp.poly.n_elements} "
                         f"elements, {nf} fibers of N = {N})")
    smp.run(seconds=params["budget"])

    def fiber_mean(T):  # (n, n_elements) -> (n, N + 1): the profile T(s)
        return T.reshape(len(T), nf, ne).mean(axis=1)

    prof = smp.observable(fiber_mean)
    hist = smp.observable("element_tension", bins=EDGES)
    prof_mcse, hist_mcse = _mcse_of_zero(prof), _mcse_of_zero(hist)
    live = ~smp.poly.zero
    # max slack puts a finite fraction of elements at exactly 0 (reported apart, as in
    # Fig. 4's inset); the histogram counts the others, as fractions of all live elements
    pos = T_ms[live] > 1e-9
    h_ms = (np.histogram(T_ms[live][pos], EDGES)[0] / live.sum() if np.isfinite(ms_slack)
            else np.full(EDGES.size - 1, np.nan))
    op, res = smp.observable(), smp.result()
    return {"status": "ok", "lam": lam, "lam_c": th.lam, "n_fibers": nf,
            "eps_abs": net.N_mean * lam / (2 * theory.Lambda_c()) - 1,
            "order_parameter": float(op.mean), "order_parameter_se": float(op.mcse),
            "ess": float(op.ess), "rhat": float(op.rhat), "n_draws": smp.n_draws,
            "max_slack_order_parameter": ms_slack,
            "kernel": res.kernel, "profile": _js(prof.mean), "profile_mcse": _js(prof_mcse),
            "profile_rhat": float(np.nanmax(prof.rhat)),
            "profile_ess": float(np.nanmin(np.where(prof.mcse > 0, prof.ess, np.inf))),
            "max_slack_profile": _js(T_ms.reshape(nf, ne).mean(axis=0)),
            "own_critical_profile": _js((th.T / th.T.mean()).reshape(nf, ne).mean(axis=0)),
            "hist_me": _js(hist.mean), "hist_mcse": _js(hist_mcse), "hist_max_slack": _js(h_ms),
            "max_slack_zero": float(np.mean(~pos)) if np.isfinite(ms_slack) else float("nan"),
            "beyond": float(1 - np.sum(hist.mean)),
            "seconds": time.perf_counter() - t0}


def _mcse_of_zero(obs) -> np.ndarray:
    """The observable's MCSE, with 0 where its mean is exactly 0: the values are >= 0, so
    it is 0 in every draw (an end held at T = 0, an empty bin), where the diagnostics
    give no MCSE (NaN)."""
    return np.where(np.isnan(obs.mcse) & (obs.mean == 0), 0.0, obs.mcse)


def _js(a) -> str:
    return json.dumps(np.asarray(a, float).tolist())


def _arr(col: pd.Series) -> np.ndarray:
    return np.array([json.loads(v) for v in col], float)


def _case(rows: pd.DataFrame, params: dict) -> tuple[dict, pd.DataFrame, pd.DataFrame]:
    """One case's distance row, profile table and distribution table from its samples."""
    from polycone.theory import critical_profile, scenario_table, stretch_slip_profile

    ok = rows[rows.status == "ok"]
    if ok.empty:
        raise RuntimeError(f"me_profile: no sample of {params} could be sampled: "
                           f"{rows.status.unique().tolist()}")
    n, N, eps = len(ok), params["N"], params["eps"]
    e = np.arange(N + 1)
    s = (e + 0.5) / (N + 1)
    me = _arr(ok.profile).mean(axis=0)
    mcse = np.sqrt((_arr(ok.profile_mcse) ** 2).sum(axis=0)) / n
    norm = me.mean()
    me, mcse = me / norm, mcse / norm
    w = float(scenario_table("stretch_slip", eps)["w"])
    curves = {"critical": unit_mean(critical_profile(s)),
              "own_critical": unit_mean(_arr(ok.own_critical_profile).mean(axis=0)),
              "stretch_slip": unit_mean(stretch_slip_profile(s, w)),
              "max_slack": unit_mean(_arr(ok.max_slack_profile).mean(axis=0))}
    dist = {k: rms_distance(me, c) if np.all(np.isfinite(c)) else float("nan")
            for k, c in curves.items()}
    label = {"model": params["model"], "N": N, "eps": eps}
    row = {**label, "n_samples": n, **{f"rms_{k}": v for k, v in dist.items()},
           "closest": closest({k: v for k, v in dist.items() if np.isfinite(v)}),
           "noise_rms": float(np.sqrt(np.mean(mcse ** 2))),
           "stretch_slip_w": w, "eps_abs": float(ok.eps_abs.mean()),
           "lam": float(ok.lam.mean()), "lam_c": float(ok.lam_c.mean()),
           "order_parameter": float(ok.order_parameter.mean()),
           "order_parameter_se": float(np.sqrt((ok.order_parameter_se ** 2).sum()) / n),
           "max_slack_order_parameter": float(ok.max_slack_order_parameter.mean()),
           "profile_rhat": float(ok.profile_rhat.max()),
           "profile_ess": float(ok.profile_ess.min()), "ess": float(ok.ess.min()),
           "rhat": float(ok.rhat.max()), "n_draws": int(ok.n_draws.min()),
           "seconds": float(ok.seconds.sum())}
    prof = pd.DataFrame({**label, "e": e, "s": s, "T_mean": me, "T_se": mcse,
                         **{f"T_{k}": c for k, c in curves.items()}})
    width = np.diff(EDGES)
    hist = pd.DataFrame({**label, "lo": EDGES[:-1], "hi": EDGES[1:],
                         "density": _arr(ok.hist_me).mean(axis=0) / width,
                         "density_se": np.sqrt((_arr(ok.hist_mcse) ** 2).sum(axis=0))
                         / n / width,
                         "density_max_slack": _arr(ok.hist_max_slack).mean(axis=0) / width,
                         "max_slack_zero": float(ok.max_slack_zero.mean()),
                         "beyond": float(ok.beyond.mean())})
    return row, prof, hist


def _figure(model: str, dist: pd.DataFrame, prof: pd.DataFrame, hist: pd.DataFrame,
            path: Path) -> None:
    cases = dist[dist.model == model]
    fig, axes = figure(len(cases) + 1, (4.2 * (len(cases) + 1), 4.2))
    for ax, r in zip(axes, cases.itertuples(), strict=False):
        p = prof[(prof.model == model) & (prof.eps == r.eps)]
        ax.fill_between(p.s, p.T_mean - 2 * p.T_se, p.T_mean + 2 * p.T_se, color="C0",
                        alpha=0.3, lw=0)
        ax.plot(p.s, p.T_mean, "C0-", lw=1, label="max entropy (band: 2 MCSE)")
        for k, style in zip(SCENARIOS, ("k-", "C2-.", "k--", "C3-"), strict=True):
            ax.plot(p.s, p[f"T_{k}"], style, lw=0.9 if k == "max_slack" else 1.2,
                    alpha=0.7 if k == "max_slack" else 1,
                    label=f"{k.replace('_', ' ')} (rms {getattr(r, f'rms_{k}'):.3f})")
        ax.set(xlabel="s", ylabel="T / (mean over s)",
               title=f"{model} N={r.N}, eps={r.eps:g}\nclosest: {r.closest}")
        ax.legend(fontsize=7)
    ax = axes[-1]
    for i, r in enumerate(cases.itertuples()):
        h = hist[(hist.model == model) & (hist.eps == r.eps)]
        x = 0.5 * (h.lo + h.hi)
        ax.errorbar(x, h.density, yerr=h.density_se, color=f"C{i}", lw=1,
                    label=f"max entropy, eps={r.eps:g}")
        ax.step(x, h.density_max_slack.where(h.density_max_slack > 0), where="mid",
                color=f"C{i}", ls="--", lw=1,
                label=f"max slack ({h.max_slack_zero.iloc[0]:.0%} at 0)")
    sub = hist[hist.model == model]
    hit = sub[(sub.density > 0) | (sub.density_max_slack > 0)]
    top = np.nanmax([sub.density.max(), sub.density_max_slack.max()])
    ax.set_yscale("log")
    ax.set_xlim(0, 1.05 * hit.hi.max())
    ax.set_ylim(1e-4 * top, 2 * top)
    ax.set(xlabel=r"element tension $T_e/\langle T\rangle$", ylabel="density",
           title="element tensions (max slack: zeros apart)")
    ax.legend(fontsize=7)
    save(fig, path)


def _parser():
    """The study's flags (every one typed: a bad value is one argparse error)."""
    ap = parser("me_profile", __doc__)
    ap.add_argument("--quick", action="store_true",
                    help="fiber N = 200, yarn N = 16, eps 0.1 and 1, 4 s each")
    ap.add_argument("--N", type=integer(2, even=True), default=None,
                    help="self-coupled fiber contacts (default 2000; quick 200)")
    ap.add_argument("--yarn-N", type=integer(2), default=None, help="default 64; quick 16")
    ap.add_argument("--eps", type=real(0, open_min=True), nargs="+", default=None,
                    help="lam = (1 + eps) lam_c (default 0.01 0.1 1; quick 0.1 1)")
    ap.add_argument("--seconds", type=real(0, open_min=True), default=None,
                    help="sampling seconds per fiber case (default 45; quick 4)")
    ap.add_argument("--yarn-seconds", type=real(0, open_min=True), default=None,
                    help="sampling seconds per yarn case (default 120; quick 4)")
    ap.add_argument("--samples", type=integer(1), default=1, help="samples per case")
    ap.add_argument("--max-slack-max-N", type=integer(2), default=5000,
                    help="leave the max-slack LP curve out above this fibre length (the "
                         "LP costs ~N^2.8 on the self-coupled fibre; default 5000)")
    ap.add_argument("--chains", type=integer(2), default=4)
    ap.add_argument("--keep-every", type=integer(1), default=10,
                    help="keep the tensions of every k-th draw (memory)")
    ap.add_argument("--models", choices=("self_coupled", "yarn"), nargs="+",
                    default=["self_coupled", "yarn"])
    return ap


def main(argv: list[str] | None = None) -> None:
    """Run the study (see the module docstring)."""
    from ensembles import run_ensemble
    from polycone import self_coupled_fiber, yarn

    ap = _parser()
    args = by_mode(ap.parse_args(argv), MODES)
    sizes = {"self_coupled": args.N, "yarn": args.yarn_N}
    check_builder(ap, self_coupled_fiber, {"N": "--N"}, N=sizes["self_coupled"])
    check_builder(ap, yarn, {"N": "--yarn-N"}, N=sizes["yarn"], m=6, r=2)
    budget = {"self_coupled": args.seconds, "yarn": args.yarn_seconds}
    eps_list = args.eps
    t0 = time.perf_counter()
    (args.out / "runs").mkdir(parents=True, exist_ok=True)
    rows, profs, hists = [], [], []
    for model in args.models:
        for eps in eps_list:
            params = {"model": model, "N": sizes[model], "m": 6, "r": 2, "eps": eps,
                      "budget": budget[model], "n_chains": args.chains,
                      "keep_every": args.keep_every,
                      "max_slack": bool(sizes[model] <= args.max_slack_max_N)}
            tag = f"{model}_N{sizes[model]}_eps{eps:g}"
            t = run_ensemble(case_task, params, args.samples, args.seed,
                             path=args.out / "runs" / f"{tag}.jsonl", workers=1, desc=tag)
            row, prof, hist = _case(t, params)
            row["seed"] = args.seed
            rows.append(row)
            profs.append(prof)
            hists.append(hist)
            print(f"{tag}: rms to critical {row['rms_critical']:.4f}, own critical "
                  f"{row['rms_own_critical']:.4f}, stretch-slip "
                  f"{row['rms_stretch_slip']:.4f}, max slack {row['rms_max_slack']:.4f} "
                  f"(noise {row['noise_rms']:.2g}; profile R-hat <= {row['profile_rhat']:.3f})"
                  f" -> {row['closest']}", flush=True)
    dist = pd.DataFrame(rows)
    prof, hist = pd.concat(profs, ignore_index=True), pd.concat(hists, ignore_index=True)
    save_table(dist, args.out / "distances.parquet")
    (args.out / "distances.json").write_text(dist.to_json(orient="records", indent=1))
    save_table(prof, args.out / "profile.parquet")
    save_table(hist, args.out / "element_tension.parquet")
    for model in args.models:
        _figure(model, dist, prof, hist, args.out / f"me_profile_{model}.png")
    cols = ["model", "N", "eps", "rms_critical", "rms_own_critical", "rms_stretch_slip",
            "rms_max_slack",
            "closest", "noise_rms", "profile_rhat", "profile_ess", "order_parameter",
            "order_parameter_se", "max_slack_order_parameter", "seconds"]
    with pd.option_context("display.width", 200, "display.precision", 4):
        print(dist[cols].to_string(index=False))
    report(args.out, t0)


if __name__ == "__main__":
    main()
