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
