"""Fibre-length laws and two-type blends in ``yarn`` (polycone.builders)."""

import math
from collections import Counter

import numpy as np
import pytest

from polycone import FiberType, NetworkError, draw_lengths, length_pmf, threshold, yarn


def row_lengths(net, L):
    """Fibres are numbered row by row: split ``net.N`` at the multiples of ``L``."""
    cs = np.cumsum(net.N)
    ends = np.flatnonzero(cs % L == 0)
    rows, start = [], 0
    for e in ends:
        rows.append(net.N[start:e + 1].tolist())
        start = e + 1
    return rows, cs


# ------------------------------------------------------------------ the length laws


@pytest.mark.parametrize("law", ["lognormal", "gamma"])
@pytest.mark.parametrize(("N", "cv"), [(20, 0.5), (12, 1.0), (40, 0.25)])
def test_continuous_law_has_the_named_mean_and_cv(law, N, cv):
    from polycone.builders import _continuous_law

    d = _continuous_law(FiberType(N, law, cv))
    assert d.mean() == pytest.approx(N, rel=1e-12)
    assert d.std() == pytest.approx(cv * N, rel=1e-12)


@pytest.mark.parametrize("law", ["lognormal", "gamma"])
@pytest.mark.parametrize(("N", "cv"), [(20, 0.5), (6, 1.0)])
def test_drawn_lengths_follow_the_rounded_law(law, N, cv):
    t = FiberType(N, law, cv)
    x = draw_lengths(np.random.default_rng(1), t, 200_000)
    assert x.dtype == np.int64 and x.min() >= 2
    k, p = length_pmf(t)
    assert p.sum() == pytest.approx(1, abs=1e-12)
    mean, var = k @ p, ((k - k @ p) ** 2) @ p
    # sample moments against the exact moments of max(2, floor(x + 1/2))
    assert abs(x.mean() - mean) < 5 * math.sqrt(var / x.size)
    assert x.var() == pytest.approx(var, rel=0.03)
    # and the frequencies, length by length (5 binomial sigma)
    freq = np.bincount(x, minlength=int(k.max()) + 1)[k.astype(int)] / x.size
    assert np.all(np.abs(freq - p) <= 5 * np.sqrt(p * (1 - p) / x.size) + 1e-5)
    # rounding keeps the mean close to N; the floor at 2 lifts it a little at small N
    assert mean == pytest.approx(N, rel=0.08)


def test_rounded_mean_by_hand():
    # gamma with cv = 1 is exponential with mean N: P(len = 2) = P(x < 2.5),
    # P(len = k) = P(k - 1/2 <= x < k + 1/2) for k >= 3
    t = FiberType(4, "gamma", 1.0)
    k, p = length_pmf(t)
    assert p[0] == pytest.approx(1 - math.exp(-2.5 / 4), rel=1e-12)
    assert p[1] == pytest.approx(math.exp(-2.5 / 4) - math.exp(-3.5 / 4), rel=1e-12)
    # E = 2 P(x < 2.5) + sum_{k>=3} k P(k-1/2 <= x < k+1/2), summed in closed form
    a = math.exp(-1 / 4)
    tail = math.exp(-2.5 / 4) * (1 - a) * sum(k * a ** (k - 3) for k in range(3, 2000))
    assert t.mean_length() == pytest.approx(2 * (1 - math.exp(-2.5 / 4)) + tail, rel=1e-12)


def test_fixed_law_and_cv_zero():
    assert t_mean(FiberType(7)) == 7
    np.testing.assert_array_equal(draw_lengths(np.random.default_rng(0), FiberType(7), 3), 7)
    np.testing.assert_array_equal(
        draw_lengths(np.random.default_rng(0), FiberType(9, "lognormal", 0.0), 3), 9)


def t_mean(t):
    return t.mean_length()


# ------------------------------------------------------------------ rows


@pytest.mark.parametrize("law", ["lognormal", "gamma"])
@pytest.mark.parametrize("variant", ["baseline", "uniform"])
def test_rows_are_filled_exactly_and_rigid(law, variant):
    m, N, r = 6, 10, 4
    L = r * N
    for seed in range(5):
        net = yarn(N, m, r, variant=variant, length=law, cv=0.9, seed=seed)
        rows, cs = row_lengths(net, L)
        assert cs[-1] == m * L and len(rows) == m
        assert net.N.min() >= 2
        # every row is a rigid periodic strip: position p along row a meets position q
        # along row b in one column, so (p - q) mod L is the same for every contact of a
        # pair of rows (the difference of their offsets)
        row_of = np.repeat(np.arange(m), [len(x) for x in rows])
        start = np.concatenate([[0], cs[:-1]]) - row_of * L  # first position of each fibre
        pa = start[net.fiber_a] + net.k_a - 1
        pb = start[net.fiber_b] + net.k_b - 1
        ra, rb = row_of[net.fiber_a], row_of[net.fiber_b]
        assert np.all(ra != rb)
        seen = {}
        for a, b, d in zip(ra, rb, (pa - pb) % L, strict=True):
            assert seen.setdefault((a, b), d) == d
            assert seen.setdefault((b, a), (-d) % L) == (-d) % L
        if variant == "uniform":
            assert len(seen) == 2 * m  # the brick pattern: each row meets its 2 neighbours


def test_last_fibre_cut_rule_by_hand():
    # type lengths 4 and 7 in rows of L = 12: by the rule the rows can only be
    # 4,4,4 (exact fill), 4,8 (the 7 takes the 1 column it would leave) and 7,5 (the
    # second fibre is cut to the 5 columns left, or a 4 takes the 1 it would leave),
    # with probabilities (1-q)^2, (1-q) q and q, q the number fraction of the 7s
    phi = 0.4
    q = (phi / 7) / (phi / 7 + (1 - phi) / 4)
    counts = Counter()
    n = 600
    for seed in range(n):
        net = yarn(4, 2, 3, blend=FiberType(7), phi=phi, seed=seed)
        rows, _ = row_lengths(net, 12)
        counts.update(tuple(x) for x in rows)
        assert net.meta["q"] == pytest.approx(q, rel=1e-12)
    assert set(counts) <= {(4, 4, 4), (4, 8), (7, 5)}
    total = 2 * n
    for row, p in (((4, 4, 4), (1 - q) ** 2), ((4, 8), (1 - q) * q), ((7, 5), q)):
        assert abs(counts[row] / total - p) < 5 * math.sqrt(p * (1 - p) / total)


def test_fixed_lengths_fill_rows_with_r_whole_fibres():
    # a blend of two equal fixed types: L = r N holds r whole fibres, none cut
    net = yarn(8, 6, 3, blend=FiberType(8, xi_scale=0.5), phi=0.5, seed=2)
    np.testing.assert_array_equal(net.N, np.full(18, 8))
    rows, _ = row_lengths(net, 24)
    assert all(len(x) == 3 for x in rows)


def test_blend_length_fraction_is_phi_on_long_rows():
    # phi is the length (mass) fraction: on rows much longer than the fibres the realized
    # fraction of contact positions on the second type approaches it
    phi = 0.3
    fr = [yarn(4, 2, 100, blend=FiberType(12, "gamma", 0.5), phi=phi, seed=s)
          .meta["length_fraction"] for s in range(40)]
    assert abs(np.mean(fr) - phi) < 0.02


def test_blend_number_fraction_of_whole_fibres():
    # among fibres that were not cut (all but the last of each row), the second type
    # (length 9, the only 9s) appears with probability q
    phi = 0.5
    q = (phi / 9) / (phi / 9 + (1 - phi) / 3)
    n9 = n = 0
    for s in range(60):
        net = yarn(3, 4, 30, blend=FiberType(9), phi=phi, seed=s)
        rows, _ = row_lengths(net, 90)
        for row in rows:
            whole = row[:-1]
            # a 4 or a 10 took the column a fibre would have left: its type is known too
            n9 += sum(x in (9, 10) for x in whole)
            n += len(whole)
    assert abs(n9 / n - q) < 5 * math.sqrt(q * (1 - q) / n)


def test_xi_scale_geometric_mean_and_exact_threshold_scaling():
    net = yarn(8, 4, 4, blend=FiberType(8, xi_scale=0.25), phi=0.5, seed=3)
    assert set(np.round(net.xi, 12)) <= {1.0, 0.5, 0.25}
    assert {1.0, 0.5, 0.25} <= set(np.round(net.xi, 12))
    # scaling every xi by 1/2 doubles the threshold exactly (same stream, same structure)
    for s in range(3):
        a = yarn(16, 6, 2, sigma=0.2, length="gamma", cv=0.4, seed=s)
        b = yarn(16, 6, 2, sigma=0.2, length="gamma", cv=0.4, xi_scale=0.5, seed=s)
        np.testing.assert_array_equal(a.N, b.N)
        np.testing.assert_allclose(b.xi, 0.5 * a.xi, rtol=0, atol=0)
        ra, rb = threshold(a), threshold(b)
        # the proven brackets [lower, lam] agree; where both are resolved, to rtol
        assert 2 * ra.lower <= rb.lam * (1 + 1e-9) and rb.lower <= 2 * ra.lam * (1 + 1e-9)
        if ra.resolved and rb.resolved:
            assert rb.lam == pytest.approx(2 * ra.lam, rel=1e-8)


def test_default_call_is_unchanged():
    # the new keywords at their defaults take the original code path, draw for draw
    a = yarn(8, 6, 2, sigma=0.3, seed=11)
    b = yarn(8, 6, 2, sigma=0.3, seed=11, length="fixed", cv=0.0, xi_scale=1.0)
    for name in ("N", "fiber_a", "k_a", "fiber_b", "k_b", "over_a", "xi"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.meta == b.meta and "length" not in a.meta


def test_seed_reproducible_with_blend():
    kw = dict(blend=FiberType(20, "lognormal", 0.5, 0.5), phi=0.3, length="gamma", cv=0.7)
    a, b = yarn(10, 6, 4, seed=5, **kw), yarn(10, 6, 4, seed=5, **kw)
    for name in ("N", "fiber_a", "k_a", "fiber_b", "k_b", "over_a", "xi"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


# ------------------------------------------------------------------ errors


@pytest.mark.parametrize(("kw", "pattern"), [
    ({"length": "gamma", "cv": -0.1}, r"cv must be a finite number >= 0"),
    ({"length": "gamma", "cv": math.nan}, r"cv must be a finite number >= 0"),
    ({"cv": 0.3}, r"cv must be 0 for fixed lengths"),
    ({"length": "weibull", "cv": 0.3}, r"length must be one of \('fixed', 'lognormal'"),
    ({"xi_scale": 0.0}, r"xi_scale must be finite and > 0"),
    ({"phi": 0.2}, r"phi = 0.2 needs a second fibre type"),
    ({"phi": -0.1, "blend": FiberType(8)}, r"phi must be in \[0, 1\]"),
    ({"phi": 1.5, "blend": FiberType(8)}, r"phi must be in \[0, 1\]"),
    ({"phi": math.nan, "blend": FiberType(8)}, r"phi must be in \[0, 1\]"),
    ({"phi": 0.5, "blend": FiberType(33)}, r"blend.N = 33 does not fit a row of L = r N = 32"),
    ({"phi": 0.5, "blend": FiberType(1)}, r"blend.N must be an integer >= 2"),
    ({"phi": 0.5, "blend": FiberType(8, "gamma", -1.0)}, r"blend.cv must be a finite number"),
    ({"phi": 0.5, "blend": FiberType(8, xi_scale=-2)}, r"blend.xi_scale must be finite and > 0"),
    ({"phi": 0.5, "blend": 8}, r"blend must be a FiberType"),
])
def test_bad_blend_parameters(kw, pattern):
    with pytest.raises(NetworkError, match=pattern):
        yarn(16, 6, 2, seed=0, **kw)
