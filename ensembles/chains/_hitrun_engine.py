"""The coordinate (and random-direction) hit-and-run engine, in numba.

Works on ``{G y <= h}`` with rows of unit norm (CSR for random directions, CSC for
coordinate steps) and keeps the slack ``r = h - G y`` up to date, recomputing it
periodically. Used by the ``'generic'`` kernel
(:class:`ensembles.chains.kernels.CoordinateKernel`) and by the public sampler of
:mod:`ensembles.chains.hitrun`.
Arrays reach numba as NamedTuples (:class:`HitRunArrays`, :class:`HitRunWork`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ensembles.chains._chord import (
    N_EMPTY,
    N_INF,
    N_OOB,
    N_STEPS,
    OK,
    STATUS,
    new_counts,
    truncated_exponential,
)

__all__ = [
    "CHORD_SUM",
    "MAX_DRIFT",
    "MIN_SLACK",
    "STEP_SUM",
    "HitRunArrays",
    "HitRunWork",
    "hitrun_advance",
    "hitrun_arrays",
    "hitrun_work",
]


class HitRunArrays(NamedTuple):
    """``{G y <= h}`` (rows unit norm) as CSR and CSC, and the rate of ``exp(-rate . y)``."""

    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    colptr: np.ndarray
    rowidx: np.ndarray
    cdata: np.ndarray
    h: np.ndarray
    rate: np.ndarray


class HitRunWork(NamedTuple):
    """Working arrays of one hit-and-run chain: the point, its slack, counters, sums."""

    y: np.ndarray
    r: np.ndarray
    counts: np.ndarray
    sums: np.ndarray  # chord length sum, step sum, least slack met, largest drift


CHORD_SUM, STEP_SUM, MIN_SLACK, MAX_DRIFT = range(4)


def hitrun_work(y0: np.ndarray, r0: np.ndarray) -> HitRunWork:
    return HitRunWork(np.array(y0, dtype=float), np.array(r0, dtype=float), new_counts(),
                      np.array([0.0, 0.0, np.inf, 0.0]))


@njit(cache=True, nogil=True)
def _ratio_bound(slack, a, lo, hi, dir_tol, oob_tol):
    """Narrow the chord ``[lo, hi]`` by one row ``t a <= slack``; also: was it outside?"""
    out = slack < -oob_tol
    # a point that drifted slightly outside is treated as on the facet, so the chord
    # still contains t = 0 and the next steps move it back inside
    s = slack if slack > 0.0 else 0.0
    # |a| <= dir_tol: parallel to the facet within rounding, the ratio would be noise
    if a > dir_tol:
        t = s / a
        if t < hi:
            hi = t
    elif a < -dir_tol:
        t = s / a
        if t > lo:
            lo = t
    return lo, hi, out


@njit(cache=True, nogil=True)
def _refresh_slack(P, w, oob_tol):
    """Recompute ``r = h - G y`` from scratch; record drift and points outside."""
    outside = False
    for i in range(P.h.shape[0]):
        acc = P.h[i]
        for p in range(P.indptr[i], P.indptr[i + 1]):
            acc -= P.data[p] * w.y[P.indices[p]]
        drift = abs(acc - w.r[i])
        if drift > w.sums[MAX_DRIFT]:
            w.sums[MAX_DRIFT] = drift
        if acc < -oob_tol:
            outside = True
        w.r[i] = acc
    if outside:
        w.counts[N_OOB] += 1


@njit(cache=True, nogil=True)
def _coordinate_chord(colptr, rowidx, cdata, r, j, sums, dir_tol, oob_tol):
    """Chord along axis ``j`` (one sparse column); also: was the point outside a row?"""
    lo = -np.inf
    hi = np.inf
    outside = False
    for p in range(colptr[j], colptr[j + 1]):
        i = rowidx[p]
        lo, hi, bad = _ratio_bound(r[i], cdata[p], lo, hi, dir_tol, oob_tol)
        outside |= bad
        if r[i] < sums[MIN_SLACK]:
            sums[MIN_SLACK] = r[i]
    return lo, hi, outside


@njit(cache=True, nogil=True)
def _random_chord(indptr, indices, data, r, u, gu, sums, dir_tol, oob_tol):
    """Chord along the unit direction ``u`` (one sparse mat-vec, kept in ``gu``)."""
    lo = -np.inf
    hi = np.inf
    outside = False
    for i in range(r.shape[0]):
        a = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            a += data[p] * u[indices[p]]
        gu[i] = a
        lo, hi, bad = _ratio_bound(r[i], a, lo, hi, dir_tol, oob_tol)
        outside |= bad
        if r[i] < sums[MIN_SLACK]:
            sums[MIN_SLACK] = r[i]
    return lo, hi, outside


@njit(cache=True, nogil=True)
def _random_direction(u, rate, rng):
    """Fill ``u`` with a uniformly random unit vector; return the rate along it."""
    norm2 = 0.0
    for q in range(u.shape[0]):
        u[q] = rng.standard_normal()
        norm2 += u[q] * u[q]
    inv = 1.0 / np.sqrt(norm2)
    slope = 0.0
    for q in range(u.shape[0]):
        u[q] *= inv
        slope += rate[q] * u[q]
    return slope


@njit(cache=True, nogil=True)
def hitrun_advance(P, w, rng, out, thin, random_dir, refresh_every, dir_tol, oob_tol,
                   rate_tol):
    """Run ``out.shape[0] * thin`` hit-and-run steps, storing every thin-th ``y``.

    ``P.rate`` is all zeros for the uniform target. The slack is recomputed every
    ``refresh_every`` steps (counted over the chain's life, so pieces equal one run).
    The step functions take plain arrays (unpacked once), as in the Gibbs kernel.
    """
    y, r, counts, sums = w.y, w.r, w.counts, w.sums
    colptr, rowidx, cdata, rate = P.colptr, P.rowidx, P.cdata, P.rate
    d = y.shape[0]
    u = np.empty(d)
    gu = np.empty(r.shape[0])
    for k in range(out.shape[0]):
        for _ in range(thin):
            counts[N_STEPS] += 1
            if refresh_every > 0 and counts[N_STEPS] % refresh_every == 0:
                _refresh_slack(P, w, oob_tol)
            j = 0
            if random_dir:
                slope = _random_direction(u, rate, rng)
                lo, hi, outside = _random_chord(P.indptr, P.indices, P.data, r, u, gu, sums,
                                                dir_tol, oob_tol)
            else:
                j = rng.integers(0, d)
                slope = rate[j]
                lo, hi, outside = _coordinate_chord(colptr, rowidx, cdata, r, j, sums, dir_tol,
                                                    oob_tol)
            if outside:
                counts[N_OOB] += 1
            if not lo < hi:
                counts[N_EMPTY] += 1
            t, status = truncated_exponential(lo, hi, slope, rng.random(), rate_tol)
            if status != OK:
                counts[STATUS] = status
                return
            if np.isfinite(hi - lo):
                sums[CHORD_SUM] += hi - lo
            else:
                counts[N_INF] += 1
            sums[STEP_SUM] += abs(t)
            if random_dir:
                for q in range(d):
                    y[q] += t * u[q]
                for i in range(r.shape[0]):
                    r[i] -= t * gu[i]
            else:
                y[j] += t
                for p in range(colptr[j], colptr[j + 1]):
                    r[rowidx[p]] -= t * cdata[p]
        out[k, :] = y


def hitrun_arrays(Gn, Gc, hn: np.ndarray, rate: np.ndarray) -> HitRunArrays:
    return HitRunArrays(Gn.indptr, Gn.indices, Gn.data, Gc.indptr, Gc.indices, Gc.data,
                        hn, rate)

