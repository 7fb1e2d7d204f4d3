"""Benchmark: effective samples of ``N<S>/<T>`` per second on self-coupled fibers at eps = 1.

Each sampler runs 4 chains on the same polytope for a fixed sampling budget; ESS is the
bulk ESS of ``N<S>/<T>`` over the chains (after 20% warm-up), and ESS/s is reported both
per sampling second and per total second (setup: polytope, interior-point LP, starts,
rounding, numba compilation or cache load, all included). A chain that never moved
counts as failed (ESS 0). Samplers:

* ``blocks``, ``scan``: the Gibbs kernels of :mod:`ensembles.gibbs` (exponential trick,
  transfer coordinates; square-root blocks or range scans);
* ``generic``: coordinate hit-and-run of :func:`ensembles.hitrun.sample_exponential` on
  the sparse ``G`` in cycle coordinates (same target);
* ``hopsy-*`` (optional, skipped if hopsy is missing): uniform coordinate hit-and-run
  and billiard walk on the slice (``<T> = 1`` eliminated by a dense null-space basis),
  with and without PolyRound rounding.

Optional targets: ``--n2000`` (converge at N = 2000 to 0.1% in 2 minutes), ``--n20000``
(1% at N = 20000 in 10 minutes), ``--yarn`` (N = 32, m = 6, r = 2 to 0.1%).
Writes ``bench.parquet`` to ``--out`` (default ``results/bench_sampler``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["main", "run_hopsy"]


def run_hopsy(poly, method: str, rounding: bool, seconds: float, n_chains: int, seed: int,
              warmup_fraction: float = 0.2) -> dict:
    """hopsy on the slice of ``poly``: returns ESS and timings (raises ImportError)."""
    import hopsy
    import scipy.linalg

    from ensembles.diagnostics import summarize

    t0 = time.perf_counter()
    G, g = poly.inequalities()
    Gd = G.toarray()
    w0 = poly.to_w(poly.center)
    Ng = scipy.linalg.null_space(g[None, :])  # w = w0 + Ng u keeps sum T = n_elements
    A, b = Gd @ Ng, -Gd @ w0
    problem = hopsy.Problem(A, b)
    if rounding:
        problem = hopsy.round(problem)
    x0 = hopsy.compute_chebyshev_center(problem)
    proposal = {"coordinate": hopsy.UniformCoordinateHitAndRunProposal,
                "billiard": hopsy.BilliardWalkProposal}[method]
    chains = [hopsy.MarkovChain(problem, proposal, starting_point=x0) for _ in range(n_chains)]
    rngs = [hopsy.RandomNumberGenerator(seed, i) for i in range(n_chains)]
    t_setup = time.perf_counter() - t0
    thin = A.shape[1]
    _, probe = hopsy.sample(chains, rngs, n_samples=10, thinning=thin)
    t1 = time.perf_counter()
    _, probe = hopsy.sample(chains, rngs, n_samples=20, thinning=thin)
    per = (time.perf_counter() - t1) / 20
    n = max(20, int(seconds / max(per, 1e-9)))
    t1 = time.perf_counter()
    _, X = hopsy.sample(chains, rngs, n_samples=n, thinning=thin)
    t_samp = time.perf_counter() - t1
    X = np.asarray(X)
    W = w0 + X @ Ng.T
    R = poly.order_parameter(poly.to_z(W))
    s = summarize(R[:, int(warmup_fraction * n):])
    ess = 0.0 if s.failed else s.ess
    return {"value": s.mean, "mcse": s.mcse, "ess": ess, "rhat": s.rhat,
            "seconds_setup": t_setup, "seconds_sampling": t_samp,
            "seconds_total": time.perf_counter() - t0, "n_draws": n}


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark (see the module docstring)."""
    ap = argparse.ArgumentParser(prog="python -m studies bench_sampler", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("results/bench_sampler"))
    ap.add_argument("--N", type=int, nargs="+", default=[200, 1000, 2000])
    ap.add_argument("--seconds", type=float, default=20.0, help="sampling budget per sampler")
    ap.add_argument("--kernels", nargs="+", default=["blocks", "scan", "generic"])
    ap.add_argument("--no-hopsy", action="store_true")
    ap.add_argument("--hopsy-max-N", type=int, default=1000, help="skip hopsy above this N")
    ap.add_argument("--n2000", action="store_true")
    ap.add_argument("--n20000", action="store_true")
    ap.add_argument("--yarn", action="store_true")
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args(argv)

    from ensembles.polytope import max_entropy_slack, tension_polytope
    from polycone import self_coupled_fiber, threshold, yarn

    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for N in args.N:
        net = self_coupled_fiber(N, seed=args.seed)
        t0 = time.perf_counter()
        lam = 2 * threshold(net).lam
        poly = tension_polytope(net, lam)
        t_poly = time.perf_counter() - t0
        base = {"N": N, "dim": poly.dim, "segment_work": poly.segment_work}
        for kern in args.kernels:
            r = max_entropy_slack(poly, target_rel_mcse=None, max_seconds=args.seconds,
                                  seed=args.seed, kernel=kern)
            total = r.seconds_total + t_poly
            ess = 0.0 if not np.isfinite(r.mcse) else r.ess
            rows.append({**base, "sampler": kern, "value": r.value, "mcse": r.mcse, "ess": ess,
                         "rhat": r.rhat, "seconds_setup": t_poly + r.seconds_starts,
                         "seconds_compile": r.seconds_compile,
                         "seconds_sampling": r.seconds_sampling, "seconds_total": total,
                         "steps_per_s": r.n_steps / r.seconds_sampling})
            print(rows[-1], flush=True)
        if not args.no_hopsy and N <= args.hopsy_max_N:
            for method in ("coordinate", "billiard"):
                for rounding in (False, True):
                    name = f"hopsy-{method}{'-rounded' if rounding else ''}"
                    try:
                        h = run_hopsy(poly, method, rounding, args.seconds, 4, args.seed)
                    except ImportError:
                        print("hopsy not installed: skipped")
                        break
                    except Exception as exc:  # a hopsy failure is a result, not a crash
                        print(f"{name} failed: {exc!r}")
                        rows.append({**base, "sampler": name, "ess": 0.0, "note": repr(exc)})
                        continue
                    h["seconds_setup"] += t_poly
                    h["seconds_total"] += t_poly
                    rows.append({**base, "sampler": name, **h})
                    print(rows[-1], flush=True)
    df = pd.DataFrame(rows)
    if len(df):
        df["ess_per_s_sampling"] = df.ess / df.seconds_sampling
        df["ess_per_s_total"] = df.ess / df.seconds_total
        for N, sub in df.groupby("N"):
            best = sub.ess_per_s_total.max()
            print(f"\nN = {N}: ESS/s (total incl. setup) and ratio to the best")
            for _, r in sub.iterrows():
                print(f"  {r.sampler:26s} {r.ess_per_s_total:10.1f} ESS/s  "
                      f"(sampling only {r.ess_per_s_sampling:10.1f})  ratio to best "
                      f"{r.ess_per_s_total / best:8.4f}")
            hop = sub[sub.sampler.str.startswith("hopsy")]
            if len(hop) and hop.ess_per_s_total.max() > 0:
                ours = sub[~sub.sampler.str.startswith("hopsy")].ess_per_s_total.max()
                print(f"  best kernel / best hopsy: {ours / hop.ess_per_s_total.max():.1f}x")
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
    for t in targets:
        print({k: t[k] for k in ("target", "value", "rel_mcse", "ess", "rhat", "converged",
                                 "seconds_total", "seconds_setup", "seconds_sampling")})
    df.to_parquet(args.out / "bench.parquet", index=False)
    if targets:
        pd.DataFrame(targets).to_parquet(args.out / "targets.parquet", index=False)


if __name__ == "__main__":
    main()
