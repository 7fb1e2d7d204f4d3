"""Write the API reference page from the package-level public names.

The page lists ``polycone.__all__`` and ``ensembles.__all__`` (re-exports of polycone
names left out) in autosummary tables, one stub page per name, so the reference
documents ``polycone.threshold`` and ``ensembles.MaxEntropySampler`` wherever the code
behind them lives. Run by ``docs/conf.py``.
"""

from __future__ import annotations

import inspect
from pathlib import Path

INTRO = """\
# API

Everything public is importable from the two packages: `from polycone import ...` and
`from ensembles import ...`; these are the names documented here (their `__all__`), and
the paths that stay valid when modules are split or moved. Where each name lives today
is in {doc}`layout`. Generated from the docstrings (`docs/api_pages.py`).
"""


def _kind(obj) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    return "function" if callable(obj) else "data"


def _table(pkg: str, names: list[str], title: str) -> str:
    lines = [f"### {title}\n", "```{eval-rst}", f".. currentmodule:: {pkg}", "",
             ".. autosummary::", "   :toctree: generated", "   :nosignatures:", ""]
    lines += [f"   {n}" for n in names]
    return "\n".join(lines) + "\n```\n"


def _section(pkg: str, names: list[str]) -> str:
    import importlib

    mod = importlib.import_module(pkg)
    groups = {"class": [], "function": [], "exception": [], "data": []}
    for n in names:
        groups[_kind(getattr(mod, n))].append(n)
    out = [f"## `{pkg}`\n", (inspect.getdoc(mod) or "").split("\n\n")[0] + "\n"]
    for kind, title in (("function", "Functions"), ("class", "Classes"),
                        ("exception", "Exceptions")):
        if groups[kind]:
            out.append(_table(pkg, sorted(groups[kind], key=str.lower), title))
    return "\n".join(out)


def build(out: str | Path) -> Path:
    import ensembles
    import polycone

    pnames = [n for n in polycone.__all__ if not n.startswith("__")]
    enames = [n for n in ensembles.__all__
              if not (n in pnames and getattr(ensembles, n) is getattr(polycone, n))]
    text = INTRO + "\n" + _section("polycone", pnames) + "\n" + _section("ensembles", enames)
    out = Path(out)
    if not out.exists() or out.read_text() != text:
        out.write_text(text)
    return out
