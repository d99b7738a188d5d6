"""The camera and OpenCV optical flow in the co-simulation loop."""

import csv
from pathlib import Path

import numpy as np
import pytest

from pyco import scenario as sc

ROOT = Path(__file__).resolve().parent.parent
CAMERA = ROOT / "scenarios" / "camera_fixed_gain_landing.toml"
IDEAL = ROOT / "scenarios" / "fixed_gain_landing.toml"
# the camera's theta RMSE measured by `pyco bench vision` is about 0.002 1/s
CAMERA_NOISE = 0.002


@pytest.fixture(scope="module")
def camera_landing():
    return sc.run(sc.load(CAMERA))


def test_camera_landing_detects_within_a_factor_2_of_the_ideal_observer(camera_landing):
    s_cam = camera_landing.summary()
    assert s_cam["stop_reason"] == "detector"
    same_timing = ["observer.period=0.0333333333333333333", f"observer.noise_std={CAMERA_NOISE}"]
    s_ideal = sc.run(sc.load(IDEAL, same_timing)).summary()
    ratio = s_cam["detection_height"] / s_ideal["detection_height"]
    assert 0.5 < ratio < 2.0, (s_cam["detection_height"], s_ideal["detection_height"])
    # and it is a landing: detected low, after a descent from 10 m
    assert 0.2 < s_cam["detection_height"] < 3.0


def test_camera_measures_theta_along_the_landing(camera_landing):
    r = camera_landing
    t, meas = r.at_samples("observer.theta_z", 1 / 30)
    _, true = r.at_samples("theta_z", 1 / 30)
    _, valid = r.at_samples("observer.valid", 1 / 30)
    ok = (t > 1.0) & (t < 8.0)  # the smooth part of the descent
    assert np.all(valid[ok] == 1.0)
    assert np.sqrt(np.mean((meas[ok] - true[ok]) ** 2)) < 0.01


def test_timeseries_carries_the_quality_outputs(camera_landing, tmp_path):
    camera_landing.to_csv(tmp_path / "ts.csv")
    with open(tmp_path / "ts.csv") as f:
        header = next(csv.reader(f))
    for col in ("tracked", "inlier_ratio", "flow_residual", "flow_valid", "theta_z", "theta_measured"):
        assert col in header
    assert np.median(camera_landing["tracked"]) >= 30


def test_camera_hover_adaptive_is_deterministic():
    scn = ROOT / "scenarios" / "camera_hover_adaptive.toml"
    a = sc.run(sc.load(scn, ["run.end_time=4.0"]))
    b = sc.run(sc.load(scn, ["run.end_time=4.0"]))
    assert a.to_csv() == b.to_csv()
    assert np.any(a["observer.valid"] == 1.0)


HOVER = ROOT / "scenarios" / "camera_hover_adaptive.toml"
IDEAL_SAME_LOOP = ['observer.kind="ideal"']  # same period 1/15 s, delay, filter, pairing and law


def _camera_noise(r):
    """Std of the camera's theta minus the true theta at the frames of the whole run (after 1 s)."""
    t, meas = r.at_samples("observer.theta_z", 1 / 15)
    _, true = r.at_samples("theta_z", 1 / 15)
    keep = t > 1.0
    return float(np.std(meas[keep] - true[keep]))


@pytest.mark.parametrize("z0", [2.0, 4.0])
def test_camera_hover_converges_like_the_ideal_loop_with_the_cameras_noise(z0):
    cam = sc.run(sc.load(HOVER, [f"plant.parameters.z0={z0}"]))
    s = cam.summary()
    assert s["stop_reason"] == "converged", s
    assert cam["z"].max() <= 2 * z0 + 5
    assert cam["gain"].min() > 0
    noise = _camera_noise(cam)
    assert 0 < noise < 0.05  # measured here, carried by the ideal observer below
    ideal = sc.run(sc.load(HOVER, [f"plant.parameters.z0={z0}", *IDEAL_SAME_LOOP, f"observer.noise_std={noise}"]))
    si = ideal.summary()
    assert si["stop_reason"] == "converged", si
    # the gain at the same height: the runs from one z0 settle at different heights after the onset
    kz_cam = s["converged_gain"] / s["converged_height"]
    kz_ideal = si["converged_gain"] / si["converged_height"]
    assert kz_cam / kz_ideal == pytest.approx(1.0, abs=0.25)


def test_default_pairing_with_the_filtered_theta_runs_away_and_the_compensated_one_converges():
    """The mechanism of the camera hover's fly-aways, in the ideal loop with the camera's timing.

    With the low-pass on theta, the default pairing (1 period) pairs each thrust with a theta
    that lags it by the filter (1.5 frames): the covariance of the oscillation that follows the
    onset is negative, the law raises the gain while the vehicle oscillates and climbs.
    """
    z0 = 4.0
    base = [f"plant.parameters.z0={z0}", *IDEAL_SAME_LOOP, "observer.noise_std=0.001"]
    off = sc.run(sc.load(HOVER, [*base, "covariance.pairing_offset=1"]))
    assert off.summary()["stop_reason"] != "converged"
    assert off["z"].max() > 2 * z0 + 5
    on = sc.run(sc.load(HOVER, base))
    assert on.summary()["stop_reason"] == "converged"
    assert on["z"].max() <= 2 * z0 + 5
