"""Threshold summaries: the median's distribution-free interval and its SE on atoms."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from ensembles import summarize_thresholds
from ensembles.disorder.quenched import median_interval, median_se_from_interval


def atom_sample(rng, n=200, below=0.4, atom=64.0):
    """60% of the values exactly on ``atom`` (local locks at ``N lam_c = 2N``), the rest
    spread below it: the population median is the atom itself."""
    k = int(round(below * n))
    return np.r_[rng.uniform(50.0, atom, k), np.full(n - k, atom)]


def test_atom_at_the_edge_gets_an_interval_with_width_and_an_se_that_is_not_zero():
    """40% below the atom, 60% on it, n = 50: the lower order statistic falls below the
    atom, so the interval has width and its SE is > 0."""
    x = atom_sample(np.random.default_rng(1), n=50)
    s = summarize_thresholds(x, seed=2)
    assert s.atom == pytest.approx(0.6)
    assert s.median == 64.0
    assert s.median_lo < 64.0 == s.median_hi
    assert s.median_se > 0
    assert s.median_se == pytest.approx((s.median_hi - s.median_lo) / (2 * 1.959964), rel=1e-6)
    assert (s.crossing_lo, s.crossing_hi) == (s.median_lo, s.median_hi)
    assert s.median_level >= 0.95


def test_atom_in_the_middle_is_a_point_interval():
    """35% below, n = 200: the bootstrap SE is exactly 0 and so is the interval's width
    (the median is the atom at 95%); the SE is 0 because the interval is a point."""
    x = atom_sample(np.random.default_rng(1), n=200, below=0.35)
    s = summarize_thresholds(x, seed=2)
    assert s.median_se_boot == 0.0
    assert s.median_lo == s.median_hi == 64.0 and s.median_se == 0.0


def test_interval_ranks_are_the_binomial_ones():
    x = np.arange(1.0, 101.0)  # x_(k) = k
    lo, hi, cov = median_interval(x)
    assert (lo, hi) == (40.0, 61.0)  # the textbook ranks for n = 100
    assert cov == pytest.approx(1 - 2 * stats.binom.cdf(39, 100, 0.5))
    assert cov >= 0.95
    lo, hi, cov = median_interval(np.arange(1.0, 4.0))  # n = 3: too few for 95%
    assert (lo, hi) == (1.0, 3.0) and cov == pytest.approx(0.75)


def test_interval_covers_the_median_on_an_atom():
    """Over replicates of the 60%-atom law the interval holds the median (64) at least
    95% of the time: distribution-free, ties and all."""
    rng = np.random.default_rng(3)
    hits = [(lambda lo, hi: lo <= 64.0 <= hi)(*median_interval(atom_sample(rng, n=50))[:2])
            for _ in range(400)]
    assert np.mean(hits) >= 0.95


def test_se_rules():
    assert median_se_from_interval(5.0, 4.0, 6.0) == pytest.approx(1 / 1.959964, rel=1e-6)
    assert median_se_from_interval(5.0, 4.0, np.inf) == pytest.approx(1 / 1.959964, rel=1e-6)
    assert np.isnan(median_se_from_interval(np.inf, 4.0, np.inf))
    assert median_se_from_interval(5.0, 5.0, 5.0) == 0.0  # a point interval: no width
    s = summarize_thresholds(np.r_[np.arange(10.0), np.full(30, np.inf)])
    assert s.median == np.inf and np.isnan(s.median_se)


def test_a_fit_names_the_points_it_drops(capsys):
    """Atom squarely in the middle: the interval is one point, the SE 0, and the
    extrapolation must say that it dropped that size."""
    from polycone import theory
    from studies.fss import _fit_extrapolation

    rng = np.random.default_rng(4)
    x = np.r_[rng.uniform(50, 64, 70), np.full(120, 64.0), rng.uniform(64, 70, 10)]
    s = summarize_thresholds(x)
    assert s.median_lo == s.median_hi == 64.0 and s.median_se == 0.0
    Ns = np.array([16, 32, 64, 128, 256])
    med = 6.83 + 3.0 / Ns
    per_n = pd.DataFrame({"N": Ns, "median": med, "median_se": [0.01, 0.01, s.median_se,
                                                                 0.01, 0.01]})
    out = _fit_extrapolation(per_n, "median", theory.N_lambda_c(), omega=1.0)
    assert out["dropped"] == [{"N": 64, "reason": "error 0.0 not finite and > 0"}]
    assert out["sizes"] == [16, 32, 128, 256]
    assert "dropped N=64" in capsys.readouterr().out
