"""Benchmark: the segment-tree Gibbs layout ('tree') against square-root blocks ('blocks').

On self-coupled fibres ``self_coupled_fiber(N, seed)`` at ``lam = (1 + eps) lam_c``
(own threshold), where every move adds to one range of ~N/3 elements, one
:class:`ensembles.MaxEntropySampler` per kernel (same seed, so the same starts) sets up
``--chains`` chains and compiles; then each chain is advanced ``--repeats`` times by
``--steps`` steps (rounded to whole sweeps of ``dim`` steps), one chain after the other
on one core, the kernels taking turns, and timed. Printed per N and kernel: the median
steps per second over the repeats (compilation excluded; the per-draw refresh of ``T``
and ``V`` included, as in use), the bulk ESS of ``N<S>/<T>`` per sweep over all the
draws (20% warm-up dropped), and the ratios tree / blocks from the same run. Both
kernels take the same steps to rounding, so the ESS per sweep should agree within its
noise; the speed is the point.

The polytope is set up by the Perron route (seconds at N = 10^6). Speeds are per wall
second and per CPU second of the sampling thread (on a shared machine the second is the
steadier). ``--kernels tree`` times the tree alone (blocks cost O(sqrt N) a step: slow
at N = 10^6), ``--leaf`` sets its slots per leaf; the table then gives each N's steps
per second against the first N's.

``--parallel``: instead, the tree kernel's ``--chains`` chains run through
``MaxEntropySampler.run`` (checks included) on one worker thread and on ``--chains``
workers, taking turns; the draws are the same bit for bit, so the ratio of wall times
is the ratio of ESS per second (printed with the ESS per second of each, and the CPU
seconds per wall second each run got: below 2 on two workers, the machine was shared).

Run as ``python -m studies.bench_tree [--N 1000 4000 10000] [--steps 100000]
[--kernels tree] [--parallel]``.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from studies._common import integer, parser, real, save_table

__all__ = ["bench", "main"]


def _polytope(N: int, eps: float, seed: int):
    """The Perron-route polytope of ``self_coupled_fiber(N, seed)`` at ``(1 + eps) lam_c``
    and the seconds it took."""
    from polycone import self_coupled_fiber, tension_polytope, threshold

    net = self_coupled_fiber(N, seed=seed)
    t0 = time.perf_counter()
    poly = tension_polytope(net, (1 + eps) * threshold(net).lam)
    return poly, time.perf_counter() - t0


def bench(N: int, eps: float = 1.0, n_chains: int = 2, steps: int = 100_000,
          repeats: int = 5, seed: int = 1, kernels=("blocks", "tree"),
          leaf: int | None = None) -> list[dict]:
    """One row per kernel on ``self_coupled_fiber(N, seed)`` at ``(1 + eps) lam_c``."""
    from ensembles import MaxEntropySampler
    from ensembles.chains.diagnostics import summarize

    poly, setup = _polytope(N, eps, seed)
    sweeps = max(1, round(steps / poly.dim))
    samplers = [MaxEntropySampler(poly, n_chains=n_chains, seed=seed, kernel=name,
                                  keep_every=0, workers=1,
                                  block=leaf if name == "tree" else None)
                for name in kernels]
    Rs = [[[] for _ in s.states] for s in samplers]
    rates: list[list[float]] = [[] for _ in samplers]
    cpu_rates: list[list[float]] = [[] for _ in samplers]  # per CPU second of this thread
    for _ in range(repeats):
        # the kernels take turns, so that a change in the machine's load hits both alike
        for i, s in enumerate(samplers):
            t0, c0 = time.perf_counter(), time.thread_time()
            for k, st in enumerate(s.states):
                Rs[i][k].append(s.kernel.advance(st, sweeps, poly.dim)[0])
            rates[i].append(n_chains * sweeps * poly.dim / (time.perf_counter() - t0))
            cpu_rates[i].append(n_chains * sweeps * poly.dim / (time.thread_time() - c0))
    rows = []
    for i, s in enumerate(samplers):
        R = np.array([np.concatenate(r) for r in Rs[i]])
        warm = R.shape[1] // 5
        summ = summarize(R[:, warm:]) if R.shape[1] - warm >= 4 else None
        rows.append({"N": N, "kernel": s.kernel.name, "block": s.kernel.block, "dim": poly.dim,
                     "steps_per_second": float(np.median(rates[i])),
                     "steps_per_second_spread": float(np.ptp(rates[i]) / np.median(rates[i])),
                     "steps_per_cpu_second": float(np.median(cpu_rates[i])),
                     "ess_per_sweep": (summ.ess / (n_chains * (R.shape[1] - warm))
                                       if summ else float("nan")),
                     "rhat": summ.rhat if summ else float("nan"),
                     "compile_seconds": s.seconds_compile, "setup_seconds": setup})
    return rows


def bench_parallel(N: int, eps: float = 1.0, n_chains: int = 2, steps: int = 100_000,
                   repeats: int = 5, seed: int = 1) -> dict:
    """ESS per second of ``n_chains`` tree chains on one worker and on ``n_chains``."""
    from ensembles import MaxEntropySampler
    from ensembles.chains.diagnostics import summarize

    poly, setup = _polytope(N, eps, seed)
    draws = max(8, round(steps / poly.dim))
    seconds: dict[int, list[float]] = {1: [], n_chains: []}
    cores: dict[int, list[float]] = {1: [], n_chains: []}  # CPU seconds per wall second
    R = {}
    for _ in range(repeats):
        for workers in seconds:  # taking turns, so that a change in load hits both alike
            s = MaxEntropySampler(poly, n_chains=n_chains, seed=seed, kernel="tree",
                                  keep_every=0, workers=workers)
            t0, c0 = time.perf_counter(), time.process_time()
            s.run(draws=draws, check_every=1e9)
            seconds[workers].append(time.perf_counter() - t0)
            cores[workers].append((time.process_time() - c0) / seconds[workers][-1])
            R[workers] = s.order_parameter_draws()
    if not np.array_equal(R[1], R[n_chains]):
        raise RuntimeError("the chains differ with the number of workers")
    ess = summarize(R[1][:, R[1].shape[1] // 5:]).ess
    t1, tn = float(np.median(seconds[1])), float(np.median(seconds[n_chains]))
    return {"N": N, "n_chains": n_chains, "n_draws": draws,
            "n_steps": n_chains * draws * poly.dim, "ess": ess, "one_worker_seconds": t1,
            "workers_seconds": tn, "ess_per_second_one_worker": ess / t1,
            "ess_per_second_workers": ess / tn, "speedup": t1 / tn,
            "cores_one_worker": float(np.median(cores[1])),
            "cores_workers": float(np.median(cores[n_chains])),
            "one_worker_seconds_spread": float(np.ptp(seconds[1]) / t1),
            "workers_seconds_spread": float(np.ptp(seconds[n_chains]) / tn), "setup_seconds": setup}


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark (see the module docstring)."""
    ap = parser("bench_tree", __doc__, seed=1)
    ap.add_argument("--N", type=integer(4, even=True), nargs="+", default=[1000, 4000, 10000])
    ap.add_argument("--eps", type=real(0, open_min=True), default=1.0)
    ap.add_argument("--chains", type=integer(1), default=2)
    ap.add_argument("--steps", type=integer(1), default=100_000,
                    help="steps per chain per repeat (whole sweeps; default 100000)")
    ap.add_argument("--repeats", type=integer(1), default=5)
    ap.add_argument("--kernels", nargs="+", choices=("blocks", "tree"),
                    default=["blocks", "tree"])
    ap.add_argument("--leaf", type=integer(1), default=None,
                    help="slots per leaf of the tree (default the kernel's)")
    ap.add_argument("--parallel", action="store_true",
                    help="one worker against --chains workers (tree kernel)")
    args = ap.parse_args(argv)

    args.out.mkdir(parents=True, exist_ok=True)
    if args.parallel:
        _main_parallel(args)
        return
    rows = []
    for N in args.N:
        rows += bench(N, args.eps, args.chains, args.steps, args.repeats, args.seed,
                      tuple(args.kernels), args.leaf)
        for r in rows[-len(args.kernels):]:
            _print_row(r)
    df = pd.DataFrame(rows)
    if len(args.kernels) == 1:
        df["speed_ratio"] = df.steps_per_second / df.steps_per_second.iloc[0]
        df["cpu_speed_ratio"] = df.steps_per_cpu_second / df.steps_per_cpu_second.iloc[0]
        print(f"\nself-coupled fibre, eps = {args.eps:g}, {args.kernels[0]}, {args.chains} "
              f"chains, {args.repeats} repeats of {args.steps} steps per chain, medians:")
        with pd.option_context("display.width", 200, "display.precision", 4):
            print(df[["N", "dim", "block", "steps_per_second", "steps_per_second_spread",
                      "speed_ratio", "steps_per_cpu_second", "cpu_speed_ratio",
                      "ess_per_sweep"]].to_string(index=False))
        print("steps_per_cpu_second: per CPU second of the sampling thread (less sensitive to "
              "the machine's load than wall seconds)")
        save_table(df, args.out / "bench_tree.csv")
        return
    wide = df.pivot(index="N", columns="kernel", values=["steps_per_second", "ess_per_sweep"])
    table = pd.DataFrame({
        "blocks_steps_per_s": wide["steps_per_second"]["blocks"],
        "tree_steps_per_s": wide["steps_per_second"]["tree"],
        "speed_tree/blocks": wide["steps_per_second"]["tree"] / wide["steps_per_second"]["blocks"],
        "blocks_ess_per_sweep": wide["ess_per_sweep"]["blocks"],
        "tree_ess_per_sweep": wide["ess_per_sweep"]["tree"],
        "ess_tree/blocks": wide["ess_per_sweep"]["tree"] / wide["ess_per_sweep"]["blocks"],
    })
    print(f"\nself-coupled fibre, eps = {args.eps:g} (own threshold), {args.chains} chains, "
          f"{args.repeats} repeats of {args.steps} steps per chain, medians:")
    with pd.option_context("display.width", 200, "display.precision", 4):
        print(table.to_string())
    save_table(df, args.out / "bench_tree.csv")
    print(f"wrote {args.out / 'bench_tree.csv'}; {time.process_time():.0f} CPU s")


def _print_row(r: dict) -> None:
    print("  ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                    for k, v in r.items()), flush=True)


def _main_parallel(args) -> None:
    rows = []
    for N in args.N:
        rows.append(bench_parallel(N, args.eps, args.chains, args.steps, args.repeats,
                                   args.seed))
        _print_row(rows[-1])
    df = pd.DataFrame(rows)
    print(f"\n{args.chains} tree chains, one worker against {args.chains}, same draws "
          f"(bit for bit), {args.repeats} repeats, medians:")
    with pd.option_context("display.width", 200, "display.precision", 4):
        print(df[["N", "n_steps", "ess", "ess_per_second_one_worker",
                  "ess_per_second_workers", "speedup", "cores_one_worker",
                  "cores_workers"]].to_string(index=False))
    print("cores_*: CPU seconds per wall second the run got (the machine's load shows here)")
    save_table(df, args.out / "bench_tree_parallel.csv")


if __name__ == "__main__":
    main()
