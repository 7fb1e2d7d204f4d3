"""Low-rank augmented Gibbs chains: cycle moves plus the leading axes of a pilot run.

Why (measured, ``docs/explanation/sampling.md``, "Near the threshold"): close to
``lam_c`` the tension polytope is long in a few directions and thin in all the others.
A cycle move changes a few contacts, so its chord is as short as the thin directions,
and the chain crawls along the long ones: on ``yarn(128, 6, 2, seed=1000)`` at eps =
0.01 the projections of the draws on the three leading principal axes of a pilot run
have integrated autocorrelation times of ~2000 sweeps, the axes from the 20th on ~30,
and ``N<S>/<T>`` is correlated 0.73 with the first.

So the chain is run for a short pilot, the principal axes of its draws (on the slice
``<T> = 1``, in cycle coordinates, all chains pooled) are computed, and the ``k``
leading ones are added as dense directions: each draw is then a sweep of cycle steps
followed by ``n_dense`` exact Gibbs steps along axes picked uniformly
(:mod:`ensembles.chains._dense`, O(n_elements + n_contacts) each). The directions are
fixed once the pilot is done, so the chain after it is an exact Markov chain on the
target; the pilot's draws are not kept.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse.linalg

from ensembles.chains._dense import augmented_advance
from ensembles.chains.kernels import ChainState, GibbsKernel, Kernel

__all__ = ["AugmentedKernel", "DenseDirections", "principal_axes"]


class DenseDirections:
    """Fixed dense step directions of a polytope: ``k`` vectors in cycle coordinates.

    Parameters
    ----------
    poly : TensionPolytope
    w : array, (k, dim)
        The directions in cycle coordinates (any scale; a step's length is drawn).
    values : array, (k,), optional
        What each direction is (the pilot's variance along it), for reports.
    leading_fraction : float, optional
        The fraction of the draws' total variance (on the slice) along the first
        direction (set by :func:`principal_axes`; NaN otherwise): near 1 for a polytope
        long in one direction, ``1 / dim`` for a round one.

    Attributes
    ----------
    dz : array, (k, n_var)
        Exactly on the closure subspace (``poly.to_z``).
    dT : array, (k, n_elements)
        Element tension changes per unit step (zero on forced zeros).
    g : array, (k,)
        ``d sum T / dt`` of each direction.

    Examples
    --------
    :func:`principal_axes` returns one:

    >>> from ensembles import DenseDirections, MaxEntropySampler, principal_axes
    >>> from polycone import tension_polytope, threshold, yarn
    >>> net = yarn(6, 2, 1, seed=1)
    >>> poly = tension_polytope(net, 2 * threshold(net).lam)
    >>> s = MaxEntropySampler(poly, n_chains=2, seed=0, workers=1)
    >>> _ = s.run(draws=100)
    >>> d = principal_axes(poly, s.chains(), 3)
    >>> isinstance(d, DenseDirections), d.k
    (True, 3)
    """

    def __init__(self, poly, w: np.ndarray, values: np.ndarray | None = None, *,
                 leading_fraction: float = float("nan")) -> None:
        w = np.atleast_2d(np.asarray(w, dtype=float))
        if w.ndim != 2 or w.shape[1] != poly.dim or not np.all(np.isfinite(w)):
            raise ValueError(f"directions must be finite, of shape (k, dim = {poly.dim}), "
                             f"got shape {np.shape(w)}")
        if w.shape[0] and not np.all(np.linalg.norm(w, axis=1) > 0):
            raise ValueError("directions must be non-zero")
        self.w = w
        self.dz = np.ascontiguousarray(poly.to_z(w).reshape(w.shape[0], poly.n_var))
        self.dT = np.ascontiguousarray(poly.tensions(self.dz).reshape(w.shape[0],
                                                                       poly.n_elements))
        self.g = self.dT.sum(axis=1)
        self.values = None if values is None else np.asarray(values, dtype=float)
        self.leading_fraction = float(leading_fraction)

    @property
    def k(self) -> int:
        return int(self.w.shape[0])


def principal_axes(poly, z: np.ndarray, k: int) -> DenseDirections:
    """The ``k`` leading principal axes of draws ``z`` (..., n_var), as directions.

    The draws are rescaled to ``<T> = 1`` first (the target is uniform there; the scale
    of a cone draw is an independent Gamma variable and not a mode of the slice), taken
    to cycle coordinates and pooled; the axes are the eigenvectors of their covariance
    with the largest eigenvalues, and ``values`` those eigenvalues.

    Examples
    --------
    The two leading axes of a few draws, largest variance first:

    >>> import numpy as np
    >>> from ensembles import MaxEntropySampler, principal_axes
    >>> from polycone import tension_polytope, threshold, yarn
    >>> net = yarn(6, 2, 1, seed=1)
    >>> poly = tension_polytope(net, 2 * threshold(net).lam)
    >>> s = MaxEntropySampler(poly, n_chains=2, seed=0, workers=1)
    >>> _ = s.run(draws=200)
    >>> axes = principal_axes(poly, s.chains(), 2)
    >>> axes.k, bool(np.all(np.diff(axes.values) <= 0))
    (2, True)
    """
    if not (isinstance(k, int | np.integer) and not isinstance(k, bool) and k >= 1):
        raise ValueError(f"k (number of axes) must be an integer >= 1, got {k!r}")
    z = np.asarray(z, dtype=float).reshape(-1, poly.n_var)
    if z.shape[0] < 3:
        raise ValueError(f"principal_axes needs at least 3 draws, got {z.shape[0]}")
    T = poly.tensions(z)
    w = poly.to_w(z) * (poly.n_elements / T.sum(axis=1, keepdims=True))
    k = min(int(k), poly.dim)
    x = w - w.mean(axis=0)
    ev, U = _top_eigenpairs(x, k)
    top = np.argsort(ev)[::-1]
    out = DenseDirections(poly, U[:, top].T, ev[top])
    total = float(np.sum(x * x) / (x.shape[0] - 1))
    out.leading_fraction = float(ev[top[0]] / total) if total > 0 else 1.0
    return out


def _top_eigenpairs(x: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` largest eigenpairs of the covariance of the centred rows ``x``.

    Lanczos on ``v -> x^T (x v) / (n - 1)`` (O(n dim) per product, a fixed start vector:
    reproducible), never forming the covariance: the full decomposition of it took 3 of
    60 CPU s at dim 735 and grows as dim^3. Dense for small problems."""
    n, dim = x.shape
    if k >= dim - 1 or dim <= 64:
        ev, U = scipy.linalg.eigh(np.atleast_2d(np.cov(x, rowvar=False)),
                                  subset_by_index=[dim - k, dim - 1])
        return ev, U
    op = scipy.sparse.linalg.LinearOperator(
        (dim, dim), matvec=lambda v: x.T @ (x @ v) / (n - 1), dtype=float)
    return scipy.sparse.linalg.eigsh(op, k=k, which="LA", v0=np.ones(dim))


class AugmentedKernel(Kernel):
    """A :class:`~ensembles.chains.kernels.GibbsKernel` whose every draw adds
    ``n_dense`` exact Gibbs steps along fixed dense directions.

    Parameters
    ----------
    base : GibbsKernel
        The cycle kernel (its layout, move set, ``beta`` and ``rate_tol``).
    directions : DenseDirections
    n_dense : int, optional
        Dense steps per draw (default ``directions.k``: each direction about once).

    Chain states are the base kernel's, so a chain can switch from the base kernel to
    this one (after a pilot) and chain files store and restore them alike.

    Examples
    --------
    :meth:`ensembles.MaxEntropySampler.augment` builds one from a pilot run:

    >>> from ensembles import AugmentedKernel, MaxEntropySampler
    >>> from polycone import tension_polytope, threshold, yarn
    >>> net = yarn(6, 2, 1, seed=1)
    >>> s = MaxEntropySampler(tension_polytope(net, 2 * threshold(net).lam),
    ...                       n_chains=2, seed=0, workers=1)
    >>> s.augment(3, 50)  # True: the axes were added
    True
    >>> isinstance(s.kernel, AugmentedKernel), s.kernel.directions.k
    (True, 3)
    """

    def __init__(self, base: GibbsKernel, directions: DenseDirections,
                 n_dense: int | None = None) -> None:
        if not isinstance(base, GibbsKernel):
            raise ValueError("AugmentedKernel needs a Gibbs kernel ('scan', 'blocks' or 'tree')")
        n_dense = directions.k if n_dense is None else n_dense
        if not (isinstance(n_dense, int | np.integer) and n_dense >= 0):
            raise ValueError(f"n_dense must be an integer >= 0, got {n_dense!r}")
        if directions.k == 0 and n_dense > 0:
            raise ValueError("n_dense > 0 needs at least one direction")
        self.base, self.directions, self.n_dense = base, directions, int(n_dense)
        self._work_type = base._work_type
        self.name = base.name
        self.n_moves = base.n_moves
        self.block = base.block

    def start(self, z0: np.ndarray, rng: np.random.Generator) -> ChainState:
        return self.base.start(z0, rng)

    def advance(self, st: ChainState, n_draws: int, thin: int, store_z: bool = False,
                push: Any = None) -> tuple[np.ndarray, np.ndarray | None]:
        """See :meth:`Kernel.advance` (``push`` is not supported here)."""
        if push is not None:
            raise ValueError("AugmentedKernel.advance: push (greedy starts) is the base "
                             "kernel's")
        b, d = self.base, self.directions
        out_R = np.empty(int(n_draws))
        out_z = np.empty((int(n_draws) if store_z else 0, st.work.z.size))
        augmented_advance(b.arrays, st.work, b._layout, b.beta, st.rng, out_R, out_z,
                          int(thin), b.rate_tol, b._no_push, d.dz, d.dT, d.g, self.n_dense)
        self._check(st)
        return out_R, (out_z if store_z else None)
