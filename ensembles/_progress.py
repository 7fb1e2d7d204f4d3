"""The progress bar of the ensembles: tqdm's notebook widget where it can be shown,
its text bar everywhere else.

``tqdm.auto`` picks the widget inside a Jupyter kernel, and when ``ipywidgets`` is not
installed it falls back to the text bar with a ``TqdmWarning`` that names the file of
the installed tqdm (a path of the machine that ran it). That warning is noise in an
executed notebook or a documentation build, so the widget is chosen here only when
``ipywidgets`` is importable.

``TQDM_DISABLE=1`` in the environment (what a study's ``--no-progress`` sets, so that
worker processes see it too) silences every bar, also one asked for with
``disable=False``: tqdm itself lets an explicit keyword override its environment.
"""

from __future__ import annotations

import importlib.util
import os

__all__ = ["tqdm"]

if importlib.util.find_spec("ipywidgets") is not None:
    from tqdm.auto import tqdm as _tqdm
else:
    from tqdm.std import tqdm as _tqdm


def _silenced() -> bool:
    return os.environ.get("TQDM_DISABLE", "").strip().lower() not in ("", "0", "false")


class tqdm(_tqdm):  # noqa: N801 - tqdm's own name
    """tqdm's bar, off whenever ``TQDM_DISABLE`` is set (see the module docstring)."""

    def __init__(self, *args, disable: bool = False, **kwargs) -> None:
        super().__init__(*args, disable=disable or _silenced(), **kwargs)
