"""Builders of contact networks (docs/model.md, section 5): ``splice`` (the two-rope
toy), ``yarn`` (the abstract yarn of rows of fibres, fibre-length laws and blends),
``self_coupled_fiber``, and the laws they draw from (``draw_xi``, ``FiberType``,
``length_pmf``, ``draw_lengths``). Every builder checks its parameters and names the
bad one in a :class:`NetworkError`."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np

from .networks import (
    _XI_TEXT,
    _XI_WHY,
    MAX_ELEMENTS,
    SIGMA_RANGE,
    XI_DISTRIBUTIONS,
    XI_RANGE,
    YARN_VARIANTS,
    ContactNetwork,
    NetworkError,
)
from .seeds import as_generator

__all__ = ["CV_RANGE", "LENGTH_LAWS", "FiberType", "draw_lengths", "draw_xi", "length_pmf",
           "self_coupled_fiber", "splice", "yarn"]


def _check_int(name: str, value: Any, minimum: int, maximum: int | None = None) -> int:
    rng = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
    ok = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
    if ok:
        f = float(value) if not isinstance(value, numbers.Integral) else 0.0
        ok = math.isfinite(f) and f.is_integer()
    if not ok or int(value) < minimum or (maximum is not None and int(value) > maximum):
        raise NetworkError(f"{name} must be an integer {rng}, got {value!r}")
    return int(value)


def _check_real(name: str, value: Any, lo: float, hi: float = math.inf, *,
                open_lo: bool = False) -> float:
    """A finite real ``value`` in ``[lo, hi]`` (``(lo, hi]`` with ``open_lo``)."""
    close = "]" if hi < math.inf else ")"
    need = f"a finite number in {'(' if open_lo else '['}{lo:g}, {hi:g}{close}"
    if not isinstance(value, numbers.Real) or isinstance(value, (bool, np.bool_)):
        raise NetworkError(f"{name} must be {need}, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and (v > lo if open_lo else v >= lo) and v <= hi):
        raise NetworkError(f"{name} must be {need}, got {value!r}")
    return v


def _check_choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise NetworkError(f"{name} must be one of {choices}, got {value!r}")
    return value


def _check_bool(name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise NetworkError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def _check_size(builder: str, n_elements: int) -> None:
    """Refuse a network of more than ``MAX_ELEMENTS`` tension elements before building."""
    if n_elements > MAX_ELEMENTS:
        raise NetworkError(
            f"{builder} would have {n_elements:.3g} tension elements; the limit is "
            f"MAX_ELEMENTS = {MAX_ELEMENTS:.0e} (building takes about 90 bytes per element)"
        )


def _check_sigma(sigma: float, distribution: str) -> float:
    _check_choice("distribution", distribution, XI_DISTRIBUTIONS)
    sigma = _check_real("sigma", sigma, 0.0)
    lo, hi = SIGMA_RANGE
    if distribution != "uniform" and sigma != 0 and not lo <= sigma <= hi:
        raise NetworkError(f"sigma = {sigma!r} is out of range for the {distribution} "
                           f"distribution: need sigma = 0 or {lo:g} <= sigma <= {hi:g} (its "
                           "shape 1/sigma^2 must stay a finite, non-zero float)")
    if distribution == "uniform" and sigma > 1 / math.sqrt(3):
        raise NetworkError(
            f"sigma = {sigma} is out of range for the uniform distribution: "
            f"need 0 <= sigma <= 1/sqrt(3) = {1 / math.sqrt(3):.6f} (xi must stay >= 0)"
        )
    return sigma


def _check_drawn(xi: np.ndarray, sigma: float, distribution: str) -> np.ndarray:
    """Refuse draws outside ``XI_RANGE``, naming the law that made them."""
    lo, hi = XI_RANGE
    bad = ~((xi >= lo) & (xi <= hi))
    if np.any(bad):
        c = int(np.flatnonzero(bad)[0])
        raise NetworkError(
            f"sigma = {sigma} with distribution {distribution!r} drew xi = {xi[c]:.3g} for "
            f"contact {c} ({int(bad.sum())} of {xi.size} draws), outside the accepted range "
            f"XI_RANGE = {_XI_TEXT}: {_XI_WHY}; use a smaller sigma (or 'lognormal', "
            "whose lower tail is thinner)"
        )
    return xi


def draw_xi(
    rng: np.random.Generator, n: int, *, sigma: float = 0.0, distribution: str = "uniform"
) -> np.ndarray:
    """Draw ``n`` transfer coefficients with mean 1 and relative width ``sigma``.

    ``uniform``: on ``[1 - sqrt(3) sigma, 1 + sqrt(3) sigma]`` (needs sigma <= 1/sqrt(3));
    ``gamma``: shape ``1/sigma^2``, scale ``sigma^2``; ``lognormal``: ``exp(mu + s Z)`` with
    ``s^2 = log(1 + sigma^2)``, ``mu = -s^2/2``. ``sigma = 0`` gives all ones.
    A uniform draw exactly at 0 (sigma = 1/sqrt(3)) is redrawn, since xi must be > 0.

    Examples
    --------
    >>> import numpy as np
    >>> from polycone import draw_xi
    >>> xi = draw_xi(np.random.default_rng(0), 1000, sigma=0.3, distribution="gamma")
    >>> xi.shape, bool(abs(xi.mean() - 1) < 0.05), bool(xi.min() > 0)
    ((1000,), True, True)
    """
    sigma = _check_sigma(sigma, distribution)
    n = _check_int("n", n, 0, MAX_ELEMENTS)
    if not isinstance(rng, np.random.Generator):
        raise NetworkError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if sigma == 0:
        return np.ones(n)
    if distribution == "uniform":
        half = math.sqrt(3) * sigma
        xi = rng.uniform(1 - half, 1 + half, n)
        while np.any(xi <= 0):  # only possible at the upper limit of sigma
            bad = xi <= 0
            xi[bad] = rng.uniform(1 - half, 1 + half, int(bad.sum()))
        return xi
    if distribution == "gamma":
        return rng.gamma(1 / sigma**2, sigma**2, n)
    s2 = math.log1p(sigma**2)
    return rng.lognormal(-s2 / 2, math.sqrt(s2), n)


def splice(xi1: float, xi2: float) -> ContactNetwork:
    """The splice toy of paper eq. (1): two fibers, two contacts, loaded rope ends.

    Fiber 0 carries ``T0`` (loaded start), ``T1``, then a free end; fiber 1 starts
    free and carries ``T2``, ``T3`` (loaded end). Contact 1 (coefficient ``lam*xi1``)
    is over-wrapped by fiber 0, contact 2 (``lam*xi2``) by fiber 1. It locks at
    ``lam`` solving ``lam (xi1 + xi2) + 1.5 lam^2 xi1 xi2 = 2``.

    Examples
    --------
    >>> from polycone import splice, threshold
    >>> net = splice(1.0, 1.0)
    >>> net.n_fibers, net.n_contacts, net.n_elements
    (2, 2, 6)
    >>> round(threshold(net).lam, 12)  # 2 lam + 1.5 lam^2 = 2
    0.666666666667
    """
    xi1 = _check_real("xi1", xi1, *XI_RANGE)  # the message names the range and the value
    xi2 = _check_real("xi2", xi2, *XI_RANGE)
    return ContactNetwork(
        N=[2, 2], free_start=[False, True], free_end=[True, False],
        fiber_a=[0, 0], k_a=[1, 2], fiber_b=[1, 1], k_b=[1, 2], over_a=[True, False],
        xi=[float(xi1), float(xi2)], meta={"builder": "splice", "xi1": xi1, "xi2": xi2},
    )


def _rng(seed: Any) -> np.random.Generator:
    """The builders' stream, by the package's seed rule (:mod:`polycone.seeds`)."""
    try:
        return as_generator(seed)
    except ValueError as exc:
        raise NetworkError(str(exc)) from None


def _seed_label(seed: Any) -> Any:
    if isinstance(seed, np.random.SeedSequence):
        return f"SeedSequence({seed.entropy}, spawn_key={seed.spawn_key})"
    return seed if isinstance(seed, (int, np.integer, type(None))) else repr(seed)


LENGTH_LAWS = ("fixed", "lognormal", "gamma")
#: A length law's coefficient of variation: 0, or in this range (below it the gamma
#: law's shape ``1/cv^2`` overflows; above it the law is all tail)
CV_RANGE = (1e-6, 100.0)
#: The longest length :func:`length_pmf` tabulates (its upper tail cut at 1e-13 must end
#: below it: a blend's exact mean length needs the whole table)
MAX_PMF_SUPPORT = 10**7


@dataclass(frozen=True)
class FiberType:
    """One fibre type of a yarn: its length law and its friction scale.

    Parameters
    ----------
    N : int
        Mean length, in contacts (>= 2).
    length : str
        Length law: ``'fixed'`` (every fibre ``N``), ``'lognormal'`` or ``'gamma'``
        (mean ``N``, coefficient of variation ``cv``); each draw is rounded to whole
        contacts, ``max(2, floor(x + 1/2))`` (:func:`draw_lengths`).
    cv : float
        Coefficient of variation (std/mean) of the continuous law, >= 0 (0 for ``fixed``).
    xi_scale : float
        Multiplies the friction factor ``xi`` of this type's contacts (> 0); a contact
        between types ``s`` and ``t`` gets ``xi * sqrt(xi_scale_s * xi_scale_t)``.

    Examples
    --------
    A blend of short fixed-length fibres with long gamma-distributed ones (more in
    :doc:`/howto/blends_failure`):

    >>> from polycone import FiberType, yarn
    >>> long = FiberType(32, length="gamma", cv=0.5, xi_scale=2.0)
    >>> round(long.mean_length(), 3)  # exact mean of the rounded lengths
    32.0
    >>> net = yarn(16, 6, 2, seed=1, blend=long, phi=0.5)
    >>> net.N.tolist()  # contacts per fibre: 16 each, and the long type's lengths
    [16, 16, 16, 16, 30, 2, 16, 16, 29, 3, 16, 16]
    """

    N: int
    length: str = "fixed"
    cv: float = 0.0
    xi_scale: float = 1.0

    def checked(self, name: str) -> FiberType:
        """A copy with validated fields; ``NetworkError`` names ``name.field`` and its range."""
        N = _check_int(f"{name}.N" if name else "N", self.N, 2)
        _check_choice(_field(name, "length"), self.length, LENGTH_LAWS)
        cv = self.cv
        if not (isinstance(cv, numbers.Real) and not isinstance(cv, (bool, np.bool_))
                and math.isfinite(float(cv)) and (float(cv) == 0 or CV_RANGE[0] <= float(cv)
                                                  <= CV_RANGE[1])):
            raise NetworkError(f"{_field(name, 'cv')} must be a finite number >= 0: 0 or in "
                               f"[{CV_RANGE[0]:g}, {CV_RANGE[1]:g}], got {self.cv!r}")
        cv = float(cv)
        if self.length == "fixed" and cv != 0:
            raise NetworkError(f"{_field(name, 'cv')} must be 0 for fixed lengths, got {cv!r} "
                               "(use length='lognormal' or 'gamma')")
        xs = self.xi_scale
        lo, hi = XI_RANGE
        if not (isinstance(xs, numbers.Real) and not isinstance(xs, (bool, np.bool_))
                and lo <= float(xs) <= hi):
            raise NetworkError(f"{_field(name, 'xi_scale')} must be finite and > 0, in "
                               f"XI_RANGE = {_XI_TEXT}, got {self.xi_scale!r}")
        xs = float(xs)
        return FiberType(N, self.length, cv, xs)

    def mean_length(self) -> float:
        """Exact mean of the rounded length ``max(2, floor(x + 1/2))`` (see :func:`length_pmf`)."""
        k, p = length_pmf(self)
        return float(k @ p)


def _field(name: str, f: str) -> str:
    return f"{name}.{f}" if name else f


def _continuous_law(t: FiberType):
    import scipy.stats as st  # deferred: scipy.stats is slow to import

    if t.length == "lognormal":
        s2 = math.log1p(t.cv**2)
        return st.lognorm(s=math.sqrt(s2), scale=t.N * math.exp(-s2 / 2))
    return st.gamma(a=1 / t.cv**2, scale=t.N * t.cv**2)


def length_pmf(t: FiberType, tail: float = 1e-13) -> tuple[np.ndarray, np.ndarray]:
    """Lengths ``k`` and probabilities ``P(max(2, floor(x + 1/2)) = k)`` of a fibre type.

    ``x`` follows the continuous law (lognormal: ``exp(mu + s Z)``, ``s^2 = log(1 + cv^2)``,
    ``mu = log N - s^2/2``; gamma: shape ``1/cv^2``, scale ``N cv^2``), so ``E x = N`` and
    ``std x = cv N``; rounding and the floor at 2 shift the moments slightly, which this
    exact law accounts for. Support cut where the upper tail is below ``tail``.

    Examples
    --------
    >>> from polycone import FiberType, length_pmf
    >>> k, p = length_pmf(FiberType(16, length="lognormal", cv=0.5))
    >>> int(k[0]), round(float(p.sum()), 12), round(float(k @ p), 3)  # mean N = 16
    (2, 1.0, 16.0)
    """
    if t.length == "fixed" or t.cv == 0:
        return np.array([float(t.N)]), np.array([1.0])
    law = _continuous_law(t)
    top = law.isf(tail)
    if not top <= MAX_PMF_SUPPORT:
        raise NetworkError(
            f"the {t.length} length law with N = {t.N}, cv = {t.cv} reaches lengths of "
            f"{top:.3g} contacts at tail {tail:g}; its exact law is tabulated only up to "
            f"{MAX_PMF_SUPPORT:.0e} (lower cv or N)")
    kmax = max(3, int(math.ceil(top)) + 1)
    k = np.arange(2, kmax + 1, dtype=float)
    cdf = law.cdf(k + 0.5)
    cdf[-1] = 1.0
    p = np.diff(np.concatenate([[0.0], cdf]))
    return k, p


def draw_lengths(rng: np.random.Generator, t: FiberType, n: int) -> np.ndarray:
    """``n`` fibre lengths of type ``t``: ``max(2, floor(x + 1/2))`` of draws ``x`` with
    mean ``t.N`` and coefficient of variation ``t.cv`` (see :func:`length_pmf`).

    Examples
    --------
    >>> import numpy as np
    >>> from polycone import FiberType, draw_lengths
    >>> rng = np.random.default_rng(0)
    >>> k = draw_lengths(rng, FiberType(16, length="gamma", cv=0.5), n=10000)
    >>> int(k.min()), round(float(k.mean()), 1), round(float(k.std() / k.mean()), 2)
    (2, 16.1, 0.5)
    """
    if t.length == "fixed" or t.cv == 0:
        return np.full(n, t.N, dtype=np.int64)
    if t.length == "gamma":
        x = rng.gamma(1 / t.cv**2, t.N * t.cv**2, n)
    else:
        s2 = math.log1p(t.cv**2)
        x = rng.lognormal(math.log(t.N) - s2 / 2, math.sqrt(s2), n)
    return np.maximum(2, np.floor(x + 0.5)).astype(np.int64)


def _lay_row(rng: np.random.Generator, types: tuple[FiberType, ...], q: float,
             L: int) -> tuple[list[int], list[int]]:
    """Lengths and types of one row: fibres laid end to end until ``L`` is filled; the
    last is cut to the remaining columns, or, if fewer than 2 remain, the single column
    left goes to the fibre before it (every fibre keeps >= 2 contacts)."""
    lengths: list[int] = []
    kinds: list[int] = []
    filled = 0
    while filled < L:
        kind = int(q > 0 and rng.random() < q)
        n = int(draw_lengths(rng, types[kind], 1)[0])
        rest = L - filled
        if n >= rest or rest - n == 1:
            # the row's last fibre: cut to what remains (rest - n == 1 would leave a
            # 1-contact stub, so that column is kept by this fibre instead)
            n = rest
        lengths.append(n)
        kinds.append(kind)
        filled += n
    return lengths, kinds


def yarn(
    N: int,
    m: int,
    r: int,
    *, sigma: float = 0.0,
    variant: str = "baseline",
    symmetrized: bool = False,
    distribution: str = "uniform",
    seed: Any = None,
    length: str = "fixed",
    cv: float = 0.0,
    xi_scale: float = 1.0,
    blend: FiberType | None = None,
    phi: float = 0.0,
) -> ContactNetwork:
    """The abstract yarn model of paper Fig. 3 (docs/model.md, sec. 5), with length laws, blends.

    ``m`` rows (even) periodic along the yarn, each spanning ``L = r N`` contact columns.
    Each column pairs its ``m`` rows into ``m/2`` contacts: a fresh random perfect
    matching (``variant='baseline'``) or the fixed brick pattern (``'uniform'``: even
    columns pair (0,1),(2,3)..., odd columns (1,2),...,(m-1,0)). Each contact has a
    fair-coin over-wrap direction and an i.i.d. ``xi`` from ``draw_xi(sigma,
    distribution)``. All fibre ends are free.

    Equal fibres (the defaults): row ``i`` holds ``r`` fibres of ``N`` contacts with a
    random offset ``o_i`` in ``0..N-1``; fibre ``j`` of row ``i`` (fibre ``i*r + j``) has
    contact ``k`` in column ``(o_i + j N + k - 1) mod L``, as in docs/model.md (section 5).
    The offsets are kept in ``meta["row_offsets"]`` (row by row); they are drawn first,
    so one seed gives nearly the same ``o_i / N`` at every N.

    Length laws and blends (``length``/``cv`` other than fixed, or a ``blend``): the
    first type is ``FiberType(N, length, cv, xi_scale)``, the second ``blend``, and
    ``phi`` in [0, 1] is the blend's *length (mass) fraction*: each fibre laid is of
    the second type with probability ``q = (phi/n2) / (phi/n2 + (1-phi)/n1)``, ``n_t``
    the exact mean rounded length of type ``t`` (:meth:`FiberType.mean_length`), and
    its length is drawn from its type's law (:func:`draw_lengths`). Row ``i`` starts at
    a random column ``o_i`` in ``0..L-1``; fibres are laid end to end from there, each
    starting in the column after the previous one ends (mod ``L``), until the row's
    ``L`` columns are filled. **Row cut:** the last fibre of a row is cut where the row
    closes on its start, keeping the ``R = L - (sum of the others)`` contacts that fit
    (its cut end is free, as every end); if a fibre would leave exactly one column
    unfilled, it takes that column too, so every fibre has at least 2 contacts. So all
    fibres but the last of each row follow the law exactly; the last is the law
    truncated at the remaining room. With fixed lengths and ``L = r N`` no fibre is cut
    and the model is the one above (drawn with another random stream). Fibres are
    numbered row by row, in the order laid; the contact ``xi`` is multiplied by
    ``sqrt(s_a s_b)``, the geometric mean of the two fibres' ``xi_scale``.

    Raises
    ------
    NetworkError
        A parameter out of range, naming it and the range: ``cv < 0`` (or ``> 0`` for
        fixed lengths), ``phi`` outside [0, 1] (or ``> 0`` without a ``blend``), a type's
        mean length longer than a row (``N_t > L = r N``), bad ``N, m, r, sigma``.

    Examples
    --------
    More in :doc:`/tutorials/01_first_threshold` and :doc:`/model` (section 5).

    >>> from polycone import yarn
    >>> net = yarn(32, 6, 2, seed=1)  # 12 fibres of N = 32 contact positions
    >>> net.n_fibers, net.n_contacts, net.n_elements, net.N_mean
    (12, 192, 396, 32.0)
    >>> yarn(32, 6, 2, seed=1).identity() == net.identity()  # a seed fixes the sample
    True
    """
    N = _check_int("N", N, 2)
    m = _check_int("m", m, 2)
    r = _check_int("r", r, 1)
    if m % 2:
        raise NetworkError(f"m must be even (rows are paired into contacts), got m = {m}")
    _check_choice("variant", variant, YARN_VARIANTS)
    symmetrized = _check_bool("symmetrized", symmetrized)
    sigma = _check_sigma(sigma, distribution)
    L = r * N
    fixed = blend is None and (length == "fixed" or cv == 0)
    # fixed lengths: (N + 1) m r elements; else fibres of >= 2 contacts: at most 1.5 m L
    _check_size(f"yarn(N={N}, m={m}, r={r})", m * L + (m * r if fixed else m * L // 2))
    types, q = _yarn_types(N, r, length, cv, xi_scale, blend, phi)
    rng = _rng(seed)
    meta = {"builder": "yarn", "N": N, "m": m, "r": r, "sigma": sigma, "variant": variant,
            "symmetrized": symmetrized, "distribution": distribution}
    if blend is None and types[0].cv == 0:
        fiber_of, k_of, lengths, kinds, offsets = _equal_rows(rng, N, m, r)
        meta["row_offsets"] = [int(o) for o in offsets]  # the quenched o_i (see above)
        if types[0].xi_scale != 1.0:
            meta["xi_scale"] = types[0].xi_scale
    else:
        fiber_of, k_of, lengths, kinds = _laid_rows(rng, types, q, m, L)
        meta.update(_blend_meta(types, phi, q, lengths, kinds, blend is not None))
    meta["seed"] = _seed_label(seed)
    fa, ka, fb, kb = _pair_columns(rng, fiber_of, k_of, variant)
    nc = fa.size
    over_a = rng.random(nc) < 0.5
    xi = draw_xi(rng, nc, sigma=sigma, distribution=distribution)
    scale = np.array([t.xi_scale for t in types])[kinds]
    if np.any(scale != 1.0):
        xi = xi * np.sqrt(scale[fa] * scale[fb])
    _check_drawn(xi, sigma, distribution)
    nf = lengths.size
    return ContactNetwork(
        N=lengths, free_start=np.ones(nf, bool), free_end=np.ones(nf, bool),
        fiber_a=fa, k_a=ka, fiber_b=fb, k_b=kb,
        over_a=over_a, xi=xi, symmetrized=symmetrized, meta=meta,
    )


def _yarn_types(N: int, r: int, length: str, cv: float, xi_scale: float,
                blend: FiberType | None, phi: float) -> tuple[tuple[FiberType, ...], float]:
    """Validated fibre types and the number fraction ``q`` of the second."""
    first = FiberType(N, length, cv, xi_scale).checked("")
    ok = isinstance(phi, numbers.Real) and not isinstance(phi, (bool, np.bool_))
    phi_f = float(phi) if ok else math.nan
    if not (math.isfinite(phi_f) and 0 <= phi_f <= 1):
        raise NetworkError(f"phi must be in [0, 1] (the blend's length fraction), got {phi!r}")
    if blend is None:
        if phi_f > 0:
            raise NetworkError(f"phi = {phi_f} needs a second fibre type: "
                               "pass blend=FiberType(...)")
        return (first,), 0.0
    if not isinstance(blend, FiberType):
        raise NetworkError(f"blend must be a FiberType, got {type(blend).__name__}")
    second = blend.checked("blend")
    L = r * N
    for name, t in (("N", first), ("blend.N", second)):
        if t.N > L:
            raise NetworkError(f"{name} = {t.N} does not fit a row of L = r N = {L} columns: "
                               f"need {name} <= {L} (raise r)")
    n1, n2 = first.mean_length(), second.mean_length()
    q = 0.0 if phi_f == 0 else (phi_f / n2) / (phi_f / n2 + (1 - phi_f) / n1)
    return (first, second), q


def _equal_rows(rng: np.random.Generator, N: int, m: int, r: int):
    """docs/model.md's rows of ``r`` fibres of ``N``: (fiber, k) per (row, column)."""
    L = r * N
    offsets = rng.integers(0, N, size=m)
    # row i, column col -> (fiber, k): fiber j = ((col - o_i) mod L) // N, k = ... + 1
    rel = (np.arange(L)[None, :] - offsets[:, None]) % L  # shape (m, L)
    fiber_of = np.arange(m)[:, None] * r + rel // N
    k_of = rel % N + 1
    return fiber_of, k_of, np.full(m * r, N), np.zeros(m * r, dtype=np.int64), offsets


def _laid_rows(rng: np.random.Generator, types: tuple[FiberType, ...], q: float, m: int,
               L: int):
    """Rows laid end to end from random starts (see :func:`yarn`)."""
    offsets = rng.integers(0, L, size=m)
    fiber_of = np.empty((m, L), dtype=np.int64)
    k_of = np.empty((m, L), dtype=np.int64)
    lengths: list[int] = []
    kinds: list[int] = []
    for i in range(m):
        ls, ks = _lay_row(rng, types, q, L)
        rel = np.arange(L)
        fib = np.repeat(np.arange(len(ls)) + len(lengths), ls)
        start = np.repeat(np.cumsum([0] + ls[:-1]), ls)
        cols = (offsets[i] + rel) % L
        fiber_of[i, cols] = fib
        k_of[i, cols] = rel - start + 1
        lengths += ls
        kinds += ks
    return fiber_of, k_of, np.array(lengths, dtype=np.int64), np.array(kinds, dtype=np.int64)


def _blend_meta(types, phi, q, lengths, kinds, is_blend) -> dict:
    t = types[0]
    out = {"length": t.length, "cv": t.cv, "xi_scale": t.xi_scale}
    if is_blend:
        b = types[1]
        out.update({"blend_N": b.N, "blend_length": b.length, "blend_cv": b.cv,
                    "blend_xi_scale": b.xi_scale, "phi": phi, "q": q,
                    "length_fraction": float(lengths[kinds == 1].sum() / lengths.sum())})
    return out


def _pair_columns(rng: np.random.Generator, fiber_of: np.ndarray, k_of: np.ndarray,
                  variant: str):
    """Pair the ``m`` rows of each column into contacts: (fiber_a, k_a, fiber_b, k_b)."""
    m, L = fiber_of.shape
    if variant == "baseline":
        pairs = np.argsort(rng.random((L, m)), axis=1)  # a random permutation per column
    else:
        base = np.arange(m)
        pairs = np.empty((L, m), dtype=np.int64)
        pairs[0::2] = base
        pairs[1::2] = np.roll(base, -1)
    ra, rb = pairs[:, 0::2].ravel(), pairs[:, 1::2].ravel()
    col = np.repeat(np.arange(L), m // 2)
    return fiber_of[ra, col], k_of[ra, col], fiber_of[rb, col], k_of[rb, col]


def self_coupled_fiber(
    N: int, *, sigma: float = 0.0, seed: Any = None, distribution: str = "uniform"
) -> ContactNetwork:
    """One fiber of ``N`` contacts (N even) whose positions are paired at random.

    The positions ``1..N`` are split into ``N/2`` contacts by a uniformly random
    perfect matching; each contact has a fair-coin over-wrap direction and an
    i.i.d. ``xi``. Both ends are free. Adjacent positions may pair (they then share
    an element). The control parameter of the mean-field theory is
    ``Lambda = N lam / 2``.

    Examples
    --------
    More in :doc:`/tutorials/01_first_threshold` and :doc:`/findings/long_fibre`.

    >>> from polycone import self_coupled_fiber, threshold
    >>> net = self_coupled_fiber(100, seed=1)  # one fibre, its 100 positions paired
    >>> net.n_fibers, net.n_contacts, net.n_elements
    (1, 50, 101)
    >>> r = threshold(net)  # the Perron route: no LP
    >>> r.method, round(net.N_mean * r.lam / 2, 3)  # Lambda_c = N lam_c / 2
    ('perron', 4.248)
    """
    N = _check_int("N", N, 2)
    if N % 2:
        raise NetworkError(f"N must be even (positions are paired into contacts), got N = {N}")
    _check_size(f"self_coupled_fiber(N={N})", N + 1)
    sigma = _check_sigma(sigma, distribution)
    rng = _rng(seed)
    perm = rng.permutation(N) + 1
    ka, kb = perm[0::2], perm[1::2]
    nc = N // 2
    over_a = rng.random(nc) < 0.5
    xi = _check_drawn(draw_xi(rng, nc, sigma=sigma, distribution=distribution), sigma, distribution)
    return ContactNetwork(
        N=[N], free_start=[True], free_end=[True],
        fiber_a=np.zeros(nc, np.int64), k_a=ka, fiber_b=np.zeros(nc, np.int64), k_b=kb,
        over_a=over_a, xi=xi,
        meta={"builder": "self_coupled_fiber", "N": N, "sigma": sigma,
              "distribution": distribution, "seed": _seed_label(seed)},
    )
