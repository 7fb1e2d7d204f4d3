"""The threshold study end to end: determinism, and resume after an interruption."""

import pandas as pd
import pytest

from studies import threshold as study

ARGS = ["--N", "6", "10", "--samples", "12", "--workers", "1", "--seed", "5", "--no-variants"]
TIMING = ["seconds", "task_seconds"]


def _run(out):
    study.main(ARGS + ["--out", str(out), "--quick"])
    samples = pd.read_parquet(out / "samples.parquet")
    summary = pd.read_parquet(out / "summary.parquet")
    return samples, summary


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("ref"))


def test_same_seed_same_tables(reference, tmp_path):
    samples, summary = _run(tmp_path)
    ref_samples, ref_summary = reference
    pd.testing.assert_frame_equal(samples.drop(columns=TIMING, errors="ignore"),
                                  ref_samples.drop(columns=TIMING, errors="ignore"))
    pd.testing.assert_frame_equal(summary.drop(columns=TIMING, errors="ignore"),
                                  ref_summary.drop(columns=TIMING, errors="ignore"))
    assert samples.attrs["root_seed"] == 5 and "polycone" in samples.attrs["versions"]


def test_interrupted_run_resumes_to_the_same_table(reference, tmp_path):
    _run(tmp_path)
    for f in (tmp_path / "samples").glob("*.jsonl"):
        lines = f.read_text().splitlines(keepends=True)
        f.write_text("".join(lines[:5]) + lines[5][: len(lines[5]) // 2])  # cut mid-line
    samples, _ = _run(tmp_path)
    pd.testing.assert_frame_equal(samples.drop(columns=TIMING, errors="ignore"),
                                  reference[0].drop(columns=TIMING, errors="ignore"))


def test_mean_field_line_is_the_theory_value():
    """The figure's mean-field line is ``theory.N_lambda_c()`` itself, not a rounded copy."""
    import inspect

    from polycone import theory

    assert study.MEAN_FIELD == theory.N_lambda_c()
    assert "6.832" not in inspect.getsource(study)
