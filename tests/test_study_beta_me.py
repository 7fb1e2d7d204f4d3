"""The beta_me study's analysis on curves whose exponents are known exactly."""

import numpy as np
import pandas as pd
import pytest

from studies.beta_me import EPS, NU, analyse


def _curves(beta_of_N, n_fibres=4, seed=0, c=0.0):
    """Power laws ``a_i eps^beta (1 + c eps)`` per fibre (a_i random), per N."""
    rng = np.random.default_rng(seed)
    rows = []
    for sc, beta_N in beta_of_N.items():
        for N, beta in beta_N.items():
            for i in range(n_fibres):
                a = rng.uniform(0.5, 2.0)
                for e in EPS:
                    y = a * e**beta * (1 + c * e)
                    rows.append({"scenario": sc, "N": N, "sample": i, "eps": e,
                                 "order_parameter": y, "order_parameter_se": 1e-3 * y,
                                 "seconds": 1.0})
    return pd.DataFrame(rows)


def test_local_exponents_of_exact_power_laws():
    curves = _curves({"max_entropy": {10_000: 0.7, 100_000: 0.7},
                      "max_slack": {10_000: 0.5, 100_000: 0.5}})
    summary, local, limits, _ = analyse(curves, x_min=3.0, eps_fit_max=0.1,
                                        mean_field=False, collapse=False)
    # every window of 3 consecutive eps, for each scenario and size
    assert len(local) == 2 * 2 * (len(EPS) - 2)
    for sc, beta in (("max_entropy", 0.7), ("max_slack", 0.5)):
        sub = local[local.scenario == sc]
        np.testing.assert_allclose(sub.beta, beta, atol=1e-12)
        lim = limits[(limits.scenario == sc) & limits.beta_inf.notna()]
        assert len(lim) and np.allclose(lim.beta_inf, beta, atol=1e-9)
        fit = summary[sc]["eps_to_zero"]
        assert fit["beta_0"] == pytest.approx(beta, abs=1e-9)
    assert local.mean_field_max_slack.isna().all()  # not asked


def test_limits_follow_the_size_correction():
    # beta(N) = 0.75 - 2 N^(-1/nu): the N -> infinity limit must undo the drift
    b = {N: 0.75 - 2 * N ** (-1 / NU) for N in (1000, 10_000, 100_000)}
    summary, local, limits, _ = analyse(_curves({"max_entropy": b}), x_min=3.0,
                                        mean_field=False, collapse=False)
    lim = limits[limits.beta_inf.notna() & (limits.sizes >= 2)]
    assert len(lim)
    np.testing.assert_allclose(lim.beta_inf, 0.75, atol=1e-9)
    assert summary["max_entropy"]["eps_to_zero"]["beta_0"] == pytest.approx(0.75, abs=1e-6)
    # the scaling region: at N = 1000 only windows with eps N^(1/2) >= 3 (eps >= 0.095)
    used = limits[limits.sizes == 3]
    assert (used.eps * 1000 ** 0.5 >= 3).all()


def test_eps_correction_is_fitted_out():
    # y = a eps^0.75 (1 + c eps): local exponent 0.75 + c eps / (1 + c eps) -> 0.75
    curves = _curves({"max_entropy": {100_000: 0.75, 1_000_000: 0.75}}, c=0.5)
    summary, local, _, _ = analyse(curves, x_min=3.0, eps_fit_max=0.1, mean_field=False,
                                     collapse=False)
    assert local.beta.max() > 0.76  # the correction is there at eps ~ 0.3
    assert summary["max_entropy"]["eps_to_zero"]["beta_0"] == pytest.approx(0.75, abs=0.01)


def test_too_few_fibres_give_no_exponent():
    curves = _curves({"max_entropy": {1000: 0.7}}, n_fibres=1)
    summary, local, limits, _ = analyse(curves, mean_field=False, collapse=False)
    assert len(local) == 0 and len(limits) == 0


def test_a_gap_in_one_size_makes_no_wide_window():
    curves = _curves({"max_entropy": {1000: 0.7, 10_000: 0.7}})
    # N = 10^4 has only the first and the last two eps so far
    keep = (curves.N == 1000) | curves.eps.isin([EPS[0], EPS[-2], EPS[-1]])
    _, local, _, _ = analyse(curves[keep], mean_field=False, collapse=False)
    assert not (local.N == 10_000).any()
    assert (local.N == 1000).sum() == len(EPS) - 2


def _two_rules():
    """Max-entropy curves under both rules on the same fibres: the second rule's values
    differ from the first's by 3 of their combined MCSE at one point, and it takes half
    the steps; its exponent is 0.7 like the first's."""
    from studies.beta_me import RULES

    first, second = list(RULES)[:2]
    a = _curves({"max_entropy": {1000: 0.7}}).assign(stopping_rule=first, n_steps=100)
    b = a.assign(stopping_rule=second, n_steps=50)
    hit = (b["sample"] == 1) & (b.eps == 0.1)
    b.loc[hit, "order_parameter"] += 3 * np.hypot(a.order_parameter_se[hit],
                                                  b.order_parameter_se[hit])
    return pd.concat([a, b[~hit], b[hit]], ignore_index=True), first, second


def test_compare_rules_reports_the_difference_and_the_cost():
    from studies.beta_me import compare_rules

    curves, first, second = _two_rules()
    t = compare_rules(curves, seed=0)
    pts = t[t.statistic == "point"]
    assert set(pts.stopping_rule) == {first, second}
    assert len(pts) == 2 * len(EPS)
    at = pts[pts.eps == 0.1]
    np.testing.assert_allclose(at.z_max, 3.0, rtol=1e-9)
    np.testing.assert_allclose(pts[pts.eps != 0.1].z_max, 0.0, atol=1e-9)
    steps = pts.pivot(index="eps", columns="stopping_rule", values="n_steps")
    np.testing.assert_allclose(steps[second] / steps[first], 0.5)
    loc = t[(t.statistic == "local_exponent") & (t.stopping_rule == first)]
    assert len(loc) == len(EPS) - 2
    np.testing.assert_allclose(loc.beta, 0.7, atol=1e-12)


def test_read_curves_keeps_the_first_rule_of_a_point(tmp_path):
    from ensembles import run_ensemble
    from studies.beta_me import RULES, read_curves

    first, second = list(RULES)[:2]

    def point(params, seed):
        return {"order_parameter": 1.0 if "stopping_rule" not in params else 2.0,
                "order_parameter_se": 0.1, "n_steps": 10}

    (tmp_path / "samples").mkdir()
    base = {"N": 16, "eps": 0.5}
    run_ensemble(point, base, 2, 0, path=tmp_path / "samples" / "max_entropy_N16_eps0.5.jsonl",
                 workers=1, progress=False)
    run_ensemble(point, base | {"stopping_rule": second}, 3, 0,
                 path=tmp_path / "samples" / f"max_entropy_N16_eps0.5_{second}.jsonl",
                 workers=1, progress=False)
    every = read_curves(tmp_path, every_rule=True)
    assert len(every) == 5
    kept = read_curves(tmp_path)
    assert list(kept["sample"]) == [0, 1, 2]
    assert list(kept.stopping_rule) == [first, first, second]
    assert list(kept.order_parameter) == [1.0, 1.0, 2.0]
