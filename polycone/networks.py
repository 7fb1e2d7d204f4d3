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

import csv
import json
import math
import numbers
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .seeds import as_generator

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
    "MAX_ELEMENTS",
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
        symmetrized: bool = False,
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


# -- file format ----------------------------------------------------------------
def write_network(net: ContactNetwork, path: str | Path) -> Path:
    """Write ``net`` to the directory ``path`` (created if needed).

    The format, meant to be easy to produce from measured data: ``contacts.csv``
    (columns ``fiber_a,k_a,fiber_b,k_b,over,xi``), ``fibers.csv`` (columns
    ``fiber,N,free_start,free_end``) and ``network.json`` (``{"symmetrized":
    false, "meta": {...}}``, optional when reading).

    Examples
    --------
    More in :doc:`/howto/network_files` and :doc:`/reference/formats`.

    >>> import tempfile
    >>> from polycone import read_network, write_network, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> folder = write_network(net, tempfile.mkdtemp() + "/net")
    >>> sorted(p.name for p in folder.iterdir())
    ['contacts.csv', 'fibers.csv', 'network.json']
    >>> read_network(folder).n_contacts == net.n_contacts
    True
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


JSON_KEYS = ("symmetrized", "meta")


def _read_json(file: Path) -> dict[str, Any]:
    """``network.json``: an object with the optional keys ``symmetrized`` (true/false)
    and ``meta`` (an object)."""
    try:
        info = json.loads(file.read_bytes().decode("utf-8"))
    except (ValueError, RecursionError) as exc:  # JSONDecodeError, UnicodeDecodeError
        raise NetworkError(f"{file} is not valid UTF-8 JSON ({exc}); it must hold an object "
                           'like {"symmetrized": false, "meta": {}}') from None
    if not isinstance(info, dict):
        raise NetworkError(f"{file} must hold a JSON object like "
                           f'{{"symmetrized": false}}, got a {type(info).__name__}')
    unknown = sorted(set(info) - set(JSON_KEYS))
    if unknown:
        raise NetworkError(f"{file} has unknown key(s) {unknown}; the keys are "
                           f"{list(JSON_KEYS)}")
    if not isinstance(info.get("symmetrized", False), bool):
        raise NetworkError(f"{file}: symmetrized must be true or false, got "
                           f"{info['symmetrized']!r}")
    if not isinstance(info.get("meta", {}), dict):
        raise NetworkError(f"{file}: meta must be a JSON object, got "
                           f"{type(info['meta']).__name__}")
    return info


def _read_table(file: Path) -> pd.DataFrame:
    """One CSV table, every cell as text (parsed and checked by ``from_frames``)."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            df = pd.read_csv(file, dtype=str, keep_default_na=False, index_col=False,
                             skipinitialspace=True, encoding="utf-8")
    except (ValueError, OverflowError, csv.Error) as exc:  # EmptyData, Parser, Unicode
        raise NetworkError(f"cannot parse {file}: {exc}") from None
    if caught:
        raise NetworkError(f"cannot parse {file}: {caught[0].message}")
    return df


def read_network(path: str | Path) -> ContactNetwork:
    """Read a network written by :func:`write_network` (or made by hand in that format).

    Raises
    ------
    NetworkError
        A file is missing, not parseable, or a table breaks the format; the message
        names the directory and the file, column and row (see :meth:`from_frames`).

    Examples
    --------
    More in :doc:`/howto/network_files` (the columns are in :doc:`/reference/formats`).

    >>> import tempfile
    >>> from polycone import read_network, threshold, write_network, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> back = read_network(write_network(net, tempfile.mkdtemp() + "/net"))
    >>> threshold(back).lam == threshold(net).lam
    True
    """
    path = Path(path)
    for name in ("contacts.csv", "fibers.csv"):
        if not (path / name).is_file():
            raise NetworkError(f"{path} holds no {name}: a network directory needs "
                               "contacts.csv and fibers.csv")
    info: dict[str, Any] = {}
    if (path / "network.json").is_file():
        info = _read_json(path / "network.json")
    contacts = _read_table(path / "contacts.csv")
    fibers = _read_table(path / "fibers.csv")
    meta = dict(info.get("meta", {}))
    meta.setdefault("source", str(path))
    try:
        return ContactNetwork.from_frames(
            contacts, fibers, symmetrized=info.get("symmetrized", False), meta=meta
        )
    except NetworkError as exc:
        raise NetworkError(f"{path}: {exc}") from None


# -- builders -------------------------------------------------------------------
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
    rng: np.random.Generator, n: int, sigma: float = 0.0, distribution: str = "uniform"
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
    xi = draw_xi(rng, nc, sigma, distribution)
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
    N: int, sigma: float = 0.0, seed: Any = None, distribution: str = "uniform"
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
    xi = _check_drawn(draw_xi(rng, nc, sigma, distribution), sigma, distribution)
    return ContactNetwork(
        N=[N], free_start=[True], free_end=[True],
        fiber_a=np.zeros(nc, np.int64), k_a=ka, fiber_b=np.zeros(nc, np.int64), k_b=kb,
        over_a=over_a, xi=xi,
        meta={"builder": "self_coupled_fiber", "N": N, "sigma": sigma,
              "distribution": distribution, "seed": _seed_label(seed)},
    )
