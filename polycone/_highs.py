"""One way to make a HiGHS solver object: silent, whatever the order of first use; one
way to set its options: checked.

HiGHS prints its banner on stdout when the first ``Highs`` object of a process is made,
before any ``output_flag`` option can be set; a library must not print unless asked
(and the banner would land once per worker process, over progress bars). Every solver
object of the toolkit is made here.
"""

from __future__ import annotations

import os
import sys

__all__ = ["new_highs", "set_options"]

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


def set_options(h, options: dict) -> None:
    """Set HiGHS options on ``h``, refusing any that HiGHS does not accept.

    ``Highs.setOptionValue`` reports an unknown name, a value of the wrong type or one
    out of range only through its return status (and prints nothing with
    ``output_flag`` off), so a misspelt option would be silently ignored.

    Raises
    ------
    ValueError
        Naming the option and the value HiGHS refused, why (no such option, or the
        type it takes) and where HiGHS lists its options.

    Examples
    --------
    >>> from polycone._highs import new_highs, set_options
    >>> h = new_highs()
    >>> set_options(h, {"presolve": "off", "time_limit": 10.0})
    >>> try:
    ...     set_options(h, {"primal_feasibilty_tolerance": 1e-9})
    ... except ValueError as err:
    ...     print(str(err).split(";")[0])
    HiGHS option 'primal_feasibilty_tolerance' = 1e-09 refused: no such HiGHS option (misspelt?)
    """
    import highspy

    for name, value in options.items():
        if h.setOptionValue(name, value) != highspy.HighsStatus.kOk:
            raise ValueError(f"HiGHS option {name!r} = {value!r} refused: "
                             f"{_why_refused(h, name)}")


#: Where HiGHS lists its options, their types and ranges.
OPTIONS_URL = "https://ergo-code.github.io/HiGHS/stable/options/definitions/"

_TYPES = {"kBool": "a bool", "kInt": "an int", "kDouble": "a float", "kString": "a string"}


def _why_refused(h, name: str) -> str:
    """Why HiGHS refused option ``name``: unknown, or its value's type or range."""
    import highspy

    status, kind = h.getOptionType(name)
    if status != highspy.HighsStatus.kOk:
        return f"no such HiGHS option (misspelt?); the options are listed at {OPTIONS_URL}"
    kind = _TYPES.get(getattr(kind, "name", ""), "another type")
    current = h.getOptionValue(name)
    current = current[1] if isinstance(current, tuple) else current
    return (f"it takes {kind} in HiGHS's range for it (now {current!r}; types and "
            f"ranges at {OPTIONS_URL})")
