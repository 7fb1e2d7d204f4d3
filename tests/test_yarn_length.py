"""The yarn_length study: cell statistics, resume, the offsets record, flags."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from ensembles import read_results
from polycone import relabel_fibers, reverse_fibers, threshold, yarn
from studies import yarn_length as yl

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

TINY_N = [24, 32]
TINY_SAMPLES = 8


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """The study on a tiny grid (m = 6, sigma = 0, N = 24 and 32, 8 samples each)."""
    out = tmp_path_factory.mktemp("yarn_length")
    points = yl.grid(["m6"], TINY_N, TINY_SAMPLES, 3)
    samples, summary = yl.run_points(out, points, seed=7, method="auto", common=False,
                                     workers=1, progress=False)
    return out, samples, summary


def test_cell_statistics_against_direct_computation(tiny):
    _, samples, summary = tiny
    assert list(summary.N) == TINY_N and (summary.n == TINY_SAMPLES).all()
    for row in summary.itertuples():
        sub = samples[samples.N == row.N]
        x = sub.N_lam_c.to_numpy()
        assert row.median == pytest.approx(np.median(x))
        fin = x[np.isfinite(x)]
        assert row.mean == pytest.approx(fin.mean())
        assert row.mean_se == pytest.approx(fin.std(ddof=1) / np.sqrt(fin.size))
        q75, q25 = np.quantile(fin, [0.75, 0.25])
        assert row.width == pytest.approx((q75 - q25) / 1.3489795, rel=1e-6)
        assert row.width_se > 0 or q75 == q25
        # sigma = 0: every breakpoint is 2, so a local lock is exactly N lam_c = 2N
        k = int(np.sum(x == 2 * row.N))
        assert row.local_lock_frac == pytest.approx(k / x.size)
        p = k / x.size
        assert row.local_lock_se == pytest.approx(np.sqrt(p * (1 - p) / x.size))
        assert row.local_lock_hi95 >= p and row.never_hi95 > 0  # Wilson: > 0 at 0 of n
        assert row.never_frac == pytest.approx(np.mean(np.isinf(x)))
        lo, hi = sorted(x)[0], sorted(x)[-1]
        assert lo <= row.median_lo95 <= row.median <= row.median_hi95 <= hi


@pytest.mark.parametrize("N,m,sigma,seed,pinned", [
    (16, 4, 0.0, 113, True),  # pinned at 2 (tests/test_metamorphic.py)
    (8, 4, 0.3, 1, True),  # pinned at 2/xi
    (16, 6, 0.0, 1, False),
])
def test_local_lock_flag(N, m, sigma, seed, pinned):
    p = {"N": N, "m": m, "r": 2, "sigma": sigma, "variant": "baseline", "method": "auto"}
    rec = yl.yarn_sample(p, seed)
    net = yarn(N, m, 2, sigma=sigma, seed=seed)
    assert rec["local_lock"] is pinned and not rec["never"] and not rec["failed"]
    on_breakpoint = np.isclose(rec["N_lam_c"] / N, 2 / net.xi, rtol=1e-12, atol=0).any()
    assert on_breakpoint is np.bool_(pinned)
    assert rec["N_lam_c"] <= N * 2 / net.xi.min() * (1 + 1e-12)  # the local-lock bound


def test_samples_are_the_builders_thresholds(tiny):
    """Each record is the threshold of the runner's child seed, to the last digit."""
    _, samples, _ = tiny
    row = samples[samples.N == 24].iloc[3]
    p = {"variant": "baseline", "m": 6, "sigma": 0.0, "N": 24}
    child = np.random.SeedSequence(yl.root_seed(7, p, False)).spawn(TINY_SAMPLES)[3]
    net = yarn(24, 6, 2, seed=child)
    assert row.N_lam_c == 24 * threshold(net).lam
    offsets = [row[f"offset_{i}"] for i in range(6)]
    np.testing.assert_array_equal(np.array(offsets) * 24, net.meta["row_offsets"])
    assert (row.min_gap, row.max_gap) == yl.offset_gaps(np.array(offsets))


@pytest.mark.parametrize("N,m,seed", [(8, 6, 1), (16, 12, 5), (10, 4, 9)])
def test_meta_offsets_are_the_geometry(N, m, seed):
    """The recorded o_i place every contact: both sides of a contact sit in one column
    (col = (o_i + j N + k - 1) mod L for fibre i r + j), and every row fills each
    column once."""
    r = 2
    net = yarn(N, m, r, seed=seed)
    o = np.array(net.meta["row_offsets"])
    assert o.shape == (m,) and o.min() >= 0 and o.max() < N

    def column(f, k):
        return (o[f // r] + (f % r) * N + k - 1) % (r * N)

    np.testing.assert_array_equal(column(net.fiber_a, net.k_a), column(net.fiber_b, net.k_b))
    cols = column(np.r_[net.fiber_a, net.fiber_b], np.r_[net.k_a, net.k_b])
    np.testing.assert_array_equal(np.bincount(cols), np.full(r * N, m))
    other = np.array(yarn(N, m, r, seed=seed + 1).meta["row_offsets"])
    assert not np.array_equal(o, other) or N < 4  # the record follows the seed


def test_offset_gaps_closed_form():
    assert yl.offset_gaps(np.array([0.0, 0.25, 0.5])) == (0.25, 0.5)
    mn, mx = yl.offset_gaps(np.array([0.9, 0.1]))  # around the circle
    assert mn == pytest.approx(0.2) and mx == pytest.approx(0.8)
    assert yl.offset_gaps(np.array([0.3, 0.3, 0.7]))[0] == 0.0


def test_profile_invariant_under_relabelling_and_reversal():
    net = yarn(16, 6, 2, seed=3)
    T = threshold(net).T
    ref = yl._profile(net, T, 8)
    assert ref.mean() == pytest.approx(1.0, rel=0.1)
    np.testing.assert_allclose(ref, ref[::-1])
    for moved, emap in (reverse_fibers(net),
                        relabel_fibers(net, np.random.default_rng(0).permutation(12))):
        T2 = np.empty_like(T)
        T2[emap] = T
        np.testing.assert_allclose(yl._profile(moved, T2, 8), ref, rtol=1e-12)


def test_resume_after_interruption_gives_the_same_table(tiny, tmp_path):
    out, samples, _ = tiny
    src = next((out / "samples").glob("N24_*.jsonl"))
    lines = src.read_bytes().splitlines(keepends=True)
    dst = tmp_path / "samples" / src.name
    dst.parent.mkdir()
    dst.write_bytes(b"".join(lines[:4]) + lines[4][:17])  # 3 samples and a cut line
    points = yl.grid(["m6"], [24], TINY_SAMPLES, 3)
    again, summary = yl.run_points(tmp_path, points, seed=7, method="auto", common=False,
                                   workers=1, progress=False)
    assert int(summary.new_samples.iloc[0]) == TINY_SAMPLES - 3
    old = samples[samples.N == 24].reset_index(drop=True)
    cols = [c for c in old.columns if c != "seconds"]
    pd.testing.assert_frame_equal(again[cols], old[cols])
    assert len(read_results(dst)[1]) == TINY_SAMPLES
    assert (tmp_path / "pieces.tsv").read_text().count("\n") == 1


def test_collect_and_analyses(tiny):
    out, samples, summary = tiny
    got, summ = yl.collect(out)
    assert len(got) == len(samples) and list(summ.N) == TINY_N
    pd.testing.assert_series_equal(summ["median"], summary["median"], check_names=False)
    res = yl.run(out, [], seed=7, method="auto", common=False, workers=1, profile_N=1024,
                 progress=False, figures=False)
    assert set(res["answers"]) == set("abcde")
    d = res["extrapolations"]["in_N"]["m6"]["median"]
    assert d["omega_rule"] == "fixed at 1" and d["N"] == TINY_N
    saved = json.loads((out / "yarn_length.json").read_text())
    assert saved["mean_field_N_lambda_c"] == pytest.approx(6.8323, abs=1e-3)
    prof = pd.DataFrame(res["profile"])
    assert prof.selected.sum() == 1 and int(prof.N[prof.selected].iloc[0]) == 32


@pytest.mark.parametrize("argv,flag", [
    (["--method", "nope"], "--method"),
    (["--cells", "m7"], "--cells"),
    (["--N", "2"], "--N"),
    (["--samples", "0"], "--samples"),
    (["--profile-N", "x"], "--profile-N"),
])
def test_bad_flags_are_clear_errors(argv, flag, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        yl.main(argv + ["--out", str(tmp_path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {flag}" in err


def test_collect_without_samples_is_a_flag_error(capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        yl.main(["--collect", "--out", str(tmp_path / "none")])
    assert exc.value.code == 2 and "--collect" in capsys.readouterr().err


@pytest.mark.slow
def test_figures(tiny):
    out = tiny[0]
    yl.run(out, [], seed=7, method="auto", common=False, workers=1, profile_N=1024,
           progress=False)
    assert all((out / f"yarn_length_{q}.png").stat().st_size > 0 for q in "abcde")
