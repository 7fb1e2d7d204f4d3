"""Packaging: the version's single source, LICENSE, CITATION.cff, the console command."""

from __future__ import annotations

import importlib.metadata
import tomllib
from pathlib import Path

import pytest

import polycone
from polycone import _version
from studies import cli
from studies.__main__ import STUDIES

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_version_is_the_pyproject_version():
    assert polycone.__version__ == PYPROJECT["project"]["version"]


def test_version_prefers_the_metadata(monkeypatch):
    monkeypatch.setattr(importlib.metadata, "version", lambda name: "9.8.7")
    assert _version._version() == "9.8.7"


def test_version_falls_back_to_pyproject_then_unknown(monkeypatch, tmp_path):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "version", missing)
    assert _version._version() == PYPROJECT["project"]["version"]
    (tmp_path / "pyproject.toml").write_text('[project]\nname = "other"\nversion = "1"\n')
    assert _version._from_pyproject(tmp_path / "pyproject.toml") is None
    (tmp_path / "pyproject.toml").write_text("not toml [")
    assert _version._from_pyproject(tmp_path / "pyproject.toml") is None
    assert _version._from_pyproject(tmp_path / "absent.toml") is None


def test_license_is_mit():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License")
    assert "Copyright (c) 2026 the polycone developers" in text
    assert PYPROJECT["project"]["license"] == {"text": "MIT"}


def test_citation_cff_is_valid():
    yaml = pytest.importorskip("yaml")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0"
    for key in ("message", "title"):
        assert isinstance(cff[key], str) and cff[key].strip()
    assert cff["authors"] and all("name" in a or "family-names" in a for a in cff["authors"])
    assert str(cff["version"]) == PYPROJECT["project"]["version"]
    paper = cff["preferred-citation"]
    assert paper in cff["references"]
    assert paper["doi"] == "10.1103/PhysRevLett.120.158001"
    assert paper["journal"] == "Physical Review Letters"
    assert (paper["volume"], paper["start"], paper["year"]) == (120, 158001, 2018)
    assert [a["family-names"] for a in paper["authors"]] == ["Warren", "Ball", "Goldstein"]
    assert paper["title"] == "Why clothes don't fall apart: tension transmission in staple yarns"


def test_console_script_entry_point():
    assert PYPROJECT["project"]["scripts"] == {"polycone": "studies.cli:main"}
    assert "studies*" in PYPROJECT["tool"]["setuptools"]["packages"]["find"]["include"]


def test_cli_version(capsys):
    cli.main(["--version"])
    assert capsys.readouterr().out.strip() == f"polycone {polycone.__version__}"
    cli.main(["-V"])
    assert capsys.readouterr().out.strip() == f"polycone {polycone.__version__}"


@pytest.mark.parametrize("argv", [["--help"], ["-h"], []])
def test_cli_help_lists_every_study(argv, capsys):
    cli.main(argv)
    out = capsys.readouterr().out
    assert out.startswith("usage: polycone NAME")
    assert "--version" in out
    for name in STUDIES:
        assert f"  {name} " in out


def test_cli_study_help_names_the_command(capsys):
    from studies import _common

    with pytest.raises(SystemExit) as stop:
        cli.main(["threshold", "--help"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.startswith("usage: polycone threshold")
    assert _common.PROG == "python -m studies"  # restored for python -m studies


def test_cli_runs_a_study_as_python_m_studies_does(capsys):
    """Same study, same arguments: the same exit code and, up to the command's name,
    the same error (a flag error, refused before any work; the usage lines above it
    wrap differently with the shorter name)."""
    from studies.__main__ import main as python_m_studies

    outs = []
    for run in (cli.main, python_m_studies):
        with pytest.raises(SystemExit) as stop:
            run(["threshold", "--N", "0"])
        outs.append((stop.value.code, capsys.readouterr().err.strip().splitlines()[-1]))
    (code1, err1), (code2, err2) = outs
    assert code1 == code2 == 2
    assert err1.startswith("polycone threshold: error: argument --N")
    assert err1.replace("polycone threshold", "python -m studies threshold") == err2


def test_cli_unknown_study(capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["no_such_study"])
    assert stop.value.code == 2
    captured = capsys.readouterr()
    assert "threshold" in captured.out and "unknown study 'no_such_study'" in captured.err


def test_ci_runs_ruff_and_the_tests():
    text = (ROOT / ".ci" / "run").read_text()
    assert "ruff check ." in text and "python -m pytest -q" in text
