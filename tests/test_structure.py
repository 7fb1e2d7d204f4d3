"""The layout of the project's modules: no import cycles, no oversized modules.

Every module of ``polycone``, ``ensembles`` and ``studies`` is parsed with :mod:`ast`
(nothing is imported). An edge ``a -> b`` is an import of project module ``b`` anywhere
in ``a``: at module level, inside a function (a lazy import is still a dependency), or
under ``if TYPE_CHECKING``. ``from pkg import name`` counts as an import of the module
``pkg.name`` when that is a module, else of ``pkg`` itself. The implicit import of a
module's parent packages is not an edge (Python runs a package's ``__init__`` before
its submodules whatever the code says).
"""

from __future__ import annotations

import ast
import io
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("polycone", "ensembles", "studies")

#: Lines above which a module should be split.
MAX_LINES = 700

#: Code lines (the docstring, blank and comment-only lines not counted) above which a
#: function should be split.
MAX_FUNCTION_LINES = 60

#: Modules allowed above MAX_LINES, each with what is left to do; none may be added.
LONG_MODULES: dict[str, str] = {}

#: Functions allowed above MAX_FUNCTION_LINES, ``module:qualified name``: as LONG_MODULES.
LONG_FUNCTIONS: dict[str, str] = {}


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            mods[".".join(parts)] = path
    return mods


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def import_graph() -> dict[str, set[str]]:
    """``module -> project modules it imports`` (module docstring)."""
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}

    def resolve(name: str) -> str | None:
        # the longest prefix of a dotted name that is a project module
        parts = name.split(".")
        for k in range(len(parts), 0, -1):
            cand = ".".join(parts[:k])
            if cand in mods:
                return cand
        return None

    for mod, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        package = mod if _is_package(path) else mod.rpartition(".")[0]
        for node in ast.walk(tree):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[:len(base) - (node.level - 1)]
                    src = ".".join(base + ([node.module] if node.module else []))
                else:
                    src = node.module or ""
                targets = [f"{src}.{a.name}" if f"{src}.{a.name}" in mods else src
                           for a in node.names]
            for t in targets:
                dep = resolve(t)
                if dep is not None and dep != mod:
                    graph[mod].add(dep)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or None (iterative DFS)."""
    WHITE, GREY, BLACK = 0, 1, 2
    color = dict.fromkeys(graph, WHITE)
    for root in sorted(graph):
        if color[root] != WHITE:
            continue
        stack = [(root, iter(sorted(graph[root])))]
        path = [root]
        color[root] = GREY
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                stack.pop()
                path.pop()
                color[node] = BLACK
            elif color[nxt] == GREY:
                return path[path.index(nxt):] + [nxt]
            elif color[nxt] == WHITE:
                color[nxt] = GREY
                path.append(nxt)
                stack.append((nxt, iter(sorted(graph[nxt]))))
    return None


def all_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected component that has one."""
    cycles = []
    g = {k: set(v) for k, v in graph.items()}
    while (cyc := find_cycle(g)) is not None:
        cycles.append(cyc)
        g[cyc[-2]].discard(cyc[-1])  # cut one edge and look for the next
    return cycles


def test_graph_sees_known_edges():
    """The parser sees module-level, relative, lazy and ``from pkg import module`` imports."""
    g = import_graph()
    assert "polycone.cone" in g["polycone.lp"]  # from .cone import ...
    assert "polycone.networks" in g["polycone.cone"]
    assert "polycone.polytope" in g["ensembles.chains.sampler"]
    assert "ensembles.chains.sampler" in g["ensembles.disorder.tasks"]  # inside a function
    assert "polycone.perron" in g["polycone.polytope"]  # from polycone import perron


def test_no_import_cycle():
    cycles = all_cycles(import_graph())
    assert not cycles, "import cycles between modules:\n" + "\n".join(
        " -> ".join(c) for c in cycles)


def test_cycle_finder_reports_a_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert find_cycle(g) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_module_sizes():
    mods = _modules()
    assert set(LONG_MODULES) <= set(mods), "stale exceptions: " + ", ".join(
        sorted(set(LONG_MODULES) - set(mods)))
    long = {m: n for m, p in mods.items()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    unexplained = {m: n for m, n in long.items() if m not in LONG_MODULES}
    assert not unexplained, f"modules over {MAX_LINES} lines: {unexplained}"
    stale = sorted(set(LONG_MODULES) - set(long))
    assert not stale, f"exceptions no longer needed (now <= {MAX_LINES} lines): {stale}"


def _code_lines(text: str) -> set[int]:
    """Line numbers that hold a code token (not blank, not a comment alone)."""
    skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT,
            tokenize.DEDENT, tokenize.ENCODING, tokenize.ENDMARKER}
    lines: set[int] = set()
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type not in skip:
            lines.update(range(tok.start[0], tok.end[0] + 1))
    return lines


def function_lengths(text: str) -> dict[str, int]:
    """``qualified name -> code lines`` of every function in ``text`` (its docstring not
    counted; a nested function counts in its own and in its parent's length)."""
    code = _code_lines(text)
    out: dict[str, int] = {}

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")
            elif isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                doc = ast.get_docstring(child, clean=False) is not None
                first = child.body[0]
                skip = set(range(first.lineno, first.end_lineno + 1)) if doc else set()
                lines = range(child.lineno, child.end_lineno + 1)
                out[prefix + child.name] = sum(1 for k in lines if k in code and k not in skip)
                visit(child, f"{prefix}{child.name}.")

    visit(ast.parse(text), "")
    return out


def test_function_length_counter():
    text = ('def f(x):\n    """Doc\n\n    more."""\n    # a comment\n\n    y = (x +\n'
            "         1)\n    return y\n\n\nclass A:\n    def g(self):\n        return 1\n")
    assert function_lengths(text) == {"f": 4, "A.g": 2}


def test_function_sizes():
    mods = _modules()
    long = {}
    for mod, path in mods.items():
        for name, n in function_lengths(path.read_text(encoding="utf-8")).items():
            if n > MAX_FUNCTION_LINES:
                long[f"{mod}:{name}"] = n
    unexplained = {k: n for k, n in long.items() if k not in LONG_FUNCTIONS}
    assert not unexplained, f"functions over {MAX_FUNCTION_LINES} code lines: {unexplained}"
    stale = sorted(set(LONG_FUNCTIONS) - set(long))
    assert not stale, f"exceptions no longer needed: {stale}"


#: Positional parameters (``self`` not counted) a public function may take: the data,
#: as ``threshold(net, *, ...)`` or ``max_slack(net, lam, *, ...)``; options are
#: keyword-only.
MAX_POSITIONAL = 3

#: Public names that take more, ``package:name``, each with why: every one of its
#: positional parameters is data (arrays of one row per point, or the task and its
#: grid), or what is left to do. None may be added.
MANY_POSITIONAL: dict[str, str] = {
    "ensembles.disorder:collapse": "data: N, x, y, se (one row per point)",
    "ensembles.disorder:collapse_quality": "data: N, x, y, se (one row per point)",
    "ensembles.disorder:collapsed_frame": "data: N, x, y, se (one row per point)",
    "ensembles.disorder:CollapseResult.frame": "data: N, x, y, se (one row per point)",
    "ensembles.disorder:extrapolate": "data N, value, se, and the model (documented so)",
    "ensembles.disorder:run_ensemble": "the task, its parameters, how many, which seed",
    "ensembles.chains:sample_uniform": "data: G, h, x0, and the draws (documented so)",
    "ensembles.chains:sample_exponential": "data: G, h, c, x0, and the draws",
    "polycone:LPModel.__init__": "data: cost, A, row bounds, column bounds (the LP's arrays)",
    "polycone:SliceLP.__init__": "not keyword-only yet (options, time_limit)",
    "polycone:SliceLP.set_lam": "not keyword-only yet (cost, maximize, keep_basis)",
    "polycone:SliceLP.solve_checked": "not keyword-only yet (its tolerances)",
    "polycone:edge_rank": "not keyword-only yet (its tolerances)",
    "ensembles.chains:AugmentedKernel.advance": "not keyword-only yet (thin, store_z, push)",
    "ensembles.chains:CoordinateKernel.__init__": "not keyword-only yet (its tolerances)",
    "ensembles.chains:CoordinateKernel.advance": "not keyword-only yet (thin, store_z)",
    "ensembles.chains:GibbsKernel.__init__": "not keyword-only yet (block, moves, tree)",
    "ensembles.chains:GibbsKernel.advance": "not keyword-only yet (thin, store_z, push)",
    "ensembles.chains:Kernel.advance": "not keyword-only yet (thin, store_z)",
    "ensembles.chains:MaxEntropySampler.__init__": "not keyword-only yet (n_chains, seed)",
    "ensembles.chains:MaxEntropySampler.observable": "not keyword-only yet (thin, bins)",
    "ensembles.chains:make_kernel": "not keyword-only yet (beta, block, moves)",
    "ensembles.chains:max_entropy_slack": "not keyword-only yet (its targets, seed)",
}


def _positional_counts() -> dict[str, int]:
    """``package:name -> positional parameters`` of every function and method (public,
    or ``__init__`` of a class that is not a dataclass) of a name the packages export."""
    import dataclasses
    import importlib
    import inspect

    out: dict[str, int] = {}
    for pkg in ("polycone", "ensembles.chains", "ensembles.disorder"):
        mod = importlib.import_module(pkg)
        for name in mod.__all__:
            obj = getattr(mod, name)
            funcs = [(name, obj)] if inspect.isfunction(obj) else []
            if inspect.isclass(obj):
                funcs = [(f"{name}.{n}", f) for n, f in vars(obj).items()
                         if inspect.isfunction(f) and (not n.startswith("_") or (
                             n == "__init__" and not dataclasses.is_dataclass(obj)))]
            for qual, f in funcs:
                kinds = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
                out[f"{pkg}:{qual}"] = sum(
                    1 for p in inspect.signature(f).parameters.values()
                    if p.kind in kinds and p.name not in ("self", "cls"))
    return out


def test_options_are_keyword_only():
    counts = _positional_counts()
    assert counts["polycone:threshold"] == 1 and counts["polycone:max_slack"] == 2
    many = {k: n for k, n in counts.items() if n > MAX_POSITIONAL}
    unexplained = {k: n for k, n in many.items() if k not in MANY_POSITIONAL}
    assert not unexplained, f"public names with > {MAX_POSITIONAL} positional: {unexplained}"
    stale = sorted(set(MANY_POSITIONAL) - set(many))
    assert not stale, f"exceptions no longer needed: {stale}"
