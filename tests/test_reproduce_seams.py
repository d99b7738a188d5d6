"""The seams of issue 17's reproduction: a failed run's cause reaches the report, no empty figure, no
sentence beside numbers that contradict it.

Each test builds its record from a run or rows made here, never from a stored reproduction.
"""

import numpy as np
import pytest

from pyco.paths import scenario_dir

CAMERA = scenario_dir() / "camera_hover_adaptive.toml"
#: the camera hover with an ideal observer (0.1 - 0.5 s a run) and an envelope 0.3 m above z0
TIGHT = [
    "plant.parameters.z0=4.0",
    'observer.kind="ideal"',
    "observer.noise_std=0.01",
    "envelope.height_factor=1.0",
    "envelope.height_margin=0.3",
]


@pytest.fixture(scope="module")
def tight_camera_run():
    from pyco.reproduce.experiments.camera_hover_adaptive import _camera_run

    return _camera_run(CAMERA, TIGHT)


def test_a_camera_hover_that_leaves_its_envelope_carries_the_envelopes_cause(tight_camera_run):
    from pyco.reproduce.context import failed
    from pyco.reproduce.report import _failed

    row, r = tight_camera_run
    z = r["z"]
    # the envelope's definition: the stop comes at the first sample above 1 z0 + 0.3 m
    assert row["stop_reason"] == "runaway" and z[-1] > 4.3 >= np.max(z[:-1])
    away = r.summary()["runaway"]
    assert row["runaway"] == away["message"] and row["runaway_cause"] == "height"
    row["plant.parameters.z0"] = 4.0
    (f,) = failed([row], lambda x: x["stop_reason"] == "converged", ["plant.parameters.z0"], lambda x: "no")
    assert f["runaway"] == away["message"] != "the run left its envelope"
    text = "\n".join(_failed([f]))
    assert f"ran away: {away['message']}" in text and "This run ran away: it stopped" in text


def test_the_camera_ablation_counts_a_runaway_by_its_cause(tight_camera_run):
    from pyco.reproduce.experiments.camera_hover_adaptive import _stops, _stops_text

    row = tight_camera_run[0]
    stops = _stops([row, {"stop_reason": "converged"}, {"stop_reason": "converged"}])
    assert stops == {"runaway (height)": 1, "converged": 2}
    assert _stops_text(stops) == "2 converged, 1 runaway (height)"


def test_a_camera_hover_without_a_converged_run_draws_no_figure_and_says_why(tmp_path):
    from pyco.reproduce.experiments import camera_hover_adaptive
    from pyco.reproduce.figures import draw

    rec = {
        "title": "camera",
        "_data": {
            "camera": [],
            "ideal": [{"converged_gain": 10.0, "converged_height": 3.0}],
            "fit": {"a": None},
            "ideal_fit": {"a": None},
            "failed": [{"stop_reason": "runaway"}],
        },
    }
    assert draw(tmp_path, "camera_hover_adaptive", rec, camera_hover_adaptive.figure) == []
    assert not list(tmp_path.glob("*.png"))
    assert "no camera hover converged" in rec["no_figure"]
    rec["_data"]["camera"] = [{"converged_gain": 12.0, "converged_height": 3.5}]
    del rec["no_figure"]
    assert draw(tmp_path, "camera_hover_adaptive", rec, camera_hover_adaptive.figure) == ["camera_hover_adaptive.png"]
    assert "no_figure" not in rec


def test_a_row_against_another_simulation_is_not_described_as_the_papers():
    from pyco.reproduce.compare import compare, describe, kind

    row = compare("converged gain", 12.0, 10.0, "m/s", what="ideal loop, camera noise")
    assert kind(row) == "other"
    text = describe(row)
    assert "the paper" not in text and "the reference (ideal loop, camera noise) 10" in text


def test_a_landing_that_ran_away_before_its_landing_phase_says_so():
    from pyco import scenario as sc
    from pyco.reproduce.mechanisms import landing_in_wind

    # the edge landing's hover from 5 m starting at K = 200, four times the loop's critical gain there
    # (z / K* = 0.105 s), with an envelope 0.3 m above z0: the first swings of the oscillation leave it
    ov = ["plant.parameters.z0=5.0", "controller.gain=200.0", "envelope.height_factor=1.0"]
    path = scenario_dir() / "paper" / "variants" / "edge_landing_safeguards.toml"
    scn = sc.load(path, [*ov, "envelope.height_margin=0.3"])
    r = sc.run(scn)
    L = landing_in_wind(r, scn)
    assert L["landed_phase"] is False and L["stop_reason"] == "runaway"
    assert L["runaway"] == r.summary()["runaway"]["message"] and L["final_height"] > 5.3


def test_a_hover_that_ran_to_its_end_time_is_explained_by_the_criterion_it_missed():
    from pyco.reproduce.experiments.camera_hover_adaptive import _camera_run, _hold_criteria, _hold_text

    # pairing 2 frames: the ablation's row that neither converges nor runs away
    ov = ["plant.parameters.z0=4.0", 'observer.kind="ideal"', "observer.noise_std=0.0088"]
    row, r = _camera_run(CAMERA, [*ov, "covariance.pairing_offset=2"])
    assert row["stop_reason"] == "end_time"
    h = row["hold"]
    # the supervisor's criterion, written out here window by window over the run's second half
    from pyco import scenario as sc

    scn = sc.load(CAMERA, [*ov, "covariance.pairing_offset=2"])
    T, sup = scn.observer.period, scn.supervisor
    t, cov = r.at_samples("cov", T)
    _, gain = r.at_samples("gain", T)
    keep = t >= t[-1] / 2
    err, g = scn.adaptive.cov_ref - cov[keep], gain[keep]
    n = int(sup.hold_time / T + 1e-9) + 1
    best_e, best_g, both = np.inf, np.inf, False
    for k in range(len(err) - n + 1):
        w, gw = err[k : k + n], g[k : k + n]
        e = max(abs(w.mean()), abs(w[: n // 2].mean()), abs(w[n // 2 :].mean()))
        spread = (gw.max() - gw.min()) / gw.mean()
        best_e, best_g = min(best_e, e), min(best_g, spread)
        both = both or (e < sup.epsilon and spread <= sup.gain_tolerance)
    assert h["cov_error"] == pytest.approx(best_e, rel=1e-9) and h["gain_range"] == pytest.approx(best_g, rel=1e-9)
    assert h["both"] is False and not both  # the supervisor never declared convergence: no window met both
    text = _hold_text(h)
    assert ("epsilon" in text) == (best_e >= sup.epsilon) and ("never settles" in text) == (best_g > sup.gain_tolerance)
    assert _hold_criteria(r, scn) == h


def test_the_reports_head_counts_the_ablations_runs_among_the_failed_ones(tmp_path):
    from pyco.reproduce.report import write_report

    abl = [
        {"label": "a", "stops": {"runaway (height)": 3, "converged": 2}},
        {"label": "b", "stops": {"end_time": 4, "runaway (gain_sign)": 1}},
    ]
    # every run of the experiment that did not converge is listed, the ablation's too (8 of its 10)
    stops = ["runaway"] * 3 + ["end_time"] * 4 + ["runaway"]
    failed = [{"values": {"z0": 2.0}, "stop_reason": s, "why": "ablation: did not converge"} for s in stops]
    rec = {"title": "t", "section": "s", "findings": [], "failed": failed, "settings": {}, "seconds": 0.0}
    write_report(
        tmp_path, {"cam": {**rec, "ablation": abl, "camera_published": {"stop_reason": "runaway"}}}, False, 1.0
    )
    text = (tmp_path / "report.md").read_text()
    assert "Runs that did not detect, converge or land: 8 (listed in their sections); 4 of them ran away" in text
    assert (
        "Of them, 8 are runs of cam's ablation (2 configurations of its safeguards and pairing, the published law "
        "among them, shown for contrast), which ran 10 runs: 2 converged, 4 ran away and were stopped as `runaway`, "
        "4 ended with end_time; its camera run with the published configuration ended with runaway" in text
    )


def test_a_colour_bar_of_a_plant_parameter_carries_its_unit(tmp_path, monkeypatch):
    """The wind and start-height colour bars say their unit (m/s, m: the physics, not the code)."""
    from matplotlib.image import imread

    from pyco.reproduce import figures
    from pyco.reproduce.experiments.common import key_label

    paper = scenario_dir() / "paper"
    assert key_label(paper / "detection_gusts.toml", "plant.parameters.wind_mean") == "wind_mean [m/s]"
    assert key_label(paper / "hover_adaptive.toml", "plant.parameters.z0") == "z0 [m]"
    rows = [
        {"k": float(k), "z": 0.1 * k, "plant.parameters.wind_mean": w} for k, w in ((10, -1.0), (20, 0.0), (30, 1.0))
    ]
    labels = []
    real = figures.save_figure

    def keep(fig, path):
        labels.extend(ax.get_ylabel() for ax in fig.axes)
        real(fig, path)

    monkeypatch.setattr(figures, "save_figure", keep)
    figures.scatter(
        tmp_path,
        "s",
        {
            "rows": rows,
            "x": "k",
            "y": "z",
            "colour": "plant.parameters.wind_mean",
            "colour_label": "wind_mean [m/s]",
            "xlabel": "K [m/s]",
            "ylabel": "z [m]",
        },
        "t",
    )
    assert "wind_mean [m/s]" in labels and imread(tmp_path / "s.png").size > 0
