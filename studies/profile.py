"""Study: mean tension along a fiber just above threshold (paper Fig. 4).

For each sample of the model (default: the baseline abstract yarn, m = 6, r = 2; or
``--model self_coupled``) it finds the sample's own threshold ``lam_c``, then the
tensions at ``lam = (1 + --eps) lam_c`` (default ``eps = 1e-3``) from the **max-slack
LP** (:func:`polycone.maxslack.max_slack`, ``<T> = 1`` per sample), or with
``--state certificate`` the threshold certificate itself (the LP's tensions at
``lam_c``, also ``<T> = 1``).

Position: element ``e`` of a fiber with ``N`` contacts (``e = 0..N``) covers the
fraction ``[e, e+1] / (N+1)`` of the fiber, so its position is its midpoint
``s = (e + 1/2) / (N + 1)``. The profile is the mean of ``T`` at each ``e`` over all
fibers of all samples, with its standard error over samples, divided by its mean over
``e``; the mean-field ``critical_profile(s)`` at the same points is normalized the same
way (unit mean), so the two are compared without a free parameter. Both ends are free
(``T = 0``).

Outputs in ``--out`` (default ``results/profile``): ``profile.parquet`` (one row per
element position: ``e, s, T_mean, T_se, mean_field``), ``elements.parquet`` (every
interior element's ``T / <T>``, with sample and fiber), ``profile.png`` (the profile
with the mean-field curve; the distribution of element tensions, log scale).

Run as ``python -m studies profile [--quick]``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

from polycone import self_coupled_fiber, yarn
from polycone.seeds import sample_seed
from studies._common import (
    Modes,
    by_mode,
    check_builder,
    figure,
    integer,
    parser,
    real,
    report,
    save,
    save_table,
)

__all__ = ["MODES", "main", "sample_tensions"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "N": (32, 64, "fibre length N"),
    "samples": (12, 200, "samples"),
}


def sample_tensions(model: str, N: int, sigma: float, eps: float, state: str,
                    seed: np.random.SeedSequence) -> tuple[np.ndarray, float]:
    """Tensions of one sample as ``(n_fibers, N + 1)`` at ``<T> = 1``, and ``N lam_c``."""
    from polycone import self_coupled_fiber, threshold, yarn
    from polycone.maxslack import max_slack
    from polycone.seeds import network_seed

    seed = network_seed(seed)
    if model == "yarn":
        net = yarn(N, 6, 2, sigma=sigma, seed=seed)
    else:
        net = self_coupled_fiber(N, sigma=sigma, seed=seed)
    # the bracket need only be narrow against eps (an older lp.py also failed to
    # converge at the default 1e-9 on one yarn sample; fixed upstream since)
    th = threshold(net, rtol=min(1e-6, 1e-3 * eps))
    if th.status != "locked":
        return np.full((net.n_fibers, N + 1), np.nan), np.inf
    T = th.T if state == "certificate" else max_slack(net, (1 + eps) * th.lam).T
    T = T / T.mean()
    return T.reshape(net.n_fibers, N + 1), N * th.lam


def _figure(prof: pd.DataFrame, elems: pd.DataFrame, title: str, path: Path) -> None:
    from polycone.theory import critical_profile

    fig, axes = figure(2, (12, 4.6))
    ax = axes[0]
    ax.errorbar(prof.s, prof.T_mean, yerr=prof.T_se, fmt="o", ms=3, capsize=2,
                label="LP, mean over fibers and samples")
    s = np.linspace(0, 1, 401)
    mf = critical_profile(s)
    ax.plot(s, mf / prof.mean_field_norm.iloc[0], "k-", lw=1.2,
            label=r"mean field $T(s)$ at $\Lambda_c$")
    ax.set(xlabel="fractional position s along the fiber",
           ylabel="T / (mean over positions)", title=title)
    ax.legend(fontsize=8)
    ax = axes[1]
    pos = elems[elems.T_rel > 0]
    ax.hist(pos.T_rel, bins=60, density=True, histtype="step", lw=1.2)
    ax.set_yscale("log")
    zero = float((elems.T_rel == 0).mean())
    ax.set(xlabel=r"element tension $T/\langle T\rangle$",
           title=f"distribution of element tensions ({zero:.0%} of interior elements at 0)")
    save(fig, path)


def _args(argv: list[str] | None):
    ap = parser("profile", __doc__)
    ap.add_argument("--quick", action="store_true", help="N = 32, 12 samples (seconds)")
    ap.add_argument("--N", type=integer(2), default=None,
                    help="fiber length (default 64; quick 32)")
    ap.add_argument("--samples", type=integer(1), default=None, help="default 200; quick 12")
    ap.add_argument("--model", choices=("yarn", "self_coupled"), default="yarn")
    ap.add_argument("--sigma", type=real(0), default=0.0)
    ap.add_argument("--eps", type=real(0, open_min=True), default=1e-3,
                    help="lam = (1 + eps) lam_c")
    ap.add_argument("--state", choices=("max_slack", "certificate"), default="max_slack")
    args = ap.parse_args(argv)
    by_mode(args, MODES)
    N = args.N
    if args.model == "yarn":  # the study's yarn is m = 6, r = 2 (sample_tensions)
        check_builder(ap, yarn, {"N": "--N", "sigma": "--sigma"}, N=N, m=6, r=2,
                      sigma=args.sigma)
    else:
        check_builder(ap, self_coupled_fiber, {"N": "--N", "sigma": "--sigma"}, N=N,
                      sigma=args.sigma)
    return args


def main(argv: list[str] | None = None) -> None:
    """Run the study (see the module docstring)."""
    from polycone.theory import critical_profile

    args = _args(argv)
    N = args.N
    t0 = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    n = args.samples
    per_sample, elem_rows, n_lam = [], [], []
    for i in range(n):
        T, nl = sample_tensions(args.model, N, args.sigma, args.eps, args.state,
                                sample_seed(args.seed, i))
        if not np.isfinite(nl):
            continue  # never locks: no supercritical state, counted below
        n_lam.append(nl)
        per_sample.append(T.mean(axis=0))
        inner = T[:, 1:-1]
        elem_rows.append(pd.DataFrame({
            "sample": i, "fiber": np.repeat(np.arange(T.shape[0]), N - 1),
            "e": np.tile(np.arange(1, N), T.shape[0]), "T_rel": inner.ravel()}))
    prof_s = np.array(per_sample)  # (samples, N + 1): fiber means per sample
    e = np.arange(N + 1)
    s = (e + 0.5) / (N + 1)
    mean = prof_s.mean(axis=0)
    se = prof_s.std(axis=0, ddof=1) / np.sqrt(len(prof_s)) if len(prof_s) > 1 else np.nan * mean
    norm = mean.mean()
    mf = critical_profile(s)
    prof = pd.DataFrame({
        "model": args.model, "N": N, "sigma": args.sigma, "eps": args.eps,
        "state": args.state, "e": e, "s": s, "T_mean": mean / norm, "T_se": se / norm,
        "mean_field": mf / mf.mean(), "mean_field_norm": mf.mean(),
        "n_samples": len(prof_s), "n_never": n - len(prof_s)})
    elems = pd.concat(elem_rows, ignore_index=True)
    save_table(prof, args.out / "profile.parquet")
    save_table(elems, args.out / "elements.parquet")
    title = (f"{args.model} N={N}, {len(prof_s)} samples, {args.state} at "
             f"lam = (1+{args.eps:g}) lam_c")
    _figure(prof, elems, title, args.out / "profile.png")
    dev = np.abs(prof.T_mean - prof.mean_field)
    print(f"{title}: N lam_c = {np.mean(n_lam):.3f} +- "
          f"{np.std(n_lam, ddof=1) / np.sqrt(len(n_lam)):.3f}")
    print(f"profile vs mean field (both unit mean): max |diff| = {dev.max():.3f}, "
          f"rms = {np.sqrt(np.mean(dev**2)):.3f}, max T_se = {prof.T_se.max():.3f}")
    report(args.out, t0, ("", prof.iloc[::max(1, N // 16)],
                          ["e", "s", "T_mean", "T_se", "mean_field"]))


if __name__ == "__main__":
    main()
