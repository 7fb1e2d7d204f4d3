"""A small mutation pass over chosen functions (not collected by pytest).

For each target ``(module, functions, tests)`` every operator site in the functions
is mutated once (``<`` <-> ``<=``, ``>`` <-> ``>=``, ``==`` <-> ``!=``, ``+`` <-> ``-``,
``*`` <-> ``/``, ``and`` <-> ``or``, ``min`` <-> ``max``, a dropped ``not`` or unary
minus, a number ``k`` -> ``k + 1`` (ints) or ``1.5 k`` (floats, ``0.0`` -> ``1.0``)),
the module rewritten, and the target's test files run with ``-x``; a mutant is killed
when they fail (or pass their time limit). The module is restored afterwards, whatever
happens (a SIGTERM included). Usage, from the repository root::

    python tests/mutation.py [--limit N] [--only cone,lp] [--out results.json]

Bytecode is not written, so a mutant never leaves a ``.pyc`` behind.
"""

from __future__ import annotations

import argparse
import ast
import copy
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: name -> (module file, qualified functions, test files)
TARGETS = {
    "lp": ("polycone/lpsearch.py",
           ["_Bracket.add", "_Bracket.closed", "_Bracket.next_lam", "_Search._classify"],
           ["tests/test_lp_mutants.py", "tests/test_farkas_proof.py", "tests/test_lp.py"]),
    "violation": ("polycone/violation.py", ["ViolationLP.infeasibility_bound"],
                  ["tests/test_lp_mutants.py", "tests/test_farkas_proof.py", "tests/test_lp.py"]),
    "perron": ("polycone/perron.py",
               ["perron_root", "_cw", "_polish", "_dominant", "PerronOperator.caps"],
               ["tests/test_perron_mutants.py", "tests/test_perron.py"]),
    "cone": ("polycone/cone.py",
             ["Cone.residuals", "Cone.check", "Cone.own_lam", "Cone.slack",
              "Cone.order_parameter", "ContactResiduals.failing", "ContactResiduals.active"],
             ["tests/test_residuals.py", "tests/test_cone.py"]),
    "maxslack": ("polycone/maxslack.py", ["MaxSlackLP.solve", "slack_bound"],
                 ["tests/test_maxslack_optimal.py", "tests/test_supercritical.py"]),
    "fitting": ("ensembles/disorder/fitting.py",
                ["fit_power_law_fixed_effects", "_fe_slope", "fit_power_law", "_p_value"],
                ["tests/test_fixed_effects.py", "tests/test_fitting.py"]),
    "sampler": ("ensembles/chains/sampler.py",
                ["MaxEntropySampler.run", "MaxEntropySampler._criteria_met",
                 "MaxEntropySampler._check"],
                ["tests/test_stopping.py"]),
}

_CMP = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt,
        ast.Eq: ast.NotEq, ast.NotEq: ast.Eq}
_BIN = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult}
_CALL = {"min": "max", "max": "min", "minimum": "maximum", "maximum": "minimum"}


def _sites(fn: ast.AST) -> list[tuple[int, str]]:
    """``(node index in ast.walk order, label)`` of every mutable site of ``fn``."""
    out = []
    doc = ast.get_docstring(fn, clean=False)
    for i, node in enumerate(ast.walk(fn)):
        if isinstance(node, ast.Compare):
            out += [(i, f"cmp{j}") for j, op in enumerate(node.ops) if type(op) in _CMP]
        elif isinstance(node, ast.BinOp) and type(node.op) in _BIN:
            out.append((i, "bin"))
        elif isinstance(node, ast.BoolOp):
            out.append((i, "bool"))
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not | ast.USub):
            out.append((i, "unary"))
        elif isinstance(node, ast.Call):
            f = node.func
            name = f.id if isinstance(f, ast.Name) else getattr(f, "attr", None)
            if name in _CALL:
                out.append((i, "call"))
        elif (isinstance(node, ast.Constant) and type(node.value) in (int, float)
              and node.value != doc):
            out.append((i, "num"))
    return out


def _mutate(fn: ast.AST, index: int, label: str) -> tuple[ast.AST, str]:
    """A copy of ``fn`` with site ``(index, label)`` mutated, and what was done."""
    fn = copy.deepcopy(fn)
    node = list(ast.walk(fn))[index]
    if label.startswith("cmp"):
        j = int(label[3:])
        old = type(node.ops[j])
        node.ops[j] = _CMP[old]()
        return fn, f"{old.__name__} -> {_CMP[old].__name__}"
    if label == "bin":
        old = type(node.op)
        node.op = _BIN[old]()
        return fn, f"{old.__name__} -> {_BIN[old].__name__}"
    if label == "bool":
        old = type(node.op)
        node.op = ast.Or() if old is ast.And else ast.And()
        return fn, f"{old.__name__} -> {type(node.op).__name__}"
    if label == "unary":
        what = type(node.op).__name__
        parent = next(p for p in ast.walk(fn) for f, v in ast.iter_fields(p)
                      if v is node or (isinstance(v, list) and any(x is node for x in v)))
        for f, v in ast.iter_fields(parent):
            if v is node:
                setattr(parent, f, node.operand)
            elif isinstance(v, list):
                v[:] = [node.operand if x is node else x for x in v]
        return fn, f"drop {what}"
    if label == "call":
        f = node.func
        if isinstance(f, ast.Name):
            old, f.id = f.id, _CALL[f.id]
        else:
            old, f.attr = f.attr, _CALL[f.attr]
        return fn, f"{old} -> {_CALL[old]}"
    old = node.value
    node.value = old + 1 if isinstance(old, int) else (1.5 * old if old else 1.0)
    return fn, f"{old!r} -> {node.value!r}"


def _find(tree: ast.Module, qual: str) -> ast.AST:
    scope: ast.AST = tree
    for part in qual.split("."):
        scope = next(n for n in scope.body if isinstance(
            n, ast.FunctionDef | ast.ClassDef) and n.name == part)
    return scope


def _splice(lines: list[str], fn: ast.AST, new: ast.AST) -> str:
    start = min([fn.lineno] + [d.lineno for d in fn.decorator_list]) - 1
    pad = " " * fn.col_offset
    body = "\n".join(pad + ln if ln else ln for ln in ast.unparse(new).splitlines())
    return "".join(lines[:start]) + body + "\n" + "".join(lines[fn.end_lineno:])


def _key(tree: ast.Module, q: str, i: int, lab: str) -> tuple:
    fn = _find(tree, q)
    return q, getattr(list(ast.walk(fn))[i], "lineno", None), _mutate(fn, i, lab)[1]


def _run_tests(tests: list[str], limit: float) -> tuple[str, float]:
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    t0 = time.perf_counter()
    try:
        rc = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                             "no:cacheprovider", *tests], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            timeout=limit).returncode
    except subprocess.TimeoutExpired:
        return "killed (timeout)", time.perf_counter() - t0
    return ("survived" if rc == 0 else "killed"), time.perf_counter() - t0


def run_target(name: str, limit_n: int | None, time_limit: float,
               redo: list[dict] | None = None) -> list[dict]:
    path, funcs, tests = TARGETS[name]
    file = ROOT / path
    original = file.read_text()
    lines = original.splitlines(keepends=True)
    tree = ast.parse(original)
    plan = [(q, i, lab) for q in funcs for i, lab in _sites(_find(tree, q))]
    if limit_n is not None and len(plan) > limit_n:  # evenly spread, deterministic
        step = len(plan) / limit_n
        plan = [plan[int(k * step)] for k in range(limit_n)]
    if redo is not None:  # only these earlier outcomes' mutants
        want = {(r["function"], r["line"], r["mutation"]) for r in redo if r["module"] == name}
        plan = [(q, i, lab) for q, i, lab in plan if _key(tree, q, i, lab) in want]
    rows = []
    try:
        for q, i, lab in plan:
            fn = _find(tree, q)
            new, what = _mutate(fn, i, lab)
            node = list(ast.walk(fn))[i]
            file.write_text(_splice(lines, fn, new))
            outcome, secs = _run_tests(tests, time_limit)
            rows.append({"module": name, "function": q, "line": getattr(node, "lineno", None),
                         "mutation": what, "outcome": outcome, "seconds": round(secs, 1)})
            print(json.dumps(rows[-1]), flush=True)
    finally:
        file.write_text(original)
    return rows


def _stop(signum, frame):
    raise SystemExit(f"stopped by signal {signum}")  # so that the module is restored


def main(argv: list[str] | None = None) -> None:
    signal.signal(signal.SIGTERM, _stop)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(TARGETS), help="comma-separated targets")
    ap.add_argument("--limit", type=int, default=None, help="mutants per target at most")
    ap.add_argument("--time-limit", type=float, default=240.0, help="seconds per test run")
    ap.add_argument("--out", type=Path, default=None, help="JSON-lines file of outcomes")
    ap.add_argument("--redo", type=Path, default=None,
                    help="JSON-lines file of an earlier pass: rerun its survivors only")
    args = ap.parse_args(argv)
    redo = None
    if args.redo:
        redo = [r for r in map(json.loads, args.redo.read_text().splitlines())
                if r["outcome"] == "survived"]
    rows = []
    for name in args.only.split(","):
        rows += run_target(name, args.limit, args.time_limit, redo)
    if args.out:
        args.out.write_text("".join(json.dumps(r) + "\n" for r in rows))
    for name in dict.fromkeys(r["module"] for r in rows):
        mine = [r for r in rows if r["module"] == name]
        alive = [r for r in mine if r["outcome"] == "survived"]
        print(f"{name}: {len(alive)} of {len(mine)} survived")


if __name__ == "__main__":
    main()
