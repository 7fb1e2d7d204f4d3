"""Mean-field theory of tension transmission (Warren, Ball & Goldstein 2018, eq. 2).

The tension ``T(s)`` along a fiber, ``s`` the fractional arc length in ``[0, 1]``, obeys

    dT/ds = Lambda * int_0^1 ds' [psi(s, s') T(s') - psi(s', s) T(s)],   T(0) = T(1) = 0,

with ``|psi| <= 1`` the fractional tension transfer and ``Lambda = N lambda / 2``. The mean
slack, normalized as in the paper and in docs/model.md (section 6), is

    N<S> / <T> = Lambda * int int (1 - |psi(s, s')|) T(s) ds ds' / int T ds.

Both supercritical scenarios reach the common large-``Lambda`` asymptote
``N<S> = Lambda <T>``: as ``epsilon -> inf`` the max-slack band fills the square
(``w -> 1``, ``epsilon ~ 0.65 / (1 - w)^2``) and the stretch-and-slip core the fiber
(``w -> 1/2``), so ``psi -> 0`` almost everywhere.

Contents
--------
* closed forms at criticality (``psi = sgn(s' - s)``): ``x0``, ``Lambda_c``, ``N_lambda_c``,
  ``critical_profile``;
* a general solver of eq. (2) for a given kernel, ``solve_mean_field``, spectrally accurate
  for piecewise-constant kernels whose discontinuity lines are declared in a ``Kernel``;
* the supercritical scenarios as exact curves of ``epsilon = (Lambda - Lambda_c) / Lambda_c``:
  max slack (numerical, through the general solver) and stretch and slip (closed form in
  Dawson's integral), with paper eq. (3) and the local exponents ``d log S / d log epsilon``.

All tensions returned are normalized to ``<T> = int_0^1 T ds = 1``; ``slack`` always means the
order parameter ``N<S>/<T>`` (dimensionless, same units as ``Lambda``).

Discretization (``solve_mean_field``)
-------------------------------------
``T(0) = 0`` is built in by writing eq. (2) as ``T = Lambda V K T``, ``V`` the indefinite
integral from 0 and ``K`` the linear integral operator on the right-hand side.
``T(1) = 0`` then holds automatically: ``int_0^1 (K T) ds = 0`` identically (swap ``s`` and
``s'`` in the second term), so eq. (2) is a plain eigenproblem, ``Lambda`` the smallest
positive eigenvalue with a non-negative eigenfunction. ``T`` is represented by its values
at ``p`` Gauss-Legendre nodes on each panel (discontinuous piecewise polynomials of degree
``p - 1``); panel edges are placed on every point where the exact ``T`` has a kink (found
by propagating the kernel's discontinuity lines, see ``Kernel``), and every ``s'``
integral is split at the kernel's discontinuities, so that for a piecewise-constant kernel
all integrals of the discrete ``T`` are exact. What remains is the interpolation error of a
piecewise-analytic function, hence the claimed (and tested) orders:

* ``p``-refinement on a fixed mesh: geometric (spectral) decay of every error;
* ``h``-refinement at fixed ``p`` (``panels`` doubled): eigenvalue error ``O(h^(2p))``
  (Gauss-point collocation superconvergence), nodal tension error ``O(h^(p+1))``, on meshes
  mapped into themselves by the kernel's diagonal shifts ``s -> s + c`` (always so for
  ``sgn`` and stretch and slip; for the max-slack band when ``w`` is a multiple of
  ``1/panels``). Otherwise ``C(s + c)`` of the discrete ``T`` kinks inside panels and the
  ``h``-order drops to about ``p + 1``, while ``p``-convergence stays geometric.

The error estimate reported with each value is its difference from a solve with ``p - 4``
nodes per panel: an upper bound under geometric convergence.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import legendre
from scipy import linalg, optimize, special

__all__ = [
    "SCENARIOS",
    "Kernel",
    "MeanFieldSolution",
    "Lambda_c",
    "N_lambda_c",
    "critical_kernel",
    "critical_profile",
    "eq3_max_slack",
    "local_exponent",
    "max_slack_curve",
    "scenario_table",
    "max_slack_kernel",
    "max_slack_point",
    "solve_mean_field",
    "stretch_slip_Lambda",
    "stretch_slip_curve",
    "stretch_slip_kernel",
    "stretch_slip_profile",
    "x0",
]

SCENARIOS = ("max_slack", "stretch_slip")

# ---------------------------------------------------------------------------------------
# Closed forms at criticality
# ---------------------------------------------------------------------------------------


@functools.cache
def x0() -> float:
    """Root of ``2 x F(x) = 1``, ``F`` Dawson's integral (``x0 ~ 0.924``, dimensionless)."""

    def g(x: float) -> float:
        return 2.0 * x * special.dawsn(x) - 1.0

    x = optimize.brentq(g, 0.5, 1.5, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    # A Newton polish removes brentq's last-ulp bias; F' = 1 - 2 x F gives g' exactly.
    for _ in range(2):
        F = special.dawsn(x)
        x -= g(x) / (2.0 * F + 2.0 * x * (1.0 - 2.0 * x * F))
    return float(x)


def Lambda_c() -> float:
    """Critical ``Lambda_c = 4 x0^2 ~ 3.416`` of eq. (2) with ``psi = sgn(s' - s)``."""
    return 4.0 * x0() ** 2


def N_lambda_c() -> float:
    """Critical ``N lambda_c = 2 Lambda_c ~ 6.83`` (``Lambda = N lambda / 2``)."""
    return 2.0 * Lambda_c()


def critical_profile(s: np.ndarray | float) -> np.ndarray:
    """Critical tension ``T(s) = 2 x0^2 [1 - 2 x F(x)]``, ``x = x0 (2 s - 1)``.

    Normalized to ``int_0^1 T ds = 1`` (since ``int T ds = x0 [F(x) + F(x0)]`` and
    ``2 x0 F(x0) = 1``); ``T(0) = T(1) = 0``.

    Parameters
    ----------
    s : array_like
        Fractional arc length, in ``[0, 1]``.
    """
    s = _check_unit(s, "s")
    x = x0() * (2.0 * s - 1.0)
    return 2.0 * x0() ** 2 * (1.0 - 2.0 * x * special.dawsn(x))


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


# ---------------------------------------------------------------------------------------
# Stretch and slip: closed form
# ---------------------------------------------------------------------------------------
#
# Derivation (core a < s < b, a = 1/2 - w, b = 1/2 + w; C(s) = int_0^s T, C1 = C(1)).
# In a tail every contact slides, psi(s, .) = sgn(. - s), so as at criticality
#     T' = Lambda [C1 - 2 C + (1 - 2 s) T] = Lambda [C1 + d/ds ((1 - 2 s) C)],
# and one integration with C(0) = T(0) = 0 leaves the first-order linear ODE
#     C' - Lambda (1 - 2 s) C = Lambda C1 s.
# With X = sqrt(Lambda)/2 and x = sqrt(Lambda) (s - 1/2) the integrating factor is
# exp(x^2 - X^2), and int_0^x e^{y^2} dy = e^{x^2} F(x) gives in the left tail
#     C / C1 = X [F(x) + e^{X^2 - x^2} F(X)] + (1 - e^{X^2 - x^2}) / 2,
#     T / C1 = (Lambda / 2) [1 - 2 x F(x) - 2 x e^{X^2 - x^2} h(X)],   h(X) = F(X) - 1/(2X).
# In the core psi(s, s') = 0 for s' in the core and sgn(s' - s) for s' in a tail, so
# T' = Lambda [C1 - C(a) - C(b)] and int psi(s', s) ds' = a - (1 - b) = 0: the two tails
# cancel for the symmetric solution and T is uniform, T = T(a). Symmetry C(1/2) = C1/2,
# i.e. C(a) + w T(a) = C1/2, with xi = sqrt(Lambda) w = 2 X w, reduces to
#     e^{X^2 - xi^2} h(X) = R(xi),   R(xi) = F(xi) - xi / (1 + 2 xi^2),
# equivalently int_{x0}^X e^{y^2} / (2 y^2) dy = int_0^xi 4 y^2 e^{y^2} / (1 + 2 y^2)^2 dy:
# both sides increase (X, xi >= 0), so w (or Lambda) fixes the other uniquely, and w = 0
# returns 2 X F(X) = 1, X = x0. Then T_core / C1 = (Lambda/2) / (1 + 2 xi^2), and the slack
# (psi = 0 only on the core square, measure 2w per core point) is
#     N<S>/<T> = 4 w^2 Lambda T_core / C1 = Lambda * 2 xi^2 / (1 + 2 xi^2).
# Near criticality R ~ (4/3) xi^3 and h ~ (X - x0)/(2 x0^2): w ~ epsilon^(1/3) and
# N<S> ~ 2 Lambda^2 w^2 ~ epsilon^(2/3) (beta = 2/3). Far above, X^2 - xi^2 -> ln 2,
# Lambda ~ 4 ln 2 / (1 - 4 w^2) and N<S>/<T> = Lambda - Lambda / (1 + 2 xi^2) -> Lambda.
# Numerically we work with delta = X - x0 (no cancellation in epsilon = delta (2 x0 + delta)
# / x0^2), h from its Taylor series about x0 or its asymptotic series, and log forms
# P(X) = X^2 + log h(X), q(xi) = xi^2 + log R(xi) that never overflow.

_TAYLOR_TERMS = 40
_SERIES_TERMS = 40


def _dawson_asymptotic_tail(x: np.ndarray, sign: float) -> np.ndarray:
    """``(1/(2x)) sum_{k>=1} [(2k-1)!! - sign^k] / (2x^2)^k``; valid for ``x >= 8``."""
    z = 1.0 / (2.0 * x * x)
    total = np.zeros_like(x)
    dfact, zk = 1.0, np.ones_like(x)
    for k in range(1, _SERIES_TERMS):
        dfact *= 2 * k - 1
        zk = zk * z
        total += (dfact - sign**k) * zk
    return total / (2.0 * x)


def _h(delta: np.ndarray) -> np.ndarray:
    """``h(X) = F(X) - 1/(2X)`` at ``X = x0 + delta``, ``delta >= 0``, to full relative
    precision (it vanishes at ``delta = 0``)."""
    a = x0()
    X = a + delta
    out = np.empty_like(X)
    near, far = delta < 0.3, X >= 8.0
    mid = ~(near | far)
    if near.any():
        d = delta[near]
        # F^(n+1) = -2 x F^(n) - 2 n F^(n-1) at x0, with F(x0) = 1/(2 x0) and F'(x0) = 0.
        Fm, Fn = 1.0 / (2.0 * a), 0.0
        total, term = np.zeros_like(d), np.ones_like(d)
        for n in range(1, _TAYLOR_TERMS):
            term = term * d / n
            total += Fn * term
            Fm, Fn = Fn, -2.0 * a * Fn - 2.0 * n * Fm
        out[near] = total + d / (2.0 * a * (a + d))
    if far.any():
        out[far] = _dawson_asymptotic_tail(X[far], 0.0)
    if mid.any():
        out[mid] = special.dawsn(X[mid]) - 0.5 / X[mid]
    return out


def _R(xi: np.ndarray) -> np.ndarray:
    """``R(xi) = F(xi) - xi/(1 + 2 xi^2) > 0`` to full relative precision, ``xi > 0``."""
    out = np.empty_like(xi)
    small, far = xi < 0.35, xi >= 8.0
    mid = ~(small | far)
    if small.any():
        x = xi[small]
        # Both terms as power series: sum_k (-2)^k x^(2k+1) [1/(2k+1)!! - 1], k >= 1.
        total, dfact, xk = np.zeros_like(x), 1.0, x.copy()
        for k in range(1, _SERIES_TERMS):
            dfact *= 2 * k + 1
            xk = xk * (-2.0 * x * x)
            total += xk * (1.0 / dfact - 1.0)
        out[small] = total
    if far.any():
        out[far] = _dawson_asymptotic_tail(xi[far], -1.0)
    if mid.any():
        x = xi[mid]
        out[mid] = special.dawsn(x) - x / (1.0 + 2.0 * x * x)
    return out


def _newton_bisect(f, lo: np.ndarray, hi: np.ndarray, iters: int = 200) -> np.ndarray:
    """Vectorized root of an increasing ``f`` on ``[lo, hi]``; ``f(x) -> (value, slope)``.

    Newton steps, replaced by bisection whenever they leave the current bracket."""
    lo, hi = lo.astype(float).copy(), hi.astype(float).copy()
    x = (lo + hi) / 2
    for _ in range(iters):
        fx, dfx = f(x)
        lo = np.where(fx < 0, x, lo)
        hi = np.where(fx > 0, x, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            xn = x - fx / dfx
        bad = ~np.isfinite(xn) | (xn <= lo) | (xn >= hi)
        xn = np.where(bad, (lo + hi) / 2, xn)
        done = np.abs(xn - x) <= 4 * np.finfo(float).eps * np.maximum(np.abs(x), 1.0)
        x = xn
        if np.all(done | (fx == 0)):
            break
    return x


def _q(log_xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``q = xi^2 + log R(xi)`` and ``dq / d log xi`` (``q`` increases with ``xi``)."""
    xi = np.exp(log_xi)
    R = _R(xi)
    return xi**2 + np.log(R), 4.0 * xi**3 / ((1.0 + 2.0 * xi**2) ** 2 * R)


def _P(delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``P = X^2 + log h(X)`` at ``X = x0 + delta`` and ``dP/dX = 1 / (2 X^2 h)``."""
    X = x0() + delta
    h = _h(delta)
    return X**2 + np.log(h), 1.0 / (2.0 * X**2 * h)


def _stretch_slip_from_delta(delta: np.ndarray) -> dict[str, np.ndarray]:
    """All stretch-and-slip quantities at ``X = x0 + delta > x0`` (arrays)."""
    X = x0() + delta
    P, dP = _P(delta)
    # q(0+) = -inf and q(X) > P(X) since R(X) > h(X); bracket in log xi.
    lo = np.full_like(X, np.log(1e-100))

    def f(lx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        qv, dq = _q(lx)
        return qv - P, dq

    log_xi = _newton_bisect(f, lo, np.log(X))
    xi = np.exp(log_xi)
    Lam = 4.0 * X**2
    eps = delta * (2.0 * x0() + delta) / x0() ** 2
    slack = Lam * 2.0 * xi**2 / (1.0 + 2.0 * xi**2)
    # Local exponent d log S / d log epsilon, with dxi/dX = P'(X) / q'(xi) (implicit).
    dxi_dX = dP * xi / _q(log_xi)[1]
    dlogS = 2.0 / X + 2.0 / (xi * (1.0 + 2.0 * xi**2)) * dxi_dX
    dlogeps = 2.0 * X / (delta * (2.0 * x0() + delta))
    return dict(Lambda=Lam, epsilon=eps, w=xi / (2.0 * X), xi=xi, X=X, slack=slack,
                local_exponent=dlogS / dlogeps)


def _delta_of_epsilon(epsilon: np.ndarray) -> np.ndarray:
    # x0 (sqrt(1 + eps) - 1), written so that small eps loses nothing.
    return x0() * epsilon / (np.sqrt(1.0 + epsilon) + 1.0)


def stretch_slip_curve(epsilon: np.ndarray | float) -> np.ndarray:
    """Exact stretch-and-slip order parameter ``N<S>/<T>`` at ``epsilon`` (closed form).

    Parameters
    ----------
    epsilon : array_like
        ``(Lambda - Lambda_c) / Lambda_c > 0``; stable from ``1e-12`` to ``1e12``.
    """
    eps = _check_epsilon(epsilon)
    return _stretch_slip_from_delta(_delta_of_epsilon(eps.ravel()))["slack"].reshape(eps.shape)


def stretch_slip_Lambda(w: np.ndarray | float) -> np.ndarray:
    """``Lambda(w)`` of the stretch-and-slip scenario, core half-width ``w`` in ``[0, 1/2)``.

    Solves ``P(X) = q(2 w X)`` for ``X = sqrt(Lambda)/2``; ``w = 0`` gives ``Lambda_c``.
    As ``w -> 1/2``, ``Lambda ~ 4 ln 2 / (1 - 4 w^2)``: the relative condition number is
    ``~ 1 / (1 - 2 w)``, so parametrize by ``epsilon`` (``stretch_slip_curve``) up there.
    """
    w = np.asarray(w, float)
    if np.any(~np.isfinite(w)) or np.any((w < 0) | (w >= 0.5)):
        raise ValueError("w must lie in [0, 1/2) for stretch_slip")
    flat = w.ravel()
    out = np.full(flat.shape, Lambda_c())
    pos = flat > 0
    if pos.any():
        ww = flat[pos]

        def f(log_delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            d = np.exp(log_delta)
            X = x0() + d
            P, dP = _P(d)
            qv, dq = _q(np.log(2 * ww * X))
            # d/dlog(delta) of P(X) - q(2 w X): dq/dlog xi * dlog xi/dX = dq / X.
            return P - qv, d * (dP - dq / X)

        # Lambda < 4 ln 2 / (1 - 4 w^2) + 2 Lambda_c bounds X from above (monotone in w).
        Xhi = np.sqrt(np.log(2.0) / (1 - 4 * ww**2) + 2 * Lambda_c() / 4) + 1.0
        log_delta = _newton_bisect(f, np.full_like(ww, np.log(1e-300)), np.log(Xhi - x0()))
        out[pos] = 4.0 * (x0() + np.exp(log_delta)) ** 2
    return out.reshape(w.shape)


def stretch_slip_profile(s: np.ndarray | float, w: float) -> np.ndarray:
    """Closed-form stretch-and-slip tension at ``s`` for core half-width ``w``, ``<T> = 1``.

    Tails: ``T = (Lambda/2) [1 - 2|x| F(|x|) + 2|x| e^{X^2 - x^2} h(X)]``,
    ``x = sqrt(Lambda) (s - 1/2)``; core: ``T = (Lambda/2) / (1 + 2 xi^2)``.
    """
    s = _check_unit(s, "s")
    Lam = float(stretch_slip_Lambda(w))
    X = np.sqrt(Lam) / 2
    xi = 2 * X * _check_w(w, "stretch_slip")
    ax = np.abs(2 * X * (s - 0.5))
    hX = _h(np.array([X - x0()]))[0]
    tail = 1 - 2 * ax * special.dawsn(ax) + 2 * ax * np.exp((X - ax) * (X + ax)) * hX
    return np.where(ax < xi, 1.0 / (1.0 + 2 * xi**2), tail) * Lam / 2


# ---------------------------------------------------------------------------------------
# Max slack: exact curve through the general solver
# ---------------------------------------------------------------------------------------


def eq3_max_slack(epsilon: np.ndarray | float) -> np.ndarray:
    """Paper eq. (3): ``N<S>/<T> = 2 sqrt((Lambda/Lambda_c)(Lambda - Lambda_c))``
    ``= 2 sqrt(Lambda_c epsilon (1 + epsilon))`` (small-``w`` perturbation theory)."""
    eps = _check_epsilon(epsilon)
    return 2.0 * np.sqrt(Lambda_c() * eps * (1.0 + eps))


def max_slack_point(w: float, *, p: int = 16, estimate_error: bool = True) -> MeanFieldSolution:
    """Max-slack solution at band half-width ``w`` in ``(0, 1)`` (general solver)."""
    return solve_mean_field(max_slack_kernel(w), p=p, estimate_error=estimate_error)


def _logit(w: np.ndarray) -> np.ndarray:
    return np.log(w / (1 - w))


def _expit(y: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-y))


@functools.cache
def _max_slack_table(p: int) -> tuple[np.ndarray, np.ndarray]:
    """Coarse table ``log epsilon -> logit w`` of the max-slack curve (starting guesses)."""
    y = np.linspace(_logit(1e-4), _logit(1 - 1e-4), 13)
    le = [np.log(max_slack_point(float(_expit(t)), p=p, estimate_error=False).epsilon)
          for t in y]
    return np.array(le), y


def _max_slack_w(epsilon: float, p: int) -> float:
    """Band half-width ``w`` at which the max-slack ``epsilon(w)`` equals ``epsilon``."""
    le, y = _max_slack_table(p)
    target = np.log(epsilon)
    # Outside the table continue with the asymptotic slope: log epsilon ~ 2 |logit w|
    # (epsilon ~ Lambda_c w^2 as w -> 0, epsilon ~ 0.65 / (1 - w)^2 as w -> 1).
    y0 = float(np.interp(target, le, y))
    y0 += (min(target - le[0], 0.0) + max(target - le[-1], 0.0)) / 2

    def g(t: float) -> float:
        sol = max_slack_point(float(_expit(t)), p=p, estimate_error=False)
        return float(np.log(sol.epsilon)) - target

    # Secant on the smooth, monotone g(logit w); brentq as the safety net.
    a, b = y0, y0 + 1e-3
    ga, gb = g(a), g(b)
    for _ in range(30):
        if gb == ga:
            break
        a, b, ga = b, b - gb * (b - a) / (gb - ga), gb
        gb = g(b)
        if abs(gb) < 1e-13 or abs(b - a) < 1e-13:
            return float(_expit(b))
    lo, hi = y0 - 1.0, y0 + 1.0
    while g(lo) > 0:
        lo -= 1.0
    while g(hi) < 0:
        hi += 1.0
    return float(_expit(optimize.brentq(g, lo, hi, xtol=1e-13)))


def max_slack_curve(epsilon: np.ndarray | float, *, p: int = 16) -> np.ndarray:
    """Exact max-slack order parameter ``N<S>/<T>`` at ``epsilon`` (vectorized).

    Each value solves ``epsilon(w) = epsilon`` for the band half-width ``w`` with the
    general solver (a fraction of a second per value); accurate to about ``1e-10``
    relative from ``epsilon = 1e-6`` to ``1e6``.
    """
    eps = _check_epsilon(epsilon)
    out = [max_slack_point(_max_slack_w(float(e), p), p=p, estimate_error=False).slack
           for e in eps.ravel()]
    return np.array(out).reshape(eps.shape)


def _max_slack_exponent(w: float, p: int = 16, step: float = 2e-3) -> float:
    # Fourth-order central differences in y = logit w: truncation ~ step^4, rounding
    # ~ 1e-13 / step, both far below the 1e-3 needed to resolve exponents.
    y = float(_logit(w))
    pts = [max_slack_point(float(_expit(y + k * step)), p=p, estimate_error=False)
           for k in (-2, -1, 1, 2)]
    ls = np.log([r.slack for r in pts])
    le = np.log([r.epsilon for r in pts])

    def d(v: np.ndarray) -> float:
        return (v[0] - 8 * v[1] + 8 * v[2] - v[3]) / (12 * step)

    return d(ls) / d(le)


def local_exponent(scenario: str, epsilon: np.ndarray | float) -> np.ndarray:
    """Local exponent ``d log(N<S>) / d log(epsilon)`` along a scenario's exact curve.

    Parameters
    ----------
    scenario : {"max_slack", "stretch_slip"}
        Stretch and slip is differentiated analytically (implicit function theorem on
        ``P(X) = q(xi)``); max slack by fourth-order central differences in
        ``y = logit w``: ``d log S / d log epsilon = (d log S / dy) / (d log epsilon / dy)``.
    epsilon : array_like
        ``epsilon > 0``.
    """
    return scenario_table(scenario, epsilon)["local_exponent"]


def scenario_table(scenario: str, epsilon: np.ndarray | float) -> dict[str, np.ndarray]:
    """Exact curve of a supercritical scenario at ``epsilon`` (arrays of ``epsilon``'s shape).

    Parameters
    ----------
    scenario : {"max_slack", "stretch_slip"}
    epsilon : array_like
        ``(Lambda - Lambda_c) / Lambda_c > 0``.

    Returns
    -------
    dict
        ``eps``, ``Lambda``, ``w`` (band or core half-width), ``order_parameter``
        (``N<S>/<T>``), ``order_parameter_error`` (error estimate; max slack: solver
        difference ``p`` vs ``p - 4``; stretch and slip: ``0``, closed form to rounding)
        and ``local_exponent``.
    """
    eps = _check_epsilon(epsilon)
    flat = eps.ravel()
    if scenario == "stretch_slip":
        d = _stretch_slip_from_delta(_delta_of_epsilon(flat))
        cols = dict(eps=flat, Lambda=d["Lambda"], w=d["w"], order_parameter=d["slack"],
                    order_parameter_error=np.zeros_like(flat),
                    local_exponent=d["local_exponent"])
    elif scenario == "max_slack":
        rows = []
        for e in flat:
            w = _max_slack_w(float(e), 16)
            sol = max_slack_point(w)
            rows.append((e, sol.Lambda, w, sol.slack, sol.slack_err, _max_slack_exponent(w)))
        arr = np.array(rows, float).reshape(-1, 6)
        cols = dict(zip(("eps", "Lambda", "w", "order_parameter", "order_parameter_error",
                         "local_exponent"),
                        arr.T, strict=True))
    else:
        raise ValueError(f"scenario must be one of {SCENARIOS}, got {scenario!r}")
    return {k: np.asarray(v, float).reshape(eps.shape) for k, v in cols.items()}


# ---------------------------------------------------------------------------------------
# Input checks
# ---------------------------------------------------------------------------------------


def _check_unit(s: np.ndarray | float, name: str) -> np.ndarray:
    s = np.asarray(s, float)
    if np.any(~np.isfinite(s)) or np.any((s < 0) | (s > 1)):
        raise ValueError(f"{name} must lie in [0, 1]")
    return s


def _check_epsilon(epsilon: np.ndarray | float) -> np.ndarray:
    eps = np.asarray(epsilon, float)
    if np.any(~np.isfinite(eps)) or np.any(eps <= 0):
        raise ValueError("epsilon must be finite and > 0 (supercritical: Lambda > Lambda_c)")
    return eps


def _check_w(w: float, scenario: str) -> float:
    upper = {"max_slack": 1.0, "stretch_slip": 0.5}[scenario]
    w = float(w)
    if not (np.isfinite(w) and 0 <= w < upper):
        raise ValueError(f"w must lie in [0, {upper}) for {scenario}, got {w}")
    return w
