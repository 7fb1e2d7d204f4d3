"""The threshold as a generalized eigenvalue of the locked support's pencil.

An optimal basis of the violation LP (:class:`polycone.lp.ViolationLP`) just below
the threshold fixes a *support* ``S`` (the basic tension columns) and the *tight
rows* ``R`` (balance rows and the caps whose slack is nonbasic). On them the LP
matrix is the square pencil ``P(mu) = P0 + mu P1`` (``mu = 1/lam``; the caps are
``mu (+-D) T - M T``, balance rows do not depend on ``mu``). Within that basis the
violation is ``s(mu) = n_elements det P(mu) / det B(mu)`` (Cramer), so the root
``s = 0`` is a root of ``det P``: the threshold is the generalized eigenvalue of
``P`` whose null vector is nonnegative. It is computed here by shift-invert Arnoldi
on ``-(P0 + sigma P1)^{-1} P1`` (eigenvalues ``1/(mu - sigma)``), the shift moved
onto the estimate and the solve repeated until it settles, which gives ``mu`` to
rounding also where ``s(mu)`` vanishes to second order (a double eigenvalue), where
no floating-point LP proof exists just below the root.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

__all__ = ["PencilRoot", "eigs_between", "pencil_root", "sparse_lu"]

#: A power iteration with this relative residual gives its eigenvalue to rounding.
EXACT_RES = 1e-13
#: Pencils up to this size have their eigenvalues counted by a dense solve
#: (:func:`eigs_between`); above it the count is not attempted.
DENSE_COUNT_MAX = 1000


@dataclass(frozen=True)
class PencilRoot:
    """A real eigenvalue of a square pencil ``P0 + mu P1`` near a shift, and its null vector.

    Attributes
    ----------
    mu : float
        The eigenvalue (``lam = 1/mu``).
    x : ndarray
        Its null vector, scaled to ``sum(x) = 1`` (sign fixed by that).
    residual : float
        ``max |P(mu) x| / (max |x| * max(|P0| + mu |P1|))``.
    nearest : bool
        The first round's solve (shift ``sigma0``) converged to ``mu`` as the nearest
        eigenvalue. That is numerical evidence, not a proof that ``P`` is nonsingular
        between ``sigma0`` and ``mu``: a power iteration (pencils above 60 rows) also
        converges to a farther eigenvalue when the nearer one is absent from its start
        vector. :func:`eigs_between` counts them.
    rounds : int
        Shift-invert rounds.
    """

    mu: float
    x: np.ndarray
    residual: float
    nearest: bool
    rounds: int


def sparse_lu(A: sp.spmatrix, **kwargs):
    """``scipy.sparse.linalg.splu(A, **kwargs)``, refusing a matrix with an empty row or
    column (``RuntimeError``, as SuperLU's own for a singular factor), with the C
    library's stdout and stderr closed while SuperLU factorizes: on a structurally singular matrix
    SuperLU calls BLAS with illegal sizes, which print "On entry to DTRSV parameter
    number 6 had an illegal value" to the terminal before SuperLU raises. (Counting the
    structural rank first was measured 20x slower than the whole LP search at yarn
    N = 256.)"""
    import os
    import sys

    from scipy.sparse.linalg import splu

    A = sp.csc_matrix(A)
    if (A.shape[0] != A.shape[1] or np.any(np.diff(A.indptr) == 0)
            or np.any(np.diff(A.tocsr().indptr) == 0)):
        raise RuntimeError("Factor is structurally singular")
    sys.stdout.flush()
    sys.stderr.flush()
    saved, null = (os.dup(1), os.dup(2)), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        return splu(A, **kwargs)
    finally:
        for fd, old in enumerate(saved, start=1):
            os.dup2(old, fd)
            os.close(old)
        os.close(null)


def _nearest_eigs(P0: sp.csc_matrix, P1: sp.csc_matrix, sigma: float, k: int, tol: float):
    """Eigenvalues ``mu`` of ``P0 + mu P1`` nearest ``sigma`` with their vectors, nearest
    first, and whether the first is already accurate to rounding."""
    from scipy.sparse.linalg import LinearOperator, eigs

    n = P0.shape[0]
    A = (P0 + sigma * P1).tocsc()
    if n <= 60:
        import scipy.linalg as sla

        w, V = sla.eig(A.toarray(), -P1.toarray())  # (A + t P1) v = 0, mu = sigma + t
        ok = np.isfinite(w)
        t, V = w[ok], V[:, ok]
    else:
        lu = sparse_lu(A, permc_spec="MMD_ATA")  # measured: least fill, fastest here
        op = LinearOperator((n, n), matvec=lambda v: -lu.solve(np.asarray(P1 @ v)),
                            dtype=float)
        v0 = np.random.default_rng(0).standard_normal(n)  # fixed: runs are reproducible
        theta, v, res = _dominant(op.matvec, v0)
        if res <= max(tol, EXACT_RES):  # a well-separated real eigenvalue: no Arnoldi
            return sigma + np.array([1.0 / theta]), v[:, None], res <= EXACT_RES
        theta, V = eigs(op, k=min(k, n - 2), ncv=min(n - 1, 20), which="LM", tol=tol,
                        maxiter=20 * n, v0=v0)
        t = 1.0 / theta
    order = np.argsort(np.abs(t))
    return sigma + t[order], V[:, order], False


def pencil_root(P0: sp.spmatrix, P1: sp.spmatrix, sigma0: float, max_rounds: int = 4,
                settle_rtol: float = 1e-10, imag_rtol: float = 1e-6,
                pair_rtol: float = 1e-5, nonneg: bool = False) -> PencilRoot | None:
    """The real eigenvalue of ``P0 + mu P1`` nearest ``sigma0``, refined to rounding.

    Round 1 takes the eigenvalue nearest ``sigma0``. A double eigenvalue (a Jordan
    pair: where ``s(mu)`` vanishes to second order) is split by rounding into two
    values ``O(sqrt(eps))`` apart, real or a complex pair, with nearly parallel
    vectors; their mean is accurate to ``O(eps)`` and is taken (two nearest within
    ``pair_rtol`` relative, vectors parallel to 1e-6). Each later round shifts onto
    the last estimate, until the estimate moves by less than ``settle_rtol`` relative
    (at most ``max_rounds`` rounds): a round shifted that close to a simple
    eigenvalue gives it to rounding. With ``nonneg``, a first-round null vector with
    entries of both signs (beyond 1e-6 relative) ends the search. Returns None when
    the nearest eigenvalue is complex, not finite or not positive, or a
    factorization fails.
    """
    P0, P1 = sp.csc_matrix(P0), sp.csc_matrix(P1)
    if P0.shape[0] != P0.shape[1] or P0.shape[0] == 0:
        return None
    sigma, nearest, mu = float(sigma0), False, math.nan
    x = np.zeros(P0.shape[0])
    for rnd in range(1, max_rounds + 1):
        try:
            # the first round only locates; later ones, shifted next to it, converge at once
            mus, V, exact = _nearest_eigs(P0, P1, sigma, k=2,
                                          tol=1e-8 if rnd == 1 else 1e-15)
        except (RuntimeError, ValueError, np.linalg.LinAlgError):
            break  # singular shift (sigma is an eigenvalue to rounding) or no convergence
        if mus.size == 0:
            return None
        m0, x0, paired = _double_or_single(mus, V, pair_rtol)
        if not (np.isfinite(m0) and abs(m0.imag) <= imag_rtol * abs(m0.real) and m0.real > 0):
            return None if rnd == 1 else _finish(P0, P1, mu, x, nearest, rnd - 1)
        total = np.sum(x0)
        if not abs(total) > 0:
            return None if rnd == 1 else _finish(P0, P1, mu, x, nearest, rnd - 1)
        new, x = float(m0.real), np.real(x0 / total)
        if rnd == 1:
            nearest = True
            if nonneg and float(np.min(x)) < -1e-6 * float(np.max(np.abs(x))):
                return None  # the basis changes before this root: not worth refining
        settled = exact or abs(new - mu) <= settle_rtol * abs(new)
        mu = new
        if settled:
            break
        # next to a simple eigenvalue the shift-inverted one dominates at once; a pair's
        # mean is best from a shift a little away (the pair then splits by rounding of
        # the shift's distance, not of a nearly singular factorization)
        sigma = mu * (1 + (1e-7 if paired else 1e-13))
    if not math.isfinite(mu):
        return None
    return _finish(P0, P1, mu, x, nearest, rnd)


def _dominant(K, v: np.ndarray, max_iter: int = 40) -> tuple[float, np.ndarray, float]:
    """Power iteration on ``K``: ``(theta, v, residual)``, stopped once
    ``|K v - theta v| <= EXACT_RES |K v|``. A large residual means complex or clustered
    eigenvalues or a Jordan pair: Arnoldi's job."""
    v = v / np.linalg.norm(v)
    theta, res = 0.0, math.inf
    for _ in range(max_iter):
        w = K(v)
        theta = float(v @ w)
        nw = float(np.linalg.norm(w))
        if not (nw > 0 and np.isfinite(nw)):
            return 0.0, v, math.inf
        res = float(np.linalg.norm(w - theta * v)) / nw
        v = w / nw * (1.0 if theta >= 0 else -1.0)
        if res <= EXACT_RES:
            break
    return theta, v, res


def _double_or_single(mus: np.ndarray, V: np.ndarray, pair_rtol: float):
    """The nearest eigenvalue and vector, or the mean of a split double eigenvalue
    (third item True)."""
    if mus.size >= 2 and abs(mus[1] - mus[0]) <= pair_rtol * abs(mus[0]):
        v0, v1 = V[:, 0], V[:, 1]
        cos = abs(np.vdot(v0, v1)) / (np.linalg.norm(v0) * np.linalg.norm(v1))
        if cos > 1 - 1e-6:
            return (complex(0.5 * (mus[0] + mus[1])),
                    np.real(v0) if np.any(np.real(v0)) else v0, True)
    return mus[0], V[:, 0], False


def _finish(P0, P1, mu, x, nearest, rounds) -> PencilRoot:
    A = P0 + mu * P1
    scale = float(abs(P0).max() + mu * abs(P1).max()) * float(np.max(np.abs(x)))
    res = float(np.max(np.abs(A @ x))) / scale if scale > 0 else math.inf
    return PencilRoot(mu=mu, x=x, residual=res, nearest=nearest, rounds=rounds)


def eigs_between(P0: sp.spmatrix, P1: sp.spmatrix, mu_a: float, mu_b: float,
                 near_rtol: float = 1e-7, imag_rtol: float = 1e-6,
                 max_n: int = DENSE_COUNT_MAX) -> int | None:
    """How many real eigenvalues of ``P0 + mu P1`` lie strictly between ``mu_a`` and
    ``mu_b``, by a dense generalized eigen-solve (QZ); None above ``max_n`` rows.

    This is what the pencil's proof needs: that no eigenvalue lies between the trial
    and the candidate (:attr:`PencilRoot.nearest` only says that the solver converged
    to the candidate from the trial's shift; a power iteration does that also when a
    nearer eigenvalue's component is absent from its start vector). Eigenvalues within
    ``near_rtol`` of ``mu_b`` are the candidate itself (a double one splits by about
    ``sqrt(eps)``), and those with ``|imag| > imag_rtol |real|`` are not real.
    """
    import scipy.linalg as sla

    n = P0.shape[0]
    if n > max_n:
        return None
    P0d = P0.toarray() if sp.issparse(P0) else np.asarray(P0)
    P1d = P1.toarray() if sp.issparse(P1) else np.asarray(P1)
    w = sla.eigvals(P0d, -P1d)  # P0 v = -mu P1 v
    w = w[np.isfinite(w)]
    lo, hi = min(mu_a, mu_b), max(mu_a, mu_b)
    real = np.abs(w.imag) <= imag_rtol * np.abs(w.real)
    inside = real & (w.real > lo) & (w.real < hi) & (np.abs(w.real - mu_b) > near_rtol * abs(mu_b))
    return int(np.count_nonzero(inside))
