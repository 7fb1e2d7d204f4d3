"""The general solver of eq. (2) for a declared piecewise-constant kernel: ``Kernel``,
the critical, max-slack and stretch-and-slip kernels, ``solve_mean_field`` and its
``MeanFieldSolution`` (discretization: :mod:`polycone.theory`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import legendre
from scipy import linalg

from ._checks import _check_unit, _check_w
from .critical import Lambda_c

# ---------------------------------------------------------------------------------------
# Kernels
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Kernel:
    """A transfer kernel ``psi(s, s')`` of eq. (2), with its discontinuity lines.

    Attributes
    ----------
    psi : callable
        ``psi(s, sp) -> array``, vectorized with broadcasting, values in ``[-1, 1]``.
    diagonals : tuple of float
        Offsets ``c`` of discontinuity lines ``s' - s = c``.
    lines : tuple of float
        Positions ``v`` of discontinuity lines ``s = v`` and ``s' = v``.
    name : str
        Label for reports.
    piecewise_constant : bool
        True if ``psi`` is constant between its lines (fewer quadrature points suffice).

    Notes
    -----
    The exact ``T`` has kinks where an integration limit of eq. (2) meets an end of the
    fiber or a line (``s = -c, c, 1 - c, 1 + c, v, v - c, v + c``), and a kink at ``s0``
    reappears, smoother by two derivatives, at ``s0 - c`` through the term ``C(s + c)``,
    ``C`` the cumulative tension. The solver puts panel edges on these points, propagated
    ``depth`` times. A kernel with no declared lines is treated as smooth.
    """

    psi: Callable[[np.ndarray, np.ndarray], np.ndarray]
    diagonals: tuple[float, ...] = ()
    lines: tuple[float, ...] = ()
    name: str = "custom"
    piecewise_constant: bool = False

    def kinks(self, depth: int = 4) -> np.ndarray:
        """Points of ``(0, 1)`` where the exact ``T`` may be non-smooth (sorted)."""
        c = np.asarray(self.diagonals, float)
        v = np.asarray(self.lines, float)
        seeds = np.concatenate(
            [-c, c, 1 - c, 1 + c, v, (v[:, None] - c[None, :]).ravel(),
             (v[:, None] + c[None, :]).ravel()]
        )
        found = set(_inside(seeds))
        front = set(found)
        for _ in range(depth):
            front = set(_inside(np.array([k - ci for k in front for ci in c]))) - found
            if not front:
                break
            found |= front
        return np.array(sorted(found))


def _inside(x: np.ndarray) -> list[float]:
    tol = 1e-14
    return [float(t) for t in np.atleast_1d(x) if tol < t < 1 - tol]


def _sgn_kernel(s: np.ndarray, sp: np.ndarray) -> np.ndarray:
    return np.sign(sp - s)


def critical_kernel() -> Kernel:
    """The critical kernel ``psi = sgn(s' - s)`` (zero slack everywhere)."""
    return Kernel(_sgn_kernel, diagonals=(0.0,), name="critical", piecewise_constant=True)


def max_slack_kernel(w: float) -> Kernel:
    """Max-slack kernel: ``psi = 0`` in the band ``|s' - s| < w``, ``sgn(s' - s)`` outside.

    Parameters
    ----------
    w : float
        Band half-width, in ``[0, 1)`` (``w = 0`` is the critical kernel).
    """
    w = _check_w(w, "max_slack")

    def psi(s: np.ndarray, sp: np.ndarray) -> np.ndarray:
        d = sp - s
        return np.where(np.abs(d) < w, 0.0, np.sign(d))

    diagonals = (-w, 0.0, w) if w > 0 else (0.0,)
    return Kernel(psi, diagonals, name=f"max_slack(w={w})", piecewise_constant=True)


def stretch_slip_kernel(w: float) -> Kernel:
    """Stretch-and-slip kernel: ``psi = 0`` when both ``s``, ``s'`` lie in the core
    ``|s - 1/2| < w``, ``sgn(s' - s)`` elsewhere.

    Parameters
    ----------
    w : float
        Core half-width, in ``[0, 1/2)``.
    """
    w = _check_w(w, "stretch_slip")

    def psi(s: np.ndarray, sp: np.ndarray) -> np.ndarray:
        core = (np.abs(s - 0.5) < w) & (np.abs(sp - 0.5) < w)
        return np.where(core, 0.0, np.sign(sp - s))

    lines = (0.5 - w, 0.5 + w) if w > 0 else ()
    return Kernel(psi, (0.0,), lines, name=f"stretch_slip(w={w})", piecewise_constant=True)


_KERNELS = {"max_slack": max_slack_kernel, "stretch_slip": stretch_slip_kernel}


# ---------------------------------------------------------------------------------------
# General solver
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MeanFieldSolution:
    """Solution of eq. (2) for one kernel.

    Attributes
    ----------
    Lambda, Lambda_err : float
        Smallest ``Lambda`` with a non-negative solution, and its error estimate.
    epsilon, epsilon_err : float
        ``(Lambda - Lambda_c) / Lambda_c``, computed without cancellation near criticality
        (see ``solve_mean_field``), and its error estimate.
    slack, slack_err : float
        Order parameter ``N<S>/<T>`` and its error estimate.
    s, T : ndarray
        Nodes (Gauss-Legendre, panel by panel) and tension there, ``int_0^1 T ds = 1``.
    edges : ndarray
        Panel edges, ``edges[0] = 0``, ``edges[-1] = 1``.
    p, n : int
        Nodes per panel and total number of nodes (grid size).
    seconds : float
        Wall time of the solve, both resolutions included.
    """

    Lambda: float
    Lambda_err: float
    epsilon: float
    epsilon_err: float
    slack: float
    slack_err: float
    s: np.ndarray = field(repr=False)
    T: np.ndarray = field(repr=False)
    edges: np.ndarray = field(repr=False)
    p: int
    n: int
    seconds: float

    def T_at(self, s: np.ndarray | float) -> np.ndarray:
        """Tension at arbitrary points ``s`` in ``[0, 1]``, by panel-wise interpolation."""
        s = _check_unit(s, "s")
        mesh = _Mesh(self.edges, self.p)
        flat = s.ravel()
        j = mesh.panel_of(flat)
        L = mesh.lagrange(j, flat)
        return np.einsum("ik,ik->i", L, self.T.reshape(-1, self.p)[j]).reshape(s.shape)


class _Mesh:
    """Panels with ``p`` Gauss-Legendre nodes each; nodal values define a piecewise
    polynomial of degree ``p - 1``."""

    def __init__(self, edges: np.ndarray, p: int):
        self.edges = np.asarray(edges, float)
        self.p = p
        self.h = np.diff(self.edges)
        x, wq = legendre.leggauss(p)
        self.x = (x + 1) / 2  # reference nodes on [0, 1]
        self.wq = wq / 2
        self.s = (self.edges[:-1, None] + self.h[:, None] * self.x[None, :]).ravel()
        self.W = (self.h[:, None] * self.wq[None, :]).ravel()
        # Legendre coefficients from nodal values (exact for degree <= p - 1 by Gauss).
        P = legendre.legvander(2 * self.x - 1, p - 1)
        self.to_coef = (P * self.wq[:, None]).T * (2 * np.arange(p) + 1)[:, None]

    @property
    def n(self) -> int:
        return self.s.size

    def panel_of(self, t: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.edges, t, side="right") - 1, 0, self.h.size - 1)

    def lagrange(self, j: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Cardinal functions of panel ``j`` at ``t``: shape ``t.shape + (p,)``."""
        tau = (t - self.edges[j]) / self.h[j]
        return legendre.legvander(2 * tau - 1, self.p - 1) @ self.to_coef

    def integration_matrix(self) -> np.ndarray:
        """``V``: nodal values of ``f`` -> ``int_0^{s_i} f`` (exact for the interpolant)."""
        p, m = self.p, self.h.size
        # int_0^{x_i} l_k = x_i sum_q wq_q l_k(x_i x_q), exact since l_k has degree p - 1.
        tq = self.x[:, None] * self.x[None, :]
        Lq = legendre.legvander(2 * tq - 1, p - 1) @ self.to_coef
        part = self.x[:, None] * np.einsum("q,iqk->ik", self.wq, Lq)
        V = np.zeros((self.n, self.n))
        for j in range(m):
            rows = slice(j * p, (j + 1) * p)
            V[rows, :j * p] = self.W[None, :j * p]
            V[rows, j * p:(j + 1) * p] = self.h[j] * part
        return V

    def split_quadrature(self, breaks: np.ndarray, q: int):
        """Gauss points and weights of ``[0, 1]`` split at the edges and at ``breaks``.

        ``breaks`` has one row per node; returns points, weights and panel index, each of
        shape ``(n, pieces, q)``. Empty pieces get zero weight.
        """
        n = breaks.shape[0]
        cuts = np.concatenate(
            [np.broadcast_to(self.edges, (n, self.edges.size)), np.clip(breaks, 0, 1)], axis=1
        )
        cuts.sort(axis=1)
        a, b = cuts[:, :-1], cuts[:, 1:]
        xg, wg = legendre.leggauss(q)
        t = a[..., None] + (b - a)[..., None] * (xg + 1) / 2
        wt = (b - a)[..., None] * wg / 2
        j = self.panel_of((a + b) / 2)[..., None] * np.ones(q, int)
        return t, wt, j

    def operator(self, kernel: Kernel, q: int, band_only: Kernel | None = None):
        """Matrix of ``K``, ``(K T)(s) = int psi(s,s') T(s') ds' - T(s) int psi(s',s) ds'``,
        and the nodal values of ``m(s) = int (1 - |psi(s, s')|) ds'``."""
        s = self.s
        c = np.asarray(kernel.diagonals, float)
        v = np.asarray(kernel.lines, float)
        nb = np.broadcast_to
        fwd = np.concatenate([s[:, None] + c[None, :], nb(v, (s.size, v.size))], axis=1)
        t, wt, j = self.split_quadrature(fwd, q)
        psi_f = kernel.psi(s[:, None, None], t)
        # Per piece weights on its panel's nodes, then summed panel by panel (one-hot).
        G = np.einsum("ipq,ipqk->ipk", wt * psi_f, self.lagrange(j, t))
        onehot = j[..., 0, None] == np.arange(self.h.size)
        K = np.einsum("ipm,ipk->imk", onehot, G).reshape(self.n, self.n)
        slack_density = np.sum(wt * (1.0 - np.abs(psi_f)), axis=(1, 2))
        bwd = np.concatenate([s[:, None] - c[None, :], nb(v, (s.size, v.size))], axis=1)
        t, wt, _ = self.split_quadrature(bwd, q)
        K[np.diag_indices(self.n)] -= np.sum(wt * kernel.psi(t, s[:, None, None]), axis=(1, 2))
        return K, slack_density


def _principal(A: np.ndarray) -> tuple[float, np.ndarray]:
    """Smallest positive ``Lambda = 1/mu`` of ``A v = mu v`` with a one-signed ``v``."""
    mu, vecs = np.linalg.eig(A)
    scale = np.max(np.abs(mu))
    ok = (np.abs(mu.imag) <= 1e-9 * scale) & (mu.real > 1e-12 * scale)
    for i in np.flatnonzero(ok)[np.argsort(-mu.real[ok])]:
        vec = vecs[:, i].real
        vec = vec * np.sign(vec[np.argmax(np.abs(vec))])
        if vec.min() >= -1e-7 * vec.max():
            return float(1.0 / mu[i].real), vec
    raise RuntimeError("eq. (2) has no non-negative solution for this kernel and grid")


def _left_eigenvector(A: np.ndarray, mu: float) -> np.ndarray:
    """Left eigenvector of ``A`` for its eigenvalue nearest ``mu`` (inverse iteration).

    One LU factorization instead of a full eigendecomposition; ``mu`` is the exact
    critical value, within discretization error of the discrete one, so two or three
    iterations converge to rounding."""
    lu = linalg.lu_factor(A.T - mu * np.eye(A.shape[0]))
    v = np.ones(A.shape[0])
    for _ in range(4):
        v = linalg.lu_solve(lu, v)
        v /= np.max(np.abs(v))
    return v * np.sign(v[np.argmax(np.abs(v))])


def _edges(kernel: Kernel, panels: int, depth: int) -> np.ndarray:
    e = np.concatenate([np.linspace(0, 1, panels + 1), kernel.kinks(depth)])
    e = np.unique(e)
    return e[np.concatenate([[True], np.diff(e) > 1e-14])]


def _solve_once(kernel: Kernel, edges: np.ndarray, p: int, want_epsilon: bool):
    mesh = _Mesh(edges, p)
    # Gauss with q points is exact for polynomials of degree p - 1 times a constant psi;
    # a smooth psi gets a few more points.
    q = p // 2 + 1 if kernel.piecewise_constant else p + 4
    V = mesh.integration_matrix()
    K, m = mesh.operator(kernel, q)
    Lam, T = _principal(V @ K)
    T = T / (mesh.W @ T)
    slack = Lam * float(mesh.W @ (m * T))
    eps = Lam / Lambda_c() - 1.0
    if want_epsilon and eps < 1.0:
        # Exact discrete identity: with phi the left eigenvector of the critical problem on
        # the same mesh (phi = Lc phi V K0), (Lambda - Lc)/Lc = -Lambda phi V dK T / phi T,
        # dK = K - K0 assembled from psi - sgn directly: no cancellation as w -> 0.
        K0, _ = mesh.operator(critical_kernel(), q)
        phi = _left_eigenvector(V @ K0, 1.0 / Lambda_c())

        def dpsi(s: np.ndarray, sp: np.ndarray) -> np.ndarray:
            return kernel.psi(s, sp) - _sgn_kernel(s, sp)

        dk = Kernel(dpsi, tuple(set(kernel.diagonals) | {0.0}), kernel.lines,
                    piecewise_constant=kernel.piecewise_constant)
        dK, _ = mesh.operator(dk, q)
        eps = -Lam * float(phi @ (V @ (dK @ T))) / float(phi @ T)
    return Lam, eps, slack, mesh, T


def solve_mean_field(
    psi: Kernel | Callable[[np.ndarray, np.ndarray], np.ndarray],
    *,
    p: int = 16,
    panels: int = 4,
    depth: int = 4,
    estimate_error: bool = True,
) -> MeanFieldSolution:
    """Solve eq. (2): smallest ``Lambda`` with a non-negative ``T``, ``T(0) = T(1) = 0``.

    Parameters
    ----------
    psi : Kernel or callable
        The transfer kernel; a bare callable ``psi(s, sp)`` is taken as smooth (declare
        discontinuities through ``Kernel`` to keep spectral accuracy).
    p : int
        Gauss-Legendre nodes per panel, ``p >= 2``.
    panels : int
        Uniform panels, ``>= 1``, merged with the kink points of the kernel.
    depth : int
        How many times kinks are propagated along the kernel's diagonals (``>= 0``). The
        ``k``-th image is a jump in derivative ``2k + 2`` or higher, so a few suffice
        (4: rounding-level agreement with 10 for the max-slack band).
    estimate_error : bool
        If true, repeat with ``p - 4`` nodes per panel and report differences as errors.

    Returns
    -------
    MeanFieldSolution
        ``T`` normalized to ``int T ds = 1``. ``epsilon`` is obtained for ``epsilon < 1``
        from the exact discrete identity ``epsilon = -Lambda <phi, V dK T> / <phi, T>``
        (``phi`` the critical adjoint eigenvector, ``dK`` the operator of
        ``psi - sgn(s' - s)``), which keeps full relative accuracy as ``epsilon -> 0``.
    """
    if p < 2 or (estimate_error and p < 6):
        raise ValueError(f"p must be >= 2 (>= 6 with estimate_error), got {p}")
    if panels < 1:
        raise ValueError(f"panels must be >= 1, got {panels}")
    if depth < 0:
        raise ValueError(f"depth must be >= 0, got {depth}")
    kernel = psi if isinstance(psi, Kernel) else Kernel(psi)
    t0 = time.perf_counter()
    edges = _edges(kernel, panels, depth)
    Lam, eps, slack, mesh, T = _solve_once(kernel, edges, p, True)
    errs = (np.nan, np.nan, np.nan)
    if estimate_error:
        Lc, ec, sc, _, _ = _solve_once(kernel, edges, p - 4, True)
        errs = (abs(Lam - Lc), abs(eps - ec), abs(slack - sc))
    return MeanFieldSolution(
        Lambda=Lam, Lambda_err=errs[0], epsilon=eps, epsilon_err=errs[1], slack=slack,
        slack_err=errs[2], s=mesh.s, T=T, edges=mesh.edges, p=p, n=mesh.n,
        seconds=time.perf_counter() - t0,
    )


