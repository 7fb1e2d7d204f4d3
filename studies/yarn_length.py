"""Study: yarn thresholds at length (paper Fig. 3b): does ``N lam_c`` tend to a number?

With ``m`` and ``r`` fixed, the ``m`` row offsets ``o_i`` are quenched randomness that
does not average out along the yarn, so ``N lam_c`` may tend to a distribution rather
than to the mean field's ``N lambda_c`` (:func:`polycone.theory.N_lambda_c`). The study
runs a grid of cells (model variant, ``m``, ``sigma``) x ``N`` at ``r = 2`` (defaults: the
baseline at ``m = 6`` with ``sigma = 0`` and 0.3, at ``m = 12`` and 24 with ``sigma = 0``,
and the uniform variant at ``m = 6``; ``N = 32 .. 4096``, 16384 with ``--huge``). Each
sample calls ``threshold(net, method=--method)`` (default ``'auto'``, which picks the
route) and records ``N lam_c``, whether it is pinned at a local lock (``lam_c`` exactly a
breakpoint ``2 / xi_c``), whether it never locks, the proof kind, the route taken
(``route``), seconds, the row offsets ``o_i / N`` (``offset_<i>``, from
``meta["row_offsets"]``), the network's fingerprint and its critical profile (below).
Then, per cell and N: median (order-statistic 95% interval), mean with SE, width
IQR/1.349 with a bootstrap error, local-lock and never-lock fractions with binomial
errors; and

* (a) ``width ~ N^p`` per cell: does the width shrink with N?
* (b) the distribution of ``N lam_c`` at the largest N of each cell (ECDF, histogram);
* (c) ``N lam_c`` against the offsets' smallest and largest circular gap: Spearman's
  rank correlation with a bootstrap error;
* (d) the median and the mean extrapolated in N (``a + b N^-omega``), then the limits
  against ``1/m``, each set against the mean field in units of its error;
* (e) the critical profile: each fibre's certified critical tensions (``T / <T>``, the
  threshold's state) against its own coordinate ``s = (e + 1/2) / (N + 1)``, in
  ``PROFILE_BINS`` bins, mirror-averaged (no end of a yarn fibre is special), averaged
  over samples at ``N >= --profile-N``, and its rms distance from the mean-field ``T(s)``.

Seeds: each (cell, N) gets its own root seed, ``SeedSequence([--seed, N, m, 1000 sigma,
variant]).generate_state(1)``, so the cells are independent and the fits' errors hold;
``--common-seeds`` gives every cell the root ``--seed`` (sample ``i`` then has nearly
the same offsets at every N). Sample ``i`` of a cell is the runner's child ``i``.

A threshold whose proven bracket does not close (``LPError``, a known failure of the LP
route on some yarns) is retried with ``exact=False`` (the LP bracket alone, certified at
``lam``, ``resolved`` False, the error kept in ``error``); one that fails that too is
``failed`` and counted apart (``n_failed``), never averaged. ``--collect`` runs nothing
and analyses every table on disk, so pieces with their own cells, N and sample counts
(several invocations, machines or days) make one result.

Outputs in ``--out`` (default ``results/yarn_length``): ``samples/*.jsonl`` (resumable:
kill and rerun continues, a larger ``--samples`` extends), ``samples.parquet``,
``summary.parquet``, ``pieces.tsv`` (seconds of each piece), ``yarn_length.json`` (the
fits and answers) and one figure per question, ``yarn_length_<a..e>.png``.

Run as ``python -m studies yarn_length [--quick]``.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from studies._common import check_builder, integer, parser, point_key, report, save_table
from studies._yarn_length_analysis import PROFILE_BINS

__all__ = ["CELLS", "cell_summary", "grid", "main", "offset_gaps", "run", "yarn_sample"]

#: The issue's cells at ``r = 2``: name -> (variant, m, sigma).
CELLS = {
    "m6": ("baseline", 6, 0.0),
    "m6s0.3": ("baseline", 6, 0.3),
    "m12": ("baseline", 12, 0.0),
    "m24": ("baseline", 24, 0.0),
    "uniform6": ("uniform", 6, 0.0),
}
FULL_N = [32, 64, 128, 256, 512, 1024, 2048, 4096]
QUICK_N = [16, 32, 64]
HUGE_N = 16384
#: Bins of the critical profile along each fibre's own coordinate s.
VARIANTS = ("baseline", "uniform")
#: Points with fewer samples on disk are left out of ``--collect`` (a piece cut short).
MIN_COLLECT = 5


# ------------------------------------------------------------------ one sample


def offset_gaps(offsets: np.ndarray) -> tuple[float, float]:
    """Smallest and largest gap between the sorted offsets ``o_i / N`` on the circle
    ``[0, 1)`` (the rows are periodic in N: fibre ends sit at ``o_i + j N``)."""
    o = np.sort(np.asarray(offsets, dtype=float) % 1.0)
    gaps = np.diff(np.r_[o, o[0] + 1.0])
    return float(gaps.min()), float(gaps.max())


def _profile(net, T: np.ndarray, bins: int) -> np.ndarray:
    """``T / <T>`` in ``bins`` equal bins of each fibre's ``s``, averaged over fibres.
    No end of a yarn fibre is special, so each fibre's state is first averaged with its
    mirror image (element ``e`` with ``N - e``), and the bins with theirs: the profile
    is the same for the network read with every fibre reversed."""
    f_of = np.repeat(np.arange(net.n_fibers), net.N + 1)
    e = np.arange(net.n_elements) - net.offsets[f_of]
    T = T / T.mean()
    T = (T + T[net.offsets[f_of] + net.N[f_of] - e]) / 2
    s = (e + 0.5) / (net.N[f_of] + 1)
    k = np.minimum((s * bins).astype(int), bins - 1)
    prof = np.bincount(k, weights=T, minlength=bins) / np.bincount(k, minlength=bins)
    return (prof + prof[::-1]) / 2


def _threshold(net, method: str):
    """``(result, error)``: the certified and proven threshold; where its bracket does not
    close (``LPError``, a known failure of the LP route) the LP bracket alone
    (``exact=False``: certified at ``lam``, ``lower`` proven, ``resolved`` False) with
    the error's text; ``(None, text)`` when that fails too."""
    from polycone import LPError, threshold

    try:
        return threshold(net, method=method), ""
    except LPError as exc:
        error = f"LPError: {str(exc).split(' (network:')[0]}"
    try:
        return threshold(net, method=method, exact=False), error
    except LPError as exc:
        return None, f"{error}; exact=False: {str(exc).split(' (network:')[0]}"


def yarn_sample(params: dict, seed: np.random.SeedSequence) -> dict:
    """One yarn's threshold record (see the module docstring); ``params``: ``N, m, r,
    sigma, variant, method``."""
    from ensembles.chains.store import network_fingerprint
    from polycone import yarn

    N, m = int(params["N"]), int(params["m"])
    net = yarn(N, m, int(params["r"]), sigma=params["sigma"], variant=params["variant"],
               seed=seed)
    t0 = time.perf_counter()
    res, error = _threshold(net, params["method"])
    seconds = time.perf_counter() - t0
    offsets = np.asarray(net.meta["row_offsets"], dtype=float) / N
    gmin, gmax = offset_gaps(offsets)
    rec = {"fingerprint": network_fingerprint(net), "min_gap": gmin, "max_gap": gmax,
           "failed": res is None, "resolved": bool(res is not None and res.resolved),
           "error": error}
    rec.update({f"offset_{i}": float(o) for i, o in enumerate(offsets)})
    if res is None:  # counted apart, never averaged
        return rec | {"N_lam_c": math.nan, "N_lam_c_lower": math.nan, "local_lock": False,
                      "never": False, "proof": "none", "route": "none", "n_solves": 0,
                      "seconds": seconds}
    never = res.status == "never_locks"
    # pinned at a local lock: lam_c is a breakpoint 2 / xi_c (placed exactly there)
    local = bool(not never and np.any(np.abs(2.0 / net.xi - res.lam) <= 1e-12 * res.lam))
    rec |= {"N_lam_c": N * res.lam, "N_lam_c_lower": N * res.lower, "local_lock": local,
            "never": never, "proof": res.proof, "route": res.method,
            "n_solves": res.n_solves}
    prof = np.full(PROFILE_BINS, np.nan) if never else _profile(net, res.T, PROFILE_BINS)
    rec.update({f"profile_{k}": float(v) for k, v in enumerate(prof)})
    rec["seconds"] = seconds
    return rec


# ------------------------------------------------------------------ the grid


def grid(cells: list[str], Ns: list[int], samples: int, samples_large: int,
         huge: int = 0) -> list[dict]:
    """The points ``{variant, m, sigma, N, n}`` in run order: N outermost (short yarns
    first, so an interrupted run has every cell at the small N)."""
    out = []
    for N in sorted(Ns) + ([HUGE_N] if huge else []):
        n = huge if N == HUGE_N and huge else (samples if N <= 1024 else samples_large)
        for name in cells:
            variant, m, sigma = CELLS[name]
            out.append({"cell": name, "variant": variant, "m": m, "sigma": sigma, "N": N,
                        "n": n})
    return out


def root_seed(seed: int, p: dict, common: bool) -> int:
    """The root seed of a (cell, N) point (see the module docstring)."""
    if common:
        return int(seed)
    key = [int(seed), int(p["N"]), int(p["m"]), int(round(1000 * p["sigma"])),
           VARIANTS.index(p["variant"])]
    return int(np.random.SeedSequence(key).generate_state(1)[0])


def _binomial(k: int, n: int) -> tuple[float, float, float]:
    """Fraction ``k/n``, its binomial SE and the upper end of its Wilson 95% interval
    (not 0 where no sample had it)."""
    from scipy import stats

    p = k / n
    hi = stats.binomtest(k, n).proportion_ci(0.95, method="wilson").high
    return p, math.sqrt(p * (1 - p) / n), float(hi)


def cell_summary(df: pd.DataFrame, seed: int = 0) -> dict:
    """Statistics of one (cell, N) sample table (columns ``N_lam_c``, ``local_lock``,
    ``never``, ``failed``, ``resolved``; failed samples are counted apart): median with
    its order-statistic interval and SE, mean with SE over
    locked samples, width IQR/1.349 with a bootstrap SE (None below 3 locked samples),
    local-lock and never-lock fractions with binomial SEs."""
    from ensembles import summarize_thresholds, threshold_widths

    failed = df.failed.astype(bool).to_numpy()
    unresolved = int(np.sum(~df.resolved.astype(bool).to_numpy() & ~failed))
    df = df[~failed]
    x = df.N_lam_c.to_numpy(float)
    s = summarize_thresholds(x, seed=seed)
    out = {"n": s.n, "n_failed": int(failed.sum()), "n_unresolved": unresolved,
           "median": s.median, "median_se": s.median_se, "median_lo95": s.median_lo,
           "median_hi95": s.median_hi, "mean": s.mean, "mean_se": s.se,
           "width": np.nan, "width_se": np.nan}
    if s.n_locked >= 3:
        w = threshold_widths(np.full(x.size, 1.0), x, seed=seed, robust=True).iloc[0]
        out["width"], out["width_se"] = float(w.width), float(w.se)
    for name in ("local_lock", "never"):
        p, se, hi = _binomial(int(df[name].sum()), len(df))
        out.update({f"{name}_frac": p, f"{name}_se": se, f"{name}_hi95": hi})
    out.update({"task_seconds": float(df.seconds.sum()),
                "seconds_median": float(df.seconds.median()),
                "routes": ",".join(sorted(set(df.route))),
                "proofs": ",".join(sorted(set(df.proof)))})
    return out


def _summary_row(cell: str, p: dict, df: pd.DataFrame, root: int, wall: float,
                 new: int) -> dict:
    return {"cell": cell, **p, **cell_summary(df, seed=root % 2**31), "seconds": wall,
            "new_samples": new}


def collect(out: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every point on disk in ``out/samples`` (runs of several invocations, e.g. pieces
    with their own cells, N and sample counts), as ``run_points`` returns them, less
    points with fewer than ``MIN_COLLECT`` samples; wall seconds are in ``pieces.tsv``,
    NaN here."""
    from ensembles import read_results

    names = {v: k for k, v in CELLS.items()}
    tables, rows = [], []
    for path in sorted((out / "samples").glob("*.jsonl")):
        header, df = read_results(path)
        p = header["params"]
        cell = names.get((p["variant"], p["m"], p["sigma"]))
        if cell is None or len(df) < MIN_COLLECT:
            print(f"left out {path.name}: {len(df)} samples (< {MIN_COLLECT} or not a cell)")
            continue
        df.insert(0, "cell", cell)
        tables.append(df)
        rows.append(_summary_row(cell, p, df, header["root_seed"], math.nan, 0))
    if not tables:
        raise FileNotFoundError(f"no samples of the study's cells in {out / 'samples'}")
    order = {c: i for i, c in enumerate(CELLS)}
    summary = pd.DataFrame(rows).sort_values(["N", "cell"], key=lambda c: c.map(order)
                                             if c.name == "cell" else c)
    return pd.concat(tables, ignore_index=True), summary.reset_index(drop=True)


def _on_disk(path: Path) -> int:
    from ensembles import read_results

    return len(read_results(path)[1]) if path.exists() and path.stat().st_size else 0


def run_points(out: Path, points: list[dict], seed: int, method: str, common: bool,
               workers: int | None, progress: bool = True) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Run (or resume) every point; returns ``(samples, summary)``. Each piece's
    seconds and new-sample count go to ``pieces.tsv`` and stdout."""
    from ensembles import run_ensemble

    (out / "samples").mkdir(parents=True, exist_ok=True)
    tables, rows = [], []
    for q in points:
        p = {k: q[k] for k in ("variant", "m", "sigma", "N")} | {"r": 2, "method": method}
        path = out / "samples" / f"{point_key(p)}.jsonl"
        before, t1 = _on_disk(path), time.perf_counter()
        root = root_seed(seed, p, common)
        df = run_ensemble(yarn_sample, p, q["n"], root, path=path, workers=workers,
                          desc=f"{q['cell']} N={q['N']}", progress=progress)
        wall = time.perf_counter() - t1
        df.insert(0, "cell", q["cell"])
        tables.append(df)
        rows.append(_summary_row(q["cell"], p, df, root, wall, q["n"] - before))
        line = (f"{q['cell']}\t{q['N']}\t{q['n']}\t{q['n'] - before}\t{wall:.1f}\t"
                f"{df.seconds.sum():.1f}")
        with open(out / "pieces.tsv", "a") as f:
            f.write(line + "\n")
        print(f"piece {q['cell']} N={q['N']}: {q['n']} samples ({q['n'] - before} new) in "
              f"{wall:.1f} s wall, {df.seconds.sum():.1f} s in threshold", flush=True)
    return pd.concat(tables, ignore_index=True), pd.DataFrame(rows)


# ------------------------------------------------------------------ CLI


def _parser():
    ap = parser("yarn_length", __doc__)
    ap.add_argument("--quick", action="store_true",
                    help="N = 16, 32, 64, 12 samples, cells m6 and uniform6 (under a minute)")
    ap.add_argument("--cells", nargs="+", choices=list(CELLS), default=None,
                    help="cells to run (default all; quick: m6 uniform6)")
    ap.add_argument("--N", type=integer(4), nargs="+", help="yarn lengths (default "
                    "32 .. 4096; quick 16 32 64)")
    ap.add_argument("--samples", type=integer(3), default=None,
                    help="samples per cell at N <= 1024 (default 400; quick 12)")
    ap.add_argument("--samples-large", type=integer(3), default=100,
                    help="samples per cell at N > 1024 (default 100)")
    ap.add_argument("--huge", type=integer(0), default=0, metavar="N_SAMPLES",
                    help=f"also N = {HUGE_N} with this many samples (default 0: none)")
    ap.add_argument("--method", default="auto",
                    help="threshold route passed to polycone.threshold (default 'auto')")
    ap.add_argument("--profile-N", type=integer(4), default=1024,
                    help="critical profile on the samples at N >= this (default 1024; "
                         "where no cell reaches it: the largest N run, labelled so)")
    ap.add_argument("--collect", action="store_true",
                    help="run nothing: analyse every table in --out/samples (pieces "
                         "run by several invocations)")
    ap.add_argument("--common-seeds", action="store_true",
                    help="one root seed for every cell (correlated across N)")
    ap.add_argument("--workers", type=integer(1), default=None,
                    help="processes (default: all cores)")
    return ap


def _check_method(ap, method: str) -> None:
    """A route that ``threshold`` does not know is a flag error, before any work."""
    from polycone import threshold, yarn

    try:
        threshold(yarn(4, 2, 2, seed=0), method=method)
    except ValueError as exc:
        ap.error(f"argument --method: {exc}")


def main(argv: list[str] | None = None) -> None:
    """Run the study (see the module docstring)."""
    from polycone import yarn

    ap = _parser()
    args = ap.parse_args(argv)
    cells = args.cells or (["m6", "uniform6"] if args.quick else list(CELLS))
    Ns = args.N or (QUICK_N if args.quick else FULL_N)
    samples = args.samples or (12 if args.quick else 400)
    for name in cells:
        variant, m, sigma = CELLS[name]
        check_builder(ap, yarn, {"N": "--N"}, N=min(Ns), m=m, r=2, sigma=sigma,
                      variant=variant)
    _check_method(ap, args.method)
    if args.collect:
        if not (args.out / "samples").is_dir():
            ap.error(f"argument --collect: no folder {args.out / 'samples'} to analyse")
        run(args.out, [], args.seed, args.method, args.common_seeds, args.workers,
            args.profile_N, progress=args.progress)
        return
    run(args.out, grid(cells, Ns, samples, args.samples_large, args.huge), args.seed,
        args.method, args.common_seeds, args.workers, args.profile_N, progress=args.progress)


def run(out: Path, points: list[dict], seed: int, method: str, common: bool,
        workers: int | None, profile_N: int, progress: bool = True,
        figures: bool = True) -> dict:
    """The study's computation and outputs (``points`` empty: those on disk); returns
    the analyses."""
    from studies import _yarn_length_analysis as an

    t0 = time.perf_counter()
    samples, summary = (run_points(out, points, seed, method, common, workers, progress)
                        if points else collect(out))
    save_table(samples, out / "samples.parquet")
    save_table(summary, out / "summary.parquet")
    res = an.analyse(samples, summary, profile_N, seed)
    public = {k: v for k, v in res.items() if not k.startswith("_")}
    (out / "yarn_length.json").write_text(json.dumps(public, indent=1, default=float))
    if figures:
        an.figures(samples, summary, res, out)
    cols = ["cell", "N", "n", "median", "median_se", "mean", "mean_se", "width", "width_se",
            "local_lock_frac", "never_frac", "seconds_median", "seconds"]
    with pd.option_context("display.width", 200, "display.precision", 4):
        print(summary[cols].to_string(index=False))
    for line in res["answers"].values():
        print(line)
    report(out, t0)
    return res


if __name__ == "__main__":
    main()
