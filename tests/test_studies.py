"""Every registered study imports, and its ``--help`` names it as ``python -m studies NAME``."""

import importlib

import pytest

from studies.__main__ import STUDIES


@pytest.mark.parametrize("name", sorted(STUDIES))
def test_help(name, capsys):
    with pytest.raises(SystemExit) as stop:
        importlib.import_module(f"studies.{name}").main(["--help"])
    assert stop.value.code == 0
    assert f"python -m studies {name}" in capsys.readouterr().out


def test_unknown_study_is_refused(capsys):
    from studies.__main__ import main

    with pytest.raises(SystemExit) as stop:
        main(["no_such_study"])
    assert stop.value.code == 2
    assert "threshold" in capsys.readouterr().out


def test_figure_helpers_write_a_png(tmp_path):
    from studies._common import figure, save

    fig, axes = figure(2, (4, 2))
    axes[0].plot([0, 1], [1, 0])
    path = save(fig, tmp_path / "f.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_parser_output_folder_defaults_to_the_study_name():
    from pathlib import Path

    from studies._common import parser

    assert parser("fss", None).parse_args([]).out == Path("results/fss")
    assert parser("fss", None).parse_args(["--out", "x"]).out == Path("x")
    assert not hasattr(parser("bench_theory", None, out=False).parse_args([]), "out")
