"""One way to make a HiGHS solver object: silent, whatever the order of first use.

HiGHS prints its banner on stdout when the first ``Highs`` object of a process is made,
before any ``output_flag`` option can be set; a library must not print unless asked
(and the banner would land once per worker process, over progress bars). Every solver
object of the toolkit is made here.
"""

from __future__ import annotations

import os
import sys

__all__ = ["new_highs"]

_BANNER_SHOWN = False


def new_highs():
    """A ``highspy.Highs`` with ``output_flag`` off; the first one is made with stdout muted."""
    import highspy  # deferred: keeps `import polycone` light

    global _BANNER_SHOWN
    if not _BANNER_SHOWN:
        sys.stdout.flush()
        saved = os.dup(1)
        try:
            with open(os.devnull, "w") as null:
                os.dup2(null.fileno(), 1)
                h = highspy.Highs()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        _BANNER_SHOWN = True
    else:
        h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    return h
