"""Convergence of the hover means it: the covariance holds its set point for the hold time with the gain
settled and the robot hovering -- never a sample where the covariance crosses its set point inside a
growing oscillation (see pyco/components/supervisor.py)."""

from __future__ import annotations

import numpy as np
import pytest

from pyco import scenario as sc
from pyco.components.supervisor import Supervisor
from pyco.paths import scenario_dir

T = 0.03
#: pyco's hover variant (the paper's own hover stops at the first instant, hold_time = 0)
VARIANT = scenario_dir() / "paper" / "variants" / "hover_adaptive_hold.toml"
HOVERS = ("hover_adaptive.toml", "camera_hover_adaptive.toml", "paper/variants/hover_adaptive_hold.toml")


def _hover(**kw):
    s = Supervisor("s", T, hover_cov_ref=0.05, epsilon=0.005, landing=False, **kw)
    s.reset()
    return s


def _feed(s, covs, gains, thetas=None):
    thetas = np.zeros(len(covs)) if thetas is None else thetas
    for n, (c, g, th) in enumerate(zip(covs, gains, thetas, strict=True)):
        s.step(n * T, (c, g, th, 10.0, 0.0))
        if s.stop_request:
            return n
    return None


def test_a_covariance_growing_through_its_set_point_is_not_converged():
    n = 400
    covs = np.linspace(0.0, 0.2, n)  # an oscillation that grows: the covariance crosses 0.05
    gains = np.full(n, 100.0)
    assert _feed(_hover(), covs, gains) is not None  # the instantaneous criterion stops in the crossing
    assert _feed(_hover(hold_time=1.32, gain_tolerance=0.05, theta_tolerance=0.02), covs, gains) is None


def test_a_noisy_covariance_holding_its_set_point_converges_only_with_the_gain_settled():
    rng = np.random.default_rng(0)
    n = 2000
    covs = 0.05 + 0.03 * rng.standard_normal(n)  # the per-sample scatter of the window covariance on the edge
    kw = dict(hold_time=1.32, gain_tolerance=0.05, theta_tolerance=0.02)
    assert _feed(_hover(**kw), covs, np.full(n, 100.0)) is not None
    assert _feed(_hover(**kw), covs, 100.0 * 1.01 ** np.arange(n)) is None  # the gain still moving
    assert _feed(_hover(**kw), covs, np.full(n, 100.0), np.full(n, 0.05)) is None  # the robot climbing


@pytest.mark.parametrize("name", HOVERS)
def test_shipped_hovers_hold_for_two_oscillation_periods(name):
    scn = sc.load(scenario_dir() / name)
    su = scn.supervisor
    # the loop's oscillation period on the edge: four times the delay plus half a sample (and the filter)
    delay = scn.observer.delay + 0.5 * scn.observer.period + (scn.observer.filter_tau or 0.0)
    assert su.hold_time == pytest.approx(2 * 4 * delay, rel=0.2)
    assert su.gain_tolerance < 0.2 and su.theta_tolerance < 0.1


def test_a_hover_far_above_the_edge_is_not_called_converged():
    # K = 300 at 10 m is about three times the edge gain (about 9.5 z): the oscillation grows
    # at once, the robot climbs, and the covariance crosses its set point on the way
    # (the envelope off: with it, the run stops as runaway once the gain it uses turns negative)
    over = ["plant.parameters.z0=10.0", "controller.gain=300.0", "envelope.enabled=false"]
    old = sc.run(sc.load(VARIANT, over + ["supervisor.hold_time=0.0"]))
    assert old.stop_reason == "converged" and old.summary()["converged_height"] > 20.0  # the old criterion
    res = sc.run(sc.load(VARIANT, over))
    s = res.summary()
    assert res.stop_reason != "converged" and s["converged"] is False
    assert {"cov_error", "gain", "time"} <= set(s["not_converged"])
    guarded = sc.run(sc.load(VARIANT, over[:2])).summary()
    assert guarded["stop_reason"] == "runaway" and guarded["runaway"]["gain"] < 0


def test_a_converged_hover_is_a_hover():
    res = sc.run(sc.load(VARIANT, ["plant.parameters.z0=5.0"]))
    s = res.summary()
    assert res.stop_reason == "converged" and s["converged"] is True
    hold = int(round(res.settings["hold_time"] / T))
    # the covariance averaged over the hold is at its set point (within epsilon; 1.5 epsilon allows for the
    # recorder's sample alignment with the supervisor's window)
    assert abs(np.mean(res["cov_error"][-hold:])) < 1.5 * 0.005
    assert abs(s["converged_height"] - 5.0) < 0.5
    # hovering: the edge oscillation has no drift and a small amplitude (paper: about 0.1 m at 5 m)
    assert abs(np.mean(res["vz"][-hold:])) < 0.1
    assert np.ptp(res["z"][-hold:]) < 0.5


def test_the_camera_hover_from_6_m_converges_only_while_hovering():
    # the old issue's case: the instantaneous criterion stopped "converged" at 7.6 m with vz = +6.4 m/s.
    # Converged must mean a hover at the edge: no drift over the hold and an oscillation about one height.
    # (Not a bound on |vz| itself: at cov_ref = 0.05 this loop's edge oscillation, with K about 3.3 z
    # against 10 z for the ideal 0.03 s loop, has the larger theta amplitude that gives the same
    # K theta^2; the ideal hover from 5 m oscillates at 0.6 m/s too.)
    res = sc.run(sc.load(scenario_dir() / "camera_hover_adaptive.toml", ["plant.parameters.z0=6.0"]))
    s = res.summary()
    if s["converged"]:
        hold = res.time > res.time[-1] - res.settings["hold_time"]
        assert abs(np.mean(res["vz"][hold])) < 0.1
        assert np.ptp(res["z"][hold]) < 0.2 * s["converged_height"]
        assert abs(s["converged_height"] - 6.0) < 0.25 * 6.0
    else:
        assert res.stop_reason != "converged" and "not_converged" in s
