"""Property-based fuzz of the network reader, the table constructor and the builders.

Every malformed table, ``network.json`` or builder parameter must give exactly one
:class:`~polycone.NetworkError` whose message names a file, row, column or parameter,
or a valid network: no other exception type and no warning (warnings are errors here).
The default suite runs about 1200 cases in all (``FAST``, ~20 s); the ``slow`` variants
run ten times as many (``-m slow``). Set ``POLYCONE_FUZZ_REPORT=path.json`` to write the
number of cases each test ran, split into refused and valid.
"""

from __future__ import annotations

import atexit
import json
import os
import re
import shutil
import tempfile
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from polycone import (
    ContactNetwork,
    FiberType,
    NetworkError,
    draw_xi,
    read_network,
    self_coupled_fiber,
    splice,
    yarn,
)
from polycone.networks import CONTACT_COLUMNS, FIBER_COLUMNS, MAX_ELEMENTS, XI_RANGE

#: examples per test: default suite, slow variant
FAST = {"tables": 250, "json": 120, "frames": 200, "arrays": 200, "builders": 350}
SLOW = {k: 10 * v for k, v in FAST.items()}

COUNTS: Counter = Counter()

PARAMS = ("fiber_a", "k_a", "fiber_b", "k_b", "over", "xi", "fiber", "N", "free_start",
          "free_end", "symmetrized", "meta", "m", "r", "sigma", "distribution", "variant",
          "seed", "cv", "length", "xi_scale", "phi", "blend", "xi1", "xi2", "n", "rng",
          "over_a")
NAMED = re.compile(r"\b(row|rows|contact|contacts|fiber|entry) \d+|\b(" + "|".join(PARAMS)
                   + r")\b|contacts\.csv|fibers\.csv|network\.json|(contacts|fibers) table")

_DIR = Path(tempfile.mkdtemp(prefix="polycone-fuzz-"))
atexit.register(shutil.rmtree, _DIR, ignore_errors=True)


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    out = os.environ.get("POLYCONE_FUZZ_REPORT")
    if out:
        table: dict[str, dict[str, int]] = {}
        for (test, outcome), n in sorted(COUNTS.items()):
            table.setdefault(test, {})[outcome] = n
        Path(out).write_text(json.dumps(table, indent=1))


def outcome(test: str, make, where: str | None = None):
    """Run ``make()``: a valid network, or a NetworkError naming what is wrong."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            net = make()
        except NetworkError as exc:
            msg = str(exc)
            assert NAMED.search(msg), msg
            if where is not None:
                assert where in msg, msg
            COUNTS[test, "refused"] += 1
            return None
    assert isinstance(net, ContactNetwork)
    lo, hi = XI_RANGE
    assert net.n_elements <= MAX_ELEMENTS
    assert np.all((net.xi >= lo) & (net.xi <= hi))
    assert np.all(net.N >= 1) and net.n_contacts >= 1
    COUNTS[test, "valid"] += 1
    return net


def fuzz(body, name: str):
    """The default-suite test and its slow variant, both running ``body(data)``."""
    common = dict(deadline=None, database=None,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                         HealthCheck.filter_too_much])
    fast = settings(max_examples=FAST[name], derandomize=True, **common)(
        given(data=st.data())(body))
    slow = pytest.mark.slow(settings(max_examples=SLOW[name], **common)(
        given(data=st.data())(body)))
    return fast, slow


# ------------------------------------------------------------------ tables as files

def _frames(net: ContactNetwork) -> tuple[list[list[str]], list[list[str]]]:
    c, f = net.to_frames()
    return ([list(c.columns)] + [[repr(v) if isinstance(v, float) else str(v) for v in row]
                                 for row in c.itertuples(index=False)],
            [list(f.columns)] + [[str(v) for v in row] for row in f.itertuples(index=False)])


BASES = [_frames(n) for n in (splice(1.0, 0.5), yarn(3, 2, 1, sigma=0.3, seed=1),
                              self_coupled_fiber(6, seed=2), yarn(2, 4, 2, seed=3))]

CELL = st.one_of(
    st.sampled_from(["", " ", "nan", "NaN", "inf", "-inf", "-1", "0", "1", "2", "3", "1.5",
                     "2.0", "1e300", "-1e300", "9.2e18", "1e-300", "1e-6", "1e6", "abc",
                     "True", "false", "yes", "a", "b", "A", " b ", "None", "null", "0x10",
                     "1_0", "\u0661", "1,5", '"', "'", "\x00", "\u00e9", "9" * 25, "-0",
                     "+1", " 1 ", "1e5", "1e-5", "100001"]),
    st.integers(-5, 12).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(max_size=6),
)


def _mutate(data, table: list[list[str]], header: tuple[str, ...]) -> list[list[str]]:
    t = [list(row) for row in table]
    for _ in range(data.draw(st.integers(0, 3))):
        op = data.draw(st.sampled_from(
            ["cell", "cell", "cell", "drop_col", "rename_col", "dup_col", "extra_col",
             "drop_row", "dup_row", "swap_rows", "short_row", "long_row", "header_only"]))
        ncol = len(t[0])
        if op == "cell" and len(t) > 1:
            r = data.draw(st.integers(1, len(t) - 1))
            c = data.draw(st.integers(0, len(t[r]) - 1)) if t[r] else 0
            if t[r]:
                t[r][c] = data.draw(CELL)
        elif op == "drop_col" and ncol > 1:
            c = data.draw(st.integers(0, ncol - 1))
            t = [row[:c] + row[c + 1:] for row in t]
        elif op == "rename_col":
            c = data.draw(st.integers(0, ncol - 1))
            t[0][c] = data.draw(st.one_of(st.sampled_from(header + (" xi ", "XI", "")),
                                          st.text(max_size=4)))
        elif op == "dup_col":
            c = data.draw(st.integers(0, ncol - 1))
            t = [row + row[c:c + 1] for row in t]
        elif op == "extra_col":
            t = [t[0] + ["note"]] + [row + [data.draw(CELL)] for row in t[1:]]
        elif op == "drop_row" and len(t) > 1:
            del t[data.draw(st.integers(1, len(t) - 1))]
        elif op == "dup_row" and len(t) > 1:
            t.append(list(t[data.draw(st.integers(1, len(t) - 1))]))
        elif op == "swap_rows" and len(t) > 2:
            t[1], t[-1] = t[-1], t[1]
        elif op == "short_row" and len(t) > 1:
            t[-1] = t[-1][:-1]
        elif op == "long_row" and len(t) > 1:
            t[-1] = t[-1] + [data.draw(CELL)]
        elif op == "header_only":
            t = t[:1]
    return t


def _text(data, table: list[list[str]]) -> bytes:
    raw = "\n".join(",".join(row) for row in table) + "\n"
    how = data.draw(st.sampled_from(["plain"] * 8 + ["truncate", "empty", "bytes", "blank",
                                                     "crlf", "bom"]))
    if how == "truncate":
        raw = raw[:data.draw(st.integers(0, len(raw)))]
    elif how == "empty":
        raw = ""
    elif how == "bytes":
        return data.draw(st.binary(max_size=40))
    elif how == "blank":
        raw = "\n\n \n"
    elif how == "crlf":
        raw = raw.replace("\n", "\r\n")
    elif how == "bom":
        raw = "\ufeff" + raw
    return raw.encode("utf-8", errors="surrogatepass")


JSON_VALUE = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner,
                                                                max_size=3),
    max_leaves=8)
JSON_TEXT = st.one_of(
    st.fixed_dictionaries({}, optional={"symmetrized": st.booleans(),
                                        "meta": st.dictionaries(st.text(max_size=4),
                                                                JSON_VALUE, max_size=3)}
                          ).map(json.dumps),
    st.dictionaries(st.sampled_from(["symmetrized", "meta", "symmetrised", "Meta", "seed"]),
                    JSON_VALUE, max_size=3).map(json.dumps),
    JSON_VALUE.map(json.dumps),
    st.text(max_size=20),
    st.sampled_from(["", "{", "[", "{}", "[]", '"x"', "3", "null", "true", "NaN",
                     '{"symmetrized": 1}', '{"symmetrized": "true"}', '{"meta": null}',
                     "[" * 5000, '{"a":' * 3000]),
)


def _write(d: Path, contacts: bytes, fibers: bytes, js: bytes | None) -> None:
    (d / "contacts.csv").write_bytes(contacts)
    (d / "fibers.csv").write_bytes(fibers)
    if js is None:
        (d / "network.json").unlink(missing_ok=True)
    else:
        (d / "network.json").write_bytes(js)


def _tables(data):
    contacts, fibers = data.draw(st.sampled_from(BASES))
    c = _text(data, _mutate(data, contacts, CONTACT_COLUMNS))
    f = _text(data, _mutate(data, fibers, FIBER_COLUMNS))
    js = data.draw(st.none() | st.just(b'{"symmetrized": false}')
                   | JSON_TEXT.map(lambda s: s.encode("utf-8", errors="surrogatepass")))
    _write(_DIR, c, f, js)
    outcome("tables", lambda: read_network(_DIR), where=str(_DIR))


test_tables_fuzz, test_tables_fuzz_slow = fuzz(_tables, "tables")


def _json(data):
    contacts, fibers = data.draw(st.sampled_from(BASES))
    js = data.draw(JSON_TEXT.map(lambda s: s.encode("utf-8", errors="surrogatepass"))
                   | st.binary(max_size=30))
    _write(_DIR, _text_plain(contacts), _text_plain(fibers), js)
    net = outcome("json", lambda: read_network(_DIR), where="network.json")
    if net is not None:  # only a proper object was accepted
        info = json.loads(js.decode("utf-8"))
        assert isinstance(info, dict) and set(info) <= {"symmetrized", "meta"}
        assert net.symmetrized is info.get("symmetrized", False)


def _text_plain(table: list[list[str]]) -> bytes:
    return ("\n".join(",".join(row) for row in table) + "\n").encode()


test_json_fuzz, test_json_fuzz_slow = fuzz(_json, "json")


# ------------------------------------------------------------------ tables in memory

OBJ = st.one_of(
    st.none(), st.booleans(), st.integers(-3, 10), st.integers(), st.floats(),
    st.text(max_size=4), st.sampled_from(["a", "b", "1", "True", "yes"]),
    st.lists(st.integers(0, 3), max_size=2), st.just({"x": 1}), st.just(1 + 2j),
    st.just(2**70), st.just(np.int64(1)), st.just(np.float32(2.0)), st.just(pd.NA),
)


def _frames_case(data):
    contacts, fibers = data.draw(st.sampled_from(BASES))
    tables = []
    for table in (contacts, fibers):
        df = pd.DataFrame(table[1:], columns=table[0])
        for col in df.columns:  # typed columns, as a user's DataFrame would have
            if col not in ("over", "free_start", "free_end") and data.draw(st.booleans()):
                df[col] = pd.to_numeric(df[col])
            elif col in ("free_start", "free_end") and data.draw(st.booleans()):
                df[col] = df[col] == "True"
        for _ in range(data.draw(st.integers(0, 3))):
            r = data.draw(st.integers(0, len(df) - 1))
            col = data.draw(st.sampled_from(list(df.columns)))
            df[col] = df[col].astype(object)
            df.at[r, col] = data.draw(OBJ)
        if data.draw(st.integers(0, 9)) == 0:
            df = df.drop(columns=[data.draw(st.sampled_from(list(df.columns)))])
        tables.append(df)
    sym = data.draw(st.sampled_from([False, True, 0, 1, "yes", None, 2, np.bool_(True)]))
    outcome("frames", lambda: ContactNetwork.from_frames(*tables, symmetrized=sym))


test_frames_fuzz, test_frames_fuzz_slow = fuzz(_frames_case, "frames")


ARRAY_ITEM = st.one_of(st.integers(-2, 6), st.floats(), st.booleans(), st.text(max_size=2),
                       st.none(), st.integers(-2**70, 2**70))
FIELDS = ("N", "free_start", "free_end", "fiber_a", "k_a", "fiber_b", "k_b", "over_a", "xi")


def _arrays(data):
    good = splice(1.0, 0.5)
    kw = {name: getattr(good, name).tolist() for name in FIELDS}
    for name in data.draw(st.lists(st.sampled_from(FIELDS), max_size=3, unique=True)):
        kw[name] = data.draw(st.one_of(
            st.lists(ARRAY_ITEM, max_size=4),
            st.lists(st.lists(st.integers(0, 3), max_size=3), max_size=3),  # maybe ragged
            st.just(None), st.just("ab"), st.just(np.array([[1, 2]])),
            st.lists(st.integers(-2, 6), min_size=1, max_size=4).map(np.array),
            st.lists(st.floats(), min_size=1, max_size=4).map(np.array),
        ))
    sym = data.draw(st.sampled_from([False, True, 1, 0.5, "no", None]))
    meta = data.draw(st.sampled_from([{}, {"a": 1}, None, [1], "m"]))
    outcome("arrays", lambda: ContactNetwork(**kw, symmetrized=sym, meta=meta))


test_arrays_fuzz, test_arrays_fuzz_slow = fuzz(_arrays, "arrays")


# ------------------------------------------------------------------ builders

GARBAGE = st.one_of(st.none(), st.booleans(), st.text(max_size=3), st.floats(),
                    st.sampled_from([[1], (2,), {"a": 1}, b"8", 1 + 1j, np.float64(4.0),
                                     np.int64(4), np.array([4]), "8", 4.0, 2.5]))
HUGE = st.integers(10**8 + 1, 10**40)


def _int(lo, hi):
    """Bad ints: out of range, huge (refused by size, never built) or not ints at all."""
    return st.one_of(st.integers(lo - 3, lo - 1), st.integers(hi + 1, hi + 3), HUGE,
                     st.integers(-10**9, -1), GARBAGE)


def _real(lo, hi):
    return st.one_of(st.floats(lo, hi), st.floats(), GARBAGE)


SEED = st.one_of(st.none(), st.integers(0, 2**64), st.integers(-5, -1), st.text(max_size=2),
                 st.floats(), st.just([1, 2]), st.just(np.random.SeedSequence(3)),
                 st.builds(np.random.default_rng, st.integers(0, 9)), st.booleans())
DIST = st.sampled_from(["uniform", "gamma", "lognormal"])
BAD_DIST = st.sampled_from(["normal", "", "Gamma", None, 1, ["gamma"]])
FIBER_TYPE = st.builds(FiberType, st.one_of(st.integers(2, 10), _int(2, 10)), st.sampled_from(
    ["fixed", "lognormal", "gamma", "weibull", None, 3]), st.one_of(st.just(0.0), _real(0, 3)),
    st.one_of(st.just(1.0), _real(0.1, 10)))


def _params(data, good: dict, bad: dict) -> dict:
    """``good`` values, with 0-2 of them replaced by a ``bad`` one."""
    kw = {k: data.draw(v) for k, v in good.items()}
    for k in data.draw(st.lists(st.sampled_from(sorted(bad)), max_size=2, unique=True)):
        kw[k] = data.draw(bad[k])
    return kw


def _builders(data):
    which = data.draw(st.sampled_from(["yarn", "yarn_laws", "self", "splice", "draw_xi"]))
    sig = (st.floats(0, 0.5), _real(0, 2))
    if which in ("yarn", "yarn_laws"):
        good = {"N": st.integers(2, 10), "m": st.sampled_from([2, 4, 6]),
                "r": st.integers(1, 4), "sigma": sig[0],
                "variant": st.sampled_from(["baseline", "uniform"]),
                "symmetrized": st.booleans(), "distribution": DIST, "seed": SEED}
        bad = {"N": _int(2, 10**7), "m": st.one_of(_int(2, 10**7), st.sampled_from([3, 5])),
               "r": _int(1, 10**7), "sigma": sig[1], "variant": GARBAGE,
               "symmetrized": GARBAGE, "distribution": BAD_DIST, "seed": SEED}
        if which == "yarn_laws":
            good.update(length=st.sampled_from(["lognormal", "gamma"]), cv=st.floats(0.1, 1),
                        xi_scale=st.floats(0.5, 2), blend=st.none() | FIBER_TYPE,
                        phi=st.floats(0, 1))
            bad.update(length=st.sampled_from(["fixed", "x", None]), cv=_real(0, 200),
                       xi_scale=_real(1e-7, 1e7), blend=GARBAGE, phi=_real(-1, 2))
        kw = _params(data, good, bad)
        outcome("builders", lambda: yarn(**kw))
    elif which == "self":
        kw = _params(data, {"N": st.integers(1, 20).map(lambda n: 2 * n), "sigma": sig[0],
                            "seed": SEED, "distribution": DIST},
                     {"N": st.one_of(_int(2, 10**7), st.integers(0, 20).map(lambda n: 2 * n + 1)),
                      "sigma": sig[1], "seed": SEED, "distribution": BAD_DIST})
        outcome("builders", lambda: self_coupled_fiber(**kw))
    elif which == "splice":
        xi = _real(XI_RANGE[0] / 100, XI_RANGE[1] * 100)
        a, b = data.draw(xi), data.draw(xi)
        outcome("builders", lambda: splice(a, b))
    else:
        kw = _params(data, {"rng": st.builds(np.random.default_rng, st.integers(0, 9)),
                            "n": st.integers(0, 20), "sigma": sig[0], "distribution": DIST},
                     {"rng": GARBAGE, "n": _int(0, MAX_ELEMENTS), "sigma": sig[1],
                      "distribution": BAD_DIST})
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                xi = draw_xi(**kw)
            except NetworkError as exc:
                assert NAMED.search(str(exc)), str(exc)
                COUNTS["builders", "refused"] += 1
                return
        assert xi.shape == (kw["n"],) and np.all(xi > 0)
        COUNTS["builders", "valid"] += 1


test_builders_fuzz, test_builders_fuzz_slow = fuzz(_builders, "builders")


# ------------------------------------------------------------------ fixed cases

@pytest.mark.parametrize("N", [1, 3, 10**7 + 1, 10**8, 10**8 + 2, 10**12])
def test_self_coupled_fiber_sizes(N):
    """Odd N and N beyond MAX_ELEMENTS are refused at once, naming N (10**7 itself builds
    in a few seconds: measured, not run here)."""
    with pytest.raises(NetworkError, match=r"\bN\b"):
        self_coupled_fiber(N)


def test_huge_builders_are_refused_before_allocating():
    for call in (lambda: yarn(10**7, 10, 2), lambda: yarn(2, 10**8, 1),
                 lambda: yarn(10**6, 100, 2, length="gamma", cv=0.5)):
        with pytest.raises(NetworkError, match="MAX_ELEMENTS"):
            call()


def test_a_wide_length_law_is_refused_not_tabulated():
    with pytest.raises(NetworkError, match="length law"):
        yarn(8, 2, 4, blend=FiberType(8, "lognormal", 100.0), phi=0.5, seed=0)


def test_gamma_draws_below_the_xi_range_name_sigma():
    with pytest.raises(NetworkError, match=r"sigma = 3.0 with distribution 'gamma' drew xi"):
        yarn(16, 6, 4, sigma=3.0, distribution="gamma", seed=0)


@pytest.mark.parametrize(("text", "pattern"), [
    ("{bad", "not valid UTF-8 JSON"), ("[1, 2]", "got a list"), ('"s"', "got a str"),
    ("3", "got a int"), ('{"symmetrized": "yes"}', "symmetrized must be true or false"),
    ('{"meta": 5}', "meta must be a JSON object"), ('{"extra": 1}', r"unknown key\(s\)"),
    ("", "not valid UTF-8 JSON"), ("[" * 5000, "not valid UTF-8 JSON"),
])
def test_network_json_errors(tmp_path, text, pattern):
    from polycone import write_network

    d = write_network(splice(1.0, 0.5), tmp_path / "n")
    (d / "network.json").write_text(text)
    with pytest.raises(NetworkError, match=pattern):
        read_network(d)


@pytest.mark.parametrize(("row", "pattern"), [
    ("0,1,1,1,a,9.2e18", r"contacts.xi must hold numbers in XI_RANGE .* row 0 has '9.2e18'"),
    ("nan,1,1,1,a,1", r"contacts.fiber_a must hold integers in \[0, 1\]; row 0 has 'nan'"),
    ("0,1e300,1,1,a,1", r"contacts.k_a must hold integers in \[1, 2\]; row 0 has '1e300'"),
    ("0,1,1,1,a,1,7", "cannot parse .*contacts.csv"),
    ("0,1,1,1,c,1", "contacts.over must be 'a' or 'b'; row 0 has 'c'"),
    ("0,2,1,2,b,0.5", "more than one contact .*contacts 0 and 1"),
])
def test_contact_row_errors_name_file_row_and_range(tmp_path, row, pattern):
    from polycone import write_network

    d = write_network(splice(1.0, 0.5), tmp_path / "n")
    lines = (d / "contacts.csv").read_text().splitlines()
    lines[1] = row
    (d / "contacts.csv").write_text("\n".join(lines) + "\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(NetworkError, match=pattern) as info:
            read_network(d)
    assert str(d) in str(info.value)
