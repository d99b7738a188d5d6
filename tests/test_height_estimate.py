"""``pyco run`` gives the height read from the gain beside the true height (the paper's point).

The expected estimate is recomputed here from the calibration file the scenario names
(z = a K + b with its a and b) and the gain that ``timeseries.csv`` records at the convergence,
never from the estimator.
"""

from __future__ import annotations

import json

import numpy as np
from conftest import pyco_main

from pyco.paths import scenario_dir


def test_a_hover_run_prints_and_records_the_height_read_from_the_gain(tmp_path, capsys):
    rc, out, err = pyco_main("run", "hover_adaptive", "--no-plot", "--out", tmp_path / "h", capsys=capsys)
    assert rc == 0, err
    s = json.loads((tmp_path / "h" / "summary.json").read_text())
    cal_file = scenario_dir() / "calibrations" / "hover_ideal.json"
    cal = json.loads(cal_file.read_text())
    ts = np.genfromtxt(tmp_path / "h" / "timeseries.csv", delimiter=",", names=True)
    row = ts[np.searchsorted(ts["time"], s["converged_time"] - 1e-9)]
    assert abs(row["time"] - s["converged_time"]) < 1e-9
    expected = cal["a"] * row["gain"] + cal["b"]
    assert abs(s["height_estimate"] - expected) < 1e-9
    assert abs(s["height_estimate_true"] - s["converged_height"]) < 1e-12
    assert abs(s["height_estimate_error"] - (expected - s["converged_height"])) < 1e-9
    line = next(x for x in out.splitlines() if "height from the gain where it became valid" in x)
    assert f"{expected:.3f} m" in line and f"true {s['converged_height']:.3f} m" in line


def test_a_run_without_a_gain_based_height_records_no_estimate(tmp_path, capsys):
    rc, out, err = pyco_main(
        "run", "fixed_gain_landing", "--no-plot", "--set", "run.end_time=2", "--out", tmp_path / "f", capsys=capsys
    )
    assert rc == 0, err
    s = json.loads((tmp_path / "f" / "summary.json").read_text())
    assert not any(k.startswith(("height_estimate", "final_height_estimate")) for k in s)
    assert "height from the gain" not in out
