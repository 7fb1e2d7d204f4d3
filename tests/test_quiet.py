"""The library prints nothing unless asked: no HiGHS banner, whichever solver runs first."""

import subprocess
import sys

import pytest

FIRST_CALLS = {
    "threshold": "polycone.threshold(net)",
    "max_slack": "polycone.max_slack(net, 3.0)",
    "random_edges": "polycone.random_edges(net, 3.0, 2, seed=1)",
    "naive_threshold": "polycone.naive_threshold(net)",
    "max_entropy": "ensembles.max_entropy_slack(net, 3.0, max_draws=50, seed=1)",
}


@pytest.mark.parametrize("name", sorted(FIRST_CALLS))
def test_first_solve_prints_nothing(name):
    code = ("import polycone, ensembles\n"
            "net = polycone.yarn(N=8, m=4, r=2, seed=3)\n"
            f"{FIRST_CALLS[name]}\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stdout == ""
