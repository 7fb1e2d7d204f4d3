"""Benchmark: where yarn mixing is lost, move set by move set (ESS per sweep, cost per sweep).

On ``yarn(N, m, r, seed)`` at ``eps`` (own threshold), the max-entropy Gibbs sampler
(``'blocks'`` kernel, 4 chains, one core) runs a fixed number of draws (one draw a
sweep of ``dim`` steps) with each move set of :func:`polycone.moves.move_set`:

* ``basis``: the fundamental cycles of one breadth-first spanning forest (the sampler
  before move sets);
* ``basis+4local``: plus 4 copies of a short cycle basis;
* ``basis+windows``: plus the cycles of spanning forests of windows (radii 1/8, 1/4,
  1/2 of the fibre length);
* ``basis+16t``: plus the cycles of 16 more spanning forests in random orders, and
  ``basis+16t+1local`` with one short basis (the first move set tried);
* ``basis+4local+windows`` and the default (``moves='auto'``: 4 forests, 4 short bases,
  windows).

Per set: moves, mean segment work per move (elements changed per step, by kind), bulk
ESS of ``N<S>/<T>`` per sweep (after 20% warm-up), microseconds per sweep, ESS per
second of sampling, R-hat. ESS per sweep measures mixing, microseconds per sweep the
cost; their ratio is what a user gets. Also prints, for the basis, which constraints cut
the coordinate chords (tree-contact caps, other caps, ``T >= 0``).

Run as ``python -m studies bench_moves [--N 32 64 128] [--draws 3000 1500 800]``.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from studies._common import integer, parser, real, save_table

__all__ = ["chord_limits", "main"]


def chord_limits(poly, n_points: int = 200, seed: int = 0) -> dict[str, float]:
    """Which rows of ``G w <= 0`` end the basis's coordinate chords, by kind, at points
    of a short chain: fractions of chord ends cut by the caps of spanning-tree contacts
    (the contacts that are no key variable), by other caps, and by ``T >= 0``."""
    from ensembles import MaxEntropySampler

    s = MaxEntropySampler(poly, n_chains=1, seed=seed, moves="basis", workers=1)
    s.run(draws=n_points)
    W = poly.to_w(s.chains(discard=0)[0])
    G, _ = poly.inequalities()
    Gd = G.toarray()
    n_T = int((~poly.zero).sum())
    act = np.flatnonzero(poly.active[: poly.net.n_contacts])
    tree = ~np.isin(act, poly.key_var)
    kind = np.r_[np.full(n_T, "T >= 0"), np.where(np.tile(tree, 2), "tree cap", "other cap")]
    rng = np.random.default_rng(seed)
    counts: dict[str, int] = {}
    for w in W:
        slack = -(Gd @ w)
        for m in rng.integers(0, poly.dim, 10):
            a = Gd[:, m]
            with np.errstate(divide="ignore", invalid="ignore"):
                up = np.where(a > 1e-12, slack / a, np.inf)
                down = np.where(a < -1e-12, slack / -a, np.inf)
            for r in (np.argmin(up), np.argmin(down)):
                counts[kind[r]] = counts.get(kind[r], 0) + 1
    total = sum(counts.values())
    return {k: v / total for k, v in sorted(counts.items())}


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark (see the module docstring)."""
    ap = parser("bench_moves", __doc__)
    ap.add_argument("--N", type=integer(4), nargs="+", default=[32, 64, 128])
    ap.add_argument("--draws", type=integer(20), nargs="+",
                    help="draws per chain, one value or one per N (default 3000 1500 800)")
    ap.add_argument("--eps", type=real(0, open_min=True), default=1.0)
    ap.add_argument("--m", type=integer(2, even=True), default=6)
    ap.add_argument("--r", type=integer(1), default=2)
    args = ap.parse_args(argv)
    draws = args.draws or [{32: 3000, 64: 1500}.get(N, 800) for N in args.N]
    if len(draws) == 1:
        draws = draws * len(args.N)
    if len(draws) != len(args.N):
        ap.error(f"argument --draws: give one value or {len(args.N)} (one per --N)")

    from ensembles import max_entropy_slack
    from polycone import tension_polytope, threshold, yarn
    from polycone.moves import move_set

    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for N, nd in zip(args.N, draws, strict=True):
        net = yarn(N, args.m, args.r, seed=args.seed)
        poly = tension_polytope(net, (1 + args.eps) * threshold(net).lam)
        print(f"\nyarn N={N} m={args.m} r={args.r} seed={args.seed} eps={args.eps:g}: dim "
              f"{poly.dim}, {nd} draws x 4 chains per set; basis chord ends cut by "
              + ", ".join(f"{k} {v:.0%}" for k, v in chord_limits(poly).items()), flush=True)
        sets = {"basis": "basis",
                "basis+4local": move_set(poly, trees=0, windows=()),
                "basis+windows": move_set(poly, trees=0, local=0),
                "basis+16t": move_set(poly, trees=16, local=0, windows=()),
                "basis+16t+1local": move_set(poly, trees=16, local=1, windows=()),
                "basis+4local+windows": move_set(poly, trees=0),
                "default (4t+4local+windows)": move_set(poly)}
        for name, moves in sets.items():
            r = max_entropy_slack(poly, target_rel_mcse=None, max_draws=nd, seed=1, workers=1,
                                  moves=moves)
            n_kept = r.n_chains * (r.n_draws - r.n_warmup)
            work = ({"basis": poly.segment_work / poly.dim} if isinstance(moves, str) else
                    {k: moves.segment_work(k) for k in ("basis", "tree", "local", "window")
                     if (moves.kinds == k).any()})
            rows.append({"N": N, "dim": poly.dim, "moves": name, "n_moves": r.n_moves,
                         "work_per_move": (poly.segment_work / poly.dim if isinstance(
                             moves, str) else moves.segment_work()),
                         "ess_per_sweep": r.ess / n_kept,
                         "us_per_sweep": 1e6 * r.seconds_sampling / (r.n_chains * r.n_draws),
                         "ess_per_s": r.ess / r.seconds_sampling, "rhat": r.rhat,
                         "value": r.value, "mcse": r.mcse})
            print("  " + "  ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                   for k, v in rows[-1].items() if k not in ("N", "dim"))
                  + "  segment work by kind: " + ", ".join(f"{k} {v:.1f}" for k, v in
                                                          work.items()), flush=True)
    df = pd.DataFrame(rows)
    base = df[df.moves == "basis"].set_index("N")
    df["ess_per_s_vs_basis"] = df.ess_per_s / df.N.map(base.ess_per_s)
    with pd.option_context("display.width", 200, "display.precision", 4):
        print("\n" + df.drop(columns=["value", "mcse"]).to_string(index=False))
    save_table(df, args.out / "bench_moves.parquet", check=False)
    print(f"wrote {args.out / 'bench_moves.parquet'}; {time.process_time():.0f} CPU s")


if __name__ == "__main__":
    main()
