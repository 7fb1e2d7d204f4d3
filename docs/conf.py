"""Sphinx configuration of the polycone documentation.

Build (from the repository root)::

    pip install ".[docs]" && sphinx-build -W --keep-going -n -b html docs docs/_build/html

Generated at build time (not committed): ``docs/gallery/`` (from ``studies/results/``,
by ``docs/gallery.py``), ``docs/reference/cli.md`` (every study's ``--help``, by
``docs/cli_pages.py``), ``docs/reference/api.md`` and the "Examples using" snippets
``docs/reference/_uses/`` (by ``docs/api_pages.py``) and ``docs/reference/generated/``
(autosummary stubs).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS))
# the tutorials' kernels import the checkout's packages, installed or not
os.environ["PYTHONPATH"] = os.pathsep.join(
    [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])
# one BLAS thread and no numba thread pool inside the tutorials (2-core machines)
for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import api_pages  # noqa: E402
import cli_pages  # noqa: E402
import gallery  # noqa: E402

from polycone import __version__  # noqa: E402

gallery.build(DOCS / "gallery", ROOT / "studies" / "results")
cli_pages.build(DOCS / "reference" / "cli.md")
api_pages.build(DOCS / "reference" / "api.md")

project = "polycone"
author = "the polycone developers"
copyright = "the polycone developers, MIT licence"
version = release = __version__

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinxcontrib.bibtex",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints",
                    "_templates", "reference/_uses"]
templates_path = ["_templates"]

# --- MyST / myst-nb
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
nb_execution_mode = "cache"
nb_execution_cache_path = str(DOCS / "_build" / ".jupyter_cache")
nb_execution_timeout = 180
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

# --- API reference: autosummary over the package-level public names
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": True, "inherited-members": False,
                           "show-inheritance": False}
autodoc_typehints = "none"
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

# --- references
bibtex_bibfiles = ["refs.bib"]
bibtex_default_style = "plain"
bibtex_reference_style = "author_year"

nitpicky = True
nitpick_ignore: list[tuple[str, str]] = []
nitpick_ignore_regex: list[tuple[str, str]] = []

# --- HTML
html_theme = "pydata_sphinx_theme"
html_title = f"polycone {release}"
html_static_path = ["_static"]
html_css_files = ["custom.css"]
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    # the findings and gallery pages show wide multi-panel figures: no right-hand
    # sidebar there, so the figures take the page's full width
    "secondary_sidebar_items": {
        **{p: ["page-toc"] for p in ("*", "tutorials/*", "howto/*", "explanation/*",
                                     "reference/*", "reference/generated/*")},
        "findings/*": [], "gallery/*": []},
    "footer_start": ["copyright"],
    "footer_end": [],
}
html_sidebars = {"**": ["sidebar-nav-bs"], "index": []}


# --- cross-references into the toolkit's own internals
# The reference documents the package-level names (polycone.X, ensembles.X) only, so that
# it survives modules being split or moved. Docstrings may still name an internal path
# (:func:`polycone.perron.perron_interior`, :mod:`ensembles.chains.kernels`): such a
# reference is linked to the public name when the object is exported, and otherwise
# rendered as code, unlinked. Only targets inside polycone and ensembles are treated so;
# every other unresolved reference stays an error (nitpicky).
def _own_reference(app, env, node, contnode):
    import importlib

    from docutils import nodes
    from sphinx.util.nodes import make_refnode  # noqa: F401

    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    module = node.get("py:module") or ""
    own = target.startswith(("polycone", "ensembles", "studies")) or module.startswith(
        ("polycone", "ensembles"))
    if not own:
        return None
    name = target.split(".")[-1] if target else ""
    parts = target.split(".")
    py = env.get_domain("py")
    for pkg in ("polycone", "ensembles"):
        # the exported object of the same name, if it is the same object
        for k in range(len(parts)):
            public = ".".join([pkg] + parts[k:])
            if public in py.objects and public != target:
                try:
                    obj_pub = _resolve(public)
                    obj_tgt = _resolve(target if target.startswith(("polycone", "ensembles"))
                                       else f"{module}.{target}")
                except Exception:  # noqa: BLE001
                    continue
                if obj_pub is obj_tgt:
                    ref = py.resolve_xref(env, node["refdoc"], app.builder, node["reftype"],
                                          public, node, contnode)
                    if ref is not None:
                        return ref
    del importlib, name
    return nodes.literal(contnode.astext(), contnode.astext())


def _resolve(dotted: str):
    import importlib

    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            obj = getattr(obj, attr)
        return obj
    raise ImportError(dotted)


def setup(app):
    app.connect("missing-reference", _own_reference)

# MathJax 3 (tex-svg, Apache-2.0, vendored from the npm package so pages render offline)
mathjax_path = "mathjax/tex-svg.js"
