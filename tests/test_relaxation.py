"""The violation LP on a subset of the caps (ViolationLP.keep_caps): a relaxation
whose solves put back the caps their optimum exceeds, so that each optimum, each
proof and the threshold are the full LP's."""

import numpy as np
import pytest

from polycone import tension_cone, threshold, yarn
from polycone.lpsearch import _Search
from polycone.violation import ViolationLP


@pytest.mark.parametrize("seed", [3, 4])
@pytest.mark.parametrize("factor", [0.97, 1.03])
def test_relaxation_solve_is_the_full_optimum(seed, factor):
    net = yarn(32, 6, 2, sigma=0.3, seed=seed)
    cone = tension_cone(net)
    lam = factor * threshold(net, method="lp").lam
    zero = cone.forced_zeros(lam)
    full = ViolationLP(cone).solve(lam, zero)
    lp = ViolationLP(cone)
    kept = np.random.default_rng(seed).random(cone.n_contacts) < 0.1
    lp.keep_caps(kept)
    rel = lp.solve(lam, zero)
    assert lp.n_cuts > 0  # ten percent of the caps are not enough
    assert abs(rel.s - full.s) <= 1e-9 * max(abs(full.s), 1e-12), (rel.s, full.s)
    if full.s > 0:
        assert rel.proof >= lam  # its certificate proves the full cone {0}
    else:
        T = np.where(zero, 0.0, rel.x[:-1])
        assert cone.check(T * (cone.n_elements / T.sum()), lam * (1 + 1e-9)).ok


def test_relaxation_cut_set_excludes_dead_and_kept_caps():
    net = yarn(16, 4, 2, seed=1)
    cone = tension_cone(net)
    lp = ViolationLP(cone)
    lp.keep_caps(np.ones(cone.n_contacts, bool))
    x = np.append(np.ones(cone.n_elements), -1.0)
    assert not lp.above_s(x, 10.0, np.zeros(cone.n_elements, bool)).any()
    lp.keep_caps(np.zeros(cone.n_contacts, bool))
    # every element zero: every T_m is forced zero, no cap can be cut in
    assert not lp.above_s(x, 10.0, np.ones(cone.n_elements, bool)).any()
    # a large mu with a nonzero D makes caps exceed s = -1
    T = np.arange(1.0, cone.n_elements + 1.0)
    cut = lp.above_s(np.append(T, -1.0), 1e6, np.zeros(cone.n_elements, bool))
    assert cut.any() and np.array_equal(cut, np.abs(cone.D @ T) * 1e6 * lp.f
                                        - lp.f * (cone.M @ T) > -1.0)


@pytest.mark.parametrize("seed", [3, 5])
def test_threshold_on_a_relaxation_is_the_full_one(seed):
    net = yarn(24, 6, 2, seed=seed)
    ref = threshold(net, method="lp")
    search = _Search(net, 1e-9, 1e-9, 1e-11, 1e-7, 1e-12, None, None, True)
    search.lp.keep_caps(np.arange(search.cone.n_contacts) % 7 == 0)
    r = search.run(200)
    assert abs(r.lam - ref.lam) <= 1e-9 * ref.lam, (r.lam, ref.lam)
    assert r.resolved and tension_cone(net).check(r.T, r.lam).ok
    assert search.lp.n_cuts > 0
