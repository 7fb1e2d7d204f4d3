"""A plain, independent threshold method: cold bisection with ``scipy.optimize.linprog``.

Used to cross-check :func:`polycone.threshold` and as the baseline of
``studies/bench_threshold.py``. It shares no code with the toolkit's cone or LP:
the constraints are written out here, contact by contact, from the network's
tables, and every trial is a fresh feasibility LP (``sum T = n_elements``,
``T >= 0``) solved from scratch.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .networks import ContactNetwork
from .results import Result

__all__ = ["NaiveThresholdResult", "naive_threshold"]

#: HiGHS tolerances of each trial; linprog's default 1e-7 lets solver tolerance seed
#: spurious tension that contacts amplify, so that a cone {0} reads as feasible.
_OPTIONS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


def _constraints(net: ContactNetwork):
    """Dense rows of balance (equalities) and of the two caps, as functions of lam."""
    contacts, fibers = net.to_frames()
    start = {}
    n = 0
    for f, N in zip(fibers["fiber"], fibers["N"], strict=True):
        start[int(f)] = n
        n += int(N) + 1
    eq_rows, cap_d, cap_m = [], [], []
    for c in contacts.itertuples(index=False):
        a0 = start[c.fiber_a] + c.k_a - 1
        b0 = start[c.fiber_b] + c.k_b - 1
        d = np.zeros(n)
        d[a0 + 1] += 1.0
        d[a0] -= 1.0
        e = d.copy()
        e[b0 + 1] += 1.0
        e[b0] -= 1.0
        m = np.zeros(n)
        if net.symmetrized:
            for idx in (a0, a0 + 1, b0, b0 + 1):
                m[idx] += c.xi / 4
        else:
            o = a0 if c.over == "a" else b0
            m[o] += c.xi / 2
            m[o + 1] += c.xi / 2
        eq_rows.append(e)
        cap_d.append(d)
        cap_m.append(m)
    bounds = []
    for _f, N, fs, fe in fibers.itertuples(index=False):
        for e_ in range(int(N) + 1):
            free = (e_ == 0 and fs) or (e_ == int(N) and fe)
            bounds.append((0.0, 0.0) if free else (0.0, None))
    return n, np.array(eq_rows), np.array(cap_d), np.array(cap_m), bounds


@dataclass(frozen=True)
class NaiveThresholdResult(Result):
    """Outcome of :func:`naive_threshold`, a :class:`~polycone.results.Result`
    (``status`` ``'locked'`` or ``'never_locks'``, as :class:`~polycone.ThresholdResult`).

    Attributes
    ----------
    lam : float
        Upper end of the final bisection bracket (``inf`` if the cone is {0} at
        ``2/min(xi)``).
    lower : float
        Lower end of the bracket (the solver's word, no proof).
    n_solves : int
        ``linprog`` calls.
    seconds : float
        Wall time.
    network : str

    Examples
    --------
    >>> from polycone import naive_threshold, yarn
    >>> r = naive_threshold(yarn(16, 6, 2, seed=1))
    >>> round(r.lam, 6), bool(r.lam - r.lower <= 1e-9 * r.lam), r.n_solves > 10
    (0.502055, True, True)
    """

    lam: float
    lower: float
    n_solves: int
    seconds: float
    network: str = ""

    MESSAGES = {"locked": "bisected to rtol (the solver's word, no proof)",
                "never_locks": "the cone is {0} at 2 / min(xi)"}
    SUCCESS = frozenset(MESSAGES)

    @property
    def status(self) -> str:
        return "locked" if math.isfinite(self.lam) else "never_locks"

    def _fields(self) -> dict:
        return {"lam_c": self.lam, "lower": self.lower, "network": self.network,
                "method": "naive"}


def naive_threshold(net: ContactNetwork, *, rtol: float = 1e-9) -> NaiveThresholdResult:
    """Threshold by cold bisection on ``[0, 2/min(xi)]`` with ``linprog`` (HiGHS).

    Returns a :class:`NaiveThresholdResult` (``lam``: the upper end of the final
    bracket, ``inf`` if the cone is {0} at ``2/min(xi)``).

    Examples
    --------
    A baseline for :func:`threshold` (:doc:`/benchmarks`); it agrees away from local locks:

    >>> from polycone import naive_threshold, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> bool(abs(naive_threshold(net).lam - threshold(net).lam) < 1e-8 * threshold(net).lam)
    True
    """
    from scipy.optimize import linprog

    t0 = time.perf_counter()
    n, E, Dm, Mm, bounds = _constraints(net)
    A_eq = np.vstack([E, np.ones((1, n))])
    b_eq = np.concatenate([np.zeros(len(E)), [float(n)]])
    n_solves = 0

    def feasible(lam: float) -> bool:
        nonlocal n_solves
        A_ub = np.vstack([Dm - lam * Mm, -Dm - lam * Mm])
        for method in ("highs-ds", "highs-ipm"):  # a second opinion when the first is lost
            res = linprog(np.zeros(n), A_ub=A_ub, b_ub=np.zeros(len(A_ub)), A_eq=A_eq,
                          b_eq=b_eq, bounds=bounds, method=method, options=_OPTIONS)
            n_solves += 1
            if res.status != 4 or "Infeasible" in res.message:
                break
        if res.status == 4 and "primal_status is Infeasible" not in res.message:
            raise RuntimeError(f"linprog status {res.status}: {res.message}")
        if res.status not in (0, 2, 4):
            raise RuntimeError(f"linprog status {res.status}: {res.message}")
        return res.status == 0  # 4 with an infeasible primal: numerical trouble, not a point

    def result(lam: float, lower: float) -> NaiveThresholdResult:
        return NaiveThresholdResult(lam, lower, n_solves, time.perf_counter() - t0,
                                    net.identity())

    hi = 2.0 / float(np.min(net.xi))
    if not feasible(hi):
        return result(float("inf"), hi)
    lo = 0.0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return result(hi, lo)
