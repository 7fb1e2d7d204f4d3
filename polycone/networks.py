"""Contact networks: fibers, contacts and the builders of docs/model.md (section 5).

A fiber ``f`` has ``N_f`` contacts (pinning points) at positions ``k = 1..N_f``
and ``N_f + 1`` elements ``e = 0..N_f``; element ``e`` lies between contact
``e`` and contact ``e + 1``. An end is *free* (tension fixed at 0) or *loaded*
(a free non-negative variable, as the rope ends of the splice toy).

A contact joins fiber ``a`` at position ``k_a`` with fiber ``b`` at ``k_b``;
``over`` says which of the two is over-wrapped (its mean tension sets the cap),
and ``xi`` is the contact's relative transfer coefficient, so that the cap at
mean coefficient ``lam`` is ``lam * xi``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = [
    "ContactNetwork",
    "FiberType",
    "NetworkError",
    "draw_lengths",
    "draw_xi",
    "length_pmf",
    "read_network",
    "self_coupled_fiber",
    "splice",
    "write_network",
    "yarn",
    "LENGTH_LAWS",
    "XI_DISTRIBUTIONS",
    "YARN_VARIANTS",
]

CONTACT_COLUMNS = ("fiber_a", "k_a", "fiber_b", "k_b", "over", "xi")
FIBER_COLUMNS = ("fiber", "N", "free_start", "free_end")
XI_DISTRIBUTIONS = ("uniform", "gamma", "lognormal")
YARN_VARIANTS = ("baseline", "uniform")


class NetworkError(ValueError):
    """A contact network, or a parameter of a builder, is invalid."""


@dataclass(frozen=True, eq=False)
class ContactNetwork:
    """A contact network: fibers with free or loaded ends, and frictional contacts.

    Parameters
    ----------
    N : array of int, shape (n_fibers,)
        Number of contact positions of each fiber (>= 1).
    free_start, free_end : array of bool, shape (n_fibers,)
        True where that end of the fiber is free (tension 0).
    fiber_a, k_a, fiber_b, k_b : array of int, shape (n_contacts,)
        The two fibers of each contact and their positions (1-based).
    over_a : array of bool, shape (n_contacts,)
        True where fiber ``a`` is the over-wrapped one, False for ``b``.
    xi : array of float, shape (n_contacts,)
        Relative transfer coefficients (> 0); the cap is ``lam * xi``.
    symmetrized : bool
        If True, ``T_m`` is the mean of all four elements at a contact.
    meta : dict
        How the network was made (builder, parameters, seed), for records.
    """

    N: np.ndarray
    free_start: np.ndarray
    free_end: np.ndarray
    fiber_a: np.ndarray
    k_a: np.ndarray
    fiber_b: np.ndarray
    k_b: np.ndarray
    over_a: np.ndarray
    xi: np.ndarray
    symmetrized: bool = False
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        conv = {
            "N": np.int64, "fiber_a": np.int64, "k_a": np.int64, "fiber_b": np.int64,
            "k_b": np.int64, "free_start": bool, "free_end": bool, "over_a": bool,
            "xi": np.float64,
        }
        for name, dtype in conv.items():
            arr = np.array(getattr(self, name), dtype=dtype).ravel()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "symmetrized", bool(self.symmetrized))
        self._validate()

    # -- validation -------------------------------------------------------
    def _validate(self) -> None:
        nf = self.N.size
        if nf == 0:
            raise NetworkError("the network has no fibers")
        for name in ("free_start", "free_end"):
            if getattr(self, name).size != nf:
                raise NetworkError(f"{name} has {getattr(self, name).size} entries, need {nf}")
        if np.any(self.N < 1):
            f = int(np.flatnonzero(self.N < 1)[0])
            raise NetworkError(f"fiber {f} has N = {self.N[f]}; N must be >= 1")
        nc = self.xi.size
        if nc == 0:
            raise NetworkError("the network has no contacts")
        for name in ("fiber_a", "k_a", "fiber_b", "k_b", "over_a"):
            if getattr(self, name).size != nc:
                raise NetworkError(f"{name} has {getattr(self, name).size} entries, need {nc}")
        if not np.all(np.isfinite(self.xi)) or np.any(self.xi <= 0):
            c = int(np.flatnonzero(~(np.isfinite(self.xi) & (self.xi > 0)))[0])
            raise NetworkError(f"contact {c} has xi = {self.xi[c]}; xi must be finite and > 0")
        for side in ("a", "b"):
            fib, k = getattr(self, f"fiber_{side}"), getattr(self, f"k_{side}")
            bad = (fib < 0) | (fib >= nf)
            if np.any(bad):
                c = int(np.flatnonzero(bad)[0])
                raise NetworkError(
                    f"contact {c} names fiber_{side} = {fib[c]}, but fibers are 0..{nf - 1}"
                )
            bad = (k < 1) | (k > self.N[fib])
            if np.any(bad):
                c = int(np.flatnonzero(bad)[0])
                raise NetworkError(
                    f"contact {c} names position k_{side} = {k[c]} on fiber {fib[c]}, "
                    f"but its positions are 1..{self.N[fib[c]]}"
                )
        pos = np.concatenate([self.offsets[self.fiber_a] + self.k_a,
                              self.offsets[self.fiber_b] + self.k_b])
        uniq, counts = np.unique(pos, return_counts=True)
        if np.any(counts > 1):
            p = uniq[counts > 1][0]
            f = int(np.searchsorted(self.offsets, p, side="right") - 1)
            raise NetworkError(
                f"position k = {p - self.offsets[f]} of fiber {f} is used by more than one contact"
            )

    # -- derived quantities -------------------------------------------------
    @property
    def n_fibers(self) -> int:
        return int(self.N.size)

    @property
    def n_contacts(self) -> int:
        return int(self.xi.size)

    @property
    def offsets(self) -> np.ndarray:
        """Index of element 0 of each fiber in the flat tension vector (length n_fibers+1)."""
        return np.concatenate([[0], np.cumsum(self.N + 1)])

    @property
    def n_elements(self) -> int:
        return int(np.sum(self.N + 1))

    @property
    def N_mean(self) -> float:
        """Mean number of contact positions per fiber, the ``N`` of ``N<S>/<T>``."""
        return float(np.mean(self.N))

    def element(self, fiber: np.ndarray | int, e: np.ndarray | int) -> np.ndarray:
        """Flat index of element ``e`` of ``fiber``."""
        return self.offsets[np.asarray(fiber)] + np.asarray(e)

    def fixed_zero(self) -> np.ndarray:
        """Boolean mask over elements: True for free-end elements (tension 0)."""
        z = np.zeros(self.n_elements, dtype=bool)
        off = self.offsets
        z[off[:-1][self.free_start]] = True
        z[(off[1:] - 1)[self.free_end]] = True
        return z

    def identity(self) -> str:
        """A short description of where the network came from, for error messages."""
        if not self.meta:
            return f"network({self.n_fibers} fibers, {self.n_contacts} contacts)"
        return ", ".join(f"{k}={v}" for k, v in self.meta.items())

    # -- tables -------------------------------------------------------------
    def to_frames(self) -> tuple[pd.DataFrame, pd.DataFrame]:
        """Return ``(contacts, fibers)`` as DataFrames (columns as in ``from_frames``)."""
        contacts = pd.DataFrame({
            "fiber_a": self.fiber_a, "k_a": self.k_a, "fiber_b": self.fiber_b,
            "k_b": self.k_b, "over": np.where(self.over_a, "a", "b"), "xi": self.xi,
        })
        fibers = pd.DataFrame({
            "fiber": np.arange(self.n_fibers), "N": self.N,
            "free_start": self.free_start, "free_end": self.free_end,
        })
        return contacts, fibers

    @classmethod
    def from_frames(
        cls,
        contacts: pd.DataFrame,
        fibers: pd.DataFrame,
        symmetrized: bool = False,
        meta: dict[str, Any] | None = None,
    ) -> ContactNetwork:
        """Build a network from a contacts table and a fibers table.

        Parameters
        ----------
        contacts : DataFrame
            Columns ``fiber_a, k_a, fiber_b, k_b`` (int), ``over`` ('a' or 'b'),
            ``xi`` (float > 0). One row per contact; positions are 1-based.
        fibers : DataFrame
            Columns ``fiber`` (int ids 0..n-1, each once), ``N`` (int >= 1),
            ``free_start, free_end`` (bool: True where that end is free).
        symmetrized : bool
            Use the mean of all four elements as ``T_m``.
        """
        _require_columns(contacts, CONTACT_COLUMNS, "contacts")
        _require_columns(fibers, FIBER_COLUMNS, "fibers")
        fib_ids = _int_column(fibers, "fiber", "fibers")
        if sorted(fib_ids.tolist()) != list(range(len(fib_ids))):
            raise NetworkError(
                f"fibers.fiber must hold each id 0..{len(fib_ids) - 1} exactly once"
            )
        order = np.argsort(fib_ids)
        over = contacts["over"].astype(str).str.strip().str.lower().to_numpy()
        bad = ~np.isin(over, ["a", "b"])
        if np.any(bad):
            c = int(np.flatnonzero(bad)[0])
            raise NetworkError(f"contacts.over must be 'a' or 'b'; row {c} has {over[c]!r}")
        xi = pd.to_numeric(contacts["xi"], errors="coerce").to_numpy(dtype=float)
        return cls(
            N=_int_column(fibers, "N", "fibers")[order],
            free_start=_bool_column(fibers, "free_start", "fibers")[order],
            free_end=_bool_column(fibers, "free_end", "fibers")[order],
            fiber_a=_int_column(contacts, "fiber_a", "contacts"),
            k_a=_int_column(contacts, "k_a", "contacts"),
            fiber_b=_int_column(contacts, "fiber_b", "contacts"),
            k_b=_int_column(contacts, "k_b", "contacts"),
            over_a=over == "a",
            xi=xi,
            symmetrized=symmetrized,
            meta=dict(meta or {}),
        )


def _require_columns(df: pd.DataFrame, cols: tuple[str, ...], what: str) -> None:
    if not isinstance(df, pd.DataFrame):
        raise NetworkError(f"{what} must be a pandas DataFrame, got {type(df).__name__}")
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise NetworkError(f"{what} table lacks column(s) {missing}; it needs {list(cols)}")
    if len(df) == 0:
        raise NetworkError(f"{what} table is empty")


def _int_column(df: pd.DataFrame, col: str, what: str) -> np.ndarray:
    vals = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(vals) | (vals != np.round(vals))
    if np.any(bad):
        r = int(np.flatnonzero(bad)[0])
        raise NetworkError(f"{what}.{col} must hold integers; row {r} has {df[col].iloc[r]!r}")
    return vals.astype(np.int64)


def _bool_column(df: pd.DataFrame, col: str, what: str) -> np.ndarray:
    raw = df[col]
    if raw.dtype == bool:
        return raw.to_numpy()
    text = raw.astype(str).str.strip().str.lower()
    truthy, falsy = {"true", "1", "yes", "1.0"}, {"false", "0", "no", "0.0"}
    bad = ~text.isin(truthy | falsy)
    if bad.any():
        r = int(np.flatnonzero(bad.to_numpy())[0])
        raise NetworkError(f"{what}.{col} must hold booleans; row {r} has {raw.iloc[r]!r}")
    return text.isin(truthy).to_numpy()


# -- file format ----------------------------------------------------------------
def write_network(net: ContactNetwork, path: str | Path) -> Path:
    """Write ``net`` to the directory ``path`` (created if needed).

    The format, meant to be easy to produce from measured data: ``contacts.csv``
    (columns ``fiber_a,k_a,fiber_b,k_b,over,xi``), ``fibers.csv`` (columns
    ``fiber,N,free_start,free_end``) and ``network.json`` (``{"symmetrized":
    false, "meta": {...}}``, optional when reading).
    """
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    contacts, fibers = net.to_frames()
    contacts.to_csv(path / "contacts.csv", index=False, float_format="%.17g")
    fibers.to_csv(path / "fibers.csv", index=False)
    (path / "network.json").write_text(
        json.dumps({"symmetrized": net.symmetrized, "meta": net.meta}, default=str, indent=1)
    )
    return path


def read_network(path: str | Path) -> ContactNetwork:
    """Read a network written by :func:`write_network` (or made by hand in that format)."""
    path = Path(path)
    for name in ("contacts.csv", "fibers.csv"):
        if not (path / name).is_file():
            raise NetworkError(f"{path} holds no {name}: a network directory needs "
                               "contacts.csv and fibers.csv")
    info: dict[str, Any] = {}
    if (path / "network.json").is_file():
        info = json.loads((path / "network.json").read_text())
    try:
        contacts = pd.read_csv(path / "contacts.csv")
        fibers = pd.read_csv(path / "fibers.csv")
    except (pd.errors.EmptyDataError, pd.errors.ParserError) as exc:
        raise NetworkError(f"cannot parse the tables in {path}: {exc}") from exc
    meta = dict(info.get("meta", {}))
    meta.setdefault("source", str(path))
    return ContactNetwork.from_frames(
        contacts, fibers, symmetrized=bool(info.get("symmetrized", False)), meta=meta
    )


# -- builders -------------------------------------------------------------------
def _check_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not float(value).is_integer():
        raise NetworkError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if int(value) < minimum:
        raise NetworkError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _check_sigma(sigma: float, distribution: str) -> float:
    if distribution not in XI_DISTRIBUTIONS:
        raise NetworkError(f"distribution must be one of {XI_DISTRIBUTIONS}, got {distribution!r}")
    sigma = float(sigma)
    if not math.isfinite(sigma) or sigma < 0:
        raise NetworkError(f"sigma must be a finite number >= 0, got {sigma!r}")
    if distribution == "uniform" and sigma > 1 / math.sqrt(3):
        raise NetworkError(
            f"sigma = {sigma} is out of range for the uniform distribution: "
            f"need 0 <= sigma <= 1/sqrt(3) = {1 / math.sqrt(3):.6f} (xi must stay >= 0)"
        )
    return sigma


def draw_xi(
    rng: np.random.Generator, n: int, sigma: float = 0.0, distribution: str = "uniform"
) -> np.ndarray:
    """Draw ``n`` transfer coefficients with mean 1 and relative width ``sigma``.

    ``uniform``: on ``[1 - sqrt(3) sigma, 1 + sqrt(3) sigma]`` (needs sigma <= 1/sqrt(3));
    ``gamma``: shape ``1/sigma^2``, scale ``sigma^2``; ``lognormal``: ``exp(mu + s Z)`` with
    ``s^2 = log(1 + sigma^2)``, ``mu = -s^2/2``. ``sigma = 0`` gives all ones.
    A uniform draw exactly at 0 (sigma = 1/sqrt(3)) is redrawn, since xi must be > 0.
    """
    sigma = _check_sigma(sigma, distribution)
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
    """
    for name, v in (("xi1", xi1), ("xi2", xi2)):
        if not (math.isfinite(float(v)) and float(v) > 0):
            raise NetworkError(f"{name} must be finite and > 0, got {v!r}")
    return ContactNetwork(
        N=[2, 2], free_start=[False, True], free_end=[True, False],
        fiber_a=[0, 0], k_a=[1, 2], fiber_b=[1, 1], k_b=[1, 2], over_a=[True, False],
        xi=[float(xi1), float(xi2)], meta={"builder": "splice", "xi1": xi1, "xi2": xi2},
    )


def _rng(seed: Any) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


def _seed_label(seed: Any) -> Any:
    if isinstance(seed, np.random.SeedSequence):
        return f"SeedSequence({seed.entropy}, spawn_key={seed.spawn_key})"
    return seed if isinstance(seed, (int, np.integer, type(None))) else repr(seed)


LENGTH_LAWS = ("fixed", "lognormal", "gamma")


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
    """

    N: int
    length: str = "fixed"
    cv: float = 0.0
    xi_scale: float = 1.0

    def checked(self, name: str) -> FiberType:
        """A copy with validated fields; ``NetworkError`` names ``name.field`` and its range."""
        N = _check_int(f"{name}.N" if name else "N", self.N, 2)
        if self.length not in LENGTH_LAWS:
            raise NetworkError(f"{_field(name, 'length')} must be one of {LENGTH_LAWS}, "
                               f"got {self.length!r}")
        cv = float(self.cv)
        if not math.isfinite(cv) or cv < 0:
            raise NetworkError(f"{_field(name, 'cv')} must be a finite number >= 0, "
                               f"got {self.cv!r}")
        if self.length == "fixed" and cv != 0:
            raise NetworkError(f"{_field(name, 'cv')} must be 0 for fixed lengths, got {cv!r} "
                               "(use length='lognormal' or 'gamma')")
        xs = float(self.xi_scale)
        if not (math.isfinite(xs) and xs > 0):
            raise NetworkError(f"{_field(name, 'xi_scale')} must be finite and > 0, "
                               f"got {self.xi_scale!r}")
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
    """
    if t.length == "fixed" or t.cv == 0:
        return np.array([float(t.N)]), np.array([1.0])
    law = _continuous_law(t)
    kmax = max(3, int(math.ceil(law.isf(tail))) + 1)
    k = np.arange(2, kmax + 1, dtype=float)
    cdf = law.cdf(k + 0.5)
    cdf[-1] = 1.0
    p = np.diff(np.concatenate([[0.0], cdf]))
    return k, p


def draw_lengths(rng: np.random.Generator, t: FiberType, n: int) -> np.ndarray:
    """``n`` fibre lengths of type ``t``: ``max(2, floor(x + 1/2))`` of draws ``x`` with
    mean ``t.N`` and coefficient of variation ``t.cv`` (see :func:`length_pmf`)."""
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
    sigma: float = 0.0,
    variant: str = "baseline",
    symmetrized: bool = False,
    distribution: str = "uniform",
    seed: Any = None,
    *,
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
    """
    N = _check_int("N", N, 2)
    m = _check_int("m", m, 2)
    r = _check_int("r", r, 1)
    if m % 2:
        raise NetworkError(f"m must be even (rows are paired into contacts), got m = {m}")
    if variant not in YARN_VARIANTS:
        raise NetworkError(f"variant must be one of {YARN_VARIANTS}, got {variant!r}")
    sigma = _check_sigma(sigma, distribution)
    types, q = _yarn_types(N, r, length, cv, xi_scale, blend, phi)
    rng = _rng(seed)
    L = r * N
    meta = {"builder": "yarn", "N": N, "m": m, "r": r, "sigma": sigma, "variant": variant,
            "symmetrized": symmetrized, "distribution": distribution}
    if blend is None and types[0].cv == 0:
        fiber_of, k_of, lengths, kinds = _equal_rows(rng, N, m, r)
        if types[0].xi_scale != 1.0:
            meta["xi_scale"] = types[0].xi_scale
    else:
        fiber_of, k_of, lengths, kinds = _laid_rows(rng, types, q, m, L)
        meta.update(_blend_meta(types, phi, q, lengths, kinds, blend is not None))
    meta["seed"] = _seed_label(seed)
    fa, ka, fb, kb = _pair_columns(rng, fiber_of, k_of, variant)
    nc = fa.size
    over_a = rng.random(nc) < 0.5
    xi = draw_xi(rng, nc, sigma, distribution)
    scale = np.array([t.xi_scale for t in types])[kinds]
    if np.any(scale != 1.0):
        xi = xi * np.sqrt(scale[fa] * scale[fb])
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
    phi_f = float(phi)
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
    return fiber_of, k_of, np.full(m * r, N), np.zeros(m * r, dtype=np.int64)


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
    N: int, sigma: float = 0.0, seed: Any = None, distribution: str = "uniform"
) -> ContactNetwork:
    """One fiber of ``N`` contacts (N even) whose positions are paired at random.

    The positions ``1..N`` are split into ``N/2`` contacts by a uniformly random
    perfect matching; each contact has a fair-coin over-wrap direction and an
    i.i.d. ``xi``. Both ends are free. Adjacent positions may pair (they then share
    an element). The control parameter of the mean-field theory is
    ``Lambda = N lam / 2``.
    """
    N = _check_int("N", N, 2)
    if N % 2:
        raise NetworkError(f"N must be even (positions are paired into contacts), got N = {N}")
    sigma = _check_sigma(sigma, distribution)
    rng = _rng(seed)
    perm = rng.permutation(N) + 1
    ka, kb = perm[0::2], perm[1::2]
    nc = N // 2
    over_a = rng.random(nc) < 0.5
    xi = draw_xi(rng, nc, sigma, distribution)
    return ContactNetwork(
        N=[N], free_start=[True], free_end=[True],
        fiber_a=np.zeros(nc, np.int64), k_a=ka, fiber_b=np.zeros(nc, np.int64), k_b=kb,
        over_a=over_a, xi=xi,
        meta={"builder": "self_coupled_fiber", "N": N, "sigma": sigma,
              "distribution": distribution, "seed": _seed_label(seed)},
    )
