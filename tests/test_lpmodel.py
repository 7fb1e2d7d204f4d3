"""The LP model layer (polycone.lpmodel): checked options through the public API, the
retry rule on planted failures, statuses in words, warm changes against fresh models,
and the layer against an independent solve (scipy's interior point) on random LPs."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import linprog

from polycone import (
    LPError,
    MaxSlackLP,
    StrengthLP,
    max_slack,
    progressive_failure,
    random_edges,
    strength,
    threshold,
    yarn,
)
from polycone._highs import OPTIONS_URL
from polycone.lpmodel import (
    LPInfeasible,
    LPLimitReached,
    LPModel,
    LPSolverFailed,
    LPUnbounded,
)

NET = yarn(8, 6, 2, seed=1)
LAM = 1.5 * threshold(NET).lam
RAW = ("kInfeasible", "kUnbounded", "HighsModelStatus", "HiGHS returned", "'Infeasible'")

# ------------------------------------------------------------------ options


@pytest.mark.parametrize("call", [
    lambda o: max_slack(NET, LAM, options=o),
    lambda o: MaxSlackLP(NET, options=o),
    lambda o: random_edges(NET, LAM, 2, options=o),
    lambda o: strength(NET, LAM, options=o),
    lambda o: progressive_failure(NET, LAM, options=o),
    lambda o: StrengthLP(NET, LAM, options=o),
], ids=["max_slack", "MaxSlackLP", "random_edges", "strength", "progressive_failure",
        "StrengthLP"])
def test_unknown_option_is_refused_naming_it_and_the_list(call):
    with pytest.raises(ValueError, match=r"'no_such' = 1 refused: no such HiGHS option") as e:
        call({"no_such": 1})
    assert OPTIONS_URL in str(e.value)  # where the options are listed


@pytest.mark.parametrize("option, value, kind", [
    ("primal_feasibility_tolerance", "tight", "a float"),
    ("presolve", 1, "a string"),
    ("simplex_strategy", 1.5, "an int"),
    ("time_limit", -1.0, "a float"),  # the right type, out of range
])
def test_wrong_value_is_refused_naming_the_type(option, value, kind):
    with pytest.raises(ValueError, match=f"'{option}' = {value!r} refused: it takes {kind}"):
        max_slack(NET, LAM, options={option: value})
    with pytest.raises(ValueError, match=f"'{option}'"):
        progressive_failure(NET, LAM, options={option: value})


def test_unknown_backend_is_refused():
    lp = LPModel(np.ones(1), sp.csc_array(np.ones((1, 1))), [1.0], [2.0])
    with pytest.raises(ValueError, match=r"backend must be one of \('highs-simplex', "):
        lp.solve(backend="clarabel")


# ------------------------------------------------------------------ the retry rule


def _toy(**kwargs):
    """max x0 + 2 x1 + 3 x2 over x0 + x1 + x2 <= 1, x1 <= 0.5 (optimum x2 = 1)."""
    A = sp.csc_array(np.array([[1.0, 1.0, 1.0], [0.0, 1.0, 0.0]]))
    return LPModel(np.array([1.0, 2.0, 3.0]), A, [-np.inf, -np.inf], [1.0, 0.5],
                   maximize=True, **kwargs)


def test_an_iteration_limit_is_retried_up_to_the_interior_point():
    """A simplex iteration limit of 0 stops both simplex attempts; the interior point
    (with crossover) does not use that limit and answers, each attempt recorded."""
    s = _toy(options={"simplex_iteration_limit": 0}).solve()
    assert s.status == "optimal" and s.backend == "highs-ipm"
    assert s.attempts == ("dual simplex: limit reached", "cold dual simplex: limit reached",
                          "interior point with crossover: optimal")
    assert s.n_retries == 2 and s.n_solves == 3 and s.ipm_iterations > 0
    np.testing.assert_allclose(s.x, [0.0, 0.0, 1.0], atol=1e-9)
    assert s.lp_objective == pytest.approx(3.0, abs=1e-9)
    rec = s.record()
    assert rec["n_retries"] == 2 and rec["backend"] == "highs-ipm"


def test_a_failed_first_attempt_is_retried_cold(monkeypatch):
    """A first attempt without a verdict (planted) is followed by a cold dual simplex,
    which gives the same optimum as an unplanted solve."""
    want = _toy().solve()
    real, calls = LPModel._attempt, []

    def planted(self, backend, strategy, crossover, presolve=None):
        calls.append((backend, strategy))
        if len(calls) == 1:
            self.h.run()
            return "failed", "ended without an answer (planted)", 7, 0
        return real(self, backend, strategy, crossover, presolve)

    monkeypatch.setattr(LPModel, "_attempt", planted)
    lp = _toy(options={"simplex_strategy": 4})
    got = lp.solve()
    assert calls == [("highs-simplex", 4), ("highs-simplex", 1)]
    assert got.attempts == ("primal simplex: no verdict", "cold dual simplex: optimal")
    np.testing.assert_array_equal(got.x, want.x)
    assert got.iterations >= 7 and lp.n_solves == 2


def test_a_warm_infeasible_answer_is_checked_cold():
    """Infeasible is a verdict only from a cold simplex: after a warm solve, a cone
    that became {0} is confirmed by a cold dual simplex before it raises."""
    lp = _toy()
    lp.solve()
    lp.set_col_bounds([0, 1, 2], 1.0, 1.0)  # sum x = 3 > 1: empty
    with pytest.raises(LPInfeasible) as e:
        lp.solve()
    assert e.value.solve.attempts == ("warm dual simplex: infeasible",
                                      "cold dual simplex: infeasible")
    fresh = _toy()
    fresh.set_col_bounds([0, 1, 2], 1.0, 1.0)
    with pytest.raises(LPInfeasible) as e:
        fresh.solve()
    assert e.value.solve.attempts == ("dual simplex: infeasible",)  # cold: no retry


def test_max_slack_answers_through_the_retry():
    """Through the public API: with every simplex attempt stopped at 0 iterations, the
    interior point with crossover still gives the max-slack optimum."""
    ref = max_slack(NET, LAM)
    lp = MaxSlackLP(NET, options={"simplex_iteration_limit": 0})
    got = lp.solve(LAM)
    assert got.check.ok
    assert got.order_parameter == pytest.approx(ref.order_parameter, rel=1e-9)
    assert lp.lp.last.backend == "highs-ipm" and lp.lp.last.n_retries == 2


# ------------------------------------------------------------------ statuses in words


def test_infeasible_model_message():
    A = sp.csc_array(np.array([[1.0, 1.0]]))
    lp = LPModel(np.ones(2), A, [2.0], [np.inf], col_upper=[0.5, 0.5], what="toy LP")
    with pytest.raises(LPInfeasible) as e:
        lp.solve(where=" at lam = 1.0", note="; network: toy", hints={
            "infeasible": " (below the threshold?)"})
    msg = str(e.value)
    assert msg == ("the toy LP at lam = 1.0 is infeasible: no point satisfies its "
                   "constraints (below the threshold?); network: toy")
    assert not any(r in msg for r in RAW)
    assert isinstance(e.value, LPError) and e.value.solve.status == "infeasible"
    assert lp.solve(accept=("optimal", "infeasible")).status == "infeasible"


def test_unbounded_model_message():
    A = sp.csc_array(np.array([[1.0, -1.0]]))
    lp = LPModel(np.array([-1.0, 0.0]), A, [0.0], [0.0], what="toy LP")  # min -x0, x0 = x1
    with pytest.raises(LPUnbounded) as e:
        lp.solve()
    msg = str(e.value)
    assert msg == "the toy LP is unbounded: its objective improves without limit along a ray"
    assert not any(r in msg for r in RAW)
    assert e.value.solve.attempts == ("dual simplex: unbounded",)


def test_limit_message_names_the_option():
    with pytest.raises(LPLimitReached, match=r"time limit before an optimum \(option "
                                             r"time_limit\)") as e:
        _toy(time_limit=0.0).solve()
    assert e.value.solve.n_retries == 2
    assert "attempts: dual simplex: limit reached" in str(e.value)
    assert issubclass(LPSolverFailed, LPError)


def test_max_slack_below_threshold_says_infeasible_in_words():
    with pytest.raises(LPInfeasible) as e:
        max_slack(NET, 0.9 * threshold(NET).lam)
    msg = str(e.value)
    assert msg.startswith("the slice LP at lam = ") and "is infeasible" in msg
    assert "lam below the sample's threshold" in msg and NET.identity() in msg
    assert not any(r in msg for r in RAW)


def test_polytope_vertex_lp_below_threshold_is_a_polytope_error():
    """The polytope's vertex LP keeps its own error type and words on the layer."""
    from polycone import PolytopeError, tension_cone
    from polycone.polytope import _cone_lp

    net = yarn(16, 6, 2, sigma=0.3, seed=2)
    cone, lam_c = tension_cone(net), threshold(net).lam
    act = np.ones(cone.n_contacts, dtype=bool)

    def vertex(lam):
        return _cone_lp(cone, lam, cone.forced_zeros(lam), act,
                        objective=np.ones(cone.n_elements), depth=False)[:-1]

    T = vertex(1.5 * lam_c)
    assert cone.check(T / T.mean(), 1.5 * lam_c).ok
    with pytest.raises(PolytopeError, match=r"holds no T != 0 \(LP infeasible\)"):
        vertex(0.95 * lam_c)


# ------------------------------------------------------------------ against scipy


def _random_lp(rng):
    m, n = int(rng.integers(1, 7)), int(rng.integers(1, 6))
    A = rng.standard_normal((m, n)) * (rng.random((m, n)) < 0.7)
    b = rng.standard_normal(m) + (1.0 if rng.random() < 0.7 else -0.5)
    lo = np.where(rng.random(n) < 0.8, 0.0, -np.inf)
    hi = np.where(rng.random(n) < 0.5, rng.random(n) * 3, np.inf)
    hi = np.maximum(hi, lo)
    return rng.standard_normal(n), A, b, lo, hi


def test_layer_against_scipy_interior_point_on_random_lps():
    """200 random small LPs (optimal, infeasible and unbounded ones): the same verdict
    as scipy's HiGHS interior point, the same optimum to 1e-7, and a feasible x."""
    rng = np.random.default_rng(25)
    seen = {"optimal": 0, "infeasible": 0, "unbounded": 0}
    for _ in range(200):
        c, A, b, lo, hi = _random_lp(rng)
        bounds = [(None if np.isinf(u) else u, None if np.isinf(v) else v)
                  for u, v in zip(lo, hi, strict=True)]
        ref = linprog(c, A_ub=A, b_ub=b, bounds=bounds, method="highs-ipm")
        got = LPModel.from_linprog(c, A_ub=A, b_ub=b, bounds=bounds).solve(
            accept=("optimal", "infeasible", "unbounded"))
        want = {0: "optimal", 2: "infeasible", 3: "unbounded"}[ref.status]
        assert got.status == want, (got.attempts, ref.message)
        seen[want] += 1
        if want == "optimal":
            assert got.lp_objective == pytest.approx(ref.fun, abs=1e-7, rel=1e-7)
            assert np.all(A @ got.x <= b + 1e-9)
            assert np.all(got.x >= lo - 1e-9) and np.all(got.x <= hi + 1e-9)
            assert float(c @ got.x) == pytest.approx(got.lp_objective, abs=1e-9)
    assert min(seen.values()) >= 10, seen  # every verdict exercised


def test_interior_point_backend_agrees_with_simplex():
    rng = np.random.default_rng(3)
    for _ in range(20):
        c, A, b, lo, hi = _random_lp(rng)
        lp = LPModel(c, sp.csc_array(A), np.full(len(b), -np.inf), b, lo, hi)
        s = lp.solve(accept=("optimal", "infeasible", "unbounded"))
        if s.status != "optimal":
            continue
        lp.cold()
        for cross, pre in ((True, None), (False, True)):
            t = lp.solve(backend="highs-ipm", crossover=cross, presolve=pre)
            # (presolve may solve a small LP outright: no interior-point iteration)
            assert t.backend == "highs-ipm" and (t.ipm_iterations > 0 or pre)
            assert t.attempts[0].startswith("interior point")
            assert t.lp_objective == pytest.approx(s.lp_objective, abs=1e-7)
            assert lp.h.getOptionValue("presolve")[1] == "off"  # the model's, restored


# ------------------------------------------------------------------ warm changes


def test_warm_changes_match_a_fresh_model():
    """New values on the pattern, costs and bounds, re-solved warm, give the optimum of
    a model built fresh from the changed data."""
    rng = np.random.default_rng(7)
    n, m = 6, 4
    A = sp.random_array((m, n), density=0.7, rng=rng, format="csc") + sp.eye_array(m, n)
    A = sp.csc_array(A)
    b, c = np.full(m, 2.0), -rng.random(n)
    lp = LPModel(c, A, np.full(m, -np.inf), b, 0.0, 1.0)
    lp.solve()
    new_values, new_c = A.data * rng.uniform(0.5, 1.5, A.data.size), -rng.random(n)
    lp.set_values(new_values, cost=new_c)
    lp.set_col_bounds([0, 2], 0.0, 0.25)
    warm = lp.solve()
    assert warm.attempts[0].startswith("warm dual simplex")
    hi = np.ones(n)
    hi[[0, 2]] = 0.25
    A2 = sp.csc_array((new_values, A.indices, A.indptr), shape=A.shape)
    fresh = LPModel(new_c, A2, np.full(m, -np.inf), b, 0.0, hi).solve()
    assert warm.lp_objective == pytest.approx(fresh.lp_objective, abs=1e-12)
    lp.set_costs(-new_c, maximize=True)  # the same problem, as a maximization
    assert lp.solve().lp_objective == pytest.approx(-fresh.lp_objective, abs=1e-12)
    with pytest.raises(ValueError, match="value must have"):
        lp.set_values(np.ones(3))


def test_from_parts_and_bounds_are_checked():
    with pytest.raises(ValueError, match="col_upper must have length 2"):
        LPModel(np.ones(2), sp.csc_array(np.ones((1, 2))), [0.0], [1.0], col_upper=[1.0] * 3)
    with pytest.raises(ValueError, match="bounds must be one"):
        LPModel.from_linprog(np.ones(2), A_ub=np.ones((1, 2)), b_ub=[1.0],
                             bounds=[(0, 1)] * 3)


def test_no_hand_built_lp_outside_the_layer():
    """HiGHS models are passed and scipy's linprog called only by the layer itself, the
    naive reference method (an independent solve on purpose) and the violation LP
    (still to move onto the layer)."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    call = re.compile(r"\.passModel\(|(?<![\w.])linprog\(|highspy\.Highs\(\)")
    found = sorted(str(p.relative_to(root)) for pkg in ("polycone", "ensembles", "studies")
                   for p in (root / pkg).rglob("*.py") if call.search(p.read_text()))
    assert found == ["polycone/_highs.py", "polycone/lpmodel.py", "polycone/naive.py",
                     "polycone/violation.py"]
