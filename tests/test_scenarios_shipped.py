"""Every shipped scenario runs (shortened where needed), and the paper's claims on them hold."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pyco import scenario as sc

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))


def pyco(*args):
    """``python -m pyco ARGS`` in a subprocess."""
    return subprocess.run([sys.executable, "-m", "pyco", *args], capture_output=True, text=True)


def test_fixed_gain_landing_detects_between_0_2_and_1_5_m(tmp_path, pyco_here):
    r = pyco_here("run", str(ROOT / "scenarios" / "fixed_gain_landing.toml"), "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["stop_reason"] == "detector"
    assert 0.2 < s["detection_height"] < 1.5
    assert s["detection_gain"] == 20.0
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "time"
    for col in ("z", "vz", "theta_z", "theta_measured", "thrust", "gain", "theta_ref", "cov", "detected"):
        assert col in header
    assert (tmp_path / "plot.png").stat().st_size > 10000


def test_higher_gain_detects_higher():
    heights = []
    for gain in (10.0, 20.0, 40.0):
        scn = sc.load(ROOT / "scenarios" / "fixed_gain_landing.toml", [f"controller.gain={gain}"])
        s = sc.run(scn).summary()
        assert s["stop_reason"] == "detector", (gain, s["stop_reason"])
        heights.append(s["detection_height"])
    assert heights[0] < heights[1] < heights[2]


def test_same_seed_same_bytes_other_seed_differs(tmp_path, pyco_here):
    """Run a in a process of its own (another hash seed, nothing shared), b and c in this one."""
    scn = ROOT / "scenarios" / "hover_adaptive.toml"
    outs = []
    for seed, name, how in ((3, "a", pyco), (3, "b", pyco_here), (4, "c", pyco_here)):
        r = how(
            "run",
            str(scn),
            "--set",
            "run.end_time=6.0",
            "--set",
            f"run.seed={seed}",
            "--no-plot",
            "--out",
            str(tmp_path / name),
        )
        assert r.returncode == 0, r.stderr
        outs.append((tmp_path / name / "timeseries.csv").read_bytes())
    assert outs[0] == outs[1]
    assert outs[0] != outs[2]


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_shipped_scenario_runs(path, tmp_path):
    short = ["run.end_time=3.0"] if not path.stem.startswith("camera") else ["run.end_time=1.0"]
    scn = sc.load(path, short)
    r = sc.run(scn)
    assert r.stop_reason in ("end_time", "detector", "touchdown", "converged", "final_landing"), r.error
    assert len(r) > 10
