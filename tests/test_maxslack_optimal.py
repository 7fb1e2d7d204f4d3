"""Max slack is optimal, not only feasible, when ``xi`` varies: its optimum against an
independent LP written from docs/model.md's definitions and the network's tables alone
(no matrix, scaling or tolerance of the library)."""

import numpy as np
import pytest
from scipy.optimize import linprog

from polycone import max_slack, self_coupled_fiber, threshold, yarn


def reference_max_slack(net, lam: float) -> tuple[float, np.ndarray]:
    """``N<S>/<T>`` at the max-slack optimum and its tensions, by ``linprog`` on
    variables ``(T, s)``: maximize ``sum_c s_c`` subject to ``0 <= s_c <= lam xi_c T_m,c
    -+ D_c`` (docs/model.md sections 2 and 6), force balance ``D_a + D_b = 0``, free end
    elements at 0, ``T >= 0`` and ``sum T = n_elements`` (so ``<T> = 1``)."""
    start = np.concatenate([[0], np.cumsum(np.asarray(net.N) + 1)])
    ne, nc = int(start[-1]), len(net.xi)

    def el(f, e):
        return int(start[f] + e)

    A_eq, b_eq, A_ub = [], [], []
    for c in range(nc):
        fa, ka, fb, kb = (int(net.fiber_a[c]), int(net.k_a[c]), int(net.fiber_b[c]),
                          int(net.k_b[c]))
        D = np.zeros(ne + nc)  # D_a as a row, the change of fiber a's tension across c
        D[el(fa, ka)] += 1.0
        D[el(fa, ka - 1)] -= 1.0
        row = D.copy()  # balance: D_a + D_b = 0
        row[el(fb, kb)] += 1.0
        row[el(fb, kb - 1)] -= 1.0
        A_eq.append(row)
        b_eq.append(0.0)
        Tm = np.zeros(ne + nc)
        if net.symmetrized:
            for f, k in ((fa, ka), (fb, kb)):
                Tm[el(f, k)] += 0.25
                Tm[el(f, k - 1)] += 0.25
        else:
            f, k = (fa, ka) if net.over_a[c] else (fb, kb)
            Tm[el(f, k)] += 0.5
            Tm[el(f, k - 1)] += 0.5
        for sign in (1.0, -1.0):  # s_c + sign D_a - lam xi_c T_m <= 0
            row = sign * D - lam * float(net.xi[c]) * Tm
            row[ne + c] = 1.0
            A_ub.append(row)
    mean = np.zeros(ne + nc)
    mean[:ne] = 1.0
    A_eq.append(mean)
    b_eq.append(float(ne))
    bounds = [(0, None)] * (ne + nc)
    for f in range(len(net.N)):
        if net.free_start[f]:
            bounds[el(f, 0)] = (0, 0)
        if net.free_end[f]:
            bounds[el(f, int(net.N[f]))] = (0, 0)
    cost = np.zeros(ne + nc)
    cost[ne:] = -1.0
    res = linprog(cost, A_ub=np.array(A_ub), b_ub=np.zeros(len(A_ub)), A_eq=np.array(A_eq),
                  b_eq=np.array(b_eq), bounds=bounds, method="highs",
                  options={"primal_feasibility_tolerance": 1e-10,
                           "dual_feasibility_tolerance": 1e-10})
    assert res.status == 0, res.message
    return float(net.N_mean * -res.fun / (2 * nc)), res.x[:ne]


def own_order_parameter(net, T: np.ndarray, lam: float) -> float:
    """``N<S>/<T>`` of tensions ``T`` from the definitions, contact by contact."""
    start = np.concatenate([[0], np.cumsum(np.asarray(net.N) + 1)])
    S = 0.0
    for c in range(len(net.xi)):
        fa, ka, fb, kb = net.fiber_a[c], net.k_a[c], net.fiber_b[c], net.k_b[c]
        Da = T[start[fa] + ka] - T[start[fa] + ka - 1]
        if net.symmetrized:
            Tm = (T[start[fa] + ka] + T[start[fa] + ka - 1] + T[start[fb] + kb]
                  + T[start[fb] + kb - 1]) / 4
        else:
            f, k = (fa, ka) if net.over_a[c] else (fb, kb)
            Tm = (T[start[f] + k] + T[start[f] + k - 1]) / 2
        S += lam * net.xi[c] * Tm - abs(Da)
    return float(net.N_mean * S / (2 * len(net.xi)) / T.mean())


NETWORKS = [
    *[(f"yarn sigma=0.5 seed={s}", lambda s=s: yarn(12, 6, 2, sigma=0.5, seed=s))
      for s in (1, 2, 3)],
    ("yarn sigma=0.3 symmetrized", lambda: yarn(10, 6, 2, sigma=0.3, symmetrized=True,
                                                seed=4)),
    *[(f"self-coupled sigma=0.5 seed={s}", lambda s=s: self_coupled_fiber(40, sigma=0.5,
                                                                          seed=s))
      for s in (5, 6)],
    ("self-coupled sigma=0.2 gamma", lambda: self_coupled_fiber(30, sigma=0.2, seed=7,
                                                                distribution="gamma")),
]


@pytest.mark.parametrize("name,make", NETWORKS, ids=[n for n, _ in NETWORKS])
def test_max_slack_optimum_matches_an_independent_lp(name, make):
    net = make()
    lam_c = threshold(net).lam
    for eps in (0.05, 1.0, 10.0):
        lam = lam_c * (1 + eps)
        want, T_ref = reference_max_slack(net, lam)
        got = max_slack(net, lam)
        # the reference optimum is attained by the reference tensions ...
        assert own_order_parameter(net, T_ref, lam) == pytest.approx(want, rel=1e-7)
        # ... and max_slack's tensions reach it, by the definitions and by its record
        assert own_order_parameter(net, got.T, lam) == pytest.approx(want, rel=1e-6), name
        assert got.order_parameter == pytest.approx(want, rel=1e-6), (name, eps)


@pytest.mark.parametrize("name,make", NETWORKS[::3], ids=[n for n, _ in NETWORKS[::3]])
def test_slack_bound_bounds_the_optimum_and_the_record_is_timed(name, make):
    from polycone import slack_bound, tension_cone

    net = make()
    lam = 2 * threshold(net).lam
    got = max_slack(net, lam)
    assert got.order_parameter <= got.bound == slack_bound(tension_cone(net), lam)
    assert 0 < got.seconds < 60


def test_slack_bound_is_zero_where_every_element_is_forced_to_zero():
    from test_cone import net_of

    from polycone import slack_bound, tension_cone

    # test_cone's splice whose cascade of forced zeros kills every element below 2/xi1
    net = net_of([2, 2], [False, True], [True, False],
                 [(0, 1, 1, 1, False, 1.0), (0, 2, 1, 2, False, 0.5)])
    assert slack_bound(tension_cone(net), 1.0) == 0.0
    assert slack_bound(tension_cone(net), 2.0) > 0.0
