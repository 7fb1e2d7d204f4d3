"""Stretch and slip: the closed form in Dawson's integral (derivation below), its
curve, ``Lambda(w)`` and profile (:mod:`polycone.theory`).
"""

from __future__ import annotations

import numpy as np
from scipy import special

from ._checks import _check_epsilon, _check_unit, _check_w
from .critical import Lambda_c, x0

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


