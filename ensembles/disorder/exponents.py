"""Local exponents ``d ln y / d ln epsilon`` of disorder-averaged order-parameter curves.

A critical exponent is the limit of the local exponent as ``epsilon -> 0``; on data it
is measured over a window, and how it drifts with the window (and with ``N``) is the
finite-size question. :func:`local_exponents` gives the slope of the disorder mean over
each run of ``points`` consecutive grid values (a least-squares slope of ``ln y`` on
``ln epsilon``; for three log-equally spaced points it is the centred difference of the
two outer ones) with two errors:

* ``se``: a bootstrap over disorder samples: the spread of the slope when whole
  samples are redrawn (and the mean curve recomputed), so it holds
  both the sample-to-sample fluctuations and each sample's own Monte Carlo noise, and
  keeps the correlation between the epsilon points of one sample. NaN with one sample.
* ``se_mc``: the Monte Carlo part alone, propagated to first order from the per-point
  errors of the mean (MCSE for chains; zero for LP values), points independent.

:func:`extrapolate_exponent` takes one exponent per ``N`` to ``N -> infinity``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from polycone.vocabulary import FIT_COLUMNS

from .scaling import ExtrapolationResult, extrapolate

__all__ = ["extrapolate_exponent", "local_exponents"]


def local_exponents(
    table: pd.DataFrame,
    *,
    points: int = 3,
    seed: int | np.random.Generator = 0,
    n_boot: int = 1000,
    columns: tuple[str, str, str, str] = FIT_COLUMNS,
) -> pd.DataFrame:
    """Local exponents of the mean over samples of ``value`` against ``epsilon``.

    Parameters
    ----------
    table : long table, one row per (sample, epsilon); column names in ``columns``
        (``se``, the per-point standard error, may be absent: then ``se_mc`` is 0).
        Only the epsilon values that every sample has are used.
    points : consecutive grid values per window (>= 2).
    seed, n_boot : the bootstrap over samples.

    Returns
    -------
    DataFrame with one row per window whose mean is positive: ``eps_lo``, ``eps_hi``,
    ``epsilon`` (geometric centre), ``beta`` (the local exponent), ``se`` (bootstrap
    over samples; NaN for one sample), ``se_mc`` (Monte Carlo part), ``n_samples``.

    Examples
    --------
    On an exact power law every window's local exponent is the exponent:

    >>> import numpy as np
    >>> import pandas as pd
    >>> from ensembles import local_exponents
    >>> eps = np.geomspace(0.01, 1, 7)
    >>> rows = [{"sample": s, "eps": e, "order_parameter": (s + 1) * e ** 0.4}
    ...         for s in range(4) for e in eps]
    >>> table = pd.DataFrame(rows)
    >>> loc = local_exponents(table, points=3, n_boot=100)
    >>> len(loc), loc["beta"].round(6).unique().tolist()
    (5, [0.4])
    """
    cs, ce, cv, cse = columns
    if points < 2:
        raise ValueError(f"points must be >= 2, got {points}")
    missing = [c for c in (cs, ce, cv) if c not in table]
    if missing:
        raise ValueError(f"table lacks column(s) {missing}")
    if table.duplicated([cs, ce]).any():
        raise ValueError(f"table repeats (sample, epsilon) pairs in ({cs!r}, {ce!r})")
    t = table[np.isfinite(table[cv].to_numpy(dtype=float))]
    V = t.pivot(index=cs, columns=ce, values=cv).dropna(axis=1)  # samples x shared grid
    E = (t.pivot(index=cs, columns=ce, values=cse)[V.columns].to_numpy(dtype=float)
         if cse in t else np.zeros(V.shape))
    grid, V = V.columns.to_numpy(dtype=float), V.to_numpy(dtype=float)
    n_s = V.shape[0]
    mean = V.mean(axis=0)
    mc = np.sqrt(np.sum(E**2, axis=0)) / n_s  # Monte Carlo error of the mean
    boot = None
    if n_s >= 2:
        rng = np.random.default_rng(seed)
        w = rng.multinomial(n_s, np.full(n_s, 1.0 / n_s), size=n_boot) / n_s
        boot = w @ V  # n_boot mean curves
    rows = []
    for i in range(grid.size - points + 1):
        sel = slice(i, i + points)
        if np.any(mean[sel] <= 0):
            continue
        c = _slope_weights(grid[sel])
        se = np.nan
        if boot is not None:
            b = boot[:, sel]
            ok = np.all(b > 0, axis=1)
            se = float(np.std(np.log(b[ok]) @ c, ddof=1)) if ok.sum() > 1 else np.nan
        rows.append({"eps_lo": float(grid[i]), "eps_hi": float(grid[i + points - 1]),
                     "eps": float(np.exp(np.mean(np.log(grid[sel])))),
                     "beta": float(np.log(mean[sel]) @ c),
                     "se": se, "se_mc": float(np.sqrt(np.sum((c * mc[sel] / mean[sel]) ** 2))),
                     "n_samples": n_s})
    return pd.DataFrame(rows)


def _slope_weights(eps: np.ndarray) -> np.ndarray:
    """``c`` with ``c @ ln y`` the least-squares slope of ``ln y`` on ``ln eps``."""
    x = np.log(eps)
    x = x - x.mean()
    return x / (x @ x)


def extrapolate_exponent(N: np.ndarray, beta: np.ndarray, se: np.ndarray,
                         *, omega: float | None = None) -> ExtrapolationResult:
    """``beta(N) = beta_inf + b N^-omega`` (``omega`` fixed, or fitted if None and at
    least four sizes): ``result.a`` and ``result.a_se`` are ``beta_inf`` and its error.

    Examples
    --------
    Local exponents that approach 1/2 as ``N^-1``:

    >>> import numpy as np
    >>> from ensembles import extrapolate_exponent
    >>> N = np.array([64.0, 128, 256, 512, 1024])
    >>> fit = extrapolate_exponent(N, 0.5 + 3.0 / N, np.full(5, 1e-4), omega=1.0)
    >>> round(fit.a, 6), round(fit.b, 6), fit.n_points
    (0.5, 3.0, 5)
    """
    N, beta, se = (np.asarray(u, dtype=float) for u in (N, beta, se))
    if omega is None and N.size < 4:
        raise ValueError(f"{N.size} sizes: fitting omega needs >= 4; pass omega")
    return extrapolate(N, beta, se, model="power", omega=omega)
