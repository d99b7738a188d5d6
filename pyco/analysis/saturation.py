r"""The robot loop beyond its linear analysis: the command saturation and the adaptive outer loop.

:mod:`pyco.analysis.velocity` gives the critical gain ``K* = z / s`` of the linear,
sampled, delayed velocity loop.  Two things the linear analysis leaves out decide
where, and whether, the paper's adaptive hover settles on the robot.

The saturation (describing function)
------------------------------------
The command ``v_z' = -K theta`` is saturated at ``|v_z'| <= v_max`` (0.75 m/s).  For a
sinusoid ``theta = A sin(w t)`` the fundamental of the saturated command is
``N(u) K A`` with ``u = K A / v_max`` and the describing function of the unit
saturation::

    N(u) = 1                                                     (u <= 1)
    N(u) = (2/pi) (asin(1/u) + sqrt(1 - 1/u^2) / u)               (u > 1)

The saturation is memoryless, so the loop oscillates at the linear loop's critical
frequency ``w*`` with the effective gain ``N(u) K = K*`` (the harmonic balance).  The
covariance the adaptive law regulates pairs each command with the theta captured one
period after it was sent (``aligned``), ``(n + 1)`` samples after the theta it was
computed from, so (fundamentals only)::

    cov = K* A^2 g / 2,      g = -cos(w* (n + 1) T)

whatever the saturation does.  The set point ``cov*`` therefore fixes the amplitude
``A = sqrt(2 cov* / (K* g))`` and the command's fundamental ``K* A``; with
``r = K* A / v_max`` the gain that holds it solves ``u N(u) = r`` for ``u`` and is
``K = K* u / r``.  While ``r <= 1`` (low heights: ``r`` grows as ``sqrt(z)``) the
saturation is not reached and ``K = K*``; above, ``K > K*`` and the line ``z(K)``
bends (the slope falls and a positive intercept appears); at ``r = 4/pi`` (the
fundamental of a square wave) no gain reaches the set point and the adaptive law runs
away.  :func:`saturated_edge_gain` computes it.

The outer loop (why the paper's I hunts at low heights)
-------------------------------------------------------
Below the saturation the oscillation's amplitude is not a function of the gain: a
linear loop's oscillation grows or decays at the rate ``sigma(K) = ln(rho(K)) / T``
(``rho`` the spectral radius), about ``sigma' ln(K / K*)`` near the edge.  With
``x = ln(cov / cov*)`` (``cov ~ A^2``, ``dx/dt = 2 sigma' ln(K/K*)``) and the paper's law
linearized (``dln K'/dt = (I/T) e``, ``ln K = ln K' + P e``, ``e = -cov* x``), the
covariance seen through the window of ``W`` seconds, ``(n + 1) T`` late, closes the
outer loop::

    L(s) = (2 sigma' cov* / s) (P + I / (T s)) e^{-s (n+1) T} (1 - e^{-s W}) / (s W)

an integrator (the amplitude) under a PI law, with a delay.  Its phase margin is
``atan(w_c P T / I) - w_c ((n + 1) T + W/2)`` at the crossover ``|L(j w_c)| = 1``
(:func:`outer_loop_margin`).  A negative margin: the gain hunts around ``K*`` with a
period near ``2 pi / w_c`` instead of converging.  Above the saturation the amplitude
follows the gain algebraically (the limit cycle) and the outer loop is first order:
it converges, at the saturated edge gain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "OuterLoop",
    "SaturatedEdge",
    "best_margin",
    "describing_function",
    "growth_slope",
    "outer_loop_margin",
    "sampled_critical_gain",
    "saturated_edge_gain",
    "step_overshoot",
    "vehicle_matrices",
]


def describing_function(u: float) -> float:
    """``N(u)`` of the unit saturation for an input amplitude ``u`` (in units of the limit).

    >>> describing_function(0.5), round(describing_function(1e6) * 1e6, 4)  # 4/(pi u) far out
    (1.0, 1.2732)
    """
    if not u > 0:
        raise ValueError(f"u must be > 0, got {u!r}")
    if u <= 1.0:
        return 1.0
    return (2.0 / math.pi) * (math.asin(1.0 / u) + math.sqrt(1.0 - 1.0 / u**2) / u)


@dataclass(frozen=True)
class SaturatedEdge:
    """Where the adaptive hover settles with a saturated command (see the module docstring).

    Attributes: ``z`` (m), ``critical`` (K* of the linear loop), ``gain`` (K that holds
    the set point; ``inf`` if none), ``amplitude`` (theta amplitude, 1/s), ``ratio`` (r,
    the command's fundamental over the limit), ``g`` (the pairing's phase factor).
    """

    z: float
    critical: float
    gain: float
    amplitude: float
    ratio: float
    g: float

    @property
    def reachable(self) -> bool:
        return math.isfinite(self.gain)


def saturated_edge_gain(
    z: float, *, critical: float, frequency: float, lag: int, period: float, cov_ref: float, v_max: float
):
    """The describing function's edge gain at ``z`` (keywords: K*, w*, the lag n in samples, T, cov*, v_max).

    ``critical`` and ``frequency`` come from :func:`pyco.analysis.velocity.critical_gain`.
    """
    g = -math.cos(frequency * (lag + 1) * period)
    if not g > 0:
        raise ValueError(f"the pairing's phase factor g = {g:.3f} is not positive: cov* > 0 is never reached")
    amp = math.sqrt(2.0 * cov_ref / (critical * g))
    r = critical * amp / v_max
    if r <= 1.0:
        k = critical
    elif r >= 4.0 / math.pi:
        k = math.inf
    else:
        u = brentq(lambda u: u * describing_function(u) - r, 1.0, 1e9, xtol=1e-14, rtol=1e-13)
        k = critical * u / r
    return SaturatedEdge(z=float(z), critical=float(critical), gain=float(k), amplitude=amp, ratio=r, g=g)


def growth_slope(z: float, critical: float, *, step: float = 1e-4, **loop) -> float:
    """``sigma' = d sigma / d ln K`` at ``K*`` (1/s): how fast the oscillation grows per relative gain excess.

    ``sigma(K) = ln(rho(K)) / T`` from :func:`pyco.analysis.velocity.spectral_radius`
    (keywords: :func:`pyco.analysis.velocity.loop_matrices`), by central differences.
    """
    from .velocity import spectral_radius

    T = loop["period"]

    def sigma(k):
        return math.log(spectral_radius(k, z, **loop)) / T

    return (sigma(critical * math.exp(step)) - sigma(critical * math.exp(-step))) / (2 * step)


@dataclass(frozen=True)
class OuterLoop:
    """The adaptive outer loop's crossover ``frequency`` (rad/s), its ``period`` (s) and phase ``margin`` (deg)."""

    frequency: float
    margin: float

    @property
    def period(self) -> float:
        return 2 * math.pi / self.frequency


def outer_loop_margin(*, p: float, i: float, cov_ref: float, period: float, lag: int, window: int, sigma_slope: float):
    """Phase margin of the linearized outer loop ``L(s)`` of the module docstring.

    ``window`` in samples, ``lag`` the loop's lag in samples, ``sigma_slope`` from
    :func:`growth_slope`.
    """
    T = float(period)
    W = window * T
    late = (lag + 1) * T

    def mag(w):
        x = w * W / 2
        return (2 * sigma_slope * cov_ref / w) * math.hypot(p, i / (T * w)) * abs(math.sin(x) / x)

    # |L| falls from infinity; the first crossing below the window's first notch (w W = 2 pi)
    wc = brentq(lambda w: mag(w) - 1.0, 1e-6, 2 * math.pi / W * (1 - 1e-9), xtol=1e-14)
    pm = math.degrees(math.atan(wc * p * T / i) - wc * (late + W / 2))
    return OuterLoop(frequency=wc, margin=pm)


def best_margin(p_values, *, i: float, **setup) -> tuple[float, OuterLoop]:
    """``(P, OuterLoop)`` of the ``P`` in ``p_values`` with the largest phase margin at ``i``.

    ``setup``: the other keywords of :func:`outer_loop_margin` (``cov_ref``, ``period``,
    ``lag``, ``window``, ``sigma_slope``).  The margin is
    ``atan(w_c P T / I) - w_c ((n + 1) T + W / 2)``: a larger ``P`` adds the PI law's lead
    but raises the crossover ``w_c``, and with it the lag of the delay and the window; the
    best ``P`` balances the two.
    """
    ps = [float(p) for p in p_values]
    if not ps:
        raise ValueError("p_values is empty")
    loops = [outer_loop_margin(p=p, i=i, **setup) for p in ps]
    k = max(range(len(ps)), key=lambda j: loops[j].margin)
    return ps[k], loops[k]


def vehicle_matrices(*, tau: float, thrust_lag: float = 0.0, integral_gain: float = 0.0):
    """Continuous ``(A, B, C1)`` of the onboard velocity loop in hover, ``C1`` the observation times z.

    ``thrust_lag = integral_gain = 0``: the first-order loop of ``VelocityQuadrotor``, state
    ``[v]``, ``tau dv/dt = v_cmd - v``.  ``thrust_lag > 0``: the acceleration follows the
    loop's demand ``(v_cmd - v) / tau`` with its own lag (rotors, the thrust estimate), state
    ``[v, a]``: ``v / v_cmd = 1 / (tau thrust_lag s^2 + tau s + 1)``, damping
    ``zeta = sqrt(tau / thrust_lag) / 2``.  ``integral_gain = k_i > 0``: the proportional-integral
    loop of ``VelocityQuadrotor`` with ``vz_integral_gain = k_i``, state ``[v, xi]``
    (``xi`` the integral of ``v_cmd - v``): ``v / v_cmd = (s / tau + k_i) / (s^2 + s / tau + k_i)``.
    Both overshoot a step.
    """
    if not tau > 0:
        raise ValueError(f"tau must be > 0 s, got {tau!r}")
    if not (thrust_lag >= 0 and integral_gain >= 0):
        raise ValueError(f"thrust_lag and integral_gain must be >= 0, got {thrust_lag!r}, {integral_gain!r}")
    if thrust_lag > 0 and integral_gain > 0:
        raise ValueError("give a thrust lag or an integral gain, not both")
    if thrust_lag > 0:
        A = np.array([[0.0, 1.0], [-1.0 / (tau * thrust_lag), -1.0 / thrust_lag]])
        return A, np.array([0.0, 1.0 / (tau * thrust_lag)]), np.array([1.0, 0.0])
    if integral_gain > 0:
        A = np.array([[-1.0 / tau, integral_gain], [-1.0, 0.0]])
        return A, np.array([1.0 / tau, 1.0]), np.array([1.0, 0.0])
    return np.array([[-1.0 / tau]]), np.array([1.0 / tau]), np.array([1.0])


def step_overshoot(A, B, C1, *, horizon: float = 20.0) -> float:
    """Largest relative overshoot of ``C1 x`` after a unit step of the command (exact ZOH steps of 1 ms)."""
    from .lti import discretize_zoh

    Phi, Gamma = discretize_zoh(np.asarray(A, float), np.reshape(np.asarray(B, float), (-1, 1)), 1e-3)
    x = np.zeros(Phi.shape[0])
    peak = 0.0
    for _ in range(int(horizon / 1e-3)):
        x = Phi @ x + Gamma.ravel()
        peak = max(peak, float(np.asarray(C1) @ x))
    return peak - 1.0


def sampled_critical_gain(z: float, A, B, C1, *, period: float, lag: int):
    """``(K*, w*)`` of ``v_cmd,k = -K theta_{k-lag}``, ``theta = C1 x / z``, with the ZOH of ``(A, B)``.

    The same loop as :func:`pyco.analysis.velocity.loop_matrices` (no filter) for any
    vehicle state; written separately so that it checks that one.
    """
    from .lti import discretize_zoh

    Phi, Gamma = discretize_zoh(np.asarray(A, float), np.reshape(np.asarray(B, float), (-1, 1)), period)
    Gamma = Gamma.ravel()
    p, m = Phi.shape[0], max(lag, 1)
    M0 = np.zeros((p + m, p + m))
    M0[:p, :p] = Phi
    M0[p, :p] = np.asarray(C1, float) / z
    for j in range(1, m):
        M0[p + j, p + j - 1] = 1.0
    b = np.zeros(p + m)
    b[:p] = Gamma
    c = np.zeros(p + m)
    if lag == 0:
        c[:p] = np.asarray(C1, float) / z
    else:
        c[p + lag - 1] = 1.0
    bc = np.outer(b, c)

    def margin(k):
        return float(np.max(np.abs(np.linalg.eigvals(M0 - k * bc)))) - 1.0

    lo = 1e-2 * z
    while margin(lo * 1.05) < 0:
        lo *= 1.05
        if lo > 1e4 * z:
            raise ValueError("no critical gain below 1e4 z")
    k = brentq(margin, lo, lo * 1.05, xtol=1e-13 * z)
    poles = np.linalg.eigvals(M0 - k * bc)
    w = poles[np.argmax(np.abs(poles))]
    return float(k), abs(float(np.angle(w))) / period
