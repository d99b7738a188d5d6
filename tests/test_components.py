"""Each discrete component on its own, against references computed here."""

import math

import numpy as np
import pytest
from conftest import fire
from numpy.testing import assert_allclose

from pyco.components.adaptive import AdaptiveGain
from pyco.components.controller import DivergenceController
from pyco.components.covariance import CovarianceMonitor
from pyco.components.detector import OscillationDetector
from pyco.components.estimators import GainHeightEstimator, ThrustHeightEstimator
from pyco.components.filters import LowPassFilter
from pyco.components.observer import IdealObserver
from pyco.components.supervisor import Supervisor


def test_ideal_observer_is_v_over_z_without_noise():
    obs = IdealObserver("o", 0.03, planar=True)
    tz, tx, stamp = obs.step(1.5, [4.0, -2.0, 1.0])
    assert (tz, tx, stamp) == (-0.5, 0.25, 1.5)


def test_ideal_observer_noise_is_seeded_gaussian():
    def draw(seed):
        obs = IdealObserver("o", 0.03, noise_std=0.02, seed=seed)
        return np.array([obs.step(k * 0.03, [2.0, 0.0])[0] for k in range(20000)])

    a, b, c = draw(7), draw(7), draw(8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert abs(a.mean()) < 4 * 0.02 / math.sqrt(len(a))
    assert_allclose(a.std(), 0.02, rtol=0.03)
    # independent samples: lag-1 autocorrelation about 0
    assert abs(np.corrcoef(a[:-1], a[1:])[0, 1]) < 0.03


def test_low_pass_step_response_is_exact_first_order_lag():
    tau, T = 0.2, 0.01
    f = LowPassFilter("f", T, tau=tau)
    f.step(0.0, [0.0])
    y = [f.step(k * T, [1.0])[0] for k in range(1, 200)]
    t = np.arange(1, 200) * T
    # a unit step applied at t = T, sampled: y(t_k) = 1 - exp(-(t_k - T + T)/tau) at the ZOH instants
    assert_allclose(y, 1 - np.exp(-(t - T + T) / tau), rtol=0, atol=1e-12)


def test_low_pass_rejects_negative_tau():
    with pytest.raises(ValueError, match="tau"):
        LowPassFilter("f", 0.01, tau=-1)


def test_p_controller_efference_copy():
    c = DivergenceController("c", 0.03, gain=20.0, theta_ref=-0.2, mass=1.5, g=9.81)
    u, thrust, e, stamp = fire(c, 0.3, theta=-0.1)
    assert_allclose(e, -0.1)
    assert_allclose(u, 20.0 * -0.1)
    assert_allclose(thrust, 1.5 * (9.81 - 2.0))
    assert stamp == 0.3


def test_pi_controller_integrates_constant_error_linearly():
    T, K, I = 0.05, 2.0, 0.5
    c = DivergenceController("c", T, kind="PI", gain=K, integral_gain=I, theta_ref=0.1, mass=1.0, g=0.0)
    us = [fire(c, k * T, theta=0.0)[0] for k in range(100)]
    k = np.arange(1, 101)
    assert_allclose(us, K * 0.1 + I * 0.1 * T * k, rtol=1e-12)


def test_controller_saturation_and_anti_windup():
    c = DivergenceController(
        "c",
        0.1,
        kind="PI",
        gain=100.0,
        integral_gain=10.0,
        theta_ref=1.0,
        mass=1.0,
        g=9.81,
        thrust_max=12.0,
        thrust_min=0.0,
    )
    for k in range(50):
        _, thrust, _, _ = fire(c, 0.1 * k, theta=0.0)
        assert thrust == 12.0
    # the integral did not wind up while saturated: the first unsaturated output is K e + I T e
    _, thrust, _, _ = fire(c, 5.0, theta=1.0 - 1e-3)
    assert_allclose(thrust, 9.81 + 100 * 1e-3 + 10 * 0.1 * 1e-3, rtol=1e-12)


def test_horizontal_controller_has_no_gravity():
    c = DivergenceController("c", 0.03, gain=3.0, theta_ref=0.0, mass=2.0, axis="x")
    assert fire(c, 0.0, theta=0.5)[1] == pytest.approx(2.0 * 3.0 * -0.5)


@pytest.mark.parametrize("bad, match", [({"kind": "PID"}, "kind"), ({"mass": 0}, "mass"), ({"axis": "y"}, "axis")])
def test_controller_rejects_bad_options(bad, match):
    with pytest.raises(ValueError, match=match):
        DivergenceController("c", 0.03, gain=5.0, **bad)


def _feed_cov(mon, thrusts, thetas, stamps, thrust_lag, theta_lag, T):
    """Drive a monitor like the master does: thrust through a one-period delay,
    theta (and its capture stamp) through ``theta_lag`` periods of delay."""
    out = []
    n = len(thrusts)
    for k in range(n):
        kt = max(k - thrust_lag, 0)
        km = max(k - theta_lag, 0)
        u = [thrusts[kt], stamps[kt], thetas[km], stamps[km] if mon.method == "aligned" else 0.0]
        out.append(mon.step(stamps[k], u)[0])
    return np.array(out)


@pytest.mark.parametrize("offset", [0, 1, 3])
def test_covariance_aligned_pairs_thrust_with_theta_captured_offset_periods_later(offset):
    rng = np.random.default_rng(0)
    T, n, d, N = 0.03, 200, 5, 20
    stamps = np.arange(n) * T
    thrust = rng.normal(10, 1, n)
    theta = rng.normal(0, 0.1, n)
    mon = CovarianceMonitor("c", T, window=N, method="aligned", pairing_offset=offset)
    cov = _feed_cov(mon, thrust, theta, stamps, 1, d, T)
    # at step k the newest measurement is theta of k - d; it pairs with the thrust of k - d - offset
    first = d + N - 1 + offset
    for k in range(first, n):
        j = np.arange(k - d - N + 1, k - d + 1)
        assert_allclose(cov[k], np.cov(thrust[j - offset], theta[j])[0, 1], rtol=1e-10)
    assert np.all(cov[:first] == 0.0)


def test_covariance_current_pairs_thrust_with_the_measurement_it_used():
    rng = np.random.default_rng(1)
    T, n, d, N = 0.03, 150, 5, 20
    stamps = np.arange(n) * T
    theta = rng.normal(0, 0.1, n)
    seen = np.concatenate([np.full(d, theta[0]), theta[:-d]])  # what the controller sees
    K = 20.0
    thrust = 9.81 + K * (0.0 - seen)  # a P controller on the delayed measurement
    mon = CovarianceMonitor("c", T, window=N, method="current")
    cov = _feed_cov(mon, thrust, theta, stamps, 1, d, T)
    # -K var(theta): never positive
    for k in range(N + 1, n):
        idx = np.arange(k - N, k)
        assert_allclose(cov[k], -K * np.var(seen[idx], ddof=1), rtol=1e-9)
    assert np.all(cov <= 1e-12)


def test_covariance_theta_past():
    rng = np.random.default_rng(2)
    x = rng.normal(size=100)
    mon = CovarianceMonitor("c", 0.03, window=10, method="theta_past", lag=3)
    cov = [fire(mon, 0.03 * k, theta=x[k])[0] for k in range(100)]
    k = 60
    assert_allclose(cov[k], np.cov(x[k - 12 : k - 2], x[k - 9 : k + 1])[0, 1], rtol=1e-12)


def test_covariance_rejects_unknown_method():
    with pytest.raises(ValueError, match="method"):
        CovarianceMonitor("c", 0.03, method="fft")


def test_detector_needs_both_thresholds_and_records_height_and_gain():
    det = OscillationDetector("d", 0.03, cov_threshold=0.01, theta_threshold=0.01)
    assert det.step(0.0, [0.02, 0.0, 5.0, 20.0]) == (0.0,)
    assert det.step(0.03, [0.0, 0.02, 4.0, 20.0]) == (0.0,)
    assert det.stop_request is None
    assert det.step(0.06, [0.02, 0.02, 0.7, 20.0]) == (1.0,)
    assert det.stop_request == "detector"
    assert det.events == [(0.06, "detection", {"height": 0.7, "gain": 20.0, "cov": 0.02, "theta": 0.02})]


def test_adaptive_gain_follows_the_papers_law():
    P, I, ref, K0 = 0.15, 0.005, 0.05, 50.0
    ag = AdaptiveGain("a", 0.03, gain0=K0, p=P, i=I, cov_ref=ref)
    covs = np.linspace(0.0, 0.1, 40)
    Kp = K0
    for c in covs:
        e = ref - c
        gain, state, err = fire(ag, 0.0, cov=c)
        assert_allclose([gain, state, err], [Kp + P * Kp * e, Kp, e], rtol=1e-13)
        Kp = Kp + I * Kp * e


def test_adaptive_gain_takes_its_i_from_an_input():
    ag = AdaptiveGain("a", 0.03, gain0=10.0, p=0.0, i=0.5, cov_ref=0.05)
    assert ag.inputs[:3] == ("cov", "cov_ref", "i") and ag.input_defaults["cov_ref"] == 0.05
    assert ag.input_defaults["i"] == 0.5
    fire(ag, 0.0, cov=0.0, i=0.1)
    assert fire(ag, 0.03, cov=0.0, i=0.1)[1] == pytest.approx(10.0 * (1 + 0.1 * 0.05))


def test_adaptive_gain_error_max_counts_negative_covariance_as_zero():
    ag = AdaptiveGain("a", 0.03, gain0=10.0, p=1.0, i=0.0, cov_ref=0.05, error_max=0.05)
    assert fire(ag, 0.0, cov=-3.0)[0] == pytest.approx(10.0 * (1 + 0.05))
    assert fire(ag, 0.0, cov=0.5)[0] == pytest.approx(10.0 * (1 - 0.45))


def test_adaptive_gain_error_clip():
    ag = AdaptiveGain("a", 0.03, gain0=10.0, p=1.0, i=0.0, cov_ref=0.05, error_clip=0.05)
    assert fire(ag, 0.0, cov=1.0)[0] == pytest.approx(10.0 * (1 - 0.05))


def test_supervisor_hover_landing_final():
    s = Supervisor(
        "s",
        0.1,
        hover_cov_ref=0.05,
        epsilon=0.005,
        landing_theta_ref=-0.05,
        landing_cov_ref=0.04,
        ramp_time=1.0,
        gain_min=2.0,
        hover_i=0.02,
        landing_i=0.1,
    )
    assert fire(s, 0.0, cov=0.0, gain=50.0, z=10.0) == (0.0, 0.05, 0.0, 0.02, 1.0)
    # enters the landing at this sample; the set point ramps from 0
    assert fire(s, 0.1, cov=0.052, gain=60.0, z=10.0) == (0.0, 0.04, 1.0, 0.1, 1.0)
    assert s.events[0][1] == "phase" and s.events[0][2]["phase"] == "landing"
    ref, cov_ref, phase, i, adapt = fire(s, 0.6, cov=0.04, gain=55.0, z=9.0)
    assert_allclose(ref, -0.05 * 0.5)  # half-way through the ramp
    assert (cov_ref, phase) == (0.04, 1.0)
    assert fire(s, 1.5, cov=0.04, gain=40.0, z=8.0)[0] == -0.05
    fire(s, 2.0, cov=0.04, gain=1.9, z=0.3)
    assert s.stop_request == "final_landing"
    assert s.events[-1][2] == {"phase": "final_landing", "height": 0.3, "gain": 1.9}


def test_supervisor_hover_only_converges():
    s = Supervisor("s", 0.1, hover_cov_ref=0.05, epsilon=0.005, landing=False)
    fire(s, 0.0, cov=0.03, gain=50.0, z=10.0)
    assert s.stop_request is None
    fire(s, 0.1, cov=0.047, gain=70.0, z=10.0)
    assert s.stop_request == "converged"
    assert s.events == [(0.1, "converged", {"height": 10.0, "gain": 70.0, "cov": 0.047})]


def test_thrust_estimator_is_exact_in_a_perfect_constant_divergence_landing():
    # z(t) = z0 exp(-c2 t) -> a = c2^2 z: the thrust of a perfect landing in vacuum
    m, g, c2, z0 = 1.3, 9.81, 0.2, 10.0
    est = ThrustHeightEstimator("e", 0.03, mass=m, g=g)
    for t in np.linspace(0, 10, 11):
        z = z0 * math.exp(-c2 * t)
        thrust = m * (g + c2**2 * z)
        zhat, valid = est.step(t, [thrust, -c2])
        assert valid == 1.0
        assert_allclose(zhat, z, rtol=1e-12)
    assert est.step(11.0, [m * g, 0.0]) == (zhat, 0.0)  # hover: held


def test_gain_estimator():
    assert GainHeightEstimator("e", 0.03, a=0.1, b=0.1).step(0.0, [50.0]) == (pytest.approx(5.1),)
