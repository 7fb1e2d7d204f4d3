"""The main job: the paper's studies, with a short markdown report.

``python -m studies paper [--quick] [--only NAME,...] [--out DIR] [--workers K]`` runs
each part into ``DIR/NAME`` (default ``results/paper``), K parts side by side (default:
one per core), each part on one core; every part is resumable (rerun the same command
after an interruption) and computes only what its own outputs need. The report
``DIR/report.md`` sets each number beside the paper's, with its error, what the quick
mode gives up against the full one, and the seconds the part took; its header gives
the date, the code version and the command. With K > 1 each part's printout goes to
``DIR/logs/NAME.log``.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import math
import os
import shlex
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from datetime import UTC, datetime
from multiprocessing import get_all_start_methods, get_context
from pathlib import Path

import pandas as pd

from studies import _common
from studies._common import SEED, gives_up, integer, parser

__all__ = ["PARTS", "code_version", "main", "report_lines"]

#: part name -> (study module, extra arguments, what it reproduces); an argument
#: ``{out}`` is the paper job's output folder, so a part can read earlier parts
PARTS: dict[str, tuple[str, list[str], str]] = {
    "theory": ("theory", [], "mean-field theory: Lambda_c, critical profile, Fig. 5 curves"),
    "threshold": ("threshold", [], "Fig. 3c: critical N⟨lambda⟩ against N"),
    "profile": ("profile", [], "Fig. 4: mean tension along a fiber just above threshold"),
    "slack": ("slack", [], "Fig. 5, LP scenarios: max slack and random edges vs epsilon"),
    "max_entropy": ("max_entropy", [], "Fig. 5, max-entropy scenario by hit-and-run"),
    "fss": ("fss", ["--threshold", "{out}/threshold", "--slack", "{out}/slack",
                    "--max-entropy", "{out}/max_entropy"],
            "threshold extrapolation N -> infinity; beta for each scenario"),
    "error_time": ("error_time", ["--max-entropy", "{out}/max_entropy"],
                   "error against run time for every estimator"),
    "beta": ("beta", [], "beta as N -> infinity: local exponents, windows, collapse"),
    "me_profile": ("me_profile", [], "max-entropy tension profile T(s): closest scenario"),
    "yarn_slack": ("yarn_slack", [], "Fig. 5's yarn claim: edge averages against max entropy"),
    "long_fibre": ("long_fibre", [], "the long-fibre limit: Lambda_c and the critical profile "
                   "against the mean field to large N (Perron thresholds)"),
}

#: the order in which parts start when they run side by side: the longest first, and the
#: parts that ``fss`` reads early, so that the short ones fill in at the end (a part
#: starts once the parts it reads are done)
SCHEDULE = ("beta", "threshold", "max_entropy", "slack", "yarn_slack", "me_profile", "fss",
            "theory", "long_fibre", "error_time", "profile")
#: parts with a ``--workers`` flag: given ``--workers 1`` when parts run side by side,
#: so that each part takes one core (their results do not depend on it)
HAS_WORKERS = frozenset({"threshold", "fss", "beta", "yarn_slack", "long_fibre", "slack"})


def _threshold_lines(out: Path) -> list[str]:
    s = pd.read_parquet(out / "summary.parquet")
    base = s[(s.label == s.label.iloc[0]) & (s.N >= 30)]
    lines = ["| N | statistic | N⟨lambda⟩_c | error | samples | never lock | paper |",
             "|---|---|---|---|---|---|---|"]
    for r in base.itertuples():
        lines.append(f"| {r.N} | {r.statistic} | {r.N_lam_c:.3f} | {r.N_lam_c_se:.3f} | {r.n} | "
                     f"{r.never:.3f} | 7.3 +- 0.2 |")
        if r.statistic == "median":  # the locking probability's 1/2 crossing is the median
            lines.append(f"| {r.N} | 1/2 crossing of P(N lam) | {r.N_lam_c:.3f} | 95% "
                         f"[{r.N_lam_c_lo95:.3f}, {r.N_lam_c_hi95:.3f}] | {r.n} | "
                         f"{r.never:.3f} | 7.3 +- 0.2 |")
    return lines


def _theory_lines(out: Path) -> list[str]:
    s = json.loads((out / "summary.json").read_text())
    dep, limit = s["eq3_departure_epsilon"], s["eq3_over_exact_limit"]

    def at(level: str) -> str:
        # None: the gap rises monotonically to limit - 1 and never reaches the level
        e = dep[level]
        return f"at epsilon = {e:.3g}" if e is not None else "never"

    return [f"- x0 = {s['x0']:.12f} (paper 0.924); Lambda_c = {s['Lambda_c']:.12f} (paper "
            f"3.416); N lambda_c = {s['N_lambda_c']:.10f} (paper 6.83)",
            f"- eq. (3) departs from the exact max-slack curve by 1% {at('0.01')}, by 10% "
            f"{at('0.1')}: the ratio rises monotonically to 1/x0 = {limit:.5f} (a gap of "
            f"{100 * (limit - 1):.1f}%) as epsilon grows"]


def _profile_lines(out: Path) -> list[str]:
    p = pd.read_parquet(out / "profile.parquet")
    diff = (p.T_mean - p.mean_field).abs()
    return [f"- N = {p.N.iloc[0]}, {p.n_samples.iloc[0]} samples, state {p.state.iloc[0]}: "
            f"largest |T - mean field| = {diff.max():.3f} (both at unit mean), rms "
            f"{(diff ** 2).mean() ** 0.5:.3f}, largest standard error {p.T_se.max():.3f}"]


def _slack_lines(out: Path) -> list[str]:
    d = pd.read_parquet(out / "slack.parquet")
    ms = d[d.scenario == "max_slack"]
    lines = ["| epsilon (own Lambda_c) | max slack / exact mean field (per sample) | "
             "largest residual |", "|---|---|---|"]
    for eps, g in ms.groupby("eps"):
        ratios = ", ".join(f"{r:.3f}" for r in g.ratio_mf)
        lines.append(f"| {eps:.0e} | {ratios} | {g.max_residual.max():.1e} |")
    return lines


def _table1_lines() -> list[str]:
    from polycone.helix import table1

    t = table1()
    k, th = t["kappa_p10_p90"], t["Theta_corners"]
    return [f"- helix model (ply centerline of diameter d/2, pitch 3 lambda): yarn curvature "
            f"kappa = {k[0]:.2f}-{k[1]:.2f} /mm (10-90 percentiles; paper 1.7-2.5); fiber "
            f"turning angle Theta = kappa l = {th[0]:.0f}-{th[1]:.0f} rad over the ranges' "
            f"corners (paper 30-70), against the locking bound mu Theta >~ 7"]


def _fss_lines(out: Path) -> list[str]:
    ext = json.loads((out / "extrapolation.json").read_text())
    lines = []
    for key, ref in (("self_coupled", "Lambda_c = 3.416"), ("yarn", "N lambda_c = 6.83")):
        e = ext.get(key, {})
        if "limit" in e:
            lines.append(f"- {key}: median threshold extrapolated to N -> infinity "
                         f"(a + b N^-omega, omega = {e['omega']:.3f} from the width): "
                         f"{e['limit']:.3f} +- {e['limit_se']:.3f}, mean field {ref} "
                         f"(z = {e['z']:.2f}; sizes {e['sizes']})")
        elif e:
            lines.append(f"- {key}: {e.get('note')}")
    c = ext.get("max_slack_collapse")
    if c:
        lines.append(f"- collapse of max-slack curves (self-coupled N = {c['sizes']}, "
                     f"{c['samples']} samples each): N^a ⟨S⟩ vs eps N^b with a = {c['a']:.3f} +- "
                     f"{c['a_se']:.3f}, b = {c['b']:.3f} +- {c['b_se']:.3f} (beta = a/b = "
                     f"{c['beta_from_collapse']:.3f}); quality S = {c['S']:.1f} (1 = consistent "
                     f"with the errors)")
    w = ext.get("self_coupled_width")
    if w:
        lines.append(f"- width of the self-coupled threshold distribution ~ N^"
                     f"({w['exponent']:.3f} +- {w['exponent_se']:.3f}), nu = {w['nu']:.2f} +- "
                     f"{w['nu_se']:.2f}")
    b = pd.read_parquet(out / "exponents.parquet")
    lines += ["", "| scenario | fit window (epsilon) | beta | error | paper | data |",
              "|---|---|---|---|---|---|"]
    lines += [f"| {r.scenario} | {r.window} | {r.beta:.4f} | {r.beta_se:.2g} | {r.paper} | "
              f"{r.source} |" for r in b.itertuples()]
    return lines


def _error_time_lines(out: Path) -> list[str]:
    t = pd.read_parquet(out / "error_time.parquet").groupby("estimator").tail(1)
    return ["| estimator | n | seconds | error reached |", "|---|---|---|---|",
            *[f"| {r.estimator} | {r.n} | {r.seconds:.3g} | {r.error:.2g} |"
              for r in t.itertuples()]]


def _max_entropy_lines(out: Path) -> list[str]:
    p = pd.read_parquet(out / "points.parquet")
    ok = p[p.status == "ok"]
    lines = ["| sample | epsilon | N⟨S⟩/⟨T⟩ | MCSE | ESS | R-hat | seconds |",
             "|---|---|---|---|---|---|---|"]
    lines += [f"| {r.sample} | {r.eps:.3g} | {r.order_parameter:.5g} | "
              f"{r.order_parameter_se:.2g} | {r.ess:.0f} | {r.rhat:.4f} | {r.seconds:.1f} |"
              for r in ok.itertuples()]
    if len(ok) < len(p):
        lines.append(f"- {len(p) - len(ok)} point(s) could not be sampled: "
                     + "; ".join(p[p.status != "ok"].status.astype(str).unique()))
    return lines


def _beta_lines(out: Path) -> list[str]:
    s = json.loads((out / "beta.json").read_text())
    lines = ["| scenario | window (epsilon) | beta(N -> inf) | error | sizes | max-slack mean "
             "field on the window |", "|---|---|---|---|---|---|"]
    for sc in ("max_entropy", "max_slack"):
        for w in s.get(sc, {}).get("beta_inf", []):
            lines.append(f"| {sc} | {w['window']} | {w['beta_inf']:.3f} | "
                         f"{w['beta_inf_se']:.3f} | {w['sizes']} | "
                         f"{w['mean_field_max_slack']:.3f} |")
    for sc in ("max_entropy", "max_slack"):
        c = s.get(sc, {}).get("collapse")
        if c and "note" in c:
            lines.append(f"- {sc} collapse: {c['note']}")
        elif c:
            boot = c.get("b_boot_se", math.nan)
            err = (f"+- {boot:.3f} (bootstrap over disorder samples)" if boot == boot else
                   f"(curvature error {c['b_se']:.1g}, a lower bound: the points of one N "
                   f"share their samples)")
            lines.append(f"- {sc} collapse: beta/nu = {c['a']:.3f}, 1/nu = {c['b']:.3f} {err} "
                         f"(beta = {c['beta_from_collapse']:.3f}), quality S = {c['S']:.1f}")
    lines.append("- beta(N -> inf): the window exponent of each N extrapolated as "
                 "beta_inf + b N^-omega, omega = 1/nu of the collapse; errors are bootstraps "
                 "over disorder samples (quick mode: 2 samples, so indicative only)")
    return lines


def _long_fibre_lines(out: Path) -> list[str]:
    s = pd.read_parquet(out / "summary.parquet")
    f = json.loads((out / "long_fibre.json").read_text())
    lines = ["| N | samples | mean Lambda_c | median | width (IQR/1.349) | profile rms to "
             "mean field | noise of the average | seconds per threshold (median) |",
             "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r.N} | {r.n} | {r.mean:.5f} +- {r.mean_se:.5f} | {r.median:.5f} +- "
              f"{r.median_se:.5f} | {r.width:.4f} +- {r.width_se:.4f} | {r.rms:.4f} +- "
              f"{r.rms_se:.4f} | {r.noise_rms:.4f} | {r.seconds_median:.3f} |"
              for r in s.itertuples()]
    for k in ("mean", "median"):
        if k in f:
            e = f[k]
            lines.append(f"- {k}: Lambda_c(N -> inf) = {e['a']:.5f} +- {e['a_se']:.5f} "
                         f"(omega = {e['omega']:.3f} from the widths, its error included; "
                         f"{e['z_mean_field']:+.2f} SE from 4 x0^2 = "
                         f"{f['Lambda_c_mean_field']:.6f})")
    if f.get("answer"):
        lines.append(f"- **Answer:** {f['answer']}")
    return lines


def _me_profile_lines(out: Path) -> list[str]:
    d = pd.read_parquet(out / "distances.parquet")
    lines = ["| model | N | epsilon (own lam_c) | rms to critical | to own critical state | "
             "to stretch-slip | to max slack (LP) | closest | MCSE noise (rms) | profile "
             "R-hat max | samples |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r.model} | {r.N} | {r.eps:g} | {r.rms_critical:.4f} | "
              f"{r.rms_own_critical:.4f} | "
              f"{r.rms_stretch_slip:.4f} | {r.rms_max_slack:.4f} | **{r.closest}** | "
              f"{r.noise_rms:.2g} | {r.profile_rhat:.3f} | {r.n_samples} |"
              for r in d.itertuples()]
    lines.append("- rms over s = (e + 1/2)/(N + 1) of the unit-mean fiber-mean profiles; "
                 "stretch and slip at the same relative epsilon")
    return lines


def _yarn_slack_lines(out: Path) -> list[str]:
    from studies.yarn_slack import verdict

    s = pd.read_parquet(out / "summary.parquet")
    laws = [c[len("ratio_"):] for c in s.columns if c.startswith("ratio_")
            and not c.endswith("_se")]
    lines = ["| N | epsilon | samples (converged) | max entropy | max slack | "
             + " | ".join(f"edges {law} / max entropy" for law in laws) + " |",
             "|---|---|---|---|---|" + "---|" * len(laws)]
    lines += [f"| {r.N} | {r.eps:g} | {r.n_samples} ({r.n_converged}) | "
              f"{r.max_entropy:.3f} +- {r.max_entropy_se:.3f} | {r.max_slack:.3f} | "
              + " | ".join(f"{getattr(r, f'ratio_{law}'):.3f} +- "
                           f"{getattr(r, f'ratio_{law}_se'):.3f}" for law in laws) + " |"
              for r in s.itertuples()]
    return lines + ["", *verdict(pd.read_parquet(out / "ratio.parquet"))]


REPORTERS = {"error_time": _error_time_lines, "max_entropy": _max_entropy_lines, "fss": _fss_lines,
             "threshold": _threshold_lines, "theory": _theory_lines,
             "profile": _profile_lines, "slack": _slack_lines, "beta": _beta_lines,
             "me_profile": _me_profile_lines, "yarn_slack": _yarn_slack_lines,
             "long_fibre": _long_fibre_lines}


def _scaled(what: str, err: float, n: int, full: int) -> str:
    """``what``'s error from ``n`` samples, and what ``full`` samples would give by
    1/sqrt(samples)."""
    return (f"{what}: +- {err:.3g} from {n} samples; with the full mode's {full}: about "
            f"+- {err * (n / full) ** 0.5:.2g} (1/sqrt(samples))")


def _reached_threshold(out: Path, modes) -> str:
    s = pd.read_parquet(out / "summary.parquet")
    med = s[(s.label == s.label.iloc[0]) & (s.statistic == "median")].sort_values("N").iloc[-1]
    full = modes["samples" if med.N <= 64 else "samples_large"][1]
    return _scaled(f"median N⟨lambda⟩_c at N = {med.N}", med.N_lam_c_se, med.n, full)


def _reached_profile(out: Path, modes) -> str:
    p = pd.read_parquet(out / "profile.parquet")
    return _scaled("largest standard error of T(s)", p.T_se.max(), p.n_samples.iloc[0],
                   modes["samples"][1])


def _reached_fss(out: Path, modes) -> str:
    e = json.loads((out / "extrapolation.json").read_text()).get("self_coupled", {})
    n = int(pd.read_parquet(out / "fss.parquet").n.min())
    return (_scaled("self-coupled Lambda_c(N -> inf)", e["limit_se"], n, modes["samples"][1])
            if "limit_se" in e else "no extrapolation: too few sizes")


def _reached_long_fibre(out: Path, modes) -> str:
    r = pd.read_parquet(out / "summary.parquet").sort_values("N").iloc[-1]
    full = modes["samples"][1][-1]
    return _scaled(f"mean Lambda_c at N = {int(r.N)}", r.mean_se, int(r.n), full)


def _reached_yarn_slack(out: Path, modes) -> str:
    s = pd.read_parquet(out / "summary.parquet")
    r = s[s.N == s.N.max()]
    cols = [c for c in s.columns if c.startswith("ratio_") and c.endswith("_se")]
    return _scaled(f"edge / max-entropy ratio at N = {r.N.iloc[0]} (largest)",
                   float(r[cols].max().max()), int(r.n_samples.min()), modes["samples"][1][0])


def _reached_beta(out: Path, modes) -> str:
    s = json.loads((out / "beta.json").read_text())
    me = s.get("max_entropy", {})
    lims = me.get("beta_inf", [])
    if not lims:
        return "no max-entropy beta(N -> inf): too few sizes"
    n = min(me["samples_per_N"].values())
    return _scaled(f"max-entropy beta(N -> inf) at N <= {max(s['settings']['sizes'])} (the "
                   "largest over the windows, before the full mode's larger N)",
                   max(w["beta_inf_se"] for w in lims), n, modes["samples"][1])


def _reached_chains(out: Path, modes, table: str, what: str) -> str:
    p = pd.read_parquet(out / table)
    p = p[p.status == "ok"] if "status" in p else p
    rel = (p.order_parameter_se / p.order_parameter).abs()
    return f"largest relative MCSE of {what} {rel.max():.1e} over {len(p)} points"


def _reached_max_entropy(out: Path, modes) -> str:
    q, f, _ = modes["target"]
    return (_reached_chains(out, modes, "points.parquet", "N⟨S⟩/⟨T⟩")
            + f" (target {q:g}; the full mode's {f:g})")


def _reached_me_profile(out: Path, modes) -> str:
    d = pd.read_parquet(out / "distances.parquet")
    return (_reached_chains(out, modes, "distances.parquet", "N⟨S⟩/⟨T⟩")
            + f"; largest MCSE noise of the profile (rms) {d.noise_rms.max():.2g}")


#: part -> the error it reached, as one line (the theory's curves are exact, and the
#: error against time is what error_time's table shows)
REACHED = {"threshold": _reached_threshold, "profile": _reached_profile,
           "fss": _reached_fss, "long_fibre": _reached_long_fibre,
           "yarn_slack": _reached_yarn_slack, "beta": _reached_beta,
           "max_entropy": _reached_max_entropy, "me_profile": _reached_me_profile}


def _figures(out: Path, top: Path) -> list[str]:
    """Markdown images of every figure a part wrote, relative to the report."""
    return [f"![{png.stem}]({png.relative_to(top).as_posix()})" for png in sorted(
        out.glob("*.png"))]


def code_version() -> str:
    """The code that runs, as the report's header shows it: ``git <describe>`` of the
    checkout, else ``polycone <version>`` (from :func:`polycone._version.code_version`,
    the one rule that the run headers use too)."""
    from polycone._version import code_version as shared

    v = shared()
    return "git " + v.removeprefix("git:") if v.startswith("git:") else f"polycone {v}"


def _section(name: str, out: Path, quick: bool, secs: tuple[float, float]) -> list[str]:
    module, _, what = PARTS[name]
    lines = [f"## {name}: {what}", "", *REPORTERS[name](out / name), ""]
    lines += _figures(out / name, out)
    if quick:
        modes = getattr(importlib.import_module(f"studies.{module}"), "MODES", {})
        lines += ["", f"- **Quick mode gives up:** {gives_up(modes) or 'nothing'}"]
        if name in REACHED:
            lines.append(f"- **Error reached:** {REACHED[name](out / name, modes)}")
    return lines + ["", f"({secs[0]:.0f} s, {secs[1]:.0f} s CPU; this part's tables are "
                        f"in `{name}/` of the output folder)", ""]


def report_lines(names: list[str], out: Path, done: dict[str, tuple[float, float]],
                 meta: dict) -> list[str]:
    """The report: a header (date, code version, command, time), Table I, then one
    section per part of ``names`` that is done, in the order of :data:`PARTS`."""
    quick = meta["quick"]
    lines = [f"# Paper studies ({'quick' if quick else 'full'} mode)", "",
             f"- **Made:** {meta['date']}", f"- **Code:** {meta['version']}",
             f"- **Command:** `{meta['command']}`",
             f"- **Time:** {meta['wall']:.0f} s wall, {meta['cpu']:.0f} s CPU (user + sys of "
             f"the job and its parts); {len(done)} of {len(names)} parts done, "
             f"{meta['workers']} side by side", "",
             "## Table I: fiber turning angle", "", *_table1_lines(), ""]
    for name in PARTS:
        if name in done:
            lines += _section(name, out, quick, done[name])
    return lines


def _cpu_seconds(children: bool = True) -> float:
    """User + sys seconds of this process (and of its children that have ended)."""
    t = os.times()
    return t.user + t.system + (t.children_user + t.children_system if children else 0.0)


def _init_worker(prog: str) -> None:
    _common.PROG = prog


def _run_part(name: str, flags: list[str], log: str | None) -> tuple[float, float]:
    """Run one part (here, or in a pool worker, then printing to ``log``) on one BLAS
    thread; returns its wall and CPU seconds."""
    from threadpoolctl import threadpool_limits

    if "matplotlib" in sys.modules:  # a figure must not depend on the part run before it
        sys.modules["matplotlib"].rcdefaults()
    t0, c0 = time.perf_counter(), _cpu_seconds()
    study = importlib.import_module(f"studies.{PARTS[name][0]}")
    with contextlib.ExitStack() as stack:
        if log is not None:
            f = stack.enter_context(open(log, "w", buffering=1))  # noqa: SIM115
            stack.enter_context(contextlib.redirect_stdout(f))
            stack.enter_context(contextlib.redirect_stderr(f))
        stack.enter_context(threadpool_limits(limits=1))
        study.main(flags)
    return time.perf_counter() - t0, _cpu_seconds() - c0


def _needs(name: str) -> set[str]:
    """The parts whose outputs part ``name`` reads (its ``{out}/PART`` arguments)."""
    return {a.split("{out}/", 1)[1] for a in PARTS[name][1] if "{out}/" in a}


def _startable(todo: list[str], running: set[str], free: int) -> list[str]:
    """The first ``free`` parts of ``todo`` (in start order) whose inputs are done."""
    waiting = set(todo) | running
    return [n for n in todo if not _needs(n) & waiting][:free]


def _flags(name: str, args, pooled: bool) -> list[str]:
    flags = (["--out", str(args.out / name)] + (["--quick"] if args.quick else [])
             + (["--seed", str(args.seed)] if args.seed != SEED else [])
             + [a.format(out=args.out) for a in PARTS[name][1]])
    return flags + (["--workers", "1"] if pooled and name in HAS_WORKERS else [])


def _run_parts(names: list[str], args, workers: int):
    """Yield ``(name, (wall, cpu))`` as parts finish: in order on one worker, else
    ``workers`` at a time, longest first, each after the parts it reads."""
    if workers == 1:
        for name in names:
            print(f"== {name}: {PARTS[name][2]}", flush=True)
            yield name, _run_part(name, _flags(name, args, False), None)
        return
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # the workers' BLAS: one thread per part
    (args.out / "logs").mkdir(parents=True, exist_ok=True)
    ctx = get_context("forkserver" if "forkserver" in get_all_start_methods() else "spawn")
    todo = sorted(names, key=lambda n: SCHEDULE.index(n))
    running: dict = {}
    with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker,
                             initargs=(_common.PROG,)) as pool:
        while todo or running:
            for name in _startable(todo, set(running.values()), workers - len(running)):
                todo.remove(name)
                log = args.out / "logs" / f"{name}.log"
                print(f"== {name} started: {PARTS[name][2]} (log: {log})", flush=True)
                running[pool.submit(_run_part, name, _flags(name, args, True), str(log))] = name
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in finished:
                name = running.pop(fut)
                if fut.exception() is not None:
                    pool.shutdown(cancel_futures=True)
                    print(f"== {name} failed; its log: {args.out / 'logs' / name}.log",
                          file=sys.stderr, flush=True)
                    raise fut.exception()
                print(f"== {name} done in {fut.result()[0]:.0f} s", flush=True)
                yield name, fut.result()


def _parser():
    ap = parser("paper", __doc__)
    ap.add_argument("--quick", action="store_true",
                    help="every part at a lower precision (a few minutes)")
    ap.add_argument("--only", default="", help=f"comma-separated subset of {list(PARTS)}")
    ap.add_argument("--workers", type=integer(1), default=None,
                    help="parts run side by side, one core each (default: one per core)")
    return ap


def _cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
        os.cpu_count() or 1)


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else list(argv)
    ap = _parser()
    args = ap.parse_args(argv)
    only = [p for p in args.only.split(",") if p] or list(PARTS)
    bad = [p for p in only if p not in PARTS]
    if bad:
        ap.error(f"--only: unknown part(s) {bad}; choose from {list(PARTS)}")
    args.out.mkdir(parents=True, exist_ok=True)
    workers = min(args.workers or _cores(), len(only))
    t0, c0 = time.perf_counter(), _cpu_seconds(children=workers == 1)
    meta = {"quick": args.quick, "version": code_version(), "workers": workers,
            "command": " ".join([_common.PROG, "paper", shlex.join(argv)]).strip(),
            "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")}
    done: dict[str, tuple[float, float]] = {}
    for name, secs in _run_parts(only, args, workers):
        done[name] = secs
        # side by side, the parts ran in the workers: their CPU adds to this process's own
        cpu = (_cpu_seconds(children=False) - c0 + sum(c for _, c in done.values())
               if workers > 1 else _cpu_seconds() - c0)
        meta.update(wall=time.perf_counter() - t0, cpu=cpu)
        (args.out / "report.md").write_text("\n".join(report_lines(only, args.out, done, meta)))
    print(f"report: {args.out / 'report.md'} ({meta['wall']:.0f} s, {meta['cpu']:.0f} s CPU)")


if __name__ == "__main__":
    main()
