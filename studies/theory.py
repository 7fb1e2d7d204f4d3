"""Study: exact mean-field curves of the supercritical scenarios (paper Fig. 5 theory).

Writes to ``--out`` (default ``results/theory``):

* ``curves.parquet``: tidy table, one row per (scenario, eps), columns ``scenario``
  (``max_slack``, ``stretch_slip``, ``eq3``, ``asymptote``), ``eps``, ``Lambda``, ``w``,
  ``order_parameter`` (``N<S>/<T>``), ``order_parameter_error`` and ``local_exponent``
  (``d log S/d log epsilon``);
* ``profiles.parquet``: ``s``, ``T`` (``<T> = 1``) and ``profile`` label;
* ``summary.json``: constants and where eq. (3) departs from the exact max-slack curve;
* ``theory.png``: log-log slack versus epsilon, and the critical profile.

Run as ``python -m studies theory [--quick]`` or ``python -m studies.theory``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import optimize

from polycone import theory as th
from studies._common import Modes, figure, mode_values, parser, save, save_table

__all__ = ["MODES", "eq3_departure", "main"]

#: the defaults that differ between the modes (quick, full, what they count)
MODES: Modes = {
    "n_stretch": (49, 121, "stretch-slip curve points"),
    "n_max": (7, 37, "max-slack curve points"),
}


def eq3_departure(level: float) -> float | None:
    """Smallest ``epsilon`` where ``|eq3 / exact - 1|`` reaches ``level`` on the max-slack
    curve, or ``None`` if it never does (the ratio tends to ``1/x0`` as ``epsilon -> inf``).
    """
    if level <= 0:
        raise ValueError(f"level must be > 0, got {level}")

    def gap(log_eps: float) -> float:
        e = float(np.exp(log_eps))
        return float(th.eq3_max_slack(e) / th.max_slack_curve(e)) - 1.0 - level

    # The relative gap rises monotonically from 0 (epsilon -> 0) to 1/x0 - 1.
    if level >= 1 / th.x0() - 1:
        return None
    lo, hi = np.log(1e-6), np.log(1e6)
    if gap(hi) < 0:
        return None
    return float(np.exp(optimize.brentq(gap, lo, hi, xtol=1e-4)))


def _curves(n_stretch: int, n_max: int) -> pd.DataFrame:
    frames = []
    for scenario, n in (("stretch_slip", n_stretch), ("max_slack", n_max)):
        tab = th.scenario_table(scenario, np.logspace(-6, 6, n))
        frames.append(pd.DataFrame(tab).assign(scenario=scenario))
    eps = np.logspace(-6, 6, n_stretch)
    Lam = th.Lambda_c() * (1 + eps)
    nan = np.full_like(eps, np.nan)
    frames.append(pd.DataFrame(dict(
        eps=eps, Lambda=Lam, w=np.sqrt(eps / Lam),  # paper: 1/Lambda + w^2 = 1/Lambda_c
        order_parameter=th.eq3_max_slack(eps), order_parameter_error=nan,
        local_exponent=0.5 + 0.5 * eps / (1 + eps), scenario="eq3")))
    frames.append(pd.DataFrame(dict(
        eps=eps, Lambda=Lam, w=nan, order_parameter=Lam, order_parameter_error=nan,
        local_exponent=eps / (1 + eps), scenario="asymptote")))
    cols = ["scenario", "eps", "Lambda", "w", "order_parameter", "order_parameter_error",
            "local_exponent"]
    return pd.concat(frames, ignore_index=True)[cols]


def _profiles() -> pd.DataFrame:
    s = np.linspace(0, 1, 401)
    rows = [pd.DataFrame(dict(s=s, T=th.critical_profile(s), profile="critical"))]
    for w in (0.1, 0.3):
        rows.append(pd.DataFrame(dict(s=s, T=th.stretch_slip_profile(s, w),
                                      profile=f"stretch_slip w={w}")))
        sol = th.max_slack_point(w, estimate_error=False)
        rows.append(pd.DataFrame(dict(s=s, T=sol.T_at(s), profile=f"max_slack w={w}")))
    return pd.concat(rows, ignore_index=True)


def _figure(curves: pd.DataFrame, profiles: pd.DataFrame, path: Path) -> None:
    fig, (ax, bx) = figure(2, (10, 4.2), style="whitegrid", context="paper")
    styles = {"max_slack": ("-", "max slack (exact)"), "stretch_slip": ("-", "stretch and slip"),
              "eq3": ("--", "paper eq. (3)"), "asymptote": (":", r"asymptote $\Lambda$")}
    for name, (ls, label) in styles.items():
        d = curves[curves.scenario == name]
        ax.loglog(d.eps, d.order_parameter, ls, label=label, lw=1.6)
    ax.set_xlabel(r"$\epsilon = (\Lambda - \Lambda_c)/\Lambda_c$")
    ax.set_ylabel(r"$N\langle S\rangle / \langle T\rangle$")
    ax.legend(frameon=False)
    ax.set_title("mean-field slack")
    for name, d in profiles.groupby("profile", sort=False):
        bx.plot(d.s, d["T"], lw=2.2 if name == "critical" else 1.0,
                ls="-" if name == "critical" else "--", label=name)
    bx.set_xlabel("s")
    bx.set_ylabel(r"$T(s)$, $\langle T\rangle = 1$")
    bx.set_title(rf"critical profile, $\Lambda_c = 4x_0^2 = {th.Lambda_c():.4f}$")
    bx.legend(frameon=False, fontsize=7)
    save(fig, path, dpi=150)


def main(argv: list[str] | None = None) -> None:
    """Compute the exact curves, write table, summary and figure (see module docstring)."""
    ap = parser("theory", __doc__)
    ap.add_argument("--quick", action="store_true", help="coarse epsilon grids (seconds)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    curves = _curves(**mode_values(MODES, args.quick))
    profiles = _profiles()
    save_table(curves, args.out / "curves.parquet")
    save_table(profiles, args.out / "profiles.parquet")
    dep = {f"{lv:g}": eq3_departure(lv) for lv in (0.01, 0.10)}
    summary = dict(
        x0=th.x0(), Lambda_c=th.Lambda_c(), N_lambda_c=th.N_lambda_c(),
        eq3_over_exact_limit=1 / th.x0(), eq3_departure_epsilon=dep,
        seconds=None,
    )
    _figure(curves, profiles, args.out / "theory.png")
    summary["seconds"] = time.perf_counter() - t0
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"x0 = {th.x0():.15f}  Lambda_c = {th.Lambda_c():.15f}  "
          f"N lambda_c = {th.N_lambda_c():.12f}")
    for lv, e in dep.items():
        where = "never (ratio -> 1/x0 = %.5f)" % (1 / th.x0()) if e is None else f"{e:.4g}"
        print(f"eq. (3) departs from exact max slack by {float(lv):.0%}: epsilon = {where}")
    with pd.option_context("display.width", 120, "display.precision", 6):
        sel = curves[curves.scenario.isin(["max_slack", "stretch_slip"])]
        print(sel.iloc[:: max(1, len(sel) // 16)].to_string(index=False))
    print(f"wrote {args.out} in {summary['seconds']:.1f} s")


if __name__ == "__main__":
    main()
