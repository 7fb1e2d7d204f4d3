"""The beta study's collapse error: the curvature error of 1/nu takes the points as
independent, but every point of one N comes from the same disorder samples; the
bootstrap over whole samples sees that (here each sample's curve carries its own
offset, common to all its points, so the mean curves scatter far beyond their errors'
independence)."""

import numpy as np
import pandas as pd
import pytest

from studies.beta import _collapse


def _curves(n_samples: int, seed: int) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for N in (250.0, 500.0, 1000.0):
        for s in range(n_samples):
            # one amplitude per sample and N: the points of a curve move together
            amp = np.exp(0.15 * rng.standard_normal()) * np.exp(0.1 * rng.standard_normal(5))
            for k, eps in enumerate(np.logspace(-2, 0, 5)):
                u = eps * N**0.64
                y = amp[k] * N**-0.4 * u**0.6 / (1 + 0.3 * u) ** 0.2
                rows.append({"N": N, "eps": eps, "sample": s, "order_parameter": y})
    return pd.DataFrame(rows)


@pytest.mark.slow
def test_bootstrap_over_samples_is_wider_than_the_curvature_error():
    fit, frame = _collapse(_curves(4, 0), 0.6, n_boot=12, seed=1)
    assert fit["n_boot"] >= 10 and np.isfinite(fit["b_boot_se"])
    assert fit["b_boot_se"] > 2 * fit["b_se"]
    assert not frame.empty


def test_without_bootstrap_there_is_no_bootstrap_error():
    fit, _ = _collapse(_curves(4, 0), 0.6)
    assert "b_boot_se" not in fit and fit["b_se"] > 0 and fit["nu"] == 1 / fit["b"]
