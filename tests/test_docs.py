"""The documentation site builds from the tree with warnings as errors and nitpicky
cross-references, its tutorials executed (the command the README names)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_site_builds_with_warnings_as_errors(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("myst_nb")
    out = tmp_path / "html"
    run = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-n", "-q", "-b", "html",
         "-d", str(tmp_path / "doctrees"), str(ROOT / "docs"), str(out)],
        capture_output=True, text=True, cwd=ROOT, timeout=1200)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-4000:]
    pages = list(out.rglob("*.html"))
    assert len(pages) > 50 and (out / "index.html").exists()
    tutorials = sorted((out / "tutorials").glob("0*.html"))
    assert len(tutorials) >= 5
    # every executed tutorial shows output cells, none an error
    for page in tutorials:
        html = page.read_text()
        assert "cell_output" in html and "Traceback" not in html, page.name
    shutil.rmtree(tmp_path / "doctrees", ignore_errors=True)


#: Modules whose docstrings have Examples sections (each run as a doctest, < 2 s apiece).
DOCTEST_MODULES = ("polycone.builders", "polycone.netfiles", "polycone.lp", "polycone.maxslack",
                   "polycone.edges",
                   "polycone.polytope", "polycone.failure", "polycone.cone", "polycone.naive",
                   "polycone.transforms", "ensembles.chains.sampler",
                   "ensembles.chains.diagnostics", "ensembles.disorder.runner",
                   "ensembles.disorder.fitting", "ensembles.disorder.quenched",
                   "ensembles.disorder.scaling")


@pytest.mark.parametrize("name", DOCTEST_MODULES)
def test_docstring_examples_run(name):
    """The examples in the docstrings run as doctests."""
    import doctest
    import importlib

    module = importlib.import_module(name)
    res = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert res.attempted > 0 and res.failed == 0, module.__name__


def test_public_examples_are_tested():
    """Every public name with an Examples section lives in a module run above, so no
    example goes stale untested."""
    import inspect

    import ensembles
    import polycone

    untested = []
    for pkg in (polycone, ensembles):
        for n in pkg.__all__:
            obj = getattr(pkg, n)
            doc = inspect.getdoc(obj) or ""
            if ("Examples\n--------" in doc and getattr(obj, "__module__", None)
                    not in DOCTEST_MODULES):
                untested.append(f"{pkg.__name__}.{n} ({obj.__module__})")
    assert not untested, untested
