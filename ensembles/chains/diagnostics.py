"""Monte Carlo error of chain averages: effective sample size, MCSE, split and nested R-hat.

The estimators follow Vehtari, Gelman, Simpson, Carpenter and Bürkner (2021),
"Rank-normalization, folding, and localization: an improved R-hat for assessing
convergence of MCMC", Bayesian Analysis 16, 667. Autocorrelations come from FFT
autocovariances and are truncated with Geyer's initial monotone sequence, as in
Stan and ArviZ. Only numpy and scipy are needed (no numba), so that the module
stays cheap to import.

All functions take the draws of one scalar quantity as an array of shape
``(n_chains, n_draws)``. :func:`nested_rhat` is the nested R-hat of Margossian,
Hoffman, Sountsov, Riou-Durand, Vehtari and Gelman (2024), "Nested R-hat: assessing
the convergence of Markov chain Monte Carlo when running many short chains", Bayesian
Analysis, for many short chains grouped in superchains that share their start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtri
from scipy.stats import rankdata

__all__ = [
    "ChainSummary",
    "autocovariance",
    "ess_bulk",
    "ess_mean",
    "mcse_mean",
    "nested_rhat",
    "rank_normalize",
    "split_chains",
    "split_rhat",
    "stuck_chains",
    "summarize",
]

_MIN_DRAWS = 4  # each half of a split chain needs at least two draws for a variance


@dataclass(frozen=True)
class ChainSummary:
    """Estimate of a chain average with its Monte Carlo error.

    Attributes
    ----------
    mean : float
        Average over all chains and draws.
    mcse : float
        Monte Carlo standard error of ``mean``: ``sd / sqrt(ess_mean)``.
    ess : float
        Bulk effective sample size (rank-normalized split chains).
    rhat : float
        Rank-normalized split R-hat (max of bulk and folded); NaN when failed.
    n_chains, n_draws : int
        Shape of the input.
    sd : float
        Standard deviation of all draws pooled.
    ess_mean : float
        Effective sample size of the mean (split chains, no rank normalization).
    failed : bool
        True when some chain never moves; then ``ess = ess_mean = 0`` and
        ``mcse``, ``rhat`` are NaN, because nothing can be said about the error.
    note : str
        Why the summary failed, empty otherwise.
    rhat_nested : float
        Nested R-hat (:func:`nested_rhat`) when the chains were summarized in
        superchains, NaN otherwise (and when failed).

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import summarize
    >>> x = np.random.default_rng(0).normal(loc=3.0, size=(4, 1000))
    >>> s = summarize(x)
    >>> round(s.mean, 1), round(s.sd, 1), s.failed
    (3.0, 1.0, False)
    >>> bool(abs(s.mcse - 1 / np.sqrt(4000)) < 0.003)  # sd / sqrt(ESS)
    True
    """

    mean: float
    mcse: float
    ess: float
    rhat: float
    n_chains: int
    n_draws: int
    sd: float = float("nan")
    ess_mean: float = float("nan")
    failed: bool = False
    note: str = ""
    rhat_nested: float = float("nan")


def _as_chains(x: np.ndarray, name: str = "x") -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2:
        raise ValueError(f"{name} must have shape (n_chains, n_draws), got {a.shape}")
    if a.shape[0] < 1 or a.shape[1] < _MIN_DRAWS:
        raise ValueError(f"{name} needs at least 1 chain and {_MIN_DRAWS} draws, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} has non-finite entries")
    return a


def autocovariance(x: np.ndarray) -> np.ndarray:
    """Biased autocovariance of each chain along the last axis, by FFT.

    Parameters
    ----------
    x : ndarray, shape (..., n)

    Returns
    -------
    ndarray, shape (..., n)
        ``acov[..., t] = sum_s (x_s - m)(x_{s+t} - m) / n``.
    """
    a = np.asarray(x, dtype=float)
    n = a.shape[-1]
    centred = a - a.mean(axis=-1, keepdims=True)
    # zero padding to >= 2n avoids the circular wrap-around of the FFT
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    f = np.fft.rfft(centred, n=nfft, axis=-1)
    return np.fft.irfft(f * np.conj(f), n=nfft, axis=-1)[..., :n] / n


def split_chains(x: np.ndarray) -> np.ndarray:
    """Split each chain into two halves, dropping the middle draw when odd.

    Returns
    -------
    ndarray, shape (2 n_chains, n_draws // 2)
    """
    a = _as_chains(x)
    half = a.shape[1] // 2
    return np.concatenate([a[:, :half], a[:, a.shape[1] - half :]], axis=0)


def rank_normalize(x: np.ndarray) -> np.ndarray:
    """Normal scores of the pooled ranks, ``Phi^-1((r - 3/8) / (S + 1/4))``.

    Ties get their average rank, so a constant array maps to zeros.
    """
    a = np.asarray(x, dtype=float)
    ranks = rankdata(a, method="average", axis=None).reshape(a.shape)
    return ndtri((ranks - 0.375) / (a.size + 0.25))


def stuck_chains(x: np.ndarray, *, stuck_rtol: float = 1e-12) -> np.ndarray:
    """Indices of chains that never move.

    Parameters
    ----------
    x : ndarray, shape (n_chains, n_draws)
    stuck_rtol : float, default 1e-12
        A chain is stuck when its range is at most ``stuck_rtol`` times its
        largest absolute value (exactly constant when that is zero).
    """
    a = _as_chains(x)
    spread = np.ptp(a, axis=1)
    return np.flatnonzero(spread <= stuck_rtol * np.max(np.abs(a), axis=1))


def _ess_raw(chains: np.ndarray) -> float:
    """ESS of already prepared (split and possibly normalized) chains."""
    m, n = chains.shape
    acov = autocovariance(chains)
    mean_var = acov[:, 0].mean() * n / (n - 1.0)  # mean within-chain variance W
    var_plus = mean_var * (n - 1.0) / n
    if m > 1:
        var_plus += np.var(chains.mean(axis=1), ddof=1)
    if not var_plus > 0.0:
        return 0.0
    rho = 1.0 - (mean_var - acov.mean(axis=0)) / var_plus
    rho[0] = 1.0
    # Geyer's initial positive sequence: sum pairs Gamma_k = rho_2k + rho_2k+1 while positive,
    # over pairs 0..K with K as in Stan and ArviZ (lags below n - 1); when all are positive
    # the last one, K, is the first "dropped" pair
    n_last = max(0, (n - 3) // 2)
    gamma = rho[: 2 * n_last + 2 : 2] + rho[1 : 2 * n_last + 2 : 2]
    negative = np.flatnonzero(gamma <= 0.0)
    k_max = int(negative[0]) if negative.size else n_last
    gamma = gamma[:k_max]
    # Geyer's initial monotone sequence: Gamma_k non-increasing
    gamma = np.minimum.accumulate(gamma)
    tau = -1.0 + 2.0 * gamma.sum()
    if rho[2 * k_max] > 0.0:
        # Stan's improved estimate: half of the first dropped pair lowers the
        # variance of tau for antithetic chains
        tau += rho[2 * k_max]
    # an antithetic chain can give tau < 1; the floor caps ESS at N log10 N as in Stan
    total = m * n
    tau = max(tau, 1.0 / np.log10(total))
    return float(total / tau)


def ess_bulk(x: np.ndarray) -> float:
    """Bulk effective sample size: ESS of the rank-normalized split chains.

    Parameters
    ----------
    x : ndarray, shape (n_chains, n_draws)

    Returns
    -------
    float
        0.0 when the pooled draws have no variance.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import ess_bulk
    >>> x = np.random.default_rng(0).normal(size=(4, 1000))  # independent draws: ESS ~ 4000
    >>> bool(3000 < ess_bulk(x) < 5000)
    True
    """
    s = split_chains(x)
    if np.ptp(s) == 0.0:
        return 0.0
    return _ess_raw(rank_normalize(s))


def ess_mean(x: np.ndarray) -> float:
    """Effective sample size for the mean: ESS of the split chains as they are.

    Examples
    --------
    An AR(1) chain ``x_t = phi x_(t-1) + noise`` has ``ESS = n (1 - phi) / (1 + phi)``,
    a third of its draws for ``phi = 1/2``:

    >>> import numpy as np
    >>> from ensembles import ess_mean
    >>> rng = np.random.default_rng(0)
    >>> x = np.zeros((4, 20000))
    >>> for t in range(1, 20000):
    ...     x[:, t] = 0.5 * x[:, t - 1] + rng.normal(size=4)
    >>> round(ess_mean(x) / x.size, 2)
    0.32
    """
    return _ess_raw(split_chains(x))


def _rhat_raw(chains: np.ndarray) -> float:
    m, n = chains.shape
    w = np.var(chains, axis=1, ddof=1).mean()
    b_over_n = np.var(chains.mean(axis=1), ddof=1)
    if not w > 0.0:
        return float("nan")
    return float(np.sqrt(((n - 1.0) / n * w + b_over_n) / w))


def split_rhat(x: np.ndarray) -> float:
    """Rank-normalized split R-hat, the maximum of the bulk and folded versions.

    Parameters
    ----------
    x : ndarray, shape (n_chains, n_draws)

    Returns
    -------
    float
        NaN when the draws have no within-chain variance.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import split_rhat
    >>> x = np.random.default_rng(0).normal(size=(4, 1000))
    >>> bool(split_rhat(x) < 1.01), bool(split_rhat(x + np.arange(4)[:, None]) > 1.5)
    (True, True)
    """
    s = split_chains(x)
    bulk = _rhat_raw(rank_normalize(s))
    # folding about the median detects chains that differ in scale, not location
    folded = _rhat_raw(rank_normalize(np.abs(s - np.median(s))))
    return float(max(bulk, folded))


def nested_rhat(x: np.ndarray, n_superchains: int) -> float:
    """Nested R-hat of chains grouped in superchains (Margossian et al. 2024).

    Chain ``k`` belongs to superchain ``k // M``, ``M = n_chains / n_superchains``
    (the chains of a superchain start from the same point). With ``x̄_k`` the mean of
    superchain ``k`` over its chains and draws, ``B_nu`` the variance (``ddof=1``) of the
    ``x̄_k`` over superchains, and in each superchain ``W_k`` the mean within-chain
    variance (``ddof=1``; 0 for one draw per chain) and ``B_k`` the variance (``ddof=1``)
    of its chain means (0 for ``M = 1``), ``W_nu = mean_k (W_k + B_k)`` and

        ``nR-hat = sqrt(1 + B_nu / W_nu)``.

    For short chains the between-chain variance inside a superchain stands in for the
    within-chain variance that a chain too short to mix cannot show. The draws are used
    as they are (no splitting, no rank normalization, as in the paper). With ``M = 1``
    and ``n`` draws per chain it is the classic (unsplit) R-hat up to its ``(n - 1) / n``
    factor, ``nR-hat^2 = R-hat^2 + 1 / n``, so that it is at least 1.

    Parameters
    ----------
    x : ndarray, shape (n_chains, n_draws)
        ``n_draws >= 1``.
    n_superchains : int
        ``K >= 2``, dividing ``n_chains``.

    Returns
    -------
    float
        NaN when ``W_nu`` is 0 (no variance within superchains).

    Examples
    --------
    Eight chains in four superchains: near 1 when the superchains agree, large when one
    is stuck elsewhere:

    >>> import numpy as np
    >>> from ensembles import nested_rhat
    >>> x = np.random.default_rng(0).normal(size=(8, 500))
    >>> round(nested_rhat(x, n_superchains=4), 2)
    1.0
    >>> x[:2] += 3.0  # superchain 0 sits elsewhere
    >>> bool(nested_rhat(x, n_superchains=4) > 1.5)
    True
    """
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] < 1:
        raise ValueError(f"x must have shape (n_chains, n_draws >= 1), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("x has non-finite entries")
    k = int(n_superchains)
    if k != n_superchains or k < 2 or a.shape[0] % k:
        raise ValueError(f"n_superchains must be an integer >= 2 dividing n_chains = "
                         f"{a.shape[0]}, got {n_superchains!r}")
    m, n = a.shape[0] // k, a.shape[1]
    a = a.reshape(k, m, n)
    chain_mean = a.mean(axis=2)  # (K, M)
    b_nu = np.var(chain_mean.mean(axis=1), ddof=1)
    w_k = np.var(a, axis=2, ddof=1).mean(axis=1) if n > 1 else np.zeros(k)
    b_k = np.var(chain_mean, axis=1, ddof=1) if m > 1 else np.zeros(k)
    w_nu = float(np.mean(w_k + b_k))
    if not w_nu > 0.0:
        return float("nan")
    return float(np.sqrt(1.0 + b_nu / w_nu))


def mcse_mean(x: np.ndarray) -> float:
    """Monte Carlo standard error of the mean, ``sd / sqrt(ess_mean)``.

    Examples
    --------
    >>> import numpy as np
    >>> from ensembles import mcse_mean
    >>> x = np.random.default_rng(0).normal(size=(4, 1000))  # sd 1, 4000 draws: ~ 1/63
    >>> bool(0.013 < mcse_mean(x) < 0.019)
    True
    """
    a = _as_chains(x)
    ess = ess_mean(a)
    return float(np.std(a, ddof=1) / np.sqrt(ess)) if ess > 0 else float("nan")


def summarize(x: np.ndarray, *, stuck_rtol: float = 1e-12,
              n_superchains: int | None = None) -> ChainSummary:
    """Mean, MCSE, bulk ESS and R-hat of a scalar from ``(n_chains, n_draws)`` draws.

    Parameters
    ----------
    x : ndarray, shape (n_chains, n_draws)
        A 1-D array is one chain.
    stuck_rtol : float, default 1e-12
        See `stuck_chains`; a stuck chain makes the summary fail.
    n_superchains : int, optional
        Also the nested R-hat of the chains in this many superchains (`nested_rhat`).

    Returns
    -------
    ChainSummary

    Examples
    --------
    More in :doc:`/tutorials/03_max_entropy`.

    >>> import numpy as np
    >>> from ensembles import summarize
    >>> x = np.random.default_rng(0).normal(size=(4, 1000))  # 4 independent chains
    >>> s = summarize(x)
    >>> s.n_chains, s.n_draws, bool(abs(s.rhat - 1) < 0.01), bool(3000 < s.ess < 5000)
    (4, 1000, True, True)
    """
    a = _as_chains(x)
    m, n = a.shape
    mean = float(a.mean())
    sd = float(np.std(a, ddof=1))
    stuck = stuck_chains(a, stuck_rtol=stuck_rtol)
    if stuck.size:
        # a stuck chain means the sampler is broken there; its "ESS" would be
        # meaningless (and, from the variance floor, possibly huge)
        note = f"chains {stuck.tolist()} never move"
        nan = float("nan")
        return ChainSummary(mean, nan, 0.0, nan, m, n, sd, 0.0, True, note)
    ess_m = ess_mean(a)
    mcse = sd / np.sqrt(ess_m) if ess_m > 0 else float("nan")
    return ChainSummary(
        mean=mean,
        mcse=float(mcse),
        ess=ess_bulk(a),
        rhat=split_rhat(a),
        n_chains=m,
        n_draws=n,
        sd=sd,
        ess_mean=ess_m,
        rhat_nested=(float("nan") if n_superchains is None
                     else nested_rhat(a, n_superchains)),
    )
