"""Mean-field theory of tension transmission (Warren, Ball & Goldstein 2018, eq. 2).

The tension ``T(s)`` along a fiber, ``s`` the fractional arc length in ``[0, 1]``, obeys

    dT/ds = Lambda * int_0^1 ds' [psi(s, s') T(s') - psi(s', s) T(s)],   T(0) = T(1) = 0,

with ``|psi| <= 1`` the fractional tension transfer and ``Lambda = N lambda / 2``. The mean
slack, normalized as in the paper and in docs/model.md (section 6), is

    N<S> / <T> = Lambda * int int (1 - |psi(s, s')|) T(s) ds ds' / int T ds.

Both supercritical scenarios reach the common large-``Lambda`` asymptote
``N<S> = Lambda <T>``: as ``epsilon -> inf`` the max-slack band fills the square
(``w -> 1``, ``epsilon ~ 0.65 / (1 - w)^2``) and the stretch-and-slip core the fiber
(``w -> 1/2``), so ``psi -> 0`` almost everywhere.

Contents
--------
* closed forms at criticality (``psi = sgn(s' - s)``): ``x0``, ``Lambda_c``, ``N_lambda_c``,
  ``critical_profile``;
* a general solver of eq. (2) for a given kernel, ``solve_mean_field``, spectrally accurate
  for piecewise-constant kernels whose discontinuity lines are declared in a ``Kernel``;
* the supercritical scenarios as exact curves of ``epsilon = (Lambda - Lambda_c) / Lambda_c``:
  max slack (numerical, through the general solver) and stretch and slip (closed form in
  Dawson's integral), with paper eq. (3) and the local exponents ``d log S / d log epsilon``.

All tensions returned are normalized to ``<T> = int_0^1 T ds = 1``; ``slack`` always means the
order parameter ``N<S>/<T>`` (dimensionless, same units as ``Lambda``).

Discretization (``solve_mean_field``)
-------------------------------------
``T(0) = 0`` is built in by writing eq. (2) as ``T = Lambda V K T``, ``V`` the indefinite
integral from 0 and ``K`` the linear integral operator on the right-hand side.
``T(1) = 0`` then holds automatically: ``int_0^1 (K T) ds = 0`` identically (swap ``s`` and
``s'`` in the second term), so eq. (2) is a plain eigenproblem, ``Lambda`` the smallest
positive eigenvalue with a non-negative eigenfunction. ``T`` is represented by its values
at ``p`` Gauss-Legendre nodes on each panel (discontinuous piecewise polynomials of degree
``p - 1``); panel edges are placed on every point where the exact ``T`` has a kink (found
by propagating the kernel's discontinuity lines, see ``Kernel``), and every ``s'``
integral is split at the kernel's discontinuities, so that for a piecewise-constant kernel
all integrals of the discrete ``T`` are exact. What remains is the interpolation error of a
piecewise-analytic function, hence the claimed (and tested) orders:

* ``p``-refinement on a fixed mesh: geometric (spectral) decay of every error;
* ``h``-refinement at fixed ``p`` (``panels`` doubled): eigenvalue error ``O(h^(2p))``
  (Gauss-point collocation superconvergence), nodal tension error ``O(h^(p+1))``, on meshes
  mapped into themselves by the kernel's diagonal shifts ``s -> s + c`` (always so for
  ``sgn`` and stretch and slip; for the max-slack band when ``w`` is a multiple of
  ``1/panels``). Otherwise ``C(s + c)`` of the discrete ``T`` kinks inside panels and the
  ``h``-order drops to about ``p + 1``, while ``p``-convergence stays geometric.

The error estimate reported with each value is its difference from a solve with ``p - 4``
nodes per panel: an upper bound under geometric convergence.
"""

from __future__ import annotations

from .critical import Lambda_c, N_lambda_c, critical_profile, x0
from .curves import (
    SCENARIOS,
    eq3_max_slack,
    local_exponent,
    max_slack_curve,
    max_slack_point,
    scenario_table,
)
from .solver import (
    Kernel,
    MeanFieldSolution,
    critical_kernel,
    max_slack_kernel,
    solve_mean_field,
    stretch_slip_kernel,
)
from .stretch_slip import stretch_slip_curve, stretch_slip_Lambda, stretch_slip_profile

__all__ = [
    "SCENARIOS",
    "Kernel",
    "MeanFieldSolution",
    "Lambda_c",
    "N_lambda_c",
    "critical_kernel",
    "critical_profile",
    "eq3_max_slack",
    "local_exponent",
    "max_slack_curve",
    "scenario_table",
    "max_slack_kernel",
    "max_slack_point",
    "solve_mean_field",
    "stretch_slip_Lambda",
    "stretch_slip_curve",
    "stretch_slip_kernel",
    "stretch_slip_profile",
    "x0",
]


