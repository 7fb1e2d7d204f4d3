"""Thresholds of fibres with free ends by their Perron structure, in O(N) per product.

Where it applies
----------------
Every contact joins a fibre with itself (``fiber_a == fiber_b``) and every fibre has
two free ends: the self-coupled fibre, plain or symmetrized, any ``xi``, or a user's
network of such fibres. Multi-fibre contacts close per fibre with both signs, and the
argument below fails there (:func:`applies` says which).

The structure
-------------
With ``delta_c`` the transfer at contact ``c`` (positions ``i_c < j_c`` on its fibre),
the tensions are ``T[k] = sum of delta_c over contacts with i_c <= k < j_c``, i.e.
``T = B delta`` with ``B >= 0`` the 0/1 interval matrix (free ends hold by
construction), and the caps read ``|delta_c| <= lam (M T)_c`` with ``M = diag(xi) P``
the cone's cap matrix (:attr:`polycone.Cone.M`, ``P >= 0`` the over-wrap average).
Let ``A = B M >= 0``, an ``n_elements`` square matrix.

* Any ``T`` in the cone has ``T <= B |delta| <= lam A T``; for ``T >= 0, T != 0`` this
  forces ``lam rho(A) >= 1`` (subinvariance).
* For ``v >= 0`` with ``A v >= s v`` (``v_i > 0`` where it matters), ``delta = M v``
  gives ``T = A v``, and the caps hold at every ``lam >= 1 / s`` since
  ``M A v >= s M v``. With the Perron vector, ``s = rho``.

So ``lam_c = 1 / rho(A)`` and ``A v`` (``v`` the Perron vector) is the critical state.

How it is computed
------------------
* One product ``A x`` is ``M x`` (two or four entries per contact) and a prefix sum
  along each fibre, O(N); each tension is summed from the nearer end of its fibre
  (the side with the smaller partial sums), so that near a free end it is accurate
  relative to itself, not to the fibre's total transfer.
* ``A`` is reducible in general (free-end elements, local locks between adjacent
  positions, pieces that no contact bridges). Its strongly connected components are
  found exactly, on a graph in which each contact points to its interval through the
  O(log N) nodes of a segment tree, and ``rho(A)`` is the largest root of its diagonal
  blocks. A 1x1 block (an element that only its own contact's cap feeds) has its root
  exactly: the local lock ``lam = 2 / xi_c`` of a contact between adjacent positions.
* Each larger block's root comes from ARPACK on the matrix-free product, polished by
  power steps on ``A + rho I`` (no periodicity trouble), with the Collatz-Wielandt
  bracket ``min_i (A x)_i / x_i <= rho <= max_i (A x)_i / x_i`` of its positive vector.
* The result is certified like an LP threshold: the state (the Perron vector, extended
  upstream of its block) passes the independent :meth:`polycone.Cone.check` at
  ``lam = 1 / rho`` (at the breakpoint ``2 / xi_c`` exactly for a local lock), and the
  lower bound ``1 / max_blocks max_i (A x)_i / x_i`` is proven, each ratio inflated by
  a rigorous bound on its rounding (:func:`cw_margin`).
* :func:`polycone.threshold` raises :class:`PerronError` when the bracket is wider
  than its ``rtol`` (as the LP route raises ``LPError``), and says ``exact=True`` only
  for a local lock: ``1 / rho`` is accurate to the bracket, not to rounding.
"""

from __future__ import annotations

import math
import time
import weakref
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from .cone import CERT_RTOL, Cone, tension_cone
from .networks import ContactNetwork

__all__ = ["PerronError", "PerronInterior", "PerronOperator", "PerronRoot", "PerronThreshold",
           "applies", "perron_interior", "perron_root", "perron_threshold"]

_U = 2.0 ** -53  # unit roundoff of double precision


def _gamma(n: np.ndarray | float) -> np.ndarray | float:
    """Higham's ``gamma_n = n u / (1 - n u)``: the relative error bound of ``n``
    roundings in a row."""
    return n * _U / (1.0 - n * _U)


class PerronError(RuntimeError):
    """The Perron root could not be computed to the requested accuracy."""


def applies(net: ContactNetwork) -> bool:
    """True when every contact joins a fibre with itself and every fibre has two free
    ends, so that ``T = B delta`` with ``B >= 0`` (module docstring)."""
    return bool(np.all(net.fiber_a == net.fiber_b) and np.all(net.free_start)
                and np.all(net.free_end))


# --------------------------------------------------------------------------- operator


class PerronOperator:
    """The matrix-free ``A = B M`` of a network to which :func:`applies` is True.

    Parameters
    ----------
    cone : Cone
        The network's tension cone (its cap matrix ``M``).

    Attributes
    ----------
    order : int array, (n_contacts,)
        The contacts in the operator's own order (by over-wrapped element, so that a
        product reads the caps' elements in sequence): row ``r`` is contact
        ``order[r]``.
    lo, hi : int arrays, (n_contacts,)
        Flat element range ``[lo, hi)`` of each row's interval.
    diag : float array, (n_elements,)
        The diagonal of ``A`` (exact).
    diag_contact : int array, (n_elements,)
        The one contact whose cap makes an element's diagonal entry (its breakpoint is
        that 1x1 block's root exactly), or -1.
    n_products : int
        Products with ``A`` so far.
    """

    def __init__(self, cone: Cone) -> None:
        from . import _perron_numba as nb

        net = cone.net
        if not applies(net):
            raise ValueError("the Perron route needs every contact on one fibre and free ends "
                             "(polycone.perron.applies)")
        self._nb = nb
        self.cone = cone
        self.n = net.n_elements
        self.order = np.argsort(cone.o1, kind="stable")
        off = net.offsets[net.fiber_a[self.order]]
        self.lo = (off + np.minimum(net.k_a, net.k_b)[self.order]).astype(np.int64)
        self.hi = (off + np.maximum(net.k_a, net.k_b)[self.order]).astype(np.int64)
        M = cone.M.tocsr()[self.order]
        M.sort_indices()
        self.M = M
        self._M = (M.indptr.astype(np.int64), M.indices.astype(np.int64), M.data)
        self.MT = M.T.tocsr()
        self.f_start = net.offsets[:-1].astype(np.int64)
        self.f_stop = net.offsets[1:].astype(np.int64)
        rows = np.repeat(np.arange(M.shape[0]), np.diff(M.indptr))
        cols = M.indices
        inside = (self.lo[rows] <= cols) & (cols < self.hi[rows])
        self.diag = np.bincount(cols[inside], weights=M.data[inside], minlength=self.n)
        # the contact (network order) whose cap alone makes an element's diagonal entry
        once = np.bincount(cols[inside], minlength=self.n) == 1
        self.diag_contact = np.full(self.n, -1, np.int64)
        hit = inside & once[cols]
        self.diag_contact[cols[hit]] = self.order[rows[hit]]
        self.n_products = 0
        self._components: tuple[int, np.ndarray] | None = None

    def caps(self, x: np.ndarray) -> np.ndarray:
        """``M x`` (the caps' ``xi_c T_m,c`` of tensions ``x``), row by row."""
        return self._nb.cap_products(*self._M, np.asarray(x, dtype=float),
                                     np.empty(self.M.shape[0]))

    def tensions(self, delta: np.ndarray) -> np.ndarray:
        """``B delta``: the tensions that the transfers ``delta`` (row by row) make."""
        return self._nb.interval_sums(self.lo, self.hi, np.asarray(delta, dtype=float),
                                      self.f_start, self.f_stop, np.empty(self.n))

    def matvec(self, x: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
        """``A x = B (M x)``, or ``B diag(w) M x`` with weights ``w`` per contact (in the
        network's order)."""
        self.n_products += 1
        d = self.caps(x)
        return self.tensions(d if w is None else w[self.order] * d)

    def rounding_bound(self, x: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
        """A rigorous bound on ``|fl(A x) - A x|`` per element (``x >= 0``, as computed
        by :meth:`matvec`): each tension is a signed sum, from the nearer end of its
        fibre, of the transfers ``+-d_c``, so its error is at most ``gamma_(L+2)`` times
        the absolute mass ``S_k`` summed (``L`` the fibre's elements), plus ``gamma_6
        S_k`` for the rounding of each ``d_c = (M x)_c`` (and its weight)."""
        d = np.abs(self.caps(x))
        if w is not None:
            d = d * np.abs(w[self.order])
        mass = (np.bincount(self.lo, d, minlength=self.n + 1)[:self.n]
                + np.bincount(self.hi, d, minlength=self.n + 1)[:self.n])
        length = self.f_stop - self.f_start
        fiber = np.repeat(np.arange(length.size), length)
        cum = np.cumsum(mass)
        before = np.where(self.f_start > 0, cum[np.maximum(self.f_start - 1, 0)], 0.0)
        head = cum - before[fiber]
        total = (cum[self.f_stop - 1] - before)[fiber]
        S = np.minimum(head, total - head) + mass  # both sides' mass, the own entry too
        # the mass itself is a float sum of nonnegative terms: inflate by its gamma
        return (_gamma(length + 2)[fiber] + _gamma(6)) * S * (1 + _gamma(length)[fiber])

    def reach(self, mask: np.ndarray) -> np.ndarray:
        """Elements from which an element of ``mask`` is reached in ``A``'s graph (``A[k,
        e] > 0``: ``T_k`` needs ``T_e``), ``mask`` included: those whose tension can rest
        on tension in ``mask``."""
        return self._nb.reach(self.lo, self.hi, self.MT.indptr.astype(np.int64),
                              self.MT.indices.astype(np.int64),
                              np.asarray(mask, dtype=np.bool_))

    def components(self) -> tuple[int, np.ndarray]:
        """Strongly connected components of ``A``'s graph: ``(n, label per element)``,
        labels ``0..n-1`` (computed once: the pattern does not depend on weights)."""
        if self._components is not None:
            return self._components
        lab, _ = self._nb.strong_components(
            self.lo, self.hi, *self._M[:2], self.MT.indptr.astype(np.int64),
            self.MT.indices.astype(np.int64), self.n)
        uniq, lab = np.unique(lab, return_inverse=True)
        self._components = (int(uniq.size), lab)
        return self._components


# --------------------------------------------------------------------------- the root


@dataclass(frozen=True)
class PerronRoot:
    """The Perron root of ``A`` and its bracket.

    Attributes
    ----------
    rho : float
        ``rho(A)``, so ``lam_c = 1 / rho`` (0: the cone is {0} at every ``lam``).
    rho_upper, rho_lower : float
        Proven bracket ``rho_lower <= rho <= rho_upper`` (Collatz-Wielandt on every
        block, with a rounding margin; ``rho_lower`` from the certificate's block).
    v : ndarray
        Perron vector (on the dominant block, zero elsewhere, max 1).
    block_size : int
        Elements of the dominant block.
    n_blocks : int
        Strongly connected components with a nonzero root.
    local_lock : int
        The contact whose local lock sets ``rho`` (a 1x1 dominant block), else -1.
    n_products : int
        Products with ``A``.
    labels : int array, (n_elements,)
        Strongly connected component of each element.
    block_rho : float array, (n_components,)
        Root of each component's diagonal block (0 for an element on no cycle).
    dominant : int
        The component whose root is ``rho`` (-1 if ``rho = 0``).
    """

    rho: float
    rho_upper: float
    rho_lower: float
    v: np.ndarray
    block_size: int
    n_blocks: int
    local_lock: int
    n_products: int
    labels: np.ndarray
    block_rho: np.ndarray
    dominant: int


def perron_root(op: PerronOperator, *, tol: float = 1e-12, max_power: int = 200) -> PerronRoot:
    """``rho(A)`` of a :class:`PerronOperator`, with a Collatz-Wielandt bracket.

    Parameters
    ----------
    op : PerronOperator
    tol : float
        Target relative width of each block's bracket (default 1e-12).
    max_power : int
        Power steps allowed per block after ARPACK.

    Raises
    ------
    PerronError
        ARPACK did not converge, or a block's bracket stayed wider than ``sqrt(tol)``.
    """
    n_comp, lab = op.components()
    counts = np.bincount(lab, minlength=n_comp)
    block_rho = np.zeros(n_comp)
    # 1x1 blocks: the root is the diagonal entry (an element feeding only itself)
    single = counts[lab] == 1
    block_rho[lab[single]] = op.diag[single]
    rho_up = float(np.max(block_rho, initial=0.0)) * (1 + _gamma(2))
    vectors = {}
    for comp in np.flatnonzero(counts > 1):
        idx = np.flatnonzero(lab == comp)
        rho, x, lo_b, hi_b = _block_root(op, idx, tol, max_power)
        block_rho[comp] = rho
        rho_up = max(rho_up, hi_b)
        vectors[comp] = (idx, x, lo_b)
    dominant = _dominant(op, lab, block_rho)
    best_rho = float(block_rho[dominant]) if dominant >= 0 else 0.0
    v = np.zeros(op.n)
    local, size, rho_low = -1, 0, best_rho
    if dominant >= 0 and counts[dominant] == 1:
        k = int(np.flatnonzero(lab == dominant)[0])
        v[k] = 1.0
        size = 1
        local = int(op.diag_contact[k])
    elif dominant >= 0:
        idx, x, rho_low = vectors[dominant]  # _polish's bracket is of this very x
        v[idx] = x / np.max(x)
        size = idx.size
    if dominant >= 0 and counts[dominant] == 1:
        rho_low *= 1 - _gamma(2)  # a diagonal entry: a sum of up to two caps' entries
    return PerronRoot(rho=best_rho, rho_upper=rho_up, rho_lower=rho_low, v=v,
                      block_size=size,
                      n_blocks=int(np.count_nonzero(block_rho > 0)), local_lock=local,
                      n_products=op.n_products, labels=lab, block_rho=block_rho,
                      dominant=dominant)


def _dominant(op: PerronOperator, lab: np.ndarray, block_rho: np.ndarray) -> int:
    """The block whose root is ``rho``; among tied blocks (equal local locks) one that no
    other tied block reaches, so that its Perron vector extends upstream (-1: rho = 0)."""
    if block_rho.size == 0 or not np.max(block_rho) > 0:
        return -1
    tied = np.flatnonzero(block_rho == np.max(block_rho))
    for t in tied[:-1]:
        up = np.unique(lab[op.reach(lab == t)])
        if np.intersect1d(up, tied).size == 1:
            return int(t)
    return int(tied[-1])


def _pad(x: np.ndarray, idx: np.ndarray, n: int) -> np.ndarray:
    full = np.zeros(n)
    full[idx] = x
    return full


def _upstream(op: PerronOperator, v: np.ndarray, block: np.ndarray, live: np.ndarray,
              rho: float, w: np.ndarray | None = None, fixed_steps: int = 200,
              dense_max: int = 4000) -> np.ndarray:
    """The Perron vector on everything upstream of its block: ``v_U`` solves
    ``(rho I - A_UU) v_U = A_UD v_D`` with ``v`` fixed on ``block``. Fixed-point steps
    first (exact after as many steps as the longest path where the rest is acyclic, as
    on long fibres); where a block upstream has a root near ``rho`` they crawl, and the
    system is solved directly (dense up to ``dense_max`` elements, else GMRES). Zero
    outside ``live``."""
    up = live & ~block
    x = np.where(block, v, 0.0)
    for _ in range(fixed_steps):
        y = np.where(up, op.matvec(x, w) / rho, x)
        y[~live] = 0.0
        if np.array_equal(y, x) or np.all(np.abs(y - x) <= 1e-15 * np.abs(y)):
            return y
        x = y
    u = np.flatnonzero(up)
    rhs = op.matvec(np.where(block, v, 0.0), w)[u]

    def A_uu(z):
        return op.matvec(_pad(z, u, op.n), w)[u]

    if u.size <= dense_max:
        K = rho * np.eye(u.size) - np.column_stack([A_uu(e) for e in np.eye(u.size)])
        z = np.linalg.solve(K, rhs)
    else:
        K = spla.LinearOperator((u.size, u.size), matvec=lambda z: rho * z - A_uu(z),
                                dtype=float)
        z, info = spla.gmres(K, rhs, x0=x[u], rtol=1e-13, restart=100, maxiter=200)
        if info != 0:
            raise PerronError("the Perron vector upstream of its block did not converge "
                              "(a block upstream has a root too close to rho)")
    if np.any(z < -1e-9 * np.max(np.abs(z), initial=0.0)):
        raise PerronError("the Perron vector upstream of its block came out negative (a "
                          "block upstream has a root at or above rho?)")
    x[u] = np.maximum(z, 0.0)
    return x


def _block_root(op: PerronOperator, idx: np.ndarray, tol: float, max_power: int,
                w: np.ndarray | None = None, v0: np.ndarray | None = None):
    """Root, positive vector and Collatz-Wielandt bracket of ``A`` (or ``B diag(w) M``)
    restricted to the elements ``idx``: an irreducible block, or a block with everything
    upstream of it (whose vector is positive on all of ``idx`` as long as that block's
    root is the largest)."""
    n, m = op.n, idx.size

    def restricted(x):
        return op.matvec(_pad(x, idx, n), w)[idx]

    def error(x):
        return op.rounding_bound(_pad(x, idx, n), w)[idx]

    if m <= 3:
        dense = np.column_stack([restricted(col) for col in np.eye(m)])
        ev, V = np.linalg.eig(dense)
        x = np.abs(V[:, int(np.argmax(ev.real))].real)
    else:
        Aop = spla.LinearOperator((m, m), matvec=restricted, dtype=float)
        start = np.ones(m) if v0 is None else np.maximum(v0, 1e-3 * np.max(v0))
        try:
            # ARPACK's dense work is tall and thin: threaded BLAS only adds contention
            with threadpool_limits(limits=1, user_api="blas"):
                ev, V = spla.eigs(Aop, k=1, which="LR", tol=tol * 0.1,
                                  maxiter=max(1000, 20 * m), v0=start)
        except spla.ArpackNoConvergence as exc:
            raise PerronError(f"ARPACK did not converge on a block of {m} elements "
                              f"({exc})") from None
        x = V[:, 0].real
        x = x * np.sign(x[np.argmax(np.abs(x))])
    return _polish(restricted, np.maximum(x, 0.0), tol, max_power, error)


def _cw(Ax: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    if np.any(x <= 0):
        return 0.0, math.inf
    r = Ax / x
    return float(np.min(r)), float(np.max(r))


def _polish(restricted, x: np.ndarray, tol: float, max_power: int, error=None):
    """Power steps on ``A + rho I`` until the Collatz-Wielandt bracket is ``tol`` wide:
    ``(rho, x, lower, upper)``, the bracket widened by ``error(x)`` (a bound on the
    product's rounding per element) and one rounding of each ratio, so that it holds
    for the exact ``A``."""
    Ax = restricted(x)
    lo, hi = _cw(Ax, x)
    shift = float(np.max(Ax) / max(np.max(x), 1e-300))
    for _ in range(max_power):
        if hi - lo <= tol * lo:
            break
        y = Ax + shift * x
        x = y / np.max(y)
        Ax = restricted(x)
        lo, hi = _cw(Ax, x)
        if lo > 0:
            shift = lo
    if not hi - lo <= math.sqrt(tol) * max(lo, 1e-300):
        raise PerronError(f"the Collatz-Wielandt bracket [{lo!r}, {hi!r}] of a block of "
                          f"{x.size} elements did not close to {math.sqrt(tol):.1e}")
    rho = min(max(float(np.dot(x, Ax) / np.dot(x, x)), lo), hi)
    if error is not None and np.all(x > 0):
        rel = error(x) / Ax + 2 * _U
        r = Ax / x
        lo, hi = float(np.min(r * (1 - rel))), float(np.max(r * (1 + rel)))
    return rho, x, lo, hi


@dataclass(frozen=True)
class PerronThreshold:
    """What the Perron route proves about a network's threshold.

    Attributes
    ----------
    lam : float
        ``1 / rho``, or the breakpoint ``2 / xi_c`` exactly for a local lock; ``inf``
        when ``rho = 0`` (the cone is {0} at every ``lam``).
    lower : float
        Proven: ``lam_c >= lower = 1 / rho_upper``.
    T : ndarray or None
        The critical state at ``<T> = 1``: the Perron vector ``v`` (``A v = rho v``,
        positive on the dominant block and on every element whose tension can rest on
        it), checked by :meth:`Cone.check` at ``lam``.
    check : ConeCheck or None
    root : PerronRoot
    seconds : float
    """

    lam: float
    lower: float
    T: np.ndarray | None
    check: object
    root: PerronRoot
    seconds: float


#: Perron roots of the last few networks, by identity (a network is immutable): the
#: sampler's setup after a threshold (the usual order) reuses its root.
_ROOTS: dict[int, tuple[weakref.ref, PerronRoot]] = {}


def _remember(net: ContactNetwork, root: PerronRoot) -> None:
    for key in [k for k, (ref, _) in _ROOTS.items() if ref() is None][:]:
        del _ROOTS[key]
    while len(_ROOTS) >= 4:
        del _ROOTS[next(iter(_ROOTS))]
    _ROOTS[id(net)] = (weakref.ref(net), root)


def _recall(net: ContactNetwork) -> PerronRoot | None:
    ref, root = _ROOTS.get(id(net), (None, None))
    return root if ref is not None and ref() is net else None


def perron_threshold(net: ContactNetwork, *, cone: Cone | None = None, tol: float = 1e-12,
                     cert_rtol: float = CERT_RTOL) -> PerronThreshold:
    """The threshold ``1 / rho(A)`` of a network to which :func:`applies` is True,
    with its certificate and proven lower bound (module docstring).

    Raises
    ------
    PerronError
        The root did not converge, or its state fails the independent check.
    """
    t0 = time.perf_counter()
    cone = tension_cone(net) if cone is None else cone
    op = PerronOperator(cone)
    root = perron_root(op, tol=tol)
    _remember(net, root)
    if root.rho <= 0:
        return PerronThreshold(math.inf, math.inf, None, None, root, time.perf_counter() - t0)
    lam = (float(cone.breakpoints[root.local_lock]) if root.local_lock >= 0
           else 1.0 / root.rho)
    block = root.labels == root.dominant
    T = _upstream(op, root.v, block, op.reach(block), root.rho)
    T /= T.mean()
    chk = cone.check(T, lam, cert_rtol)
    if not chk.ok:
        raise PerronError(f"the Perron state fails the cone check at lam = {lam!r}: "
                          f"{chk.worst} (network: {net.identity()})")
    lower = min(lam, 1.0 / root.rho_upper)
    return PerronThreshold(lam, lower, T, chk, root, time.perf_counter() - t0)


# --------------------------------------------------------------------------- interior


@dataclass(frozen=True, eq=False)
class PerronInterior:
    """Interior points of the cone at ``lam > lam_c`` from Perron vectors.

    With weights ``w_c`` in ``[lam_c, lam]`` and ``(rho_w, v_w)`` the Perron pair of
    ``B diag(w) M`` (``rho_w >= 1``), ``delta = diag(w) M v_w / rho_w`` makes ``T = v_w``,
    and ``|delta_c| = w_c (M T)_c / rho_w <= lam (M T)_c``: strictly inside every cap
    whose elements carry tension when ``w_c < lam``. ``w = lam_c`` gives the critical
    state itself, strictly inside by the factor ``lam_c / lam``.

    Attributes
    ----------
    lam, lam_c : float
    live : bool array, (n_elements,)
        Elements that can carry tension at ``lam``: those whose tension can rest on the
        dominant block (the only supercritical one, else the Perron route does not give
        the interior: :func:`perron_interior` returns None). The rest are zero on the
        whole cone (forced zeros and dead branches).
    T : float array
        The critical state ``v`` on ``live`` (the Perron vector, positive on the
        dominant block and everything upstream of it), ``sum T = n_elements``.
    op : PerronOperator
    root : PerronRoot
    """

    lam: float
    lam_c: float
    live: np.ndarray
    T: np.ndarray
    op: PerronOperator
    root: PerronRoot

    def state(self, w: np.ndarray, steps: int = 2) -> np.ndarray:
        """A strictly interior state for per-contact weights ``w`` in ``[lam_c, lam]``,
        ``sum T = n_elements``: ``T = A_w^steps v`` with ``A_w = B diag(w) M`` and ``v``
        the critical state. Since ``A_w >= lam_c A`` and ``A v = v / lam_c``, ``A_w v >=
        v``, so each step keeps ``A_w x >= x``; with transfers ``diag(w) M x`` the last
        step's ``T = A_w x >= x`` holds every cap, strictly where ``w_c < lam``. Random
        ``w`` give dispersed chain starts, each for ``steps`` products."""
        w = np.asarray(w, dtype=float)
        if w.shape != (self.op.lo.size,) or np.any(w < self.lam_c) or np.any(w > self.lam):
            raise ValueError(f"w must hold one weight per contact in [lam_c, lam] = "
                             f"[{self.lam_c!r}, {self.lam!r}]")
        x = self.T
        for _ in range(max(1, int(steps))):
            x = np.where(self.live, self.op.matvec(x, w), 0.0)
            x *= x.size / x.sum()
        return x


def perron_interior(cone: Cone, lam: float, *, op: PerronOperator | None = None,
                    root: PerronRoot | None = None, tol: float = 1e-10
                    ) -> PerronInterior | None:
    """The live elements and the critical state at ``lam`` (see :class:`PerronInterior`),
    or None when a block other than the dominant one is also supercritical at ``lam``
    (``lam rho_K >= 1``: far above the threshold of a small network), where the tension
    polytope needs its LP.

    Raises
    ------
    ValueError
        ``lam`` is not above the threshold ``1 / rho``.
    """
    op = PerronOperator(cone) if op is None else op
    root = root or _recall(cone.net) or perron_root(op)
    lam_c = 1.0 / root.rho if root.rho > 0 else math.inf
    if not lam > lam_c:
        raise ValueError(f"lam = {lam!r} is not above the threshold lam_c = {lam_c!r}: the "
                         f"polytope is empty or a single point (network: "
                         f"{cone.net.identity()})")
    supercritical = np.flatnonzero(lam * root.block_rho >= 1.0)
    if supercritical.size != 1:
        return None
    block = root.labels == root.dominant
    live = op.reach(block)
    T = _upstream(op, root.v, block, live, root.rho)
    return PerronInterior(lam=float(lam), lam_c=lam_c, live=live,
                          T=T * (T.size / T.sum()), op=op, root=root)
