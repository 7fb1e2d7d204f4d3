"""The analyses (a)-(e) and figures of :mod:`studies.yarn_length` (see its docstring).

Every fit uses :mod:`ensembles.disorder` (``fit_width``, ``extrapolate``, ``compare``);
the profile distance is :func:`studies.long_fibre.profile_distance`.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from studies._common import figure, save

#: Bins of the critical profile along each fibre (mirror-averaged), for both the
#: per-sample record and its analysis.
PROFILE_BINS = 16

__all__ = ["analyse", "figures", "rank_correlation"]


def _ok(v) -> bool:
    return v is not None and bool(np.isfinite(v))


def width_fits(summary: pd.DataFrame) -> dict:
    """(a) ``width = A N^p`` per cell over its sizes with a finite, positive width (three
    sizes at least, so that the fit has a chi2)."""
    from ensembles import fit_width

    out = {}
    for cell, sub in summary.groupby("cell", sort=False):
        sub = sub[np.isfinite(sub.width) & (sub.width > 0) & (sub.width_se > 0)]
        if len(sub) < 3:
            continue
        f = fit_width(sub.N.to_numpy(float), sub.width.to_numpy(), sub.width_se.to_numpy())
        out[cell] = {"p": f.exponent, "p_se": f.exponent_se, "chi2_dof": f.fit.chi2_dof,
                     "N": [int(n) for n in sub.N]}
    return out


def rank_correlation(x: np.ndarray, y: np.ndarray, rng: np.random.Generator,
                     n_boot: int = 400) -> tuple[float, float]:
    """Spearman's rank correlation of ``x`` and ``y`` and its bootstrap SE over pairs
    (``inf``, a yarn that never locks, ranks above every finite value)."""
    from scipy import stats

    x, y = np.asarray(x, float), np.asarray(y, float)
    rho = float(stats.spearmanr(x, y).statistic)
    idx = rng.integers(0, x.size, size=(n_boot, x.size))
    with warnings.catch_warnings():  # a resample of tied values has no rho: left out
        warnings.simplefilter("ignore", stats.ConstantInputWarning)
        boot = [stats.spearmanr(x[i], y[i]).statistic for i in idx]
    boot = np.asarray(boot, float)
    return rho, float(np.nanstd(boot, ddof=1))


def offset_correlations(samples: pd.DataFrame, rng: np.random.Generator) -> list[dict]:
    """(c) Per (cell, N) with >= 10 samples: rank correlation of ``N lam_c`` with the
    smallest and the largest circular gap of the row offsets."""
    rows = []
    for (cell, N), sub in samples.groupby(["cell", "N"], sort=False):
        if len(sub) < 10:
            continue
        row = {"cell": cell, "N": int(N), "n": len(sub)}
        for gap in ("min_gap", "max_gap"):
            rho, se = rank_correlation(sub[gap].to_numpy(), sub.N_lam_c.to_numpy(), rng)
            row.update({f"rho_{gap}": rho, f"rho_{gap}_se": se})
        rows.append(row)
    return rows


def _extrapolate(N: np.ndarray, v: np.ndarray, se: np.ndarray) -> dict | None:
    """``a + b N^-omega``: omega fitted from 5 sizes on (4 leave one degree of freedom,
    and omega runs to its bounds), fixed at 1 below (labelled)."""
    from ensembles import extrapolate
    from polycone import theory

    good = np.isfinite(v) & np.isfinite(se) & (se > 0)
    N, v, se = N[good], v[good], se[good]
    if N.size < 2:
        return None
    free = N.size >= 5
    fit = extrapolate(N, v, se) if free else extrapolate(N, v, se, omega=1.0)
    c = fit.compare(theory.N_lambda_c())
    return {"a": fit.a, "a_se": fit.a_se, "omega": fit.omega,
            "omega_rule": "fitted" if free else "fixed at 1", "chi2_dof": fit.chi2_dof,
            "z_mean_field": c.z, "N": [int(n) for n in N]}


def extrapolations(summary: pd.DataFrame) -> dict:
    """(d) The median and the mean of each cell to N -> infinity; then the baseline
    ``sigma = 0`` limits against ``1/m`` (``a + b/m``), and, at each N where two or more
    of those ``m`` were run, the values at that N against ``1/m``."""
    out: dict = {"in_N": {}, "in_m": {}, "in_m_at_N": {}}
    for cell, sub in summary.groupby("cell", sort=False):
        sub = sub.sort_values("N")
        for stat in ("median", "mean"):
            r = _extrapolate(sub.N.to_numpy(float), sub[stat].to_numpy(float),
                             sub[f"{stat}_se"].to_numpy(float))
            if r is not None:
                out["in_N"].setdefault(cell, {})[stat] = r
    base = summary[(summary.variant == "baseline") & (summary.sigma == 0)]
    for stat in ("median", "mean"):
        lim = [(int(m), out["in_N"][c][stat]) for c, m in
               base.groupby("cell", sort=False).m.first().items()
               if stat in out["in_N"].get(c, {})]
        if len(lim) >= 2:
            m = np.array([x[0] for x in lim], float)
            r = _extrapolate(m, np.array([x[1]["a"] for x in lim]),
                             np.array([x[1]["a_se"] for x in lim]))
            out["in_m"][stat] = r | {"m": [int(v) for v in m]} if r else None
        for N, sub in base.groupby("N"):
            if sub.m.nunique() >= 2:
                r = _extrapolate(sub.m.to_numpy(float), sub[stat].to_numpy(float),
                                 sub[f"{stat}_se"].to_numpy(float))
                if r is not None:
                    out["in_m_at_N"].setdefault(stat, {})[int(N)] = r | {
                        "m": [int(v) for v in sub.m]}
    return out


def profiles(samples: pd.DataFrame, profile_N: int, rng: np.random.Generator):
    """(e) Per (cell, N): the mean critical profile of the locked samples and its rms
    distance from the mean-field ``T(s)`` (``studies.long_fibre.profile_distance``);
    ``selected`` marks N >= ``profile_N`` (else the largest N of the cell, labelled)."""
    from studies.long_fibre import _mean_field_bins, profile_distance

    ref = _mean_field_bins(PROFILE_BINS)
    cols = [f"profile_{k}" for k in range(PROFILE_BINS)]
    prof, dist = [], []
    for (cell, N), sub in samples.groupby(["cell", "N"], sort=False):
        P = sub.loc[~sub.never.astype(bool), cols].to_numpy(float)
        if P.shape[0] < 3:
            continue
        largest = N == samples.N[samples.cell == cell].max()
        sel = bool(N >= profile_N or (largest and samples.N.max() < profile_N))
        dist.append({"cell": cell, "N": int(N), "m": int(sub.m.iloc[0]), "n": P.shape[0],
                     "selected": sel, **profile_distance(P, ref, rng)})
        prof.append(pd.DataFrame({"cell": cell, "N": int(N), "selected": sel,
                                  "s": (np.arange(PROFILE_BINS) + 0.5) / PROFILE_BINS,
                                  "T_mean": P.mean(axis=0),
                                  "T_se": P.std(axis=0, ddof=1) / math.sqrt(P.shape[0]),
                                  "mean_field": ref}))
    return (pd.concat(prof, ignore_index=True) if prof else pd.DataFrame()), pd.DataFrame(dist)


def analyse(samples: pd.DataFrame, summary: pd.DataFrame, profile_N: int, seed: int) -> dict:
    """All analyses and their one-line answers (see :mod:`studies.yarn_length`)."""
    from polycone import theory

    rng = np.random.default_rng(seed)
    samples = samples[~samples.failed.astype(bool)]  # counted in the summary, not used
    res: dict = {"mean_field_N_lambda_c": theory.N_lambda_c(),
                 "n_samples": int(len(samples)), "widths": width_fits(summary),
                 "offsets": offset_correlations(samples, rng),
                 "extrapolations": extrapolations(summary)}
    prof, dist = profiles(samples, profile_N, rng)
    res["profile"] = dist.to_dict(orient="records")
    res["largest"] = {c: _largest(samples, summary, c) for c in summary.cell.unique()}
    res["answers"] = _answers(res, summary)
    res["_profile_frame"] = prof
    return res


def _largest(samples: pd.DataFrame, summary: pd.DataFrame, cell: str) -> dict:
    """(b) Quantiles of ``N lam_c`` at the largest N of a cell."""
    N = int(summary.N[summary.cell == cell].max())
    x = samples.N_lam_c[(samples.cell == cell) & (samples.N == N)].to_numpy(float)
    q = np.quantile(x, [0.1, 0.25, 0.5, 0.75, 0.9])
    return {"N": N, "n": int(x.size), **{f"q{int(100 * p)}": float(v) for p, v in
                                         zip((0.1, 0.25, 0.5, 0.75, 0.9), q, strict=True)},
            "frac_above_8": float(np.mean(x > 8)), "max": float(np.max(x))}


def _pm(v: float, se: float, fmt: str = ".2f") -> str:
    return f"{v:{fmt}} +- {se:{fmt}}" if _ok(se) else f"{v:{fmt}}"


def _answers(res: dict, summary: pd.DataFrame) -> dict:
    """One sentence per question, from the numbers in ``res``."""
    ans = {}
    w = res["widths"]
    ans["a"] = "(a) width ~ N^p: " + ("; ".join(
        f"{c}: p = {_pm(f['p'], f['p_se'])} over N = {f['N'][0]}..{f['N'][-1]}"
        for c, f in w.items()) or "fewer than three sizes with a width in every cell")
    ans["b"] = "(b) N lam_c at the largest N: " + "; ".join(
        f"{c} (N = {d['N']}, n = {d['n']}): quartiles {d['q25']:.2f}, {d['q50']:.2f}, "
        f"{d['q75']:.2f}, {100 * d['frac_above_8']:.0f}% above 8, max {d['max']:.2f}"
        for c, d in res["largest"].items())
    off = pd.DataFrame(res["offsets"])
    ans["c"] = "(c) Spearman rho(N lam_c, offsets' smallest gap): " + ("; ".join(
        f"{r.cell} N = {r.N}: {_pm(r.rho_min_gap, r.rho_min_gap_se)} (largest gap "
        f"{_pm(r.rho_max_gap, r.rho_max_gap_se)})" for r in off.itertuples())
        if len(off) else "no point with 10 samples")
    ans["d"] = _answer_d(res["extrapolations"], res["mean_field_N_lambda_c"])
    d = pd.DataFrame(res["profile"])
    sel = d[d.selected] if len(d) else d
    ans["e"] = "(e) critical profile rms from mean-field T(s): " + ("; ".join(
        f"{r.cell} N = {r.N}: {_pm(r.rms, r.rms_se, '.3f')} (noise {r.noise_rms:.3f})"
        for r in sel.itertuples()) if len(sel) else "no locked samples")
    return ans


def _answer_d(ex: dict, mf: float) -> str:
    parts = [f"{c} {s}: {_pm(r['a'], r['a_se'])} (omega = {r['omega']:.2f}, "
             f"{r['omega_rule']}; {r['z_mean_field']:+.1f} SE from {mf:.3f})"
             for c, d in ex["in_N"].items() for s, r in d.items()]
    for s, r in ex["in_m"].items():
        if r:
            parts.append(f"m -> inf of the {s} limits: {_pm(r['a'], r['a_se'])} "
                         f"({r['z_mean_field']:+.1f} SE)")
    for s, byN in ex["in_m_at_N"].items():
        for N, r in byN.items():
            parts.append(f"{s} at N = {N} over m = {r['m']}, m -> inf: "
                         f"{_pm(r['a'], r['a_se'])} ({r['z_mean_field']:+.1f} SE)")
    return "(d) extrapolations: " + ("; ".join(parts) or "fewer than two sizes per cell")


# ------------------------------------------------------------------ figures


def figures(samples: pd.DataFrame, summary: pd.DataFrame, res: dict, out: Path) -> list[Path]:
    """One figure per question: ``yarn_length_a.png`` .. ``yarn_length_e.png``."""
    return [_fig_a(summary, res, out / "yarn_length_a.png"),
            _fig_b(samples, res, out / "yarn_length_b.png"),
            _fig_c(samples, res, out / "yarn_length_c.png"),
            _fig_d(summary, res, out / "yarn_length_d.png"),
            _fig_e(res, out / "yarn_length_e.png")]


def _fig_a(summary, res, path):
    fig, axes = figure(2, (13, 5))
    for cell, sub in summary.groupby("cell", sort=False):
        sub = sub.sort_values("N")
        pos = sub[sub.width > 0]  # a width of 0 (all samples on one local lock): not drawn
        axes[0].errorbar(pos.N, pos.width, yerr=pos.width_se, marker="o", capsize=3,
                         label=cell + (f": p = {res['widths'][cell]['p']:.2f}"
                                       if cell in res["widths"] else ""))
        axes[1].errorbar(sub.N, sub.local_lock_frac, yerr=sub.local_lock_se, marker="s",
                         capsize=3, label=f"{cell} local lock")
        axes[1].errorbar(sub.N, sub.never_frac, yerr=sub.never_se, marker="x", ls=":",
                         capsize=3, label=f"{cell} never")
    axes[0].set(xscale="log", yscale="log" if (summary.width > 0).any() else "linear",
                xlabel="N", ylabel=r"IQR$/1.349$ of $N\lambda_c$", title="(a) width against N")
    axes[1].set(xscale="log", xlabel="N", ylabel="fraction", title="local-lock, never-lock")
    return _legends(fig, axes, path)


def _legends(fig, axes, path, **kw):
    """Legends on the panels that have labelled artists; then save."""
    for ax in axes:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=kw.get("fontsize", 7), ncol=kw.get("ncol", 1))
    return save(fig, path)


def _fig_b(samples, res, path):
    import seaborn as sns

    fig, axes = figure(2, (13, 5))
    big = pd.concat([samples[(samples.cell == c) & (samples.N == d["N"])]
                     for c, d in res["largest"].items()])
    big = big.assign(label=[f"{c} N={n}" for c, n in zip(big.cell, big.N, strict=True)])
    fin = big[np.isfinite(big.N_lam_c)]
    sns.ecdfplot(data=fin, x="N_lam_c", hue="label", ax=axes[0])
    sns.histplot(data=fin, x="N_lam_c", hue="label", element="step", fill=False,
                 stat="density", common_norm=False, ax=axes[1])
    for ax in axes:
        ax.axvline(res["mean_field_N_lambda_c"], color="k", ls="--", lw=1)
        ax.set(xlabel=r"$N\lambda_c$ per sample")
    axes[0].set(title="(b) distribution at the largest N (dashed: mean field)")
    return save(fig, path)


def _fig_c(samples, res, path):
    fig, axes = figure(2, (13, 5))
    for cell, d in res["largest"].items():
        sub = samples[(samples.cell == cell) & (samples.N == d["N"])]
        axes[0].scatter(sub.max_gap * sub.m, sub.N_lam_c, s=8, alpha=0.6,
                        label=f"{cell} N={d['N']}")
    axes[0].set(xlabel=r"$m \times$ largest circular gap of $o_i/N$", yscale="log",
                ylabel=r"$N\lambda_c$", title="(c) threshold against the row offsets")
    off = pd.DataFrame(res["offsets"])
    for cell, sub in (off.groupby("cell", sort=False) if len(off) else []):
        axes[1].errorbar(sub.N, sub.rho_min_gap, yerr=sub.rho_min_gap_se, marker="o",
                         capsize=3, label=f"{cell}: smallest gap")
        axes[1].errorbar(sub.N, sub.rho_max_gap, yerr=sub.rho_max_gap_se, marker="s",
                         ls=":", capsize=3, label=f"{cell}: largest gap")
    axes[1].axhline(0, color="k", lw=0.8)
    axes[1].set(xscale="log", xlabel="N", ylabel="Spearman rho with N lam_c")
    return _legends(fig, axes, path)


def _fig_d(summary, res, path):
    fig, axes = figure(2, (13, 5))
    mf = res["mean_field_N_lambda_c"]
    ex = res["extrapolations"]
    for cell, sub in summary.groupby("cell", sort=False):
        sub = sub.sort_values("N")
        for stat, mk in (("median", "o"), ("mean", "s")):
            line = axes[0].errorbar(sub.N, sub[stat], yerr=sub[f"{stat}_se"], marker=mk,
                                    capsize=3, ls="-" if stat == "median" else ":",
                                    label=f"{cell} {stat}")
            r = ex["in_N"].get(cell, {}).get(stat)
            if r:
                axes[0].axhline(r["a"], color=line[0].get_color(), lw=0.6, alpha=0.6)
    axes[0].axhline(mf, color="k", ls="--", lw=1, label=f"mean field {mf:.3f}")
    axes[0].axhspan(7.1, 7.5, color="grey", alpha=0.2, label="paper 7.3 +- 0.2")
    axes[0].set(xscale="log", xlabel="N", ylabel=r"$N\lambda_c$",
                title="(d) median and mean (thin lines: N -> inf)")
    base = summary[(summary.variant == "baseline") & (summary.sigma == 0)]
    for N, sub in base.groupby("N"):
        for stat, mk in (("median", "o"), ("mean", "s")):
            axes[1].errorbar(1 / sub.m, sub[stat], yerr=sub[f"{stat}_se"], marker=mk,
                             capsize=3, label=f"N={N} {stat}")
    axes[1].axhline(mf, color="k", ls="--", lw=1)
    axes[1].set(xlabel="1/m", ylabel=r"$N\lambda_c$", xlim=(0, None),
                title="against 1/m (baseline, sigma = 0)")
    return _legends(fig, axes, path, fontsize=6, ncol=2)


def _fig_e(res, path):
    fig, axes = figure(2, (13, 5))
    prof = res["_profile_frame"]
    dist = pd.DataFrame(res["profile"])
    if len(prof):
        for (cell, N), sub in prof[prof.selected].groupby(["cell", "N"], sort=False):
            axes[0].errorbar(sub.s, sub.T_mean, yerr=sub.T_se, capsize=2,
                             label=f"{cell} N={N}")
        ref = prof.drop_duplicates("s")
        axes[0].plot(ref.s, ref.mean_field, "k--", lw=1.2, label="mean field T(s)")
        for cell, sub in dist.groupby("cell", sort=False):
            axes[1].errorbar(sub.N, sub.rms, yerr=sub.rms_se, marker="o", capsize=3,
                             label=f"{cell} (m={sub.m.iloc[0]})")
            axes[1].plot(sub.N, sub.noise_rms, "x:", color="grey")
    axes[0].set(xlabel="s (own fibre)", ylabel=r"$T/\langle T\rangle$",
                title="(e) critical profile of yarn fibres (mirror-averaged)")
    axes[1].set(xscale="log", yscale="log" if len(dist) and (dist.rms > 0).any() else "linear",
                xlabel="N", ylabel="rms from mean field",
                title="rms distance (x: noise of the average)")
    return _legends(fig, axes, path)
