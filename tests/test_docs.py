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
DOCTEST_MODULES = ("polycone.networks", "polycone.builders", "polycone.netfiles",
                   "polycone.results", "polycone.lp", "polycone.lpmodel", "polycone.maxslack",
                   "polycone.edges", "polycone.polytope", "polycone.polytope_lp",
                   "polycone.failure", "polycone.cone", "polycone.naive",
                   "polycone.transforms", "polycone.thresholds", "polycone.ipm",
                   "polycone.slicelp", "polycone.extremality", "ensembles.chains.sampler",
                   "ensembles.chains.diagnostics", "ensembles.chains.kernels",
                   "ensembles.chains.polyhedra", "ensembles.chains.hitrun",
                   "ensembles.chains.results", "ensembles.chains.augmented",
                   "ensembles.disorder.runner",
                   "ensembles.disorder.fitting", "ensembles.disorder.quenched",
                   "ensembles.disorder.scaling", "ensembles.disorder.exponents")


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


def test_every_public_name_has_examples():
    """Every public function and class of both packages has an Examples section (so
    each API page shows it used)."""
    import inspect

    import ensembles
    import polycone

    missing = [f"{pkg.__name__}.{n}" for pkg in (polycone, ensembles) for n in pkg.__all__
               if not n.startswith("__") and (inspect.isclass(getattr(pkg, n))
                                              or inspect.isfunction(getattr(pkg, n)))
               and "Examples\n--------" not in (inspect.getdoc(getattr(pkg, n)) or "")]
    assert not missing, missing


def test_examples_using_backlinks(tmp_path):
    """"Examples using X" counts code, not prose: a call or import in a Python block,
    a class named there, a call in inline code; never a word in text or a table."""
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        import api_pages
    finally:
        sys.path.pop(0)
    (tmp_path / "tutorials").mkdir()
    (tmp_path / "reference").mkdir()
    (tmp_path / "tutorials" / "a.md").write_text(
        "# A\n\nThe threshold of a yarn.\n\n```{code-cell} python\nfrom polycone import (\n"
        "    yarn,\n    tension_cone)\nr = threshold(yarn(8, 6, 2))\nc: Cone = None\n```\n")
    (tmp_path / "tutorials" / "b.md").write_text(
        "# B\n\nCall `max_slack(net, lam)`; the `Cone` and r.threshold(x).\n\n"
        "```text\nCone  threshold(  yarn\n```\n")
    (tmp_path / "reference" / "api.md").write_text("```python\nthreshold(net)\n```\n")
    found = api_pages.uses(tmp_path, ["threshold", "yarn", "tension_cone", "Cone",
                                      "max_slack", "splice"])
    assert found == {"threshold": ["tutorials/a"], "yarn": ["tutorials/a"],
                     "tension_cone": ["tutorials/a"], "Cone": ["tutorials/a"],
                     "max_slack": ["tutorials/b"], "splice": []}
    # a result class is shown used where the function returning it is
    snippet = api_pages._snippet("ThresholdResult", ["tutorials/a"], ["threshold"], None)
    assert "returned by threshold" in snippet and ":doc:`/tutorials/a`" in snippet


def test_benchmark_figures_match_their_tables():
    """Each benchmark figure is drawn from a table of the page: every section the
    drawing script reads has its table and columns, and every figure the page shows
    exists."""
    import importlib.util
    import re

    spec = importlib.util.spec_from_file_location(
        "bench_tables", ROOT / "docs" / "figures" / "bench_tables.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.num("**3.6x**") == 3.6 and bench.num("10^4") == 1e4
    assert bench.num("1.40e6 (0.43)") == 1.4e6 and bench.paren("1.40e6 (0.43)") == 0.43
    assert bench.num("32 (159)") == 32 and bench.num("") != bench.num("")  # NaN
    for section, column in [("Thresholds against the naive LP", "naive median s"),
                            ("Yarn thresholds", "HiGHS route s"), ("Random edges", "rays/s"),
                            ("Yarn move sets", "ESS / sweep"),
                            ("Yarn convergence times", "converged in 60 s"),
                            ("Long self-coupled fibres", "spread"),
                            ("Chains at their speed limit", "steps per s (spread)"),
                            ("The main job", "wall seconds")]:
        rows = bench.tables(section)[0]
        assert rows and column in rows[0], section
    page = (ROOT / "docs" / "benchmarks.md").read_text()
    for fig in re.findall(r"```\{figure\} (\S+)", page):
        assert (ROOT / "docs" / fig).exists(), fig
