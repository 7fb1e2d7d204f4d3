"""Power-law fits ``y = A epsilon^beta`` on records that carry their own errors.

The pure law is a weighted linear least-squares fit of ``ln y`` on ``ln epsilon``
with ``sigma_log = se / y`` (first-order error propagation, so relative errors
should be small); the fit window ``[eps_lo, eps_hi]`` is always chosen by the
caller, because the answer depends on it (see ``window_scan``). Corrections to
scaling ``A epsilon^beta (1 + B epsilon^omega)`` are fitted by nonlinear least
squares on the same log-space residuals, with ``omega`` fixed or fitted, errors
from the Jacobian. Errors are the stated ones, not rescaled by ``chi2/dof``
unless asked: the p-value then says whether model and errors agree.

``bootstrap_power_law`` resamples disorder samples: values at different epsilon
from one sample are correlated, which a fit of the sample means ignores.

``fit_power_law_fixed_effects`` (:mod:`ensembles.disorder.fixed_effects`) fits one
exponent to several disorder samples whose amplitudes differ: ``ln y_{s,i} = ln A_s +
beta ln eps_i``, an amplitude per sample (fixed effects) and a common slope, weighted by
the points' own errors. A pooled fit of all points with one amplitude reads the spread
of amplitudes as noise (``chi2/dof`` of thousands with MCSE errors) and, where samples
cover different epsilon, biases the slope; the fixed-effects slope uses only the
variation within each sample. Beside its statistical error it quotes the window's model
error: the local exponent drifts with the window, and half the spread of the slopes of
the adjacent windows (one grid point down and up, same number of points) says by how
much here.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pandas as pd
from scipy import stats
from scipy.optimize import least_squares

from polycone.vocabulary import FIT_COLUMNS

__all__ = [
    "BootstrapFit",
    "PowerLawFit",
    "bootstrap_power_law",
    "fit_power_law",
    "window_scan",
]

Omega = float | Literal["fit"] | None
DEFAULT_OMEGA_BOUNDS = (0.05, 5.0)


@dataclass(frozen=True, eq=False)
class PowerLawFit:
    """Result of ``fit_power_law``.

    ``covariance`` is over ``params`` in that order (``A`` itself, not ``ln A``);
    ``B, omega`` are NaN without corrections, ``omega_se`` is NaN when omega was
    fixed. ``p_value``: probability of a chi2 at least this large under the model
    (NaN when ``dof == 0``).

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import fit_power_law
    >>> eps = np.array([0.01, 0.02, 0.05, 0.1, 0.2])
    >>> y = 2.0 * eps ** 0.5
    >>> fit = fit_power_law(eps, y, 0.01 * y, window=(0.01, 0.2))
    >>> fit.params, fit.covariance.shape, fit.dof, round(fit.chi2, 9)
    (('A', 'beta'), (2, 2), 3, 0.0)
    """

    beta: float
    beta_se: float
    A: float
    A_se: float
    chi2: float
    dof: int
    p_value: float
    n_points: int
    window: tuple[float, float]
    covariance: np.ndarray
    params: tuple[str, ...]
    B: float = np.nan
    B_se: float = np.nan
    omega: float = np.nan
    omega_se: float = np.nan

    @property
    def chi2_dof(self) -> float:
        return self.chi2 / self.dof if self.dof > 0 else np.nan

    def predict(self, epsilon: np.ndarray) -> np.ndarray:
        """The fitted law at ``epsilon``."""
        e = np.asarray(epsilon, dtype=float)
        corr = 1.0 if np.isnan(self.B) else 1.0 + self.B * e**self.omega
        return self.A * e**self.beta * corr


@dataclass(frozen=True, eq=False)
class BootstrapFit:
    """Result of ``bootstrap_power_law``.

    ``fit``: the fit of the full data (its ``*_se`` are the naive ones, which
    ignore correlations between epsilon points); ``se`` and ``interval``: per
    parameter, the bootstrap standard deviation and percentile interval at
    ``level``; ``draws``: the successful replicates, columns as ``fit.params``.

    Examples
    --------
    >>> import numpy as np
    >>> import pandas as pd
    >>> from ensembles import bootstrap_power_law
    >>> rng = np.random.default_rng(0)
    >>> eps = np.array([0.01, 0.02, 0.05, 0.1, 0.2])
    >>> rows = [{"sample": s, "eps": e, "order_parameter_se": 0.0,
    ...          "order_parameter": 2 * e ** (0.5 + rng.normal(0, 0.05))}
    ...         for s in range(16) for e in eps]
    >>> table = pd.DataFrame(rows)
    >>> b = bootstrap_power_law(table, window=(0.01, 0.2), seed=0, n_boot=200)
    >>> lo, hi = b.interval["beta"]
    >>> b.n_boot, b.draws.shape[1], bool(lo < b.fit.beta < hi)
    (200, 2, True)
    """

    fit: PowerLawFit
    se: dict[str, float]
    interval: dict[str, tuple[float, float]]
    level: float
    n_boot: int
    n_failed: int
    draws: np.ndarray = field(repr=False)

    @property
    def beta_se(self) -> float:
        return self.se["beta"]

    @property
    def beta_interval(self) -> tuple[float, float]:
        return self.interval["beta"]


# ---------------------------------------------------------------- shared solvers


def _wls(X: np.ndarray, y: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Weighted linear least squares, vectorized over leading axes of ``y, w``.

    ``X``: design (n, k); ``y, w``: (..., n), ``w = 1/sigma^2`` (0 drops a point).
    Returns coefficients (..., k), covariance (..., k, k), chi2 (...).
    """
    M = np.einsum("...n,ni,nj->...ij", w, X, X)
    cov = np.linalg.inv(M)
    coef = np.einsum("...ij,...j->...i", cov, np.einsum("...n,ni->...i", w * y, X))
    r = y - np.einsum("ni,...i->...n", X, coef)
    return coef, cov, np.sum(w * r * r, axis=-1)


def _nls(
    fun: Callable[[np.ndarray], np.ndarray],
    jac: Callable[[np.ndarray], np.ndarray],
    p0: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Nonlinear least squares on normalized residuals; covariance ``(J^T J)^-1``
    from the Jacobian at the optimum (pseudo-inverse, as in ``curve_fit``)."""
    res = least_squares(fun, p0, jac=jac, bounds=(lower, upper), method="trf",
                        x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
    _, s, vt = np.linalg.svd(res.jac, full_matrices=False)
    keep = s > np.finfo(float).eps * max(res.jac.shape) * s[0]
    cov = (vt[keep].T / s[keep] ** 2) @ vt[keep]
    return res.x, cov, float(2.0 * res.cost)


def _profile_start(chi2_at: Callable[[float], tuple[np.ndarray, float]],
                   bounds: tuple[float, float], n_grid: int = 25) -> tuple[np.ndarray, float]:
    """Best fixed-omega fit over a log grid: the free-omega fit starts there, since
    the objective is multimodal in omega and flat where the correction vanishes."""
    best = None
    for om in np.geomspace(bounds[0], bounds[1], n_grid):
        try:
            p, c2 = chi2_at(float(om))
        except (np.linalg.LinAlgError, ValueError):
            continue
        if np.isfinite(c2) and (best is None or c2 < best[2]):
            best = (p, float(om), c2)
    if best is None:
        raise ValueError("no omega on the start grid gives a finite chi2")
    return np.r_[best[0], best[1]], best[2]


def _p_value(chi2: float, dof: int) -> float:
    return float(stats.chi2.sf(chi2, dof)) if dof > 0 else np.nan


def _check_omega(omega: Omega) -> None:
    if omega is not None and omega != "fit" and not (np.isfinite(omega) and omega > 0):
        raise ValueError(f"omega must be None, 'fit' or a positive number, got {omega!r}")


# ---------------------------------------------------------------- input checks


def _select(
    x: np.ndarray, y: np.ndarray, se: np.ndarray, window: tuple[float, float],
    names: tuple[str, str, str], min_points: int = 3,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate records and keep those with ``lo <= x <= hi``. NaN anywhere is an
    error; positivity is required only inside the window (subcritical points with
    y = 0 may sit outside it)."""
    nx, ny, ns = names
    x, y, se = (np.asarray(v, dtype=float).ravel() for v in (x, y, se))
    if not (x.size == y.size == se.size):
        raise ValueError(f"{nx}, {ny}, {ns} differ in length: {x.size}, {y.size}, {se.size}")
    for name, v in zip(names, (x, y, se), strict=True):
        if np.isnan(v).any():
            raise ValueError(f"{name} holds NaN")
    try:
        lo, hi = (float(v) for v in window)
    except (TypeError, ValueError):
        raise ValueError(f"window must be a pair (lo, hi), got {window!r}") from None
    if not lo < hi:
        raise ValueError(f"window must have lo < hi, got {window!r}")
    keep = (x >= lo) & (x <= hi)
    x, y, se = x[keep], y[keep], se[keep]
    if x.size < min_points:
        raise ValueError(f"window {window!r} holds {x.size} points of {nx}; need >= {min_points}")
    for name, v in zip(names, (x, y, se), strict=True):
        if not np.all(np.isfinite(v) & (v > 0)):
            raise ValueError(f"{name} must be finite and > 0 in the window {window!r}")
    return x, y, se


# ---------------------------------------------------------------- power-law fits


def _power_core(
    eps: np.ndarray, y: np.ndarray, sig: np.ndarray, omega: Omega,
    omega_bounds: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray, float, tuple[str, ...]]:
    """Fit validated arrays; parameters ``(ln A, beta[, B[, omega]])``."""
    le, ly = np.log(eps), np.log(y)
    X = np.column_stack([np.ones_like(le), le])
    coef, cov, chi2 = _wls(X, ly, sig**-2.0)
    if omega is None:
        return coef, cov, float(chi2), ("A", "beta")

    def parts(p: np.ndarray, om: float) -> tuple[np.ndarray, np.ndarray]:
        t = eps**om
        # clip: ln(1 + B eps^omega) needs a positive factor; the clip only acts far
        # from any sensible optimum and keeps the residuals finite there
        return t, np.maximum(1.0 + p[2] * t, 1e-12)

    def fun(p: np.ndarray, om: float) -> np.ndarray:
        _, f = parts(p, om)
        return (ly - p[0] - p[1] * le - np.log(f)) / sig

    def jac(p: np.ndarray, om: float, free: bool) -> np.ndarray:
        t, f = parts(p, om)
        cols = [-np.ones_like(le), -le, -t / f]
        if free:
            cols.append(-p[2] * t * le / f)
        return np.column_stack(cols) / sig[:, None]

    def fixed_fit(om: float) -> tuple[np.ndarray, float]:
        p, _, c2 = _nls(lambda p: fun(p, om), lambda p: jac(p, om, False),
                        np.r_[coef, 0.0], np.full(3, -np.inf), np.full(3, np.inf))
        return p, c2

    if omega != "fit":
        om = float(omega)
        p, cov, c2 = _nls(lambda p: fun(p, om), lambda p: jac(p, om, False),
                          np.r_[coef, 0.0], np.full(3, -np.inf), np.full(3, np.inf))
        return np.r_[p, om], cov, c2, ("A", "beta", "B")
    p0, _ = _profile_start(fixed_fit, omega_bounds)
    lo, hi = np.r_[np.full(3, -np.inf), omega_bounds[0]], np.r_[np.full(3, np.inf), omega_bounds[1]]
    p, cov, c2 = _nls(lambda p: fun(p[:3], p[3]), lambda p: jac(p[:3], p[3], True), p0, lo, hi)
    if np.isclose(p[3], omega_bounds[0]) or np.isclose(p[3], omega_bounds[1]):
        warnings.warn(f"fitted omega = {p[3]:.3g} sits on a bound {omega_bounds}: its error "
                      "is meaningless", RuntimeWarning, stacklevel=3)
    return p, cov, c2, ("A", "beta", "B", "omega")


def _make_fit(p: np.ndarray, cov: np.ndarray, chi2: float, params: tuple[str, ...],
              n: int, window: tuple[float, float], scale_errors: bool) -> PowerLawFit:
    k = len(params)
    dof = n - k
    if scale_errors and dof > 0:
        cov = cov * (chi2 / dof)
    A = float(np.exp(p[0]))
    # delta method from ln A to A: scale row and column 0 by A
    jt = np.ones(k)
    jt[0] = A
    cov = cov * np.outer(jt, jt)
    se = np.sqrt(np.diag(cov))
    extra: dict[str, float] = {}
    if k >= 3:
        extra.update(B=float(p[2]), B_se=float(se[2]), omega=float(p[3]))
    if k == 4:
        extra["omega_se"] = float(se[3])
    return PowerLawFit(
        beta=float(p[1]), beta_se=float(se[1]), A=A, A_se=float(se[0]), chi2=chi2, dof=dof,
        p_value=_p_value(chi2, dof), n_points=n, window=(float(window[0]), float(window[1])),
        covariance=cov, params=params, **extra,
    )


def _n_params(omega: Omega) -> int:
    return 2 if omega is None else (4 if omega == "fit" else 3)


def fit_power_law(
    epsilon: np.ndarray,
    y: np.ndarray,
    se: np.ndarray,
    *, window: tuple[float, float],
    omega: Omega = None,
    omega_bounds: tuple[float, float] = DEFAULT_OMEGA_BOUNDS,
    scale_errors: bool = False,
    names: tuple[str, str, str] = ("epsilon", "y", "se"),
) -> PowerLawFit:
    """Fit ``y = A epsilon^beta [1 + B epsilon^omega]`` to points in ``window``.

    Parameters
    ----------
    epsilon, y, se : values and standard errors of ``y``; points outside
        ``window = (eps_lo, eps_hi)`` (inclusive) are ignored.
    omega : None (pure power law), a positive number (fixed correction exponent)
        or ``"fit"`` (fitted within ``omega_bounds``).
    scale_errors : multiply the covariance by ``chi2/dof`` (for errors known only
        up to a common factor).
    names : how error messages call the three inputs.

    Examples
    --------
    More in :doc:`/tutorials/05_exponents`.

    >>> import numpy as np
    >>> from ensembles import fit_power_law
    >>> eps = np.array([0.01, 0.02, 0.05, 0.1, 0.2])
    >>> y = 2.0 * eps ** 0.5  # y = A eps^beta with A = 2, beta = 1/2
    >>> fit = fit_power_law(eps, y, 0.01 * y, window=(0.01, 0.2))
    >>> round(fit.beta, 6), round(fit.A, 6), fit.n_points
    (0.5, 2.0, 5)
    """
    _check_omega(omega)
    x, yv, s = _select(epsilon, y, se, window, names)
    k = _n_params(omega)
    if x.size < k:
        raise ValueError(f"window {window!r} holds {x.size} points of {names[0]}, fewer than "
                         f"the {k} parameters")
    p, cov, chi2, params = _power_core(x, yv, s / yv, omega, omega_bounds)
    return _make_fit(p, cov, chi2, params, x.size, window, scale_errors)


def window_scan(
    epsilon: np.ndarray,
    y: np.ndarray,
    se: np.ndarray,
    *,
    lows: Sequence[float] | None = None,
    highs: Sequence[float] | None = None,
    omega: Omega = None,
    min_points: int = 3,
) -> pd.DataFrame:
    """Fit every window ``[lo, hi]`` with ``lo`` in ``lows``, ``hi`` in ``highs``.

    Defaults: the distinct positive epsilon values. Windows with ``lo >= hi`` or
    fewer than ``max(min_points, n_params + 1)`` points are skipped. Returns one
    row per window: eps_lo, eps_hi, n_points, beta, beta_se, A, A_se, chi2, dof,
    p_value (and B, omega with corrections).

    Examples
    --------
    More in :doc:`/tutorials/05_exponents`.

    >>> import numpy as np
    >>> from ensembles import window_scan
    >>> eps = np.array([0.01, 0.02, 0.05, 0.1, 0.2, 0.5])
    >>> y = 2.0 * eps ** 0.5
    >>> scan = window_scan(eps, y, 0.01 * y, lows=[0.01, 0.02], highs=[0.2, 0.5])
    >>> scan[["eps_lo", "eps_hi", "n_points"]].values.tolist()
    [[0.01, 0.2, 5.0], [0.01, 0.5, 6.0], [0.02, 0.2, 4.0], [0.02, 0.5, 5.0]]
    >>> bool(np.allclose(scan["beta"], 0.5))
    True
    """
    e = np.asarray(epsilon, dtype=float).ravel()
    grid = np.unique(e[np.isfinite(e) & (e > 0)])
    lows = grid if lows is None else np.asarray(lows, dtype=float)
    highs = grid if highs is None else np.asarray(highs, dtype=float)
    need = max(min_points, _n_params(omega) + 1)
    rows = []
    for lo in lows:
        for hi in highs:
            if lo >= hi or np.count_nonzero((e >= lo) & (e <= hi)) < need:
                continue
            f = fit_power_law(e, y, se, window=(lo, hi), omega=omega)
            row = dict(eps_lo=lo, eps_hi=hi, n_points=f.n_points, beta=f.beta,
                       beta_se=f.beta_se, A=f.A, A_se=f.A_se, chi2=f.chi2, dof=f.dof,
                       p_value=f.p_value)
            if omega is not None:
                row.update(B=f.B, omega=f.omega)
            rows.append(row)
    return pd.DataFrame(rows)


# ---------------------------------------------------------------- bootstrap


def bootstrap_power_law(
    table: pd.DataFrame,
    window: tuple[float, float],
    *,
    seed: int | np.random.Generator,
    n_boot: int = 1000,
    omega: Omega = None,
    pool: Literal["mean", "points"] = "mean",
    level: float = 0.95,
    omega_bounds: tuple[float, float] = DEFAULT_OMEGA_BOUNDS,
    columns: tuple[str, str, str, str] = FIT_COLUMNS,
) -> BootstrapFit:
    """Power-law fit with its error from resampling disorder samples.

    Parameters
    ----------
    table : long table, one row per (sample, epsilon); column names in ``columns``.
    pool : ``"mean"``: samples share an epsilon grid; fit the mean over samples at
        each epsilon, weighted by the full data's between-sample standard error
        (which already holds each sample's own noise, so the ``se`` column is not
        used). ``"points"``: each row is a point with its own ``se`` (required),
        for samples with their own epsilon (e.g. relative to their own threshold).
    seed : seed or generator for the resampling.

    Each replicate draws samples with replacement and refits with the weights of
    the full data (times multiplicity), so the spread measures the estimator, not
    noise in re-estimated weights. Replicates that cannot be fitted (a mean
    ``<= 0`` in the window, too few points) are dropped and counted.

    Examples
    --------
    Sixteen disorder samples, each a power law with its own exponent (spread 0.05): the
    bootstrap over samples gives the error of the mean exponent, about 0.05/4:

    >>> import numpy as np
    >>> import pandas as pd
    >>> from ensembles import bootstrap_power_law
    >>> rng = np.random.default_rng(0)
    >>> eps = np.array([0.01, 0.02, 0.05, 0.1, 0.2])
    >>> betas = rng.normal(0.5, 0.05, size=16)
    >>> rows = [{"sample": s, "eps": e, "order_parameter": 2 * e ** beta, "order_parameter_se": 0.0}
    ...         for s, beta in enumerate(betas) for e in eps]
    >>> table = pd.DataFrame(rows)
    >>> b = bootstrap_power_law(table, window=(0.01, 0.2), seed=0, n_boot=200)
    >>> round(b.fit.beta, 2), round(b.se["beta"], 3), b.n_failed
    (0.48, 0.013, 0)
    """
    _check_bootstrap(table, omega, level, n_boot, pool, columns)
    rng = np.random.default_rng(seed)
    cs, ce, cv, cse = columns
    pts = _bootstrap_points(table, pool, columns)
    x_all, y_all, s_all = pts["x"], pts["y"], pts["s"]
    keep = (x_all >= window[0]) & (x_all <= window[1])
    if pool == "mean" and np.any(pts["cnt"][keep] < 2):
        raise ValueError(f"{ce} = {x_all[keep][pts['cnt'][keep] < 2]} in the window has fewer "
                         "than 2 samples: no between-sample error")
    names = (ce, cv, "se of the mean" if pool == "mean" else cse)
    fit = fit_power_law(x_all[keep], y_all[keep], s_all[keep], window=window, omega=omega,
                        omega_bounds=omega_bounds, names=names)
    n_s = pts["n_samples"]
    counts = rng.multinomial(n_s, np.full(n_s, 1.0 / n_s), size=n_boot).astype(float)
    if pool == "mean":
        n_b = counts @ pts["M"][:, keep]
        with np.errstate(invalid="ignore", divide="ignore"):
            yb = (counts @ pts["V"][:, keep]) / n_b
        wb = np.where(n_b > 0, 1.0, 0.0)
    else:
        wb = counts[:, pts["sample_idx"][keep]]
        yb = np.broadcast_to(y_all[keep], wb.shape)
    draws = _fit_replicates(x_all[keep], yb, wb, (s_all / y_all)[keep], omega, omega_bounds,
                            len(fit.params))
    n_failed = n_boot - draws.shape[0]
    if draws.shape[0] < 2:
        raise ValueError(f"only {draws.shape[0]} of {n_boot} bootstrap replicates could be fitted")
    if n_failed > 0.05 * n_boot:
        warnings.warn(f"{n_failed} of {n_boot} bootstrap replicates failed and were dropped",
                      RuntimeWarning, stacklevel=2)
    q = (1 - level) / 2
    se = {p: float(np.std(draws[:, i], ddof=1)) for i, p in enumerate(fit.params)}
    interval = {p: (float(np.quantile(draws[:, i], q)), float(np.quantile(draws[:, i], 1 - q)))
                for i, p in enumerate(fit.params)}
    return BootstrapFit(fit=fit, se=se, interval=interval, level=level, n_boot=n_boot,
                        n_failed=n_failed, draws=draws)


def _check_bootstrap(table, omega, level, n_boot, pool, columns) -> None:
    _check_omega(omega)
    if not 0 < level < 1:
        raise ValueError(f"level must lie in (0, 1), got {level}")
    if n_boot < 2:
        raise ValueError(f"n_boot must be >= 2, got {n_boot}")
    if pool not in ("mean", "points"):
        raise ValueError(f"pool must be 'mean' or 'points', got {pool!r}")
    cs, ce, cv, cse = columns
    missing = [c for c in (cs, ce, cv) + ((cse,) if pool == "points" else ()) if c not in table]
    if missing:
        raise ValueError(f"table lacks column(s) {missing}")


def _bootstrap_points(table: pd.DataFrame, pool: str, columns) -> dict[str, Any]:
    """Points to fit (``x``, ``y``, ``s``) and, for ``pool="mean"``, the sample-by-epsilon
    values ``V``, mask ``M`` and counts ``cnt`` that replicates re-average."""
    cs, ce, cv, cse = columns
    ids, sample_idx = np.unique(table[cs].to_numpy(), return_inverse=True)
    if ids.size < 2:
        raise ValueError(f"table holds {ids.size} sample(s) in column {cs!r}; need >= 2")
    eps = table[ce].to_numpy(dtype=float)
    val = table[cv].to_numpy(dtype=float)
    out: dict[str, Any] = {"n_samples": ids.size, "sample_idx": sample_idx}
    if pool == "points":
        return {**out, "x": eps, "y": val, "s": table[cse].to_numpy(dtype=float)}
    if table.duplicated([cs, ce]).any():
        raise ValueError(f"table repeats (sample, epsilon) pairs in ({cs!r}, {ce!r})")
    grid, col = np.unique(eps, return_inverse=True)
    V = np.zeros((ids.size, grid.size))
    M = np.zeros((ids.size, grid.size))
    V[sample_idx, col] = val
    M[sample_idx, col] = 1.0
    cnt = M.sum(axis=0)
    ybar = V.sum(axis=0) / cnt
    var = ((V - ybar) ** 2 * M).sum(axis=0) / np.maximum(cnt - 1, 1)
    se_mean = np.where(cnt > 1, np.sqrt(var / cnt), np.nan)
    return {**out, "x": grid, "y": ybar, "s": se_mean, "V": V, "M": M, "cnt": cnt}


def _fit_replicates(x, yb, wb, sig_log, omega, omega_bounds, n_params) -> np.ndarray:
    """Parameters (``A`` first) of every replicate that can be fitted: replicate ``b`` has
    values ``yb[b]`` with multiplicities ``wb[b]`` (a point weighs 1/sigma^2 times its
    multiplicity; zero weight drops it)."""
    ok = (np.sum(wb > 0, axis=1) >= max(3, _n_params(omega))) & np.all(
        (yb > 0) | (wb == 0), axis=1)
    ly = np.log(np.where(wb > 0, yb, 1.0))
    if omega is None:
        X = np.column_stack([np.ones_like(x), np.log(x)])
        draws, _, _ = _wls(X, ly[ok], wb[ok] / sig_log**2)
    else:
        rows = []
        for b in np.flatnonzero(ok):
            m = wb[b] > 0
            try:
                p, _, _, _ = _power_core(x[m], np.exp(ly[b, m]), sig_log[m] / np.sqrt(wb[b, m]),
                                         omega, omega_bounds)
            except (ValueError, np.linalg.LinAlgError):
                continue
            rows.append(p[:n_params])
        draws = np.asarray(rows).reshape(-1, n_params)
    draws = draws.copy()
    draws[:, 0] = np.exp(draws[:, 0])
    return draws
