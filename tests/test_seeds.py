"""The seed rule (:mod:`polycone.seeds`): one set of seed values everywhere, children by
key, and one network per sample whatever the task."""

import numpy as np
import pytest

import polycone
from ensembles.chains.store import network_fingerprint
from ensembles.disorder import tasks
from ensembles.disorder.runner import run_ensemble
from polycone.seeds import as_generator, child_seed, network_seed, root_seed, sample_seed


def test_values_the_rule_allows():
    ints = as_generator(7).integers(2**62, size=3)
    for seed in (7, [7], np.random.SeedSequence(7)):
        np.testing.assert_array_equal(as_generator(seed).integers(2**62, size=3), ints)
    g = np.random.default_rng(7)
    assert as_generator(g) is g  # a Generator is used as it is, as check_random_state does
    # a Generator that splits gives a root reproducible from its state, and advances it
    a, b = root_seed(np.random.default_rng(3)), root_seed(np.random.default_rng(3))
    assert a.entropy == b.entropy
    g = np.random.default_rng(3)
    assert root_seed(g).entropy != root_seed(g).entropy
    for bad in (1.5, "7", True, -1, np.random.RandomState(0)):
        with pytest.raises(ValueError, match="seed must be None, an int >= 0"):
            root_seed(bad)
    with pytest.raises(ValueError, match="keys must be one or more ints >= 0"):
        child_seed(3, -1)


def test_children_by_key_match_spawn_and_ignore_earlier_spawns():
    kids = np.random.SeedSequence(11).spawn(4)
    root = np.random.SeedSequence(11)
    root.spawn(9)  # earlier spawns of the caller's sequence must not shift children
    for i, kid in enumerate(kids):
        assert sample_seed(root, i).spawn_key == kid.spawn_key == (i,)
        assert np.array_equal(sample_seed(11, i).generate_state(4), kid.generate_state(4))
        assert network_seed(kid).spawn_key == (i, 0)


def _capture(monkeypatch) -> list[str]:
    """Record the fingerprint of every network the builders make (the tasks import them
    from :mod:`polycone` when called)."""
    seen: list[str] = []
    for name in ("yarn", "self_coupled_fiber"):
        build = getattr(polycone, name)

        def wrapped(*args, _build=build, **kwargs):
            net = _build(*args, **kwargs)
            seen.append(network_fingerprint(net))
            return net

        monkeypatch.setattr(polycone, name, wrapped)
    return seen


def test_every_self_coupled_task_of_a_sample_sees_one_network(monkeypatch):
    seen = _capture(monkeypatch)
    sample = sample_seed(2018, 3)
    p = {"N": 12, "sigma": 0.3}
    records = [
        tasks.self_coupled_threshold(p, sample),
        tasks.self_coupled_max_slack({**p, "eps_lo": 0.1, "eps_hi": 1.0, "per_decade": 1},
                                     sample),
        tasks.self_coupled_max_entropy({**p, "eps": 1.0, "target": 0.5, "budget": 0.2,
                                        "threads": 1}, sample),
    ]
    want = network_fingerprint(polycone.self_coupled_fiber(12, sigma=0.3,
                                                           seed=network_seed(sample)))
    assert set(seen) == {want}
    assert [r["network_fingerprint"] for r in records] == [want] * 3
    # another sample is another network
    other = tasks.self_coupled_threshold(p, sample_seed(2018, 4))["network_fingerprint"]
    assert other != want


def test_every_yarn_task_of_a_sample_sees_one_network(monkeypatch):
    from studies.failure import yarn_failure
    from studies.slack import edge_task

    seen = _capture(monkeypatch)
    sample = sample_seed(5, 1)
    p = {"N": 8, "m": 6, "r": 2, "sigma": 0.3, "variant": "baseline"}
    tasks.yarn_threshold({**p, "symmetrized": False, "distribution": "uniform"}, sample)
    edge_task({**p, "eps": 1.0, "n_edges": 3}, sample)
    yarn_failure({**p, "factor": 2.0, "tie_break": "index"}, sample)
    built = list(seen)
    want = network_fingerprint(polycone.yarn(8, 6, 2, sigma=0.3, seed=network_seed(sample)))
    assert built == [want] * 3


def test_tables_of_two_tasks_join_on_the_same_networks():
    p = {"N": 10, "sigma": 0.2}
    a = run_ensemble(tasks.self_coupled_threshold, p, 3, 9, workers=1, progress=False)
    b = run_ensemble(tasks.self_coupled_max_slack,
                     {**p, "eps_lo": 1.0, "eps_hi": 1.0, "per_decade": 1}, 3, 9, workers=1,
                     progress=False)
    assert list(a.network_fingerprint) == list(b.network_fingerprint)
    assert a.network_fingerprint.nunique() == 3
    np.testing.assert_allclose(a.lam_c, b.lam_c, rtol=1e-12)
