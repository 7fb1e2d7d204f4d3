"""Benchmark: verified random extreme rays per second.

Five sections (``--section``, default all); every table is written through
``studies._common.save_table`` (vocabulary names):

* **start**: edges per cold-solve time, the figure of merit: on ``yarn(N, 6, 2,
  seed=3)`` at ``epsilon = 1`` (own threshold), N = ``--start-N`` (default 128 and 512),
  Gaussian costs, each simplex start of :func:`random_edges` (``'ipm'``: the
  interior-point guess; ``'warm'``: the previous optimal basis) against one cold
  max-slack solve of the same polytope (:func:`polycone.max_slack`, the library's
  solve), all in one process. The cold solve is timed three times, between and after
  the edge runs, and its median taken (``cold_seconds``, with ``cold_seconds_min`` and
  ``_max``), so that a change of machine load during the run moves both sides.
  ``edges_per_cold`` = verified edges per cold-solve time (whole ``random_edges`` wall
  time: setup, interior-point guesses, simplex, cone check, verification);
  ``edges_per_cold_cpu`` the same in CPU seconds of the process (every part runs on
  one thread; on a loaded machine the steadier of the two).
  The per-edge split: ``ipm_seconds_median`` (the interior-point guess),
  ``lp_seconds_median`` (HiGHS and the cone check), ``verify_seconds_median``
  (extremality), ``setup_seconds`` (everything else: model build, first
  factorization), and the median simplex pivots. ``same_rays``: the start drew the
  warm start's rays on the draws both made.
* **components**: the same yarns, CPU seconds of each part of a draw without the cone
  check (:func:`components`), and whether the ray reaches below the check's floor.
* **check**: wall seconds of :meth:`Cone.check` on the first ray of ``yarn(N, 6, 2,
  seed=3)`` at ``epsilon = 1``, N = ``--check-N`` (default 128, 512, 2048), at the default
  floor and at raised ones (``--check-floor``) that send more contacts to the exact
  fallback, local (the default) against global exact scope, the global one stopped
  after ``--global-limit`` seconds (:func:`checks`).
* **methods**: on the yarn family ``yarn(N, 6, 2, seed=3)`` at
  ``epsilon = 1`` (``lam = 2 lam_c``, own threshold), N = 32, 64, 128 (``--quick``:
  32, 64), for each cost law (``objective``: ``'gaussian'``, ``'exponential'``), the
  **old** method (dense SVD extremality test on every ray, warm restarts from HiGHS's
  own state after a cost change, the earlier method) and the **new** one (sparse basis
  certificate with dense fallback, warm restarts from a refactored basis), same seed,
  in the same run, one row per ``method``. ``rays_per_second`` counts *verified* rays
  (cone check and extremality passed) over the whole wall time of
  :func:`random_edges` (cone setup excluded: it is shared);
  ``rays_per_second_median`` is ``1 / median`` of the per-draw LP + verification
  seconds; ``speedup`` is over the old method's ``rays_per_second``. The old method
  draws fewer rays (``--old-rays``); both see the same first costs, and the table
  checks that they found the same rays there.
* **warm**: on a yarn and the self-coupled fiber, each ``epsilon``: the same rays
  warm-started (primal simplex from the previous optimal basis) against cold (dual
  simplex from scratch), one row per ``start``; ``rays_per_second`` counts HiGHS time
  only (``solve_time``), ``speedup`` is over the cold start's.

Run as ``python -m studies bench_edges [--quick] [--section start]``; writes
``--out/bench_edges_start.parquet``, ``bench_edges_components.parquet``,
``bench_edges_check.parquet``, ``bench_edges_methods.parquet`` and
``bench_edges.parquet``.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from studies._common import integer, parser, real, save_table

__all__ = ["main"]

LAWS = ("gaussian", "exponential")


def _networks(quick: bool) -> list[tuple[str, object]]:
    from polycone import self_coupled_fiber, yarn

    nets = [("yarn N=32 m=6 r=2", yarn(32, 6, 2, seed=1)),
            ("self-coupled N=500", self_coupled_fiber(500, seed=1))]
    if not quick:
        nets.append(("yarn N=64 m=6 r=2 sigma=0.3", yarn(64, 6, 2, sigma=0.3, seed=2)))
    return nets


def _rates(r) -> dict:
    per_draw = r.solve_time + r.verify_time
    return {"n_solves": r.n, "rays_per_second": int(np.sum(r.extreme)) / r.seconds,
            "rays_per_second_median": 1.0 / float(np.median(per_draw)),
            "lp_seconds_median": float(np.median(r.solve_time)),
            "verify_seconds_median": float(np.median(r.verify_time)),
            "iterations_median": (float(np.median(r.iterations[1:])) if r.n > 1
                                  else float(r.iterations[0])),
            "n_failed": r.n_failed, "n_dense_rank": r.n_dense_rank}


def _cold_seconds(net, lam: float) -> float:
    from polycone import max_slack

    t = time.perf_counter()
    max_slack(net, lam)
    return time.perf_counter() - t


def _timed(fn, *args, **kwargs):
    """``(result, wall seconds, CPU seconds of this process)``."""
    t, c = time.perf_counter(), time.process_time()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t, time.process_time() - c


def starts(Ns: list[int], n_ipm: int, n_warm: int, seed: int) -> pd.DataFrame:
    """The edges-per-cold-solve table (module docstring)."""
    from polycone import random_edges, tension_cone, threshold, yarn

    rows = []
    for N in Ns:
        net = yarn(N, 6, 2, seed=3)
        lam = 2.0 * threshold(net).lam
        cone = tension_cone(net)
        _, w, c = _timed(_cold_seconds, net, lam)
        cold, cold_cpu, runs, cpu = [w], [c], {}, {}
        for start, n in (("ipm", n_ipm), ("warm", n_warm)):
            runs[start], _, cpu[start] = _timed(random_edges, cone, lam, n, seed=seed,
                                                start=start, keep_tensions=False)
            _, w, c = _timed(_cold_seconds, net, lam)
            cold.append(w)
            cold_cpu.append(c)
        t_cold, c_cold = float(np.median(cold)), float(np.median(cold_cpu))
        ref = runs["warm"]
        for start, r in runs.items():
            k = min(r.n, ref.n)
            lp = r.solve_time - r.start_time
            n_ok = int(np.sum(r.extreme))
            rows.append({
                "N": N, "n_elements": net.n_elements, "start": start, "n_solves": r.n,
                "n_edges": n_ok, "seconds_per_edge": r.seconds / r.n,
                "cold_seconds": t_cold, "cold_seconds_min": min(cold),
                "cold_seconds_max": max(cold), "cold_cpu_seconds": c_cold,
                "edges_per_cold": n_ok / r.seconds * t_cold,
                "edges_per_cold_cpu": n_ok / cpu[start] * c_cold,
                "iterations_median": float(np.median(r.iterations)),
                "ipm_seconds_median": float(np.median(r.start_time)),
                "lp_seconds_median": float(np.median(lp)),
                "verify_seconds_median": float(np.median(r.verify_time)),
                "setup_seconds": r.seconds - float(np.sum(r.solve_time + r.verify_time)),
                "n_failed": r.n_failed, "n_dense_rank": r.n_dense_rank,
                "same_rays": bool(np.array_equal(r.ray[:k], ref.ray[:k])
                                  and np.allclose(r.order_parameter[:k],
                                                  ref.order_parameter[:k], rtol=1e-9)),
            })
    return pd.DataFrame(rows)


def components(N: int, n_ipm: int, n_warm: int, seed: int) -> pd.DataFrame:
    """Per-draw CPU seconds of an edge's parts, without :func:`random_edges`'s cone
    check: the interior-point guess, HiGHS from the start, the extremality certificate
    (:func:`polycone.extremality.certify`), against the cold max-slack solve's CPU
    seconds. The column ``below_floor`` marks the draws with contacts below the check's
    floor (``polycone.cone.LOCAL_FLOOR`` of ``max(T)``), which :meth:`Cone.check`
    decides by its local exact fallback (timed in the ``check`` section)."""
    from polycone import tension_cone, threshold, yarn
    from polycone._ipm_start import InteriorStart
    from polycone.extremality import active_set, certify, scaled_rows
    from polycone.slicelp import SliceLP

    cpu = time.process_time
    net = yarn(N, 6, 2, seed=3)
    lam = 2.0 * threshold(net).lam
    cone = tension_cone(net)
    t = cpu()
    _cold_seconds(net, lam)
    cold = cpu() - t
    rows_all, costs = scaled_rows(cone, lam), np.random.default_rng(seed)
    C = costs.standard_normal((max(n_ipm, n_warm), cone.n_elements))
    out = []
    for start, n in (("ipm", n_ipm), ("warm", n_warm)):
        lp = SliceLP(cone)
        lp.set_lam(lam, cost=np.zeros(cone.n_elements), keep_basis=False)
        guess, basis = (InteriorStart(lp) if start == "ipm" else None), None
        for i, c in enumerate(C[:n]):
            t0 = cpu()
            if guess is not None:
                guess.apply(c)
            elif basis is not None:
                lp.restart(basis)
            t1 = cpu()
            lp.set_cost(c)
            x, iters = lp.run(strategy=4 if (guess is not None or basis is not None) else 1)
            t2 = cpu()
            basis = lp.basis()
            T = lp.tensions(x)
            T = T / T.mean()
            res = cone.residuals(T, lam)
            supp, act_p, act_m, _ = active_set(cone, T, lam, 1e-9, 1e-8)
            proven = certify(rows_all, T, supp, act_p, act_m, *lp.nominated(basis), 1e-7)
            out.append({"N": N, "start": start, "draw": i, "ipm_cpu_seconds": t1 - t0,
                        "lp_cpu_seconds": t2 - t1, "verify_cpu_seconds": cpu() - t2,
                        "iterations": iters, "proven": proven,
                        "below_floor": bool(np.any((res.local > 0) & ~res.decidable)),
                        "cold_cpu_seconds": cold})
    return pd.DataFrame(out)


def _first_ray(N: int, seed: int):
    """``(cone, lam, T)``: the first interior-point-started ray of the start section's
    yarn, read from HiGHS as :func:`random_edges` reads it (before any check)."""
    from polycone import tension_cone, threshold, yarn
    from polycone._ipm_start import InteriorStart
    from polycone.slicelp import SliceLP

    net = yarn(N, 6, 2, seed=3)
    lam = 2.0 * threshold(net).lam
    cone = tension_cone(net)
    lp = SliceLP(cone)
    lp.set_lam(lam, cost=np.zeros(cone.n_elements), keep_basis=False)
    c = np.random.default_rng(seed).standard_normal(cone.n_elements)
    InteriorStart(lp).apply(c)
    lp.set_cost(c)
    x, _ = lp.run(strategy=4)
    T = lp.tensions(x)
    return cone, lam, T / T.mean()


def _global_seconds(cone, T, lam: float, floor: float, limit: float):
    """``(seconds, ConeCheck or None)`` of the global exact check, run in a forked
    process stopped after ``limit`` seconds (NaN, None: it did not finish)."""
    import multiprocessing as mp

    def run(q):
        t = time.perf_counter()
        chk = cone.check(T, lam, local_floor=floor, exact_scope="global")
        q.put((time.perf_counter() - t, chk))

    ctx = mp.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=run, args=(q,))
    p.start()
    p.join(limit)
    if p.is_alive():
        p.kill()
        p.join()
        return np.nan, None
    return q.get()


def checks(Ns: list[int], floors: list[float], global_limit: float, seed: int) -> pd.DataFrame:
    """Wall seconds of :meth:`Cone.check` on the first ray of each yarn, at each
    ``local_floor`` (the default, and raised ones that send more contacts to the exact
    fallback), with the local exact fallback (median of three calls after a first one:
    imports, caches) and the global one (the state made exact on its whole support; one
    call in a forked process, stopped after ``global_limit`` seconds: ``timed_out``).
    Each row is printed as it is measured."""
    from polycone.cone import LOCAL_FLOOR

    rows = []
    for N in Ns:
        cone, lam, T = _first_ray(N, seed)
        n_support = int(np.sum(T > 0))
        for floor in [LOCAL_FLOOR, *floors]:
            res = cone.residuals(T, lam, local_floor=floor)
            n_below = int(np.sum((res.local > 0) & ~res.decidable))
            cone.check(T, lam, local_floor=floor)
            secs = []
            for _ in range(3):
                t = time.perf_counter()
                chk = cone.check(T, lam, local_floor=floor)
                secs.append(time.perf_counter() - t)
            out = [("local", float(np.median(secs)), chk)]
            if n_below:
                out.append(("global", *_global_seconds(cone, T, lam, floor, global_limit)))
            for scope, sec, c in out:
                rows.append({"N": N, "n_elements": cone.n_elements, "n_support": n_support,
                             "local_floor": floor, "n_below_floor": n_below,
                             "exact_scope": scope, "check_seconds": sec,
                             "timed_out": c is None, "max_seconds": global_limit,
                             "exact_verdict": None if c is None else c.exact,
                             "ok": None if c is None else c.ok})
                print(" ".join(f"{k}={v}" for k, v in rows[-1].items()), flush=True)
    return pd.DataFrame(rows)


def methods(Ns: list[int], n_new: int, n_old: int, seed: int) -> pd.DataFrame:
    """The old-vs-new table (module docstring)."""
    from polycone import random_edges, tension_cone, threshold, yarn

    rows = []
    for N in Ns:
        net = yarn(N, 6, 2, seed=3)
        lam = 2.0 * threshold(net).lam
        cone = tension_cone(net)
        for law in LAWS:
            # the old method: warm draws continue from HiGHS's own state
            old = random_edges(cone, lam, n_old, seed=seed, objective=law, rank_test="svd",
                               keep_tensions=False, refactor=False, start="warm")
            new = random_edges(cone, lam, n_new, seed=seed, objective=law, keep_tensions=False,
                               start="warm")
            k = min(n_old, n_new)
            o, w = _rates(old), _rates(new)
            same = bool(np.allclose(old.order_parameter[:k], new.order_parameter[:k],
                                    rtol=1e-7))
            for method, rates, r in (("old", o, old), ("new", w, new)):
                rows.append({"N": N, "n_elements": net.n_elements, "objective": law,
                             "method": method, **rates,
                             "speedup": rates["rays_per_second"] / o["rays_per_second"],
                             "same_rays": same, "order_parameter": r.mean,
                             "order_parameter_se": r.se})
    return pd.DataFrame(rows)


def warm_vs_cold(quick: bool, n: int, eps_list: list[float], seed: int) -> pd.DataFrame:
    """The warm-vs-cold table (module docstring)."""
    from polycone import random_edges, threshold

    rows = []
    for name, net in _networks(quick):
        lam_c = threshold(net).lam
        for eps in eps_list:
            lam = (1 + eps) * lam_c
            res = {mode: random_edges(net, lam, n, seed=seed, start=mode, keep_tensions=False)
                   for mode in ("warm", "cold")}
            c = res["cold"]
            for mode, r in res.items():
                rows.append({
                    "network": name, "n_elements": net.n_elements, "eps": eps, "start": mode,
                    "n_solves": n, "rays_per_second": n / r.solve_seconds,
                    "solve_seconds_median": float(np.median(r.solve_time)),
                    "speedup_median": float(np.median(c.solve_time) / np.median(r.solve_time)),
                    "speedup": c.solve_seconds / r.solve_seconds,
                    "iterations_median": float(np.median(r.iterations[1:])),
                    "same_rays": bool(np.array_equal(r.ray, c.ray)),
                    "n_distinct": r.n_distinct, "n_failed": r.n_failed,
                })
    return pd.DataFrame(rows)


def _show(df: pd.DataFrame, index: bool = False) -> None:
    with pd.option_context("display.width", 250, "display.precision", 3,
                           "display.max_columns", 40):
        print(df.to_string(index=index))


def _args(argv):
    ap = parser("bench_edges", __doc__, seed=7)
    ap.add_argument("--quick", action="store_true", help="fewer rays, networks and sizes")
    ap.add_argument("--section", choices=("all", "start", "components", "check", "methods",
                                          "warm"),
                    default="all")
    ap.add_argument("--start-N", type=integer(4), nargs="+", default=None,
                    help="yarn sizes of the start section (default 128 512; quick 32 64)")
    ap.add_argument("--ipm-rays", type=integer(1), default=None,
                    help="rays of the interior-point start in the start section (default 30)")
    ap.add_argument("--warm-rays", type=integer(1), default=None,
                    help="rays of the warm start in the start section (default 10)")
    ap.add_argument("--rays", type=integer(1), default=None,
                    help="rays per mode, new method (default 60; quick 15)")
    ap.add_argument("--old-rays", type=integer(1), default=None,
                    help="rays of the old method in the methods section (default 20; quick 8)")
    ap.add_argument("--N", type=integer(4), nargs="+", default=None,
                    help="yarn sizes of the methods section (default 32 64 128; quick 32 64)")
    ap.add_argument("--eps", type=real(0, open_min=True), nargs="+", default=[1e-2, 1.0, 1e2],
                    help="epsilons of the warm section")
    ap.add_argument("--check-N", type=integer(4), nargs="+", default=None,
                    help="yarn sizes of the check section (default 128 512 2048; quick 16 32)")
    ap.add_argument("--check-floor", type=real(0, 1, open_min=True), nargs="+",
                    default=[1e-3, 1e-2], help="raised local floors of the check section")
    ap.add_argument("--global-limit", type=real(0, open_min=True), default=300.0,
                    help="seconds after which the check section stops a global exact check")
    return ap.parse_args(argv)


def _start_sections(args) -> None:
    """The ``start`` and ``components`` sections (module docstring)."""
    if args.section in ("all", "start"):
        df = starts(args.start_N or ([32, 64] if args.quick else [128, 512]),
                    args.ipm_rays or (8 if args.quick else 30),
                    args.warm_rays or (4 if args.quick else 10), args.seed)
        save_table(df, args.out / "bench_edges_start.parquet")
        _show(df)
        print("verified edges per cold max-slack solve time (yarn m=6 r=2 seed=3, eps=1, "
              "one process):")
        _show(df.pivot(index="N", columns="start", values=["edges_per_cold",
                                                           "edges_per_cold_cpu"]), index=True)
    if args.section in ("all", "components"):
        df = pd.concat([components(N, args.ipm_rays or (4 if args.quick else 8),
                                   args.warm_rays or (2 if args.quick else 3), args.seed)
                        for N in (args.start_N or ([32] if args.quick else [128, 512]))])
        save_table(df, args.out / "bench_edges_components.parquet")
        _show(df)
        g = df[df.draw > 0].groupby(["N", "start"])
        tab = g[["ipm_cpu_seconds", "lp_cpu_seconds", "verify_cpu_seconds", "iterations"]].median()
        tab["edges_per_cold_cpu"] = g.cold_cpu_seconds.first() / (
            tab.ipm_cpu_seconds + tab.lp_cpu_seconds + tab.verify_cpu_seconds)
        tab["below_floor"] = df.groupby(["N", "start"]).below_floor.sum()
        print("CPU seconds per edge (medians over draws after the first), cone check excluded:")
        _show(tab, index=True)


def _check_section(args) -> None:
    """The ``check`` section (module docstring)."""
    if args.section not in ("all", "check"):
        return
    df = checks(args.check_N or ([16, 32] if args.quick else [128, 512, 2048]),
                args.check_floor, args.global_limit, args.seed)
    save_table(df, args.out / "bench_edges_check.parquet")
    _show(df)
    print("seconds of Cone.check on the first ray (NaN: not needed, or stopped at "
          f"--global-limit {args.global_limit:g} s):")
    _show(df.pivot(index=["N", "n_support", "local_floor", "n_below_floor"],
                   columns="exact_scope", values="check_seconds"), index=True)


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark (see the module docstring)."""
    args = _args(argv)
    n = args.rays or (15 if args.quick else 60)
    n_old = args.old_rays or (8 if args.quick else 20)
    Ns = args.N or ([32, 64] if args.quick else [32, 64, 128])
    t0 = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    _start_sections(args)
    _check_section(args)
    if args.section in ("all", "methods"):
        df = methods(Ns, n, n_old, args.seed)
        save_table(df, args.out / "bench_edges_methods.parquet")
        _show(df)
        print("verified rays/s, new vs old (yarn m=6 r=2 seed=3, eps=1, one process):")
        _show(df.pivot(index="N", columns=["objective", "method"],
                       values=["rays_per_second", "rays_per_second_median"]), index=True)
    if args.section in ("all", "warm"):
        df = warm_vs_cold(args.quick, n, args.eps, args.seed)
        save_table(df, args.out / "bench_edges.parquet")
        _show(df)
        print(f"median over rows of the warm/cold speedup (per-draw medians): "
              f"{df[df.start == 'warm'].speedup_median.median():.2f}x")
    print(f"wrote {args.out} in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
