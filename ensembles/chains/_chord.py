"""Numba pieces shared by the Gibbs and hit-and-run engines: the chord draw.

:func:`truncated_exponential` is the one inverse CDF every kernel draws a step from;
the status codes and the slots of the per-chain counters are shared too, so that the
kernel protocol (:mod:`ensembles.chains.kernels`) reads every engine's counters alike.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "COUNTER_NAMES",
    "IMPROPER_CHORD",
    "N_EMPTY",
    "N_INF",
    "N_OOB",
    "N_STEPS",
    "OK",
    "STATUS",
    "UNBOUNDED_CHORD",
    "new_counts",
    "truncated_exponential",
]

# status codes of every kernel
OK = 0
UNBOUNDED_CHORD = 1  # uniform law on an unbounded chord
IMPROPER_CHORD = 2  # exponential density not integrable along the chord
# slots of the per-chain counters
N_STEPS, N_EMPTY, N_OOB, N_INF, STATUS = range(5)
COUNTER_NAMES = ("n_steps", "n_empty_chords", "n_out_of_range", "n_infinite_chords")


@njit(cache=True, nogil=True)
def truncated_exponential(lo, hi, rate, u, rate_tol):
    """``t`` on ``[lo, hi]`` with density ``∝ exp(-rate t)``, by inverse CDF of ``u``.

    ``rate = 0`` (or ``|rate| (hi - lo) <= rate_tol``) is the uniform law. Stable for
    huge and tiny rates and for infinite ends (``expm1``/``log1p``). Returns
    ``(t, status)``: :data:`UNBOUNDED_CHORD` or :data:`IMPROPER_CHORD` when the law
    does not exist on the chord.
    """
    length = hi - lo
    if rate == 0.0 or abs(rate) * length <= rate_tol:
        if not np.isfinite(length):
            return 0.0, UNBOUNDED_CHORD
        return lo + u * length, OK
    k = abs(rate)
    if rate > 0.0:
        if not np.isfinite(lo):
            return 0.0, IMPROPER_CHORD
        t = lo - np.log1p(u * np.expm1(-k * length)) / k
    else:
        if not np.isfinite(hi):
            return 0.0, IMPROPER_CHORD
        # 1 - u keeps t increasing in u, a true inverse CDF
        t = hi + np.log1p((1.0 - u) * np.expm1(-k * length)) / k
    return min(max(t, lo), hi), OK



def new_counts() -> np.ndarray:
    return np.zeros(5, dtype=np.int64)
