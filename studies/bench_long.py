"""Benchmark: long self-coupled fibres, the targets of the Perron route and the tree.

Each case runs in a fresh child process (one core: one BLAS thread, one chain worker)
so that its peak memory (``ru_maxrss``) is its own, and is repeated ``--repeats``
times on fibres ``self_coupled_fiber(N, seed=s)``, ``s = 1, 2, ...``; the table gives
medians. Cases (``--cases``):

* ``threshold``: ``threshold(self_coupled_fiber(N))`` at each ``--threshold-N``, with its
  certificate (``check.ok``), proof and bracket width; the builder's time apart;
* ``setup``: the max-entropy setup at ``--setup-N`` and ``eps = 1``: threshold, polytope
  (Perron centre, zeros, move tables) and 4 chain starts, as ``MaxEntropySampler``
  does it, compilation excluded;
* ``me``: ``max_entropy_slack``'s run (a :class:`ensembles.MaxEntropySampler`, 4
  chains) at each ``--me-N`` and ``--me-eps`` (default 1), to a relative MCSE of 1%
  with R-hat < 1.01 and ESS >= 400, everything included (threshold, setup, compilation
  from the cache, sampling), within ``--me-budget`` CPU seconds of sampling (the
  process's CPU clock, which a loaded machine does not shorten), the chains on
  ``--me-workers`` threads (default 1); from the chains' trace, the seconds at which
  R-hat < 1.01 with 1% was first met (``rhat_mcse_seconds``, wall;
  ``rhat_mcse_cpu_time``, CPU) and that with ESS >= 400 too (``rhat_mcse_ess400_*``).

Every row has ``cpu_time``, the CPU seconds of the child (all its threads) over the
case: on a shared machine wall seconds measure the load as much as the code, so a
target in seconds is read against ``cpu_time`` (one thread) there. The rows and the
summary go to ``--out`` (``bench_long_runs.csv``, ``bench_long.csv``).

Run as ``python -m studies bench_long [--cases threshold setup me]``.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time

import pandas as pd

from studies._common import integer, parser, real, save_table

__all__ = ["case", "main"]


def case(kind: str, N: int, seed: int, budget: float = 300.0, eps: float = 1.0,
         workers: int = 1) -> dict:
    """One measurement in this process (see the module docstring)."""
    from polycone import self_coupled_fiber, threshold

    c0 = time.process_time()
    t0 = time.perf_counter()
    net = self_coupled_fiber(N, seed=seed)
    build = time.perf_counter() - t0
    row = {"case": kind, "N": N, "seed": seed, "build_seconds": build}
    if kind == "threshold":
        t0 = time.perf_counter()
        r = threshold(net)
        row |= {"seconds": time.perf_counter() - t0, "method": r.method, "proof": r.proof,
                "certified": bool(r.check.ok), "rel_bracket": (r.lam - r.lower) / r.lam,
                "Lambda_c": N * r.lam / 2}
    elif kind == "setup":
        from ensembles import MaxEntropySampler

        t0 = time.perf_counter()
        lam = 2 * threshold(net).lam
        s = MaxEntropySampler(net, lam, n_chains=4, seed=seed, keep_every=0, workers=1)
        total = time.perf_counter() - t0 - s.seconds_compile
        row |= {"seconds": total, "setup_seconds": s.seconds_setup,
                "starts_seconds": s.seconds_starts, "compile_seconds": s.seconds_compile,
                "kernel": s.kernel.name, "setup": s.poly.info.get("setup")}
    elif kind == "me":
        from ensembles import MaxEntropySampler

        t0 = time.perf_counter()
        lam = (1 + eps) * threshold(net).lam
        # max_entropy_slack's defaults, on the CPU clock
        s = MaxEntropySampler(net, lam, 4, seed, keep_every=0, workers=workers)
        before, cpu_before = time.perf_counter() - t0, time.process_time() - c0
        ok = s.run(budget, None, 0.01, clock="cpu")
        r = s.result(0.2, ok, seconds_total=time.perf_counter() - t0)
        row |= {"eps": eps, "workers": workers, "seconds": r.seconds_total,
                "converged": bool(r.converged), "order_parameter": r.value,
                "mcse": r.mcse, "rel_mcse": r.rel_mcse, "rhat": r.rhat, "ess": r.ess,
                "kernel": r.kernel, "sampling_seconds": r.seconds_sampling,
                "n_steps": r.n_steps, **_first_met(r.trace, before, cpu_before)}
    else:
        raise ValueError(f"case must be 'threshold', 'setup' or 'me', got {kind!r}")
    row["cpu_time"] = time.process_time() - c0
    row["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return row


def _first_met(trace: pd.DataFrame, before: float, cpu_before: float) -> dict:
    """Wall and CPU seconds (everything included; ``before``, ``cpu_before``: those
    before sampling) at which the chains first met R-hat < 1.01 with a relative MCSE
    <= 1%, and that with ESS >= 400 too (NaN if never). The trace's ``seconds`` are the
    run's clock (CPU here), its ``sampling_seconds`` wall."""
    ok = (trace.rhat < 1.01) & (trace.rel_mcse <= 0.01)
    out = {}
    for name, mask in (("rhat_mcse", ok), ("rhat_mcse_ess400", ok & (trace.ess >= 400))):
        hit = trace[mask]
        out[f"{name}_seconds"] = (before + float(hit.sampling_seconds.iloc[0]) if len(hit)
                                  else float("nan"))
        out[f"{name}_cpu_time"] = (cpu_before + float(hit.seconds.iloc[0]) if len(hit)
                                   else float("nan"))
    return out


def _child(kind: str, N: int, seed: int, budget: float, eps: float = 1.0,
           workers: int = 1) -> dict:
    code = ("import json, sys; from threadpoolctl import threadpool_limits\n"
            "from studies.bench_long import case\n"
            f"with threadpool_limits(1): r = case({kind!r}, {N}, {seed}, {budget}, {eps!r}, "
            f"{workers})\n"
            "print('RESULT ' + json.dumps(r))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=budget + 3600)
    for line in out.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"case {kind} N={N} seed={seed} failed:\n{out.stderr[-2000:]}")


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark (see the module docstring)."""
    ap = parser("bench_long", __doc__)
    ap.add_argument("--cases", nargs="+", choices=("threshold", "setup", "me"),
                    default=["threshold", "setup", "me"])
    ap.add_argument("--threshold-N", type=integer(8, even=True), nargs="+",
                    default=[10_000, 100_000, 1_000_000])
    ap.add_argument("--setup-N", type=integer(8, even=True), nargs="+",
                    default=[100_000, 1_000_000])
    ap.add_argument("--me-N", type=integer(8, even=True), nargs="+", default=[20_000])
    ap.add_argument("--me-budget", type=real(1), default=300.0,
                    help="sampling CPU seconds allowed per max-entropy case (default 300)")
    ap.add_argument("--me-eps", type=real(0, open_min=True), nargs="+", default=[1.0],
                    help="eps of the max-entropy cases, relative to the own threshold "
                         "(default 1)")
    ap.add_argument("--me-workers", type=integer(1), default=1,
                    help="chain threads of the max-entropy cases (default 1)")
    ap.add_argument("--seeds", type=integer(1), nargs="+", default=None,
                    help="fibre seeds (default 1 .. --repeats)")
    ap.add_argument("--repeats", type=integer(1), default=3)
    args = ap.parse_args(argv)
    rows = []
    plan = {"threshold": args.threshold_N, "setup": args.setup_N, "me": args.me_N}
    seeds = args.seeds or list(range(1, args.repeats + 1))
    for kind in args.cases:
        for N in plan[kind]:
            for eps in (args.me_eps if kind == "me" else [1.0]):
                for seed in seeds:
                    rows.append(_child(kind, N, seed, args.me_budget, eps, args.me_workers))
                    print(json.dumps(rows[-1]), flush=True)
    df = pd.DataFrame(rows)
    if "eps" not in df:
        df["eps"] = 1.0
    df["eps"] = df["eps"].fillna(1.0)
    agg = {"seconds": "median", "cpu_time": "median", "peak_rss_mb": "max",
           "build_seconds": "median"}
    for col, how in (("certified", "all"), ("converged", "sum"), ("rel_bracket", "max"),
                     ("rhat", "max"), ("rel_mcse", "max"), ("ess", "min"),
                     ("rhat_mcse_seconds", "median"), ("rhat_mcse_cpu_time", "median"),
                     ("rhat_mcse_ess400_seconds", "median"),
                     ("rhat_mcse_ess400_cpu_time", "median")):
        if col in df:
            agg[col] = how
    table = df.groupby(["case", "N", "eps"], sort=False).agg(agg)
    table["n_runs"] = df.groupby(["case", "N", "eps"], sort=False).size()
    with pd.option_context("display.width", 200, "display.precision", 4):
        print(table.to_string())
    print(f"medians over {len(seeds)} fibres (seeds {seeds}); converged: how many; "
          "peak_rss_mb: the largest child's; cpu_time: CPU seconds of the child")
    args.out.mkdir(parents=True, exist_ok=True)
    save_table(df, args.out / "bench_long_runs.csv")
    save_table(table.reset_index(), args.out / "bench_long.csv")


if __name__ == "__main__":
    main()
