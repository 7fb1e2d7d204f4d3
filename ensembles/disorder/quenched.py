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

__all__ = ["ThresholdSummary", "locking_curve", "summarize_thresholds"]


@dataclass(frozen=True)
class ThresholdSummary:
    """Statistics of per-sample ``N <lambda>_c`` over one parameter point.

    ``mean, se``: over locked samples; ``median, median_se``: over all samples
    (never-locking ones count as +inf), bootstrap error; ``crossing``: where the
    locking probability ``P(N lam)`` (fraction of all samples locked at ``N lam``)
    passes 1/2, which is that median; ``crossing_lo, crossing_hi``: a 95%
    binomial interval for it; ``never``: fraction that never lock.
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

    def as_dict(self) -> dict:
        return asdict(self)


def summarize_thresholds(values: np.ndarray, n_boot: int = 400, seed: int = 0) -> ThresholdSummary:
    """Summarize per-sample ``N lam_c`` (``inf`` for samples that never lock)."""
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
    median_se = float(np.std(fin, ddof=1)) if fin.size > 1 and np.isfinite(median) else np.nan
    xs = np.sort(x)
    # order statistics bracketing the median at 95% (normal approximation to the binomial)
    k = 1.96 * np.sqrt(n) / 2
    lo = xs[max(0, int(np.floor(n / 2 - k)) - 1)]
    hi = xs[min(n - 1, int(np.ceil(n / 2 + k)))]
    return ThresholdSummary(
        n=n, n_locked=int(locked.size), never=float(1 - locked.size / n), mean=mean, se=se,
        median=median, median_se=median_se, crossing=median, crossing_lo=float(lo),
        crossing_hi=float(hi), q10=float(np.quantile(x, 0.1)), q90=float(np.quantile(x, 0.9)),
    )


def locking_curve(values: np.ndarray, grid: np.ndarray) -> pd.DataFrame:
    """``P(N lam)``: fraction of samples locked at each ``N lam`` in ``grid``, with its
    binomial standard error."""
    x = np.asarray(values, dtype=float)
    p = (x[None, :] <= np.asarray(grid, dtype=float)[:, None]).mean(axis=1)
    return pd.DataFrame({"N_lam": grid, "P": p, "P_se": np.sqrt(p * (1 - p) / x.size)})
