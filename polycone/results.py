"""The one shape of a result, in the spirit of :class:`scipy.optimize.OptimizeResult`.

Every result record of the package (:class:`~polycone.MaxSlackResult`,
:class:`~polycone.StrengthResult`, :class:`~polycone.FailureResult`,
:class:`~polycone.NaiveThresholdResult`, :class:`~polycone.ThresholdResult`,
:class:`ensembles.chains.MaxEntropyResult`, :class:`ensembles.chains.HitRunResult`)
derives from :class:`Result` and so has

* ``status``: one lower-case word from the class's :attr:`Result.MESSAGES`;
* ``message``: that status in words; ``success``: whether the status is a success;
* ``seconds``: wall time of the call that made it;
* ``n_solves``: LP solves (0 for Markov chains);
* ``record()``: a flat dict of scalars in the vocabulary of :mod:`polycone.vocabulary`,
  the common fields first, then the result's own (:meth:`Result._fields`); a key
  outside the vocabulary raises, so no result can drift from the tables.
"""

from __future__ import annotations

from typing import Any, ClassVar

from .vocabulary import check_columns

__all__ = ["Result"]


class Result:
    """Base of the result records (module docstring).

    A subclass is a (frozen) dataclass with fields or properties ``status``,
    ``seconds`` and ``n_solves``, sets :attr:`MESSAGES` and :attr:`SUCCESS`, and
    implements :meth:`_fields`.

    Examples
    --------
    Every result answers the same questions in the same words:

    >>> from polycone import max_slack, yarn
    >>> ms = max_slack(yarn(16, 6, 2, seed=1), 1.0)
    >>> ms.status, ms.success, ms.n_solves >= 1
    ('optimal', True, True)
    >>> sorted(ms.record())[:4]
    ['bound', 'iterations', 'lam', 'lp_order_parameter']
    """

    __slots__ = ()

    #: Each status this class can report -> its message.
    MESSAGES: ClassVar[dict[str, str]] = {}
    #: The statuses that count as success.
    SUCCESS: ClassVar[frozenset[str]] = frozenset()

    @property
    def success(self) -> bool:
        """The status is one of :attr:`SUCCESS`."""
        return self.status in self.SUCCESS

    @property
    def message(self) -> str:
        """The status in words."""
        return self.MESSAGES.get(self.status, self.status)

    def _fields(self) -> dict[str, Any]:
        """The result's own scalars for :meth:`record` (vocabulary names)."""
        return {}

    def record(self) -> dict[str, Any]:
        """A flat record: ``status``, ``success``, ``seconds``, ``n_solves``, then the
        result's own fields, every key a :mod:`polycone.vocabulary` name."""
        rec = {"status": self.status, "success": self.success,
               "seconds": float(self.seconds), "n_solves": int(self.n_solves)}
        rec.update(self._fields())
        check_columns(rec, f"{type(self).__name__}.record()")
        return rec
