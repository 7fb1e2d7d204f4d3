"""The numba engine of augmented Gibbs chains: cycle sweeps, then dense line steps.

A draw of :class:`ensembles.chains.augmented.AugmentedKernel` is one call of the Gibbs
engine (:func:`ensembles.chains._gibbs.gibbs_advance`, ``thin`` cycle steps, ending in
a refresh that leaves ``z`` and ``T`` exact), then ``n_dense`` exact Gibbs steps along
fixed dense directions of the cone, then a refresh. A dense step reads every element
and every active cap once (O(n_elements + n_contacts)): its chord is the intersection
of ``T_e + t dT_e >= 0`` and of the two rows of each cap ``lam xi_c (T_m + t dT_m) -
|z_c + t dz_c| >= 0``, and ``t`` is drawn from the same truncated exponential as a
cycle step (rate ``beta * sum(dT)``). The directions are fixed for the life of the
kernel and each step picks one uniformly, independently of the state, so every step,
and the composition, leaves ``exp(-beta sum T)`` on the cone invariant.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ensembles.chains._chord import (
    IMPROPER_CHORD,
    N_EMPTY,
    N_INF,
    N_OOB,
    OK,
    STATUS,
    truncated_exponential,
)
from ensembles.chains._gibbs import gibbs_advance, gibbs_refresh

__all__ = ["augmented_advance", "dense_chord"]


@njit(cache=True, nogil=True)
def dense_chord(z, T, dz, dT, zero, o0, o1, lx, qslot, counts):
    """The chord ``[lo, hi]`` of the cone through ``(z, T)`` along ``(dz, dT)``."""
    lo = -np.inf
    hi = np.inf
    for e in range(T.shape[0]):
        d = dT[e]
        if d == 0.0 or zero[e]:
            continue
        x = T[e]
        if x < 0.0:
            counts[N_OOB] += 1
            x = 0.0  # rounding put it just outside: treat it as on the facet
        if d > 0.0:
            lo = max(lo, -x / d)
        else:
            hi = min(hi, x / -d)
    for c in range(qslot.shape[0]):
        if qslot[c] < 0:
            continue  # inactive: passes nothing, and no direction moves it
        tm = lx[c] * 0.5 * (T[o0[c]] + T[o1[c]])
        dtm = lx[c] * 0.5 * (dT[o0[c]] + dT[o1[c]])
        for sgn in (-1.0, 1.0):
            a = max(tm + sgn * z[c], 0.0)
            b = dtm + sgn * dz[c]
            if b > 0.0:
                lo = max(lo, -a / b)
            elif b < 0.0:
                hi = min(hi, a / -b)
    return lo, hi


@njit(cache=True, nogil=True)
def _dense_steps(a, w, beta, rng, dz, dT, g, n_dense, rate_tol):
    """``n_dense`` Gibbs steps along directions picked uniformly from the rows of
    ``dz``/``dT`` (``g``: their ``d sum T / dt``); ``w.z`` and ``w.T`` are kept exact
    enough for the chords, and the caller refreshes after. False if a chord was
    improper (the status is set)."""
    z, T, counts = w.z, w.T, w.counts
    k = dz.shape[0]
    for _ in range(n_dense):
        j = rng.integers(0, k)
        lo, hi = dense_chord(z, T, dz[j], dT[j], a.zero, a.o0, a.o1, a.lx, a.qslot, counts)
        if not lo < hi:
            counts[N_EMPTY] += 1
            continue
        if not np.isfinite(hi - lo):
            counts[N_INF] += 1
        t, status = truncated_exponential(lo, hi, beta * g[j], rng.random(), rate_tol)
        if status != OK:
            counts[STATUS] = IMPROPER_CHORD
            return False
        for v in range(z.shape[0]):
            z[v] += t * dz[j, v]
        for e in range(T.shape[0]):
            T[e] += t * dT[j, e]
    return True


@njit(cache=True, nogil=True)
def augmented_advance(a, w, B, beta, rng, out_R, out_z, thin, rate_tol, push, dz, dT, g,
                      n_dense):
    """``out_R.shape[0]`` draws, each ``thin`` cycle steps then ``n_dense`` dense steps.

    Arguments as for :func:`ensembles.chains._gibbs.gibbs_advance`, plus the dense
    directions ``dz`` (k, n_var), ``dT`` (k, n_elements) and ``g`` (k,). The generator
    is read in the same order whatever the blocks, so a chain advanced in pieces is one
    run, bit for bit.
    """
    one_R = np.empty(1)
    no_z = np.empty((0, w.z.shape[0]))
    store_z = out_z.shape[0] > 0
    for k in range(out_R.shape[0]):
        gibbs_advance(a, w, B, beta, rng, one_R, no_z, thin, rate_tol, push)
        if w.counts[STATUS] != OK:
            return
        if n_dense > 0:
            if not _dense_steps(a, w, beta, rng, dz, dT, g, n_dense, rate_tol):
                return
            one_R[0] = gibbs_refresh(a, w, B)
        out_R[k] = one_R[0]
        if store_z:
            out_z[k, :] = w.z
