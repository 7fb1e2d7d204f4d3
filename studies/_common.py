"""What every study script shares: its argument parser and its figures.

Kept out of the library (``polycone``, ``ensembles``) because it is presentation only:
matplotlib and seaborn are imported here, lazily, so that ``--help`` and the parts of a
study that write no figure never pay for them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["parser", "figure", "ranged", "save"]


def parser(name: str, doc: str | None, out: bool = True) -> argparse.ArgumentParser:
    """The parser of ``python -m studies <name>``, with the module docstring as help.

    ``out``: add ``--out`` (the output folder, default ``results/<name>``).
    """
    ap = argparse.ArgumentParser(prog=f"python -m studies {name}", description=doc,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    if out:
        ap.add_argument("--out", type=Path, default=Path("results") / name,
                        help=f"output folder (default results/{name})")
    return ap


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


def ranged(cast: type = float, lo: float | None = None, hi: float | None = None, *,
           lo_open: bool = False, hi_open: bool = False, even: bool = False):
    """An argparse ``type=`` that converts with ``cast`` and checks ``lo <= x <= hi``
    (strict where ``lo_open`` / ``hi_open``; ``even`` for integers), so a bad flag is one
    argparse error (exit 2) naming the flag and its range."""
    lo_s = "" if lo is None else f"{lo:g} {'<' if lo_open else '<='} "
    hi_s = "" if hi is None else f" {'<' if hi_open else '<='} {hi:g}"
    what = f"{'an even ' if even else 'a '}{cast.__name__} x with {lo_s}x{hi_s}".rstrip()

    def convert(text: str):
        try:
            value = cast(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
        bad = value != value  # NaN
        bad |= lo is not None and (value <= lo if lo_open else value < lo)
        bad |= hi is not None and (value >= hi if hi_open else value > hi)
        bad |= even and value % 2 != 0
        if bad:
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return value

    convert.__name__ = cast.__name__  # argparse names the type in its messages
    return convert
