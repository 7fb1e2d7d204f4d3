"""Contact networks: fibers and contacts (docs/model.md, section 5); the builders are
in :mod:`polycone.builders`, the file format in :mod:`polycone.netfiles`.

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

import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

__all__ = [
    "ContactNetwork",
    "NetworkError",
    "CONTACT_COLUMNS",
    "FIBER_COLUMNS",
    "MAX_ELEMENTS",
    "SIGMA_RANGE",
    "XI_DISTRIBUTIONS",
    "XI_RANGE",
    "YARN_VARIANTS",
]

CONTACT_COLUMNS = ("fiber_a", "k_a", "fiber_b", "k_b", "over", "xi")
FIBER_COLUMNS = ("fiber", "N", "free_start", "free_end")
XI_DISTRIBUTIONS = ("uniform", "gamma", "lognormal")
YARN_VARIANTS = ("baseline", "uniform")

#: The accepted range of a contact's ``xi`` (docs/model.md, section 2). ``xi`` is relative
#: to the mean coefficient (the builders draw it with mean 1); outside this range the
#: threshold LP's cap coefficients span more decades than HiGHS's tolerances (1e-10)
#: resolve, and a contact with a single ``xi`` beyond it was measured to make
#: :func:`polycone.threshold` fail (no convergence below, 'Unbounded' or 'Empty'
#: statuses above), so such networks are refused when they are made. Inside it, many
#: contacts spanning most of the range in one network are beyond what the LP route
#: was measured to resolve (docs/model.md, section 2).
XI_RANGE = (1e-5, 1e5)
#: The most tension elements a network may have: a builder or a table asking for more is
#: refused before anything is allocated (building takes about 90 bytes per element, so
#: the limit is about 9 GB; no LP of that size is solvable anyway).
MAX_ELEMENTS = 10**8
#: Nonzero ``sigma`` of the gamma and lognormal laws (beyond it ``1/sigma^2`` under- or
#: overflows; every draw would leave ``XI_RANGE`` long before the upper end anyway)
SIGMA_RANGE = (1e-6, 100.0)
_XI_TEXT = f"[{XI_RANGE[0]:.0e}, {XI_RANGE[1]:.0e}]"
_XI_WHY = ("outside it the threshold LP's coefficients span more decades than HiGHS "
           "resolves (docs/model.md, section 2)")


class NetworkError(ValueError):
    """A contact network, or a parameter of a builder, is invalid.

    Examples
    --------
    >>> from polycone import NetworkError, yarn
    >>> try:
    ...     yarn(16, 6, 0)
    ... except NetworkError as err:
    ...     print(err)
    r must be an integer >= 1, got 0
    """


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

    Examples
    --------
    The splice of the paper by hand: two fibres of two contact positions, each loaded at
    one end, crossing twice (:func:`splice` builds it):

    >>> import numpy as np
    >>> from polycone import ContactNetwork, threshold
    >>> net = ContactNetwork(
    ...     N=np.array([2, 2]), free_start=np.array([False, True]),
    ...     free_end=np.array([True, False]), fiber_a=np.array([0, 0]),
    ...     k_a=np.array([1, 2]), fiber_b=np.array([1, 1]), k_b=np.array([1, 2]),
    ...     over_a=np.array([True, False]), xi=np.array([1.0, 1.0]))
    >>> net.n_fibers, net.n_contacts, net.n_elements
    (2, 2, 6)
    >>> round(threshold(net).lam, 12)  # 2/3 for xi1 = xi2 = 1
    0.666666666667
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
        kinds = {
            "N": "int", "fiber_a": "int", "k_a": "int", "fiber_b": "int", "k_b": "int",
            "free_start": "bool", "free_end": "bool", "over_a": "bool", "xi": "float",
        }
        for name, kind in kinds.items():
            arr = _as_array(name, getattr(self, name), kind)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        sym = self.symmetrized
        if not isinstance(sym, (bool, np.bool_)) and not (
                isinstance(sym, numbers.Integral) and int(sym) in (0, 1)):
            raise NetworkError(f"symmetrized must be True or False, got {sym!r}")
        object.__setattr__(self, "symmetrized", bool(sym))
        if not isinstance(self.meta, Mapping):
            raise NetworkError(f"meta must be a dict, got {type(self.meta).__name__}")
        self._validate()

    # -- validation -------------------------------------------------------
    def _validate(self) -> None:
        nf = self.N.size
        if nf == 0:
            raise NetworkError("the network has no fibers (N is empty)")
        for name in ("free_start", "free_end"):
            if getattr(self, name).size != nf:
                raise NetworkError(f"{name} has {getattr(self, name).size} entries, need {nf}")
        bad = (self.N < 1) | (self.N > MAX_ELEMENTS)
        if np.any(bad):
            f = int(np.flatnonzero(bad)[0])
            raise NetworkError(f"fiber {f} has N = {self.N[f]}; N must be in "
                               f"[1, {MAX_ELEMENTS}]")
        n_el = int(np.sum(self.N, dtype=np.int64)) + nf
        if n_el > MAX_ELEMENTS:
            raise NetworkError(f"the fibers have {n_el} tension elements in all; the limit is "
                               f"MAX_ELEMENTS = {MAX_ELEMENTS}")
        nc = self.xi.size
        if nc == 0:
            raise NetworkError("the network has no contacts (xi is empty)")
        for name in ("fiber_a", "k_a", "fiber_b", "k_b", "over_a"):
            if getattr(self, name).size != nc:
                raise NetworkError(f"{name} has {getattr(self, name).size} entries, need {nc}")
        lo, hi = XI_RANGE
        bad = ~((self.xi >= lo) & (self.xi <= hi))  # NaN is bad too
        if np.any(bad):
            c = int(np.flatnonzero(bad)[0])
            raise NetworkError(f"contact {c} has xi = {self.xi[c]!r}; xi must be finite and in "
                               f"XI_RANGE = {_XI_TEXT}: {_XI_WHY}")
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
        counts = np.bincount(pos, minlength=n_el)
        if np.any(counts > 1):
            p = int(np.flatnonzero(counts > 1)[0])
            f = int(np.searchsorted(self.offsets, p, side="right") - 1)
            users = sorted({int(i) % nc for i in np.flatnonzero(pos == p)})
            who = (f"contacts {users[0]} and {users[1]}" if len(users) > 1
                   else f"both sides of contact {users[0]}")
            raise NetworkError(
                f"position k = {p - self.offsets[f]} of fiber {f} is used by more than one "
                f"contact ({who}); each position belongs to at most one contact"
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
        *, symmetrized: bool = False,
        meta: dict[str, Any] | None = None,
    ) -> ContactNetwork:
        """Build a network from a contacts table and a fibers table.

        Parameters
        ----------
        contacts : DataFrame
            Columns ``fiber_a, k_a, fiber_b, k_b`` (int), ``over`` ('a' or 'b'),
            ``xi`` (float in ``XI_RANGE``). One row per contact (row ``c`` is contact
            ``c``); positions are 1-based. Other columns are ignored.
        fibers : DataFrame
            Columns ``fiber`` (int ids 0..n-1, each once), ``N`` (int >= 1),
            ``free_start, free_end`` (bool: True where that end is free).
        symmetrized : bool
            Use the mean of all four elements as ``T_m``.

        Raises
        ------
        NetworkError
            Naming the table, column and row of the first bad cell and the range
            allowed, or the contact / fiber that breaks a rule of docs/model.md.
        """
        contacts = _require_columns(contacts, CONTACT_COLUMNS, "contacts")
        fibers = _require_columns(fibers, FIBER_COLUMNS, "fibers")
        nf = len(fibers)
        fib_ids = _int_column(fibers, "fiber", "fibers", 0, nf - 1)
        if np.unique(fib_ids).size != nf:
            dup = int(np.flatnonzero(np.bincount(fib_ids) > 1)[0])
            rows = np.flatnonzero(fib_ids == dup)[:2].tolist()
            raise NetworkError(
                f"fibers.fiber must hold each id 0..{nf - 1} exactly once; rows {rows[0]} "
                f"and {rows[1]} both have {dup}"
            )
        order = np.argsort(fib_ids)
        over = _text(contacts["over"]).str.lower().to_numpy()
        bad = ~np.isin(over, ["a", "b"])
        if np.any(bad):
            c = int(np.flatnonzero(bad)[0])
            raise NetworkError(f"contacts.over must be 'a' or 'b'; row {c} has "
                               f"{contacts['over'].iloc[c]!r}")
        N = _int_column(fibers, "N", "fibers", 1, MAX_ELEMENTS)[order]
        nmax = int(N.max())
        return cls(
            N=N,
            free_start=_bool_column(fibers, "free_start", "fibers")[order],
            free_end=_bool_column(fibers, "free_end", "fibers")[order],
            fiber_a=_int_column(contacts, "fiber_a", "contacts", 0, nf - 1),
            k_a=_int_column(contacts, "k_a", "contacts", 1, nmax),
            fiber_b=_int_column(contacts, "fiber_b", "contacts", 0, nf - 1),
            k_b=_int_column(contacts, "k_b", "contacts", 1, nmax),
            over_a=over == "a",
            xi=_xi_column(contacts),
            symmetrized=symmetrized,
            meta=dict(meta or {}),
        )


def _as_array(name: str, value: Any, kind: str) -> np.ndarray:
    """``value`` as a flat int64, bool or float64 array, or NetworkError naming ``name``."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise NetworkError(f"{name} must be an array of numbers: {exc}") from None
    arr = arr.ravel()
    if kind == "float":
        if arr.dtype.kind not in "iuf":
            raise NetworkError(f"{name} must hold real numbers, got dtype {arr.dtype}")
        return arr.astype(np.float64)
    if kind == "bool":
        if arr.dtype == bool:
            return arr.astype(bool)
        if arr.dtype.kind not in "iuf" or not np.all((arr == 0) | (arr == 1)):
            raise NetworkError(f"{name} must hold booleans (True/False or 0/1)")
        return arr.astype(bool)
    if arr.dtype.kind in "iu":
        if arr.dtype.kind == "u" and arr.size and int(arr.max()) > np.iinfo(np.int64).max:
            raise NetworkError(f"{name} holds integers beyond the int64 range")
        return arr.astype(np.int64)
    if arr.dtype.kind != "f":
        raise NetworkError(f"{name} must hold integers, got dtype {arr.dtype}")
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(arr) | (arr != np.round(arr)) | (np.abs(arr) > 2.0**53)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise NetworkError(f"{name} must hold integers (|value| <= 2**53); entry {i} is "
                           f"{arr[i]!r}")
    return arr.astype(np.int64)


def _require_columns(df: pd.DataFrame, cols: tuple[str, ...], what: str) -> pd.DataFrame:
    if not isinstance(df, pd.DataFrame):
        raise NetworkError(f"{what} must be a pandas DataFrame, got {type(df).__name__}")
    df = df.rename(columns=lambda c: c.strip() if isinstance(c, str) else c)
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise NetworkError(f"{what} table lacks column(s) {missing}; it needs {list(cols)}")
    twice = [c for c in cols if np.sum(df.columns == c) > 1]
    if twice:
        raise NetworkError(f"{what} table has column(s) {twice} more than once")
    if len(df) == 0:
        raise NetworkError(f"{what} table is empty")
    return df.reset_index(drop=True)


def _text(col: pd.Series) -> pd.Series:
    return col.map(lambda v: str(v).strip())


def _numbers(df: pd.DataFrame, col: str, what: str) -> np.ndarray:
    """A column as floats (NaN where a cell is not a number)."""
    raw = df[col]
    if raw.dtype == bool or raw.dtype.kind in "bc":
        raise NetworkError(f"{what}.{col} must hold real numbers, got a column of dtype "
                           f"{raw.dtype}; row 0 has {raw.iloc[0]!r}")
    if raw.dtype == object or pd.api.types.is_string_dtype(raw.dtype):
        raw = raw.map(lambda v: v.strip() if isinstance(v, str) else
                      (v if isinstance(v, numbers.Real) and not isinstance(v, bool) else "x"))
    try:
        vals = pd.to_numeric(raw, errors="coerce")
        return np.asarray(pd.Series(vals).to_numpy(dtype=float, na_value=np.nan), dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise NetworkError(f"{what}.{col} must hold numbers: {exc}") from None


def _int_column(df: pd.DataFrame, col: str, what: str, lo: int, hi: int) -> np.ndarray:
    vals = _numbers(df, col, what)
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(vals) | (vals != np.round(vals)) | (vals < lo) | (vals > hi)
    if np.any(bad):
        r = int(np.flatnonzero(bad)[0])
        raise NetworkError(f"{what}.{col} must hold integers in [{lo}, {hi}]; row {r} has "
                           f"{df[col].iloc[r]!r}")
    return vals.astype(np.int64)


def _xi_column(df: pd.DataFrame) -> np.ndarray:
    vals = _numbers(df, "xi", "contacts")
    lo, hi = XI_RANGE
    bad = ~((vals >= lo) & (vals <= hi))
    if np.any(bad):
        r = int(np.flatnonzero(bad)[0])
        raise NetworkError(f"contacts.xi must hold numbers in XI_RANGE = {_XI_TEXT}; row {r} "
                           f"has {df['xi'].iloc[r]!r} ({_XI_WHY})")
    return vals


def _bool_column(df: pd.DataFrame, col: str, what: str) -> np.ndarray:
    raw = df[col]
    if raw.dtype == bool:
        return raw.to_numpy()
    text = _text(raw).str.lower()
    truthy, falsy = {"true", "1", "yes", "1.0"}, {"false", "0", "no", "0.0"}
    bad = ~text.isin(truthy | falsy)
    if bad.any():
        r = int(np.flatnonzero(bad.to_numpy())[0])
        raise NetworkError(f"{what}.{col} must hold booleans (true/false, yes/no, 1/0); "
                           f"row {r} has {raw.iloc[r]!r}")
    return text.isin(truthy).to_numpy()
