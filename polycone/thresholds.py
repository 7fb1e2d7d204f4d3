"""The outcome of a threshold computation, shared by every route (:mod:`polycone.lp`,
:mod:`polycone.ipm`, :mod:`polycone.perron`): :class:`ThresholdResult`, and
:class:`LPError` for an LP that fails where an optimum must exist."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .cone import ConeCheck
from .results import Result

__all__ = ["LPError", "ThresholdResult"]


class LPError(RuntimeError):
    """HiGHS returned a status that is not optimal where an optimum must exist.

    Examples
    --------
    A solve cut short by its time limit is an error, never a threshold:

    >>> from polycone import LPError, threshold, yarn
    >>> try:
    ...     threshold(yarn(16, 6, 2, seed=1), method="lp", time_limit=1e-9)
    ... except LPError as err:
    ...     print(type(err).__name__)
    LPError
    """


@dataclass(frozen=True)
class ThresholdResult(Result):
    """Outcome of :func:`threshold` (a :class:`~polycone.results.Result`).

    ``success`` is True when the status is an answer *and* it is proven (``resolved``);
    ``message`` says which, with the bracket when it is open.

    Attributes
    ----------
    lam : float
        Critical mean transfer coefficient ``<lambda>_c`` (``inf`` if never locked).
    T : ndarray or None
        Tensions certified at ``lam`` (normalized to ``<T> = 1``), None if never locked.
    status : str
        ``'locked'`` or ``'never_locks'`` (the cone is {0} at every ``lam``).
    lower, upper : float
        Final bracket: ``lam_c >= lower`` by a dual (Farkas) proof; ``upper`` is ``lam``.
    n_solves : int
        Number of LP solves.
    seconds : float
        Wall time.
    check : ConeCheck or None
        The independent check of ``T`` at ``lam``.
    n_unproven : int
        Trials the LP could neither certify nor prove infeasible (the optimum
        ``s*`` below ``s_clear`` yet the tensions fail the check), and trials taken as
        infeasible on the solver's word (``s* > s_clear``) without a dual proof.
    resolved : bool
        True when ``lam`` is proven to be the threshold: the dual proof reaches within
        ``rtol`` of it (``proof='farkas'``, or ``'exact'`` where that proof was
        verified in rational arithmetic), or the support's pencil proves the gap
        (``proof='pencil'``, see :func:`threshold`). False (only with
        ``exact=False``): ``lam`` is certified and ``lower`` proven, and the gap
        between them is closed only to ``soft_gap`` by proof, to ``rtol`` by a trial
        that no floating-point LP could decide (a root where ``s*`` vanishes to
        second order).
    proof : str
        ``'farkas'``, ``'exact'``, ``'pencil'``, ``'pencil-numerical'`` (the pencil
        was too large to count its eigenvalues, docs/model.md#10), ``'perron'`` (the
        Collatz-Wielandt bracket of :mod:`polycone.perron`) or ``'none'`` (not
        resolved).
    exact : bool
        ``lam`` is the pencil's eigenvalue (accurate to rounding), or a breakpoint
        ``2/xi`` placed exactly; False: it is the certificate's own value, accurate to
        the bracket's ``rtol``.
    method : str
        ``'lp'`` (the LP search of this module), ``'perron'`` (the Perron root of
        :mod:`polycone.perron`, where every contact is on one fibre with free ends) or
        ``'ipm'`` (the interior-point route of :mod:`polycone.ipm`).

    Examples
    --------
    >>> from polycone import threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> r = threshold(net)
    >>> r.status, r.resolved, r.proof, r.T.shape
    ('locked', True, ..., (204,))
    >>> r.success, r.message
    (True, 'the cone holds a non-zero state at lam: the threshold, proven')
    >>> bool(r.lower <= r.lam <= r.lower * (1 + 1e-9)), round(net.N_mean * r.lam, 4)
    (True, 8.0329)
    """

    lam: float
    T: np.ndarray | None
    status: str
    lower: float
    upper: float
    n_solves: int
    seconds: float
    check: ConeCheck | None
    n_unproven: int = 0
    network: str = ""
    resolved: bool = True
    proof: str = "farkas"
    exact: bool = False
    method: str = "lp"
    trials: list[tuple[float, str]] = field(default_factory=list, repr=False)
    meta: dict = field(default_factory=dict, repr=False)

    MESSAGES = {"locked": "the cone holds a non-zero state at lam: the threshold",
                "never_locks": "the cone is {0} at every lam: the network never locks"}
    SUCCESS = frozenset(MESSAGES)

    @property
    def success(self) -> bool:
        """The status is an answer and it is proven (``resolved``)."""
        return self.status in self.SUCCESS and self.resolved

    @property
    def message(self) -> str:
        """The status in words, and whether (how far) it is proven."""
        text = self.MESSAGES.get(self.status, self.status)
        if self.resolved:
            return f"{text}, proven"
        return (f"{text}, not proven: lam_c is in [{self.lower!r}, {self.lam!r}] "
                f"(proof {self.proof!r})")

    def _fields(self) -> dict:
        """``lam_c`` and the bracket's proof, ``seed`` where the network's seed is an int."""
        rec = {"lam_c": self.lam, "lower": self.lower, "resolved": self.resolved,
               "proof": self.proof, "exact": self.exact, "method": self.method,
               "n_unproven": self.n_unproven, "network": self.network}
        seed = self.meta.get("seed")
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            rec["seed"] = int(seed)
        return rec
