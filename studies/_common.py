"""What every study script shares: its argument parser and its figures.

Kept out of the library (``polycone``, ``ensembles``) because it is presentation only:
matplotlib and seaborn are imported here, lazily, so that ``--help`` and the parts of a
study that write no figure never pay for them.
"""

from __future__ import annotations

import argparse
import copy
import math
from collections.abc import Callable, Iterable
from pathlib import Path

#: How a study is invoked, as its ``--help`` and errors show it; the console command
#: ``polycone`` (:mod:`studies.cli`) sets it to ``"polycone"``.
PROG = "python -m studies"

__all__ = ["PROG", "SEED", "StudyParser", "parser", "report", "start", "integer", "real",
           "existing_dir", "check_builder", "point_key", "Modes", "by_mode", "mode_values",
           "mode_help", "gives_up", "grid_points", "figure", "save", "save_table"]

#: A study's settings that differ between its modes: ``name -> (quick, full, what)``,
#: where ``name`` is the flag's ``dest`` (or a setting without a flag) and ``what`` says
#: what it counts. The one source of both defaults and of what the paper report says a
#: quick part gives up.
Modes = dict[str, tuple[object, object, str]]


#: The one default root seed of every study (the paper's year); ``--seed`` overrides it.
SEED = 2018


class StudyParser(argparse.ArgumentParser):
    """The parser of every study: its own flags plus the common ones of
    :func:`parser`, whose effects :meth:`parse_args` applies once the flags are read."""

    def parse_args(self, args=None, namespace=None):  # noqa: D102 (argparse's)
        ns = super().parse_args(args, namespace)
        start(ns)
        return ns


def parser(name: str, doc: str | None, out: bool = True, seed: int = SEED) -> StudyParser:
    """The parser of ``python -m studies <name>`` (``PROG <name>``), with the module
    docstring as help and the flags every study has:

    * ``--out``: the output folder, default ``results/<name>`` (``out=False``: none);
    * ``--seed``: the root seed, default :data:`SEED` in every study (``seed``: only for
      a benchmark whose documented runs used another, so that they reproduce);
    * ``--fresh``: delete the resumable samples (``*.jsonl``) of an earlier run in
      ``--out`` and start again (by default a run resumes them);
    * ``--no-progress``: no progress bars (``TQDM_DISABLE``, workers included);
    * ``--blas-threads``: BLAS threads (default 1: the studies do many small dense solves,
      theory eigenproblems and SVDs, where more threads only contend; measured: theory
      ``--quick`` 6 s with one thread against 40 s with the default on 2 cores).

    A study adds its ``--quick`` (with what it gives up) and its other flags.
    """
    ap = StudyParser(prog=f"{PROG} {name}", description=doc,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    if out:
        ap.add_argument("--out", type=Path, default=Path("results") / name,
                        help=f"output folder (default results/{name})")
    same = " the same in every study" if seed == SEED else " that of the documented runs"
    ap.add_argument("--seed", type=integer(0), default=seed,
                    help=f"root seed (default {seed},{same})")
    if out:
        ap.add_argument("--fresh", action="store_true",
                        help="delete the resumable samples of an earlier run in --out first")
    ap.add_argument("--no-progress", dest="progress", action="store_false",
                    help="no progress bars")
    ap.add_argument("--blas-threads", type=integer(1), default=1,
                    help="BLAS threads (default 1)")
    return ap


def start(args: argparse.Namespace) -> argparse.Namespace:
    """Apply the common flags (:func:`parser`): limit BLAS threads, silence progress bars
    on ``--no-progress``, delete the resumable samples on ``--fresh``; returns ``args``."""
    import os

    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=args.blas_threads)
    if not args.progress:
        os.environ["TQDM_DISABLE"] = "1"  # read by tqdm, in worker processes too
    out = getattr(args, "out", None)
    if getattr(args, "fresh", False) and out is not None and Path(out).is_dir():
        for f in Path(out).rglob("*.jsonl"):
            f.unlink()
    return args


def report(out: Path | None, t0: float, *tables: tuple[str, object, list[str] | None],
           lines: tuple[str, ...] = ()) -> None:
    """The closing report of a study: each ``(title, frame, columns)`` printed whole
    (``columns``: those only), then ``lines``, then ``wrote OUT in T s (code VERSION)``."""
    import time

    import pandas as pd

    from polycone._version import code_version

    with pd.option_context("display.width", 250, "display.precision", 4,
                           "display.max_columns", 40):
        for title, frame, cols in tables:
            if title:
                print(title)
            print((frame if cols is None else frame[cols]).to_string(index=False))
    for line in lines:
        print(line)
    where = f"wrote {out}" if out is not None else "done"
    print(f"{where} in {time.perf_counter() - t0:.1f} s (code {code_version()})", flush=True)


# -- flag types: a bad flag is one argparse error naming it and its range, before any work --
def integer(minimum: int | None = None, maximum: int | None = None, *,
            even: bool = False) -> Callable[[str], int]:
    """An argparse ``type`` for an integer flag in ``[minimum, maximum]`` (and even)."""
    what = "an even integer" if even else "an integer"
    bounds = ([f">= {minimum}"] if minimum is not None else []) + (
        [f"<= {maximum}"] if maximum is not None else [])
    need = " ".join([what, " and ".join(bounds)]).strip()

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {need}, got {text!r}") from None
        if ((minimum is not None and v < minimum) or (maximum is not None and v > maximum)
                or (even and v % 2)):
            raise argparse.ArgumentTypeError(f"must be {need}, got {v}")
        return v

    parse.__name__ = "integer"
    return parse


def real(minimum: float | None = None, maximum: float | None = None, *,
         open_min: bool = False, open_max: bool = False) -> Callable[[str], float]:
    """An argparse ``type`` for a finite number in the given (closed or open) interval."""
    lo = "-inf" if minimum is None else f"{minimum:g}"
    hi = "inf" if maximum is None else f"{maximum:g}"
    need = (f"a finite number in {'(' if open_min or minimum is None else '['}{lo}, "
            f"{hi}{')' if open_max or maximum is None else ']'}")

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {need}, got {text!r}") from None
        bad = not math.isfinite(v) or (minimum is not None and (
            v < minimum or (open_min and v == minimum))) or (maximum is not None and (
                v > maximum or (open_max and v == maximum)))
        if bad:
            raise argparse.ArgumentTypeError(f"must be {need}, got {text}")
        return v

    parse.__name__ = "real"
    return parse


def existing_dir(text: str) -> Path:
    """An argparse ``type`` for the output folder of an earlier study (must exist)."""
    path = Path(text)
    if not path.is_dir():
        raise argparse.ArgumentTypeError(f"must be an existing folder, got {text!r}")
    return path


def check_builder(ap: argparse.ArgumentParser, builder: Callable, flags: dict[str, str],
                  **params) -> None:
    """Build one network with ``params`` and report a bad combination as a flag error.

    ``flags`` maps each builder parameter to its flag (``{"sigma": "--sigma"}``); the
    builder's :class:`~polycone.NetworkError` names the parameter first, and that
    parameter's flag is named in the argparse error (exit code 2).
    """
    from polycone import NetworkError

    try:
        builder(**params)
    except NetworkError as exc:
        msg = str(exc)
        flag = next((f for name, f in flags.items() if msg.split()[0].strip(",:") == name),
                    None) or next((f for name, f in flags.items() if name in msg),
                                  ", ".join(flags.values()))
        ap.error(f"argument {flag}: {msg}")


def by_mode(args: argparse.Namespace, modes: Modes) -> argparse.Namespace:
    """Set every flag of ``modes`` that was not given (``None``) to its quick value
    (``args.quick``) or its full value; returns ``args``. Settings without a flag are
    left to :func:`mode_values`."""
    for name, (quick, full, _) in modes.items():
        if hasattr(args, name) and getattr(args, name) is None:  # a copy: lists may grow
            setattr(args, name, copy.deepcopy(quick if args.quick else full))
    return args


def grid_points(base: dict, variations: Iterable[dict], *, samples: int | None,
                default: int | Callable[[dict], int]) -> list[dict]:
    """A study's parameter points: ``{**base, **v}`` for each variation ``v``, with ``n``
    samples: ``samples`` (the ``--samples`` flag) where given, else ``default`` (the
    mode's count, or a function of the point, say of its ``N``).

    The rule the grid studies (threshold, failure, blends) share; their grids (which
    variations) are their own.
    """
    out = []
    for v in variations:
        point = {**base, **v}
        n = samples or (default(point) if callable(default) else default)
        out.append({**point, "n": n})
    return out


def mode_values(modes: Modes, quick: bool) -> dict[str, object]:
    """The value of every setting of ``modes`` in one mode."""
    return {name: copy.deepcopy(q if quick else f) for name, (q, f, _) in modes.items()}


def _show(value: object) -> str:
    if isinstance(value, list | tuple):
        return ", ".join(_show(v) for v in value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def mode_help(modes: Modes, name: str) -> str:
    """``"default FULL; quick QUICK"`` of one setting, for its flag's help."""
    quick, full, _ = modes[name]
    return f"default {_show(full)}; quick {_show(quick)}"


def gives_up(modes: Modes) -> str:
    """What the quick mode gives up against the full one, one clause per setting that
    differs: ``"samples per N 2 (full 8); ..."``."""
    return "; ".join(f"{what} {_show(q)} (full {_show(f)})" for q, f, what in
                     modes.values() if q != f)


def point_key(params: dict) -> str:
    """The file stem of one parameter point's resumable samples (``N32_m6_r2...``): the
    same point always maps to the same file, whatever the order of ``params``."""
    return "_".join(f"{k}{v}" for k, v in sorted(params.items()))


def save_table(df, path: Path, *, check: bool = True) -> Path:
    """Write ``df`` to ``path``, a parquet file, or a csv file (6 significant digits)
    where ``path`` ends in ``.csv`` (small tables kept in the repository); returns
    ``path``.

    Every column must be a :mod:`polycone.vocabulary` name (``check``), so that tables of
    different studies join without renaming; a column outside it raises ``ValueError``
    naming it (and its new name, where it was renamed) before anything is written.
    """
    from polycone.vocabulary import check_columns

    path = Path(path)
    if check:
        check_columns(df.columns, where=str(path))
    if path.suffix == ".csv":
        df.to_csv(path, index=False, float_format="%.6g")
    else:
        df.to_parquet(path, index=False)
    return path


def figure(ncols: int = 1, figsize: tuple[float, float] = (7.5, 5), *,
           style: str | None = "ticks", context: str = "notebook"):
    """A figure with ``ncols`` panels in a row on the file-only Agg backend.

    ``style`` is a seaborn theme (None keeps matplotlib's defaults).
    Returns ``(fig, axes)`` as :func:`matplotlib.pyplot.subplots` does.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if style is not None:
        import seaborn as sns

        sns.set_theme(style=style, context=context)
    return plt.subplots(1, ncols, figsize=figsize)


def save(fig, path: Path, dpi: int = 130) -> Path:
    """Lay out, write and close ``fig``; returns ``path``."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
