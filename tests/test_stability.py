"""Stability of the ZOH-discretized versus the continuous theta loop (no FMU needed).

The plants here are written by hand from the paper's linear models; the FMU path
is tested in test_stability_fmu.py.  Every reference value is derived in this file,
independently of pyco.analysis: Jury's conditions for the second-order discrete
loop, the paper's drag formula, the unit-circle condition of a delayed integrator,
Routh-Hurwitz for the Pade-delayed continuous loop, root counting on a polynomial
built here, and the exact-delay (Lambert W) limits.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pyco.analysis import (
    LinearPlant,
    continuous_gains,
    continuous_loop,
    critical_gain_discrete,
    discrete_loop,
    discretize_zoh,
    pade,
    root_locus_map,
)


def vertical(z, vz, p=0.0):
    """The paper's vertical model: A = [[0, 1], [0, -p]], B = [0, 1], C = [-vz/z^2, 1/z]."""
    return LinearPlant(A=[[0, 1], [0, -p]], B=[[0], [1]], C=[[-vz / z**2, 1 / z]], D=[[0]], state_names=("z", "vz"))


def planar(z, vx, p=0.0):
    """The appendix's planar model, states (z, vz, x, vx), input u_x, theta_x = vx/z."""
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[3, 3] = -p
    C = [[-vx / z**2, 0, 0, 1 / z]]
    return LinearPlant(
        A=A,
        B=[[0], [0], [0], [1]],
        C=C,
        D=[[0]],
        state_names=("z", "vz", "x", "vx"),
        input_name="u_x",
        output_name="theta_x",
    )


def jury_critical_gain(z, T, vz):
    """Smallest K > 0 violating Jury's conditions for the paper's characteristic polynomial
    z^2 (w-1)^2 + K ((zT - vz T^2/2) w - zT - vz T^2/2) = 0, i.e. w^2 + a1 w + a0 with
    a1 = -2 + K (zT - vz T^2/2)/z^2 and a0 = 1 - K (zT + vz T^2/2)/z^2.
    Conditions: 1 + a1 + a0 > 0, 1 - a1 + a0 > 0, |a0| < 1 (each affine in K)."""
    bounds = []
    # 1 + a1 + a0 = -K vz T^2 / z^2: violated for every K > 0 if vz > 0
    if vz > 0:
        return 0.0
    # 1 - a1 + a0 = 4 - 2 K T / z  (the vz terms cancel)  -> K < 2 z / T
    bounds.append(2 * z / T)
    # a0 > -1: K (zT + vz T^2/2) / z^2 < 2
    s = z * T + vz * T**2 / 2
    if s > 0:
        bounds.append(2 * z**2 / s)
    return min(bounds)


# ------------------------------------------------------------------ discretization


def test_zoh_matches_paper_matrices():
    p, T = 0.7, 0.03
    Phi, Gamma = discretize_zoh([[0, 1], [0, -p]], [[0], [1]], T)
    e = math.exp(-p * T)
    assert_allclose(Phi, [[1, (1 - e) / p], [0, e]], rtol=1e-13, atol=1e-15)
    assert_allclose(Gamma.ravel(), [T / p - (1 - e) / p**2, (1 - e) / p], rtol=1e-10)


# ---------------------------------------------------------------- vacuum, ZOH loop


@pytest.mark.parametrize("z", [0.5, 1.0, 10.0, 37.0])
@pytest.mark.parametrize("T", [0.01, 0.03, 0.1])
@pytest.mark.parametrize("theta", [0.0, -0.01, -0.2, -1.0])
def test_vacuum_critical_gain_is_2z_over_T(z, T, theta):
    vz = theta * z
    r = critical_gain_discrete(z, T, vz=vz, plant=vertical(z, vz))
    ref = jury_critical_gain(z, T, vz)
    assert ref == 2 * z / T  # the truth derived above: exactly 2z/T for vz <= 0
    assert_allclose(r.critical_gain, ref, rtol=1e-8)
    assert_allclose(r.analytic_gain, 2 * z / T, rtol=1e-15)
    assert_allclose(r.flip_gain, 2 * z / T, rtol=1e-12)  # the pole leaves through w = -1
    poles = r.loop.poles(r.critical_gain)
    assert_allclose(poles[np.argmax(np.abs(poles))], -1.0, atol=1e-7)


def test_vacuum_hover_height_mode_is_fixed():
    # vz = 0: the height does not enter theta; its pole stays at w = 1 for every K
    r = critical_gain_discrete(10.0, 0.03, vz=0.0, plant=vertical(10.0, 0.0))
    assert_allclose(r.loop.fixed_poles, [1.0])
    assert r.loop.order == 1


def test_vacuum_climbing_is_unstable_for_every_gain():
    # vz > 0: 1 + a1 + a0 = -K vz T^2 / z^2 < 0 -> a real pole > 1 for every K > 0,
    # while the oscillatory pole still reaches w = -1 at K = 2z/T
    z, T, vz = 10.0, 0.03, 0.5
    assert jury_critical_gain(z, T, vz) == 0.0
    r = critical_gain_discrete(z, T, vz=vz, plant=vertical(z, vz))
    assert r.critical_gain == 0.0
    assert_allclose(r.flip_gain, 2 * z / T, rtol=1e-12)
    assert not r.loop.is_stable(1e-3)


# ------------------------------------------------------------------ drag, ZOH loop


def paper_drag_gain(z, T, vz, p):
    """Eq. drag_instable_K of the paper, written as printed."""
    E = math.exp(p * T)
    return (2 * p**2 + 2 * p**2 * E) * z**2 / ((2 * E - 2 - T * p - T * p * E) * vz + (2 * p * E - 2 * p) * z)


@pytest.mark.parametrize("z", [1.0, 3.0, 10.0])
@pytest.mark.parametrize("T", [0.01, 0.03, 0.1])
@pytest.mark.parametrize("vz, wind", [(-0.1, 0.0), (-1.0, 0.0), (-2.0, 1.0), (-0.5, -3.0)])
def test_drag_critical_gain_matches_paper_formula(z, T, vz, wind):
    drag = 0.5  # 1/2 rho C_D A / m
    p = 2 * drag * abs(wind - vz)  # p = rho C_D A |v_air| / m
    r = critical_gain_discrete(z, T, vz=vz, drag=drag, wind=wind, plant=vertical(z, vz, p))
    ref = paper_drag_gain(z, T, vz, p)
    assert_allclose(r.critical_gain, ref, rtol=1e-6)
    assert_allclose(r.analytic_gain, ref, rtol=1e-10)
    # near 2z/T: (x/2) coth(x/2) - 1 ~ x^2/12 with x = pT, so within 0.1 % for pT <= 0.1
    # (the paper's regime; e.g. p = 3 1/s, T = 0.1 s is 0.25 % off)
    if p * T <= 0.1:
        assert abs(r.critical_gain / (2 * z / T) - 1) < 1e-3
    assert_allclose(r.analytic_approx, p * z / math.tanh(p * T / 2), rtol=1e-12)


def test_drag_formula_is_2z_over_T_when_zero_cancels_drag_pole():
    # theta = vz/z = -p: the loop's zero (s = vz/z) cancels the drag pole -p,
    # theta/u = 1/(z s) is an integrator and the gain is exactly 2z/T
    z, T = 4.0, 0.03
    p = 0.3
    vz = -p * z
    assert_allclose(paper_drag_gain(z, T, vz, p), 2 * z / T, rtol=1e-12)
    r = critical_gain_discrete(z, T, vz=vz, plant=vertical(z, vz, p))
    assert_allclose(r.critical_gain, 2 * z / T, rtol=1e-8)


# --------------------------------------------------------------- delay, ZOH loop


@pytest.mark.parametrize("d", [1, 2, 5])
def test_discrete_delay_critical_gain(d):
    # hover in vacuum: w^d (w - 1) + K T / z = 0; on |w| = 1 with K > 0 real this
    # needs (d + 1/2) theta = pi/2, so K = (z/T) 2 sin(pi / (2 (2d + 1)))
    z, T = 10.0, 0.03
    r = critical_gain_discrete(z, T, vz=0.0, delay_samples=d, plant=vertical(z, 0.0))
    assert_allclose(r.critical_gain, z / T * 2 * math.sin(math.pi / (2 * (2 * d + 1))), rtol=1e-8)
    assert r.analytic_gain is None


def test_discrete_delay_zero_is_no_delay():
    r0 = critical_gain_discrete(10.0, 0.03, vz=-0.1, plant=vertical(10.0, -0.1))
    assert discrete_loop(vertical(10.0, -0.1), 0.03, 0).order == r0.loop.order


# ------------------------------------------------------------- horizontal (appendix)


@pytest.mark.parametrize("z", [1.0, 10.0])
@pytest.mark.parametrize("T", [0.01, 0.03])
@pytest.mark.parametrize("vx", [0.0, 0.5, -2.0])
def test_horizontal_critical_gain_is_2z_over_T(z, T, vx):
    r = critical_gain_discrete(z, T, vx=vx, axis="x", plant=planar(z, vx))
    assert_allclose(r.critical_gain, 2 * z / T, rtol=1e-8)
    assert r.loop.order == 1  # only vx is driven by u_x and seen in theta_x


def test_horizontal_with_drag():
    # first order: w = e^{-pT} - K (1 - e^{-pT}) / (p z) = -1  ->  K = p z coth(pT/2)
    z, T, vx, drag = 10.0, 0.03, 1.5, 0.5
    p = 2 * drag * abs(vx)
    r = critical_gain_discrete(z, T, vx=vx, drag=drag, axis="x", plant=planar(z, vx, p))
    e = math.exp(-p * T)
    assert_allclose(r.critical_gain, (1 + e) * p * z / (1 - e), rtol=1e-8)
    assert_allclose(r.critical_gain, r.analytic_gain, rtol=1e-8)


# ---------------------------------------------------------------- continuous loop


def test_pade_order2_closed_form():
    tau = 0.15
    num, den = pade(tau, 2)
    c = 12 / tau**2
    assert_allclose(den, [1, 6 / tau, c], rtol=1e-14)
    assert_allclose(num, [1, -6 / tau, c], rtol=1e-14)


@pytest.mark.parametrize("z, theta", [(1.0, -0.01), (10.0, -0.01), (10.0, 0.0), (3.0, -0.5)])
def test_continuous_without_delay_is_stable_for_every_gain(z, theta):
    vz = theta * z
    p = 2 * 0.5 * abs(vz)
    plant = vertical(z, vz, p)
    loop = continuous_loop(plant, 0.0)
    for K in np.geomspace(1e-3, 1e6, 200):
        assert np.all(loop.poles(K).real < 0), K
    r = continuous_gains(z, 0.0, drag=0.5, theta_ref=theta, plant=plant, k_max=1e6)
    assert r.instability_gain is None


def delayed_polynomials(z, vz, p, tau):
    """Characteristic polynomial den + K num of the Pade(2)-delayed continuous loop,
    built here: z^2 s (s + p) D(s) + K (s z - vz) N(s), D/N = 1 +- s tau/2 + (s tau)^2/12."""
    D = np.array([tau**2 / 12, tau / 2, 1.0])
    N = np.array([tau**2 / 12, -tau / 2, 1.0])
    den = np.polymul([z**2, z**2 * p, 0.0], D)
    num = np.polymul([z, -vz], N)
    return den, np.concatenate([[0.0], num])


def hurwitz_instability_gain(den, num):
    """Smallest K > 0 where the quartic a4 s^4 + ... + a0 = den + K num loses
    Hurwitz stability: Delta_3 = a3 a2 a1 - a1^2 a4 - a3^2 a0 = 0 (a cubic in K)."""
    P = np.polynomial.Polynomial
    a4, a3, a2, a1, a0 = (P([d, n]) for d, n in zip(den, num, strict=True))
    delta3 = a3 * a2 * a1 - a1 * a1 * a4 - a3 * a3 * a0
    roots = delta3.roots()
    return min(r.real for r in roots if abs(r.imag) < 1e-9 * abs(r) and r.real > 1e-9)


def onset_by_root_counting(den, num, k_u):
    """Last gain below k_u at which all four roots are real (bisection on the count)."""

    def n_real(K):
        r = np.roots(np.polyadd(den, K * num))
        return int(np.sum(np.abs(r.imag) <= 1e-6 * np.abs(r)))

    grid = np.geomspace(1e-3 * k_u, k_u, 4000)
    counts = [n_real(K) for K in grid]
    i = max(j for j, c in enumerate(counts) if c == 4)
    lo, hi = grid[i], grid[i + 1]
    while hi - lo > 1e-11 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if n_real(mid) == 4 else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("z", [1.0, 10.0])
def test_continuous_delay_gains_match_independent_derivation(z):
    tau, drag, theta = 0.15, 0.5, -0.01
    vz = theta * z
    p = 2 * drag * abs(vz)
    r = continuous_gains(z, tau, 2, drag=drag, theta_ref=theta, plant=vertical(z, vz, p))
    den, num = delayed_polynomials(z, vz, p, tau)
    k_u = hurwitz_instability_gain(den, num)
    assert_allclose(r.instability_gain, k_u, rtol=1e-8)
    assert_allclose(r.onset_gain, onset_by_root_counting(den, num, k_u), rtol=1e-7)
    assert r.onset_gain < r.instability_gain
    # at the crossing the pair sits on the imaginary axis
    poles = r.loop.poles(r.instability_gain)
    assert_allclose(np.max(poles.real), 0.0, atol=1e-6)


def test_continuous_onset_reproduces_paper_figure():
    # the paper (Detection of Self-Induced Oscillations): "When K_z = 24.3, the
    # control system's poles will start to have an imaginary component ... from
    # z = 10 m downward" (read off its root-locus figure: tau = 0.15 s, Pade 2,
    # 1/2 rho C_D A = 0.5, c^2 = 0.01)
    z, vz = 10.0, -0.1
    r = continuous_gains(z, 0.15, 2, drag=0.5, theta_ref=-0.01, plant=vertical(z, vz, abs(vz)))
    assert r.onset_gain == pytest.approx(24.3, abs=0.1)


def test_continuous_gains_proportional_to_z():
    tau = 0.15
    # without drag: s^2 D + (K/z)(s - theta) N = 0 depends on K/z only -> exactly proportional
    g = {z: continuous_gains(z, tau, 2, drag=0.0, theta_ref=-0.01, plant=vertical(z, -0.01 * z)) for z in (1.0, 10.0)}
    assert_allclose(g[10.0].onset_gain / g[1.0].onset_gain, 10.0, rtol=1e-8)
    assert_allclose(g[10.0].instability_gain / g[1.0].instability_gain, 10.0, rtol=1e-8)
    # with drag p = 2 drag |theta| z grows with z: nearly proportional (within 2 %)
    g = {
        z: continuous_gains(z, tau, 2, drag=0.5, theta_ref=-0.01, plant=vertical(z, -0.01 * z, 0.01 * z))
        for z in (1.0, 10.0)
    }
    assert g[10.0].onset_gain / g[1.0].onset_gain == pytest.approx(10.0, rel=0.02)
    assert g[10.0].instability_gain / g[1.0].instability_gain == pytest.approx(10.0, rel=0.02)


def test_high_order_pade_tends_to_exact_delay():
    # exact delay, hover, no drag: s + a e^{-s tau} = 0 (a = K/z) has a double real
    # root for a tau = 1/e and crosses the imaginary axis at omega tau = pi/2, a tau = pi/2
    z, tau = 10.0, 0.15
    r = continuous_gains(z, tau, 6, drag=0.0, theta_ref=0.0, plant=vertical(z, 0.0))
    assert_allclose(r.onset_gain, z / (math.e * tau), rtol=1e-6)
    assert_allclose(r.instability_gain, math.pi * z / (2 * tau), rtol=1e-6)
    assert_allclose(r.crossing_frequency, math.pi / (2 * tau), rtol=1e-6)
    # Pade(2), hover, no drag: Routh on s^3 + (6/tau + a)s^2 + (12/tau^2 - 6a/tau)s + 12a/tau^2
    # gives (a tau)^2 + 6 a tau - 12 = 0
    r2 = continuous_gains(z, tau, 2, drag=0.0, theta_ref=0.0, plant=vertical(z, 0.0))
    assert_allclose(r2.instability_gain, (math.sqrt(21) - 3) * z / tau, rtol=1e-8)


# ------------------------------------------------------------------- root locus


def test_root_locus_map_starts_at_open_loop_poles():
    loop = discrete_loop(vertical(10.0, -0.1), 0.03)
    gains = np.concatenate([[0.0], np.geomspace(1e-2, 1e3, 50)])
    rl = root_locus_map(loop, gains, label="z = 10 m", markers={"unstable": 666.0})
    assert rl.poles.shape == (51, 2)
    assert_allclose(rl.poles[0], [1.0, 1.0], atol=1e-7)
    assert "unstable" in rl.markers
    # one finite zero at the paper's w0 = (zT + vz T^2/2) / (zT - vz T^2/2)
    z, T, vz = 10.0, 0.03, -0.1
    assert_allclose(rl.zeros, [(z * T + vz * T**2 / 2) / (z * T - vz * T**2 / 2)], rtol=1e-9)


def test_plot_root_locus(tmp_path):
    from pyco.analysis import plot_root_locus

    loop = continuous_loop(vertical(10.0, -0.1, 0.1), 0.15)
    rl = root_locus_map(
        loop, np.geomspace(1e-2, 300, 100), label="z = 10 m", markers={"oscillation": 24.2, "unstable": 106.0}
    )
    fig = plot_root_locus([rl], title="test")
    fig.savefig(tmp_path / "rl.png")
    assert (tmp_path / "rl.png").stat().st_size > 1000
