"""Quenched averages over disorder samples: thresholds and their distribution.

Per-sample thresholds are heavy-tailed at small N (samples that lock only when
some contact reaches ``lam xi = 2``, and samples that never lock), so the mean,
the median and the 1/2 crossing of the locking probability differ; each is
reported with its own error.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd
from scipy import stats

__all__ = [
    "ThresholdSummary",
    "locking_curve",
    "median_interval",
    "median_se_from_interval",
    "summarize_thresholds",
]


@dataclass(frozen=True)
class ThresholdSummary:
    """Statistics of per-sample ``N <lambda>_c`` over one parameter point.

    ``mean, se``: over locked samples; ``median``: over all samples (never-locking
    ones count as +inf). ``median_lo, median_hi``: a distribution-free 95% interval
    for the median from order statistics (ranks from the Binomial(n, 1/2) law, exact
    whatever the distribution, atoms included); ``median_level``: its actual coverage
    (at least 0.95 once n >= 6, less below, where the interval is the whole sample).
    ``median_se``: the SE derived from that interval, half its width over 1.96 (the
    finite half when the upper end is +inf): never 0 when the interval has width, as
    the bootstrap SE is when most samples sit on one value (e.g. ``N lam_c = 2N``
    local locks); 0 only when the interval is a single point, NaN when the median is
    +inf. ``median_se_boot``: the bootstrap SE, kept for comparison.
    ``crossing``: where the locking probability ``P(N lam)`` (fraction of all samples
    locked at ``N lam``) passes 1/2, which is that median; ``crossing_lo,
    crossing_hi``: the same 95% interval; ``never``: fraction that never lock;
    ``atom``: the largest fraction of samples sharing one value.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import summarize_thresholds
    >>> N_lam = np.random.default_rng(0).normal(7.5, 0.3, size=200)
    >>> s = summarize_thresholds(N_lam, seed=0)
    >>> round(s.mean, 1), round(s.median, 1)
    (7.5, 7.5)
    >>> bool(s.crossing_lo < 7.5 < s.crossing_hi)  # the median's 95% interval
    True
    >>> s.never, round(s.q10, 1), round(s.q90, 1)  # 7.5 -+ 1.28 x 0.3
    (0.0, 7.1, 7.9)
    """

    n: int
    n_locked: int
    never: float
    mean: float
    se: float
    median: float
    median_se: float
    crossing: float
    crossing_lo: float
    crossing_hi: float
    q10: float
    q90: float
    median_lo: float = np.nan
    median_hi: float = np.nan
    median_level: float = np.nan
    median_se_boot: float = np.nan
    atom: float = np.nan

    def as_dict(self) -> dict:
        return asdict(self)


#: the normal quantile that turns a 95% interval into a standard error
Z95 = float(stats.norm.ppf(0.975))


def median_interval(values: np.ndarray, level: float = 0.95) -> tuple[float, float, float]:
    """Distribution-free interval for the median: order statistics ``x_(l) <= x_(u)``
    with ``l`` the largest rank such that ``P(B <= l - 1) <= (1 - level)/2`` for ``B ~
    Binomial(n, 1/2)`` and ``u = n + 1 - l``. It covers the population median with
    probability ``>= level`` for any distribution (ties included: an interval from
    order statistics only gets wider, never shorter, on an atom). Returns ``(lo, hi,
    coverage)``; with too few values for ``level`` it is ``(min, max)`` and its
    coverage ``1 - 2^(1-n)``."""
    xs = np.sort(np.asarray(values, dtype=float).ravel())
    n = xs.size
    if n == 0:
        raise ValueError("values is empty")
    if not 0 < level < 1:
        raise ValueError(f"level must lie in (0, 1), got {level}")
    cdf = stats.binom.cdf(np.arange(n), n, 0.5)  # cdf[k] = P(B <= k)
    ok = np.flatnonzero(cdf <= (1 - level) / 2)  # l - 1 for admissible ranks l
    l = int(ok[-1]) + 1 if ok.size else 1
    l = min(l, (n + 1) // 2)
    u = n + 1 - l
    coverage = 1.0 - 2.0 * (float(cdf[l - 1]) if l >= 2 else 0.5**n)
    return float(xs[l - 1]), float(xs[u - 1]), coverage


def median_se_from_interval(median: float, lo: float, hi: float, *, z: float = Z95) -> float:
    """SE of a median from its 95% interval: half the width over ``z``; with ``hi =
    +inf`` (never-locking samples above the median) the finite half ``median - lo``."""
    if not np.isfinite(median):
        return np.nan
    if np.isfinite(hi) and np.isfinite(lo):
        return float((hi - lo) / (2 * z))
    if np.isfinite(lo):
        return float((median - lo) / z)
    return np.nan


def summarize_thresholds(values: np.ndarray, *, n_boot: int = 400,
                         seed: int = 0) -> ThresholdSummary:
    """Summarize per-sample ``N lam_c`` (``inf`` for samples that never lock).

    Examples
    --------
    More in :doc:`/tutorials/04_ensembles` and :doc:`/findings/threshold`.

    >>> import numpy as np
    >>> from ensembles import summarize_thresholds
    >>> N_lam_c = np.array([7.1, 7.4, 7.6, 7.2, np.inf, 7.9, 7.3, 7.5])  # inf: never locks
    >>> s = summarize_thresholds(N_lam_c, seed=0)
    >>> s.n, s.n_locked, s.never, round(s.median, 3), round(s.mean, 3)
    (8, 7, 0.125, 7.45, 7.429)
    """
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        raise ValueError("values is empty: need at least one sample")
    if np.any(np.isnan(x)):
        raise ValueError("values holds NaN: a failed sample must be raised, not averaged")
    rng = np.random.default_rng(seed)
    locked = x[np.isfinite(x)]
    n = x.size
    mean = float(locked.mean()) if locked.size else np.inf
    se = float(locked.std(ddof=1) / np.sqrt(locked.size)) if locked.size > 1 else np.nan
    median = float(np.median(x))
    boot = np.median(rng.choice(x, size=(n_boot, n)), axis=1)
    fin = boot[np.isfinite(boot)]
    se_boot = float(np.std(fin, ddof=1)) if fin.size > 1 and np.isfinite(median) else np.nan
    lo, hi, level = median_interval(x)
    _, counts = np.unique(x, return_counts=True)
    return ThresholdSummary(
        n=n, n_locked=int(locked.size), never=float(1 - locked.size / n), mean=mean, se=se,
        median=median, median_se=median_se_from_interval(median, lo, hi), crossing=median,
        crossing_lo=lo, crossing_hi=hi, q10=float(np.quantile(x, 0.1)),
        q90=float(np.quantile(x, 0.9)), median_lo=lo, median_hi=hi, median_level=level,
        median_se_boot=se_boot, atom=float(counts.max() / n),
    )


def locking_curve(values: np.ndarray, grid: np.ndarray) -> pd.DataFrame:
    """``P(N lam)``: fraction of samples locked at each ``N lam`` in ``grid``, with its
    binomial standard error.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import locking_curve
    >>> N_lam_c = np.array([7.1, 7.4, 7.6, 7.2, np.inf, 7.9, 7.3, 7.5])
    >>> locking_curve(N_lam_c, np.array([7.0, 7.35, 8.0]))["P"].tolist()
    [0.0, 0.375, 0.875]
    """
    x = np.asarray(values, dtype=float)
    p = (x[None, :] <= np.asarray(grid, dtype=float)[:, None]).mean(axis=1)
    return pd.DataFrame({"N_lam_c": grid, "P": p, "P_se": np.sqrt(p * (1 - p) / x.size)})
