"""bench_critical on a tiny yarn: one row per run, vocabulary columns, the budget kept."""

import pandas as pd
import pytest

from polycone import vocabulary as V


@pytest.mark.slow  # two chain runs to a target: ~60 s on a loaded machine
def test_bench_critical_table(tmp_path):
    from studies import bench_critical

    bench_critical.main(["--cases", "8:1:20", "--samples", "1", "--samplers", "default",
                         "augmented", "--pilot", "20", "--axes", "2", "--refresh", "20",
                         "--out", str(tmp_path), "--no-progress"])
    df = pd.read_parquet(tmp_path / "bench_critical.parquet")
    V.check_columns(df.columns, "bench_critical")
    assert list(df.sampler) == ["default", "augmented"]
    assert (df.status == "ok").all() and (df.refresh == 20).all() and (df.n_dense == 2).all()
    # the budget counts CPU seconds from the polytope on, setup included
    assert (df.setup_cpu_time < df.cpu_time).all()
    assert (df.cpu_time <= 20 + 5).all()
    assert df.converged.dtype == bool
