"""Sweeps: the grid, parallel and distributed execution, resume, failures, fits."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import write_broken_fmu

from pyco.errors import ScenarioError
from pyco.sweep import parse_sweep, run_sweep

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = """
[run]
end_time = 40.0
seed = 1
[plant]
fmu = "VerticalQuadrotor"
parameters = {z0 = 6.0, vz0 = -1.0}
[observer]
period = 0.03
delay = 0.15
[controller]
gain = 20.0
theta_ref = -0.2
[covariance]
[detector]
[sweep]
"controller.gain" = [15.0, 25.0, 40.0]
"plant.parameters.wind_mean" = {start = -1.0, stop = 1.0, step = 1.0}
fit = {x = "detection_gain", y = "detection_height"}
"""


@pytest.fixture()
def scenario(tmp_path):
    p = tmp_path / "sweep.toml"
    p.write_text(SCENARIO)
    return p


def read_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_grid_is_the_product_in_written_order():
    import tomllib

    keys, runs, opts = parse_sweep(tomllib.loads(SCENARIO))
    assert keys == ["controller.gain", "plant.parameters.wind_mean"]
    assert [r.values for r in runs[:4]] == [
        (("controller.gain", 15.0), ("plant.parameters.wind_mean", -1.0)),
        (("controller.gain", 15.0), ("plant.parameters.wind_mean", 0.0)),
        (("controller.gain", 15.0), ("plant.parameters.wind_mean", 1.0)),
        (("controller.gain", 25.0), ("plant.parameters.wind_mean", -1.0)),
    ]
    assert len(runs) == 9 and len({r.run_id for r in runs}) == 9
    _, again, _ = parse_sweep(tomllib.loads(SCENARIO))
    assert [r.run_id for r in again] == [r.run_id for r in runs]


def test_seeds_axis_and_bad_grids():
    _, runs, _ = parse_sweep({"sweep": {"controller.gain": [1.0], "seeds": [3, 4]}})
    assert [dict(r.values)["run.seed"] for r in runs] == [3, 4]
    with pytest.raises(ScenarioError, match=r"\[sweep\] 'gain': expected a scenario key TABLE.KEY"):
        parse_sweep({"sweep": {"gain": [1.0]}})
    with pytest.raises(ScenarioError, match="step > 0"):
        parse_sweep({"sweep": {"a.b": {"start": 0, "stop": 1, "step": 0}}})


def test_local_pool_and_dask_give_the_same_table(scenario, tmp_path):
    a = run_sweep(scenario, tmp_path / "a", jobs=1, progress=False)
    b = run_sweep(scenario, tmp_path / "b", jobs=2, progress=False)
    ta = (tmp_path / "a" / "sweep.csv").read_text()
    assert ta == (tmp_path / "b" / "sweep.csv").read_text()
    assert len(a["rows"]) == 9 and all(r["stop_reason"] == "detector" for r in a["rows"])
    # higher gain, higher detection (the paper's claim, on this grid)
    h = {
        g: np.mean(
            [
                float(r["detection_height"])
                for r in read_rows(tmp_path / "a" / "sweep.csv")
                if float(r["controller.gain"]) == g
            ]
        )
        for g in (15.0, 25.0, 40.0)
    }
    assert h[15.0] < h[25.0] < h[40.0]

    from dask.distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        run_sweep(scenario, tmp_path / "c", scheduler=cluster.scheduler_address, progress=False)
    assert ta == (tmp_path / "c" / "sweep.csv").read_text()
    assert b["fit"] == a["fit"]


def test_fit_json_matches_an_independent_least_squares(scenario, tmp_path):
    run_sweep(scenario, tmp_path, jobs=1, progress=False)
    fit = json.loads((tmp_path / "fit.json").read_text())
    rows = read_rows(tmp_path / "sweep.csv")
    x = np.array([float(r["detection_gain"]) for r in rows])
    y = np.array([float(r["detection_height"]) for r in rows])
    A = np.vstack([x, np.ones_like(x)]).T
    (a, b), *_ = np.linalg.lstsq(A, y, rcond=None)
    assert fit["n"] == 9
    np.testing.assert_allclose([fit["a"], fit["b"]], [a, b], rtol=1e-9)
    np.testing.assert_allclose(fit["mae"], np.mean(np.abs(y - a * x - b)), rtol=1e-9)
    np.testing.assert_allclose(fit["median_ae"], np.median(np.abs(y - a * x - b)), rtol=1e-9)


def test_resume_skips_finished_runs(scenario, tmp_path):
    run_sweep(scenario, tmp_path, jobs=1, progress=False)
    first = (tmp_path / "sweep.csv").read_text()
    victim = sorted((tmp_path / "runs").iterdir())[4]
    (victim / "summary.json").unlink()
    (tmp_path / "sweep.csv").unlink()
    res = run_sweep(scenario, tmp_path, jobs=1, progress=False)
    assert res["skipped"] == 8
    assert (tmp_path / "sweep.csv").read_text() == first


def test_a_failing_run_is_recorded_and_the_others_finish(scenario, tmp_path):
    broken = write_broken_fmu(tmp_path / "Broken.fmu")
    good_fmu = "VerticalQuadrotor"
    text = scenario.read_text().replace(
        '"controller.gain" = [15.0, 25.0, 40.0]',
        f'"controller.gain" = [15.0, 25.0, 40.0]\n"plant.fmu" = ["{good_fmu}", "{broken}"]',
    )
    scenario.write_text(text)
    res = run_sweep(scenario, tmp_path / "out", jobs=2, progress=False)
    rows = res["rows"]
    assert len(rows) == 18
    bad = [r for r in rows if r["plant.fmu"] == str(broken)]
    good = [r for r in rows if r["plant.fmu"] == good_fmu]
    assert len(bad) == len(good) == 9
    assert all(r["stop_reason"] == "error" and r["error"] for r in bad)
    assert all(r["stop_reason"] == "detector" for r in good)


def test_interrupted_sweep_keeps_finished_runs_and_a_whole_table(scenario, tmp_path):
    # a child process runs the sweep and is killed mid-way; then the sweep resumes
    code = "import sys; from pyco.sweep import run_sweep; run_sweep(sys.argv[1], sys.argv[2], jobs=1, progress=False)"
    proc = subprocess.Popen([sys.executable, "-c", code, str(scenario), str(tmp_path)])
    import time

    deadline = time.time() + 60
    while time.time() < deadline and len(list((tmp_path / "runs").glob("*/summary.json"))) < 3:
        time.sleep(0.02)
    proc.kill()
    proc.wait()
    done = len(list((tmp_path / "runs").glob("*/summary.json")))
    if (tmp_path / "sweep.csv").exists():  # written atomically: whole or absent
        assert all(len(r) == len(read_rows(tmp_path / "sweep.csv")[0]) for r in read_rows(tmp_path / "sweep.csv"))
    for p in (tmp_path / "runs").glob("*/summary.json"):
        json.loads(p.read_text())  # every summary that exists is whole
    res = run_sweep(scenario, tmp_path, jobs=1, progress=False)
    assert res["skipped"] == done and len(res["rows"]) == 9


def test_cli_sweep(scenario, tmp_path, pyco_here):
    r = pyco_here("sweep", scenario, "--out", tmp_path / "o", "--jobs", "2")
    assert r.returncode == 0, r.stderr
    assert "9 runs" in r.stdout and "fit detection_height" in r.stdout
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENARIO.replace('"controller.gain"', '"controller.gian"'))
    r = pyco_here("sweep", bad, "--out", tmp_path / "b")
    assert r.returncode == 2 and "[controller] gian: unknown key" in r.stderr and "Traceback" not in r.stderr
    assert all(line.startswith("pyco: error: ") for line in r.stderr.splitlines()) and r.stdout == "", r.stderr
    assert not (tmp_path / "b").exists()
