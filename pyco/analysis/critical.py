"""Critical gains: where the fixed-gain loop starts to oscillate and becomes unstable.

* ZOH at period ``T`` (:func:`critical_gain_discrete`): the loop leaves the unit
  circle at ``w = -1`` for ``K = 2 z / T`` in vacuum (exactly, for every
  ``vz <= 0``: the ``vz`` term of the open-loop numerator carries the factor
  ``(w + 1)``); with drag at the paper's formula with ``p``
  (:func:`analytic_critical_gain`).  ``w`` is the Z-transform variable (the
  paper's name: ``z`` is the height).
* Continuous (:func:`continuous_gains`): stable for every gain without delay; with
  a delay the dominant poles leave the real axis at
  :attr:`ContinuousStability.onset_gain` and cross the imaginary axis at
  :attr:`ContinuousStability.instability_gain`, both about proportional to ``z``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .linearize import LinearPlant, plant_at
from .loops import FeedbackLoop, continuous_loop, discrete_loop
from .lti import positive

__all__ = [
    "ContinuousStability",
    "DiscreteStability",
    "analytic_critical_gain",
    "continuous_gains",
    "critical_gain_discrete",
    "first_instability",
]

_RTOL = 1e-12  # relative tolerance of the gain searches


def first_instability(loop, k_lo, k_max, rtol=_RTOL):
    """Smallest gain in ``(k_lo, k_max]`` at which ``loop`` becomes unstable.

    A geometric scan (factor 1.25) from ``k_lo`` brackets the first sign change of
    :meth:`FeedbackLoop.margin`; :func:`scipy.optimize.brentq` solves
    ``margin(K) = 0`` in the bracket to ``rtol``.

    Parameters
    ----------
    loop : FeedbackLoop
        Stable at ``k_lo``.
    k_lo, k_max : float
        Start of the scan and largest gain searched (> 0).
    rtol : float
        Relative tolerance of the gain.

    Returns
    -------
    float or None
        The gain, None when the loop stays stable up to ``k_max``.
    """
    from scipy.optimize import brentq  # lazy, as scipy.signal in .lti

    lo = hi = float(k_lo)
    while True:
        hi = min(hi * 1.25, k_max)
        if not loop.is_stable(hi):
            break
        if hi >= k_max:
            return None
        lo = hi
    return float(brentq(loop.margin, lo, hi, xtol=1e-3 * rtol * lo, rtol=rtol))


def analytic_critical_gain(z, period, vz=0.0, p=0.0, approximate=False):
    """The paper's critical gain of the ZOH loop (pole at ``w = -1``).

    Vacuum (``p = 0``): ``K = 2 z / T``.  With drag (linearized coefficient
    ``p > 0``, ``dv/dt = u - p v``)::

        K = (2p^2 + 2p^2 e^{pT}) z^2 / ((2e^{pT} - 2 - Tp - Tp e^{pT}) vz + (2p e^{pT} - 2p) z)

    and, dropping the ``vz`` term, ``K = p z (e^{pT} + 1) / (e^{pT} - 1) = p z coth(pT/2)``.

    Parameters
    ----------
    z, period : float
        Height (m) and period ``T`` (s).
    vz : float
        Velocity of the operating point (m/s).
    p : float
        Linearized drag coefficient (1/s), ``p = rho C_D A |v_air| / m``.
    approximate : bool
        Drop the ``vz`` term of the denominator.

    Returns
    -------
    float
    """
    T = float(period)
    if p == 0:
        return 2.0 * z / T
    x = p * T
    em1 = math.expm1(x)  # e^{pT} - 1
    num = 2.0 * p * p * (2.0 + em1) * z * z
    den = 2.0 * p * em1 * z
    if not approximate:
        den += (2.0 * em1 - x * (2.0 + em1)) * vz
    return num / den


def _flip_gain(loop):
    """Gain with a closed-loop pole exactly at ``w = -1`` (``-1/L(-1)``), or None."""
    try:
        k = loop.gain_at(-1.0)
    except np.linalg.LinAlgError:
        return None
    return float(k.real) if k.real > 0 and abs(k.imag) <= 1e-9 * abs(k) else None


@dataclass(frozen=True)
class DiscreteStability:
    """Critical gain of the ZOH-discretized loop.

    Attributes
    ----------
    z, period, vz, vx, drag, wind : float
        Operating point and parameters (m, s, m/s, m/s, 1/m, m/s).
    axis : str
    delay_samples : int
    integral_gain : float
    critical_gain : float or None
        Smallest gain at which the spectral radius of the loop reaches 1 (relative
        accuracy 1e-12); 0.0 when the loop is unstable at every gain > 0 (e.g. a
        climbing operating point, ``v > 0``: a real pole > 1), None when it stays
        stable up to ``k_max``.
    flip_gain : float or None
        Gain putting a pole at ``w = -1`` exactly (``-1/L(-1)``).
    analytic_gain : float or None
        The paper's value (:func:`analytic_critical_gain`) when it applies (P loop,
        no delay); ``2 z / T`` in vacuum.
    analytic_approx : float or None
        The drag formula without its ``vz`` term.
    p : float
        Linearized drag coefficient of the loop's velocity, from the paper's
        ``p = 2 drag |v_air|`` (1/s).
    p_fmu : float
        The same coefficient read from the FMU's Jacobian.
    loop : FeedbackLoop
    plant : LinearPlant
    """

    z: float
    period: float
    vz: float
    vx: float
    drag: float
    wind: float
    axis: str
    delay_samples: int
    integral_gain: float
    critical_gain: float | None
    flip_gain: float | None
    analytic_gain: float | None
    analytic_approx: float | None
    p: float
    p_fmu: float
    loop: FeedbackLoop = field(repr=False)
    plant: LinearPlant = field(repr=False)

    @property
    def relative_difference(self):
        """``critical_gain / analytic_gain - 1`` (None if either is missing)."""
        if self.critical_gain is None or not self.analytic_gain:
            return None
        return self.critical_gain / self.analytic_gain - 1.0

    def as_dict(self):
        """The JSON record of ``pyco stability --json``."""
        d = {
            "z": self.z,
            "period": self.period,
            "vz": self.vz,
            "drag": self.drag,
            "critical_gain": self.critical_gain,
            "analytic_gain": self.analytic_gain,
        }
        if self.axis == "x":
            d["vx"] = self.vx
        return d


def critical_gain_discrete(
    z,
    period,
    vz=0.0,
    drag=0.0,
    delay_samples=0,
    *,
    vx=0.0,
    wind=0.0,
    axis="z",
    integral_gain=0.0,
    plant=None,
    fmu=None,
    parameters=None,
    method="auto",
    k_max=1e9,
) -> DiscreteStability:
    """Critical gain of the ZOH-discretized fixed-gain loop, numeric and analytic.

    The plant is linearized from its FMU at ``(z, vz)`` (``axis="z"``) or
    ``(z, vx)`` with ``vz = 0`` (``axis="x"``), discretized with ZOH at ``period``
    and closed with ``u = -K * delta_theta``; the gain at which the spectral radius
    reaches 1 is bracketed by a geometric scan from a small gain and solved to
    1e-12 relative (:func:`first_instability`).

    Parameters
    ----------
    z : float
        Height (m).
    period : float
        Control period ``T`` (s).
    vz : float
        Vertical velocity of the operating point (m/s); the vertical loop's velocity.
    drag : float
        ``1/2 rho C_D A / m`` (1/m).
    delay_samples : int
        Delay of the command in whole samples.
    vx : float
        Horizontal velocity (``axis="x"``).
    wind : float
        Mean wind along the loop's axis (m/s).
    axis : {"z", "x"}
    integral_gain : float
        Fixed integral gain (the proportional gain is swept).
    plant : LinearPlant, optional
        Use this plant instead of linearizing the FMU (then ``drag``, ``wind``,
        ``fmu`` and ``parameters`` only enter the analytic reference).
    fmu : path, optional
        Plant FMU (default: :func:`pyco.analysis.default_fmu`).
    parameters : dict, optional
        Further FMU parameters.
    method : str
        Linearization method (:func:`pyco.analysis.linearize`).
    k_max : float
        Largest gain searched.

    Returns
    -------
    DiscreteStability

    Examples
    --------
    >>> r = critical_gain_discrete(10.0, 0.03, vz=-0.1)      # doctest: +SKIP
    >>> r.critical_gain, r.analytic_gain                     # doctest: +SKIP
    (666.666..., 666.666...)
    """
    z = positive("z", z)
    T = positive("period", period)
    if plant is None:
        plant = plant_at(z, vx if axis == "x" else vz, drag, wind, axis, fmu, parameters, method)
    loop = discrete_loop(plant, T, delay_samples, integral_gain)
    k_lo = 1e-6 * loop.scale()
    crit = first_instability(loop, k_lo, k_max) if loop.is_stable(k_lo) else 0.0
    v = vx if axis == "x" else vz
    p = 2.0 * drag * abs(wind - v)
    analytic = approx = None
    if delay_samples == 0 and integral_gain == 0:
        if axis == "x":  # the height is not driven by u_x: no vz term (exact)
            analytic = approx = analytic_critical_gain(z, T, 0.0, p)
        else:
            analytic = analytic_critical_gain(z, T, v, p)
            approx = analytic_critical_gain(z, T, v, p, approximate=True)
    return DiscreteStability(
        z=z,
        period=T,
        vz=float(vz) if axis == "z" else 0.0,
        vx=float(vx),
        drag=float(drag),
        wind=float(wind),
        axis=axis,
        delay_samples=int(delay_samples),
        integral_gain=float(integral_gain),
        critical_gain=crit,
        flip_gain=_flip_gain(loop),
        analytic_gain=analytic,
        analytic_approx=approx,
        p=p,
        p_fmu=plant.drag_pole(),
        loop=loop,
        plant=plant,
    )


def _breakaways(loop):
    """Real breakaway points ``(sigma, K)`` of the root locus: two real poles meet and
    leave the real axis (local maxima of ``K(sigma) = -1/L(sigma)`` with ``K > 0``)."""
    den, num = loop.polynomials()
    if num.size == 0 or not np.any(num):
        return []
    cand = np.roots(np.polysub(np.polymul(np.polyder(den), num), np.polymul(den, np.polyder(num))))
    scale = max(1.0, float(np.max(np.abs(np.linalg.eigvals(loop.M)))) if loop.order else 1.0)
    out = []
    for r in cand:
        if abs(r.imag) > 1e-7 * max(abs(r), 1.0):
            continue
        s = float(r.real)

        def k_of(x):
            try:
                return loop.gain_at(x).real
            except np.linalg.LinAlgError:
                return math.nan

        s = _polish_maximum(k_of, s, 1e-4 * max(abs(s), 1e-3 * scale))
        k = k_of(s)
        h = 1e-3 * max(abs(s), 1e-3 * scale)
        if k > 0 and k_of(s - h) < k and k_of(s + h) < k:
            out.append((s, k))
    return sorted(out, key=lambda t: t[1])


def _polish_maximum(f, x, h):
    """Local maximum of ``f`` inside ``[x - h, x + h]`` (:func:`scipy.optimize.minimize_scalar`,
    bounded Brent; a non-finite value counts as the lowest)."""
    from scipy.optimize import minimize_scalar

    def neg(t):
        v = f(t)
        return -v if math.isfinite(v) else math.inf

    res = minimize_scalar(
        neg, bounds=(x - h, x + h), method="bounded", options={"xatol": 1e-3 * _RTOL * h, "maxiter": 200}
    )
    return float(res.x)


@dataclass(frozen=True)
class ContinuousStability:
    """Gains of the continuous loop with a Pade-approximated delay.

    Attributes
    ----------
    z, delay, pade_order, drag, theta_ref, wind : float
        Height (m), delay (s), Pade order, ``1/2 rho C_D A / m`` (1/m),
        set point (1/s, operating point ``v = theta_ref z``), wind (m/s).
    axis : str
    onset_gain : float or None
        Gain at which the dominant pole pair leaves the real axis (start of
        oscillation): the last breakaway point of the root locus below the
        instability gain (the first one if there is no instability gain).
        None if the poles never become complex.
    onset_pole : float or None
        The breakaway point (1/s).
    instability_gain : float or None
        Gain at which a pole pair crosses the imaginary axis (1e-12 relative);
        None if stable up to ``k_max``; 0.0 if unstable at every gain > 0
        (climbing operating point, ``theta_ref > 0``).
    crossing_frequency : float or None
        Angular frequency of the crossing (rad/s).
    loop : FeedbackLoop
    plant : LinearPlant
    """

    z: float
    delay: float
    pade_order: int
    drag: float
    theta_ref: float
    wind: float
    axis: str
    onset_gain: float | None
    onset_pole: float | None
    instability_gain: float | None
    crossing_frequency: float | None
    loop: FeedbackLoop = field(repr=False)
    plant: LinearPlant = field(repr=False)

    def as_dict(self):
        """The JSON record of ``pyco stability --json``."""
        return {
            "z": self.z,
            "delay": self.delay,
            "pade_order": self.pade_order,
            "drag": self.drag,
            "onset_gain": self.onset_gain,
            "instability_gain": self.instability_gain,
        }


def continuous_gains(
    z,
    delay,
    pade_order=2,
    drag=0.5,
    theta_ref=-0.01,
    *,
    wind=0.0,
    axis="z",
    integral_gain=0.0,
    plant=None,
    fmu=None,
    parameters=None,
    method="auto",
    k_max=1e6,
) -> ContinuousStability:
    """Onset-of-oscillation and instability gains of the continuous loop with delay.

    The plant is linearized from its FMU at ``v = theta_ref * z`` (``vz`` for the
    vertical loop, ``vx`` with ``vz = 0`` for the horizontal loop), the delay is
    put in series with the measurement as a Pade approximant and the loop closed
    with ``u = -K * delta_theta``.

    Parameters
    ----------
    z : float
        Height (m).
    delay : float
        Delay ``tau`` (s), >= 0; 0 gives the delay-free loop (stable for every gain
        when ``theta_ref <= 0``).
    pade_order : int
        Order of the Pade approximant.
    drag : float
        ``1/2 rho C_D A / m`` (1/m).
    theta_ref : float
        Set point (1/s) defining the operating point.
    wind : float
        Mean wind along the loop's axis (m/s).
    axis : {"z", "x"}
    integral_gain : float
        Fixed integral gain.
    plant : LinearPlant, optional
        Use this plant instead of linearizing the FMU.
    fmu, parameters, method
        See :func:`critical_gain_discrete`.
    k_max : float
        Largest gain searched for the instability.

    Returns
    -------
    ContinuousStability

    Examples
    --------
    >>> r = continuous_gains(10.0, 0.15, 2, drag=0.5, theta_ref=-0.01)   # doctest: +SKIP
    >>> round(r.onset_gain, 1), round(r.instability_gain, 1)              # doctest: +SKIP
    """
    z = positive("z", z)
    if plant is None:
        plant = plant_at(z, theta_ref * z, drag, wind, axis, fmu, parameters, method)
    loop = continuous_loop(plant, delay, pade_order, integral_gain)
    k_lo = 1e-6 * loop.scale() / max(float(delay), 1e-3)
    k_u = first_instability(loop, k_lo, k_max) if loop.is_stable(k_lo) else 0.0
    freq = None
    if k_u:
        p = loop.poles(k_u)
        freq = float(abs(p[np.argmax(p.real)].imag))
    breaks = _breakaways(loop)
    onset = None
    if breaks:
        below = [b for b in breaks if not k_u or b[1] < k_u]
        if below:
            onset = below[-1] if k_u else below[0]
    return ContinuousStability(
        z=z,
        delay=float(delay),
        pade_order=int(pade_order),
        drag=float(drag),
        theta_ref=float(theta_ref),
        wind=float(wind),
        axis=axis,
        onset_gain=onset[1] if onset else None,
        onset_pole=onset[0] if onset else None,
        instability_gain=k_u,
        crossing_frequency=freq,
        loop=loop,
        plant=plant,
    )
