"""Benchmark of the mean-field solver: grid size versus wall time versus error.

Errors are against exact values: ``Lambda_c = 4 x0^2`` for ``psi = sgn(s' - s)`` and the
Dawson closed form for stretch and slip (``w = 0.2``). Times are medians of ``--repeats``
solves without the built-in error estimate (which doubles the cost).

Run as ``python -m studies bench_theory`` or ``python -m studies.bench_theory``.
"""

from __future__ import annotations

import time

import numpy as np

from polycone import theory as th
from studies._common import integer, parser

__all__ = ["main"]


def _cases(quick: bool) -> list[tuple[str, th.Kernel, float, int, int]]:
    """(label, kernel, exact Lambda, p, panels)."""
    crit, w = th.critical_kernel(), 0.2
    ss, L_ss = th.stretch_slip_kernel(w), float(th.stretch_slip_Lambda(w))
    ps = (4, 8, 12, 16) if quick else (4, 6, 8, 10, 12, 16, 20)
    ms = (4, 8, 16) if quick else (4, 8, 16, 32, 64)
    cases = [("sgn p-refine", crit, th.Lambda_c(), p, 1) for p in ps]
    cases += [("sgn h-refine p=3", crit, th.Lambda_c(), 3, m) for m in ms]
    cases += [(f"stretch_slip w={w} p-refine", ss, L_ss, p, 4) for p in ps]
    cases += [(f"stretch_slip w={w} h-refine p=3", ss, L_ss, 3, m) for m in ms]
    return cases


def main(argv: list[str] | None = None) -> None:
    """Print the benchmark table (see module docstring)."""
    ap = parser("bench_theory", __doc__, out=False)
    ap.add_argument("--repeats", type=integer(1), default=7, help="timed solves per row (median)")
    ap.add_argument("--quick", action="store_true", help="fewer rows and repeats")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    repeats = min(args.repeats, 3) if args.quick else args.repeats
    print(f"{'case':34s} {'p':>3s} {'panels':>6s} {'n':>5s} {'median s':>10s} "
          f"{'|dLambda|/Lambda':>17s} {'order':>6s}")
    prev = None
    for label, kernel, exact, p, m in _cases(args.quick):
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            sol = th.solve_mean_field(kernel, p=p, panels=m, estimate_error=False)
            times.append(time.perf_counter() - t0)
        err = abs(sol.Lambda / exact - 1)
        # Observed h-order between consecutive panel doublings of the same case.
        order = ""
        if prev and prev[0] == label and "h-refine" in label and err > 0 and prev[1] > 0:
            order = f"{np.log2(prev[1] / err):6.2f}"
        prev = (label, err)
        print(f"{label:34s} {p:3d} {m:6d} {sol.n:5d} {np.median(times):10.5f} "
              f"{err:17.3e} {order:>6s}")


if __name__ == "__main__":
    main()
