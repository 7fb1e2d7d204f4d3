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

The interior-point LP of the polytope dominates the wall time at large N (minutes at
N = 20000), hence the default N; ``--N 1000 4000 20000`` gives the full table.

Run as ``python -m studies.bench_tree [--N 1000 4000 10000] [--steps 100000]``.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from studies._common import integer, parser, real

__all__ = ["bench", "main"]


def bench(N: int, eps: float = 1.0, n_chains: int = 2, steps: int = 100_000,
          repeats: int = 5, seed: int = 1, kernels=("blocks", "tree")) -> list[dict]:
    """One row per kernel on ``self_coupled_fiber(N, seed)`` at ``(1 + eps) lam_c``."""
    from ensembles import MaxEntropySampler
    from ensembles.chains.diagnostics import summarize
    from polycone import self_coupled_fiber, tension_polytope, threshold

    net = self_coupled_fiber(N, seed=seed)
    t0 = time.perf_counter()
    poly = tension_polytope(net, (1 + eps) * threshold(net).lam)
    setup = time.perf_counter() - t0
    sweeps = max(1, round(steps / poly.dim))
    samplers = [MaxEntropySampler(poly, n_chains=n_chains, seed=seed, kernel=name,
                                  keep_every=0, workers=1) for name in kernels]
    Rs = [[[] for _ in s.states] for s in samplers]
    rates: list[list[float]] = [[] for _ in samplers]
    for _ in range(repeats):
        # the kernels take turns, so that a change in the machine's load hits both alike
        for i, s in enumerate(samplers):
            t0 = time.perf_counter()
            for k, st in enumerate(s.states):
                Rs[i][k].append(s.kernel.advance(st, sweeps, poly.dim)[0])
            rates[i].append(n_chains * sweeps * poly.dim / (time.perf_counter() - t0))
    rows = []
    for i, s in enumerate(samplers):
        R = np.array([np.concatenate(r) for r in Rs[i]])
        warm = R.shape[1] // 5
        summ = summarize(R[:, warm:])
        rows.append({"N": N, "kernel": s.kernel.name, "block": s.kernel.block, "dim": poly.dim,
                     "steps_per_s": float(np.median(rates[i])),
                     "steps_per_s_spread": float(np.ptp(rates[i]) / np.median(rates[i])),
                     "ess_per_sweep": summ.ess / (n_chains * (R.shape[1] - warm)),
                     "rhat": summ.rhat, "compile_s": s.seconds_compile, "setup_s": setup})
    return rows


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark (see the module docstring)."""
    ap = parser("bench_tree", __doc__)
    ap.add_argument("--N", type=integer(4, even=True), nargs="+", default=[1000, 4000, 10000])
    ap.add_argument("--eps", type=real(0, open_min=True), default=1.0)
    ap.add_argument("--chains", type=integer(1), default=2)
    ap.add_argument("--steps", type=integer(1), default=100_000,
                    help="steps per chain per repeat (whole sweeps; default 100000)")
    ap.add_argument("--repeats", type=integer(1), default=5)
    ap.add_argument("--seed", type=integer(0), default=1)
    args = ap.parse_args(argv)

    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for N in args.N:
        rows += bench(N, args.eps, args.chains, args.steps, args.repeats, args.seed)
        for r in rows[-2:]:
            print("  ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                            for k, v in r.items()), flush=True)
    df = pd.DataFrame(rows)
    wide = df.pivot(index="N", columns="kernel", values=["steps_per_s", "ess_per_sweep"])
    table = pd.DataFrame({
        "blocks_steps_per_s": wide["steps_per_s"]["blocks"],
        "tree_steps_per_s": wide["steps_per_s"]["tree"],
        "speed_tree/blocks": wide["steps_per_s"]["tree"] / wide["steps_per_s"]["blocks"],
        "blocks_ess_per_sweep": wide["ess_per_sweep"]["blocks"],
        "tree_ess_per_sweep": wide["ess_per_sweep"]["tree"],
        "ess_tree/blocks": wide["ess_per_sweep"]["tree"] / wide["ess_per_sweep"]["blocks"],
    })
    print(f"\nself-coupled fibre, eps = {args.eps:g} (own threshold), {args.chains} chains, "
          f"{args.repeats} repeats of {args.steps} steps per chain, medians:")
    with pd.option_context("display.width", 200, "display.precision", 4):
        print(table.to_string())
    df.to_parquet(args.out / "bench_tree.parquet", index=False)
    print(f"wrote {args.out / 'bench_tree.parquet'}; {time.process_time():.0f} CPU s")


if __name__ == "__main__":
    main()
