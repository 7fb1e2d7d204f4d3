"""One vocabulary: every result's ``record()`` and every study table use only the names
of :mod:`polycone.vocabulary`."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from polycone import vocabulary as V

ROOT = Path(__file__).resolve().parents[1]

#: Studies whose tables are not yet written through save_table (some of their columns,
#: such as the benchmarks' rates, are not in the vocabulary yet): still to do.
NOT_YET = {
    "yarn_slack.py",
}


def _assert_vocabulary(names, where):
    bad = V.unknown_columns(names)
    assert not bad, f"{where}: names outside polycone.vocabulary: {bad}"


# -- the module ------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["lam_c", "N_lam_c", "order_parameter_se", "strength_mean",
                                  "N_lam_c_lo95", "solve_seconds", "sampling_seconds",
                                  "order_parameter_12", "task_seconds", "seconds_median"])
def test_vocabulary_names(name):
    assert V.is_column(name)


@pytest.mark.parametrize("name", ["N_lam", "wall_seconds", "cpu_seconds", "epsilon", "slack",
                                  "lp_slack", "seconds_setup", "seconds_sampling", "profile_x",
                                  "order_parameter_x", "bogus_seconds", "lam_c_bogus"])
def test_old_and_unknown_names_are_refused(name):
    assert not V.is_column(name)


def test_every_renamed_name_is_refused_and_its_new_name_is_known():
    for old, new in V.RENAMED.items():
        assert not V.is_column(old.split()[0]), old
        assert V.is_column(new), new


def test_check_columns_names_the_bad_column_and_its_new_name():
    with pytest.raises(ValueError, match=r"N_lam.*N_lam -> N_lam_c"):
        V.check_columns(["N", "N_lam"], where="t")
    V.check_columns(["N", "N_lam_c", "seconds"])


def test_fit_defaults_are_the_table_columns():
    """The fits read the studies' tables without renaming."""
    from ensembles.disorder import exponents, fitting, fixed_effects

    for fn in (fixed_effects.fit_power_law_fixed_effects, fitting.bootstrap_power_law,
               exponents.local_exponents):
        assert inspect.signature(fn).parameters["columns"].default == V.FIT_COLUMNS
    _assert_vocabulary(V.FIT_COLUMNS, "FIT_COLUMNS")


# -- the results -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def small():
    from polycone import threshold, yarn

    net = yarn(8, 4, 2, sigma=0.3, seed=3)
    return net, threshold(net).lam


def test_lp_results_records(small):
    from polycone import (
        max_slack,
        naive_threshold,
        progressive_failure,
        random_edges,
        strength,
        threshold,
    )

    net, lam_c = small
    results = [threshold(net), naive_threshold(net), max_slack(net, 2 * lam_c),
               strength(net, 2 * lam_c), progressive_failure(net, 2 * lam_c, seed=0),
               random_edges(net, 2 * lam_c, 3, seed=0)]
    for r in results:
        rec = r.record()
        _assert_vocabulary(rec, type(r).__name__)
        assert "seconds" in rec, type(r).__name__


def test_result_base_fields(small):
    from polycone import max_slack, naive_threshold, progressive_failure, strength
    from polycone.results import Result

    net, lam_c = small
    for r in (naive_threshold(net), max_slack(net, 2 * lam_c), strength(net, 2 * lam_c),
              progressive_failure(net, 2 * lam_c, seed=0)):
        assert isinstance(r, Result)
        assert r.status in r.MESSAGES and r.message == r.MESSAGES[r.status]
        assert r.success and r.seconds > 0 and r.n_solves >= 1
        rec = r.record()
        assert list(rec)[:4] == ["status", "success", "seconds", "n_solves"]
    assert strength(net, 0.5 * lam_c).status == "unlocked"


def test_max_slack_old_names_warn(small):
    from polycone import max_slack

    net, lam_c = small
    r = max_slack(net, 2 * lam_c)
    with pytest.warns(DeprecationWarning, match="order_parameter"):
        assert r.slack == r.order_parameter
    with pytest.warns(DeprecationWarning, match="lp_order_parameter"):
        assert r.lp_slack == r.lp_order_parameter


def test_max_entropy_record():
    from ensembles.chains.sampler import max_entropy_slack
    from polycone import self_coupled_fiber, threshold

    net = self_coupled_fiber(24, seed=1)
    r = max_entropy_slack(net, 2 * threshold(net).lam, target_rel_mcse=None, max_seconds=1.0,
                          seed=0, max_draws=400, min_draws=100)
    rec = r.record()
    _assert_vocabulary(rec, "MaxEntropyResult")
    assert rec["status"] in ("converged", "stopped") and rec["n_solves"] == 0
    assert rec["sampling_seconds"] == r.seconds_sampling


def test_task_records_use_the_vocabulary():
    from ensembles.disorder import tasks
    from polycone.seeds import sample_seed

    s = sample_seed(7, 0)
    y = {"N": 6, "m": 4, "r": 2, "sigma": 0.0, "variant": "baseline", "symmetrized": False,
         "distribution": "uniform"}
    for rec in (tasks.yarn_threshold(y, s), tasks.self_coupled_threshold({"N": 16}, s),
                tasks.self_coupled_max_slack({"N": 16, "eps_lo": 0.1, "eps_hi": 1.0,
                                              "per_decade": 2}, s)):
        _assert_vocabulary(rec, "task record")


# -- the study tables ------------------------------------------------------------------
def _calls(path: Path, attr: str) -> list[int]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Call)
            and isinstance(n.func, ast.Attribute) and n.func.attr == attr]


def test_studies_write_tables_only_through_save_table():
    """``save_table`` checks the columns; no study writes a table around it."""
    for path in sorted((ROOT / "studies").glob("*.py")):
        lines = _calls(path, "to_parquet") + _calls(path, "to_csv")
        if path.name in NOT_YET:
            continue
        if path.name == "_common.py":
            assert len(lines) == 2  # save_table itself (parquet and csv)
            continue
        assert not lines, f"{path.name}: table written without save_table at lines {lines}"


def test_save_table_refuses_a_column_outside_the_vocabulary(tmp_path):
    from studies._common import save_table

    with pytest.raises(ValueError, match="cpu_seconds -> task_seconds"):
        save_table(pd.DataFrame({"N": [1], "cpu_seconds": [1.0]}), tmp_path / "t.parquet")
    assert not (tmp_path / "t.parquet").exists()
    save_table(pd.DataFrame({"N": [1], "task_seconds": [1.0]}), tmp_path / "t.parquet")
    assert list(pd.read_parquet(tmp_path / "t.parquet").columns) == ["N", "task_seconds"]


@pytest.mark.slow  # the theory study's quick mode: over 20 s on a busy machine
def test_theory_study_tables(tmp_path):
    from studies import theory

    theory.main(["--quick", "--out", str(tmp_path)])
    for f in sorted(tmp_path.glob("*.parquet")):
        _assert_vocabulary(pd.read_parquet(f).columns, f.name)
    assert np.isfinite(pd.read_parquet(tmp_path / "curves.parquet").order_parameter).any()


def test_stored_tables_use_the_vocabulary():
    """The tables kept in ``studies/results`` (parquet, csv) have vocabulary columns."""
    stored = sorted((ROOT / "studies" / "results").rglob("*.parquet")) + sorted(
        (ROOT / "studies" / "results").rglob("*.csv"))
    assert stored
    for f in stored:
        cols = (pd.read_parquet(f) if f.suffix == ".parquet" else pd.read_csv(f, nrows=1)).columns
        _assert_vocabulary(cols, f.name)
