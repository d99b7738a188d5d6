"""Critical gain of the velocity-commanded, delayed, sampled loop (pyco.analysis.velocity).

References written here: closed forms in limiting cases (ideal tracking: K* = z for
every delay; the paper's thrust loop: K* = 2z/T; the textbook pure-delay loops),
characteristic polynomials solved with numpy.roots, and time-domain runs of the
master with the VelocityQuadrotor FMU, whose measured growth rates are compared
with the predicted spectral radius.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from pyco.analysis.velocity import (
    continuous_critical_gain,
    critical_gain,
    lag_samples,
    linearize_fmu,
    plant_matrices,
    spectral_radius,
)
from pyco.components.filters import LowPassFilter
from pyco.components.observer import IdealObserver
from pyco.components.velocity import VelocityController
from pyco.export import default_fmu_path
from pyco.fmu import FmuPlant
from pyco.master import Connection, Master, System

T = 1 / 15  # the robot's image rate
TAU = 0.3


def polynomial_critical_gain(z, n, a, alpha=1.0):
    """K at which a root of w^(n-1) (w - a)(w - (1 - alpha)) + (K/z)(1 - a) alpha reaches
    |w| = 1 (n >= 1), or of w^n (w - a) + (K/z)(1 - a) without a filter."""

    def radius(k):
        if alpha == 1.0:
            p = np.polymul(np.r_[1.0, np.zeros(n)], [1.0, -a])
            p[-1] += k / z * (1 - a)
        else:
            p = np.polymul(np.polymul(np.r_[1.0, np.zeros(n - 1)], [1.0, -a]), [1.0, -(1 - alpha)])
            p[-1] += k / z * (1 - a) * alpha
        return np.max(np.abs(np.roots(p))) - 1.0

    k = 1e-3 * z
    while radius(k * 1.01) < 0:
        k *= 1.01
    return brentq(radius, k, k * 1.01, xtol=1e-14, rtol=1e-13)


# --------------------------------------------------------------------------- closed forms
@pytest.mark.parametrize("delay", [0.0, T, 1.0, 1.5])
@pytest.mark.parametrize("z", [0.7, 3.5])
def test_ideal_tracking_is_critical_at_k_equal_z_for_every_delay(delay, z):
    """tau = 0: v[k+1] = -(K/z) v[k-n], roots of w^(n+1) = -K/z: K* = z."""
    assert critical_gain(z, period=T, delay=delay, tau=0.0).gain == pytest.approx(z, rel=1e-9)


@pytest.mark.parametrize("period", [0.03, 1 / 15])
@pytest.mark.parametrize("z, vz", [(1.0, 0.0), (7.5, 0.0), (4.0, -0.5)])
def test_thrust_loop_without_delay_is_the_papers_2z_over_T(period, z, vz):
    k = critical_gain(z, period=period, vz=vz, command="acceleration")
    assert k.gain == pytest.approx(2 * z / period, rel=1e-9)
    assert k.frequency == pytest.approx(math.pi / period, rel=1e-9)  # the pole leaves at w = -1


@pytest.mark.parametrize("delay", [1.0, 1.25, 1.5])
@pytest.mark.parametrize("tau", [0.1, 0.3, 0.6])
def test_first_order_loop_matches_its_characteristic_polynomial(delay, tau):
    z = 2.0
    n = math.ceil(delay / T - 1e-9)
    expected = polynomial_critical_gain(z, n, math.exp(-T / tau))
    assert critical_gain(z, period=T, delay=delay, tau=tau).gain == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("filter_tau", [0.1, 0.4])
def test_filtered_loop_matches_its_characteristic_polynomial(filter_tau):
    z, delay = 3.0, 1.2
    n = math.ceil(delay / T - 1e-9)
    expected = polynomial_critical_gain(z, n, math.exp(-T / TAU), 1 - math.exp(-T / filter_tau))
    got = critical_gain(z, period=T, delay=delay, tau=TAU, filter_tau=filter_tau).gain
    assert got == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("delay", [1.0, 1.5])
@pytest.mark.parametrize("tau", [0.0, 0.3])
def test_fast_sampling_tends_to_the_continuous_velocity_loop(delay, tau):
    """L(s) = (K/z) e^{-sd}/(1 + s tau): critical where omega d + atan(omega tau) = pi,
    K* = z sqrt(1 + (omega tau)^2) (for tau = 0: K* = z)."""
    z, period = 2.0, delay / 100

    def continuous(d):
        w = brentq(lambda w: w * d + math.atan(w * tau) - math.pi, 1e-9, math.pi / d)
        return z * math.hypot(1, w * tau), w

    expected, w = continuous(delay)
    got = critical_gain(z, period=period, delay=delay, tau=tau)
    assert got.gain == pytest.approx(expected, rel=3e-3)
    # the hold adds about half a period of delay: closer still with d + T/2
    assert got.gain == pytest.approx(continuous(delay + period / 2)[0], rel=1e-4)
    assert continuous_critical_gain(z, delay, tau=tau)[0] == pytest.approx(expected, rel=1e-12)
    if tau > 0:  # (with tau = 0 all n + 1 roots cross together; no single frequency)
        assert got.frequency == pytest.approx(w, rel=1e-2)


@pytest.mark.parametrize("delay", [0.15, 1.0])
def test_fast_sampling_tends_to_the_textbook_delayed_integrator(delay):
    """dv/dt = -(K/z) v(t - d) is stable iff K d / z < pi/2."""
    z, period = 5.0, delay / 100
    got = critical_gain(z, period=period, delay=delay, command="acceleration")
    assert got.gain * delay / z == pytest.approx(math.pi / 2, rel=6e-3)
    assert got.gain * (delay + period / 2) / z == pytest.approx(math.pi / 2, rel=1e-4)
    assert continuous_critical_gain(z, delay, command="acceleration")[0] * delay / z == pytest.approx(
        math.pi / 2, rel=1e-12
    )


def test_critical_gain_is_proportional_to_height_in_hover_and_descent():
    ratios = [critical_gain(z, period=T, delay=1.25, tau=TAU, filter_tau=0.2).gain / z for z in (0.5, 2.0, 9.0)]
    np.testing.assert_allclose(ratios, ratios[0], rtol=1e-9)
    # a constant-divergence descent v0 = theta* z (no drag): C scales with 1/z as well
    ratios = [critical_gain(z, period=T, delay=1.25, tau=TAU, vz=-0.1 * z).gain / z for z in (0.5, 2.0, 9.0)]
    np.testing.assert_allclose(ratios, ratios[0], rtol=1e-9)


def test_lag_follows_the_masters_release_timing():
    assert [lag_samples(d, T) for d in (0.0, T, 1.0, 1.25, 1.5)] == [0, 1, 15, 19, 23]


def test_fmu_linearization_is_the_documented_plant():
    """The FMU's Jacobian: dv'/dv = -1/tau - rho C_D A |v_air| / m, dv'/dv_cmd = 1/tau; trim
    v_cmd = v0 - tau f_D(v0)/m in still air."""
    m, k = 0.42, 1.204 * 0.25 * 0.25
    A, B, trim = linearize_fmu(3.0, -0.3)
    Aa, Ba = plant_matrices(tau=TAU, drag_pole=k * 0.3 / m)
    np.testing.assert_allclose(A, Aa, atol=1e-6)
    np.testing.assert_allclose(B, Ba, atol=1e-6)
    assert trim == pytest.approx(-0.3 - TAU * 0.5 * k * 0.3**2 / m, abs=1e-10)
    loop = dict(period=T, delay=1.0, vz=-0.3)
    assert critical_gain(3.0, plant=(A, B), **loop).gain == pytest.approx(
        critical_gain(3.0, tau=TAU, drag_pole=k * 0.3 / m, **loop).gain, rel=1e-6
    )


def test_errors_are_named():
    with pytest.raises(ValueError, match="command must be one of"):
        critical_gain(1.0, period=T, command="thrust")
    with pytest.raises(ValueError, match="z must be > 0"):
        critical_gain(0.0, period=T)
    with pytest.raises(ValueError, match="vz_cmd_max"):
        VelocityController("c", T, gain=1.0, vz_cmd_max=-1.0)


# --------------------------------------------------------------------------- time domain
def run_fixed_gain(z0, gain, *, delay=1.0, filter_tau=0.0, end=80.0):
    """Master + VelocityQuadrotor FMU + ideal observer (+ filter) + velocity controller;
    the saturation is lifted so that the loop is linear."""
    plant = FmuPlant(
        default_fmu_path("VelocityQuadrotor", 2), parameters=dict(z0=z0, vz0=0.01, tau=TAU, vz_cmd_max=100.0)
    )
    comps = [IdealObserver("observer", T), VelocityController("controller", T, gain=gain)]
    cons = [
        Connection("observer.z", "plant.z"),
        Connection("observer.vz", "plant.vz"),
        Connection("plant.vz_cmd", "controller.vz_cmd"),
    ]
    meas = "observer.theta_z"
    if filter_tau:
        comps.append(LowPassFilter("filter", T, tau=filter_tau, unit="1/s"))
        cons.append(Connection("filter.x", "observer.theta_z"))
        meas = "filter.y"
    cons.append(Connection("controller.theta", meas, delay))
    return Master(System(plant, comps, cons)).run(end)


def measured_growth_rate(result, period_s, start=20.0):
    """Slope of log(max |vz| per oscillation period) after ``start`` s (1/s)."""
    t, v = result.at_samples("plant.vz", T)
    edges = np.arange(start, t[-1] - period_s, period_s)
    env = [np.max(np.abs(v[(t >= a) & (t < a + period_s)])) for a in edges]
    return np.polyfit(edges + period_s / 2, np.log(env), 1)[0]


@pytest.mark.parametrize("z0", [2.0, 5.0])
@pytest.mark.parametrize("factor", [0.95, 1.05])
def test_oscillation_grows_just_above_and_decays_just_below_the_critical_gain(z0, factor):
    crit = critical_gain(z0, period=T, delay=1.0, tau=TAU)
    gain = factor * crit.gain
    predicted = math.log(spectral_radius(gain, z0, period=T, delay=1.0, tau=TAU)) / T
    r = run_fixed_gain(z0, gain)
    assert r.stop_reason == "end_time"
    rate = measured_growth_rate(r, crit.oscillation_period)
    assert np.sign(rate) == np.sign(factor - 1)
    assert rate == pytest.approx(predicted, rel=0.1)
    print(f"z0 = {z0} m, K = {factor} K* = {gain:.4f} m: growth {rate:+.4f} 1/s (predicted {predicted:+.4f})")


@pytest.mark.parametrize("factor", [0.95, 1.05])
def test_filtered_loop_in_the_time_domain(factor):
    z0, delay, ftau = 3.5, 1.25, 0.2
    crit = critical_gain(z0, period=T, delay=delay, tau=TAU, filter_tau=ftau)
    gain = factor * crit.gain
    predicted = math.log(spectral_radius(gain, z0, period=T, delay=delay, tau=TAU, filter_tau=ftau)) / T
    rate = measured_growth_rate(run_fixed_gain(z0, gain, delay=delay, filter_tau=ftau), crit.oscillation_period)
    assert np.sign(rate) == np.sign(factor - 1)
    assert rate == pytest.approx(predicted, rel=0.1)


def test_robot_study_runs():
    """docs/robot_study.py, the study that prints the robot-loop numbers, runs to the end."""
    import subprocess
    import sys

    from pyco.export import repo_root

    proc = subprocess.run(
        [sys.executable, str(repo_root() / "docs" / "robot_study.py")], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    for head in ("1. Critical gain", "2. The thrust-controlled loop", "3. cov(v_z', theta)", "4. Adaptive-gain hover"):
        assert head in proc.stdout
    assert "nan" not in proc.stdout
