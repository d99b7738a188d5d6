"""Results of any system: CSV readable by the usual tools, summary and plot, overrides, warnings."""

import json

import numpy as np
import pytest
from conftest import write_broken_fmu

from pyco import scenario as sc
from pyco.master import Connection, Master, System
from pyco.results import Result

MINIMAL = {
    "run": {"end_time": 3.0, "seed": 0},
    "plant": {"parameters": {"z0": 10.0, "vz0": -1.0}},
    "observer": {"kind": "ideal", "period": 0.03},
    "controller": {"gain": 5.0, "theta_ref": -0.1},
}


@pytest.mark.parametrize("delay", [0.0, 0.15, 0.1])
def test_minimal_scenario_csv_reads_as_floats_with_the_main_columns(tmp_path, delay):
    import pandas as pd

    raw = {**MINIMAL, "observer": {**MINIMAL["observer"], "delay": delay}}
    r = sc.run(sc.from_dict(raw))
    assert r.stop_reason == "end_time"
    r.to_csv(tmp_path / "t.csv")
    df = pd.read_csv(tmp_path / "t.csv")
    main = ["time", "z", "vz", "theta_z", "theta_measured", "thrust"]
    assert list(df.columns[:6]) == main
    assert all(df[c].dtype == np.float64 for c in df.columns)
    arr = np.genfromtxt(tmp_path / "t.csv", delimiter=",", names=True)
    assert arr.dtype.names[:6] == tuple(main) and len(arr) == len(r)
    # the measurement is the observer's theta, `delay` late (ideal observer: v/z at the sample)
    t, theta = r.at_samples("theta_measured", 0.03)
    _, z = r.at_samples("z", 0.03)
    _, vz = r.at_samples("vz", 0.03)
    k = int(np.ceil(delay / 0.03 - 1e-9))  # the latest capture at or before t - delay
    np.testing.assert_allclose(theta[k + 1 :], (vz / z)[1 : len(theta) - k], rtol=1e-12)
    # the zero-delay target and the delayed one are both named signals
    assert "controller.theta" in r


def test_a_system_built_by_hand_summarises_and_plots(tmp_path):
    from pyco.components.controller import DivergenceController
    from pyco.fmu import FmuPlant
    from pyco.paths import fmu_path

    plant = FmuPlant(fmu_path("VerticalQuadrotor"), parameters={"z0": 5.0})
    # a velocity loop: the controller's "theta" is the plant's vz (set point 0)
    ctrl = DivergenceController("ctrl", 0.05, gain=2.0)
    system = System(plant, [ctrl], [Connection("ctrl.theta", "plant.vz"), Connection("plant.thrust", "ctrl.thrust")])
    r = Master(system).run(2.0)
    s = r.summary()
    assert s["stop_reason"] == "end_time" and s["final_height"] == pytest.approx(5.0, abs=1e-6)
    assert s["units"]["z"] == "m" and "theta_z" in r  # derived from the plant's z and vz
    assert r["ctrl.gain"][0] == 2.0 and s["units"]["ctrl.gain"] == "m/s"  # unconnected input: a recorded constant
    r.plot(path=tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 5000


def test_overrides_are_recorded_and_the_title_shows_effective_values(tmp_path, pyco_here):
    from pyco.paths import scenario_dir
    from pyco.plots import title_of

    path = scenario_dir() / "fixed_gain_landing.toml"
    r = pyco_here(
        "run", path, "--set", "controller.gain=30", "--set", "run.end_time=2.0", "--no-plot", "--out", tmp_path / "o"
    )
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["metadata"]["overrides"] == ["controller.gain=30", "run.end_time=2.0"]
    assert s["settings"]["gain"] == 30.0
    res = sc.run(sc.load(path, ["controller.gain=30", "run.end_time=0.5"]))
    assert "K = 30" in title_of(res)


def test_a_run_that_fails_at_t0_writes_only_its_summary(tmp_path, pyco_here):
    broken = write_broken_fmu(tmp_path / "Broken.fmu")
    scn = tmp_path / "s.toml"
    scn.write_text(
        f'[run]\nend_time = 1.0\n[plant]\nfmu = "{broken}"\n[observer]\nperiod = 0.03\n[controller]\ngain = 5.0\n'
    )
    r = pyco_here("run", scn, "--out", tmp_path / "o")
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["stop_reason"] == "error" and s["samples"] == 0 and "initialization failed" in s["error"]["message"]
    # nothing that looks like a result: no header-only table, no empty plot; the summary says so
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["summary.json"] and s["files"] == ["summary.json"]


def test_warnings_name_meaningless_results():
    n = 50
    t = np.arange(n)
    sig = {
        "plant.z": np.full(n, 2.0),
        "plant.vz": np.zeros(n),
        "obs.valid": np.zeros(n),
        "ad.gain": np.linspace(1.0, -1.0, n),
    }
    r = Result(
        t,
        10,
        sig,
        {},
        main={"z": "plant.z", "vz": "plant.vz", "flow_valid": "obs.valid", "gain": "ad.gain"},
        settings={"gain_max": 0.5},
    )
    w = r.warnings()
    assert any("no camera frame gave a valid flow estimate" in x for x in w)
    assert any("gain was <= 0" in x for x in w)
    assert any("exceeded gain_max = 0.5" in x for x in w)
    ok = Result(
        t,
        10,
        {**sig, "obs.valid": np.ones(n), "ad.gain": np.full(n, 0.3)},
        {},
        main={"z": "plant.z", "flow_valid": "obs.valid", "gain": "ad.gain"},
        settings={"gain_max": 0.5},
    )
    assert ok.warnings() == []


def test_a_sweep_scenario_run_says_it_runs_the_base_point(tmp_path, pyco_here):
    from pyco.paths import scenario_dir

    r = pyco_here(
        "run",
        scenario_dir() / "paper" / "detection_p.toml",
        "--set",
        "run.end_time=0.3",
        "--no-plot",
        "--out",
        tmp_path / "o",
    )
    assert r.returncode == 0, r.stderr
    assert "runs the base point only" in r.stderr


def test_recorder_packs_blocks_and_keeps_every_row():
    from pyco.recorder import Recorder

    rec = Recorder(block_rows=7)
    rec.start(["a", "b"])
    vals = [0.0, 0.0]
    for k in range(30):
        vals[0], vals[1] = k, -k
        rec.record(k, vals)
    ticks, data = rec.arrays()
    assert len(rec) == 30 and data.shape == (30, 2) and data.dtype == np.float64
    np.testing.assert_array_equal(ticks, np.arange(30))
    np.testing.assert_array_equal(data[:, 1], -np.arange(30))
