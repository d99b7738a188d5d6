"""The robot loop beyond the linear analysis (pyco.analysis.saturation): the command saturation's
describing function, the second-order vehicle, the adaptive outer loop.

References written here: the fundamental of a saturated sine by numerical quadrature, the
continuous loop with a second-order vehicle solved by brentq, the outer loop's Nyquist value
evaluated as a complex number, and co-simulations of the VelocityQuadrotor FMU through the
scenario layer (a fixed gain beyond K*: the saturated limit cycle; the paper's adaptive hover
from 2 m with the published I and with the scenario's), and FMPy alone for the onboard loop's
optional integral gain against its transfer function.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from pyco import scenario as sc
from pyco.analysis.saturation import (
    describing_function,
    outer_loop_margin,
    sampled_critical_gain,
    saturated_edge_gain,
    vehicle_matrices,
)
from pyco.analysis.velocity import critical_gain, linearize_fmu
from pyco.reproduce.context import PAPER

T = 1 / 15
DELAY = 1.25
TAU = 0.3
V_MAX = 0.75


@pytest.mark.parametrize("u", [0.5, 1.0, 1.3, 2.0, 7.0])
def test_describing_function_is_the_fundamental_of_a_saturated_sine(u):
    # b1 = (1/pi) int_0^{2 pi} sat(u sin x) sin x dx, N = b1 / u
    b1 = quad(lambda x: max(-1.0, min(1.0, u * math.sin(x))) * math.sin(x), 0, 2 * math.pi, limit=200)[0] / math.pi
    assert describing_function(u) == pytest.approx(b1 / u, rel=1e-9)


def test_sampled_loop_with_any_vehicle_matches_the_velocity_analysis():
    """The first-order vehicle through the general construction equals pyco.analysis.velocity."""
    A, B, C = vehicle_matrices(tau=TAU)
    for z in (1.5, 4.0):
        k, w = sampled_critical_gain(z, A, B, C, period=T, lag=19)
        ref = critical_gain(z, period=T, delay=DELAY, tau=TAU)
        assert k == pytest.approx(ref.gain, rel=1e-8)
        assert w == pytest.approx(ref.frequency, rel=1e-6)
    # a thrust lag -> 0 tends to the first-order loop
    k0, _ = sampled_critical_gain(3.0, *vehicle_matrices(tau=TAU, thrust_lag=1e-4), period=T, lag=19)
    assert k0 == pytest.approx(critical_gain(3.0, period=T, delay=DELAY, tau=TAU).gain, rel=1e-3)


def test_second_order_vehicle_against_the_continuous_loop():
    """Fast sampling: L(s) = (K/z) e^{-s d} / (tau tr s^2 + tau s + 1) crosses -1 at the critical gain."""
    z, d, tr = 3.0, 1.0, 0.3
    period = d / 60

    # the vehicle's phase lag grows continuously from 0 (atan2 follows it through -90 deg)
    def lag(w):
        return w * d + math.atan2(w * TAU, 1 - TAU * tr * w**2) - math.pi

    w = brentq(lag, 1e-6, math.pi / d)
    k_cont = z * abs(1 + 1j * w * TAU - TAU * tr * w**2)
    # the hold adds half a sample of delay
    k, _ = sampled_critical_gain(z, *vehicle_matrices(tau=TAU, thrust_lag=tr), period=period, lag=60)
    w2 = brentq(lambda w: w * (d + period / 2) + math.atan2(w * TAU, 1 - TAU * tr * w**2) - math.pi, 1e-6, 3)
    assert k == pytest.approx(z * abs(1 + 1j * w2 * TAU - TAU * tr * w2**2), rel=2e-3)
    assert k == pytest.approx(k_cont, rel=2e-2)


def test_outer_loop_margin_against_its_nyquist_value():
    p, i, cov, lag, window, sig = 2.0, 0.075, 0.05, 19, 45, 0.65
    got = outer_loop_margin(p=p, i=i, cov_ref=cov, period=T, lag=lag, window=window, sigma_slope=sig)
    W = window * T

    def L(w):
        s = 1j * w
        window_average = (1 - cmath.exp(-s * W)) / (s * W)
        return (2 * sig * cov / s) * (p + i / (T * s)) * cmath.exp(-s * (lag + 1) * T) * window_average

    assert abs(L(got.frequency)) == pytest.approx(1.0, rel=1e-9)
    # phase of L + 180 deg, followed continuously from low frequency (the double integrator's -180 deg)
    ws = np.linspace(1e-4, got.frequency, 20001)
    ph = np.unwrap([cmath.phase(L(w)) for w in ws])
    ph += -math.pi - ph[0]  # at w -> 0 the phase is -180 deg
    assert got.margin == pytest.approx(math.degrees(ph[-1] + math.pi), abs=0.05)


# --------------------------------------------------------------------------- co-simulation
def _fixed_gain(z, gain, end=150.0):
    raw = {
        "run": {"end_time": end, "seed": 1},
        "plant": {"fmu": "VelocityQuadrotor", "parameters": {"z0": z, "vz0": 0.3}},
        "observer": {"kind": "ideal", "period": T, "delay": DELAY, "noise_std": 0.0},
        "controller": {"kind": "P", "gain": gain, "theta_ref": 0.0},
        "covariance": {"window": 45, "method": "aligned"},
    }
    return sc.run(sc.from_dict(raw))


def _fundamental(t, x):
    """Period (zero crossings) and amplitude of the fundamental (least squares at that period)."""
    s = np.signbit(x - x.mean())
    cr = np.flatnonzero(s[1:] != s[:-1])
    period = 2 * (t[cr[-1]] - t[cr[0]]) / (len(cr) - 1)
    w = 2 * math.pi / period
    X = np.c_[np.sin(w * t), np.cos(w * t), np.ones_like(t)]
    c = np.linalg.lstsq(X, x, rcond=None)[0]
    return period, math.hypot(c[0], c[1])


def test_saturated_limit_cycle_against_the_describing_function():
    """Beyond K* the saturated loop settles on a limit cycle whose amplitude hardly depends on K.

    The describing function neglects the harmonics of the clipped command and the height's
    own oscillation (theta = v/z with z moving by about a tenth): its amplitude and covariance
    are approximations, compared here within 20 and 25 %.
    """
    z = 4.0
    A, B, _ = linearize_fmu(z, 0.0)
    crit = critical_gain(z, period=T, delay=DELAY, plant=(A, B))
    amps = []
    for factor in (1.5, 2.5):
        r = _fixed_gain(z, factor * crit.gain)
        t, th = r["time"], r["theta_z"]
        late = t > 90
        period, amp = _fundamental(t[late], th[late])
        u = brentq(lambda u, f=factor: describing_function(u) - 1 / f, 1.0, 1e6)
        amp_df = u * V_MAX / (factor * crit.gain)
        g = -math.cos(crit.frequency * (crit.lag + 1) * T)
        assert period == pytest.approx(crit.oscillation_period, rel=0.05)  # the saturation keeps the frequency
        assert amp == pytest.approx(amp_df, rel=0.2)
        assert float(np.mean(r["cov"][late])) == pytest.approx(crit.gain * amp_df**2 * g / 2, rel=0.25)
        assert np.max(np.abs(r["vz_cmd"])) <= V_MAX + 1e-12
        amps.append(amp)
    # K from 1.5 to 2.5 K*: a linear loop would grow without bound; the limit cycle moves by < 10 %
    assert amps[1] == pytest.approx(amps[0], rel=0.1)


def test_saturated_edge_gain_limits():
    """Below the limit K = K*; the set point cannot be reached once its command exceeds 4/pi of the limit."""
    kw = dict(frequency=2.0, lag=19, period=T, v_max=V_MAX)
    low = saturated_edge_gain(1.0, critical=1.0 / 0.858, cov_ref=0.05, **kw)
    assert low.ratio < 1 and low.gain == low.critical
    far = saturated_edge_gain(20.0, critical=20.0 / 0.858, cov_ref=0.05, **kw)
    assert far.ratio > 4 / math.pi and not far.reachable
    mid = saturated_edge_gain(5.5, critical=5.5 / 0.858, cov_ref=0.05, **kw)
    # the gain's fundamental balance: N(K A / v_max) K = K*
    assert describing_function(mid.gain * mid.amplitude / V_MAX) * mid.gain == pytest.approx(mid.critical, rel=1e-9)


def test_published_i_hunts_at_2m_with_the_outer_loops_period_and_ours_converges():
    """From 2 m (below the saturation) the paper's I = 0.075 makes the gain hunt around K*; the
    linearized outer loop predicts a negative margin and the hunting period; I = 0.02 converges."""
    from pyco.reproduce.experiments.robot import outer_loop
    from pyco.reproduce.experiments.robot_hover import _hunting

    path = PAPER / "robot_hover.toml"
    ours = sc.run(sc.load(path, overrides=[(["plant", "parameters", "z0"], 2.0)]))
    assert ours.stop_reason == "converged"
    assert outer_loop(path).margin > 0
    published = sc.run(sc.load(path, overrides=[(["plant", "parameters", "z0"], 2.0), (["adaptive", "i"], 0.075)]))
    assert published.stop_reason == "end_time"
    hunt = _hunting({n: published[n] for n in ("time", "gain_state", "cov")})
    predicted = outer_loop(path, i=0.075)
    assert predicted.margin < 0
    assert hunt["period"] == pytest.approx(predicted.period, rel=0.25)
    assert hunt["gain_state"][1] / hunt["gain_state"][0] > 1.3  # a swing, not a settled gain


def test_fmu_integral_gain_gives_the_second_order_response(tmp_path):
    """VelocityQuadrotor with vz_integral_gain = k_i (FMPy, no pyco code in the loop) against the
    transfer function (s/tau + k_i)/(s^2 + s/tau + k_i) of a 0.3 m/s command step; k_i = 0 is
    the first-order response."""
    import fmpy
    from scipy import signal

    from pyco.export import default_fmu_path

    path = str(default_fmu_path("VelocityQuadrotor", 2))
    t_in = np.array([(0.0, 0.3), (10.0, 0.3)], dtype=[("time", float), ("vz_cmd", float)])
    for ki in (0.0, 4.0):
        res = fmpy.simulate_fmu(
            path,
            start_values={"vz_integral_gain": ki, "z0": 5.0, "C_D": 0.0},  # no drag: the pure loop
            input=t_in,
            output=["vz"],
            stop_time=8.0,
            output_interval=0.01,
            fmi_type="ModelExchange",
        )
        t = res["time"]
        num, den = ([1 / TAU, ki], [1, 1 / TAU, ki]) if ki else ([1.0], [TAU, 1.0])
        _, ref = signal.step((num, den), T=t)
        np.testing.assert_allclose(res["vz"], 0.3 * ref, atol=2e-4)
        if ki:
            assert res["vz"].max() > 0.3 * 1.1  # it overshoots
