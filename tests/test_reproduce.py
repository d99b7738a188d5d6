"""`pyco reproduce --quick`: the report, and our numbers against the paper's with stated tolerances."""

import json
import signal
import subprocess
import sys
import time

import pytest

NAMES = [
    "perfect_landing_thrust",
    "root_locus",
    "fixed_gain_landing",
    "detection_p",
    "detection_pi",
    "detection_gusts",
    "hover_adaptive",
    "edge_landing",
    "horizontal_hover",
    "thrust_vs_stability",
    "camera_hover_adaptive",
]


@pytest.fixture(scope="module")
def interrupted_then_resumed(tmp_path_factory):
    """`pyco reproduce --quick` sent SIGINT after two experiments, then run again on the same folder."""
    out = tmp_path_factory.mktemp("reproduce")
    cmd = [sys.executable, "-m", "pyco", "reproduce", "--quick", "--out", str(out), "--jobs", "2"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while time.time() < deadline:
        try:
            if len(json.loads((out / "results.json").read_text())["finished"]) >= 2:
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    first = {
        "rc": p.returncode,
        "stderr": err,
        "report": (out / "report.md").read_text(),
        "results": json.loads((out / "results.json").read_text()),
    }
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out, first, r.stdout


@pytest.fixture(scope="module")
def reproduction(interrupted_then_resumed):
    out = interrupted_then_resumed[0]
    return out, json.loads((out / "results.json").read_text())["experiments"]


def test_an_interrupted_reproduction_says_so_at_the_top_and_resumes(interrupted_then_resumed):
    out, first, resumed = interrupted_then_resumed
    assert first["rc"] == 130, first["stderr"]
    assert "Traceback" not in first["stderr"] and "resumes" in first["stderr"]
    head = first["report"].splitlines()[:8]
    assert head[2].startswith("**INCOMPLETE (interrupted)**")
    finished, missing = first["results"]["finished"], first["results"]["not_finished"]
    assert len(finished) >= 2 and missing and finished + missing == NAMES
    assert first["results"]["complete"] is False
    assert f"- finished: {', '.join(finished)}" in head and f"- not finished: {', '.join(missing)}" in head
    for name in finished:  # the rerun reuses what finished
        assert f"{name}: reused from" in resumed
    report = (out / "report.md").read_text()
    assert "INCOMPLETE" not in report and f"({len(finished)} of them reused" in report
    assert json.loads((out / "results.json").read_text())["complete"] is True


def test_report_has_every_experiment_with_its_figure(reproduction):
    out, exps = reproduction
    assert list(exps) == NAMES
    report = (out / "report.md").read_text()
    for name in NAMES:
        assert f"## {name}:" in report
        for fig in exps[name]["figure"].split(", "):
            assert (out / fig).stat().st_size > 5000, fig
        for key in ("paper", "ours", "settings", "seconds"):
            assert key in exps[name]


def test_perfect_landing_reading(reproduction):
    e = reproduction[1]["perfect_landing_thrust"]
    # paper: the -1 m/s thrust at 0 m equals the still-air thrust at about 4.5 m
    assert e["ours"]["still_air_height_equivalent_to_wind_-1_at_0m"] == pytest.approx(4.5, abs=0.3)
    # vacuum: thrust = m (g + c^4 z), linear
    assert e["fit"]["a"] == pytest.approx(0.1**2, rel=1e-6) and e["fit"]["b"] == pytest.approx(9.81, rel=1e-9)


def test_root_locus_numbers(reproduction):
    e = reproduction[1]["root_locus"]["ours"]
    assert e["discrete_critical_gain"]["z=10"] == pytest.approx(2 * 10 / 0.03, rel=1e-3)
    assert e["continuous_onset_gain"]["z=10"] == pytest.approx(24.3, abs=0.5)  # the paper's value


def test_detection_fits_against_the_paper(reproduction):
    exps = reproduction[1]
    p = exps["detection_p"]["fit"]
    # paper: z = 0.04 K - 0.1; tolerance 25 % on the slope, 0.3 m on the intercept
    assert p["a"] == pytest.approx(0.04, rel=0.25) and p["b"] == pytest.approx(-0.1, abs=0.3)
    # PI: much tighter around its fit than P
    assert exps["detection_pi"]["fit"]["mae"] < 0.7 * p["mae"]
    # gusts: still a positive linear relation
    assert exps["detection_gusts"]["fit"]["a"] > 0.02
    assert 0.2 < exps["fixed_gain_landing"]["ours"]["detection_height"] < 1.5  # paper: about 0.7 m


def test_adaptive_gain_fits(reproduction):
    exps = reproduction[1]
    # paper: hover z = 0.06 K - 0.2, edge landing z = 0.1 K + 0.1; ours within a factor 2 of the slope
    assert 0.03 < exps["hover_adaptive"]["fit"]["a"] < 0.12
    assert 0.05 < exps["edge_landing"]["fit"]["a"] < 0.2
    # the horizontal loop obeys the vertical loop's law: slope close to the analysis' 1 / K_c(z = 1 m)
    h = exps["horizontal_hover"]
    assert h["fit"]["a"] == pytest.approx(h["ours"]["slope_predicted_by_analysis"], rel=0.25)


def test_stability_based_estimate_is_hardly_affected_by_wind(reproduction):
    e = reproduction[1]["thrust_vs_stability"]["ours"]
    for w in ("-1.0", "1.0"):
        assert e["mae_gain_based"][w] < 0.5
        assert e["mae_thrust_based"][w] > 5 * e["mae_gain_based"][w]


def test_camera_hover_converges_or_says_so(reproduction):
    # issue 11: converged only after the hold time (scenarios/camera_hover_adaptive.toml); a run that did not
    # converge has no (K, z) point, and a fit needs at least two
    e = reproduction[1]["camera_hover_adaptive"]
    runs = e["ours"]["runs"]
    for r in runs:
        assert (r["stop_reason"] == "converged") == (r["converged_gain"] is not None), r
    if sum(r["stop_reason"] == "converged" for r in runs) >= 2:
        assert e["fit"]["a"] > 0


def test_a_rerun_reuses_finished_experiments_unless_fresh(tmp_path):
    from pyco.reproduce import reproduce

    logs = []
    reproduce(tmp_path, quick=True, only=["perfect_landing_thrust"], log=logs.append)
    reproduce(tmp_path, quick=True, only=["perfect_landing_thrust"], log=logs.append)
    assert logs[-1].startswith("perfect_landing_thrust: reused from")
    reproduce(tmp_path, quick=False, only=["perfect_landing_thrust"], log=logs.append)  # other settings: redone
    assert not logs[-1].startswith("perfect_landing_thrust: reused") and "reused" not in logs[-2]
    reproduce(tmp_path, quick=False, only=["perfect_landing_thrust"], log=logs.append, fresh=True)
    assert "reused" not in logs[-1] and "reused" not in logs[-2]
