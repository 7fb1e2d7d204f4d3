"""Write the API reference page from the package-level public names, grouped by task.

The page lists ``polycone.__all__`` and ``ensembles.__all__`` (re-exports of polycone
names left out) in autosummary tables, one table per task of :data:`GROUPS` and one
stub page per name, so the reference documents ``polycone.threshold`` and
``ensembles.MaxEntropySampler`` wherever the code behind them lives. A public name that
no group claims lands in "Other names" at the end, so a new name shows up at once and
can then be given its group.

Each stub page ends with "Examples using X": the tutorials, how-tos, findings and
gallery pages whose code (code cells, code blocks, inline code) calls or imports the
name, found by scanning the sources (:func:`uses`); the autosummary templates include
one generated snippet per name from ``docs/reference/_uses/``. A name no page uses
links to its group's teaching pages instead. Run by ``docs/conf.py``.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path

INTRO = """\
# API

Everything public is importable from the two packages: `from polycone import ...` and
`from ensembles import ...`; these are the names documented here (their `__all__`), and
the paths that stay valid when modules are split or moved. The names are grouped by
what they are for; where each lives today is in {doc}`layout`. Every page shows the
name used (its Examples, run as doctests) and ends with the tutorials, how-tos and
findings whose code uses it. Generated from the docstrings (`docs/api_pages.py`).
"""

#: task -> (what it is for, with the page that teaches it; names, in reading order).
GROUPS: dict[str, tuple[str, list[str]]] = {
    "Networks": (
        "Build or draw a contact network, and rewrite it without changing its physics "
        "({doc}`/tutorials/01_first_threshold`, {doc}`/model`).",
        ["ContactNetwork", "yarn", "self_coupled_fiber", "splice", "FiberType",
         "draw_xi", "draw_lengths", "length_pmf", "disjoint_union", "relabel_fibers",
         "reverse_fibers", "shuffle_contacts", "swap_sides", "scale_xi", "NetworkError"]),
    "Thresholds": (
        "The critical transfer coefficient of a network, certified, and the cone it is "
        "computed on ({doc}`/tutorials/01_first_threshold`, "
        "{doc}`/explanation/thresholds`).",
        ["threshold", "ThresholdResult", "tension_cone", "Cone", "ConeCheck",
         "ContactResiduals", "ipm_threshold", "IPMUnresolved", "naive_threshold",
         "NaiveThresholdResult", "LPError"]),
    "Supercritical states": (
        "Tension states above the threshold by linear programming: max slack and random "
        "extreme rays ({doc}`/tutorials/02_supercritical`).",
        ["max_slack", "MaxSlackResult", "slack_bound", "random_edges", "EdgeSample",
         "edge_rank", "SliceLP", "MaxSlackLP"]),
    "Sampling": (
        "The max-entropy (uniform) law on the tension polytope, its kernels and a "
        "generic hit-and-run sampler ({doc}`/tutorials/03_max_entropy`, "
        "{doc}`/explanation/sampling`, {doc}`/howto/kernels`).",
        ["MaxEntropySampler", "max_entropy_slack", "MaxEntropyResult", "Observable",
         "tension_polytope", "TensionPolytope", "PolytopeError", "make_kernel", "Kernel",
         "GibbsKernel", "CoordinateKernel", "ChainState", "sample_uniform",
         "sample_exponential", "HitRunResult", "chebyshev_center", "ChebyshevCenter"]),
    "Diagnostics": (
        "Monte Carlo errors of chain averages: R-hat, effective sample size, MCSE "
        "({doc}`/tutorials/03_max_entropy`).",
        ["summarize", "ChainSummary", "split_rhat", "nested_rhat", "ess_bulk", "ess_mean",
         "mcse_mean"]),
    "Ensembles": (
        "Many disorder samples, resumable, on local processes or a cluster, and "
        "threshold statistics over them ({doc}`/tutorials/04_ensembles`, "
        "{doc}`/howto/cluster`).",
        ["run_ensemble", "read_results", "summarize_thresholds", "ThresholdSummary",
         "locking_curve"]),
    "Fitting and scaling": (
        "Power laws with errors, local exponents and finite-size scaling "
        "({doc}`/tutorials/05_exponents`).",
        ["fit_power_law", "PowerLawFit", "bootstrap_power_law", "BootstrapFit",
         "window_scan", "local_exponents", "extrapolate", "extrapolate_exponent",
         "ExtrapolationResult", "threshold_widths", "fit_width", "WidthFit", "collapse",
         "collapse_quality", "collapsed_frame", "CollapseResult", "compare",
         "Comparison"]),
    "Strength and failure": (
        "The load a yarn carries and how it fails, element by element "
        "({doc}`/howto/blends_failure`).",
        ["strength", "StrengthResult", "StrengthLP", "progressive_failure",
         "FailureResult", "break_element"]),
    "Linear programs": (
        "The one LP model layer every LP of the library is built and solved by: "
        "checked options, default tolerances, the retry rule, statuses in words "
        "({doc}`/explanation/lp_layer`).",
        ["LPModel", "LPSolve", "LPInfeasible", "LPUnbounded", "LPLimitReached",
         "LPSolverFailed"]),
    "Files": (
        "Networks to and from CSV files ({doc}`/howto/network_files`, "
        "{doc}`/reference/formats`).",
        ["read_network", "write_network"]),
}


def _public() -> dict[str, str]:
    """name -> package, for every documented public name."""
    import ensembles
    import polycone

    names = {n: "polycone" for n in polycone.__all__ if not n.startswith("__")}
    for n in ensembles.__all__:
        if not (n in names and getattr(ensembles, n) is getattr(polycone, n)):
            names.setdefault(n, "ensembles")
    return names


def _table(rows: list[tuple[str, str]]) -> str:
    """One autosummary table per run of names from one package, each under that
    package as current module (so the summaries' references resolve)."""
    lines = ["```{eval-rst}"]
    k = 0
    while k < len(rows):
        pkg = rows[k][1]
        run = []
        while k < len(rows) and rows[k][1] == pkg:
            run.append(rows[k][0])
            k += 1
        lines += [f".. currentmodule:: {pkg}", "", f"From ``{pkg}``:", "",
                  ".. autosummary::", "   :toctree: generated", "   :nosignatures:", ""]
        lines += [f"   {n}" for n in run] + [""]
    return "\n".join(lines) + "```\n"


def _kind(obj) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    return "function"


def page() -> str:
    """The page's Markdown."""
    import importlib

    public = _public()
    out, claimed = [INTRO], set()
    for title, (what, names) in GROUPS.items():
        rows = [(n, public[n]) for n in names if n in public]
        claimed.update(n for n, _ in rows)
        if rows:
            out.append(f"## {title}\n\n{what}\n\n{_table(rows)}")
    other = sorted((n for n in public if n not in claimed), key=str.lower)
    if other:
        rows = sorted(((n, public[n]) for n in other),
                      key=lambda r: _kind(getattr(importlib.import_module(r[1]), r[0])))
        out.append("## Other names\n\nPublic, but not yet given a group (`GROUPS` in "
                   f"`docs/api_pages.py`).\n\n{_table(rows)}")
    return "\n".join(out)


#: Pages scanned for uses, relative to ``docs/``: the generated reference pages, the
#: changelog and the notes on code layout name everything and teach nothing.
SKIP = ("_build", "jupyter_execute", "reference/api.md", "reference/cli.md",
        "reference/generated", "reference/_uses", "reference/layout.md", "changelog.md",
        "bibliography.md", "developer.md")

_FENCE = re.compile(r"^\s*(`{3,}|~{3,})\s*(\S*)")
_INLINE = re.compile(r"``?([^`]+)``?")
_IMPORT = re.compile(r"\b(?:from\s+(?:polycone|ensembles)[\w.]*\s+import|import\s+"
                     r"(?:polycone|ensembles))\b(.*)")
#: Info strings of the fenced blocks that hold Python (others hold tables, shells).
_PYTHON = ("{code-cell}", "python", "py", "pycon", "ipython", "python3")


def _code(text: str) -> tuple[list[str], list[str]]:
    """The code of a Markdown page: the lines of its Python blocks (code cells
    included), with an import's parenthesized names on one line, and its inline
    code spans."""
    block, inline, fence = [], [], None
    for line in text.splitlines():
        m = _FENCE.match(line)
        if m and fence is None:
            fence = m.group(2).lower() or "-"
        elif m and not m.group(2):
            fence = None
        elif fence is not None:
            if fence in _PYTHON:
                block.append(line)
        else:
            inline += _INLINE.findall(line)
    joined = re.sub(r"\(([^()]*)\)", lambda m: "(" + " ".join(m.group(1).split()) + ")",
                    "\n".join(block))
    return joined.splitlines(), inline


def _used(name: str, code: tuple[list[str], list[str]]) -> bool:
    """``name`` called or imported in a Python block (a class, a capitalized name:
    named there), or called in inline code."""
    word = rf"(?<![\w.]){re.escape(name)}\b"
    call, named = re.compile(word + r"\s*\("), re.compile(word)
    block, inline = code
    for line in block:
        imp = _IMPORT.search(line)
        if (call.search(line) or (imp and named.search(imp.group(1)))
                or (name[:1].isupper() and named.search(line))):
            return True
    return any(call.search(span) for span in inline)


def uses(docs: str | Path, names: list[str] | None = None) -> dict[str, list[str]]:
    """name -> the documents (``"tutorials/01_first_threshold"``, sorted) whose code
    uses it, over every Markdown page under ``docs`` outside :data:`SKIP`."""
    docs = Path(docs)
    names = list(_public()) if names is None else names
    pages = {}
    for path in sorted(docs.rglob("*.md")):
        rel = path.relative_to(docs).as_posix()
        if not any(rel == s or rel.startswith(s + "/") for s in SKIP):
            pages[rel[:-3]] = _code(path.read_text())
    return {n: [doc for doc, code in pages.items() if _used(n, code)] for n in names}


#: Page kinds in the order a reader wants them: teaching first, then results.
_KINDS = ("tutorials/", "howto/", "explanation/", "gallery/", "findings/")


def _reading_order(doc: str) -> tuple[int, str]:
    return next((k for k, kind in enumerate(_KINDS) if doc.startswith(kind)), len(_KINDS)), doc


def _returned_by(public: dict[str, str]) -> dict[str, list[str]]:
    """class name -> the public functions annotated to return it (so a result class
    is shown used wherever the function that makes it is)."""
    import importlib

    out: dict[str, list[str]] = {}
    for name, pkg in public.items():
        obj = getattr(importlib.import_module(pkg), name)
        if inspect.isfunction(obj):
            ret = str(inspect.signature(obj).return_annotation)
            if ret in public and ret != name:
                out.setdefault(ret, []).append(name)
    return out


def _snippet(name: str, docs: list[str], via: list[str], group: str | None) -> str:
    """The reStructuredText that ends the stub page of ``name``."""
    if docs:
        by = (" (returned by " + ", ".join(via) + ")") if via else ""
        return (f".. rubric:: Examples using {name}{by}\n\n"
                + "".join(f"* :doc:`/{d}`\n" for d in docs))
    if group is None:
        return ""
    pages = re.findall(r"\{doc\}`(/[^`]+)`", GROUPS[group][0])
    return (f".. rubric:: Where {name} is taught\n\nNo page uses it in code yet; "
            f"its group ({group}) is taught in:\n\n"
            + "".join(f"* :doc:`{d}`\n" for d in pages))


def write_uses(docs: str | Path) -> Path:
    """One snippet per public name, ``docs/reference/_uses/<package>.<name>.rst``,
    included by the stub templates (written only where changed, so an unchanged
    build reads no new source)."""
    docs = Path(docs)
    out = docs / "reference" / "_uses"
    out.mkdir(parents=True, exist_ok=True)
    public = _public()
    found = uses(docs, list(public))
    returned = _returned_by(public)
    group_of = {n: g for g, (_, names) in GROUPS.items() for n in names}
    for name in public:
        via = [f for f in returned.get(name, []) if found[f]] if not found[name] else []
        docs_of = sorted(set(found[name]).union(*(found[f] for f in via)), key=_reading_order)
        f = out / f"{public[name]}.{name}.rst"
        text = _snippet(name, docs_of, via, group_of.get(name))
        if not f.exists() or f.read_text() != text:
            f.write_text(text)
    return out


def build(out: str | Path) -> Path:
    text = page()
    out = Path(out)
    if not out.exists() or out.read_text() != text:
        out.write_text(text)
    write_uses(out.parent.parent)
    return out
