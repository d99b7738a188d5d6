"""`pyco reproduce --quick`: the report, and our numbers against the paper's with stated tolerances."""

import json
import signal
import subprocess
import sys
import time

import pytest

from pyco.reproduce import EXPERIMENTS

#: the tests of the session's quick reproduction run in one worker (it is made once per worker)
pytestmark = pytest.mark.xdist_group("quick_reproduction")

NAMES = [name for name, _ in EXPERIMENTS]


#: the experiments the interrupted reproduction runs (``--only``): quick ones, so the process is cheap
INTERRUPTED = ["perfect_landing_thrust", "root_locus", "fixed_gain_landing", "horizontal_hover"]


@pytest.fixture(scope="module")
def interrupted_then_resumed(tmp_path_factory):
    """`pyco reproduce --quick --only ...` sent SIGINT after two experiments, then run again on the same
    folder (a real process: the signal is the point)."""
    out = tmp_path_factory.mktemp("reproduce")
    only = ",".join(INTERRUPTED)
    cmd = [sys.executable, "-m", "pyco", "reproduce", "--quick", "--only", only, "--out", str(out), "--jobs", "2"]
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
def reproduction(quick_reproduction):
    """The whole `pyco reproduce --quick` (run once per session, in process: tests/conftest.py)."""
    out = quick_reproduction["out"]
    return out, json.loads((out / "results.json").read_text())["experiments"]


def test_an_interrupted_reproduction_says_so_at_the_top_and_resumes(interrupted_then_resumed):
    out, first, resumed = interrupted_then_resumed
    assert first["rc"] == 130, first["stderr"]
    assert "Traceback" not in first["stderr"] and "resumes" in first["stderr"]
    assert "--only " + ",".join(INTERRUPTED) in first["stderr"]  # the command that resumes it
    head = first["report"].splitlines()[:8]
    assert head[2].startswith("**INCOMPLETE (interrupted)**")
    finished, missing = first["results"]["finished"], first["results"]["not_finished"]
    assert len(finished) >= 2 and missing and sorted(finished + missing) == sorted(NAMES)
    assert finished == INTERRUPTED[: len(finished)]
    assert first["results"]["complete"] is False
    assert f"- finished: {', '.join(finished)}" in head and f"- not finished: {', '.join(missing)}" in head
    for name in finished:  # the rerun reuses what finished
        assert f"{name}: reused from" in resumed
    after = json.loads((out / "results.json").read_text())
    assert after["finished"] == INTERRUPTED
    assert after["not_finished"] == [n for n in NAMES if n not in INTERRUPTED]  # never asked for: still listed
    report = (out / "report.md").read_text()
    assert report.splitlines()[2].startswith("**INCOMPLETE (the others not asked for: --only)**")
    assert f"({len(finished)} of them reused" in report


def test_the_whole_quick_reproduction_is_complete(quick_reproduction):
    results = json.loads((quick_reproduction["out"] / "results.json").read_text())
    assert results["complete"] is True and results["finished"] == NAMES and results["not_finished"] == []
    assert "INCOMPLETE" not in (quick_reproduction["out"] / "report.md").read_text()


def _rows(exp, prefix):
    return {r["quantity"]: r for r in exp["comparisons"] if r["quantity"].startswith(prefix)}


def test_report_has_every_experiment_with_its_figures_and_numbers(reproduction):
    out, exps = reproduction
    assert list(exps) == NAMES
    report = (out / "report.md").read_text()
    assert "**Quick**" in report
    for name in NAMES:
        assert f"## {name}:" in report
        e = exps[name]
        # a figure, or none and the reason (a figure without points is not drawn)
        assert e["figures"] or e.get("no_figure"), name
        if not e["figures"]:
            assert f"*No figure: {e['no_figure']}*" in report
        for fig in e["figures"]:
            assert (out / fig).stat().st_size > 5000, fig
        for key in ("comparisons", "findings", "failed", "settings", "seconds", "section"):
            assert key in e, (name, key)
        for row in e["comparisons"]:  # the differences are computed from the two numbers
            if row["ours"] is not None and row["paper"] is not None:
                assert row["abs_diff"] == pytest.approx(row["ours"] - row["paper"], abs=1e-12)
                if row["rel_diff"] is not None:
                    assert row["rel_diff"] == pytest.approx(row["abs_diff"] / abs(row["paper"]))
        for f in e["failed"]:  # failed runs are listed with their parameters and final state
            assert f"| {f['why']}" in report or f["why"] in report
        for fit in (v for v in e.get("fits", {}).values() if isinstance(v, dict) and "n" in v):
            assert fit["a"] is None or fit["n"] >= 3  # quick fits use at least 3 points


def test_the_paper_numbers_come_from_the_data_file(reproduction):
    from pyco.reproduce.paper import paper

    exps = reproduction[1]
    assert (
        _rows(exps["detection_p"], "detection height: slope")["detection height: slope a"]["paper"]
        == paper("detection_p.fit")[0]
    )
    assert (
        _rows(exps["edge_landing"], "feed-forward: slope")["feed-forward: slope a"]["paper"]
        == paper("edge_landing.fit")[0]
    )
    for name, key in (
        ("robot_hover", "robot.indoor_hover"),
        ("robot_landing", "robot.indoor_landing"),
        ("robot_outdoor_hover", "robot.outdoor_hover"),
    ):
        rows = _rows(exps[name], "the paper's setup")  # the robot rows: the paper's setup first
        assert rows["the paper's setup (I = 0.075, every scored instant): slope a"]["paper"] == paper(key)["fit"][0]
        assert rows["the paper's setup (I = 0.075, every scored instant): intercept b"]["paper"] == paper(key)["fit"][1]


def test_perfect_landing_physics(reproduction):
    e = reproduction[1]["perfect_landing_thrust"]
    c2 = e["settings"]["c2"]
    # vacuum: thrust = m (g + c^4 z), linear (analytic, independent of the FMU)
    vac = e["fits"]["vacuum thrust = a z + b"]
    assert vac["a"] == pytest.approx(e["settings"]["m"] * c2**2, rel=1e-6)
    assert vac["b"] == pytest.approx(e["settings"]["m"] * 9.81, rel=1e-9)


def test_root_locus_numbers(reproduction):
    from pyco.reproduce.paper import paper

    rows = _rows(reproduction[1]["root_locus"], "")
    for z in (1, 10):
        r = rows[f"ZOH critical gain at z = {z} m (paper's law 2 z / T)"]
        assert r["ours"] == pytest.approx(2 * z / 0.03, rel=1e-6)  # analytic
    onset = rows["continuous loop, onset of oscillation at z = 10 m"]
    assert onset["ours"] == pytest.approx(paper("root_locus.continuous_onset_gain_z10"), abs=0.5)


def test_detection_against_the_paper_and_the_physics(reproduction):
    from pyco.reproduce.paper import paper

    exps = reproduction[1]
    p = exps["detection_p"]["fits"]["detection height = a K + b"]
    # paper: z = 0.04 K - 0.1; tolerance 25 % on the slope, 0.3 m on the intercept
    assert p["a"] == pytest.approx(paper("detection_p.fit")[0], rel=0.25)
    assert p["b"] == pytest.approx(paper("detection_p.fit")[1], abs=0.3)
    # PI: the paper's claim, detection heights much closer together than with P at the same gains, compared
    # over the winds both detect in; with the paper's drag it need not hold at every gain: the count is the rows'
    spread = [r for r in exps["detection_pi"]["comparisons"] if r.get("what") == "P controller"]
    assert spread and all("winds both detect in" in r["quantity"] for r in spread)
    n_ok = sum(r["ours"] < r["paper"] for r in spread)
    assert any(f"smaller at {n_ok} of {len(spread)} gains" in f for f in exps["detection_pi"]["findings"])
    # gusts: still a positive linear relation (pyco's variant b = c = 0.05: with the paper's b = c = 0.5
    # the efficiency vanishes in the 4 m/s gust and hardly a run detects)
    assert exps["detection_gusts"]["fits"]["variant (b = c = 0.05): detection height = a K + b"]["a"] > 0.02
    # the detector needs theta > threshold, a climbing robot: it fires after the oscillation's onset
    fg = _rows(exps["fixed_gain_landing"], "time")
    assert fg["time of our detection"]["ours"] >= fg["time of the onset (first climb)"]["ours"]


def test_adaptive_gain_follows_the_loops_own_analysis(reproduction):
    exps = reproduction[1]
    for name, prefix in (
        ("hover_adaptive", "variant (hold criterion, I = 0.02, drag 0.0376): "),
        ("horizontal_hover", ""),
        ("robot_hover", None),
    ):
        if prefix is None:  # the robot's variant rows carry its label before the quantity ("pyco's variant (...): ...")
            rows = {r["quantity"].rsplit("): ", 1)[-1]: r for r in exps[name]["comparisons"]}
            a = rows["ours against the loop's analysis: slope a"]
        else:
            rows = _rows(exps[name], prefix + "ours against the loop's analysis")
            a = rows[prefix + "ours against the loop's analysis: slope a"]
        assert a["ours"] is not None, name  # each quick sweep has a fit to compare
        assert abs(a["rel_diff"]) < 0.4, (name, a)


def test_edge_landing_laws(reproduction):
    laws = reproduction[1]["edge_landing"]["fits"]
    for law, d in laws.items():
        if d["setup"].startswith("variant"):
            assert d["landed"] == d["runs"], law  # every run of pyco's laws lands
    # the paper's setup, literally: from 30 m the hover never reaches cov = 0.2, the landing never starts
    paper_setup = laws["the paper's setup"]
    assert paper_setup["landed"] < paper_setup["runs"]
    assert any(not r["landing_started"] for r in paper_setup["not_landed"])
    ff = laws["feed-forward"]
    # the gain follows the descent: the slopes below and above 15 m agree within 15 %
    assert ff["above_15m"]["a"] == pytest.approx(ff["below_15m"]["a"], rel=0.15)
    assert abs(ff["whole"]["b"]) < 0.5


def test_stability_based_estimate_is_hardly_affected_by_wind(reproduction):
    rows = _rows(reproduction[1]["thrust_vs_stability"], "wind")
    winds = {q.split(":")[0] for q in rows}
    assert len(winds) >= 3
    for w in winds:
        gain = rows[f"{w}: mean absolute error of the gain-based estimate (on the edge)"]["ours"]
        thrust = rows[f"{w}: mean absolute error of the thrust-based estimate (on the edge)"]["ours"]
        assert gain < 0.5 and thrust > 5 * gain, w


def test_camera_hovers_converge_or_are_listed(reproduction):
    e = reproduction[1]["camera_hover_adaptive"]
    heights = [r["plant.parameters.z0"] for r in e["rows"]]
    converged = [r["plant.parameters.z0"] for r in e["rows"] if r["stop_reason"] == "converged"]
    # the camera runs' failures (not the ideal loop's or the ablation's, listed beside them)
    others = ("the ideal loop", "ablation", "the camera with the published law")
    listed = [f["values"]["z0"] for f in e["failed"] if not f["why"].startswith(others)]
    assert len(heights) == 3 and sorted(converged + listed) == sorted(heights)  # each run once, either way
    fit = e["fits"]["converged height = a K + b"]
    assert fit["n"] == len(converged) and (fit["a"] is None) == (len(converged) < 3)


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
