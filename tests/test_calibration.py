"""The project's own gain-to-height calibration (pyco calibrate, [estimators] calibration)."""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pyco import calibrate as mk
from pyco import calibration as cal
from pyco import scenario as sc
from pyco.errors import ScenarioError
from pyco.plots import plot_result

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "scenarios" / "calibrations" / "hover_ideal.json"
#: the hover the calibration is made from: pyco's variant of the paper's hover
NAME = "paper/variants/hover_adaptive_hold"
HOVER = ROOT / "scenarios" / f"{NAME}.toml"
#: a reduced grid of the hover sweep: points of the full grid (so their runs are the same runs)
REDUCED = ["sweep.plant.parameters.z0=[5.0, 20.0]", "sweep.plant.parameters.wind_mean=[-1.0, 0.0]"]


@pytest.fixture
def pyco(pyco_here):
    """``pyco ARGS`` in this process."""
    return pyco_here


def _rows(rng, n=12):
    k = rng.uniform(20.0, 500.0, n)
    z = 0.08 * k + 0.7 + rng.normal(0.0, 0.5, n)
    rows = [
        {
            "run_id": f"{i:04d}",
            "plant.parameters.z0": float(i),
            "stop_reason": "converged",
            "converged_gain": float(a),
            "converged_height": float(b),
        }
        for i, (a, b) in enumerate(zip(k, z, strict=True))
    ]
    rows.append({"run_id": "9000", "plant.parameters.z0": 99.0, "stop_reason": "error", "error": "boom"})
    rows.append(
        {
            "run_id": "9001",
            "plant.parameters.z0": 98.0,
            "stop_reason": "end_time",
            "end_time": 400.0,
            "final_height": 300.0,
            "final_gain": 0.0,
            "converged_gain": None,
            "converged_height": None,
        }
    )
    # a gain and height present, but the run did not stop converged: not in the fit
    rows.append(
        {
            "run_id": "9002",
            "plant.parameters.z0": 97.0,
            "stop_reason": "touchdown",
            "converged_gain": 1000.0,
            "converged_height": -50.0,
        }
    )
    return rows, k, z


# --------------------------------------------------------------------------- the fit
def test_fit_over_converged_rows_is_numpy_polyfit():
    rows, k, z = _rows(np.random.default_rng(7))
    f = cal.fit_converged(rows, ["plant.parameters.z0"])
    a, b = np.polyfit(k, z, 1)
    res = np.abs(z - (a * k + b))
    assert_allclose([f["a"], f["b"]], [a, b], rtol=1e-12)
    assert_allclose([f["mae"], f["median_ae"], f["max_ae"]], [res.mean(), np.median(res), res.max()], rtol=1e-12)
    assert f["n"] == len(k)
    assert [(e["run_id"], e["reason"]) for e in f["excluded"]] == [
        ("9000", "failed"),
        ("9001", "not converged"),
        ("9002", "not converged"),
    ]
    assert f["excluded"][0]["values"] == {"plant.parameters.z0": 99.0}
    assert f["excluded"][1]["final_height"] == 300.0


def test_fit_needs_three_converged_runs_and_names_the_rest():
    rows, _, _ = _rows(np.random.default_rng(1), n=2)
    with pytest.raises(cal.CalibrationError, match=r"2 of 5 runs converged; a calibration needs at least 3") as e:
        cal.fit_converged(rows, ["plant.parameters.z0"])
    assert "9000 (plant.parameters.z0=99.0): failed: boom" in str(e.value)


# --------------------------------------------------------------------------- scenario keys
def _edge(**estimators):
    raw = sc.read_toml(ROOT / "scenarios" / "edge_landing.toml")
    raw["estimators"] = {"thrust": False, **estimators}
    return raw


def test_calibration_and_gain_a_b_together_are_one_line_error():
    raw = _edge(calibration=str(SHIPPED), gain_a=0.1, gain_b=0.1)
    with pytest.raises(ScenarioError) as e:
        sc.from_dict(raw, path=ROOT / "scenarios" / "edge_landing.toml")
    msg = str(e.value)
    assert len(msg.splitlines()) == 1
    assert "[estimators] calibration: got both calibration and gain_a and gain_b, expected one of them" in msg


def test_gain_a_alone_and_a_file_that_is_no_calibration_are_errors(tmp_path):
    with pytest.raises(ScenarioError, match=r"\[estimators\] gain_a: got gain_a without gain_b"):
        sc.from_dict(_edge(gain_a=0.1))
    bad = tmp_path / "cal.json"
    bad.write_text(json.dumps({"a": 0.1, "b": 0.1}))
    with pytest.raises(ScenarioError, match=r"\[estimators\] calibration: .*cal.json: not a pyco calibration"):
        sc.from_dict(_edge(calibration=str(bad)))


def _height_legend(fig):
    ax = fig.axes[0]

    def flat(text):  # legend entries are wrapped
        return text.replace("\n", " ")

    return [flat(line.get_label()) for line in ax.get_lines()], [
        flat(t.get_text()) for t in ax.get_legend().get_texts()
    ]


def test_a_calibration_of_another_loop_warns_and_is_not_drawn():
    import matplotlib.pyplot as plt

    path = ROOT / "scenarios" / "edge_landing.toml"
    ok = sc.run(sc.load(path, ["run.end_time=3.0"]))
    assert ok.settings["calibration"]["applies"] is True
    assert not [w for w in ok.summary()["warnings"] if "calibration" in w]
    fig = plot_result(ok).figure
    lines, legend = _height_legend(fig)
    plt.close(fig)
    gain = [t for t in legend if t.startswith("from the gain")]
    assert len(gain) == 1 and "hover_ideal.json" in gain[0] and "uncalibrated" not in gain[0]
    c = cal.read_calibration(SHIPPED)
    assert f"{c.a:.4g} K" in gain[0]  # the fit it uses, as the file has it

    other = sc.run(sc.load(path, ["run.end_time=3.0", "observer.delay=0.1", "covariance.window=30"]))
    s = other.summary()
    used = s["settings"]["calibration"]
    assert used["applies"] is False and used["name"] == "hover_ideal.json"
    assert any("observer.delay = 0.1 s (calibrated with 0.15 s)" in m for m in used["mismatch"])
    assert any("covariance.window = 30" in m for m in used["mismatch"])
    assert [w for w in s["warnings"] if "does not apply to this loop" in w and "observer.delay" in w]
    fig = plot_result(other).figure
    lines, legend = _height_legend(fig)
    plt.close(fig)
    assert "z_hat_gain" in other.main  # recorded, but not drawn
    assert not [t for t in lines + legend if "gain" in t]
    assert "true height" in legend


def test_a_different_landing_cov_ref_is_another_edge():
    scn = sc.load(ROOT / "scenarios" / "edge_landing.toml", ["run.end_time=1.0", "supervisor.landing_cov_ref=0.1"])
    r = sc.run(scn)
    assert r.settings["calibration"]["mismatch"] == [
        "supervisor.landing_cov_ref = 0.1 (calibrated with adaptive.cov_ref = 0.05)"
    ]


def test_a_b_by_hand_are_drawn_as_uncalibrated():
    import matplotlib.pyplot as plt

    raw = _edge(gain_a=0.12, gain_b=-0.3)
    raw["run"]["end_time"] = 2.0
    r = sc.run(sc.from_dict(raw))
    assert "calibration" not in r.settings
    fig = plot_result(r).figure
    _, legend = _height_legend(fig)
    plt.close(fig)
    drawn = [t for t in legend if t.startswith("from the gain: z = 0.12 K - 0.3 m (uncalibrated: a, b given)")]
    assert len(drawn) == 1 and "not valid: never converged" in drawn[0]  # 2 s: no convergence, nothing drawn
    assert_allclose(r["z_hat_gain"], 0.12 * r["gain"] - 0.3, rtol=1e-12)


def test_no_gain_based_height_without_a_calibration_or_a_b():
    r = sc.run(sc.from_dict({**_edge(), "run": {"end_time": 1.0}}))
    assert "z_hat_gain" not in r.main and "gain_a" not in r.settings


def test_every_shipped_gain_based_height_has_a_calibration_that_applies():
    from pyco.scenario.wiring import build

    files = sorted((ROOT / "scenarios").rglob("*.toml"))
    using = []
    for p in files:
        system = build(sc.load(p))
        if "z_hat_gain" in system.main:
            used = system.settings.get("calibration")
            assert isinstance(used, dict), f"{p.name}: a, b typed in by hand"
            assert used["applies"], (p.name, used["mismatch"])
            using.append(p.relative_to(ROOT / "scenarios").as_posix())
        text = p.read_text()
        assert "gain_a" not in text and "the paper's fit z = 0.1 K" not in text, p.name
    assert {"edge_landing.toml", "paper/variants/edge_landing_safeguards.toml"} <= set(using)
    command = json.loads(SHIPPED.read_text())["source"]["command"]
    for name in using:  # the comment names the command that made it, as the calibration records it
        assert f"calibration from `{command}`" in (ROOT / "scenarios" / name).read_text(), name


# --------------------------------------------------------------------------- planning
def test_a_sweep_without_the_converged_fit_or_over_a_loop_setting_is_refused():
    with pytest.raises(ScenarioError, match=r"\[sweep\] fit: got None, expected \{x = \"converged_gain\""):
        mk.plan_calibration("paper/edge_landing")
    with pytest.raises(ScenarioError, match=r"\[sweep\]: varies observer.delay; a calibration is for one loop"):
        mk.plan_calibration(NAME, ["sweep.observer.delay=[0.1, 0.15]"])


# --------------------------------------------------------------------------- the shipped calibration
def test_the_shipped_calibration_is_made_by_pyco_calibrate_from_the_scenario_as_it_is(tmp_path):
    shipped = json.loads(SHIPPED.read_text())
    c = cal.from_dict(shipped, SHIPPED)
    plan = mk.plan_calibration(NAME, REDUCED)
    # the same command: the scenario, its text, the loop; only the grid may have been reduced
    assert shipped["source"]["scenario"] == plan.source["scenario"] == NAME
    assert shipped["source"]["sha256"] == hashlib.sha256(HOVER.read_bytes()).hexdigest() == plan.source["sha256"], (
        f"{HOVER.relative_to(ROOT)} changed: remake the calibration with " + shipped["source"]["command"]
    )
    assert shipped["applies_to"] == plan.applies_to
    assert all(o.startswith("sweep.") for o in shipped["source"]["overrides"])
    assert shipped["source"]["command"] == mk.command_text(NAME, shipped["source"]["overrides"])
    # its numbers are the fit of its own points
    k = np.array([p["gain"] for p in c.points])
    z = np.array([p["height"] for p in c.points])
    assert len(k) == c.n and c.n + len(c.excluded) == c.runs
    assert_allclose([c.a, c.b], np.polyfit(k, z, 1), rtol=1e-12)
    assert_allclose(c.max_ae, np.abs(z - c.height(k)).max(), rtol=1e-12)
    # and its points are those runs: the reduced grid reruns some of them
    again = mk.calibrate(plan, tmp_path / "out", jobs=1)
    assert (tmp_path / "out" / "calibration.json").is_file()
    by_values = {json.dumps(p["values"], sort_keys=True): p for p in c.points}
    left_out = {json.dumps(e["values"], sort_keys=True) for e in c.excluded}
    for p in again.points:
        key = json.dumps(p["values"], sort_keys=True)
        assert key in by_values, f"{key}: converged now, not in the shipped calibration"
        assert_allclose([p["gain"], p["height"]], [by_values[key]["gain"], by_values[key]["height"]], rtol=1e-9)
    for e in again.excluded:
        assert json.dumps(e["values"], sort_keys=True) in left_out


def test_calibrate_end_to_end_on_a_tiny_grid(tmp_path, pyco):
    out = tmp_path / "cal"
    args = [
        "calibrate",
        NAME,
        "--out",
        str(out),
        "--jobs",
        "2",
        "--set",
        "sweep.plant.parameters.z0=[8.0, 10.0, 15.0, 30.0]",
        "--set",
        "sweep.plant.parameters.wind_mean=[0.0]",
        "--set",
        "run.end_time=50.0",
    ]
    r = pyco(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    d = json.loads((out / "calibration.json").read_text())
    for key in ("a", "b", "unit_a", "unit_b", "n", "mae", "median_ae", "max_ae", "source", "applies_to"):
        assert key in d, key
    assert (d["unit_a"], d["unit_b"], d["n"]) == ("s", "m", 3)
    assert d["source"]["overrides"] == args[-5::2]
    assert d["source"]["pyco_version"] and len(d["source"]["sha256"]) == 64
    assert d["applies_to"]["observer.delay"] == 0.15 and d["applies_to"]["plant.fmu"] == "VerticalQuadrotor"
    k = [p["gain"] for p in d["points"]]
    z = [p["height"] for p in d["points"]]
    assert_allclose([d["a"], d["b"]], np.polyfit(k, z, 1), rtol=1e-12)
    # the run that did not converge within 50 s is listed with its parameters, not dropped
    assert [e["values"]["plant.parameters.z0"] for e in d["excluded"]] == [30.0]
    assert "1 of 4 runs did not converge and are not in the fit" in r.stdout
    assert "(plant.parameters.z0=30.0, plant.parameters.wind_mean=0.0): not converged, stop end_time" in r.stdout
    assert f"a = {d['a']:.6g} s, b = {d['b']:.6g} m" in r.stdout
    assert (out / "sweep.csv").is_file()
    # resumable: the same command again runs nothing and writes the same file
    before = (out / "calibration.json").read_bytes()
    r = pyco(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (out / "calibration.json").read_bytes() == before


def test_calibrate_refuses_before_running(tmp_path, pyco):
    r = pyco("calibrate", "paper/edge_landing", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "pyco: error:" in r.stderr and "[sweep] fit" in r.stderr
    assert not (tmp_path / "x").exists()


def test_the_effective_mass_follows_the_fmu_file_when_it_changes(tmp_path):
    # the loop's derived settings are computed once (scenario.load.effective_loop) from a cache of the
    # FMU's parameters keyed by its path, mtime and size: a rewritten FMU is read again
    import os
    import zipfile

    from pyco.paths import fmu_path
    from pyco.scenario.load import effective_loop

    def write(dst, mass: str):
        with zipfile.ZipFile(fmu_path("VerticalQuadrotor", 2)) as src, zipfile.ZipFile(dst, "w") as out:
            for item in src.infolist():
                data = src.read(item)
                if item.filename == "modelDescription.xml":
                    data = data.replace(
                        b'unit="kg" min="0.001" start="1.0"', f'unit="kg" min="0.001" start="{mass}"'.encode()
                    )
                out.writestr(item, data)

    fmu = tmp_path / "Plant.fmu"
    raw = {
        "run": {"end_time": 1.0},
        "plant": {"fmu": str(fmu)},
        "observer": {"period": 0.03},
        "controller": {"gain": 5.0},
    }
    write(fmu, "1.0")
    assert effective_loop(sc.from_dict(raw)) == {"plant": "Plant", "period": 0.03, "mass": 1.0}
    write(fmu, "1.25")
    st = fmu.stat()
    os.utime(fmu, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))  # a new mtime even on a coarse clock
    assert effective_loop(sc.from_dict(raw))["mass"] == 1.25
