"""Hit-and-run samplers on polyhedra ``P = {x : G x <= h}`` with numba kernels.

Two targets: the uniform law on a bounded polytope, and the density
``exp(-c . x)`` on a polyhedron that may be unbounded (a cone, say), which is
integrable when ``c . u > 0`` on its recession cone. Sampling a cone with
``exp(-beta sum x)`` and rescaling each draw to ``sum x = 1`` gives exactly
uniform draws on the slice (the radial part factors out as a Gamma variable).

Each step moves along a random direction or a coordinate axis. The kernels keep
the slack ``r = h - G x`` up to date, so a step costs one sparse mat-vec (random
direction) or one sparse column (coordinate direction) plus a min/max over the
ratios ``r_i / (G u)_i``; the slack is recomputed from scratch periodically so
that rounding errors cannot accumulate. Rows of ``G`` are scaled to unit norm
inside, so slacks are distances to the facets.

Optional rounding samples ``y`` with ``x = x_ref + L y`` for a given shape matrix
``L``; the kernels then work on ``G L``. (A pilot-covariance rounding was tried and
dropped: no sampler of the toolkit used it.)

Chains run one after another; every chain draws from its own
``numpy.random.Generator`` spawned from one root ``SeedSequence``, so results
depend on the root seed only (not on the number of workers or global state).

A product, not a helper
-----------------------
:func:`sample_uniform` and :func:`sample_exponential` are public: a documented sampler
for any polyhedron given by inequalities, tested against exactly known moments
(``tests/test_hitrun.py``), though the toolkit's own chains on tension polytopes go
through :mod:`ensembles.chains.kernels` instead. This module is only their front end:
the polyhedron checks and the Chebyshev centre are in :mod:`ensembles.chains.polyhedra`
(re-exported here), the numba engine in :mod:`ensembles.chains._hitrun_engine` (shared
with the ``'generic'`` kernel), and the truncated exponential it draws from in
:mod:`ensembles.chains._chord`.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.sparse as sp

from ensembles.chains._chord import N_INF, N_OOB, N_STEPS, OK, STATUS, UNBOUNDED_CHORD
from ensembles.chains._hitrun_engine import (
    CHORD_SUM,
    MAX_DRIFT,
    MIN_SLACK,
    STEP_SUM,
    HitRunArrays,
    hitrun_advance,
    hitrun_arrays,
    hitrun_work,
)
from ensembles.chains.diagnostics import ChainSummary, summarize
from ensembles.chains.kernels import ChainState
from ensembles.chains.polyhedra import (
    as_csr,
    as_vector,
    chebyshev_center,
    check_bounded,
    check_integrable,
    normalized_rows,
)
from polycone.results import Result
from polycone.seeds import child_seed, root_seed

__all__ = [
    "HitRunResult",
    "sample_exponential",
    "sample_uniform",
]

# --------------------------------------------------------------------------- problem setup


@dataclass
class _Problem:
    """Kernel-ready form of P in the sampled coordinates ``y`` (``x = x_ref + L y``)."""

    G: sp.csr_array  # rows of G L scaled to unit norm
    Gc: sp.csc_array
    h: np.ndarray  # (h - G x_ref) scaled alike
    rate: np.ndarray  # L^T c, zeros for the uniform target
    x_ref: np.ndarray
    L: np.ndarray | None
    keep: np.ndarray  # rows of the user's G kept (zero rows dropped)
    exponential: bool
    scale: float  # length scale for the out-of-bounds tolerance
    arrays: HitRunArrays  # the same, for the kernel

    def to_x(self, y: np.ndarray) -> np.ndarray:
        return self.x_ref + (y if self.L is None else y @ self.L.T)

    def to_y(self, x: np.ndarray) -> np.ndarray:
        dx = x - self.x_ref
        return dx if self.L is None else np.linalg.solve(self.L, dx.T).T


def _make_problem(A: sp.csr_array, hv: np.ndarray, c: np.ndarray, x_ref, L) -> _Problem:
    d = A.shape[1]
    if L is None:
        GL, x_ref, rate = A, np.zeros(d), c.copy()
    else:
        GL = sp.csr_array(A @ L)
        GL.eliminate_zeros()
        rate = L.T @ c  # c . x = c . x_ref + (L^T c) . y
    Gn, hn, keep = normalized_rows(GL, hv - A @ x_ref)
    scale = max(1.0, float(np.max(np.abs(hn))))
    Gc = sp.csc_array(Gn)
    return _Problem(Gn, Gc, hn, rate, x_ref, L, keep, bool(np.any(c)), scale,
                    hitrun_arrays(Gn, Gc, hn, rate))


def _start_state(prob: _Problem, y0: np.ndarray, rng: np.random.Generator) -> ChainState:
    return ChainState(hitrun_work(y0, prob.h - prob.G @ y0), rng)


def _run(prob: _Problem, st: ChainState, n_out: int, thin: int, random_dir: bool,
         refresh_every: int, dir_tol: float, oob_tol: float, rate_tol: float) -> np.ndarray:
    """Advance one chain by ``n_out * thin`` steps; return the stored ``y``."""
    out = np.empty((n_out, prob.G.shape[1]))
    hitrun_advance(prob.arrays, st.work, st.rng, out, thin, random_dir, refresh_every,
                   dir_tol, oob_tol * prob.scale, rate_tol)
    status = int(st.work.counts[STATUS])
    if status != OK and prob.exponential:
        raise ValueError(
            "c: exp(-c . x) is not integrable along a sampled chord (c . u <= 0 on a "
            "recession direction of P)"
        )
    if status == UNBOUNDED_CHORD:
        raise ValueError(
            "hit-and-run met an unbounded chord: the uniform target needs a bounded "
            "polytope {G x <= h}"
        )
    if status != OK:
        raise RuntimeError(f"hit-and-run kernel failed with status {status}")
    return out


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class HitRunResult(Result):
    """Draws and bookkeeping of a hit-and-run run (a :class:`~polycone.results.Result`).

    ``status`` is ``'sampled'`` when no step met a slack below ``-oob_tol`` (every draw
    is in P to that tolerance), else ``'out_of_bounds'``; ``n_solves`` is 0.

    Attributes
    ----------
    draws : ndarray
        ``(n_chains, n_draws, d)`` points, or ``(n_chains, n_draws, ...)`` values
        of the functional.
    law, method : str
        ``'uniform'`` or ``'exponential'``; ``'coordinate'`` or ``'random'``
        (``target`` is the deprecated name of ``law``).
    thin, burn : int
        Steps per stored draw; stored draws discarded first (each ``thin`` steps).
    n_steps : ndarray of int, shape (n_chains,)
        Kernel steps per chain (a coordinate step moves one coordinate).
    mean_chord : ndarray, shape (n_chains,)
        Mean length of the finite chords (in the sampled coordinates).
    mean_step : ndarray, shape (n_chains,)
        Mean distance moved per step.
    n_infinite_chords : ndarray of int
        Chords unbounded on one side (exponential target on unbounded P).
    n_out_of_bounds : ndarray of int
        Steps (and slack refreshes) that met a slack below ``-oob_tol``.
    min_slack, max_drift : ndarray
        Smallest slack met (distance to a facet) and largest difference between
        tracked and recomputed slack.
    seconds, sampling_seconds : float
        Whole call, and time inside the kernels (``wall_seconds`` is the deprecated
        name of ``seconds``).
    seed_entropy : int or tuple of int
        Entropy of the root ``SeedSequence`` (pass it back as ``seed`` to rerun).
    spawn_keys : tuple of tuple of int
        Spawn key of each chain's ``SeedSequence``.
    x_last : ndarray, shape (n_chains, d)
        Last state of each chain (to continue from).
    rounding : ndarray or None
        The map ``L`` of ``x = x_ref + L y``; ``x_ref`` alongside.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import sample_uniform
    >>> G = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]])
    >>> h = np.array([1.0, 0, 1, 0])
    >>> res = sample_uniform(G, h, n_draws=1000, n_chains=4, seed=0)
    >>> res.draws.shape, res.n_chains, res.n_draws, res.law, res.method
    ((4, 1000, 2), 4, 1000, 'uniform', 'coordinate')
    >>> res.status, res.success, res.record()["n_steps"]
    ('sampled', True, 4000)
    >>> res.n_steps.tolist(), int(res.n_out_of_bounds.sum())
    ([1000, 1000, 1000, 1000], 0)
    """

    MESSAGES = {"sampled": "every step stayed inside P (to oob_tol)",
                "out_of_bounds": "some steps met a slack below -oob_tol: draws may leave P"}
    SUCCESS = frozenset({"sampled"})
    n_solves = 0

    draws: np.ndarray
    law: str
    method: str
    thin: int
    burn: int
    n_steps: np.ndarray
    mean_chord: np.ndarray
    mean_step: np.ndarray
    n_infinite_chords: np.ndarray
    n_out_of_bounds: np.ndarray
    min_slack: np.ndarray
    max_drift: np.ndarray
    seconds: float
    sampling_seconds: float
    seed_entropy: int | tuple
    spawn_keys: tuple
    x_last: np.ndarray
    rounding: np.ndarray | None
    x_ref: np.ndarray

    @property
    def status(self) -> str:
        """``'sampled'`` or ``'out_of_bounds'`` (class docstring)."""
        return "out_of_bounds" if int(np.sum(self.n_out_of_bounds)) else "sampled"

    @property
    def target(self) -> str:
        """Deprecated name of :attr:`law`."""
        warnings.warn("HitRunResult.target is deprecated: use .law", DeprecationWarning,
                      stacklevel=2)
        return self.law

    @property
    def wall_seconds(self) -> float:
        """Deprecated name of :attr:`seconds`."""
        warnings.warn("HitRunResult.wall_seconds is deprecated: use .seconds",
                      DeprecationWarning, stacklevel=2)
        return self.seconds

    def _fields(self) -> dict:
        """The run's law, kernel, sizes and counts over all chains."""
        return {"law": self.law, "method": self.method, "thin": self.thin,
                "n_warmup": self.burn, "n_chains": self.n_chains, "n_draws": self.n_draws,
                "n_steps": int(np.sum(self.n_steps)), "sampling_seconds": self.sampling_seconds,
                "n_infinite_chords": int(np.sum(self.n_infinite_chords)),
                "n_out_of_bounds": int(np.sum(self.n_out_of_bounds))}

    @property
    def n_chains(self) -> int:
        """Number of chains."""
        return self.draws.shape[0]

    @property
    def n_draws(self) -> int:
        """Stored draws per chain."""
        return self.draws.shape[1]

    @property
    def steps_per_second(self) -> float:
        """Kernel steps per second of sampling time, all chains together."""
        return float(self.n_steps.sum() / max(self.sampling_seconds, 1e-12))

    @property
    def seed_sequences(self) -> tuple[np.random.SeedSequence, ...]:
        """Each chain's ``SeedSequence``, rebuilt from the root entropy."""
        return tuple(
            np.random.SeedSequence(self.seed_entropy, spawn_key=k) for k in self.spawn_keys
        )

    def summary(self, index=None) -> ChainSummary:
        """`ensembles.chains.diagnostics.summarize` of one scalar component of the draws.

        Parameters
        ----------
        index : int or tuple, optional
            Component of the trailing axes; none when draws are scalar.
        """
        idx = () if index is None else tuple(np.atleast_1d(index))
        x = self.draws[(slice(None), slice(None), *idx)]
        if x.ndim != 2:
            raise ValueError(f"index: draws[..., index] must be scalar per draw, got {x.shape}")
        return summarize(x)


# --------------------------------------------------------------------------- public API


Functional = np.ndarray | Callable[[np.ndarray], np.ndarray] | None


def _starts(x0, n_chains: int, d: int, A, hv, interior_tol: float) -> np.ndarray:
    x = np.asarray(x0, dtype=float)
    if x.ndim == 1:
        x = np.broadcast_to(x, (n_chains, x.shape[0]))
    if x.shape != (n_chains, d):
        raise ValueError(f"x0 must have shape ({d},) or ({n_chains}, {d}), got {np.shape(x0)}")
    if not np.all(np.isfinite(x)):
        raise ValueError("x0 has non-finite entries")
    norms = np.sqrt(np.asarray(A.multiply(A).sum(axis=1)).ravel())
    for k in range(n_chains):
        gx = A @ x[k]
        slack = np.where(norms > 0, (hv - gx) / np.where(norms > 0, norms, 1.0), np.inf)
        i = int(np.argmin(slack))
        if slack[i] <= interior_tol:
            chain = f" (chain {k})" if n_chains > 1 and np.ndim(x0) == 2 else ""
            raise ValueError(
                f"x0{chain} is not strictly inside P: row {i} has G[{i}] @ x0 = {gx[i]:.6g} "
                f"vs h[{i}] = {hv[i]:.6g} (distance {slack[i]:.3g} <= interior_tol = "
                f"{interior_tol:.3g})"
            )
    return np.array(x)


def _functional_map(functional: Functional, prob: _Problem):
    """A function from a block of ``y`` to the values to store."""
    if functional is None:
        return prob.to_x
    if callable(functional):
        return lambda y: np.asarray(functional(prob.to_x(y)))
    F = np.asarray(functional, dtype=float)
    d = prob.G.shape[1]
    if F.shape[-1] != d or F.ndim > 2:
        raise ValueError(f"functional must have shape (d,) or (k, d) with d = {d}, got {F.shape}")
    offset = F @ prob.x_ref
    FL = F if prob.L is None else F @ prob.L  # F x = F x_ref + (F L) y
    return lambda y: y @ FL.T + offset


def _check_options(n_draws, n_chains, method: str, thin, burn) -> None:
    for name, val, low in [("n_draws", n_draws, 1), ("n_chains", n_chains, 1),
                           ("thin", thin, 1), ("burn", burn, 0)]:
        if not isinstance(val, int | np.integer) or val < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {val!r}")
    if method not in ("coordinate", "random"):
        raise ValueError(f"method must be 'coordinate' or 'random', got {method!r}")


def _rounding_map(rounding, d: int, start: np.ndarray):
    """``(L, x_ref)`` of a given rounding matrix (or ``(None, None)``)."""
    if rounding is None:
        return None, None
    try:
        L = np.asarray(rounding, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"rounding must be None or a (d, d) matrix, got {rounding!r}") from None
    if L.shape != (d, d) or not np.all(np.isfinite(L)):
        raise ValueError(f"rounding matrix must be finite with shape ({d}, {d}), got {L.shape}")
    if np.linalg.matrix_rank(L) < d:
        raise ValueError("rounding matrix is singular")
    return L, start.copy()


def _sample(G, h, c, x0, n_draws: int, n_chains: int, *, method: str = "coordinate",
            thin: int = 1, burn: int = 0, seed=None, rounding=None,
            functional: Functional = None, block_size: int | None = None,
            refresh_every: int | None = None, dir_tol: float = 1e-12, oob_tol: float = 1e-9,
            rate_tol: float = 1e-12, interior_tol: float = 0.0, check: bool = True
            ) -> HitRunResult:
    t_start = time.perf_counter()
    _check_options(n_draws, n_chains, method, thin, burn)
    A = as_csr(G)
    m, d = A.shape
    hv = as_vector(h, m, "h")
    cv = np.zeros(d) if c is None else as_vector(c, d, "c")
    Gn, _, _ = normalized_rows(A, hv)
    if check and c is None:
        check_bounded(Gn, max_dense=4_000_000)
    elif check:
        check_integrable(Gn, cv, rate_tol)
    starts = _starts(chebyshev_center(A, hv).center if x0 is None else x0, n_chains, d, A, hv,
                     interior_tol)
    random_dir = method == "random"
    refresh_every = max(100, 10 * d) if refresh_every is None else refresh_every
    kernel_args = (random_dir, int(refresh_every), dir_tol, oob_tol, rate_tol)
    root = root_seed(seed)
    L, x_ref = _rounding_map(rounding, d, starts[0])
    prob = _make_problem(A, hv, cv, x_ref, L)
    to_values = _functional_map(functional, prob)
    block_size = max(1, min(n_draws, 2**20 // d)) if block_size is None else block_size

    chains, states, t_sampling = [], [], 0.0
    for k in range(n_chains):
        st = _start_state(prob, prob.to_y(starts[k]), np.random.default_rng(child_seed(root, k)))
        t0 = time.perf_counter()
        if burn:
            _run(prob, st, 1, burn * thin, *kernel_args)
        chunks = []
        for done in range(0, n_draws, block_size):
            chunks.append(to_values(_run(prob, st, min(block_size, n_draws - done), thin,
                                         *kernel_args)))
        t_sampling += time.perf_counter() - t0
        chains.append(np.concatenate(chunks, axis=0))
        states.append(st)
    return _result(np.stack(chains), states, prob, root, target="uniform" if c is None
                   else "exponential", method=method, thin=thin, burn=burn,
                   seconds=(time.perf_counter() - t_start, t_sampling))


def _result(draws, states, prob, root, *, target, method, thin, burn, seconds) -> HitRunResult:
    counts = np.array([s.work.counts for s in states])
    sums = np.array([s.work.sums for s in states])
    n_steps = counts[:, N_STEPS]
    finite = np.maximum(n_steps - counts[:, N_INF], 1)
    return HitRunResult(
        draws=draws, law=target, method=method, thin=int(thin), burn=int(burn),
        n_steps=n_steps, mean_chord=sums[:, CHORD_SUM] / finite,
        mean_step=sums[:, STEP_SUM] / np.maximum(n_steps, 1),
        n_infinite_chords=counts[:, N_INF], n_out_of_bounds=counts[:, N_OOB],
        min_slack=sums[:, MIN_SLACK], max_drift=sums[:, MAX_DRIFT],
        seconds=seconds[0], sampling_seconds=seconds[1],
        seed_entropy=root.entropy if isinstance(root.entropy, int) else tuple(root.entropy),
        spawn_keys=tuple((*root.spawn_key, k) for k in range(len(states))),
        x_last=np.array([prob.to_x(s.work.y) for s in states]), rounding=prob.L,
        x_ref=prob.x_ref)


def sample_uniform(G, h, x0=None, n_draws: int = 1000, n_chains: int = 4, *,
                   method: Literal["coordinate", "random"] = "coordinate", thin: int = 1,
                   burn: int = 0, seed: int | np.random.SeedSequence | None = None,
                   rounding: np.ndarray | None = None, functional: Functional = None,
                   **options) -> HitRunResult:
    """Uniform draws on the polytope ``{x : G x <= h}`` by hit-and-run.

    Parameters
    ----------
    G : scipy.sparse matrix or array, shape (m, d)
    h : array, shape (m,)
    x0 : array, shape (d,) or (n_chains, d), optional
        Strictly interior start(s); default the Chebyshev centre.
    n_draws, n_chains : int
        Stored draws per chain, and independent chains.
    method : {'coordinate', 'random'}
        Coordinate axes (one sparse column per step) or uniformly random
        directions (one sparse mat-vec per step).
    thin : int, default 1
        Kernel steps per stored draw; a coordinate step moves one coordinate,
        so ``thin = d`` is about one sweep.
    burn : int, default 0
        Draws (of ``thin`` steps each) discarded at the start of each chain.
    seed : seed, optional
        Any seed of :mod:`polycone.seeds`. Root seed; chain k uses the child with spawn
        key ``(k,)``. None draws fresh entropy (recorded).
    rounding : ndarray (d, d), optional
        Sample ``y`` with ``x = x_ref + L y`` (``x_ref`` the first start) for a known
        shape matrix ``L``; the kernels then work on ``G L``.
    functional : None, array (k, d) or (d,), or callable
        What to store: the points (None), ``F @ x`` for an array, or
        ``functional(X)`` for a callable applied to blocks ``X`` of shape (b, d).
    **options
        ``block_size`` (draws per kernel call, default about ``2**20 / d``),
        ``refresh_every`` (steps between recomputations of the slack, default
        ``max(100, 10 d)``), ``dir_tol`` (1e-12: rows with ``|g_i . u| <= dir_tol``
        do not bound the chord), ``oob_tol`` (1e-9: slack below ``-oob_tol * scale``,
        ``scale = max(1, max |h_i| / |g_i|)``, counts as out of bounds), ``rate_tol``
        (1e-12: exponential chords with ``|rate| length <= rate_tol`` are drawn
        uniformly), ``interior_tol`` (0: ``x0`` must be farther than this from every
        facet), ``check`` (True: check by LP that P is bounded, or for
        :func:`sample_exponential` that the density is integrable).

    Returns
    -------
    HitRunResult

    Examples
    --------
    Uniform on the unit square: mean 1/2 and variance 1/12 per coordinate:

    >>> import numpy as np
    >>> from ensembles import sample_uniform
    >>> G = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]])
    >>> h = np.array([1.0, 0, 1, 0])
    >>> res = sample_uniform(G, h, n_draws=20000, n_chains=4, seed=0)
    >>> x = res.draws.reshape(-1, 2)
    >>> x.mean(axis=0).round(2).tolist(), (x.var(axis=0) * 12).round(1).tolist()
    ([0.5, 0.5], [1.0, 1.0])
    """
    return _sample(G, h, None, x0, n_draws, n_chains, method=method, thin=thin, burn=burn,
                   seed=seed, rounding=rounding, functional=functional, **options)


def sample_exponential(G, h, c, x0=None, n_draws: int = 1000, n_chains: int = 4, *,
                       method: Literal["coordinate", "random"] = "coordinate", thin: int = 1,
                       burn: int = 0, seed: int | np.random.SeedSequence | None = None,
                       rounding: np.ndarray | None = None, functional: Functional = None,
                       **options) -> HitRunResult:
    """Draws with density ``∝ exp(-c^T x)`` on ``{x : G x <= h}`` by hit-and-run.

    P may be unbounded (a cone); the density must be integrable, i.e. ``c . u > 0``
    on the recession cone. Each step draws a truncated exponential on the chord
    exactly (inverse CDF), so the coordinate version is a Gibbs sampler.

    Parameters
    ----------
    c : array, shape (d,)
        Rate vector.

    Other parameters (and ``options``) are those of `sample_uniform`; ``check`` tests
    by LP that ``c . u >= 0`` on the recession cone (a zero rate along an unbounded
    chord is caught while sampling).

    Returns
    -------
    HitRunResult

    Examples
    --------
    Density ``exp(-x - 2y)`` on the quadrant ``x, y >= 0`` (a cone): independent
    exponentials of means 1 and 1/2:

    >>> import numpy as np
    >>> from ensembles import sample_exponential
    >>> res = sample_exponential(-np.eye(2), np.zeros(2), np.array([1.0, 2.0]),
    ...                          x0=np.array([1.0, 1.0]), n_draws=20000, seed=0)
    >>> res.draws.reshape(-1, 2).mean(axis=0).round(1).tolist()
    [1.0, 0.5]
    """
    if c is None:
        raise ValueError("c must be an array of shape (d,)")
    return _sample(G, h, c, x0, n_draws, n_chains, method=method, thin=thin, burn=burn,
                   seed=seed, rounding=rounding, functional=functional, **options)
