"""MaxEntropySampler: continuation bit for bit, chain files, observables, ArviZ."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ensembles import MaxEntropySampler, max_entropy_slack, summarize
from polycone import tension_polytope, threshold, yarn

ROOT = Path(__file__).resolve().parent.parent
KERNELS = [("plain", "scan"), ("plain", "blocks"), ("plain", "tree"), ("plain", "generic"),
           ("sym", "generic")]


@pytest.fixture(scope="module")
def polys():
    out = {}
    for name, sym in (("plain", False), ("sym", True)):
        net = yarn(8, 4, 2, seed=3, symmetrized=sym)
        out[name] = tension_polytope(net, 2 * threshold(net).lam)
    return out


@pytest.mark.parametrize(("net", "kernel"), KERNELS)
def test_continuation_is_one_long_run_bit_for_bit(polys, net, kernel):
    kw = dict(n_chains=3, seed=21, kernel=kernel, keep_every=4)
    one = MaxEntropySampler(polys[net], **kw)
    one.run(draws=150)
    parts = MaxEntropySampler(polys[net], **kw)
    parts.run(draws=7)
    parts.run(draws=61, check_every=1e-5)  # many small blocks
    parts.run(draws=82)
    assert parts.n_draws == one.n_draws == 150
    np.testing.assert_array_equal(parts.order_parameter_draws(), one.order_parameter_draws())
    np.testing.assert_array_equal(parts.chains(discard=0), one.chains(discard=0))
    assert parts.chains(discard=0).shape == (3, 38, polys[net].n_var)  # draws 0, 4, ..., 148
    assert parts.counters() == one.counters()
    other = MaxEntropySampler(polys[net], **{**kw, "seed": 22})
    other.run(draws=10)
    assert not np.array_equal(other.order_parameter_draws(), one.order_parameter_draws()[:, :10])


def test_kept_draws_are_points_of_the_polytope(polys):
    s = MaxEntropySampler(polys["plain"], n_chains=2, seed=3, keep_every=5)
    s.run(draws=100)
    poly = polys["plain"]
    T = s.chains(discard=0, coords="tension").reshape(-1, poly.n_elements)
    np.testing.assert_allclose(T.mean(axis=1), 1.0, rtol=1e-12)
    assert all(poly.cone.check(t, poly.lam).ok for t in T)
    Z = s.chains(discard=0)
    np.testing.assert_allclose(poly.tensions(Z), s.chains(discard=0, coords="tension"),
                               atol=1e-12)
    # the kept draws are draws 0, 5, 10, ... of the order parameter
    np.testing.assert_allclose(poly.order_parameter(Z), s.order_parameter_draws()[:, ::5],
                               rtol=1e-10)


def test_observables_have_errors_per_component(polys):
    s = MaxEntropySampler(polys["plain"], n_chains=4, seed=5, keep_every=1)
    s.run(draws=400)
    poly = polys["plain"]
    R = s.observable()
    ref = summarize(s.order_parameter_draws()[:, 80:])
    assert R.mean == ref.mean and R.mcse == ref.mcse and R.rhat == ref.rhat
    prof = s.observable("profile")
    assert prof.mean.shape == (poly.n_elements,) and np.isclose(prof.mean.sum(), poly.n_elements)
    live = ~poly.zero
    T = s.chains(coords="tension")
    moving = live & (T.std(axis=(0, 1)) > 1e-9)  # (an element can be a fixed share of sum T)
    assert moving.sum() > 0.8 * live.sum()
    assert np.all(prof.mcse[moving] > 0) and np.all(prof.ess[moving] > 2)
    assert np.all(np.isnan(prof.mcse[~moving]))  # no MCSE for a constant: said, not faked
    assert np.all(prof.mean[poly.zero] == 0)
    hist = s.observable("element_tension", bins=np.linspace(0, 10, 51))
    np.testing.assert_allclose(hist.mean.sum(), 1.0, atol=1e-3)  # nearly all below 10 <T>
    # the distribution's mean is the profile's mean over live elements
    centre = 0.5 * (hist.x[1:] + hist.x[:-1]) if hist.x.size == 51 else hist.x
    assert abs(np.sum(centre * hist.mean) - prof.mean[live].mean()) < 0.15
    sl = s.observable("contact_slack", bins=20)
    assert sl.mean.shape == (20,) and sl.frame().shape == (20, 5)
    # a user function of T, vector-valued: first and last element of fiber 0
    off = poly.net.offsets
    f = s.observable(lambda T: T[:, [off[0] + 1, off[1] - 2]])
    np.testing.assert_allclose(f.mean, prof.mean[[off[0] + 1, off[1] - 2]])


def test_chain_file_resumes_bit_for_bit_and_refuses_other_runs(polys, tmp_path):
    path = tmp_path / "chains"
    kw = dict(n_chains=2, seed=8, kernel="blocks", keep_every=2)
    ref = MaxEntropySampler(polys["plain"], **kw)
    ref.run(draws=90)
    a = MaxEntropySampler(polys["plain"], path=path, **kw)
    a.run(draws=40, check_every=1e-5)
    del a  # "interrupted"
    b = MaxEntropySampler(polys["plain"], path=path, **kw)
    assert b.n_draws == 40
    b.run(draws=50)
    np.testing.assert_array_equal(b.order_parameter_draws(), ref.order_parameter_draws())
    np.testing.assert_array_equal(b.chains(discard=0), ref.chains(discard=0))
    with pytest.raises(ValueError, match="seed is"):
        MaxEntropySampler(polys["plain"], path=path, **{**kw, "seed": 9})
    other = polys["sym"]
    with pytest.raises(ValueError, match="network is"):
        MaxEntropySampler(other, path=path, **{**kw, "kernel": "generic"})
    poly2 = tension_polytope(polys["plain"].net, 1.5 * polys["plain"].lam)
    with pytest.raises(ValueError, match="lam is"):
        MaxEntropySampler(poly2, path=path, **kw)


CHILD = """
import sys
from polycone import tension_polytope, threshold, yarn
from ensembles import MaxEntropySampler
net = yarn(8, 4, 2, seed=3)
s = MaxEntropySampler(tension_polytope(net, 2 * threshold(net).lam), n_chains=2, seed=8,
                      kernel="scan", keep_every=3, path=sys.argv[1])
s.run(draws=10**7, check_every=1e-3)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL is POSIX")
def test_kill_9_loses_at_most_the_last_block(polys, tmp_path):
    path = tmp_path / "chains"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(path)], env=env,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(list(path.glob("block-*.npz"))) < 6:
            assert proc.poll() is None, "child ended before it was killed"
            assert time.monotonic() < deadline, "child wrote no blocks"
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    resumed = MaxEntropySampler(polys["plain"], n_chains=2, seed=8, kernel="scan", keep_every=3,
                                path=path)
    n = resumed.n_draws
    assert n > 0
    resumed.run(draws=500 - n % 500 + 7)
    total = resumed.n_draws
    ref = MaxEntropySampler(polys["plain"], n_chains=2, seed=8, kernel="scan", keep_every=3)
    ref.run(draws=total)
    np.testing.assert_array_equal(resumed.order_parameter_draws(), ref.order_parameter_draws())
    np.testing.assert_array_equal(resumed.chains(discard=0), ref.chains(discard=0))


def test_max_entropy_slack_is_the_sampler(polys):
    kw = dict(n_chains=3, seed=4, kernel="blocks")
    r = max_entropy_slack(polys["plain"], target_rel_mcse=None, max_draws=200, **kw)
    s = MaxEntropySampler(polys["plain"], keep_every=0, **kw)
    s.run(draws=200)
    np.testing.assert_array_equal(r.draws, s.order_parameter_draws())
    assert r.value == s.result().value and r.n_steps == 3 * 200 * polys["plain"].dim
    rec = r.record()
    assert {"order_parameter", "order_parameter_se", "ess", "rhat", "n_draws", "seconds",
            "seed", "lam", "n_out_of_range", "n_empty_chords"} <= set(rec)
    with pytest.raises(ValueError, match="keep_every=0"):
        s.chains()


def test_bad_arguments_are_named(polys):
    with pytest.raises(ValueError, match="kernel must be"):
        MaxEntropySampler(polys["plain"], kernel="hmc")
    with pytest.raises(ValueError, match="n_chains"):
        MaxEntropySampler(polys["plain"], n_chains=0)
    with pytest.raises(ValueError, match="Gibbs kernels need non-symmetrized"):
        MaxEntropySampler(polys["sym"], kernel="blocks")
    with pytest.raises(ValueError, match="Gibbs kernels need non-symmetrized"):
        MaxEntropySampler(polys["sym"], kernel="tree")
    s = MaxEntropySampler(polys["plain"], n_chains=2, seed=1)
    with pytest.raises(ValueError, match="give seconds, draws or target_rel_mcse"):
        s.run()
    with pytest.raises(ValueError, match="what must be"):
        s.observable("nonsense")


def test_inference_data_matches_toolkit_diagnostics(polys):
    pytest.importorskip("arviz")
    import arviz as az

    s = MaxEntropySampler(polys["plain"], n_chains=4, seed=6, keep_every=10)
    s.run(draws=500)
    idata = s.to_inference_data(discard=100)
    tab = az.summary(idata, var_names=["order_parameter"], round_to="none")
    ours = summarize(s.order_parameter_draws()[:, 100:])
    row = tab.loc["order_parameter"]
    # 400 draws with ESS ~ 40: the Geyer sequence runs to the end of the split chains,
    # where the toolkit was 0.8% off ArviZ before it stopped at the same lag
    np.testing.assert_allclose(row["mean"], ours.mean, rtol=1e-12)
    np.testing.assert_allclose(row["ess_bulk"], ours.ess, rtol=1e-8)
    np.testing.assert_allclose(row["r_hat"], ours.rhat, rtol=1e-10)
    np.testing.assert_allclose(row["mcse_mean"], ours.mcse, rtol=1e-8)
    try:
        from arviz_stats.base import array_stats
    except ImportError:
        pass
    else:
        x = idata.posterior["order_parameter"].values
        np.testing.assert_allclose(array_stats.ess(x, method="bulk"), ours.ess, rtol=1e-8)
        np.testing.assert_allclose(array_stats.rhat(x, method="rank"), ours.rhat, rtol=1e-10)
        np.testing.assert_allclose(array_stats.mcse(x, method="mean"), ours.mcse, rtol=1e-8)
    kept = idata.kept_draws
    assert kept["T"].shape == (4, 40, polys["plain"].n_elements)
    np.testing.assert_array_equal(kept["T"].values, s.chains(discard=10, coords="tension"))
    np.testing.assert_array_equal(kept["order_parameter"].values,
                                  s.order_parameter_draws()[:, 100::10])
