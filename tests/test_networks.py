"""Tests of the contact networks and their builders (docs/model.md, polycone.networks)."""

import math
from collections import Counter

import numpy as np
import pandas as pd
import pytest

from polycone import (
    ContactNetwork,
    NetworkError,
    draw_xi,
    read_network,
    self_coupled_fiber,
    splice,
    write_network,
    yarn,
)

ARRAYS = ("N", "free_start", "free_end", "fiber_a", "k_a", "fiber_b", "k_b", "over_a", "xi")


def assert_same_network(n1: ContactNetwork, n2: ContactNetwork) -> None:
    for name in ARRAYS:
        a, b = getattr(n1, name), getattr(n2, name)
        assert a.dtype == b.dtype, name
        np.testing.assert_array_equal(a, b, err_msg=name)
    assert n1.symmetrized == n2.symmetrized


def networks_equal(n1: ContactNetwork, n2: ContactNetwork) -> bool:
    return all(
        getattr(n1, k).shape == getattr(n2, k).shape
        and np.array_equal(getattr(n1, k), getattr(n2, k))
        for k in ARRAYS
    )


def splice_frames(**changes):
    """The splice toy as (contacts, fibers) tables, with columns replaced by ``changes``."""
    contacts = pd.DataFrame({
        "fiber_a": [0, 0], "k_a": [1, 2], "fiber_b": [1, 1], "k_b": [1, 2],
        "over": ["a", "b"], "xi": [1.0, 0.5],
    })
    fibers = pd.DataFrame({
        "fiber": [0, 1], "N": [2, 2], "free_start": [False, True], "free_end": [True, False],
    })
    for key, val in changes.items():
        table, col = key.split("__")
        (contacts if table == "c" else fibers)[col] = val
    return contacts, fibers


# ------------------------------------------------------------------ yarn: structure


def used_positions(net: ContactNetwork) -> list[tuple[int, int]]:
    return sorted(
        list(zip(net.fiber_a.tolist(), net.k_a.tolist(), strict=True))
        + list(zip(net.fiber_b.tolist(), net.k_b.tolist(), strict=True))
    )


@pytest.mark.parametrize("variant", ["baseline", "uniform"])
@pytest.mark.parametrize(("N", "m", "r"), [(5, 4, 3), (8, 6, 2), (3, 2, 1), (6, 8, 4)])
def test_yarn_counts_and_positions(N, m, r, variant):
    net = yarn(N, m, r, sigma=0.2, variant=variant, seed=3)
    assert net.n_fibers == m * r
    np.testing.assert_array_equal(net.N, np.full(m * r, N))
    assert net.n_contacts == N * m * r // 2
    assert net.n_elements == (N + 1) * m * r
    assert np.all(net.free_start) and np.all(net.free_end)
    # every (fiber, position) exactly once
    assert used_positions(net) == [(f, k) for f in range(m * r) for k in range(1, N + 1)]
    # no contact joins a fiber with itself in a different row arrangement: rows differ
    assert np.all(net.fiber_a // r != net.fiber_b // r)


def reconstruct_columns(net: ContactNetwork, N: int, m: int, r: int):
    """Find offsets o_i in 0..N-1 (docs/model.md) under which each contact joins two fibers in
    the same column ``(o_i + j N + k - 1) mod L``. Returns every consistent
    ``(offsets, column_of_contact)``; row i = fiber // r, j = fiber % r."""
    L = r * N
    row_a, j_a = net.fiber_a // r, net.fiber_a % r
    row_b, j_b = net.fiber_b // r, net.fiber_b % r
    pa = j_a * N + net.k_a - 1
    pb = j_b * N + net.k_b - 1
    found = []
    for o0 in range(N):
        o = np.full(m, -1)
        o[0] = o0
        changed = True
        while changed:
            changed = False
            for c in range(net.n_contacts):
                ia, ib = row_a[c], row_b[c]
                if o[ia] >= 0 and o[ib] < 0:
                    o[ib] = (o[ia] + pa[c] - pb[c]) % L
                    changed = True
                elif o[ib] >= 0 and o[ia] < 0:
                    o[ia] = (o[ib] + pb[c] - pa[c]) % L
                    changed = True
        if np.any(o < 0) or np.any(o >= N):
            continue
        col_a = (o[row_a] + pa) % L
        col_b = (o[row_b] + pb) % L
        if np.array_equal(col_a, col_b):
            found.append((o, col_a))
    return found


@pytest.mark.parametrize(("N", "m", "r"), [(5, 6, 3), (4, 4, 3), (7, 8, 2)])
def test_yarn_uniform_brick_pattern(N, m, r):
    net = yarn(N, m, r, variant="uniform", seed=11)
    L = r * N
    even = {frozenset((i, i + 1)) for i in range(0, m, 2)}
    odd = {frozenset((i, (i + 1) % m)) for i in range(1, m, 2)}
    good = []
    for offsets, col in reconstruct_columns(net, N, m, r):
        ok = True
        for c0 in range(L):
            sel = col == c0
            pairs = {
                frozenset((int(a), int(b)))
                for a, b in zip(net.fiber_a[sel] // r, net.fiber_b[sel] // r, strict=True)
            }
            rows = np.concatenate([net.fiber_a[sel] // r, net.fiber_b[sel] // r])
            if sorted(rows.tolist()) != list(range(m)):
                ok = False
                break
            if pairs != (even if c0 % 2 == 0 else odd):
                ok = False
                break
        if ok:
            good.append(offsets)
    assert good, "no offsets o_i in 0..N-1 reproduce the uniform brick pattern"


@pytest.mark.parametrize(("N", "m", "r"), [(6, 6, 3), (5, 4, 2)])
def test_yarn_baseline_columns_pair_all_rows(N, m, r):
    net = yarn(N, m, r, variant="baseline", seed=5)
    L = r * N
    sols = reconstruct_columns(net, N, m, r)
    assert sols, "contacts do not sit in columns of the periodic row layout"
    _, col = sols[0]
    for c0 in range(L):
        sel = col == c0
        assert sel.sum() == m // 2
        rows = np.concatenate([net.fiber_a[sel] // r, net.fiber_b[sel] // r])
        assert sorted(rows.tolist()) == list(range(m))


def test_yarn_baseline_matchings_are_random():
    """Baseline columns get fresh random matchings: over many columns, row 0 is paired with
    each of the other m-1 rows about equally often (not a fixed brick pattern)."""
    N, m, r = 10, 4, 30
    net = yarn(N, m, r, variant="baseline", seed=2)
    ra, rb = net.fiber_a // r, net.fiber_b // r
    partner = np.concatenate([rb[ra == 0], ra[rb == 0]])
    counts = Counter(partner.tolist())
    n = partner.size
    assert n == r * N  # row 0 is in one contact per column
    for other in (1, 2, 3):
        # expected n/3 each, binomial sd ~ sqrt(n * 2/9)
        assert abs(counts[other] - n / 3) < 5 * math.sqrt(n * 2 / 9)


def test_yarn_over_wrap_coin_is_fair():
    net = yarn(40, 10, 25, sigma=0.1, seed=7)
    n = net.n_contacts
    assert n == 5000
    p = net.over_a.mean()
    assert abs(p - 0.5) < 5 * 0.5 / math.sqrt(n)
    # not a deterministic pattern either: the first and second halves are both fair
    for half in (net.over_a[: n // 2], net.over_a[n // 2 :]):
        assert abs(half.mean() - 0.5) < 5 * 0.5 / math.sqrt(half.size)
    # uniform variant tosses the coin too
    u = yarn(40, 10, 25, variant="uniform", seed=7)
    assert abs(u.over_a.mean() - 0.5) < 5 * 0.5 / math.sqrt(u.n_contacts)


def test_self_coupled_over_wrap_coin_is_fair():
    over = np.concatenate([self_coupled_fiber(200, seed=s).over_a for s in range(20)])
    assert abs(over.mean() - 0.5) < 5 * 0.5 / math.sqrt(over.size)


# ------------------------------------------------------------------ xi distributions


def _check_moments(xi: np.ndarray, sigma: float) -> None:
    n = xi.size
    assert abs(xi.mean() - 1) < 5 * sigma / math.sqrt(n)
    s = xi.std(ddof=1)
    kurt = np.mean((xi - xi.mean()) ** 4) / xi.var() ** 2
    se_std = sigma * math.sqrt(max(kurt - 1, 0.1) / (4 * n))
    assert abs(s - sigma) < 6 * se_std, (s, sigma, se_std)


@pytest.mark.parametrize(
    ("distribution", "sigma"),
    [("uniform", 0.3), ("uniform", 1 / math.sqrt(3)), ("gamma", 0.5), ("gamma", 1.2),
     ("lognormal", 0.4), ("lognormal", 0.8)],
)
def test_draw_xi_mean_and_width(distribution, sigma):
    xi = draw_xi(np.random.default_rng(42), 200_000, sigma=sigma, distribution=distribution)
    assert xi.shape == (200_000,)
    assert np.all(xi > 0)
    _check_moments(xi, sigma)


@pytest.mark.parametrize("distribution", ["uniform", "gamma", "lognormal"])
def test_yarn_xi_mean_and_width(distribution):
    sigma = 0.35
    net = yarn(40, 20, 25, sigma=sigma, distribution=distribution, seed=9)
    assert net.n_contacts == 10_000
    _check_moments(net.xi, sigma)
    assert net.meta["distribution"] == distribution


def test_uniform_xi_support():
    sigma = 0.4
    lo, hi = 1 - math.sqrt(3) * sigma, 1 + math.sqrt(3) * sigma
    xi = draw_xi(np.random.default_rng(0), 100_000, sigma=sigma, distribution="uniform")
    assert xi.min() >= lo and xi.max() <= hi
    # it fills the interval, flat: each tenth holds about a tenth of the draws
    width = hi - lo
    assert xi.min() < lo + 1e-3 * width and xi.max() > hi - 1e-3 * width
    hist, _ = np.histogram(xi, bins=10, range=(lo, hi))
    assert np.all(np.abs(hist - 10_000) < 5 * math.sqrt(100_000 * 0.1 * 0.9))
    net = yarn(20, 10, 10, sigma=sigma, seed=1)
    assert net.xi.min() >= lo and net.xi.max() <= hi


@pytest.mark.parametrize("distribution", ["uniform", "gamma", "lognormal"])
def test_sigma_zero_gives_ones(distribution):
    xi = draw_xi(np.random.default_rng(0), 50, sigma=0.0, distribution=distribution)
    np.testing.assert_array_equal(xi, np.ones(50))
    np.testing.assert_array_equal(yarn(4, 2, 2, distribution=distribution, seed=0).xi,
                                  np.ones(8))


# ------------------------------------------------------------------ seeds, flags


@pytest.mark.parametrize("variant", ["baseline", "uniform"])
def test_yarn_seed_reproducible(variant):
    a = yarn(8, 6, 3, sigma=0.3, variant=variant, seed=123)
    b = yarn(8, 6, 3, sigma=0.3, variant=variant, seed=123)
    c = yarn(8, 6, 3, sigma=0.3, variant=variant, seed=124)
    assert_same_network(a, b)
    assert not networks_equal(a, c)
    assert not np.array_equal(a.xi, c.xi)
    # a Generator with the same seed gives the same network too
    g = yarn(8, 6, 3, sigma=0.3, variant=variant, seed=np.random.default_rng(123))
    assert_same_network(a, g)


def test_self_coupled_seed_reproducible():
    a = self_coupled_fiber(30, sigma=0.2, seed=5)
    assert_same_network(a, self_coupled_fiber(30, sigma=0.2, seed=5))
    assert not networks_equal(a, self_coupled_fiber(30, sigma=0.2, seed=6))


def test_yarn_symmetrized_flag_carried():
    assert yarn(4, 2, 2, seed=0).symmetrized is False
    net = yarn(4, 2, 2, symmetrized=True, seed=0)
    assert net.symmetrized is True
    assert net.meta["symmetrized"] is True
    # the flag does not change the drawn structure
    plain = yarn(4, 2, 2, symmetrized=False, seed=0)
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(net, name), getattr(plain, name))


# ------------------------------------------------------------------ self-coupled fiber


@pytest.mark.parametrize("N", [2, 4, 10, 51 + 1])
def test_self_coupled_fiber_structure(N):
    net = self_coupled_fiber(N, sigma=0.1, seed=N)
    assert net.n_fibers == 1
    assert net.N.tolist() == [N]
    assert net.n_contacts == N // 2
    assert np.all(net.fiber_a == 0) and np.all(net.fiber_b == 0)
    assert sorted(net.k_a.tolist() + net.k_b.tolist()) == list(range(1, N + 1))
    assert bool(net.free_start[0]) and bool(net.free_end[0])
    assert net.symmetrized is False


def test_self_coupled_matching_is_uniform():
    """Position 1's partner is uniform over 2..N."""
    N, n = 6, 3000
    partners = []
    for s in range(n):
        net = self_coupled_fiber(N, seed=s)
        c = int(np.flatnonzero((net.k_a == 1) | (net.k_b == 1))[0])
        partners.append(int(net.k_b[c] if net.k_a[c] == 1 else net.k_a[c]))
    counts = Counter(partners)
    assert set(counts) == set(range(2, N + 1))
    p = 1 / (N - 1)
    for k in range(2, N + 1):
        assert abs(counts[k] - n * p) < 5 * math.sqrt(n * p * (1 - p))


@pytest.mark.parametrize("N", [3, 7, 1])
def test_self_coupled_fiber_odd_or_small_raises(N):
    with pytest.raises(NetworkError, match=r"\bN\b"):
        self_coupled_fiber(N)


# ------------------------------------------------------------------ splice


def test_splice_structure():
    net = splice(0.7, 1.3)
    assert net.N.tolist() == [2, 2]
    assert net.free_start.tolist() == [False, True]  # T0 loaded, fiber 1 starts free
    assert net.free_end.tolist() == [True, False]  # fiber 0 ends free, T3 loaded
    assert net.n_contacts == 2
    assert net.fiber_a.tolist() == [0, 0] and net.fiber_b.tolist() == [1, 1]
    assert net.k_a.tolist() == [1, 2] and net.k_b.tolist() == [1, 2]
    assert net.over_a.tolist() == [True, False]  # contact 1 over fiber 0, contact 2 fiber 1
    assert net.xi.tolist() == [0.7, 1.3]
    assert net.n_elements == 6
    np.testing.assert_array_equal(net.fixed_zero(), [False, False, True, True, False, False])


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_splice_bad_xi(bad):
    with pytest.raises(NetworkError, match="xi1"):
        splice(bad, 1.0)
    with pytest.raises(NetworkError, match="xi2"):
        splice(1.0, bad)


# ------------------------------------------------------------------ builder validation


def test_network_error_is_value_error():
    assert issubclass(NetworkError, ValueError)


@pytest.mark.parametrize("m", [3, 5, 1])
def test_yarn_odd_m(m):
    with pytest.raises(NetworkError, match=r"\bm\b"):
        yarn(4, m, 2)


@pytest.mark.parametrize("N", [1, 0, -3])
def test_yarn_small_N(N):
    with pytest.raises(NetworkError, match=r"\bN\b"):
        yarn(N, 2, 2)


@pytest.mark.parametrize(("kw", "word"), [({"N": 2.5}, r"\bN\b"), ({"r": 0}, r"\br\b"),
                                          ({"m": 0}, r"\bm\b"), ({"N": True}, r"\bN\b")])
def test_yarn_bad_ints(kw, word):
    args = {"N": 4, "m": 2, "r": 2} | kw
    with pytest.raises(NetworkError, match=word):
        yarn(**args)


@pytest.mark.parametrize("sigma", [-0.1, math.nan, math.inf])
@pytest.mark.parametrize("distribution", ["uniform", "gamma", "lognormal"])
def test_bad_sigma(sigma, distribution):
    with pytest.raises(NetworkError, match="sigma"):
        yarn(4, 2, 2, sigma=sigma, distribution=distribution)
    with pytest.raises(NetworkError, match="sigma"):
        self_coupled_fiber(4, sigma=sigma, distribution=distribution)
    with pytest.raises(NetworkError, match="sigma"):
        draw_xi(np.random.default_rng(0), 3, sigma=sigma, distribution=distribution)


def test_uniform_sigma_limit():
    limit = 1 / math.sqrt(3)
    with pytest.raises(NetworkError, match="sigma.*uniform"):
        yarn(4, 2, 2, sigma=limit * 1.001)
    with pytest.raises(NetworkError, match="sigma"):
        self_coupled_fiber(4, sigma=0.6)
    # the limit itself is allowed and gives xi > 0; other distributions allow wider
    assert np.all(yarn(4, 2, 2, sigma=limit, seed=0).xi > 0)
    assert np.all(yarn(4, 2, 2, sigma=1.5, distribution="gamma", seed=0).xi > 0)
    assert np.all(yarn(4, 2, 2, sigma=1.5, distribution="lognormal", seed=0).xi > 0)


def test_unknown_distribution_and_variant():
    with pytest.raises(NetworkError, match="distribution"):
        yarn(4, 2, 2, sigma=0.1, distribution="normal")
    with pytest.raises(NetworkError, match="distribution"):
        self_coupled_fiber(4, distribution="weibull")
    with pytest.raises(NetworkError, match="variant"):
        yarn(4, 2, 2, variant="shuffled")


# ------------------------------------------------------------------ from_frames validation


def test_from_frames_valid_splice():
    net = ContactNetwork.from_frames(*splice_frames())
    assert_same_network(net, splice(1.0, 0.5))


@pytest.mark.parametrize(
    ("changes", "pattern"),
    [
        ({"c__fiber_b": [1, 2]}, "fiber_b"),  # no fiber 2
        ({"c__fiber_a": [-1, 0]}, "fiber_a"),
        ({"c__k_a": [1, 3]}, "k_a"),  # fiber 0 has positions 1..2
        ({"c__k_b": [0, 2]}, "k_b"),
        ({"c__k_b": [2, 2]}, "more than one"),  # fiber 1 position 2 twice
        ({"c__xi": [0.0, 1.0]}, "xi"),
        ({"c__xi": [1.0, -0.5]}, "xi"),
        ({"c__xi": [math.nan, 1.0]}, "xi"),
        ({"c__xi": ["x", 1.0]}, "xi"),
        ({"c__k_a": ["1", "two"]}, "k_a"),
        ({"c__k_a": [1.5, 2]}, "k_a"),
        ({"c__fiber_a": ["zero", 0]}, "fiber_a"),
        ({"c__over": ["a", "c"]}, "over"),
        ({"c__over": ["a", None]}, "over"),
        ({"f__N": [2, 0]}, "N"),
        ({"f__N": ["two", 2]}, "N"),
        ({"f__fiber": [0, 0]}, "fiber"),
        ({"f__fiber": [0, 2]}, "fiber"),
        ({"f__free_start": ["maybe", True]}, "free_start"),
    ],
)
def test_from_frames_invalid(changes, pattern):
    with pytest.raises(NetworkError, match=pattern):
        ContactNetwork.from_frames(*splice_frames(**changes))


@pytest.mark.parametrize("col", ["fiber_a", "k_a", "fiber_b", "k_b", "over", "xi"])
def test_from_frames_missing_contact_column(col):
    contacts, fibers = splice_frames()
    with pytest.raises(NetworkError, match=col):
        ContactNetwork.from_frames(contacts.drop(columns=[col]), fibers)


@pytest.mark.parametrize("col", ["fiber", "N", "free_start", "free_end"])
def test_from_frames_missing_fiber_column(col):
    contacts, fibers = splice_frames()
    with pytest.raises(NetworkError, match=col):
        ContactNetwork.from_frames(contacts, fibers.drop(columns=[col]))


def test_from_frames_empty_tables():
    contacts, fibers = splice_frames()
    with pytest.raises(NetworkError, match="empty"):
        ContactNetwork.from_frames(contacts.iloc[:0], fibers)
    with pytest.raises(NetworkError, match="empty"):
        ContactNetwork.from_frames(contacts, fibers.iloc[:0])


def test_from_frames_not_dataframes():
    contacts, fibers = splice_frames()
    with pytest.raises(NetworkError, match="DataFrame"):
        ContactNetwork.from_frames(contacts.to_dict(), fibers)


def test_from_frames_fiber_order_and_text():
    """Fiber rows may come in any order; over and booleans are read leniently."""
    contacts, fibers = splice_frames()
    contacts["over"] = [" A", "b "]
    fibers = fibers.iloc[::-1].reset_index(drop=True)
    fibers["free_start"] = ["yes", "0"]  # fiber 1 free, fiber 0 loaded
    fibers["free_end"] = ["false", "True"]
    net = ContactNetwork.from_frames(contacts, fibers, symmetrized=True, meta={"x": 1})
    ref = splice(1.0, 0.5)
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(net, name), getattr(ref, name), err_msg=name)
    assert net.symmetrized is True
    assert net.meta == {"x": 1}


def test_constructor_validation():
    with pytest.raises(NetworkError, match="xi"):
        ContactNetwork(N=[2], free_start=[True], free_end=[True], fiber_a=[0], k_a=[1],
                       fiber_b=[0], k_b=[2], over_a=[True], xi=[math.inf])
    with pytest.raises(NetworkError, match="free_end"):
        ContactNetwork(N=[2], free_start=[True], free_end=[True, True], fiber_a=[0], k_a=[1],
                       fiber_b=[0], k_b=[2], over_a=[True], xi=[1.0])
    with pytest.raises(NetworkError, match="more than one"):
        ContactNetwork(N=[2], free_start=[True], free_end=[True], fiber_a=[0], k_a=[1],
                       fiber_b=[0], k_b=[1], over_a=[True], xi=[1.0])
    net = ContactNetwork(N=[2], free_start=[True], free_end=[True], fiber_a=[0], k_a=[1],
                         fiber_b=[0], k_b=[2], over_a=[True], xi=[1.0])
    with pytest.raises(ValueError):
        net.xi[0] = 2.0  # arrays are read-only


# ------------------------------------------------------------------ round trips


@pytest.mark.parametrize(
    "net",
    [yarn(6, 4, 3, sigma=0.4, seed=1), yarn(5, 6, 2, sigma=0.9, distribution="gamma",
                                             symmetrized=True, seed=2),
     self_coupled_fiber(12, sigma=0.3, distribution="lognormal", seed=3),
     splice(0.3, 1.0 / 3.0)],
    ids=["yarn", "yarn-sym-gamma", "self", "splice"],
)
def test_frames_and_file_round_trip(net, tmp_path):
    contacts, fibers = net.to_frames()
    assert list(contacts.columns) == ["fiber_a", "k_a", "fiber_b", "k_b", "over", "xi"]
    assert list(fibers.columns) == ["fiber", "N", "free_start", "free_end"]
    assert set(contacts["over"]) <= {"a", "b"}
    back = ContactNetwork.from_frames(contacts, fibers, symmetrized=net.symmetrized)
    assert_same_network(net, back)

    d = write_network(net, tmp_path / "net")
    assert (d / "contacts.csv").is_file() and (d / "fibers.csv").is_file()
    again = read_network(d)
    assert_same_network(net, again)  # xi bit-identical through the CSV
    for key, val in net.meta.items():
        if isinstance(val, (int, float, str, bool)) or val is None:
            assert again.meta[key] == val
    assert "source" in again.meta


def test_read_hand_written_csv(tmp_path):
    d = tmp_path / "hand"
    d.mkdir()
    (d / "contacts.csv").write_text(
        "fiber_a,k_a,fiber_b,k_b,over,xi\n"
        "0,1,1,1,a,0.75\n"
        "0,2,1,2,b,1.25\n"
        "2,1,2,3,a,2\n"
    )
    (d / "fibers.csv").write_text(
        "fiber,N,free_start,free_end\n"
        "0,2,False,True\n"
        "1,2,True,False\n"
        "2,3,True,True\n"
    )
    net = read_network(d)
    assert net.symmetrized is False  # network.json is optional
    assert net.N.tolist() == [2, 2, 3]
    assert net.free_start.tolist() == [False, True, True]
    assert net.free_end.tolist() == [True, False, True]
    assert net.fiber_a.tolist() == [0, 0, 2] and net.k_a.tolist() == [1, 2, 1]
    assert net.fiber_b.tolist() == [1, 1, 2] and net.k_b.tolist() == [1, 2, 3]
    assert net.over_a.tolist() == [True, False, True]
    assert net.xi.tolist() == [0.75, 1.25, 2.0]
    assert net.n_elements == 3 + 3 + 4
    assert net.meta["source"] == str(d)


def test_read_network_json_symmetrized(tmp_path):
    d = write_network(splice(1.0, 2.0), tmp_path / "s")
    (d / "network.json").write_text('{"symmetrized": true, "meta": {"who": "me"}}')
    net = read_network(d)
    assert net.symmetrized is True
    assert net.meta["who"] == "me"


def test_read_network_missing_files(tmp_path):
    d = tmp_path / "only_fibers"
    d.mkdir()
    (d / "fibers.csv").write_text("fiber,N,free_start,free_end\n0,2,True,True\n")
    with pytest.raises(NetworkError, match="contacts.csv"):
        read_network(d)
    with pytest.raises(NetworkError, match="contacts.csv"):
        read_network(tmp_path / "does_not_exist")
    (d / "contacts.csv").write_text("fiber_a,k_a,fiber_b,k_b,over,xi\n0,1,0,2,a,1\n")
    (d / "fibers.csv").unlink()
    with pytest.raises(NetworkError, match="fibers.csv"):
        read_network(d)


def test_read_network_bad_contents(tmp_path):
    d = tmp_path / "bad"
    d.mkdir()
    (d / "fibers.csv").write_text("fiber,N,free_start,free_end\n0,2,True,True\n")
    (d / "contacts.csv").write_text("")
    with pytest.raises(NetworkError):
        read_network(d)
    (d / "contacts.csv").write_text("fiber_a,k_a,fiber_b,k_b,over,xi\n0,1,0,2,a,1\n0,1,0,2,b\n")
    # a short row reads as NaN xi, which must be rejected, not accepted
    with pytest.raises(NetworkError):
        read_network(d)
