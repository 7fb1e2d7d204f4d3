"""Benchmark: effective samples of ``N<S>/<T>`` per second at eps = 1, against hopsy.

Families (``--family``): self-coupled fibers ``self_coupled_fiber(N)`` and the abstract
yarn ``yarn(N, 6, 2)`` (``--m``, ``--r``), both at ``lam = 2 lam_c`` (own threshold);
networks from ``--net-seed`` (default ``--seed``).

Each sampler runs 4 chains on the same polytope for a fixed sampling budget, on one core
(``--workers`` gives the toolkit's chains more threads; hopsy runs one); ESS is the
bulk ESS of ``N<S>/<T>`` over the chains (after 20% warm-up), and ESS/s is reported both
per sampling second and per total second (setup: polytope, interior-point LP, starts,
rounding, numba compilation or cache load, all included). A chain that never moved
counts as failed (ESS 0). Samplers:

* ``blocks``, ``scan``: the Gibbs kernels of :mod:`ensembles.chains.kernels` (exponential
  trick, transfer coordinates; square-root blocks or range scans) with the sampler's
  default move set (:func:`polycone.moves.move_set`: on yarns the cycle basis, 4 copies of
  a short cycle basis and the cycles of window forests); ``blocks-basis``: the basis alone
  (the sampler before the move sets);
* ``generic``: coordinate hit-and-run (:class:`ensembles.chains.kernels.CoordinateKernel`) on
  the sparse ``G`` in cycle coordinates (same target);
* ``hopsy-*`` (optional, skipped if hopsy is missing): uniform coordinate hit-and-run
  and billiard walk on the slice (``<T> = 1`` eliminated by a dense null-space basis),
  without rounding, with ``hopsy.round`` (PolyRound: redundant-constraint removal by one
  LP per row, then maximum-volume-ellipsoid rounding) and with the rounding alone
  (``-nosimplify``). Both walks share one setup and each is charged all of it; each
  setup runs in a child process stopped after ``--hopsy-limit`` seconds, and a stopped
  setup is recorded (ESS 0, with the stage that was still running).

Optional targets: ``--n2000`` (converge at N = 2000 to 0.1% in 2 minutes), ``--n20000``
(1% at N = 20000 in 10 minutes), ``--yarn`` (N = 32, m = 6, r = 2 to 0.1%).
Writes ``bench.parquet`` to ``--out`` (default ``results/bench_sampler``).
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from studies._common import integer, parser, real, save_table

__all__ = ["main", "run_hopsy", "run_hopsy_limited"]


HOPSY_METHODS = ("coordinate", "billiard")
HOPSY_ROUNDINGS = ("none", "polyround", "polyround-nosimplify")


def run_hopsy(poly, rounding: str, seconds: float, n_chains: int, seed: int,
              methods=HOPSY_METHODS, warmup_fraction: float = 0.2, progress=None,
              on_row=None) -> list[dict]:
    """hopsy's walks on the slice of ``poly``, one setup shared by the walks.

    ``rounding`` is ``"none"``, ``"polyround"`` (``hopsy.round``: PolyRound's redundant
    constraint removal, then its maximum-volume-ellipsoid rounding) or
    ``"polyround-nosimplify"`` (the rounding alone). Every walk is charged the whole
    setup, and samples in chunks of draws until ``seconds`` of sampling are spent (a draw
    is ``d`` coordinate steps, or one billiard trajectory). ``progress(stage)`` is called
    as each stage starts and ``on_row(row)`` as each walk ends. Raises ImportError without hopsy.
    """
    import hopsy
    import scipy.linalg

    from ensembles.chains.diagnostics import summarize

    progress = progress or (lambda stage: None)
    progress("slice")
    t0 = time.perf_counter()
    G, g = poly.inequalities()
    Gd = G.toarray()
    w0 = poly.to_w(poly.center)
    Ng = scipy.linalg.null_space(g[None, :])  # w = w0 + Ng u keeps sum T = n_elements
    A, b = Gd @ Ng, -Gd @ w0
    problem = hopsy.Problem(A, b)
    t_round = 0.0
    if rounding != "none":
        progress(f"rounding ({rounding})")
        t1 = time.perf_counter()
        problem = hopsy.round(problem, simplify=(rounding == "polyround"))
        t_round = time.perf_counter() - t1
    progress("chebyshev centre")
    x0 = hopsy.compute_chebyshev_center(problem)
    t_setup = time.perf_counter() - t0
    rows = []
    for method in methods:
        progress(f"sampling ({method})")
        proposal = {"coordinate": hopsy.UniformCoordinateHitAndRunProposal,
                    "billiard": hopsy.BilliardWalkProposal}[method]
        chains = [hopsy.MarkovChain(problem, proposal, starting_point=x0)
                  for _ in range(n_chains)]
        rngs = [hopsy.RandomNumberGenerator(seed, i) for i in range(n_chains)]
        # a coordinate step moves one coordinate: keep one draw a sweep; a billiard
        # step is a whole reflected trajectory: keep every one
        thin = A.shape[1] if method == "coordinate" else 1
        draws, chunk = [], 5
        t1 = time.perf_counter()
        while time.perf_counter() - t1 < seconds:
            tc = time.perf_counter()
            _, X = hopsy.sample(chains, rngs, n_samples=chunk, thinning=thin)
            draws.append(np.asarray(X))
            # aim at chunks of about a tenth of the budget, never past its end
            left = seconds - (time.perf_counter() - t1)
            per = (time.perf_counter() - tc) / chunk
            chunk = int(np.clip(min(0.1 * seconds, left) / max(per, 1e-9), 1, 10_000))
        t_samp = time.perf_counter() - t1
        X = np.concatenate(draws, axis=1)
        W = w0 + X @ Ng.T
        R = poly.order_parameter(poly.to_z(W))
        s = summarize(R[:, int(warmup_fraction * R.shape[1]):])
        rows.append({"sampler": _hopsy_name(method, rounding), "value": s.mean,
                     "mcse": s.mcse, "ess": 0.0 if s.failed else s.ess, "rhat": s.rhat,
                     "seconds_rounding": t_round, "seconds_setup": t_setup,
                     "seconds_sampling": t_samp, "seconds_total": t_setup + t_samp,
                     "n_draws": X.shape[1], "rows_after_setup": problem.A.shape[0]})
        if on_row is not None:
            on_row(rows[-1])
    return rows


def _hopsy_name(method: str, rounding: str) -> str:
    return f"hopsy-{method}" + ("" if rounding == "none" else f"-{rounding}")


def _hopsy_child(queue, poly, rounding, seconds, n_chains, seed, methods) -> None:
    try:
        run_hopsy(poly, rounding, seconds, n_chains, seed, methods=methods,
                  progress=lambda stage: queue.put(("stage", stage, time.time())),
                  on_row=lambda row: queue.put(("row", row, time.time())))
        queue.put(("done", None, time.time()))
    except BaseException as exc:  # reported to the parent, which records it
        queue.put(("error", repr(exc), time.time()))


def run_hopsy_limited(poly, rounding: str, seconds: float, n_chains: int, seed: int,
                      limit: float, methods=HOPSY_METHODS) -> list[dict]:
    """:func:`run_hopsy` in a child process stopped after ``limit`` wall seconds.

    A stopped or failed run is a result: one row per walk with ESS 0 and a note naming
    the stage that was still running (for instance PolyRound's constraint removal).
    """
    import multiprocessing as mp
    import queue as queue_mod

    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    proc = ctx.Process(target=_hopsy_child, args=(q, poly, rounding, seconds, n_chains, seed,
                                                    tuple(methods)),
                       daemon=True)  # ended when the benchmark exits
    t0 = time.time()
    proc.start()
    stage, started, rows, end = "start", t0, [], None
    try:
        while end is None:
            left = limit - (time.time() - t0)
            if left <= 0:
                break
            try:
                kind, value, when = q.get(timeout=min(left, 5.0))
            except queue_mod.Empty:
                if not proc.is_alive():
                    end = ("error", f"child exited with code {proc.exitcode}")
                continue
            if kind == "stage":
                stage, started = value, when
                print(f"  hopsy[{rounding}] {value} (t = {when - t0:.0f} s)", flush=True)
            elif kind == "row":
                rows.append(value)
            else:
                end = (kind, value)
    finally:
        if proc.is_alive():
            proc.terminate()
        proc.join()
    if end is not None and end[0] == "done":
        return rows
    if end is None:
        note = (f"stopped after {limit:.0f} s: {stage} still running "
                f"({time.time() - started:.0f} s in it)")
    else:
        note = f"failed in {stage}: {end[1]}"
        if "ModuleNotFoundError" in note:
            raise ImportError(note)
    done = {r["sampler"] for r in rows}
    return rows + [{"sampler": _hopsy_name(m, rounding), "ess": 0.0, "note": note,
                    "seconds_total": time.time() - t0}
                   for m in methods if _hopsy_name(m, rounding) not in done]


def _yarn_target(name: str, net, eps: float, target: float, budget: float, seed: int) -> dict:
    """Run one yarn to ``target`` rel. MCSE in ``budget`` seconds, setup included (the
    threshold that defines ``eps`` is timed apart, as ``threshold_seconds``)."""
    from ensembles import max_entropy_slack
    from polycone import PolytopeError, tension_polytope, threshold

    t0 = time.perf_counter()
    lam = (1 + eps) * threshold(net).lam
    t_th = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        poly = tension_polytope(net, lam)
    except PolytopeError as exc:
        return {"target": name, "eps": eps, "threshold_seconds": t_th,
                "order_parameter": np.nan, "rel_mcse": np.nan, "ess": 0.0, "rhat": np.nan,
                "converged": False, "seconds": time.perf_counter() - t0,
                "setup_seconds": np.nan, "sampling_seconds": 0.0, "error": str(exc)[:200]}
    r = max_entropy_slack(poly, target_rel_mcse=target,
                          max_seconds=budget - (time.perf_counter() - t0), seed=seed, workers=1)
    rec = r.record()
    rec["setup_seconds"] += poly.seconds
    rec["seconds"] = time.perf_counter() - t0
    return {"target": name, "eps": eps, "threshold_seconds": t_th, **rec,
            "converged": bool(r.converged and rec["seconds"] <= budget)}


def _yarn_targets(args) -> list[dict]:
    """The yarn convergence targets asked for by ``--yarn-near`` and ``--yarn256``."""
    from polycone import yarn

    out = []
    if args.yarn_near:
        for N in (64, 128):
            for eps in (0.1, 0.01):
                for s in range(8):
                    out.append(_yarn_target(f"yarn N={N} eps={eps:g} seed={1000 + s}: 1% in 60 s",
                                            yarn(N, 6, 2, seed=1000 + s), eps, 1e-2, 60.0, s))
                    print({k: out[-1][k] for k in ("target", "order_parameter", "rel_mcse", "rhat",
                                                   "converged", "seconds")}, flush=True)
    if args.yarn256:
        out.append(_yarn_target("yarn N=256 eps=1: 0.1% in 120 s",
                                yarn(256, 6, 2, seed=args.seed), 1.0, 1e-3, 120.0, args.seed))
    return out


def _agreement(sub: pd.DataFrame) -> None:
    """Print the best kernel's and the best hopsy walk's estimates and their distance in
    combined standard errors (both sample the same polytope's uniform law)."""
    ok = sub[np.isfinite(sub.mcse.astype(float)) & (sub.ess > 0)]
    ours = ok[~ok.sampler.str.startswith("hopsy")]
    hop = ok[ok.sampler.str.startswith("hopsy")]
    if not (len(ours) and len(hop)):
        return
    a = ours.loc[ours.ess_per_s_total.idxmax()]
    b = hop.loc[hop.ess_per_s_total.idxmax()]
    z = (a.value - b.value) / np.hypot(a.mcse, b.mcse)
    print(f"  agreement: {a.sampler} {a.value:.5f} +- {a.mcse:.5f}, {b.sampler} {b.value:.5f} "
          f"+- {b.mcse:.5f}: {z:+.2f} combined standard errors")


def _args(argv: list[str] | None):
    ap = parser("bench_sampler", __doc__)
    ap.add_argument("--N", type=integer(4, even=True), nargs="+", default=[200, 1000, 2000])
    ap.add_argument("--seconds", type=real(0, open_min=True), default=20.0,
                    help="sampling budget per sampler")
    ap.add_argument("--family", choices=("self_coupled", "yarn"), default="self_coupled")
    ap.add_argument("--m", type=integer(2, even=True), default=6, help="yarn rows")
    ap.add_argument("--r", type=integer(1), default=2, help="yarn row length L = r N")
    ap.add_argument("--net-seed", type=integer(0), default=None,
                    help="seed of the networks (default --seed)")
    ap.add_argument("--kernels", nargs="+", choices=("blocks", "scan", "generic", "blocks-basis"),
                    default=["blocks", "scan", "generic"])
    ap.add_argument("--no-hopsy", action="store_true")
    ap.add_argument("--hopsy-max-N", type=integer(2), default=1000, help="skip hopsy above this N")
    ap.add_argument("--hopsy-methods", nargs="+", choices=HOPSY_METHODS,
                    default=list(HOPSY_METHODS), help="hopsy walks")
    ap.add_argument("--hopsy-rounding", nargs="+", choices=HOPSY_ROUNDINGS,
                    default=list(HOPSY_ROUNDINGS))
    ap.add_argument("--hopsy-limit", type=real(0, open_min=True), nargs="+", default=[1800.0],
                    help="wall seconds allowed to each hopsy setup-and-sampling run: one "
                         "value, or one per --hopsy-rounding mode")
    ap.add_argument("--workers", type=integer(1), default=1,
                    help="threads for the toolkit's chains (hopsy runs on one core)")
    ap.add_argument("--n2000", action="store_true")
    ap.add_argument("--n20000", action="store_true")
    ap.add_argument("--yarn", action="store_true")
    ap.add_argument("--yarn-near", action="store_true",
                    help="yarn N = 64, 128 at eps = 0.1, 0.01, 8 samples: R-hat < 1.01 and 1%% "
                         "in 60 s (setup included)")
    ap.add_argument("--yarn256", action="store_true", help="yarn N = 256 to 0.1%% in 120 s")
    args = ap.parse_args(argv)
    limits = args.hopsy_limit * len(args.hopsy_rounding) if len(args.hopsy_limit) == 1 \
        else args.hopsy_limit
    if len(limits) != len(args.hopsy_rounding):
        ap.error(f"--hopsy-limit: give one value or {len(args.hopsy_rounding)} "
                 f"(one per --hopsy-rounding mode), not {len(args.hopsy_limit)}")
    args.hopsy_limit = limits
    return args


def _size_rows(args, N: int) -> list[dict]:
    """The toolkit's kernels and hopsy's walks on one network of size ``N``."""
    from ensembles import max_entropy_slack
    from polycone import self_coupled_fiber, tension_polytope, threshold, yarn

    net_seed = args.seed if args.net_seed is None else args.net_seed
    net = (self_coupled_fiber(N, seed=net_seed) if args.family == "self_coupled"
           else yarn(N, args.m, args.r, seed=net_seed))
    t0 = time.perf_counter()
    lam = 2 * threshold(net).lam
    poly = tension_polytope(net, lam)
    t_poly = time.perf_counter() - t0
    base = {"family": args.family, "N": N, "dim": poly.dim, "segment_work": poly.segment_work}
    rows = []
    for kern in args.kernels:
        r = max_entropy_slack(poly, target_rel_mcse=None, max_seconds=args.seconds,
                              seed=args.seed, kernel=kern.split("-")[0],
                              moves="basis" if kern.endswith("-basis") else "auto",
                              workers=args.workers)
        total = r.seconds_total + t_poly
        ess = 0.0 if not np.isfinite(r.mcse) else r.ess
        rows.append({**base, "sampler": kern, "value": r.value, "mcse": r.mcse, "ess": ess,
                     "rhat": r.rhat, "seconds_setup": t_poly + r.seconds_starts,
                     "seconds_compile": r.seconds_compile,
                     "seconds_sampling": r.seconds_sampling, "seconds_total": total,
                     "steps_per_s": r.n_steps / r.seconds_sampling,
                     "n_moves": r.n_moves})
        print(rows[-1], flush=True)
    if args.no_hopsy or N > args.hopsy_max_N:
        return rows
    for rounding, limit in zip(args.hopsy_rounding, args.hopsy_limit, strict=True):
        try:
            hrows = run_hopsy_limited(poly, rounding, args.seconds, 4, args.seed, limit,
                                      args.hopsy_methods)
        except ImportError:
            print("hopsy not installed: skipped")
            break
        for h in hrows:
            for key in ("seconds_setup", "seconds_total"):
                h[key] = h.get(key, 0.0) + t_poly
            rows.append({**base, **h})
            print(rows[-1], flush=True)
    return rows


def _print_ratios(df: pd.DataFrame) -> None:
    """ESS per second of every sampler against the best, per N."""
    for N, sub in df.groupby("N"):
        best = sub.ess_per_s_total.max()
        print(f"\nN = {N}: ESS/s (total incl. setup) and ratio to the best")
        for _, r in sub.iterrows():
            if isinstance(r.get("note"), str):
                print(f"  {r.sampler:34s} no estimate: {r.note}")
                continue
            print(f"  {r.sampler:34s} {r.ess_per_s_total:10.1f} ESS/s  "
                  f"(sampling only {r.ess_per_s_sampling:10.1f}; setup "
                  f"{r.seconds_setup:7.1f} s, R-hat {r.rhat:.3f})  ratio to best "
                  f"{r.ess_per_s_total / best:8.4f}")
        hop = sub[sub.sampler.str.startswith("hopsy")]
        if len(hop) and hop.ess_per_s_total.max() > 0:
            ours = sub[~sub.sampler.str.startswith("hopsy")].ess_per_s_total.max()
            print(f"  best kernel / best hopsy: {ours / hop.ess_per_s_total.max():.1f}x")
            _agreement(sub)


def _targets(args) -> list[dict]:
    """The fixed targets (``--n2000``, ``--n20000``, ``--yarn``, yarn targets)."""
    from ensembles import max_entropy_slack
    from polycone import self_coupled_fiber, threshold, yarn

    targets = []
    if args.n2000:
        net = self_coupled_fiber(2000, seed=args.seed)
        t0 = time.perf_counter()
        lam = 2 * threshold(net).lam
        r = max_entropy_slack(net, lam, target_rel_mcse=1e-3, max_seconds=110, seed=args.seed)
        targets.append({"target": "N=2000 0.1% in 120 s", **r.record(),
                        "threshold_seconds": time.perf_counter() - t0 - r.seconds_total})
    if args.n20000:
        from polycone.theory import Lambda_c

        net = self_coupled_fiber(20000, seed=args.seed)
        lam = 2 * 2 * Lambda_c() / 20000  # eps ~ 1 from the mean-field threshold (no LP)
        r = max_entropy_slack(net, lam, target_rel_mcse=1e-2, max_seconds=420, seed=args.seed)
        targets.append({"target": "N=20000 1% in 600 s", **r.record()})
    if args.yarn:
        net = yarn(32, 6, 2, seed=args.seed)
        lam = 2 * threshold(net).lam
        r = max_entropy_slack(net, lam, target_rel_mcse=1e-3, max_seconds=300, seed=args.seed)
        targets.append({"target": "yarn N=32 m=6 r=2 0.1%", **r.record()})
    return targets + _yarn_targets(args)


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark (see the module docstring)."""
    args = _args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = [row for N in args.N for row in _size_rows(args, N)]
    df = pd.DataFrame(rows)
    if len(df):
        df["ess_per_s_sampling"] = df.ess / df.seconds_sampling
        df["ess_per_s_total"] = df.ess / df.seconds_total
        _print_ratios(df)
    targets = _targets(args)
    for t in targets:
        print({k: t.get(k) for k in ("target", "order_parameter", "rel_mcse", "ess", "rhat",
                                     "converged", "seconds", "setup_seconds",
                                     "sampling_seconds")})
    save_table(df, args.out / "bench.parquet", check=False)
    if targets:
        save_table(pd.DataFrame(targets), args.out / "targets.parquet", check=False)

if __name__ == "__main__":
    main()
