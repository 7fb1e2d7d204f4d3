"""studies._common.grid_points, the points rule of the grid studies, and the studies'
points on it: --samples overrides the mode's count, which may depend on the point."""

from studies import blends, failure, threshold
from studies._common import grid_points


def test_grid_points_rule():
    base = {"m": 6, "N": 0}
    pts = grid_points(base, [{"N": 8}, {"N": 128, "m": 2}], samples=None,
                      default=lambda p: 10 if p["N"] <= 64 else 3)
    assert pts == [{"m": 6, "N": 8, "n": 10}, {"m": 2, "N": 128, "n": 3}]
    assert base == {"m": 6, "N": 0}  # the base is not changed
    assert [p["n"] for p in grid_points(base, [{}, {}], samples=7, default=1)] == [7, 7]
    assert grid_points(base, [], samples=None, default=1) == []


def test_study_points_follow_their_modes():
    for quick in (True, False):
        m = failure.MODES
        pts = failure.points(quick, None, [1.5, 3.0], None, 6, 2, 0.0, "random")
        assert [p["N"] for p in pts] == [N for N in failure.SIZES for _ in (0, 1)]
        assert {p["n"] for p in pts if p["N"] > 64} == {m["samples_large"][0 if quick else 1]}
        pts = blends.points(quick, 32, 6, 4, 0.0, 128, 0.5, None, None, ["gamma"], None)
        assert {p["n"] for p in pts} == {blends.MODES["samples"][0 if quick else 1]}
        phis = blends.MODES["phi"][0 if quick else 1]
        assert [p["phi"] for p in pts if p["scan"] == "length"] == phis
        pts = threshold.points(quick, None, 5, 6, 2, 0.0, "lognormal")
        assert {p["n"] for p in pts} == {5}
