"""The records a :class:`~ensembles.chains.sampler.MaxEntropySampler` returns.

:class:`MaxEntropyResult` (the order parameter of one run, with its errors, timings and
settings) and :class:`Observable` (chain averages of any observable, per component).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ensembles.chains.diagnostics import summarize
from polycone.results import Result

__all__ = ["MaxEntropyResult", "Observable", "summarize_components"]


@dataclass(frozen=True)
class MaxEntropyResult(Result):
    """Max-entropy order parameter ``N<S>/<T>`` of one network at one ``lam``, a
    :class:`~polycone.results.Result`: ``status`` ``'converged'`` (the stopping rule
    was met) or ``'stopped'`` (the budget ran out first), ``seconds`` is
    ``seconds_total``, ``n_solves`` 0 (no LP after the setup).

    Attributes
    ----------
    value, mcse, ess, rhat : float
        Chain average over the kept draws (after warm-up), its Monte Carlo standard
        error, bulk ESS and split R-hat (:func:`ensembles.chains.diagnostics.summarize`).
    rhat_nested : float
        Nested R-hat of the superchains (:func:`ensembles.chains.diagnostics.nested_rhat`)
        in the many-chain mode (``superchains``), NaN otherwise.
    superchains : int
        Superchains of the many-chain mode (0: off, every chain its own start).
    converged : bool
        The R-hat criterion (``rhat < rhat_tol``; ``rhat_nested < rhat_tol`` in the
        many-chain mode), ``ess >= min_ess`` and ``mcse <= target_rel_mcse |value|``
        at a check and again at the confirming check after it (see
        :meth:`MaxEntropySampler.run`); always False without a target.
    converged_rhat, converged_ess, converged_mcse : bool
        The three criteria apart, on the reported draws: the R-hat one, ``ess >=
        min_ess``, ``mcse <= target_rel_mcse |value|`` (False without a target).
    n_draws, n_warmup : int
        Draws per chain made, warm-up included (the tensions stored are every
        ``keep_every``-th of them), and the warm-up at the start of each chain that
        the estimates leave out. :attr:`Observable.n_draws` counts the draws per chain
        after the warm-up instead.
    n_chains, n_steps : int
        Chains, and kernel steps over all chains.
    seconds_setup, seconds_starts, seconds_compile, seconds_sampling, seconds_total : float
        Polytope and interior-point LP; chain starts; first kernel call (numba
        compilation or cache load); sampling; all of it.
    kernel : str
        ``'scan'``, ``'blocks'``, ``'tree'`` or ``'generic'`` (:mod:`ensembles.chains.kernels`).
    n_moves : int
        Step directions of the kernel (``dim`` for the basis alone; more with an
        overcomplete :class:`polycone.moves.MoveSet`).
    counters : dict
        Kernel counters summed over chains (steps, empty chords, out-of-range points,
        chords unbounded on one side).
    trace : DataFrame
        Error against wall time: one row per check (``seconds`` since the call began,
        ``n_draws``, ``value``, ``mcse``, ``rel_mcse``, ``ess``, ``rhat``).
    draws : ndarray, (n_chains, n_draws)
        ``N<S>/<T>`` of every stored draw, warm-up included.
    n_dead_elements, n_dead_contacts : int
        Dead branches removed from the polytope (``TensionPolytope.info``): elements
        beyond the forced zeros that are zero on the whole cone, and the contacts that
        pass nothing because of them. Usually 0; the law sampled is the uniform one on
        the polytope in its affine hull, with those elements held at 0.

    Examples
    --------
    >>> from ensembles import max_entropy_slack
    >>> from polycone import self_coupled_fiber, threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> res = max_entropy_slack(net, 2 * threshold(net).lam, target_rel_mcse=0.01,
    ...                         max_seconds=10, seed=0)
    >>> res.kernel, res.n_chains, res.dim, res.draws.shape[0]
    ('blocks', 4, 50, 4)
    >>> res.converged_rhat, res.converged_ess, res.converged_mcse
    (True, True, True)
    >>> round(res.value, 1)
    3.7
    """

    value: float
    mcse: float
    ess: float
    rhat: float
    converged: bool
    n_draws: int
    n_warmup: int
    n_chains: int
    n_steps: int
    seconds_setup: float
    seconds_starts: float
    seconds_compile: float
    seconds_sampling: float
    seconds_total: float
    kernel: str
    block: int
    thin: int
    lam: float
    dim: int
    depth: float
    seed: Any
    network: str
    trace: pd.DataFrame = field(repr=False)
    draws: np.ndarray = field(repr=False)
    starts_R: np.ndarray = field(repr=False)
    counters: dict = field(default_factory=dict, repr=False)
    n_moves: int = 0
    n_dead_elements: int = 0
    n_dead_contacts: int = 0
    converged_rhat: bool = False
    converged_ess: bool = False
    converged_mcse: bool = False
    rhat_nested: float = float("nan")
    superchains: int = 0

    MESSAGES = {"converged": "the stopping rule was met",
                "stopped": "the budget ran out before the stopping rule was met"}
    SUCCESS = frozenset({"converged"})
    n_solves = 0

    @property
    def rel_mcse(self) -> float:
        return self.mcse / abs(self.value) if self.value else math.inf

    @property
    def status(self) -> str:
        return "converged" if self.converged else "stopped"

    @property
    def seconds(self) -> float:
        """Wall time of the whole call (``seconds_total``)."""
        return self.seconds_total

    def _fields(self) -> dict[str, Any]:
        """Scalars for a tidy table (no arrays): ``order_parameter`` (``N<S>/<T>``),
        ``order_parameter_se`` (its MCSE), the phase times ``<phase>_seconds``, ``seed``
        (the root seed)."""
        out = {"order_parameter": self.value, "order_parameter_se": self.mcse,
               "rel_mcse": self.rel_mcse}
        out.update({k: getattr(self, k) for k in (
            "ess", "rhat", "rhat_nested", "superchains", "converged", "converged_rhat",
            "converged_ess", "converged_mcse",
            "n_draws", "n_warmup", "n_chains", "n_steps")})
        out.update({f"{k}_seconds": getattr(self, f"seconds_{k}") for k in (
            "setup", "starts", "compile", "sampling")})
        out.update({k: getattr(self, k) for k in (
            "kernel", "block", "n_moves", "thin", "lam", "dim", "depth", "n_dead_elements",
            "n_dead_contacts", "network")})
        out.update({k: v for k, v in self.counters.items() if k != "n_steps"})
        out["seed"] = self.seed if isinstance(self.seed, int) else str(self.seed)
        return out


@dataclass(frozen=True)
class Observable:
    """Chain averages of an observable, per component, with their MCSE, ESS and R-hat.

    ``mean``, ``mcse``, ``ess``, ``rhat`` have the observable's shape (``()`` for a
    scalar); ``x`` labels the components (element index, bin centre, ...).
    ``n_chains`` and ``n_draws`` are the chains and the draws per chain that the
    estimate used: those after the warm-up (``warmup_fraction``, default 20%), so
    fewer than :attr:`MaxEntropyResult.n_draws`, which counts every draw made. The
    order parameter is recorded at every draw; observables of the tensions (the
    profile, distributions, functions of ``T``) use the stored draws, every
    ``keep_every``-th, so their ``n_draws`` is smaller by that factor.

    Examples
    --------
    The mean tension profile along the fibre, with an error per element:

    >>> from ensembles import MaxEntropySampler
    >>> from polycone import self_coupled_fiber, threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> s = MaxEntropySampler(net, 2 * threshold(net).lam, n_chains=4, seed=0)
    >>> s.run(draws=500)
    False
    >>> prof = s.observable(what="profile")
    >>> prof.mean.shape, prof.n_chains, prof.n_draws  # one value per element
    ((101,), 4, 400)
    >>> round(float(prof.mean.mean()), 6), float(prof.mean[0])  # <T> = 1, free end 0
    (1.0, 0.0)
    """

    name: str
    mean: np.ndarray
    mcse: np.ndarray
    ess: np.ndarray
    rhat: np.ndarray
    n_chains: int
    n_draws: int
    x: np.ndarray | None = None

    def frame(self) -> pd.DataFrame:
        """One row per component: ``x``, ``mean``, ``mcse``, ``ess``, ``rhat``."""
        x = np.arange(np.size(self.mean)) if self.x is None else self.x
        return pd.DataFrame({"x": np.ravel(x), "mean": np.ravel(self.mean),
                             "mcse": np.ravel(self.mcse), "ess": np.ravel(self.ess),
                             "rhat": np.ravel(self.rhat)})


def summarize_components(name: str, draws: np.ndarray, x=None) -> Observable:
    """:func:`summarize` of every component of ``draws`` (n_chains, n_draws, ...)."""
    m, n = draws.shape[:2]
    flat = draws.reshape(m, n, -1)
    out = np.full((4, flat.shape[2]), np.nan)
    for j in range(flat.shape[2]):
        s = summarize(flat[:, :, j])
        out[:, j] = (s.mean, s.mcse, s.ess, s.rhat)
    shape = draws.shape[2:]
    return Observable(name, *(o.reshape(shape) for o in out), m, n, x)
