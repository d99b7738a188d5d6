"""No silent runaway: the envelope stop, and the mechanisms the report computes.

References come from elsewhere: the climb of a plant with a constant excess thrust
(z = z0 + a t^2 / 2), the first harmonic of a clipped sine computed here by quadrature,
the fixed-gain P loop's offset theta = theta* + dF / (m K).
"""

import math

import numpy as np
import pytest
from test_master import VacuumPlant

from pyco import scenario as sc
from pyco.components.base import Component
from pyco.components.envelope import Envelope
from pyco.errors import ScenarioError
from pyco.master import Connection as C
from pyco.master import Master, System
from pyco.paths import scenario_dir

PAPER = scenario_dir() / "paper"


class ThrustPlant(VacuumPlant):
    """A point mass in vacuum under a constant thrust (no input is connected), stepped exactly."""

    def __init__(self, z0=10.0, vz0=0.0, excess=1.0, m=1.0, g=9.81):
        super().__init__(z0, vz0, m, g)
        self.excess = excess

    def start_value(self, name):
        return self.m * self.g + self.excess

    def start(self, t0):
        super().start(t0)
        self.u = self.start_value("thrust")


class GainSource(Component):
    """Outputs ``before`` until ``t_switch``, then ``after``."""

    outputs = ("gain",)

    def __init__(self, name, period, t_switch, before=10.0, after=-1.0):
        super().__init__(name, period)
        self.t_switch, self.before, self.after = t_switch, before, after

    def initial_outputs(self):
        return (self.before,)

    def step(self, t, u):
        return (self.after if t >= self.t_switch - 1e-12 else self.before,)


def _system(plant, T=0.1, gain=None, **envelope):
    comps = [Envelope("envelope", T, watch_gain=gain is not None, **envelope)]
    cons = [C("envelope.z", "plant.z"), C("envelope.vz", "plant.vz")]
    if gain is not None:
        comps.append(gain)
        cons.append(C("envelope.gain", "gain.gain"))
    return System(plant, comps, cons)


def test_a_climbing_plant_stops_as_runaway_at_its_height_limit_with_its_state():
    plant = ThrustPlant(z0=10.0, excess=1.0)  # a = 1 m/s^2 up: z = 10 + t^2 / 2
    r = Master(_system(plant)).run(100.0)
    assert r.stop_reason == "runaway"
    # the limit 2 z0 + 10 = 30 m is passed at t = sqrt(40) = 6.32 s; the envelope samples every 0.1 s
    t_stop = math.ceil(math.sqrt(40.0) / 0.1) * 0.1
    s = r.summary()
    assert s["end_time"] == pytest.approx(t_stop, abs=1e-9)
    away = s["runaway"]
    assert away["cause"] == "height"
    assert away["height"] == pytest.approx(10.0 + t_stop**2 / 2, rel=1e-12)
    assert away["vz"] == pytest.approx(t_stop, rel=1e-12)
    assert away["z_start"] == 10.0 and away["height_limit"] == 30.0
    assert "left its envelope" in away["message"] and s["final_height"] == pytest.approx(away["height"])


def test_a_hovering_plant_and_a_lower_limit_factor():
    r = Master(_system(ThrustPlant(excess=0.0))).run(50.0)
    assert r.stop_reason == "end_time" and "runaway" not in r.summary()
    # the same climb against a tighter envelope stops earlier: z > 1 z0 + 2.5 m after t = sqrt(5) s
    r = Master(_system(ThrustPlant(excess=1.0), height_factor=1.0, height_margin=2.5)).run(50.0)
    assert r.stop_reason == "runaway" and r.summary()["end_time"] == pytest.approx(2.3)


def test_a_negative_gain_stops_the_run_before_the_plant_takes_a_step_with_it():
    plant = ThrustPlant(excess=0.0)
    r = Master(_system(plant, gain=GainSource("gain", 0.1, t_switch=1.0))).run(10.0)
    s = r.summary()
    assert r.stop_reason == "runaway" and s["runaway"]["cause"] == "gain_sign"
    assert s["end_time"] == pytest.approx(1.0) and s["runaway"]["gain"] == -1.0
    assert max(t + h for t, h in plant.steps) == pytest.approx(1.0)  # no step after the flip
    # off: the negative gain alone does not stop (the plant hovers: nothing else leaves the envelope)
    r = Master(_system(ThrustPlant(excess=0.0), gain=GainSource("gain", 0.1, 1.0), negative_gain=False)).run(5.0)
    assert r.stop_reason == "end_time"


def test_a_gain_stuck_at_zero_stops_only_while_the_vehicle_drifts():
    drifting = ThrustPlant(vz0=1.0, excess=0.0)  # coasts at 1 m/s
    gain = GainSource("gain", 0.1, t_switch=2.0, after=0.0)
    r = Master(_system(drifting, gain=gain, gain_time=1.0, drift_speed=0.5)).run(10.0)
    s = r.summary()
    assert r.stop_reason == "runaway" and s["runaway"]["cause"] == "gain"
    assert s["end_time"] == pytest.approx(3.0) and s["runaway"]["gain_low_since"] == pytest.approx(2.0)
    still = ThrustPlant(vz0=0.0, excess=0.0)
    r = Master(_system(still, gain=GainSource("gain", 0.1, 2.0, after=0.0))).run(10.0)
    assert r.stop_reason == "end_time"


def test_envelope_keys_are_checked_and_named():
    with pytest.raises(ScenarioError, match=r"--set envelope\.height_factor: got 0\.5, expected a number >= 1"):
        sc.load(PAPER / "variants" / "hover_adaptive_hold.toml", ["envelope.height_factor=0.5"])
    with pytest.raises(ScenarioError, match=r"--set envelope\.unknown_key: unknown key"):
        sc.load(PAPER / "variants" / "hover_adaptive_hold.toml", ["envelope.unknown_key=1.0"])


def test_a_normal_hover_is_the_same_run_with_and_without_the_envelope():
    on = sc.run(sc.load(PAPER / "variants" / "hover_adaptive_hold.toml", ["plant.parameters.z0=10.0"]))
    off = sc.run(
        sc.load(PAPER / "variants" / "hover_adaptive_hold.toml", ["plant.parameters.z0=10.0", "envelope.enabled=false"])
    )
    assert on.stop_reason == off.stop_reason == "converged"
    assert on.columns() == off.columns()
    for name in on.columns():
        np.testing.assert_array_equal(on[name], off[name], err_msg=name)


def test_the_paper_hover_from_45_m_stops_at_the_flipped_gain_instead_of_flying_on():
    ov = ["plant.parameters.z0=45.0", "plant.parameters.wind_mean=0.0"]
    s = sc.run(sc.load(PAPER / "variants" / "hover_adaptive_hold.toml", ov)).summary()
    assert s["stop_reason"] == "runaway" and s["runaway"]["cause"] == "gain_sign"
    assert s["runaway"]["gain"] < 0 < s["final_height"] <= 3 * 45.0 + 10.0
    # the gain used K'(1 + P e) turns negative exactly when e_cov < -1/P: cov > cov_ref + 1/P
    assert s["final_cov"] > 0.05 + 1 / 0.15
    free = sc.run(sc.load(PAPER / "variants" / "hover_adaptive_hold.toml", [*ov, "envelope.enabled=false"])).summary()
    assert free["stop_reason"] == "end_time" and free["final_height"] > 3 * 45.0 + 10.0
    # the onboard clip |e_cov| <= cov_ref keeps K'(1 + P e) >= (1 - P cov_ref) K' > 0: it converges
    clip = sc.run(sc.load(PAPER / "variants" / "hover_adaptive_hold.toml", [*ov, "adaptive.error_clip=0.05"])).summary()
    assert clip["stop_reason"] == "converged" and clip["final_gain"] > 0


def test_the_sweep_row_carries_the_runaway_message():
    from pyco.sweep import _row

    row = _row({}, {"stop_reason": "runaway", "runaway": {"cause": "height", "message": "the height z = 51 m left"}})
    assert row["stop_reason"] == "runaway" and row["runaway"] == "the height z = 51 m left"


# --------------------------------------------------------------------------- mechanisms
@pytest.mark.parametrize("mean, half", [(9.81, 5.0), (9.81, 9.81), (9.81, 12.0), (9.81, 24.0), (1.0, 50.0)])
def test_the_clip_describing_function_is_the_first_harmonic_of_a_clipped_sine(mean, half):
    from pyco.reproduce.mechanisms import clip_gain

    w = np.linspace(0.0, 2 * np.pi, 200001)[:-1]
    y = np.maximum(mean + half * np.sin(w), 0.0)
    first = 2 * np.mean(y * np.sin(w)) / half  # in-phase first harmonic over the input amplitude
    assert clip_gain(mean, half) == pytest.approx(first, abs=1e-6)


def test_a_p_loop_under_a_steady_extra_force_holds_theta_star_plus_force_over_m_k():
    from pyco.reproduce.mechanisms import p_loop_offset

    # gusts, efficiency and the paper's drag in a -3 m/s wind: a mean extra force downward (the
    # drag of the downward wind outweighs the efficiency's gain); K = 30 descends faster than c^2
    # and detects; the measured mean theta is the run's own
    m = p_loop_offset(
        PAPER / "variants" / "detection_gusts_b005.toml",
        ["controller.gain=30.0", "plant.parameters.wind_mean=-3.0"],
        window=(5.0, 60.0),
    )
    assert m["extra_force"] < 0
    assert m["measured_theta"] == pytest.approx(m["predicted_theta"], abs=2e-3)
    assert m["predicted_theta"] < 0 and m["stop_reason"] == "detector"


# --------------------------------------------------------------------------- the report
def test_comparisons_are_counted_like_with_like_and_directions_by_their_direction():
    from pyco.reproduce.compare import compare, describe, tally

    rows = [
        compare("slope", 0.105, 0.1),  # paper: within 10 %
        compare("intercept", 5.0, -0.2, "m", relative=False),  # near-0 reference: counted in metres, 5.2 m off
        compare("law", 66.0, 66.7, what="analytic"),
        compare("against the analysis", 0.07, 0.105, what="analysis"),  # -33 %
        compare("PI spread", 0.02, 0.2, what="P controller", claim="smaller"),  # -90 %, but smaller: holds
        compare("PI spread 2", 0.3, 0.2, what="P controller", claim="smaller"),  # larger: does not hold
    ]
    t = tally(rows)
    assert t == {"paper setup": (1, 2), "analytic": (1, 1), "own analysis": (0, 1), "direction": (1, 2)}
    assert "as the paper claims" in describe(rows[4]) and "not below" in describe(rows[5])
    with pytest.raises(ValueError, match="claim"):
        compare("x", 1.0, 2.0, claim="less")


def _record(rows, comparisons=()):
    return {
        "title": "t",
        "section": "s",
        "comparisons": list(comparisons),
        "findings": [],
        "failed": [],
        "settings": {},
        "seconds": 0.0,
        "_data": {"rows": rows, "x": "converged_gain", "y": "converged_height", "xlabel": "K", "ylabel": "z"},
    }


def test_a_figure_without_points_is_not_drawn_and_the_report_says_why(tmp_path):
    from pyco.reproduce.compare import compare
    from pyco.reproduce.figures import draw
    from pyco.reproduce.report import write_report

    empty = _record([{"converged_gain": None, "converged_height": None}])
    empty["figures"] = draw(tmp_path, "empty", empty)
    assert empty["figures"] == [] and not (tmp_path / "empty.png").exists()
    assert "no run gave a point" in empty["no_figure"]
    full = _record(
        [{"converged_gain": 100.0, "converged_height": 10.0}, {"converged_gain": 200.0, "converged_height": 20.0}]
    )
    full["figures"] = draw(tmp_path, "full", full)
    assert full["figures"] == ["full.png"] and (tmp_path / "full.png").stat().st_size > 1000
    assert "no_figure" not in full
    empty["comparisons"] = [compare("PI spread", 0.02, 0.2, what="P controller", claim="smaller")]
    write_report(tmp_path, {"empty": empty, "full": full}, False, 1.0)
    text = (tmp_path / "report.md").read_text()
    assert "*No figure: no run gave a point" in text and "![empty]" not in text and "![full](full.png)" in text
    # the summary table: the direction row is counted under "direction", as holding
    lines = text.splitlines()
    at = next(k for k, line in enumerate(lines) if line.startswith("| experiment | comparisons |"))
    header = lines[at]
    row = next(line for line in lines[at:] if line.startswith("| empty |"))
    cells = dict(zip(header.split("|"), row.split("|"), strict=True))
    assert cells[" direction "] == " 1 of 1 " and " paper " not in cells  # no paper row: no paper column


def test_a_sweep_with_runaways_resumes_them_as_finished(tmp_path):
    """A run stopped as runaway is a finished point: a resume takes it, never runs it again.

    (Its summary holds the runaway entry as an object, as it holds an error; the resume once
    read that as a damaged summary and reran the point at every resume.)"""
    from pyco.sweep import run_sweep

    scn = tmp_path / "s.toml"
    scn.write_text(
        '[run]\nend_time = 300.0\nseed = 1\n[plant]\nfmu = "VerticalQuadrotor"\n'
        "parameters = {z0 = 6.0, vz0 = 0.0}\n[observer]\nperiod = 0.03\ndelay = 0.15\n"
        "[controller]\ngain = 5.0\ntheta_ref = 0.0\n[covariance]\n"
        '[sweep]\n"plant.parameters.wind_mean" = [0.0, 1.0]\n'
    )
    first = run_sweep(scn, tmp_path / "out", jobs=1)
    reasons = sorted(r["stop_reason"] for r in first["rows"])
    assert "runaway" in reasons, reasons  # the updraft lifts the P loop out of its envelope
    warnings: list = []
    again = run_sweep(scn, tmp_path / "out", jobs=1, warn=warnings.append)
    assert again["skipped"] == 2 and not warnings, (again["skipped"], warnings)
