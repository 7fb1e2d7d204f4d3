"""The network file format: a directory with ``contacts.csv``, ``fibers.csv`` and
``network.json`` (docs/model.md, section 5); :func:`write_network` and
:func:`read_network`, which refuses a malformed file with a :class:`NetworkError`
naming the file, the row and the column."""

from __future__ import annotations

import csv
import json
import warnings
from pathlib import Path
from typing import Any

import pandas as pd

from .networks import ContactNetwork, NetworkError

__all__ = ["JSON_KEYS", "read_network", "write_network"]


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


