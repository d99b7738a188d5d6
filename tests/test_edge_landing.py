"""Landing on the edge of oscillation (ideal observer): the gain reads the height
during the whole descent.

Physics checked: on the edge of oscillation the critical gain is proportional to
the height (K* ~ z / (period-and-delay constant)), so the (K, z) pairs of the
landing where the covariance sits at its set point lie on one line through the
origin -- the same slope high and low, no offset.  The paper's law alone lags
the exponential descent z = z0 exp(-c^2 t) (the full grid: docs/edge_landing_grid.py);
with the feed-forward the gain follows it.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from pyco.components.adaptive import AdaptiveGain

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("edge_landing_grid", ROOT / "docs" / "edge_landing_grid.py")
grid = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(grid)

HEIGHTS = grid.HEIGHTS  # 5, 10, ..., 50 m (the runs are fast)


@pytest.fixture(scope="module")
def feedforward_runs():
    return [grid.run_one(z0, grid.overrides_for(feedforward=True)) for z0 in HEIGHTS]


@pytest.fixture(scope="module")
def exponential_runs():
    return [grid.run_one(z0, grid.overrides_for(feedforward=True, method="exponential")) for z0 in (10.0, 40.0)]


def test_every_run_lands(feedforward_runs):
    for r in feedforward_runs:
        assert r["stop"] in ("final_landing", "touchdown"), (r["z0"], r["stop"], r["final_z"])
        assert r["final_z"] < 1.0, r


def test_one_line_from_5_to_50_m(feedforward_runs):
    f = grid.fits(feedforward_runs)
    (a_lo, _), (a_hi, _), (_, b) = f["below"], f["above"], f["all"]
    assert min(f["n"]) > 50
    assert abs(a_hi - a_lo) / a_lo < 0.15, f
    assert abs(b) < 0.5, f


def test_exponential_landing_lands_on_one_line(exponential_runs):
    for r in exponential_runs:
        assert r["stop"] in ("final_landing", "touchdown"), (r["z0"], r["stop"], r["final_z"])
    f = grid.fits(exponential_runs)
    (a_lo, _), (a_hi, _) = f["below"], f["above"]
    assert abs(a_hi - a_lo) / a_lo < 0.15, f


def test_feedforward_follows_the_descent():
    # covariance at its set point: the state falls exactly as exp(theta_ref t)
    T, th = 0.03, -0.05
    ad = AdaptiveGain("a", T, gain0=100.0, p=0.15, i=0.005, cov_ref=0.05, feedforward=True)
    ad.reset()
    for n in range(1000):
        ad.step(n * T, (0.05, 0.05, 0.005, th, 1.0))
    assert ad._state == pytest.approx(100.0 * math.exp(th * 1000 * T), rel=1e-9)
    # the paper's law alone does not move
    ad = AdaptiveGain("a", T, gain0=100.0, p=0.15, i=0.005, cov_ref=0.05)
    ad.reset()
    for n in range(1000):
        ad.step(n * T, (0.05, 0.05, 0.005, th, 1.0))
    assert ad._state == 100.0


def test_exponential_schedule_ignores_the_covariance():
    T, th = 0.03, -0.05
    ad = AdaptiveGain("a", T, gain0=40.0, p=0.15, i=0.1, cov_ref=0.05)
    ad.reset()
    out = [ad.step(n * T, (0.3, 0.05, 0.1, th, 0.0)) for n in range(200)]
    gains = np.array([o[0] for o in out])
    np.testing.assert_allclose(gains, 40.0 * np.exp(th * T * np.arange(200)), rtol=1e-12)
    assert out[-1][2] == pytest.approx(0.05 - 0.3)  # the error is still reported
