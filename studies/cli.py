"""The console command ``polycone``: ``polycone NAME [options]`` runs study NAME exactly
as ``python -m studies NAME [options]`` does; ``polycone --version``, ``polycone --help``.

Installed by ``pip install`` (``[project.scripts]`` in pyproject.toml); it imports the
installed ``studies`` package, not a ``studies/`` folder in the current directory.
"""

from __future__ import annotations

import sys

PROG = "polycone"


def main(argv: list[str] | None = None) -> None:
    """Dispatch ``argv`` (default ``sys.argv[1:]``); exits like the study it runs."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in ("-V", "--version"):
        from polycone import __version__

        print(f"{PROG} {__version__}")
        return
    from . import _common
    from .__main__ import main as run_study
    from .__main__ import usage

    if not argv or argv[0] in ("-h", "--help"):
        print(usage(PROG) + "\n\noptions:\n  -h, --help       this list\n"
              "  -V, --version    print polycone's version")
        return

    _common.PROG = PROG  # the study's --help and errors say `polycone NAME`
    try:
        run_study(argv, prog=PROG)
    finally:
        _common.PROG = "python -m studies"


if __name__ == "__main__":
    main()
