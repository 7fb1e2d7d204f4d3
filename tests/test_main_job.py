"""The main job (``polycone paper --quick``) runs end to end in a tiny mode.

Every part of :data:`studies.paper.PARTS` runs in process (``--workers 1``), in its quick
mode with its :data:`MODES` quick values replaced by the tiny ones below, into
``tmp_path``: every table goes through ``save_table`` (so a column outside the
vocabulary raises), ``fss`` and ``error_time`` read the tables of the parts before them
(so a renamed column they read raises), and the report must have every part's section.
The numbers are not checked (too few samples to mean anything): the parts' own tests
do that. Two breaks of this kind once passed the whole suite and broke the main job.
"""

from __future__ import annotations

import pytest

from studies import paper

#: part -> the quick values it runs with here (settings not named keep their quick value)
TINY: dict[str, dict[str, object]] = {
    "theory": {"n_stretch": 5, "n_max": 3},
    "threshold": {"N": [4, 8], "samples": 4, "samples_large": 4, "variant_N": [8],
                  "variant_samples": 3},
    "profile": {"N": 16, "samples": 3},
    "slack": {"N": 100, "eps_points": 3, "yarn_N": [8], "yarn_eps": [1.0], "yarn_samples": 1,
              "edges": 4, "mf_per_decade": 1},
    "max_entropy": {"N": 40, "eps": [0.1, 1.0, 10.0], "target": 5e-2, "budget": 0.3},
    "fss": {"N": [8, 16, 32], "samples": 6, "collapse_N": [40, 80], "collapse_samples": 2,
            "collapse_eps_points": 5},
    "error_time": {"thresholds": 8, "edges": 8, "fibre_N": 40},
    "beta": {"N": [60, 120], "samples": 1, "slack_samples": 2, "eps_lo": 0.1,
             "per_decade": 1, "target": 5e-2, "budget": 0.3},
    "me_profile": {"N": 40, "yarn_N": 8, "eps": [1.0], "seconds": 0.3, "yarn_seconds": 0.3},
    "yarn_slack": {"N": [8, 16], "samples": [2], "eps": [1.0], "edges": 4, "me_seconds": 0.3,
                   "sc_N": 40, "sc_me_eps": [1.0]},
    "long_fibre": {"N": [200, 400, 800], "samples": [6]},
}


def _tiny_modes(monkeypatch) -> None:
    import importlib

    for name, values in TINY.items():
        module = importlib.import_module(f"studies.{PARTS_MODULE[name]}")
        modes = dict(module.MODES)
        for key, quick in values.items():
            assert key in modes, f"{name}: no setting {key!r} in its MODES"
            modes[key] = (quick, *modes[key][1:])
        monkeypatch.setattr(module, "MODES", modes)


PARTS_MODULE = {name: module for name, (module, _, _) in paper.PARTS.items()}


def test_tiny_modes_name_every_part():
    assert set(TINY) == set(paper.PARTS)


#: the parts the default suite runs: the ones that read other parts' tables (fss,
#: error_time) and the parts they read; the slow test runs every part
READERS = ["theory", "threshold", "slack", "max_entropy", "fss", "error_time"]


def _run_job(tmp_path, monkeypatch, only: list[str]) -> str:
    _tiny_modes(monkeypatch)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    flags = paper._flags  # every part in this process: --workers 1 where it has the flag
    monkeypatch.setattr(paper, "_flags", lambda name, args, pooled: flags(name, args, True))
    out = tmp_path / "paper"
    paper.main(["--quick", "--workers", "1", "--no-progress", "--out", str(out),
                "--only", ",".join(only)])
    report = (out / "report.md").read_text()
    for name in only:
        assert f"## {name}: " in report, name
        assert (out / name).is_dir() and any((out / name).iterdir()), name
    assert "Traceback" not in report and "None" not in report
    return report


def test_the_main_job_parts_that_read_other_parts(tmp_path, monkeypatch):
    assert set(READERS) >= {p for name in READERS for p in paper._needs(name)} | {"fss"}
    _run_job(tmp_path, monkeypatch, READERS)


@pytest.mark.slow
def test_the_main_job_runs_every_part_and_writes_the_report(tmp_path, monkeypatch):
    report = _run_job(tmp_path, monkeypatch, list(paper.PARTS))
    assert report.count("\n## ") == len(paper.PARTS) + 1  # and Table I


def test_theory_lines_say_never_instead_of_none(tmp_path):
    import json

    summary = {"x0": 0.924, "Lambda_c": 3.416, "N_lambda_c": 6.83,
               "eq3_departure_epsilon": {"0.01": 0.323, "0.1": None},
               "eq3_over_exact_limit": 1.08209}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    line = paper._theory_lines(tmp_path)[1]
    assert "None" not in line
    assert "by 1% at epsilon = 0.323, by 10% never" in line and "8.2%" in line
