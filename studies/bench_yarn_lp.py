"""Benchmark: yarn thresholds by the interior-point route (polycone.ipm) against the
HiGHS route, on ``yarn(N, m, 2, seed=3)``, in one run.

For each N it times ``threshold(net, method='ipm')`` (Clarabel, then the face's exact
finish, or, where the interior point cannot prove, HiGHS from its crossover basis:
route ``ipm>highs``, with the crossover's seconds) and, up to ``--lp-max``,
``threshold(net, method='lp')`` (HiGHS from cold), and prints ``N lam_c``, the
route taken, the proof, the solves, the seconds, the ratio and the relative
difference, and the cost-law exponent of the interior-point route fitted over the N
run (m = 6). The table goes to ``--out``/``bench_yarn_lp.parquet`` (vocabulary names:
``seconds`` the interior-point route, ``lp_seconds`` the HiGHS route,
``lp_seconds_over_seconds`` their ratio, ``crossover_seconds``, ``rel_diff``).
Run as ``python -m studies bench_yarn_lp``.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd

from polycone import tension_cone, threshold, yarn
from studies._common import integer, parser, save_table, start


def row(N: int, m: int, lp: bool) -> dict:
    net = yarn(N, m, 2, seed=3)
    t = time.perf_counter()
    r = threshold(net, method="ipm")
    sec = time.perf_counter() - t
    ok = r.check is not None and tension_cone(net).check(r.T, r.lam).ok
    hand = r.meta.get("ipm_handover")
    route = "ipm>highs" if hand is not None else r.method
    out = {"N": N, "m": m, "n_elements": net.n_elements, "N_lam_c": N * r.lam,
           "route": route, "proof": r.proof, "certified": ok, "resolved": r.resolved,
           "n_solves": r.n_solves,
           "crossover_seconds": math.nan if hand is None else hand["crossover_s"],
           "seconds": sec}
    if lp:
        t = time.perf_counter()
        ref = threshold(net, method="lp")
        lp_s = time.perf_counter() - t
        out.update(lp_seconds=lp_s, lp_seconds_over_seconds=lp_s / sec,
                   rel_diff=abs(ref.lam - r.lam) / ref.lam)
    return out


def main(argv: list[str] | None = None) -> None:
    ap = parser("bench_yarn_lp", __doc__)
    ap.add_argument("--N", type=integer(8), nargs="+",
                    default=[128, 256, 512, 1024, 2048, 4096])
    ap.add_argument("--lp-max", type=integer(0), default=1024,
                    help="run the HiGHS route up to this N (it costs about N^2.6)")
    ap.add_argument("--m24", type=integer(0), default=1024,
                    help="also this N at m = 24 (0: skip)")
    ap.add_argument("--lp-max-m24", type=integer(0), default=0,
                    help="the HiGHS route at m = 24 up to this N (default 0: not run)")
    args = start(ap.parse_args(argv))
    threshold(yarn(64, 6, 2, seed=1), method="ipm")  # load clarabel, flint: not timed
    threshold(yarn(16, 6, 2, seed=1), method="lp")
    rows = []
    for N in args.N:
        rows.append(row(N, 6, N <= args.lp_max))
        print(pd.DataFrame(rows[-1:]).to_string(index=False), flush=True)
    if args.m24:
        rows.append(row(args.m24, 24, args.m24 <= args.lp_max_m24))
        print(pd.DataFrame(rows[-1:]).to_string(index=False), flush=True)
    df = pd.DataFrame(rows)
    six = df[df.m == 6]
    print()
    if len(six) >= 2:
        slope = np.polyfit(np.log(six.N), np.log(six.seconds), 1)[0]
        print(f"cost law of the interior-point route over N = {six.N.min()}..{six.N.max()}: "
              f"seconds ~ N^{slope:.2f}")
    with pd.option_context("display.width", 200, "display.precision", 4):
        print(df.to_string(index=False))
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"wrote {save_table(df, args.out / 'bench_yarn_lp.parquet')}")


if __name__ == "__main__":
    main()
