"""The max-entropy ensemble: one sampler object with kept chains, and ``max_entropy_slack``.

Sampling (the exponential trick)
--------------------------------
The whole cone is sampled with density ``exp(-beta sum T)`` and each draw is rescaled
to ``<T> = 1``: in polar form ``w = r y`` (``y`` on the slice) the density is
``r^(d-1) exp(-beta r n_el) dr dy``, so ``y`` is exactly uniform on the slice, and the
order parameter ``N<S>/<T>`` is scale-free, so it is evaluated on the unscaled draws.
Without the slice's equality a single cycle can move alone, and the coordinate step is
an exact Gibbs step: a truncated exponential on the chord (:mod:`ensembles.chains.kernels`).

:class:`MaxEntropySampler` (modelled on emcee's ``EnsembleSampler``) sets up the
polytope, the chain starts and the kernel once; every chain owns one
``numpy.random.Generator`` for its whole life, so ``run`` can be called again to
continue, and a run in pieces equals one long run with the same seed and draw counts,
bit for bit, for every kernel. Draws are kept in memory and, with ``path``, saved block
by block (:mod:`ensembles.chains.store`). :func:`max_entropy_slack` is a short function
over it returning a :class:`MaxEntropyResult`.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd

from ensembles.chains.diagnostics import summarize
from ensembles.chains.kernels import GibbsKernel, Kernel, make_kernel
from ensembles.chains.results import MaxEntropyResult, Observable, summarize_components
from polycone.networks import ContactNetwork
from polycone.polytope import THIN_TOL, TensionPolytope, tension_polytope
from polycone.seeds import child_seed, root_seed

__all__ = ["AUTO_AUGMENT", "MaxEntropyResult", "MaxEntropySampler", "Observable",
           "max_entropy_slack"]

#: ``max_entropy_slack(augment='auto')``: 8 axes of a 500-draw pilot, 32 dense steps a
#: draw, added where the pilot's first axis holds at least 10% of its variance (yarns:
#: about eps <= 0.1, where the axes were measured to pay; docs/explanation/sampling.md)
AUTO_AUGMENT: dict[str, Any] = {"k": 8, "pilot": 500, "n_dense": 32, "min_fraction": 0.1}

_STARTS_KEY = 2**31 - 2  # child of the root seed used for chain starts
_MOVES_KEY = 2**31 - 3  # child of the root seed that orders the extra spanning forests


# --------------------------------------------------------------------------- sampler


class MaxEntropySampler:
    """Chains on the uniform law of ``cone ∩ {<T> = 1}`` (max entropy), kept and resumable.

    Parameters
    ----------
    net : ContactNetwork or TensionPolytope
        With a polytope, ``lam`` is taken from it.
    lam : float
        Mean transfer coefficient (above the threshold).
    n_chains : int, default 4
    superchains : int, optional
        The many-chain mode: ``n_chains`` chains in this many superchains of ``M =
        n_chains / superchains`` chains each; the chains of superchain ``k`` (chains
        ``k M .. k M + M - 1``) all start from start ``k``, and convergence is judged by
        the nested R-hat (:func:`ensembles.chains.diagnostics.nested_rhat`) instead of
        the split R-hat. For chains that forget their start in a few sweeps, where ESS
        400 per chain is costly (``docs/explanation/sampling.md``). Default: off.
    seed : seed, optional
        Any seed of :mod:`polycone.seeds`. Root seed: chain k draws from
        ``Generator(child_seed(seed, k))``, the starts from the child ``2**31 - 2``.
    kernel : {'auto', 'scan', 'blocks', 'tree', 'generic'}
        :func:`ensembles.chains.kernels.make_kernel` (``'auto'``: ``'tree'`` for long
        move ranges, as on long self-coupled fibres, else ``'blocks'`` or ``'scan'``;
        ``'generic'`` for a symmetrized network).
    block : int, optional
        Block size of ``'blocks'``, leaf size of ``'tree'``.
    moves : 'auto', 'basis' or MoveSet
        Step directions of the Gibbs kernels: ``'auto'`` is
        :func:`polycone.moves.move_set` (the basis, short cycles and the cycles of
        windows at three length scales; the basis alone for the self-coupled fiber),
        seeded from ``seed``; ``'basis'`` the cycle basis alone.
    thin : int, optional
        Kernel steps per draw (default one sweep, ``dim`` steps).
    keep_every : int, default 1
        Keep the transfer variables of every ``keep_every``-th draw (0: none, only the
        order parameter, which is kept for every draw). Memory: ``8 n_var`` bytes per
        kept draw and chain.
    starts : {'auto', 'lp', 'greedy'}, spread, lp_starts_max, greedy_sweeps
        Chain starts: the centre for chain 0; the others ``(1 - spread) centre + spread v``
        with ``v`` a vertex of a random LP (``'lp'``; on a polytope set up by Perron
        vectors, the Perron states of random cap weights instead, no LP:
        :meth:`~polycone.polytope.TensionPolytope.starts`), or greedy walks of
        ``greedy_sweeps`` sweeps under random objectives (``'greedy'``, no LP).
        ``'auto'``: ``'lp'`` up to ``lp_starts_max`` elements and on every Perron setup.
    workers : int, optional
        Threads running chains side by side (default ``min(n_chains, cpu count)``).
    path : str or Path, optional
        Chain directory (:mod:`ensembles.chains.store`): every block is saved as it is
        drawn; an existing directory of the same network, ``lam``, seed and settings is
        resumed (its chains continue bit for bit), another is refused naming the mismatch.
    thin_tol : float
        See :func:`polycone.polytope.tension_polytope`.

    Examples
    --------
    More in :doc:`/tutorials/03_max_entropy` and :doc:`/howto/kernels`.

    >>> from ensembles import MaxEntropySampler
    >>> from polycone import self_coupled_fiber, threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> s = MaxEntropySampler(net, 2 * threshold(net).lam, n_chains=4, seed=0)
    >>> s.run(draws=500)  # 500 draws per chain; no stopping rule given, so not "converged"
    False
    >>> o = s.observable()  # N<S>/<T>, over the draws after the 20% warm-up
    >>> s.n_draws, o.n_draws, bool(o.rhat < 1.05), bool(o.mcse < 0.05 * o.mean)
    (500, 400, True, True)
    """

    def __init__(self, net: ContactNetwork | TensionPolytope, lam: float | None = None,
                 n_chains: int = 4, seed: Any = None, *, superchains: int | None = None,
                 kernel: Literal["auto", "scan", "blocks", "tree", "generic"] = "auto",
                 block: int | None = None, moves: Any = "auto", thin: int | None = None,
                 keep_every: int = 1,
                 starts: Literal["auto", "lp", "greedy"] = "auto", spread: float = 0.9,
                 lp_starts_max: int = 3000, greedy_sweeps: int = 3, workers: int | None = None,
                 path: str | Path | None = None, thin_tol: float = THIN_TOL) -> None:
        t0 = time.perf_counter()
        self.poly = _polytope(net, lam, thin_tol)
        self.seconds_setup = 0.0 if isinstance(net, TensionPolytope) else time.perf_counter() - t0
        if not isinstance(n_chains, int | np.integer) or n_chains < 1:
            raise ValueError(f"n_chains must be an integer >= 1, got {n_chains!r}")
        if not isinstance(keep_every, int | np.integer) or keep_every < 0:
            raise ValueError(f"keep_every must be an integer >= 0, got {keep_every!r}")
        self.n_chains, self.keep_every = int(n_chains), int(keep_every)
        self.superchains = _superchains(superchains, self.n_chains)
        self.root = root_seed(seed)
        self.thin = self.poly.dim if thin is None else int(thin)
        if self.thin < 1:
            raise ValueError(f"thin must be an integer >= 1, got {thin!r}")
        # E[sum T] = dim / beta = n_elements: <T> near 1
        self.beta = self.poly.dim / self.poly.n_elements
        t0 = time.perf_counter()
        self.moves = self._moves(moves, kernel)
        self.seconds_setup += time.perf_counter() - t0  # the move set is part of the setup
        self.kernel: Kernel = make_kernel(self.poly, kernel, self.beta, block, self.moves)
        self.workers = (min(n_chains, os.cpu_count() or 1) if workers is None else int(workers))
        t0 = time.perf_counter()
        n_starts = self.superchains or self.n_chains
        z0 = self._starts(starts, spread, lp_starts_max, greedy_sweeps, n_starts)
        # superchain k: its M chains, consecutive, share start k
        self.z0 = np.repeat(z0, self.n_chains // n_starts, axis=0)
        self.starts_R = self.poly.order_parameter(self.z0)
        self.seconds_starts = time.perf_counter() - t0
        t0 = time.perf_counter()
        probe = self.kernel.start(self.z0[0], np.random.default_rng(0))
        self.kernel.advance(probe, 1, 1)  # compiles (or loads the cache)
        self.seconds_compile = time.perf_counter() - t0
        self.states = [self.kernel.start(self.z0[k], np.random.default_rng(
            child_seed(self.root, k))) for k in range(self.n_chains)]
        self._R: list[np.ndarray] = []
        self._Z: list[np.ndarray] = []
        self.trace: list[dict] = []
        self.seconds_sampling = 0.0
        self.converged = False  # as judged by the last run
        self.leading_fraction = float("nan")  # of the pilot, once augment has run
        self._criteria: tuple[float, float, float | None] | None = None  # of the last run
        self.file = None if path is None else self._open(path)

    # -- setup ------------------------------------------------------------------------
    def _moves(self, moves, kernel: str):
        """The MoveSet of ``moves`` (None: the basis alone, or a non-Gibbs kernel)."""
        from polycone.moves import MoveSet, move_set

        if isinstance(moves, MoveSet):
            return moves
        if moves not in ("auto", "basis"):
            raise ValueError(f"moves must be 'auto', 'basis' or a MoveSet, got {moves!r}")
        gibbs = kernel in ("scan", "blocks", "tree") or (
            kernel == "auto" and not self.poly.net.symmetrized)
        if moves == "basis" or not gibbs or self.poly.self_loops:
            return None
        seed = int(child_seed(self.root, _MOVES_KEY).generate_state(1)[0])
        return move_set(self.poly, seed=seed)

    def _starts(self, starts: str, spread: float, lp_starts_max: int, sweeps: int,
                n: int) -> np.ndarray:
        poly = self.poly
        if starts == "auto":
            starts = ("lp" if poly.n_elements <= lp_starts_max or poly.perron is not None
                      or not isinstance(self.kernel, GibbsKernel) else "greedy")
        if starts == "lp":
            return poly.starts(n, seed=child_seed(self.root, _STARTS_KEY), spread=spread)
        if starts != "greedy":
            raise ValueError(f"starts must be 'auto', 'lp' or 'greedy', got {starts!r}")
        if not isinstance(self.kernel, GibbsKernel):
            raise ValueError("starts='greedy' needs a Gibbs kernel ('scan', 'blocks' or 'tree')")
        rng = np.random.default_rng(child_seed(self.root, _STARTS_KEY))
        out = [poly.center.copy()]
        for _ in range(1, n):  # pushed from the centre by greedy walks, random objectives
            k = self.kernel.n_moves
            push = rng.choice([-1.0, 1.0], k) * rng.uniform(0.5, spread, k)
            st = self.kernel.start(poly.center, rng)
            _, z = self.kernel.advance(st, 1, sweeps * poly.dim, store_z=True, push=push)
            out.append(z[-1])
        return np.array(out)

    def augment(self, k: int, pilot: int, *, n_dense: int | None = None,
                refresh: int = 0, min_fraction: float = 0.0) -> bool:
        """Add the ``k`` leading principal axes of a pilot run as dense Gibbs steps.

        Every chain runs ``pilot`` draws first (not kept; they are its warm-up); the
        axes of their last 80%, pooled, become fixed dense directions and each later
        draw adds ``n_dense`` exact steps along them (default ``k``):
        :mod:`ensembles.chains.augmented` (near the threshold of a yarn, where a few
        long modes are slow: ``docs/explanation/sampling.md``). With ``refresh`` > 0 the
        chains then run ``refresh`` more draws with those axes (not kept either) and the
        axes are computed once more from the last 80% of them: chains that already have
        the dense steps spread further along the slow modes than the pilot did, so
        their axes are closer to the long directions. The directions are fixed from
        then on, so the kept draws are those of one exact chain. Call before the first
        :meth:`run`, on a sampler without a chain file; the time is added to
        ``seconds_setup``.

        ``min_fraction``: add the axes only if the pilot's variance along its first
        axis is at least this fraction of its total variance
        (:attr:`DenseDirections.leading_fraction`, kept as ``self.leading_fraction``);
        otherwise the kernel stays the cycle kernel and the pilot was warm-up. Measured
        on yarns N = 32 to 128 (``docs/explanation/sampling.md``): 0.30-0.44 at eps =
        0.01, 0.14-0.28 at 0.1, 0.045-0.12 at 0.3, 0.026-0.043 at 1.
        Returns whether the axes were added.
        """
        from ensembles.chains.augmented import AugmentedKernel, principal_axes

        if self.n_draws or self.file is not None:
            raise ValueError("augment: call it before the first run, without a chain file")
        if not isinstance(self.kernel, GibbsKernel):
            raise ValueError("augment needs a Gibbs kernel ('scan', 'blocks' or 'tree')")
        for name, v, least in (("pilot", pilot, 5), ("refresh", refresh, 0)):
            if not (isinstance(v, int | np.integer) and not isinstance(v, bool) and v >= least):
                raise ValueError(f"{name} must be an integer >= {least} (draws per chain), "
                                 f"got {v!r}")
        if refresh and refresh < 5:
            raise ValueError(f"refresh must be 0 or an integer >= 5, got {refresh!r}")
        t0 = time.perf_counter()
        base = self.kernel
        for n, kern in ((int(pilot), base), (int(refresh), None)):
            if n == 0:
                break
            kern = self.kernel if kern is None else kern
            Z = np.array([kern.advance(st, n, self.thin, True)[1] for st in self.states])
            axes = principal_axes(self.poly, Z[:, n // 5:], k)
            if kern is base:
                self.leading_fraction = axes.leading_fraction
                if not axes.leading_fraction >= min_fraction:
                    break  # isotropic enough: the cycle moves alone
            self.kernel = AugmentedKernel(base, axes, n_dense)
        self.seconds_setup += time.perf_counter() - t0
        return self.kernel is not base

    def _header(self) -> dict[str, Any]:
        from ensembles.chains.store import network_fingerprint

        r = self.root
        return {"network": network_fingerprint(self.poly.net), "lam": repr(self.poly.lam),
                "seed": [str(r.entropy), list(r.spawn_key)], "kernel": self.kernel.name,
                "block": int(getattr(self.kernel, "block", 0)), "thin": self.thin,
                "n_chains": self.n_chains, "keep_every": self.keep_every,
                "network_identity": self.poly.net.identity(),
                **({} if self.moves is None else {"moves": self.moves.spec}),
                **({"superchains": self.superchains} if self.superchains else {})}

    def _open(self, path):
        from ensembles.chains.store import ChainFile

        f = ChainFile(path, self._header())
        Rs, Zs, states, rngs, metas = f.read(self.n_chains)
        if Rs:
            self._R, self._Z = Rs, Zs
            for k in range(self.n_chains):
                rng = np.random.default_rng()
                rng.bit_generator.state = rngs[k]
                self.states[k] = self.kernel.restore(states[k], rng)
            self.trace = [m["trace"] for m in metas if m.get("trace")]
            self.seconds_sampling = float(metas[-1]["seconds_sampling"])
        return f

    # -- sampling ---------------------------------------------------------------------
    @property
    def n_draws(self) -> int:
        """Draws per chain so far."""
        return int(sum(r.shape[1] for r in self._R))

    def _advance(self, n: int, pool) -> None:
        """``n`` more draws on every chain (threads), kept and saved as one block."""
        start = self.n_draws
        keep = self.keep_every > 0
        outs = list(pool.map(lambda st: self.kernel.advance(st, n, self.thin, keep),
                             self.states))
        self._R.append(np.array([o[0] for o in outs]))
        Z = None
        if keep:
            first = (-start) % self.keep_every  # global draw indices 0, k, 2k, ...
            Z = np.array([o[1][first::self.keep_every] for o in outs])
            self._Z.append(Z)

    def _save(self, traced: bool) -> None:
        """The last block and the chain states after it, as one atomic file."""
        if self.file is not None:
            self.file.write(self._R[-1], self._Z[-1] if self.keep_every > 0 else None,
                            [s.arrays() for s in self.states],
                            [s.rng.bit_generator.state for s in self.states],
                            {"seconds_sampling": self.seconds_sampling,
                             "trace": self.trace[-1] if traced else None})

    def run(self, seconds: float | None = None, draws: int | None = None,
            target_rel_mcse: float | None = None, *, check_every: float = 2.0,
            min_draws: int = 100, warmup_fraction: float = 0.2, rhat_tol: float = 1.01,
            min_ess: float = 400.0, confirm_fraction: float | None = 0.5,
            progress: bool = False, clock: Literal["wall", "cpu"] = "wall") -> bool:
        """Draw more: until ``seconds`` of sampling, ``draws`` more draws per chain, or the
        order parameter's relative MCSE is ``<= target_rel_mcse`` with ``rhat < rhat_tol``
        (the nested R-hat in the many-chain mode) and ``ess >= min_ess`` (whichever comes
        first). Returns whether it converged.

        Blocks are aimed at ``check_every`` seconds; after each, convergence is checked
        on the draws after the first ``warmup_fraction`` (a trace row is added). Call
        again to continue: the draws do not depend on how a run was cut into blocks.

        Stopping at the first check that passes picks the moment the estimated MCSE
        (and ESS) happens to fluctuate in its favour, so the reported MCSE is biased
        low. A first pass at ``n1`` draws per chain therefore only arms a confirming
        check at ``ceil((1 + confirm_fraction) n1)`` draws (checks in between are
        traced but decide nothing); the run stops converged only if that check passes
        too, and otherwise looks for a new first pass. ``confirm_fraction=0`` asks for
        two consecutive passing checks; None restores the first-pass rule (biased; for
        comparisons only).

        ``clock``: what ``seconds`` and ``check_every`` count, wall seconds (``'wall'``)
        or CPU seconds of the process (``'cpu'``, ``time.process_time``: a budget that a
        loaded machine does not shorten; with one worker thread).
        """
        if seconds is None and draws is None and target_rel_mcse is None:
            raise ValueError("run: give seconds, draws or target_rel_mcse")
        if not 0.0 <= warmup_fraction < 1.0:
            raise ValueError(f"warmup_fraction must be in [0, 1), got {warmup_fraction!r}")
        if confirm_fraction is not None and not (np.isfinite(confirm_fraction)
                                                 and confirm_fraction >= 0):
            raise ValueError(f"confirm_fraction must be >= 0 or None, got {confirm_fraction!r}")
        if clock not in ("wall", "cpu"):
            raise ValueError(f"clock must be 'wall' or 'cpu', got {clock!r}")
        now = time.perf_counter if clock == "wall" else time.process_time
        from concurrent.futures import ThreadPoolExecutor

        from .._progress import tqdm

        self._criteria = (rhat_tol, min_ess, target_rel_mcse)
        goal = math.inf if draws is None else self.n_draws + int(draws)
        budget = math.inf if seconds is None else float(seconds)
        block, t0, converged = max(4, min_draws), now(), False
        confirm_at: int | None = None  # draws per chain of the confirming check, once armed
        bar = tqdm(total=None if draws is None else int(draws), disable=not progress,
                   unit="draw", desc="max entropy")
        with ThreadPoolExecutor(max_workers=self.workers) as pool, bar:
            while self.n_draws < goal:
                n = int(min(block, goal - self.n_draws))
                if confirm_at is not None:
                    n = int(min(n, max(confirm_at - self.n_draws, 1)))
                t1, w1 = now(), time.perf_counter()
                self._advance(n, pool)
                dt = now() - t1
                self.seconds_sampling += time.perf_counter() - w1
                bar.update(n)
                n_trace = len(self.trace)
                passed = self._check(warmup_fraction, rhat_tol, min_ess, target_rel_mcse,
                                     now() - t0)
                self._save(len(self.trace) > n_trace)
                if confirm_fraction is None:
                    converged = passed
                elif confirm_at is None:
                    if passed:
                        confirm_at = max(math.ceil((1 + confirm_fraction) * self.n_draws),
                                         self.n_draws + 1)
                elif self.n_draws >= confirm_at:
                    converged, confirm_at = passed, None
                elapsed = now() - t0
                if converged or elapsed >= budget:
                    break
                # aim the next block at check_every seconds, within the remaining budget
                aim = min(check_every, budget - elapsed)
                block = int(max(4, min(aim / max(dt / n, 1e-9), 4 * self.n_draws)))
        self.converged = converged
        return converged

    def _summarize(self, draws: np.ndarray):
        """:func:`summarize` of order-parameter draws, with the superchains if any."""
        return summarize(draws, n_superchains=self.superchains or None)

    def _criteria_met(self, s, rhat_tol, min_ess, target) -> tuple[bool, bool, bool]:
        """The R-hat, ESS and MCSE criteria apart (the MCSE one False without a target);
        the R-hat one on the nested R-hat in the many-chain mode."""
        if s.failed:
            return False, False, False
        rel = s.mcse / abs(s.mean) if s.mean else math.inf
        rhat = s.rhat_nested if self.superchains else s.rhat
        return (bool(rhat < rhat_tol), bool(s.ess >= min_ess),
                bool(target is not None and rel <= target))

    def _check(self, warmup_fraction, rhat_tol, min_ess, target, seconds) -> bool:
        """Trace row and convergence test of the order parameter."""
        R = self.order_parameter_draws()
        kept = R[:, int(warmup_fraction * R.shape[1]):]
        if kept.shape[1] < 8:
            return False
        s = self._summarize(kept)
        rel = s.mcse / abs(s.mean) if s.mean else math.inf
        ok = self._criteria_met(s, rhat_tol, min_ess, target)
        self.trace.append({"seconds": seconds, "sampling_seconds": self.seconds_sampling,
                           "n_draws": R.shape[1], "value": s.mean, "mcse": s.mcse,
                           "rel_mcse": rel, "ess": s.ess, "rhat": s.rhat,
                           "rhat_nested": s.rhat_nested, "passed": all(ok)})
        return all(ok)

    # -- draws and observables --------------------------------------------------------
    def order_parameter_draws(self) -> np.ndarray:
        """``N<S>/<T>`` of every draw, ``(n_chains, n_draws)``."""
        if not self._R:
            return np.empty((self.n_chains, 0))
        return np.concatenate(self._R, axis=1)

    def chains(self, discard: int | None = None, thin: int = 1,
               coords: Literal["transfer", "tension"] = "transfer") -> np.ndarray:
        """Kept draws on the polytope (rescaled to ``<T> = 1``), ``(n_chains, n, ...)``.

        ``discard``: kept draws dropped at the start (default the first 20%); ``thin``:
        every ``thin``-th of the rest. ``coords``: transfer variables ``z`` (n_var) or
        element tensions ``T`` (n_elements).
        """
        if self.keep_every == 0:
            raise ValueError("chains: no draws kept (keep_every=0); keep_every >= 1 keeps them")
        if coords not in ("transfer", "tension"):
            raise ValueError(f"coords must be 'transfer' or 'tension', got {coords!r}")
        if not self._Z:
            return np.empty((self.n_chains, 0, self.poly.n_var))
        Z = np.concatenate(self._Z, axis=1)
        discard = int(0.2 * Z.shape[1]) if discard is None else int(discard)
        Z = Z[:, discard::int(thin)]
        T = self.poly.tensions(Z)
        scale = self.poly.n_elements / T.sum(axis=-1, keepdims=True)
        return T * scale if coords == "tension" else Z * scale

    def observable(self, what: str | Callable[[np.ndarray], np.ndarray] = "order_parameter",
                   discard: int | None = None, thin: int = 1,
                   bins: np.ndarray | int = 40) -> Observable:
        """Chain average of an observable with MCSE, ESS and R-hat per component.

        ``what``: ``'order_parameter'`` (``N<S>/<T>``, every draw), ``'profile'`` (mean
        tension ``T_e / <T>`` of every element, flat order: the profile ``T(s)`` along
        each fiber), ``'element_tension'`` (distribution of ``T_e / <T>`` over elements
        not forced to zero nor dead, ``~poly.zero``: the fraction in each of ``bins``),
        ``'contact_slack'`` (distribution of the per-contact slack ``S_c / <T>``), or a
        function of the tensions ``T`` (shape ``(n, n_elements)``, ``<T> = 1``) returning
        ``(n,)`` or ``(n, k)``. ``bins``: a count (``element_tension`` on ``[0, 4]``,
        ``contact_slack`` on ``[0, 4 lam max xi]``) or the bin edges; values outside are
        not counted.
        ``discard``/``thin`` as for :meth:`chains` (for the order parameter, ``discard``
        counts draws).
        """
        if isinstance(what, str) and what == "order_parameter":
            R = self.order_parameter_draws()
            discard = int(0.2 * R.shape[1]) if discard is None else int(discard)
            return summarize_components(what, R[:, discard::int(thin)])
        T = self.chains(discard, thin, coords="tension")
        if callable(what):
            name, fn, x = getattr(what, "__name__", "function"), what, None
        else:
            name, (fn, x) = what, self._builtin(what, bins)
        vals = np.array([np.asarray(fn(t), dtype=float) for t in T])
        return summarize_components(name, vals, x)

    def _builtin(self, what: str, bins):
        poly = self.poly
        if what == "profile":
            return (lambda T: T), np.arange(poly.n_elements)
        if what == "element_tension":
            live = ~poly.zero
            edges = np.linspace(0.0, 4.0, bins + 1) if np.ndim(bins) == 0 else np.asarray(bins)
            return (lambda T: _histogram(T[:, live], edges)), 0.5 * (edges[1:] + edges[:-1])
        if what == "contact_slack":
            top = 4.0 * poly.lam * float(np.max(poly.net.xi))
            edges = np.linspace(0.0, top, bins + 1) if np.ndim(bins) == 0 else np.asarray(bins)
            cone = poly.cone

            def slack(T):  # S_c = lam xi_c T_m,c - |D_c| per draw (rows)
                return poly.lam * (cone.M @ T.T).T - np.abs((cone.D @ T.T).T)

            return (lambda T: _histogram(slack(T), edges)), 0.5 * (edges[1:] + edges[:-1])
        raise ValueError("what must be 'order_parameter', 'profile', 'element_tension', "
                         f"'contact_slack' or a function of T, got {what!r}")

    def counters(self) -> dict[str, int]:
        """Kernel counters summed over chains."""
        out: dict[str, int] = {}
        for st in self.states:
            for k, v in self.kernel.counters(st).items():
                out[k] = out.get(k, 0) + v
        return out

    def result(self, warmup_fraction: float = 0.2, converged: bool | None = None,
               seconds_total: float | None = None) -> MaxEntropyResult:
        """The order parameter as a :class:`MaxEntropyResult` (``converged``: as judged
        by the last :meth:`run`, unless given)."""
        converged = self.converged if converged is None else converged
        x = self.order_parameter_draws()
        n_warm = int(warmup_fraction * x.shape[1])
        s = self._summarize(x[:, n_warm:] if x.shape[1] - n_warm >= 8 else x)
        r, c = self.root, self.counters()
        crit = ((False, False, False) if self._criteria is None
                else self._criteria_met(s, *self._criteria))
        converged = bool(converged and self._criteria is not None
                         and self._criteria[2] is not None)
        return MaxEntropyResult(
            value=s.mean, mcse=s.mcse, ess=s.ess, rhat=s.rhat, converged=converged,
            n_draws=int(x.shape[1]), n_warmup=n_warm, n_chains=self.n_chains,
            n_steps=c["n_steps"], seconds_setup=self.seconds_setup,
            seconds_starts=self.seconds_starts, seconds_compile=self.seconds_compile,
            seconds_sampling=self.seconds_sampling,
            seconds_total=(self.seconds_setup + self.seconds_starts + self.seconds_compile
                           + self.seconds_sampling) if seconds_total is None else seconds_total,
            kernel=self.kernel.name, block=int(getattr(self.kernel, "block", 0)),
            thin=self.thin, lam=self.poly.lam, dim=self.poly.dim, depth=self.poly.depth,
            seed=r.entropy if not r.spawn_key else (r.entropy, r.spawn_key),
            network=self.poly.net.identity(), trace=pd.DataFrame(self.trace), draws=x,
            starts_R=self.starts_R, counters=c,
            n_moves=int(getattr(self.kernel, "n_moves", self.poly.dim)),
            n_dead_elements=int(self.poly.info.get("n_dead_elements", 0)),
            n_dead_contacts=int(self.poly.info.get("n_dead_contacts", 0)),
            converged_rhat=crit[0], converged_ess=crit[1], converged_mcse=crit[2],
            rhat_nested=s.rhat_nested, superchains=self.superchains)

    def to_inference_data(self, discard: int = 0, tensions: bool = True):
        """The draws as an ``arviz.InferenceData`` (needs arviz: ``pip install arviz``).

        ``posterior``: ``order_parameter`` (chain, draw) of every draw after the first
        ``discard``. With kept draws and ``tensions``, a group ``kept_draws`` holds ``T``
        (chain, draw, element; ``<T> = 1``) and ``order_parameter`` at the kept draws
        (every ``keep_every``-th), so that ``az.summary(idata, group="kept_draws")``
        works on them too.
        """
        try:
            import arviz as az
        except ImportError as exc:
            raise ImportError("to_inference_data needs arviz: pip install arviz") from exc
        R = self.order_parameter_draws()
        attrs = {"lam": self.poly.lam, "kernel": self.kernel.name,
                 "network": self.poly.net.identity(), "keep_every": self.keep_every}
        idata = az.from_dict(posterior={"order_parameter": R[:, discard:]}, attrs=attrs)
        if tensions and self.keep_every > 0:
            k = -(-discard // self.keep_every)
            kept = az.from_dict(posterior={
                "T": self.chains(discard=k, coords="tension"),
                "order_parameter": R[:, ::self.keep_every][:, k:]},
                dims={"T": ["element"]}, attrs=attrs)
            idata.add_groups(kept_draws=kept.posterior)
        return idata


def _histogram(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Fraction of each row's values in each bin (rows: draws)."""
    idx = np.searchsorted(edges, values, side="right") - 1
    n = edges.size - 1
    out = np.zeros((values.shape[0], n))
    ok = (idx >= 0) & (idx < n)
    rows = np.broadcast_to(np.arange(values.shape[0])[:, None], idx.shape)
    np.add.at(out, (rows[ok], idx[ok]), 1.0)
    return out / values.shape[1]


def _superchains(superchains, n_chains: int) -> int:
    """The number of superchains (0: off), checked against ``n_chains``."""
    if superchains is None:
        return 0
    if (not isinstance(superchains, int | np.integer) or superchains < 2
            or n_chains % superchains):
        raise ValueError(f"superchains must be an integer >= 2 dividing n_chains = "
                         f"{n_chains}, or None, got {superchains!r}")
    return int(superchains)


def _polytope(net, lam, thin_tol) -> TensionPolytope:
    if isinstance(net, TensionPolytope):
        return net
    if lam is None:
        raise ValueError("lam is required with a network")
    return tension_polytope(net, lam, thin_tol=thin_tol)


# --------------------------------------------------------------------------- one number


def max_entropy_slack(
    net: ContactNetwork | TensionPolytope, lam: float | None = None,
    target_rel_mcse: float | None = 1e-3, max_seconds: float = 120.0, n_chains: int = 4,
    seed: Any = None, *, max_draws: int | None = None, check_every: float = 2.0,
    min_draws: int = 100, warmup_fraction: float = 0.2, rhat_tol: float = 1.01,
    min_ess: float = 400.0, confirm_fraction: float | None = 0.5, progress: bool = False,
    augment: dict[str, Any] | Literal["auto"] | None = None, clock: Literal["wall", "cpu"] = "wall",
    **options,
) -> MaxEntropyResult:
    """``N<S>/<T>`` under the uniform law on ``cone ∩ {<T> = 1}``, with honest MC errors.

    A :class:`MaxEntropySampler` (keeping no transfer variables) run until ``rhat <
    rhat_tol`` (the nested R-hat with ``superchains``), ``ess >= min_ess`` and the
    relative MCSE is at most ``target_rel_mcse``, or until ``max_seconds`` of sampling
    or ``max_draws`` draws per chain.

    Parameters
    ----------
    net, lam, n_chains, seed
        As for :class:`MaxEntropySampler`.
    target_rel_mcse : float or None, default 1e-3
        Stop when ``mcse <= target_rel_mcse * |value|`` (with the R-hat and ESS
        conditions); None runs to ``max_draws`` or ``max_seconds``.
    max_seconds : float, default 120
        Wall budget for sampling (setup not included).
    max_draws : int, optional
        Draws per chain at most; with ``target_rel_mcse=None`` the run is then
        deterministic given the seed (bit for bit, whatever ``check_every``).
    check_every, min_draws, warmup_fraction, rhat_tol, min_ess, confirm_fraction, progress
        As for :meth:`MaxEntropySampler.run` (a first passing check is confirmed by a
        second after ``confirm_fraction`` more draws before the run stops).
    augment : dict or 'auto', optional
        Dense steps along a pilot's principal axes: the keyword arguments of
        :meth:`MaxEntropySampler.augment` (``k``, ``pilot``, optional ``n_dense``,
        ``refresh`` and ``min_fraction``), e.g. ``{"k": 8, "pilot": 500}``; the pilot
        counts as setup, not against ``max_seconds``. For yarns near the threshold,
        where it pays (``docs/explanation/sampling.md``). ``'auto'``:
        :data:`AUTO_AUGMENT` where the chains move along cycles of a move set (yarns),
        so that the axes are added only where the pilot finds the polytope long in a
        few directions; nothing elsewhere (self-coupled fibres). Default: none.
    clock : {'wall', 'cpu'}
        What ``max_seconds`` counts (:meth:`MaxEntropySampler.run`).
    **options
        ``superchains`` (the many-chain mode), ``kernel``, ``block``, ``moves``, ``thin``,
        ``starts``, ``spread``, ``lp_starts_max``, ``greedy_sweeps``, ``workers``, ``path``,
        ``thin_tol`` of :class:`MaxEntropySampler`.

    Returns
    -------
    MaxEntropyResult

    Examples
    --------
    More in :doc:`/tutorials/03_max_entropy`.

    >>> from ensembles import max_entropy_slack
    >>> from polycone import self_coupled_fiber, threshold
    >>> net = self_coupled_fiber(100, seed=1)
    >>> res = max_entropy_slack(net, 2 * threshold(net).lam, target_rel_mcse=0.01,
    ...                         max_seconds=10, seed=0)
    >>> res.converged, bool(res.rhat < 1.01), bool(res.mcse <= 0.01 * res.value)
    (True, True, True)
    """
    t0 = time.perf_counter()
    s = MaxEntropySampler(net, lam, n_chains, seed, keep_every=0, **options)
    if isinstance(augment, str) and augment == "auto":
        augment = AUTO_AUGMENT if isinstance(s.kernel, GibbsKernel) and s.moves else None
    if augment is not None:
        if not isinstance(augment, dict) or not {"k", "pilot"} <= set(augment) or not set(
                augment) <= {"k", "pilot", "n_dense", "refresh", "min_fraction"}:
            raise ValueError("augment must be 'auto', None or a dict with 'k' and 'pilot' "
                             "(and optionally 'n_dense', 'refresh', 'min_fraction'), "
                             f"got {augment!r}")
        s.augment(**augment)
    ok = s.run(max_seconds, max_draws, target_rel_mcse, check_every=check_every,
               min_draws=min_draws, warmup_fraction=warmup_fraction, rhat_tol=rhat_tol,
               min_ess=min_ess, confirm_fraction=confirm_fraction, progress=progress,
               clock=clock)
    return s.result(warmup_fraction, ok, seconds_total=time.perf_counter() - t0)
