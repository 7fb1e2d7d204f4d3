"""Finite-size scaling: extrapolation in N, threshold widths, scaling collapse.

* ``extrapolate``: ``value = a + b N^-omega [+ c N^-2 omega]`` with errors, omega
  fixed, fixed with an error that is propagated (``omega=(value, se)``), or fitted;
  ``a`` is the N -> infinity limit; ``compare`` puts it against a reference (e.g.
  ``polycone.theory``'s ``Lambda_c``) in units of its error.
* ``threshold_widths`` and ``fit_width``: the spread of per-sample thresholds
  (standard deviation, or ``robust``: IQR/1.349) against N, fitted as ``width ~ N^p``
  with ``p = -1/nu``.
* ``collapse``: exponents ``a, b`` that put ``y N^a`` against ``x N^b`` from
  several N onto one curve, by a Houdayer-Hartmann quality ``S`` (PRB 70,
  014418, 2004): each point is compared with the master curve that the other
  sizes covering it give there; ``S`` is the mean of the normalized squared
  deviations, about 1 for a collapse consistent with the errors. The master
  curve is a local-linear kernel smooth of each size, not HH's line through the
  bracketing points (see ``_quality_terms`` for why). Errors on the exponents:
  the ``Delta chi2 = 1`` criterion on the total ``n_terms * S`` from its
  curvature (optimistic), or a bootstrap over points.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
import pandas as pd
from scipy import stats
from scipy.optimize import minimize

from .fitting import (
    DEFAULT_OMEGA_BOUNDS,
    Omega,
    PowerLawFit,
    _check_omega,
    _nls,
    _p_value,
    _profile_start,
    _wls,
    fit_power_law,
)

__all__ = [
    "CollapseResult",
    "Comparison",
    "ExtrapolationResult",
    "WidthFit",
    "collapse",
    "collapse_quality",
    "collapsed_frame",
    "compare",
    "extrapolate",
    "fit_width",
    "threshold_widths",
]


# ---------------------------------------------------------------- comparison


@dataclass(frozen=True)
class Comparison:
    """``estimate - reference`` in units of ``se``; ``p_value``: two-sided, normal.

    Examples
    --------
    >>> from ensembles import compare
    >>> c = compare(0.52, 0.01, 0.5)  # an exponent 2 standard errors above 1/2
    >>> round(c.difference, 6), round(c.z, 6), round(c.p_value, 3)
    (0.02, 2.0, 0.046)
    """

    estimate: float
    se: float
    reference: float
    difference: float
    z: float
    p_value: float


def compare(estimate: float, se: float, reference: float) -> Comparison:
    """How many standard errors ``estimate`` lies from ``reference``.

    Examples
    --------
    >>> from ensembles import compare
    >>> c = compare(3.4161, 0.0002, 3.416131)  # Lambda_c(inf) against 4 x0^2
    >>> round(c.z, 3), bool(c.p_value > 0.5)
    (-0.155, True)
    """
    if not (np.isfinite(se) and se > 0):
        raise ValueError(f"se must be finite and > 0, got {se}")
    d = float(estimate - reference)
    z = d / se
    return Comparison(float(estimate), float(se), float(reference), d, z,
                      float(2 * stats.norm.sf(abs(z))))


# ---------------------------------------------------------------- extrapolation


@dataclass(frozen=True, eq=False)
class ExtrapolationResult:
    """Result of ``extrapolate``: ``covariance`` over ``params`` in that order;
    ``c`` is NaN for ``model='power'``; ``omega_se`` is NaN when omega was fixed
    exactly, the given error with ``omega=(value, se)``. ``a_se_stat``: the error of
    ``a`` at the omega used; ``a_se_omega``: the part from omega's error (0 for a
    fixed exact omega, NaN for a fitted one, whose ``a_se`` already holds it);
    ``a_se``: both in quadrature.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import extrapolate
    >>> N = np.array([100.0, 200.0, 400.0, 800.0])
    >>> fit = extrapolate(N, 3.4 + 2.0 / N, np.full(4, 1e-3))
    >>> fit.model, fit.params, fit.dof, round(fit.a, 6), bool(fit.a_se > 0)
    ('power', ('a', 'b', 'omega'), 1, 3.4, True)
    """

    a: float
    a_se: float
    b: float
    b_se: float
    omega: float
    omega_se: float
    chi2: float
    dof: int
    p_value: float
    n_points: int
    model: str
    covariance: np.ndarray
    params: tuple[str, ...]
    c: float = np.nan
    c_se: float = np.nan
    a_se_stat: float = np.nan
    a_se_omega: float = np.nan

    @property
    def chi2_dof(self) -> float:
        return self.chi2 / self.dof if self.dof > 0 else np.nan

    def predict(self, N: np.ndarray) -> np.ndarray:
        t = np.asarray(N, dtype=float) ** -self.omega
        return self.a + self.b * t + (0.0 if np.isnan(self.c) else self.c * t * t)

    def compare(self, reference: float) -> Comparison:
        """``a`` against ``reference`` in units of ``a_se``."""
        return compare(self.a, self.a_se, reference)


def extrapolate(
    N: np.ndarray,
    value: np.ndarray,
    se: np.ndarray,
    model: Literal["power", "power2"] = "power",
    *,
    omega: float | tuple[float, float] | None = None,
    omega_bounds: tuple[float, float] = DEFAULT_OMEGA_BOUNDS,
) -> ExtrapolationResult:
    """Fit ``value = a + b N^-omega`` (``'power'``) or ``+ c N^-2omega``
    (``'power2'``) with weights ``1/se^2``.

    ``omega``: fixed exponent; ``(value, se)``, an exponent measured elsewhere with
    its error (e.g. ``1/nu`` from a width fit), which is propagated into ``a``: the
    fit is repeated at ``value - se`` and ``value + se`` and half the change of ``a``
    between them (the one-sided change where ``value - se <= 0``) is added in
    quadrature (``a_se_omega``); or None to fit it within ``omega_bounds``. Fixed
    omega is a linear fit (exact errors); fitted omega is nonlinear, started from
    the best of a grid of fixed-omega fits, errors from the Jacobian.

    Examples
    --------
    More in :doc:`/tutorials/05_exponents` and :doc:`/findings/long_fibre`.

    >>> import numpy as np
    >>> from ensembles import extrapolate
    >>> N = np.array([100.0, 200.0, 400.0, 800.0])
    >>> value = 3.4 + 2.0 / N  # a + b N^-omega with a = 3.4, omega = 1
    >>> fit = extrapolate(N, value, np.full(4, 1e-3))
    >>> round(fit.a, 6), round(fit.omega, 6)
    (3.4, 1.0)
    """
    if isinstance(omega, tuple | list | np.ndarray):
        return _extrapolate_uncertain_omega(N, value, se, model, omega)
    if model not in ("power", "power2"):
        raise ValueError(f"model must be 'power' or 'power2', got {model!r}")
    _check_omega(omega)
    n_lin = 2 if model == "power" else 3
    Nv, v, s = (np.asarray(u, dtype=float).ravel() for u in (N, value, se))
    if not (Nv.size == v.size == s.size):
        raise ValueError(f"N, value, se differ in length: {Nv.size}, {v.size}, {s.size}")
    for name, u, positive in (("N", Nv, True), ("value", v, False), ("se", s, True)):
        if not np.all(np.isfinite(u)) or (positive and np.any(u <= 0)):
            raise ValueError(f"{name} must be finite{' and > 0' if positive else ''}")
    k = n_lin + (omega is None)
    if Nv.size < k:
        raise ValueError(f"{Nv.size} sizes in N, fewer than the {k} parameters")
    lnN = np.log(Nv)

    def design(om: float) -> np.ndarray:
        t = Nv**-om
        return np.column_stack([np.ones_like(t), t, t * t][:n_lin])

    w = s**-2.0

    def lin(om: float) -> tuple[np.ndarray, float]:
        coef, _, chi2 = _wls(design(om), v, w)
        return coef, float(chi2)

    names = ("a", "b", "c")[:n_lin]
    if omega is not None:
        coef, cov, chi2 = _wls(design(float(omega)), v, w)
        p, params, om = coef, names, float(omega)
    else:
        def fun(p: np.ndarray) -> np.ndarray:
            return (v - design(p[-1]) @ p[:-1]) / s

        def jac(p: np.ndarray) -> np.ndarray:
            D = design(p[-1])
            # d/d omega of b N^-w + c N^-2w
            dm = -lnN * (D[:, 1:] * p[1:-1] * np.arange(1, n_lin)).sum(axis=1)
            return -np.column_stack([D, dm]) / s[:, None]

        p0, _ = _profile_start(lin, omega_bounds)
        lo = np.r_[np.full(n_lin, -np.inf), omega_bounds[0]]
        hi = np.r_[np.full(n_lin, np.inf), omega_bounds[1]]
        p, cov, chi2 = _nls(fun, jac, p0, lo, hi)
        params, om = (*names, "omega"), float(p[-1])
    se_p = np.sqrt(np.diag(cov))
    dof = Nv.size - len(params)
    return ExtrapolationResult(
        a=float(p[0]), a_se=float(se_p[0]), b=float(p[1]), b_se=float(se_p[1]), omega=om,
        omega_se=float(se_p[-1]) if omega is None else np.nan, chi2=float(chi2), dof=dof,
        p_value=_p_value(float(chi2), dof), n_points=Nv.size, model=model, covariance=cov,
        params=params, c=float(p[2]) if n_lin == 3 else np.nan,
        c_se=float(se_p[2]) if n_lin == 3 else np.nan,
        a_se_stat=float(se_p[0]), a_se_omega=0.0 if omega is not None else np.nan,
    )


def _extrapolate_uncertain_omega(N, value, se, model, omega) -> ExtrapolationResult:
    """``extrapolate`` at ``omega = (value, se)``, omega's error propagated into ``a``."""
    try:
        om, om_se = (float(v) for v in omega)
    except (TypeError, ValueError):
        raise ValueError(f"omega as a pair must be (value, se), got {omega!r}") from None
    if not (np.isfinite(om) and om > 0):
        raise ValueError(f"omega must be a positive number, got {om!r}")
    if not (np.isfinite(om_se) and om_se >= 0):
        raise ValueError(f"omega's se must be finite and >= 0, got {om_se!r}")
    fit = extrapolate(N, value, se, model, omega=om)
    shifted = [extrapolate(N, value, se, model, omega=o).a for o in (om - om_se, om + om_se)
               if o > 0] if om_se > 0 else []
    if len(shifted) == 2:
        a_om = abs(shifted[1] - shifted[0]) / 2
    else:
        a_om = max((abs(a - fit.a) for a in shifted), default=0.0)
    return replace(fit, a_se=float(np.hypot(fit.a_se, a_om)), a_se_omega=float(a_om),
                   omega_se=om_se)


# ---------------------------------------------------------------- widths


@dataclass(frozen=True, eq=False)
class WidthFit:
    """``width = A N^exponent``; ``nu = -1/exponent`` with its delta-method error.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import fit_width
    >>> N = np.array([100.0, 200, 400, 800])
    >>> w = fit_width(N, 0.9 * N ** -0.5, 0.01 * 0.9 * N ** -0.5)
    >>> round(w.fit.A, 6), round(w.nu_se * w.exponent ** 2 / w.exponent_se, 9)
    (0.9, 1.0)
    """

    fit: PowerLawFit
    exponent: float
    exponent_se: float
    nu: float
    nu_se: float


#: IQR of a normal distribution in units of its standard deviation
IQR_NORMAL = 2 * float(stats.norm.ppf(0.75))


def _iqr_width(x: np.ndarray) -> np.ndarray:
    q75, q25 = np.quantile(x, [0.75, 0.25], axis=-1)
    return (q75 - q25) / IQR_NORMAL


def threshold_widths(
    N: np.ndarray, values: np.ndarray, *, seed: int | np.random.Generator, n_boot: int = 400,
    robust: bool = False,
) -> pd.DataFrame:
    """Width of the finite per-sample thresholds at each N, with a bootstrap error:
    the standard deviation, or with ``robust`` the interquartile range over 1.349
    (the standard deviation for a normal law; not dominated by a few samples far out,
    as near local locks). Columns: N, n (finite samples), n_inf, width, se.

    Examples
    --------
    More in :doc:`/tutorials/05_exponents` and :doc:`/findings/long_fibre`.

    >>> import numpy as np
    >>> from ensembles import threshold_widths
    >>> rng = np.random.default_rng(0)
    >>> N = np.repeat([100, 400], 200)
    >>> values = 3.4 + rng.normal(size=400) / np.sqrt(N)  # width N^-1/2: 0.1 and 0.05
    >>> w = threshold_widths(N, values, seed=0)
    >>> w["n"].tolist(), w["width"].round(2).tolist()
    ([200, 200], [0.1, 0.05])
    """
    Nv = np.asarray(N, dtype=float).ravel()
    x = np.asarray(values, dtype=float).ravel()
    if Nv.size != x.size:
        raise ValueError(f"N and values differ in length: {Nv.size}, {x.size}")
    if np.isnan(x).any() or np.isnan(Nv).any():
        raise ValueError("N or values hold NaN: a failed sample must be raised, not averaged")
    rng = np.random.default_rng(seed)
    rows = []
    for n in np.unique(Nv):
        xs = x[(Nv == n) & np.isfinite(x)]
        if xs.size < 3:
            raise ValueError(f"N = {n:g} has {xs.size} finite values; need >= 3 for a width")
        draws = rng.choice(xs, size=(n_boot, xs.size))
        if robust:
            width, boot = float(_iqr_width(xs)), _iqr_width(draws)
        else:
            width, boot = float(np.std(xs, ddof=1)), np.std(draws, axis=1, ddof=1)
        rows.append(dict(N=n, n=xs.size, n_inf=int(np.sum(Nv == n) - xs.size),
                         width=width, se=float(np.std(boot, ddof=1))))
    return pd.DataFrame(rows)


def fit_width(
    N: np.ndarray,
    width: np.ndarray,
    se: np.ndarray,
    *, window: tuple[float, float] = (0.0, np.inf),
    omega: Omega = None,
) -> WidthFit:
    """Fit ``width = A N^exponent [1 + B N^omega]`` (``exponent = -1/nu``) on the
    sizes in ``window`` (default: all).

    Examples
    --------
    Threshold widths falling as ``N^(-1/2)`` give ``nu = 2``:

    >>> import numpy as np
    >>> from ensembles import fit_width
    >>> N = np.array([100.0, 200, 400, 800])
    >>> w = fit_width(N, 0.9 * N ** -0.5, 0.01 * 0.9 * N ** -0.5)
    >>> round(w.exponent, 6), round(w.nu, 6)
    (-0.5, 2.0)
    """
    f = fit_power_law(N, width, se, window=window, omega=omega, names=("N", "width", "se"))
    p, p_se = f.beta, f.beta_se
    return WidthFit(fit=f, exponent=p, exponent_se=p_se, nu=-1.0 / p, nu_se=p_se / p**2)


# ---------------------------------------------------------------- collapse


def _curves(N: np.ndarray, x: np.ndarray, y: np.ndarray, se: np.ndarray):
    Nv, xv, yv, sv = (np.asarray(v, dtype=float).ravel() for v in (N, x, y, se))
    if not (Nv.size == xv.size == yv.size == sv.size):
        raise ValueError("N, x, y, se differ in length")
    for name, v in (("N", Nv), ("x", xv), ("y", yv), ("se", sv)):
        if not np.all(np.isfinite(v)):
            raise ValueError(f"{name} must be finite (no NaN or inf)")
    if np.any(Nv <= 0) or np.any(sv <= 0):
        raise ValueError("N and se must be > 0")
    sizes = np.unique(Nv)
    if sizes.size < 2:
        raise ValueError(f"need >= 2 sizes to collapse, got {sizes.size}")
    return Nv, xv, yv, sv, sizes


def _quality_terms(Nv, xv, yv, sv, sizes, a: float, b: float,
                   bandwidth: float) -> tuple[np.ndarray, np.ndarray]:
    """Normalized squared deviations of points from the master curve of the other
    sizes, and their weights in ``S`` (0 for points no other size covers).

    The master curve at a point is the inverse-variance mean, over the other sizes
    that cover it, of a kernel-weighted local-linear fit to that size's points
    (Gaussian kernel, width ``bandwidth`` times the size's scaled x range), with
    its variance propagated from the points' errors. Houdayer and Hartmann use the
    two bracketing points of each size; on scattered noisy data that makes ``S``
    jump whenever a bracket changes and rough on the scale of the point spacing,
    so its minimum wanders and its curvature means little. The kernel keeps
    ``S`` smooth; each size's weight also tapers linearly to 0 across its first
    and last interval, so that points entering or leaving its range do not make
    ``S`` jump either.
    """
    X, Y, dY = xv * Nv**b, yv * Nv**a, sv * Nv**a
    sw = np.zeros_like(X)  # sum of taper * w
    swy = np.zeros_like(X)
    sw2 = np.zeros_like(X)  # sum of taper^2 * w, for the variance of the mean
    cover = np.zeros_like(X)
    for n in sizes:
        on = Nv == n
        Xq, Yq, vq = X[on], Y[on], dY[on] ** 2
        if Xq.size < 3:
            continue
        xs = np.sort(Xq)
        h = bandwidth * (xs[-1] - xs[0])
        D = Xq[None, :] - X[:, None]
        K = np.exp(-0.5 * (D / h) ** 2) / vq
        s0, s1, s2 = K.sum(1), (K * D).sum(1), (K * D * D).sum(1)
        L = K * (s2[:, None] - D * s1[:, None])
        det = s0 * s2 - s1 * s1
        good = det > 1e-12 * s0 * s2
        L[good] /= det[good, None]
        yi = L @ Yq
        var = (L * L) @ vq
        first, last = max(xs[1] - xs[0], 1e-300), max(xs[-1] - xs[-2], 1e-300)
        taper = np.clip((X - xs[0]) / first, 0, 1) * np.clip((xs[-1] - X) / last, 0, 1)
        taper[on | ~good] = 0.0
        w = np.where(taper > 0, 1.0 / np.where(taper > 0, var, 1.0), 0.0)
        sw += taper * w
        swy += taper * w * np.where(taper > 0, yi, 0.0)
        sw2 += taper**2 * w
        cover += taper
    ok = sw > 0
    terms = np.zeros_like(X)
    Yhat = swy[ok] / sw[ok]
    terms[ok] = (Y[ok] - Yhat) ** 2 / (dY[ok] ** 2 + sw2[ok] / sw[ok] ** 2)
    return terms, np.minimum(cover, 1.0)


def collapse_quality(N: np.ndarray, x: np.ndarray, y: np.ndarray, se: np.ndarray,
                     *, a: float, b: float, bandwidth: float = 0.02) -> tuple[float, float]:
    """Houdayer-Hartmann ``S`` of ``y N^a`` against ``x N^b``, and the number of
    terms it averages (points covered by another size, fractional near the
    ends of a size's range).

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import collapse_quality
    >>> N = np.repeat([100.0, 200.0, 400.0], 20)
    >>> x = np.tile(np.linspace(0.005, 0.05, 20), 3) * 100 / N * 2
    >>> y = N ** -0.5 * np.exp(-x * N)
    >>> S_true, n = collapse_quality(N, x, y, 0.01 * y, a=0.5, b=1.0)
    >>> S_wrong, _ = collapse_quality(N, x, y, 0.01 * y, a=0.3, b=1.0)
    >>> bool(S_true < 1 < S_wrong), n > 0
    (True, True)
    """
    t, c = _quality_terms(*_curves(N, x, y, se), a, b, bandwidth)
    n = float(c.sum())
    return (float(c @ t / n) if n > 0 else np.inf), n


def collapsed_frame(N: np.ndarray, x: np.ndarray, y: np.ndarray, se: np.ndarray,
                    *, a: float, b: float) -> pd.DataFrame:
    """Data in collapse coordinates, for plotting: N, x, y, se, X = x N^b,
    Y = y N^a, Y_se = se N^a.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import collapsed_frame
    >>> N = np.repeat([100.0, 400.0], 3)
    >>> x = np.tile([0.01, 0.02, 0.03], 2)
    >>> y = N ** -0.5 * np.exp(-x * N)
    >>> df = collapsed_frame(N, x, y, np.full(6, 1e-3), a=0.5, b=1.0)
    >>> list(df.columns), df["Y"].round(4).tolist()[:3]  # Y = exp(-X)
    (['N', 'x', 'y', 'se', 'X', 'Y', 'Y_se'], [0.3679, 0.1353, 0.0498])
    """
    Nv, xv, yv, sv, _ = _curves(N, x, y, se)
    return pd.DataFrame(dict(N=Nv, x=xv, y=yv, se=sv, X=xv * Nv**b, Y=yv * Nv**a,
                             Y_se=sv * Nv**a))


@dataclass(frozen=True, eq=False)
class CollapseResult:
    """Result of ``collapse``: exponents with curvature errors (NaN for fixed ones),
    ``S`` at the optimum and its (fractional) number of terms; ``covariance`` over
    the fitted exponents in ``params`` order; bootstrap errors and replicates
    (columns a, b) when asked for.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import collapse
    >>> N = np.repeat([100.0, 200.0, 400.0], 20)
    >>> x = np.tile(np.linspace(0.005, 0.05, 20), 3) * 100 / N * 2
    >>> y = N ** -0.5 * np.exp(-x * N)
    >>> res = collapse(N, x, y, 0.01 * y, a0=0.5, b0=0.9, fit_a=False)
    >>> res.params, round(res.a, 6), round(res.b, 2), res.covariance.shape
    (('b',), 0.5, 1.0, (1, 1))
    """

    a: float
    a_se: float
    b: float
    b_se: float
    S: float
    n_terms: float
    covariance: np.ndarray
    params: tuple[str, ...]
    success: bool
    a_boot_se: float = np.nan
    b_boot_se: float = np.nan
    boot: np.ndarray = field(default_factory=lambda: np.empty((0, 2)), repr=False)

    def frame(self, N: np.ndarray, x: np.ndarray, y: np.ndarray,
              se: np.ndarray) -> pd.DataFrame:
        return collapsed_frame(N, x, y, se, a=self.a, b=self.b)


def collapse(
    N: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    se: np.ndarray,
    *,
    a0: float,
    b0: float,
    fit_a: bool = True,
    fit_b: bool = True,
    min_overlap: float = 0.3,
    bandwidth: float = 0.02,
    n_boot: int = 0,
    seed: int | np.random.Generator | None = None,
) -> CollapseResult:
    """Exponents ``a, b`` minimizing the collapse quality of ``y N^a`` vs ``x N^b``.

    Parameters
    ----------
    N, x, y, se : one row per point (each may have its own x), ``se`` the error of y.
    a0, b0 : starting values; with ``fit_a=False`` (``fit_b=False``) ``a`` (``b``)
        stays fixed there.
    min_overlap : exponents for which fewer than this fraction of points are
        covered by another size are rejected (``S = inf``): without it the
        optimizer could shrink the overlap to a few lucky points.
    bandwidth : kernel width of the master curve, as a fraction of each size's
        scaled x range (smaller: less bias, rougher ``S``).
    n_boot, seed : bootstrap replicates (points resampled with replacement within
        each size, each refitted) for ``a_boot_se, b_boot_se``; ``seed`` required then.

    Errors ``a_se, b_se``: ``cov = 2 H^-1`` with ``H`` the Hessian of the total
    ``n_terms * S`` (the ``Delta chi2 = 1`` criterion), by central differences with
    steps set to the error itself (one refinement). Every point enters ``S`` both
    as data and through the master curve of the others, so the terms are
    correlated and these errors are optimistic (by about 1.5x on synthetic data);
    prefer the bootstrap ones.

    Examples
    --------
    Data on the scaling form ``y = N^-a f(x N^b)`` with ``a = 1/2``, ``b = 1``: the
    collapse finds both exponents:

    >>> import numpy as np
    >>> from ensembles import collapse
    >>> N = np.repeat([100.0, 200.0, 400.0], 20)
    >>> x = np.tile(np.linspace(0.005, 0.05, 20), 3) * 100 / N * 2
    >>> y = N ** -0.5 * np.exp(-x * N)
    >>> res = collapse(N, x, y, 0.01 * y, a0=0.4, b0=0.9)
    >>> res.success, round(res.a, 2), round(res.b, 2)
    (True, 0.5, 1.0)
    """
    data = _curves(N, x, y, se)
    free = [i for i, f in enumerate((fit_a, fit_b)) if f]
    if not free:
        raise ValueError("nothing to fit: fit_a and fit_b are both False")
    if n_boot and seed is None:
        raise ValueError("n_boot > 0 needs an explicit seed")
    p0 = np.array([a0, b0], dtype=float)
    objective = _CollapseObjective(p0, free, min_overlap, bandwidth)
    if not np.isfinite(objective(data, True)(p0[free])):
        raise ValueError(f"at the start (a0, b0) = ({a0}, {b0}) fewer than {min_overlap:.0%} of "
                         "the points overlap another size")
    # the mean S is minimized (not the total), so that a move that changes how many
    # points overlap is not rewarded for dropping terms
    q, success = _nelder_mead(objective(data, True), p0[free],
                              0.05 * np.maximum(np.abs(p0[free]), 0.2))
    cov = _hessian_covariance(objective(data, False), q)
    good_cov = bool(np.all(np.isfinite(cov)))
    p = objective.full(q)
    se_full = np.full(2, np.nan)
    se_full[free] = np.sqrt(np.diag(cov))
    boot = np.empty((0, 2))
    if n_boot:
        step = 2.0 * (se_full[free] if good_cov else 0.05 * np.maximum(np.abs(q), 0.2))
        boot = _bootstrap_exponents(data, objective, q, step, n_boot, seed)
    bse = np.std(boot, axis=0, ddof=1) if n_boot > 1 else np.full(2, np.nan)
    bse[[i for i in range(2) if i not in free]] = np.nan
    S, n_terms = collapse_quality(*data[:4], a=p[0], b=p[1], bandwidth=bandwidth)
    return CollapseResult(
        a=float(p[0]), a_se=float(se_full[0]), b=float(p[1]), b_se=float(se_full[1]),
        S=S, n_terms=n_terms, covariance=cov, params=tuple("ab"[i] for i in free),
        success=success and good_cov, a_boot_se=float(bse[0]), b_boot_se=float(bse[1]),
        boot=boot,
    )


class _CollapseObjective:
    """The collapse quality as a function of the free exponents ``q`` (the others held at
    ``p0``): ``objective(d, mean)(q)`` is the mean ``S`` over the overlapping terms of
    the curves ``d`` (``mean``) or their total, ``inf`` where fewer than
    ``min_overlap`` of the points overlap another size."""

    def __init__(self, p0: np.ndarray, free: list[int], min_overlap: float,
                 bandwidth: float) -> None:
        self.p0, self.free = p0, free
        self.min_overlap, self.bandwidth = min_overlap, bandwidth

    def full(self, q: np.ndarray) -> np.ndarray:
        p = self.p0.copy()
        p[self.free] = q
        return p

    def __call__(self, d, mean: bool) -> Callable[[np.ndarray], float]:
        def f(q: np.ndarray) -> float:
            t, c = _quality_terms(*d, *self.full(q), self.bandwidth)
            n = c.sum()
            if n < self.min_overlap * d[0].size:
                return np.inf
            return float(c @ t / n) if mean else float(c @ t)
        return f


def _hessian_covariance(total: Callable[[np.ndarray], float], q: np.ndarray) -> np.ndarray:
    """``cov = 2 H^-1`` of the total ``S`` at ``q`` by central differences, the steps
    refined once to the errors themselves; NaN where ``H`` is not positive definite."""
    h = np.full(q.size, 1e-3)
    cov = np.full((q.size, q.size), np.nan)
    for _ in range(2):
        try:
            c = 2.0 * np.linalg.inv(_hessian(total, q, h))
        except np.linalg.LinAlgError:
            break
        if not np.all(np.isfinite(np.diag(c)) & (np.diag(c) > 0)):
            break
        cov, h = c, np.sqrt(np.diag(c))
    return cov


def _bootstrap_exponents(data, objective: _CollapseObjective, q: np.ndarray,
                         step: np.ndarray, n_boot: int, seed) -> np.ndarray:
    """``(n_boot, 2)`` exponents refitted on points resampled within each size."""
    rng = np.random.default_rng(seed)
    Nv = data[0]
    groups = [np.flatnonzero(Nv == n) for n in data[4]]
    rows = []
    for _ in range(n_boot):
        idx = np.concatenate([g[rng.integers(0, g.size, g.size)] for g in groups])
        d = tuple(v[idx] for v in data[:4]) + (data[4],)
        # replicates start at the optimum; a tolerance of 1% of the error suffices
        qb, _ = _nelder_mead(objective(d, True), q, step, restarts=2,
                             xatol=0.005 * float(step.min()))
        rows.append(objective.full(qb))
    return np.asarray(rows)


def _nelder_mead(f, q0: np.ndarray, step: np.ndarray, restarts: int = 8,
                 xatol: float = 1e-7) -> tuple[np.ndarray, bool]:
    """Nelder-Mead, restarted from its optimum with a smaller simplex until it stops
    improving: one run often stalls in the long curved valley that a trade-off
    between the exponents makes."""
    q, best, success = np.asarray(q0, dtype=float), np.inf, True
    for _ in range(restarts):
        res = minimize(f, q, method="Nelder-Mead", options=dict(
            initial_simplex=np.vstack([q, q + np.diag(step)]), xatol=xatol, fatol=1e-10,
            maxiter=4000))
        success &= bool(res.success)
        if res.fun >= best - 1e-9:
            break
        q, best = res.x, float(res.fun)
        step = step / 3
    return q, success


def _hessian(f, q: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Central-difference Hessian of ``f`` at ``q`` with per-axis steps ``h``."""
    k = q.size
    H = np.empty((k, k))
    f0 = f(q)
    E = np.diag(h)
    for i in range(k):
        H[i, i] = (f(q + E[i]) - 2 * f0 + f(q - E[i])) / h[i] ** 2
        for j in range(i):
            H[i, j] = H[j, i] = (f(q + E[i] + E[j]) - f(q + E[i] - E[j]) - f(q - E[i] + E[j])
                                 + f(q - E[i] - E[j])) / (4 * h[i] * h[j])
    return H
