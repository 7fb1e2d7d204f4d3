"""ThresholdResult and HitRunResult have the one result shape (polycone.results.Result):
status, message, success, seconds, n_solves and a record() in the vocabulary; renamed
attributes warn and give the new value."""

import math

import numpy as np
import pytest

from ensembles import sample_exponential, sample_uniform
from polycone import self_coupled_fiber, threshold, yarn
from polycone.results import Result
from polycone.vocabulary import is_column

COMMON = ["status", "success", "seconds", "n_solves"]


def _square():
    return np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]]), np.array([1.0, 0, 1, 0])


def test_threshold_result_is_a_result():
    r = threshold(yarn(16, 6, 2, seed=1))
    assert isinstance(r, Result)
    assert r.status == "locked" and r.resolved and r.success
    assert r.message == r.MESSAGES["locked"] + ", proven"
    rec = r.record()
    assert list(rec)[:4] == COMMON and all(is_column(k) for k in rec)
    assert rec["lam_c"] == r.lam and rec["n_solves"] == r.n_solves >= 1
    assert rec["seconds"] == r.seconds > 0 and rec["seed"] == 1


def test_an_unproven_threshold_is_no_success_and_says_its_bracket():
    # a Perron bracket asked for rtol = 1e-15 closes only to the soft gap: unresolved
    r = threshold(self_coupled_fiber(200, sigma=0.5, seed=3), method="perron", rtol=1e-15)
    assert r.status == "locked" and not r.resolved
    assert not r.success and r.record()["success"] is False
    assert "not proven" in r.message and repr(r.lower) in r.message and repr(r.lam) in r.message


def test_never_locks_is_a_proven_answer():
    r = threshold(yarn(4, 6, 2, seed=3))
    assert r.status == "never_locks" and math.isinf(r.record()["lam_c"])
    assert r.success and r.message.startswith(r.MESSAGES["never_locks"])


def test_hitrun_result_is_a_result():
    G, h = _square()
    r = sample_uniform(G, h, n_draws=50, n_chains=3, thin=2, burn=1, seed=0)
    assert isinstance(r, Result)
    assert r.status == "sampled" and r.success and r.n_solves == 0
    assert r.message == r.MESSAGES["sampled"]
    rec = r.record()
    assert list(rec)[:4] == COMMON and all(is_column(k) for k in rec)
    assert rec["law"] == "uniform" and rec["n_chains"] == 3 and rec["n_draws"] == 50
    assert rec["n_warmup"] == 1 and rec["thin"] == 2
    assert rec["n_steps"] == int(r.n_steps.sum()) == 3 * (50 + 1) * 2
    assert rec["seconds"] >= rec["sampling_seconds"] > 0
    e = sample_exponential(-np.eye(2), np.zeros(2), np.array([1.0, 2.0]), n_draws=20,
                           n_chains=1, seed=1)
    assert e.record()["law"] == "exponential" and e.law == "exponential"


def test_hitrun_out_of_bounds_is_no_success():
    # oob_tol < 0 counts every step within |oob_tol| of a facet as out of bounds
    G, h = _square()
    r = sample_uniform(G, h, n_draws=20, n_chains=1, seed=0, oob_tol=-10.0)
    assert int(r.n_out_of_bounds.sum()) > 0
    assert r.status == "out_of_bounds" and not r.success
    assert r.record()["n_out_of_bounds"] == int(r.n_out_of_bounds.sum())


def test_hitrun_renamed_attributes_warn():
    G, h = _square()
    r = sample_uniform(G, h, n_draws=10, n_chains=1, seed=0)
    with pytest.warns(DeprecationWarning, match=r"\.law"):
        assert r.target == r.law == "uniform"
    with pytest.warns(DeprecationWarning, match=r"\.seconds"):
        assert r.wall_seconds == r.seconds
