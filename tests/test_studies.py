"""Every registered study imports, and its ``--help`` names it as ``python -m studies NAME``."""

import importlib

import numpy as np
import pytest

from studies.__main__ import STUDIES


@pytest.mark.parametrize("name", sorted(STUDIES))
def test_help(name, capsys):
    with pytest.raises(SystemExit) as stop:
        importlib.import_module(f"studies.{name}").main(["--help"])
    assert stop.value.code == 0
    assert f"python -m studies {name}" in capsys.readouterr().out


# One bad flag per study (and a few more where the range is subtle): each must end in one
# argparse error (exit 2) that names the flag, before any work is done.
BAD_FLAGS = {
    "threshold": [(["--N", "1"], "--N"), (["--m", "5"], "--m"), (["--sigma", "0.7"], "--sigma"),
                  (["--distribution", "cauchy"], "--distribution"), (["--workers", "0"],
                                                                     "--workers")],
    "theory": [(["--no-such-flag"], "--no-such-flag")],
    "profile": [(["--eps", "0"], "--eps"), (["--model", "self_coupled", "--N", "33"], "--N"),
                (["--sigma", "nan"], "--sigma"), (["--sigma", "0.6"], "--sigma")],
    "slack": [(["--N", "7"], "--N"), (["--edges", "1"], "--edges"), (["--sigma", "-1"],
                                                                      "--sigma")],
    "bench_edges": [(["--rays", "0"], "--rays"), (["--eps", "-1"], "--eps"),
                    (["--old-rays", "0"], "--old-rays"), (["--N", "2"], "--N"),
                    (["--section", "fast"], "--section"), (["--start-N", "2"], "--start-N"),
                    (["--ipm-rays", "0"], "--ipm-rays")],
    "bench_threshold": [(["--rtol", "0"], "--rtol"), (["--samples", "0"], "--samples")],
    "bench_theory": [(["--repeats", "0"], "--repeats")],
    "bench_moves": [(["--N", "3"], "--N"), (["--draws", "5"], "--draws"),
                    (["--N", "8", "16", "--draws", "50", "60", "70"], "--draws")],
    "max_entropy": [(["--eps", "-1"], "--eps"), (["--N", "2001"], "--N"),
                    (["--target", "1.5"], "--target"), (["--budget", "inf"], "--budget")],
    "long_fibre": [(["--N", "3"], "--N"), (["--samples", "2"], "--samples"),
                   (["--bins", "2"], "--bins"), (["--sigma", "0.9"], "--sigma"),
                   (["--N", "100", "--bins", "40"], "--bins")],
    "bench_long": [(["--threshold-N", "7"], "--threshold-N"), (["--repeats", "0"], "--repeats"),
                   (["--cases", "magic"], "--cases"), (["--me-budget", "0"], "--me-budget"),
                   (["--me-eps", "0"], "--me-eps"), (["--me-workers", "0"], "--me-workers"),
                   (["--seeds", "0"], "--seeds")],
    "bench_tree": [(["--N", "3"], "--N"), (["--steps", "0"], "--steps"),
                   (["--eps", "0"], "--eps"), (["--leaf", "0"], "--leaf"),
                   (["--kernels", "scan"], "--kernels")],
    "bench_critical": [(["--cases", "63:0.01:60"], "--cases"),
                       (["--cases", "64:0:60"], "--cases"), (["--cases", "64:0.01"], "--cases"),
                       (["--samplers", "remc"], "--samplers"), (["--pilot", "2"], "--pilot"),
                       (["--first-seed", "-1"], "--first-seed")],
    "bench_sampler": [(["--N", "3"], "--N"), (["--kernels", "magic"], "--kernels"),
                      (["--seconds", "0"], "--seconds")],
    "fss": [(["--samples", "1"], "--samples"), (["--threshold", "/no/such/dir"], "--threshold"),
            (["--seed", "-3"], "--seed")],
    "error_time": [(["--max-entropy", "/no/such/dir"], "--max-entropy")],
    "me_profile": [(["--eps", "0"], "--eps"), (["--N", "33"], "--N"),
                   (["--yarn-seconds", "inf"], "--yarn-seconds"), (["--chains", "1"], "--chains"),
                   (["--models", "helix"], "--models")],
    "paper": [(["--only", "nope"], "--only")],
    "blends": [(["--phi", "1.5"], "--phi"), (["--cv", "-1"], "--cv"),
               (["--xi-scale", "0"], "--xi-scale")],
    "failure": [(["--factors", "1"], "--factors"), (["--N", "3"], "--N"),
                (["--sigma", "0.6"], "--sigma")],
    "beta": [(["--N", "999"], "--N"), (["--eps-lo", "20"], "--eps-lo"),
             (["--scenarios", "edges"], "--scenarios")],
    "yarn_slack": [(["--N", "3"], "--N"), (["--samples", "1"], "--samples"),
                   (["--N", "16", "32", "--samples", "4", "4", "4"], "--samples"),
                   (["--laws", "uniform"], "--laws"), (["--eps", "0"], "--eps"),
                   (["--sc-N", "301"], "--sc-N")],
    "beta_me": [(["--N", "7"], "--N"), (["--fibres", "1"], "--fibres"),
                (["--eps", "0"], "--eps"), (["--eps", "0.1", "1"], "--eps"),
                (["--N", "1000", "10000", "--fibres", "4", "4", "4"], "--fibres"),
                (["--target", "1"], "--target"), (["--scenarios", "edges"], "--scenarios")],
    "beta_yarn": [(["--N", "7"], "--N"), (["--samples", "1"], "--samples"),
                  (["--eps", "0"], "--eps"), (["--eps", "0.1", "1"], "--eps"),
                  (["--target", "1"], "--target"), (["--augment-eps", "-1"], "--augment-eps")],
    "yarn_length": [(["--N", "3"], "--N"), (["--method", "nope"], "--method"),
                    (["--samples", "0"], "--samples")],
    "bench_yarn_lp": [(["--N", "3"], "--N"), (["--m24", "-1"], "--m24"),
                      (["--lp-max", "-5"], "--lp-max")],
}


def test_every_study_has_bad_flag_cases():
    assert set(BAD_FLAGS) == set(STUDIES)


@pytest.mark.parametrize("name,argv,flag", [(n, a, f) for n, cases in BAD_FLAGS.items()
                                            for a, f in cases])
def test_bad_flag_is_one_argparse_error(name, argv, flag, capsys, tmp_path):
    out = tmp_path / "out"
    takes_out = name not in ("bench_theory", "bench_threshold")  # they write no folder
    with pytest.raises(SystemExit) as stop:
        importlib.import_module(f"studies.{name}").main(argv + (["--out", str(out)] * takes_out))
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage:") and "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"python -m studies {name}: error:") and flag in last, last
    assert not out.exists()  # refused before any work


def test_unknown_study_is_refused(capsys):
    from studies.__main__ import main

    with pytest.raises(SystemExit) as stop:
        main(["no_such_study"])
    assert stop.value.code == 2
    assert "threshold" in capsys.readouterr().out


def test_figure_helpers_write_a_png(tmp_path):
    from studies._common import figure, save

    fig, axes = figure(2, (4, 2))
    axes[0].plot([0, 1], [1, 0])
    path = save(fig, tmp_path / "f.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_parser_output_folder_defaults_to_the_study_name():
    from pathlib import Path

    from studies._common import parser

    assert parser("fss", None).parse_args([]).out == Path("results/fss")
    assert parser("fss", None).parse_args(["--out", "x"]).out == Path("x")
    assert not hasattr(parser("bench_theory", None, out=False).parse_args([]), "out")


@pytest.fixture(scope="module")
def small_polytope():
    from polycone import self_coupled_fiber, tension_polytope, threshold

    net = self_coupled_fiber(12, seed=7)
    return tension_polytope(net, 2 * threshold(net).lam)


def test_hopsy_benchmark_agrees_with_the_toolkit(small_polytope):
    pytest.importorskip("hopsy")
    from ensembles import max_entropy_slack
    from studies.bench_sampler import run_hopsy_limited

    ours = max_entropy_slack(small_polytope, target_rel_mcse=None, max_seconds=2, seed=1)
    rows = run_hopsy_limited(small_polytope, "none", 1.0, 4, 3, limit=120)
    assert [r["sampler"] for r in rows] == ["hopsy-coordinate", "hopsy-billiard"]
    for r in rows:
        assert r["ess"] > 100 and r["rhat"] < 1.05
        assert abs(r["value"] - ours.value) < 5 * np.hypot(r["mcse"], ours.mcse)


def test_hopsy_benchmark_records_a_stopped_setup(small_polytope):
    pytest.importorskip("hopsy")
    from studies.bench_sampler import run_hopsy_limited

    rows = run_hopsy_limited(small_polytope, "polyround", 60.0, 4, 3, limit=0.5)
    assert [r["sampler"] for r in rows] == ["hopsy-coordinate-polyround",
                                           "hopsy-billiard-polyround"]
    assert all(r["ess"] == 0.0 and r["note"].startswith("stopped after") for r in rows)


def test_max_entropy_study_seeds_do_not_change_on_resume(tmp_path, monkeypatch):
    """A run stopped after the first epsilon and resumed uses a fresh run's chain seeds,
    and does not recompute the finished point."""
    import pandas as pd

    import studies.max_entropy as me

    monkeypatch.setattr(me, "_figure", lambda *a, **k: None)  # the theory curves cost ~10 s
    base = ["--N", "16", "--samples", "2", "--target", "0.5", "--budget", "0.2"]
    me.main([*base, "--eps", "1", "3", "--out", str(tmp_path / "fresh")])
    me.main([*base, "--eps", "1", "--out", str(tmp_path / "resumed")])  # "interrupted"
    first = pd.read_parquet(tmp_path / "resumed" / "points.parquet")
    me.main([*base, "--eps", "1", "3", "--out", str(tmp_path / "resumed")])
    fresh = pd.read_parquet(tmp_path / "fresh" / "points.parquet")
    resumed = pd.read_parquet(tmp_path / "resumed" / "points.parquet")
    key = ["sample", "eps"]
    fresh, resumed = fresh.sort_values(key), resumed.sort_values(key)
    assert len(fresh) == 4 and (fresh.status == "ok").all()
    assert fresh.chain_seed.tolist() == resumed.chain_seed.tolist()
    assert fresh.chain_seed.nunique() == 2  # one stream per sample, never a spawn count
    # the point finished before the interruption is read back, not recomputed
    kept = resumed[resumed.eps == 1].order_parameter.to_numpy()
    np.testing.assert_array_equal(kept, first.sort_values(key).order_parameter.to_numpy())


@pytest.mark.parametrize("model", ["yarn", "self_coupled"])
def test_valid_flags_pass_the_checks(model, tmp_path):
    # the up-front builder probe must accept what the study itself builds
    from studies.profile import main

    main(["--model", model, "--N", "16", "--samples", "3", "--out", str(tmp_path)])
    assert (tmp_path / "profile.parquet").is_file()


def test_bench_edges_start_table_compares_on_the_same_rays():
    """The edges-per-cold-solve table: one row per start, every edge verified, the same
    rays as the warm start, the cold solve timed three times in the same run."""
    from studies.bench_edges import starts

    df = starts([16], 4, 3, seed=1)
    assert list(df.start) == ["ipm", "warm"]
    assert df.same_rays.all() and (df.n_failed == 0).all() and (df.n_edges == df.n_solves).all()
    assert (df.cold_seconds_min <= df.cold_seconds).all()
    assert (df.cold_seconds <= df.cold_seconds_max).all() and (df.edges_per_cold > 0).all()
    ipm = df.ipm_seconds_median
    assert (ipm[df.start == "ipm"] > 0).all() and (ipm[df.start == "warm"] == 0).all()


def test_bench_edges_components_are_timed_and_proven():
    from studies.bench_edges import components

    df = components(16, 3, 2, seed=1)
    assert list(df.start) == ["ipm"] * 3 + ["warm"] * 2
    assert df.proven.all() and (df.iterations >= 0).all() and (df.cold_cpu_seconds > 0).all()
    ipm = df.ipm_cpu_seconds
    assert (ipm[df.start == "warm"] < ipm[df.start == "ipm"].max()).all()


def test_bench_edges_methods_table_compares_on_the_same_rays():
    """The old-vs-new table: both methods verify every ray, only the old one
    by the dense SVD, and they agree on the rays of the shared first draws."""
    from studies.bench_edges import methods

    df = methods([8], 4, 3, seed=1)
    assert list(df.objective) == ["gaussian"] * 2 + ["exponential"] * 2
    assert list(df.method) == ["old", "new"] * 2
    assert df.same_rays.all() and (df.n_failed == 0).all() and (df.rays_per_second > 0).all()
    old, new = df[df.method == "old"], df[df.method == "new"]
    assert (old.n_dense_rank >= 1).all() and (new.n_dense_rank == 0).all()
    assert (old.speedup == 1.0).all()


def test_bench_edges_check_table_local_against_global():
    """The check table: with a raised floor the exact fallback runs, and the local and
    global scopes give the same verdict on a solver's ray."""
    from studies.bench_edges import checks

    df = checks([16], [0.2], global_limit=120.0, seed=1)
    raised = df[df.local_floor == 0.2]
    assert (raised.n_below_floor > 0).all() and list(raised.exact_scope) == ["local", "global"]
    assert raised.exact_verdict.tolist() == [True, True] and raised.ok.all()
    assert (raised.check_seconds > 0).all() and not raised.timed_out.any()
    # a limit the global check cannot meet stops it and says so
    short = checks([16], [0.2], global_limit=1e-3, seed=1)
    stopped = short[short.exact_scope == "global"]
    assert stopped.timed_out.all() and stopped.check_seconds.isna().all()
