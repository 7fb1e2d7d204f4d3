"""Table I's helix model: curvature against a numerical helix, and the paper's ranges."""

import math

import numpy as np
import pytest

from polycone.helix import helix_curvature, table1


def test_curvature_matches_parametrized_helix():
    d, pitch = 0.25, 0.35
    a, P = d / 4, 3 * pitch
    t = np.linspace(0, 4 * math.pi, 20001)
    r = np.stack([a * np.cos(t), a * np.sin(t), P * t / (2 * math.pi)], axis=1)
    d1 = np.gradient(r, t, axis=0)
    d2 = np.gradient(d1, t, axis=0)
    k = np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3
    assert helix_curvature(d, pitch) == pytest.approx(np.median(k), rel=1e-6)


def test_table1_ranges_match_paper():
    t = table1()
    lo, hi = t["kappa_p10_p90"]
    assert lo == pytest.approx(1.7, abs=0.05) and hi == pytest.approx(2.5, abs=0.1)
    assert 25 < t["Theta_corners"][0] < 35 and 60 < t["Theta_corners"][1] < 85


def test_bad_input():
    with pytest.raises(ValueError, match="diameter"):
        helix_curvature(-1.0, 0.3)
