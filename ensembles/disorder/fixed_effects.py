"""Fixed-effects power-law fits over disorder samples: one exponent, one amplitude per
sample (:func:`fit_power_law_fixed_effects`, :class:`FixedEffectsFit`).

Samples whose curves differ in amplitude share one exponent; a pooled fit with one
amplitude would read the spread of the amplitudes as noise. The slope is the weighted
within-sample least-squares slope, exact with its stated-error variance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from polycone.vocabulary import FIT_COLUMNS

from .fitting import _p_value

__all__ = ["FixedEffectsFit", "fit_power_law_fixed_effects"]


@dataclass(frozen=True, eq=False)
class FixedEffectsFit:
    """Result of ``fit_power_law_fixed_effects``.

    ``beta, beta_se``: the common slope and its error from the stated point errors
    (times ``sqrt(chi2/dof)`` when ``scale_errors`` and that exceeds 1: see
    ``beta_se_stated`` for the unscaled one); ``beta_se_boot``: spread over a
    bootstrap of whole samples (NaN unless asked); ``beta_model_se``: half the spread
    of the slopes of this window and its adjacent ones (NaN without neighbours);
    ``beta_total_se``: statistical and model errors in quadrature (the bootstrap one
    where present, as the larger-scope error). ``amplitudes``: ``A_s`` per sample id;
    ``samples_dropped``: ids with fewer than 2 points in the window (they carry no
    slope information). ``adjacent``: ``(lo, hi, beta)`` of the neighbouring windows.
    """

    beta: float
    beta_se: float
    beta_se_stated: float
    chi2: float
    dof: int
    p_value: float
    n_points: int
    n_samples: int
    window: tuple[float, float]
    amplitudes: dict
    samples_dropped: list
    beta_model_se: float = np.nan
    beta_se_boot: float = np.nan
    adjacent: tuple = ()

    @property
    def chi2_dof(self) -> float:
        return self.chi2 / self.dof if self.dof > 0 else np.nan

    @property
    def beta_total_se(self) -> float:
        stat = self.beta_se_boot if np.isfinite(self.beta_se_boot) else self.beta_se
        model = self.beta_model_se if np.isfinite(self.beta_model_se) else 0.0
        return float(np.hypot(stat, model))


def _fe_slope(x: np.ndarray, y: np.ndarray, w: np.ndarray, g: np.ndarray, n_g: int
              ) -> tuple[float, float, float, np.ndarray]:
    """Weighted within-group slope: returns beta, 1/sum w (x - xbar_g)^2 (its variance
    with stated errors), chi2 and the group intercepts."""
    sw = np.bincount(g, w, n_g)
    xb = np.bincount(g, w * x, n_g) / sw
    yb = np.bincount(g, w * y, n_g) / sw
    dx, dy = x - xb[g], y - yb[g]
    sxx = float(np.sum(w * dx * dx))
    if not sxx > 0:
        raise ValueError("no variation of epsilon within any sample: no slope")
    beta = float(np.sum(w * dx * dy) / sxx)
    r = dy - beta * dx
    return beta, 1.0 / sxx, float(np.sum(w * r * r)), yb - beta * xb


def _fe_arrays(table: pd.DataFrame, window: tuple[float, float], columns
               ) -> tuple[np.ndarray, ...]:
    cs, ce, cv, cse = columns
    missing = [c for c in columns if c not in table]
    if missing:
        raise ValueError(f"table lacks column(s) {missing}")
    eps = table[ce].to_numpy(dtype=float)
    val = table[cv].to_numpy(dtype=float)
    err = table[cse].to_numpy(dtype=float)
    lo, hi = (float(v) for v in window)
    if not lo < hi:
        raise ValueError(f"window must have lo < hi, got {window!r}")
    keep = (eps >= lo) & (eps <= hi)
    ids = table[cs].to_numpy()[keep]
    x, yv, sv = eps[keep], val[keep], err[keep]
    for name, v in ((ce, x), (cv, yv), (cse, sv)):
        if not np.all(np.isfinite(v) & (v > 0)):
            raise ValueError(f"{name} must be finite and > 0 in the window {window!r}")
    return ids, x, yv, sv


def fit_power_law_fixed_effects(
    table: pd.DataFrame,
    window: tuple[float, float],
    *,
    columns: tuple[str, str, str, str] = FIT_COLUMNS,
    scale_errors: bool = False,
    model_error: bool = True,
    n_boot: int = 0,
    seed: int | np.random.Generator | None = None,
) -> FixedEffectsFit:
    """Common exponent of ``y_s = A_s epsilon^beta`` over disorder samples ``s``.

    Parameters
    ----------
    table : long table, one row per (sample, epsilon) with the value and its standard
        error (e.g. the MCSE); column names in ``columns``. Points with ``lo <= epsilon
        <= hi`` enter; a sample with fewer than 2 of them is dropped (and named in the
        result's ``samples_dropped``).
    scale_errors : multiply ``beta_se`` by ``sqrt(chi2/dof)`` when that exceeds 1 (the
        shapes of the samples differ by more than their errors).
    model_error : fit the adjacent windows of the same number of grid points (grid: the
        distinct epsilon of ``table``), one point down and one up, and quote half the
        spread of the three slopes as ``beta_model_se``.
    n_boot, seed : bootstrap over whole samples (``beta_se_boot``); seed required then.

    The fit is weighted least squares of ``ln y`` with ``sigma_log = se / y``: the
    slope is ``sum w (x - xbar_s)(ln y - ybar_s) / sum w (x - xbar_s)^2`` with
    per-sample weighted means, exact with its stated-error variance ``1 / sum w (x -
    xbar_s)^2``; ``dof = n_points - n_samples - 1``.
    """
    if n_boot and seed is None:
        raise ValueError("n_boot > 0 needs an explicit seed")
    ids, x, yv, sv = _fe_arrays(table, window, columns)
    uniq, g, counts = np.unique(ids, return_inverse=True, return_counts=True)
    dropped = [u.item() if hasattr(u, "item") else u for u in uniq[counts < 2]]
    use = counts[g] >= 2
    uniq_used = uniq[counts >= 2]
    if uniq_used.size == 0:
        raise ValueError(f"no sample has 2 or more points in the window {window!r}")
    _, g = np.unique(g[use], return_inverse=True)
    x, yv, sv = x[use], yv[use], sv[use]
    lx, ly, w = np.log(x), np.log(yv), (yv / sv) ** 2
    n_g = uniq_used.size
    beta, var, chi2, icpt = _fe_slope(lx, ly, w, g, n_g)
    dof = int(x.size - n_g - 1)
    se_stated = float(np.sqrt(var))
    se = se_stated
    if scale_errors and dof > 0 and chi2 > dof:
        se = se_stated * float(np.sqrt(chi2 / dof))
    se_boot = np.nan
    if n_boot:
        rng = np.random.default_rng(seed)
        rows = []
        for _ in range(int(n_boot)):
            pick = rng.integers(0, n_g, n_g)
            # points of every drawn sample, each draw its own group
            idx = [np.flatnonzero(g == k) for k in pick]
            gi = np.concatenate([np.full(i.size, j) for j, i in enumerate(idx)])
            ii = np.concatenate(idx)
            try:
                rows.append(_fe_slope(lx[ii], ly[ii], w[ii], gi, n_g)[0])
            except ValueError:
                continue
        if len(rows) > 1:
            se_boot = float(np.std(rows, ddof=1))
    model_se, adjacent = np.nan, ()
    if model_error:
        model_se, adjacent = _adjacent_windows(table, window, columns, beta)
    names = [u.item() if hasattr(u, "item") else u for u in uniq_used]
    return FixedEffectsFit(
        beta=beta, beta_se=se, beta_se_stated=se_stated, chi2=chi2, dof=dof,
        p_value=_p_value(chi2, dof), n_points=int(x.size), n_samples=n_g,
        window=(float(window[0]), float(window[1])),
        amplitudes=dict(zip(names, np.exp(icpt).tolist(), strict=True)),
        samples_dropped=dropped, beta_model_se=model_se, beta_se_boot=se_boot,
        adjacent=adjacent)


def _adjacent_windows(table, window, columns, beta: float) -> tuple[float, tuple]:
    """Slopes of the windows one grid point down and up (same point count), and half
    the spread of those and ``beta``."""
    e = table[columns[1]].to_numpy(dtype=float)
    grid = np.unique(e[np.isfinite(e) & (e > 0)])
    inside = np.flatnonzero((grid >= window[0]) & (grid <= window[1]))
    if inside.size < 2:
        return np.nan, ()
    i0, i1 = int(inside[0]), int(inside[-1])
    out = []
    for shift in (-1, 1):
        j0, j1 = i0 + shift, i1 + shift
        if j0 < 0 or j1 >= grid.size:
            continue
        # windows strictly between grid points, so that float noise cannot move an end
        lo = float(np.sqrt(grid[j0] * grid[j0 - 1])) if j0 > 0 else float(grid[j0]) * 0.999
        hi = (float(np.sqrt(grid[j1] * grid[j1 + 1])) if j1 + 1 < grid.size
              else float(grid[j1]) * 1.001)
        try:
            f = fit_power_law_fixed_effects(table, (lo, hi), columns=columns,
                                            model_error=False)
        except ValueError:
            continue
        out.append((float(grid[j0]), float(grid[j1]), f.beta))
    if not out:
        return np.nan, ()
    slopes = [beta] + [b for _, _, b in out]
    return float((max(slopes) - min(slopes)) / 2), tuple(out)
