"""The feasible-tension cone of a contact network, as sparse constraints.

For tensions ``T`` (one per element, flat, see ``ContactNetwork.offsets``) the cone
at mean transfer coefficient ``lam`` is

* ``T >= 0``, and ``T = 0`` on free-end elements;
* force balance, one row per contact: ``D_a + D_b = 0`` with
  ``D_a = T[a, k_a] - T[a, k_a - 1]``;
* two caps per contact: ``+-D_a - lam * xi_c * T_m,c <= 0``, with ``T_m`` the mean
  tension of the over-wrapped fiber on both sides of the contact (or of all four
  elements for a symmetrized network).

Matrices are built once per network; ``lam`` enters only as ``D -+ lam * M``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .networks import ContactNetwork

__all__ = ["Cone", "ConeCheck", "ContactResiduals", "tension_cone"]

#: Default relative tolerance of the independent certificate check.
CERT_RTOL = 1e-9
#: Below this fraction of max(T) a contact's residual is decided exactly (docs/model.md#10).
LOCAL_FLOOR = 1e-6
#: Relative round-off :meth:`Cone.own_lam` forgives by default (8 units of float64).
ROUNDOFF_RTOL = 8 * float(np.finfo(float).eps)
#: Where :meth:`Cone.check` decides the contacts below the floor in rational arithmetic.
EXACT_SCOPES = ("local", "global")


@dataclass(frozen=True)
class ConeCheck:
    """Residuals of a tension vector against the cone (docs/model.md#10, "certified").

    ``balance``: largest ``|D_a + D_b|`` and ``cap``: largest cap excess
    ``|D_a| - lam xi T_m``, each relative to the largest of the four tensions at that
    contact, over the contacts whose largest tension is at least ``local_floor * max(T)``;
    ``negative``: largest ``-T`` and ``ends``: largest tension on a free end, relative
    to ``scale = max(T)``. ``worst`` names the constraint with the largest residual.
    ``exact`` is None when every loaded contact is above the floor; otherwise the state
    spans more decades than floating point can judge, and ``exact`` says whether the
    rational state on the contacts below the floor (:meth:`Cone.exact_state` with
    ``contacts``; the whole support with ``exact_scope='global'``) holds their
    constraints exactly, agrees with ``T`` to ``rtol`` of ``max(T)`` and keeps the
    decidable contacts next to them within ``rtol`` (:meth:`Cone.check`). ``ok`` is
    True when every residual is ``<= rtol`` and ``exact`` is not False.

    Examples
    --------
    >>> import numpy as np
    >>> from polycone import tension_cone, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> r = threshold(net)
    >>> c = tension_cone(net).check(r.T, r.lam)
    >>> c.ok, bool(c.max_residual < 1e-9)
    (True, True)
    >>> tension_cone(net).check(r.T, 0.9 * r.lam).ok  # below lam_c some cap fails
    False
    """

    balance: float
    cap: float
    negative: float
    ends: float
    scale: float
    rtol: float
    worst: str
    exact: bool | None = None

    @property
    def max_residual(self) -> float:
        return max(self.balance, self.cap, self.negative, self.ends)

    @property
    def ok(self) -> bool:
        return self.scale > 0 and self.max_residual <= self.rtol and self.exact is not False


@dataclass(frozen=True)
class ContactResiduals:
    """Per-contact residuals of a tension vector, each relative to that contact's own
    tension scale ``local`` (the largest of the four tensions at it): the one rule that
    :meth:`Cone.check`, the polishing of :class:`polycone.SliceLP` and
    :class:`polycone.StrengthLP`, the active caps of :mod:`polycone.extremality` and
    :meth:`Cone.exact_state` share (:meth:`Cone.residuals`).

    ``balance``: ``|D_a + D_b| / local``; ``plus``, ``minus``: the signed cap margins
    ``(+-D_a - lam xi T_m) / local`` (``> 0``: violated, ``0``: tight); ``decidable``:
    ``local >= local_floor * max(T)``, where floating point can judge the contact (below,
    :meth:`Cone.check` decides exactly). A contact with no tension has residuals 0.

    Examples
    --------
    >>> from polycone import tension_cone, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> r = threshold(net)
    >>> res = tension_cone(net).residuals(r.T, r.lam)
    >>> res.cap.shape  # one residual per contact
    (96,)
    >>> bool(res.cap.max() < 1e-9), int(res.failing(rtol=1e-9).sum())
    (True, 0)
    >>> below = tension_cone(net).residuals(r.T, 0.9 * r.lam)
    >>> int(below.failing(rtol=1e-9).sum()) > 0
    True
    """

    balance: np.ndarray
    plus: np.ndarray
    minus: np.ndarray
    local: np.ndarray
    decidable: np.ndarray

    @property
    def cap(self) -> np.ndarray:
        """Cap excess ``(|D_a| - lam xi T_m) / local``."""
        return np.maximum(self.plus, self.minus)

    def failing(self, rtol: float) -> np.ndarray:
        """Contacts whose balance or cap residual exceeds ``rtol`` (decidable or not:
        the contacts a polish must look at)."""
        return (self.balance > rtol) | (self.cap > rtol)

    def active(self, rtol: float) -> tuple[np.ndarray, np.ndarray]:
        """The ``+`` and ``-`` caps within ``rtol`` of tight (or violated)."""
        return self.plus >= -rtol, self.minus >= -rtol


@dataclass(frozen=True, eq=False)
class Cone:
    """Sparse constraint data of the tension cone of ``net`` (see module docstring).

    Attributes
    ----------
    E : csr_matrix, (n_contacts, n_elements)
        Force balance, ``E @ T = D_a + D_b`` (zero in the cone).
    D : csr_matrix, (n_contacts, n_elements)
        ``D @ T = D_a``, the tension change across each contact on fiber ``a``.
    M : csr_matrix, (n_contacts, n_elements)
        ``M @ T = xi_c * T_m,c``, so the caps read ``|D @ T| <= lam * (M @ T)``.
    fixed : bool array, (n_elements,)
        Free-end elements, fixed at zero.
    o0, o1, p0, p1 : int arrays, (n_contacts,)
        Elements before/after each contact on its over-wrapped fiber (o) and on the
        other fiber (p).

    Examples
    --------
    >>> from polycone import tension_cone, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> cone = tension_cone(net)
    >>> cone.E.shape  # one force-balance row per contact, one column per element
    (96, 204)
    >>> r = threshold(net)
    >>> bool(cone.slack(r.T, r.lam).min() > -1e-9), cone.check(r.T, r.lam).ok
    (True, True)
    >>> round(float(cone.order_parameter(r.T, 2 * r.lam)), 3)  # N<S>/<T>
    4.511
    """

    net: ContactNetwork
    E: sp.csr_matrix
    D: sp.csr_matrix
    M: sp.csr_matrix
    fixed: np.ndarray
    _a0: np.ndarray
    _b0: np.ndarray
    o0: np.ndarray
    o1: np.ndarray
    p0: np.ndarray
    p1: np.ndarray

    @property
    def n_elements(self) -> int:
        return self.net.n_elements

    @property
    def n_contacts(self) -> int:
        return self.net.n_contacts

    @property
    def breakpoints(self) -> np.ndarray:
        """``2 / xi_c``: above it contact ``c``'s cap holds for every ``T >= 0``."""
        return 2.0 / self.net.xi

    def caps(self, lam: float) -> sp.csr_matrix:
        """``G`` with ``G @ T <= 0`` the ``2 n_contacts`` caps at ``lam`` (+ rows first)."""
        lam = float(lam)
        return sp.vstack([self.D - lam * self.M, -self.D - lam * self.M], format="csr")

    # -- evaluation of a tension vector -----------------------------------------------
    def slack(self, T: np.ndarray, lam: float) -> np.ndarray:
        """Per-contact slack ``S_c = lam xi_c T_m,c - |D_c|`` (>= 0 in the cone)."""
        T = self._as_tensions(T)
        return float(lam) * (self.M @ T) - np.abs(self.D @ T)

    def order_parameter(self, T: np.ndarray, lam: float) -> float:
        """``N <S> / <T>`` (docs/model.md, sec. 6): ``<S> = sum_c S_c / (2 n_contacts)``,
        ``<T>`` the mean over all elements, ``N`` the mean fiber length
        ``ContactNetwork.N_mean``."""
        T = self._as_tensions(T)
        mean_S = self.slack(T, lam).sum() / (2 * self.n_contacts)
        return self.net.N_mean * mean_S / T.mean()

    def own_lam(self, T: np.ndarray, atol: float = 0.0, *,
                rtol: float = ROUNDOFF_RTOL) -> float:
        """Smallest ``lam`` at which every cap excess of ``T`` is ``<= atol + rtol *
        local`` (``local``: the contact's largest tension, :meth:`residuals`).

        ``max_c (|D_c| - atol - rtol local_c) / (xi_c T_m,c)`` over contacts with
        ``T_m > 0``; a contact with ``T_m = 0`` and ``|D_c|`` above that tolerance makes
        it infinite. The default ``rtol`` (8 units of round-off) forgives what a solver
        leaves where fiber ``a`` passes a contact whose over-wrapped fiber carries no
        tension: its two elements equal to an ulp, so ``|D_c|`` of ``1e-16`` of the
        tension against ``T_m = 0`` (three such contacts in the threshold state of
        ``yarn(16, 6, 2, seed=1)``); ``rtol=0`` takes the float vector literally.

        Examples
        --------
        >>> from polycone import tension_cone, threshold, yarn
        >>> net = yarn(16, 6, 2, seed=1)
        >>> r, cone = threshold(net), tension_cone(net)
        >>> cone.own_lam(r.T, rtol=0.0)  # one-ulp transfers with nothing to hold them
        inf
        >>> bool(abs(cone.own_lam(r.T) / r.lam - 1) < 1e-9)
        True
        """
        T = self._as_tensions(T)
        local = np.maximum.reduce([T[self._a0], T[self._a0 + 1], T[self._b0], T[self._b0 + 1]])
        d = np.abs(self.D @ T) - atol - float(rtol) * local
        m = self.M @ T
        pos = m > 0
        if np.any((~pos) & (d > 0)):
            return float("inf")
        if not np.any(pos):
            return 0.0
        return float(max(0.0, np.max(d[pos] / m[pos])))

    def residuals(self, T: np.ndarray, lam: float,
                  *, local_floor: float = LOCAL_FLOOR) -> ContactResiduals:
        """Per-contact residuals of ``T`` at ``lam``, relative to each contact's own
        largest tension (:class:`ContactResiduals`, the one rule every check uses)."""
        T = self._as_tensions(T)
        local = np.maximum.reduce([T[self._a0], T[self._a0 + 1], T[self._b0], T[self._b0 + 1]])
        div = np.where(local > 0, local, 1.0)  # no tension: every numerator is exactly 0
        d, m = self.D @ T, float(lam) * (self.M @ T)
        scale = float(np.max(T)) if T.size else 0.0
        return ContactResiduals(balance=np.abs(self.E @ T) / div, plus=(d - m) / div,
                                minus=(-d - m) / div, local=local,
                                decidable=local >= local_floor * scale)

    def failing_contacts(self, T: np.ndarray, lam: float,
                         rtol: float = CERT_RTOL) -> np.ndarray:
        """Contacts whose balance or cap residual exceeds ``rtol`` (:meth:`residuals`)."""
        return self.residuals(T, lam).failing(rtol)

    def elements_at(self, contacts: np.ndarray) -> np.ndarray:
        """Boolean mask of the elements on either side of the ``contacts`` (a mask)."""
        out = np.zeros(self.n_elements, dtype=bool)
        for arr in (self._a0, self._a0 + 1, self._b0, self._b0 + 1):
            out[arr[contacts]] = True
        return out

    def check(self, T: np.ndarray, lam: float, rtol: float = CERT_RTOL, *,
              local_floor: float = LOCAL_FLOOR, exact_scope: str = "global") -> ConeCheck:
        """Check ``T`` against every constraint of the cone at ``lam``, independently of
        any solver: the definition of a certified state (docs/model.md#10, and
        :class:`ConeCheck`).

        Contact residuals are relative to the contact's own largest tension, so that a
        seed of ``1e-12 max(T)`` that caps near ``lam xi = 2`` amplify is not hidden by
        a tolerance relative to ``max(T)``. Below ``local_floor * max(T)`` solver
        round-off is as large as such a seed, and floating point cannot tell the two
        apart (a cascade along a chain of near-locks carries tension down many decades
        of a cone that is exactly {0}); a state with loaded contacts there is decided
        by the exact rational check instead (:meth:`exact_state`).

        By default (``exact_scope='global'``) the state is made exact on its whole
        support (:meth:`exact_state`), which is cubic in the support's size (more than
        ten minutes at yarn N = 512). ``exact_scope='local'``: the rows of the undecided
        contacts alone, on the support elements at them, are made exact and verified in
        rational arithmetic; the exact values must agree with ``T`` to ``rtol *
        max(T)``, and, put in place of ``T``'s, keep every decidable contact that shares
        an element with them within ``rtol`` in floating point: milliseconds for the few
        contacts of a yarn's ray. The local check is weaker: a state a second-order
        root's distance below the threshold (``self_coupled_fiber(32, seed=25)`` at
        ``lam_c (1 - 3.5e-6)``) passes it and fails the global one, so thresholds use
        the global check and random edges the local one.
        """
        if exact_scope not in EXACT_SCOPES:
            raise ValueError(f"exact_scope must be one of {EXACT_SCOPES}, got {exact_scope!r}")
        T = self._as_tensions(T)
        scale = float(np.max(T)) if T.size else 0.0
        if scale <= 0:
            return ConeCheck(np.inf, np.inf, np.inf, np.inf, 0.0, rtol, "T has no positive entry")
        res = self.residuals(T, lam, local_floor=local_floor)
        above = res.decidable
        below = (res.local > 0) & ~above
        bal = np.where(above, res.balance, 0.0)
        cap = np.where(above, res.cap, 0.0)
        neg = -T / scale
        ends = np.abs(T[self.fixed]) / scale if np.any(self.fixed) else np.zeros(1)
        parts = {
            "balance": (bal, "force balance at contact"),
            "cap": (cap, "cap at contact"),
            "negative": (neg, "T >= 0 at element"),
            "ends": (ends, "free end"),
        }
        worst_name, worst_val, worst_desc = "", -np.inf, ""
        vals = {}
        for name, (arr, desc) in parts.items():
            i = int(np.argmax(arr))
            vals[name] = max(0.0, float(arr[i]))
            if arr[i] > worst_val:
                worst_name, worst_val, worst_desc = name, float(arr[i]), f"{desc} {i}"
        worst = f"{worst_desc} ({worst_name} residual {worst_val:.3g})"
        exact = None
        if np.any(below) and max(vals.values()) <= rtol:
            # only worth the rational arithmetic when floating point passes the rest
            exact = self._exact_fallback(T, lam, below, rtol, local_floor, exact_scope)
            if not exact:
                worst = (f"exact check of the {int(below.sum())} contacts below "
                         f"{local_floor:g} max(T): no rational cone state on T's support there")
        return ConeCheck(
            balance=vals["balance"], cap=vals["cap"], negative=vals["negative"],
            ends=vals["ends"], scale=scale, rtol=rtol, worst=worst, exact=exact,
        )

    def _exact_fallback(self, T: np.ndarray, lam: float, below: np.ndarray, rtol: float,
                        local_floor: float, scope: str) -> bool:
        """:meth:`check`'s exact verdict on the undecided contacts ``below``."""
        scale = float(np.max(T))
        if scope == "global":
            Tq = self.exact_state(T, lam)
            return Tq is not None and float(np.max(np.abs(
                np.array([float(t) for t in Tq]) - T))) <= rtol * scale
        Tq = self.exact_state(T, lam, contacts=below)
        if Tq is None:
            return False
        cols = np.fromiter(Tq, dtype=np.int64, count=len(Tq))
        Tx = T.copy()
        Tx[cols] = [float(v) for v in Tq.values()]
        if float(np.max(np.abs(Tx[cols] - T[cols]))) > rtol * scale:
            return False
        # the decidable contacts that share an element with the exact ones, re-judged
        # in floating point with the exact values in place
        near = np.any(np.isin(self._elements(), cols), axis=0) & ~below
        res = self.residuals(Tx, lam, local_floor=local_floor)
        near &= res.decidable
        return not np.any(near) or float(max(res.balance[near].max(),
                                             res.cap[near].max())) <= rtol

    def exact_state(self, T: np.ndarray, lam: float, *, active_rtol: float = 1e-9,
                    contacts: np.ndarray | None = None):
        """A rational cone state at ``lam`` on the support of ``T``, verified exactly, or
        None.

        The support is ``T > 0`` off the free ends. ``T`` is made exact on the
        constraints it meets, in three tries: (1) balance, and the caps within
        ``active_rtol`` of the contact's largest tension imposed as
        ``+-D T - lam M T = s`` with one common unknown ``s`` (a vertex of the violation
        LP of :mod:`polycone.lp` at ``lam``, whose tight caps share the margin
        ``-s``); (2) balance and those caps tight, ``= 0`` (a vertex of the slice LP,
        a random edge: where the rows do not fix ``s``, as on a few contacts, a fitted
        ``s`` is a rounding away from 0 and may break a cap); (3) balance alone (a
        state found at a smaller ``lam``, whose caps loosened by different margins).
        The rational null space of those rows on the support (python-flint, integer
        arithmetic; ``lam`` and ``xi`` are the exact values of their floats) gives the
        state, fitted to ``T`` by least squares and rounded to rationals where it has
        more than one dimension. The result, a list of
        ``flint.fmpq`` (zero off the support) with the sum of ``T``, is returned when it
        is ``> 0`` on the support and every constraint of the cone holds for it exactly.

        ``contacts`` (optional bool mask over contacts) makes it local: only the rows of
        those contacts, on the support elements at them, and only those contacts
        verified; the result is then a dict ``{element: fmpq}`` over those elements
        (the unknowns), each piece of contacts that share elements solved apart and
        scaled to its own sum of ``T`` (:meth:`check`'s exact fallback). The
        null space is dense integer elimination, cubic in the number of unknowns: the
        whole support of a yarn of N = 512 (some 5500 elements) takes longer than ten
        minutes, the few contacts :meth:`check` hands it milliseconds.
        """
        T = self._as_tensions(T)
        supp = (T > 0) & ~self.fixed
        if contacts is None:
            touch = np.flatnonzero(np.any(supp[self._elements()], axis=0))
            cols = np.flatnonzero(supp)
        else:  # the contacts' rows split into pieces that share no element: one each
            touch = np.flatnonzero(np.asarray(contacts, dtype=bool)
                                   & np.any(supp[self._elements()], axis=0))
            Tq = {}
            for piece in self._pieces(touch, supp):
                cols = np.flatnonzero(self.elements_at(piece) & supp)
                part = self._exact_on(T, lam, cols, piece, active_rtol)
                if part is None:
                    return None
                Tq.update(part)
            return Tq or None
        Tq = self._exact_on(T, lam, cols, touch, active_rtol)
        if Tq is None or contacts is not None:
            return Tq
        import flint

        full = [flint.fmpq(0)] * self.n_elements
        for j, v in Tq.items():
            full[j] = v
        return full

    def _pieces(self, touch: np.ndarray, supp: np.ndarray) -> list[np.ndarray]:
        """The contacts ``touch`` grouped into connected pieces: two contacts are in one
        piece when a chain of contacts sharing support elements joins them (their rows
        then share unknowns; different pieces' rows share none)."""
        from scipy.sparse.csgraph import connected_components

        if touch.size == 0:
            return []
        els = self._elements()[:, touch]  # (4, k)
        on = supp[els]
        rows = np.broadcast_to(np.arange(touch.size), els.shape)[on]
        graph = sp.csr_matrix((np.ones(rows.size), (rows, els[on])),
                              shape=(touch.size, self.n_elements))
        _, label = connected_components(graph @ graph.T, directed=False)
        return [touch[label == k] for k in np.unique(label)]

    def _elements(self) -> np.ndarray:
        """``(4, n_contacts)``: the elements before and after each contact on both fibers."""
        a0, b0 = self._a0, self._b0
        return np.stack([a0, a0 + 1, b0, b0 + 1])

    def _exact_on(self, T: np.ndarray, lam: float, cols: np.ndarray, touch: np.ndarray,
                  active_rtol: float) -> dict | None:
        """:meth:`exact_state` with unknowns ``cols`` (support elements) and the rows and
        exact verification of the contacts ``touch``; a dict over ``cols`` or None."""
        import flint

        if cols.size == 0:
            return None
        lam_q = flint.fmpq(*float(lam).as_integer_ratio())
        where = np.full(self.n_elements, -1)
        where[cols] = np.arange(cols.size)
        act = dict(zip((1, -1), self.residuals(T, lam).active(active_rtol), strict=True))
        balance = [self._row(self.E, c, 1, None) for c in touch]
        tight = [self._row(self.D, c, sign, lam_q) for c in touch for sign in (1, -1)
                 if act[sign][c]]
        shared = [{**row, -1: flint.fmpq(-1)} for row in tight]  # ... = s
        tries = [balance + shared, balance + tight] if tight else []
        for rows in (*tries, balance):
            Tq = self._fit_exact(T, cols, where, rows)
            if Tq is not None and self._holds_exactly(Tq, lam_q, touch):
                return Tq
        return None

    def _fit_exact(self, T, cols, where, rows):
        """The rational state on ``cols`` in the null space of ``rows`` (unknowns: the
        support, then ``s`` under key -1) nearest ``T``, scaled to ``T``'s sum over
        ``cols``, as ``{element: fmpq}``; None if that space is {0} or the state is not
        ``> 0`` on ``cols``."""
        import flint

        n_s = cols.size + 1
        mat = []
        for row in rows:  # integer rows, each scaled by its own denominator
            den = 1
            for v in row.values():
                q = int(v.q)
                den = den * q // math.gcd(den, q)
            r = [0] * n_s
            for j, v in row.items():
                k = n_s - 1 if j == -1 else where[j]
                if k >= 0:
                    r[k] = int(v * den)
            mat.append(r)
        X, nullity = flint.fmpz_mat(mat).nullspace()
        if nullity == 0:
            return None
        basis = []
        for k in range(nullity):  # scaled to max |entry| = 1: the integers overflow floats
            b = [flint.fmpq(X[i, k]) for i in range(cols.size)]
            top = max(abs(v) for v in b)
            if top != 0:
                basis.append([v / top for v in b])
        nullity = len(basis)
        if nullity == 0:
            return None
        if nullity == 1:
            coef = [flint.fmpq(1)]
        else:  # the least-squares fit of T in that null space, rounded to rationals
            Bf = np.array([[float(v) for v in b] for b in basis]).T
            fit = np.linalg.lstsq(Bf, T[cols], rcond=None)[0]
            coef = [flint.fmpq(*float(c).as_integer_ratio()) for c in fit]
        xs = [sum((coef[k] * basis[k][i] for k in range(nullity)), flint.fmpq(0))
              for i in range(cols.size)]
        total = sum(xs, flint.fmpq(0))
        if total == 0:
            return None
        target = flint.fmpq(*float(np.sum(T[cols])).as_integer_ratio())
        xs = [x * target / total for x in xs]
        if any(x <= 0 for x in xs):
            return None
        return {int(j): xs[i] for i, j in enumerate(cols)}

    def _holds_exactly(self, Tq, lam_q, touch) -> bool:
        """Balance and both caps hold exactly for ``Tq`` (a dict, zero where absent) at
        every contact in ``touch`` (the others carry no tension: 0 = 0 and 0 <= 0)."""
        import flint

        zero = flint.fmpq(0)
        for c in touch:
            row = self._row(self.E, c, 1, None)
            if sum((v * Tq.get(j, zero) for j, v in row.items()), zero) != 0:
                return False
            for sign in (1, -1):
                row = self._row(self.D, c, sign, lam_q)
                if sum((v * Tq.get(j, zero) for j, v in row.items()), zero) > 0:
                    return False
        return True

    def _row(self, A: sp.csr_matrix, c: int, sign: int, lam_q) -> dict:
        """Row ``c`` of ``sign * A`` (``E`` or ``D``), minus ``lam M`` when ``lam_q`` is
        given (a cap), as exact rationals by element. A stored ``M`` entry is the float
        ``xi_c`` over a power of two, so its float value is exact."""
        import flint

        row: dict = {}
        lo, hi = A.indptr[c], A.indptr[c + 1]
        for j, v in zip(A.indices[lo:hi], A.data[lo:hi], strict=True):
            row[int(j)] = flint.fmpq(sign * int(v))
        if lam_q is not None:
            lo, hi = self.M.indptr[c], self.M.indptr[c + 1]
            for j, v in zip(self.M.indices[lo:hi], self.M.data[lo:hi], strict=True):
                row[int(j)] = (row.get(int(j), flint.fmpq(0))
                               - lam_q * flint.fmpq(*float(v).as_integer_ratio()))
        return row

    def forced_zeros(self, lam: float, fixed: np.ndarray | None = None) -> np.ndarray:
        """Elements that every ``T`` in the cone at ``lam`` has at exactly zero.

        ``fixed`` (optional bool mask over elements) adds elements held at zero besides
        the free ends (e.g. broken elements, :mod:`polycone.failure`); their zeros
        propagate by the same rules.

        Exact propagation from the free ends, by rules each implied by the
        constraints: (i) at a contact with ``lam < 2/xi`` (compared with the stored
        breakpoint, so that ``lam = 2/xi`` exactly is not forcing) the cap makes the
        over-wrapped fiber's two elements vanish together; (ii) balance
        ``a1 - a0 + b1 - b0 = 0`` with ``a0 = b0 = 0`` forces ``a1 = b1 = 0``, and
        vice versa; (iii) with both elements of one fiber zero, the other fiber's two
        elements are equal, so vanish together; (iv) for symmetrized caps with
        ``lam < 2/xi``, ``a0 = b1 = 0`` (or ``a1 = b0 = 0``) forces all four to zero.
        Removing these before an LP keeps solver tolerances from seeding spurious
        tension that contacts then amplify.
        """
        z = self.fixed.copy()
        if fixed is not None:
            z |= np.asarray(fixed, dtype=bool)
        tight = float(lam) < self.breakpoints
        net = self.net
        a0, b0 = self._a0, self._b0
        a1, b1 = a0 + 1, b0 + 1
        o0, o1 = self.o0[tight], self.o1[tight]
        s_a0, s_a1, s_b0, s_b1 = a0[tight], a1[tight], b0[tight], b1[tight]
        while True:
            before = int(z.sum())
            if not net.symmetrized:
                either = z[o0] | z[o1]
                z[o0[either]] = True
                z[o1[either]] = True
            else:
                kill = (z[s_a0] & z[s_b1]) | (z[s_a1] & z[s_b0])
                for arr in (s_a0, s_a1, s_b0, s_b1):
                    z[arr[kill]] = True
            both = z[a0] & z[b0]
            z[a1[both]] = True
            z[b1[both]] = True
            both = z[a1] & z[b1]
            z[a0[both]] = True
            z[b0[both]] = True
            for (x0, x1), (y0, y1) in (((a0, a1), (b0, b1)), ((b0, b1), (a0, a1))):
                pinned = z[x0] & z[x1] & (z[y0] | z[y1])
                z[y0[pinned]] = True
                z[y1[pinned]] = True
            if int(z.sum()) == before:
                return z

    def _as_tensions(self, T: np.ndarray) -> np.ndarray:
        T = np.asarray(T, dtype=float)
        if T.shape != (self.n_elements,):
            raise ValueError(
                f"T must have shape ({self.n_elements},) (one tension per element), got {T.shape}"
            )
        return T


def tension_cone(net: ContactNetwork) -> Cone:
    """Build the sparse constraint data of the tension cone of ``net``.

    Examples
    --------
    More in :doc:`/model` (section 2) and :doc:`/explanation/thresholds`.

    >>> from polycone import tension_cone, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> cone = tension_cone(net)
    >>> r = threshold(net)
    >>> cone.check(r.T, r.lam).ok, cone.check(r.T, 0.9 * r.lam).ok  # locked only from lam_c
    (True, False)
    """
    nc, ne = net.n_contacts, net.n_elements
    a0 = net.element(net.fiber_a, net.k_a - 1)
    a1 = a0 + 1
    b0 = net.element(net.fiber_b, net.k_b - 1)
    b1 = b0 + 1
    rows = np.arange(nc)
    ones = np.ones(nc)

    def mat(cols: list[np.ndarray], vals: list[np.ndarray]) -> sp.csr_matrix:
        m = sp.csr_matrix(
            (np.concatenate(vals), (np.tile(rows, len(cols)), np.concatenate(cols))),
            shape=(nc, ne),
        )
        m.sum_duplicates()
        m.eliminate_zeros()
        return m

    D = mat([a1, a0], [ones, -ones])
    E = mat([a1, a0, b1, b0], [ones, -ones, ones, -ones])
    o0 = np.where(net.over_a, a0, b0)
    o1 = np.where(net.over_a, a1, b1)
    p0 = np.where(net.over_a, b0, a0)
    p1 = np.where(net.over_a, b1, a1)
    if net.symmetrized:
        M = mat([a0, a1, b0, b1], [net.xi / 4] * 4)
    else:
        M = mat([o0, o1], [net.xi / 2] * 2)
    return Cone(net=net, E=E, D=D, M=M, fixed=net.fixed_zero(), _a0=a0, _b0=b0,
                o0=o0, o1=o1, p0=p0, p1=p1)
