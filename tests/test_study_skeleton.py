"""The study skeleton: every study has the same common flags, with one default seed."""

from __future__ import annotations

import ast
import os
from pathlib import Path

import pytest

from studies import _common
from studies.__main__ import STUDIES

ROOT = Path(__file__).resolve().parents[1]
#: Benchmarks that keep the default seed of their documented runs (``parser(seed=...)``),
#: so that those runs reproduce; they take the common flag all the same.
OWN_SEED = {"bench_tree": 1, "bench_edges": 7}


def _flags_added(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [a.value for n in ast.walk(tree) if isinstance(n, ast.Call)
            and isinstance(n.func, ast.Attribute) and n.func.attr == "add_argument"
            for a in n.args[:1] if isinstance(a, ast.Constant)]


def test_no_study_adds_a_common_flag_of_its_own():
    common = {"--seed", "--fresh", "--no-progress", "--blas-threads", "--out"}
    for name in STUDIES:
        own = set(_flags_added(ROOT / "studies" / f"{name}.py")) & common
        assert not own, f"{name} adds {own} itself"


@pytest.mark.parametrize("name", sorted(STUDIES))
def test_every_study_has_the_common_flags_and_the_one_seed(name, monkeypatch):
    """Each study's parser, caught as its main builds it, has the common flags."""
    import importlib

    seen = {}

    class Stop(Exception):
        pass

    def catch(self, args=None, namespace=None):
        seen["actions"] = {a.dest: a for a in self._actions}
        raise Stop

    monkeypatch.setattr(_common.StudyParser, "parse_args", catch)
    with pytest.raises(Stop):
        importlib.import_module(f"studies.{name}").main([])
    acts = seen["actions"]
    assert _common.SEED == 2018
    assert acts["seed"].default == OWN_SEED.get(name, _common.SEED)
    assert {"progress", "blas_threads"} <= set(acts)
    if "out" in acts:
        assert "fresh" in acts and acts["out"].default == Path("results") / name


def test_fresh_deletes_the_resumable_samples_only(tmp_path, monkeypatch):
    monkeypatch.delenv("TQDM_DISABLE", raising=False)
    (tmp_path / "samples").mkdir()
    (tmp_path / "samples" / "a.jsonl").write_text("{}\n")
    (tmp_path / "summary.parquet").write_text("keep")
    ap = _common.parser("x", None)
    args = ap.parse_args(["--out", str(tmp_path)])
    assert (tmp_path / "samples" / "a.jsonl").exists() and args.seed == _common.SEED
    ap.parse_args(["--out", str(tmp_path), "--fresh", "--no-progress", "--seed", "5"])
    assert not (tmp_path / "samples" / "a.jsonl").exists()
    assert (tmp_path / "summary.parquet").exists()
    assert os.environ.get("TQDM_DISABLE") == "1"


def test_blas_threads_are_limited(monkeypatch):
    from threadpoolctl import threadpool_info

    _common.parser("x", None, out=False).parse_args(["--blas-threads", "1"])
    blas = [p for p in threadpool_info() if p.get("user_api") == "blas"]
    assert all(p["num_threads"] == 1 for p in blas)


def test_report_ends_with_the_code_version(capsys, tmp_path):
    import time

    import pandas as pd

    from polycone._version import code_version

    _common.report(tmp_path, time.perf_counter(), ("t", pd.DataFrame({"N": [1, 2]}), ["N"]),
                   lines=("note",))
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "t" and out[-2] == "note"
    assert out[-1].startswith(f"wrote {tmp_path} in ") and f"(code {code_version()})" in out[-1]


def test_no_progress_silences_a_bar_asked_for_explicitly(monkeypatch, capsys):
    """``--no-progress`` sets TQDM_DISABLE; a library bar made with ``disable=False`` (a
    study passing ``progress=True`` on) must stay silent too, which tqdm alone does not do."""
    from ensembles._progress import tqdm

    monkeypatch.setenv("TQDM_DISABLE", "1")
    with tqdm(total=3, disable=False, desc="bar") as bar:
        off = bar.disable  # close() sets it, so read it inside
    assert off and "bar" not in capsys.readouterr().err
    monkeypatch.setenv("TQDM_DISABLE", "0")
    with tqdm(total=3, disable=False, desc="bar") as bar:
        off = bar.disable
    assert not off
