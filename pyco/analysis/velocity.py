r"""Critical gain of the paper's robot loop: a velocity command from delayed, sampled theta.

The loop
--------
In the paper's robot experiments the laptop computes ``v_z' = K (theta* - theta_hat)``
from images at about 15 Hz (period ``T = 1/15 s``), ``theta_hat`` low-pass filtered,
and the command reaches the drone ``d = 1-1.5 s`` after the image was taken.  The
drone's onboard loop tracks the command (``VelocityQuadrotor``)::

    tau dv/dt = v_cmd - v            (+ linearized drag: - tau p v)

Linearized around the operating point ``(z, v0)`` the observation is
``dtheta = dv/z - v0/z^2 dz`` (in hover ``v0 = 0``: ``dtheta = dv/z``, and the height
deviation is unobservable -- its pole at ``w = 1`` is not moved by any gain and is
left out).

Sampled loop (what the co-simulation master does)
--------------------------------------------------
At sample ``k`` the camera sees ``theta_k = C x_k``, the filter gives
``y_k = (1 - alpha) y_{k-1} + alpha theta_k`` (``alpha = 1 - exp(-T/tau_f)``), the
command uses the filtered value captured ``n`` samples earlier and is held over
``[kT, (k+1)T)``::

    v_cmd,k = -K y_{k-n},      x_{k+1} = Phi x_k + Gamma v_cmd,k

with ``n = ceil(d / T)`` (the master releases a delayed value at ``t + d`` and the
controller fires at the next sample instant) and ``(Phi, Gamma)`` the exact ZOH
discretization.  The state ``[x, y_{k-1}, ..., y_{k-n}]`` gives a rank-one loop
``X+ = (M0 - K b c) X``; the critical gain ``K*`` is the smallest gain at which its
spectral radius reaches 1 (found by a scan and ``scipy.optimize.brentq``).  In hover
(and, for ``v0 = theta* z``, in a constant-divergence descent) every entry of ``C``
scales with ``1/z``, so ``K* = z f(T, n, tau, tau_f)``: the slope ``z/K*`` of the
height-gain line is ``1/f``.

Limiting cases (checked in ``tests/test_velocity_loop.py``)
------------------------------------------------------------
* Ideal tracking (``tau -> 0``), no filter: the command sets the velocity for the
  next sample, ``v_{k+1} = -(K/z) v_{k-n}``, characteristic polynomial
  ``w^(n+1) + K/z``: **K* = z for every delay** -- the slope is 1 and dimensionless
  (K is in m: m/s of command per 1/s of theta).
* ``tau > 0``: ``w^n (w - a) + (K/z)(1 - a) = 0`` with ``a = exp(-T/tau)``; for a short
  period it tends to the continuous loop ``L(s) = (K/z) e^{-s d}/(1 + s tau)``, critical
  where ``omega d + atan(omega tau) = pi``: ``K* = z sqrt(1 + (omega tau)^2)``.  The lag of
  the onboard loop (and of the filter) lowers the slope below 1; the delay enters only
  through ``omega``, so the slope depends weakly on ``d``.
* The thrust-controlled loop of the paper's simulations (``command="acceleration"``:
  ``dv/dt = u``): ``K* = 2 z / T`` without delay (the paper's result) and, for a long
  delay, the textbook ``dv/dt = -(K/z) v(t - d)``, stable iff ``K d / z < pi/2``:
  ``z/K* = 2 d / pi`` -- a time, not a number.

Why the robot's slopes are about 8 times those of the simulations
-----------------------------------------------------------------
The thrust loop's slope ``z/K*`` is a time -- about ``T/2`` or ``2 d/pi`` -- and it is
about 0.1 s in the paper's simulations (``T = 0.03 s``, ``d = 0.15 s``).  The velocity
loop's slope is a pure number close to 1 (``1/sqrt(1 + (omega tau)^2)``), whatever the
delay.  The ratio of the two is therefore a ratio of a dimensionless number to a time
in seconds; ``docs/robot_study.py`` prints both for the paper's settings.  (A
thrust-controlled drone with the robot's 1-1.5 s delay would also have
``z/K* = 2d/pi = 0.64-0.95 s``, numerically similar; the velocity loop differs from it
in the oscillation period, about ``2 (d + tau)`` instead of ``4 d``, and in how weakly its
slope depends on the delay.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .lti import discretize_zoh

__all__ = [
    "COMMANDS",
    "CriticalGain",
    "continuous_critical_gain",
    "critical_gain",
    "lag_samples",
    "linearize_fmu",
    "loop_matrices",
    "plant_matrices",
    "spectral_radius",
]

#: the two kinds of command: the drone's velocity loop or the simulations' acceleration
COMMANDS = ("velocity", "acceleration")

_LAG_TOL = 1e-9


def lag_samples(delay: float, period: float) -> int:
    """Samples between capture and use: ``ceil(delay / period)`` (the master's timing)."""
    if not (period > 0 and delay >= 0):
        raise ValueError(f"period must be > 0 and delay >= 0, got {period!r}, {delay!r}")
    return int(math.ceil(delay / period - _LAG_TOL))


def plant_matrices(*, tau: float = 0.0, command: str = "velocity", drag_pole: float = 0.0):
    """Continuous ``(A, B)`` of ``[z, v]`` driven by the loop's command.

    ``velocity``: ``dv/dt = (v_cmd - v)/tau - p v``; ``acceleration``: ``dv/dt = u - p v``
    (``p`` = ``drag_pole``, the linearized drag in 1/s).  ``tau = 0`` has no
    continuous form (see :func:`loop_matrices`).
    """
    if command not in COMMANDS:
        raise ValueError(f"command must be one of {COMMANDS}, got {command!r}")
    if command == "velocity":
        if not tau > 0:
            raise ValueError("a velocity loop with tau = 0 has no continuous form")
        return np.array([[0.0, 1.0], [0.0, -1.0 / tau - drag_pole]]), np.array([0.0, 1.0 / tau])
    return np.array([[0.0, 1.0], [0.0, -drag_pole]]), np.array([0.0, 1.0])


def _zoh(A, B, T):
    Phi, Gamma = discretize_zoh(A, np.reshape(B, (-1, 1)), T)
    return Phi, Gamma.ravel()


def loop_matrices(
    z: float,
    *,
    period: float,
    delay: float = 0.0,
    tau: float = 0.0,
    filter_tau: float = 0.0,
    vz: float = 0.0,
    drag_pole: float = 0.0,
    command: str = "velocity",
    plant=None,
):
    """``(M0, b, c)`` of the sampled loop ``X+ = (M0 - K b c) X`` (see the module docstring).

    Parameters
    ----------
    z, vz : float
        Operating point (m, m/s); ``vz = 0`` drops the unobservable height mode.
    period, delay : float
        ``T`` and ``d`` in s; the lag is :func:`lag_samples`.
    tau : float
        Onboard velocity time constant in s (``command="velocity"``; 0: ideal tracking).
    filter_tau : float
        First-order low-pass on theta in s (0: none).
    drag_pole : float
        Linearized drag ``p`` in 1/s.
    command : {"velocity", "acceleration"}
    plant : (A, B), optional
        Continuous matrices of ``[z, v]`` (e.g. from :func:`linearize_fmu`) instead of
        :func:`plant_matrices`.
    """
    if not z > 0:
        raise ValueError(f"z must be > 0 m, got {z!r}")
    if not filter_tau >= 0:
        raise ValueError(f"filter_tau must be >= 0 s, got {filter_tau!r}")
    T = float(period)
    n = lag_samples(delay, T)
    if plant is not None:
        Phi, Gamma = _zoh(np.asarray(plant[0], float), np.asarray(plant[1], float).ravel(), T)
    elif command == "velocity" and tau == 0:
        Phi, Gamma = np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([T, 1.0])  # v = v_cmd at once
    else:
        A, B = plant_matrices(tau=tau, command=command, drag_pole=drag_pole)
        Phi, Gamma = _zoh(A, B, T)
    C = np.array([-vz / z**2, 1.0 / z])
    if vz == 0.0:  # the height mode is unobservable in hover
        Phi, Gamma, C = Phi[1:, 1:], Gamma[1:], C[1:]
    p = Phi.shape[0]
    alpha = 1.0 - math.exp(-T / filter_tau) if filter_tau > 0 else 1.0
    m = max(n, 1)  # registers y_{k-1} .. y_{k-m}
    N = p + m
    M0 = np.zeros((N, N))
    M0[:p, :p] = Phi
    M0[p, :p] = alpha * C  # y_k = (1 - alpha) y_{k-1} + alpha theta_k
    M0[p, p] = 1.0 - alpha
    for j in range(1, m):
        M0[p + j, p + j - 1] = 1.0
    b = np.zeros(N)
    b[:p] = Gamma
    c = np.zeros(N)
    if n == 0:
        c[:p] = alpha * C
        c[p] = 1.0 - alpha
    else:
        c[p + n - 1] = 1.0
    return M0, b, c


def spectral_radius(gain: float, z: float, **loop) -> float:
    """Largest closed-loop pole magnitude of the sampled loop at ``gain`` (keywords: :func:`loop_matrices`)."""
    M0, b, c = loop_matrices(z, **loop)
    return float(np.max(np.abs(np.linalg.eigvals(M0 - gain * np.outer(b, c)))))


@dataclass(frozen=True)
class CriticalGain:
    """The gain at which the sampled loop becomes unstable at one height.

    Attributes
    ----------
    z : float
        Height in m.
    gain : float
        ``K*`` (m for a velocity command, m/s for an acceleration command).
    slope : float
        ``z / K*`` (1 for velocity, s for acceleration).
    lag : int
        Samples between capture and use.
    frequency : float
        Angular frequency of the critical pole pair, ``|arg w| / T`` (rad/s).
    command : str
    """

    z: float
    gain: float
    slope: float
    lag: int
    frequency: float
    command: str

    @property
    def oscillation_period(self) -> float:
        """Period of the oscillation that starts at ``K*`` (s)."""
        return 2 * math.pi / self.frequency if self.frequency > 0 else math.inf


def critical_gain(z: float, **loop) -> CriticalGain:
    """Smallest gain at which the sampled loop's spectral radius reaches 1.

    Keywords as :func:`loop_matrices`.  A geometric scan (factor 1.1) from
    ``1e-2`` of the natural scale (``z`` for velocity, ``z / (T/2 + 2d/pi)`` for
    acceleration) brackets the first crossing; ``brentq`` solves it to ``1e-12``
    relative.

    Example
    -------
    >>> round(critical_gain(2.0, period=0.1, command="acceleration").gain, 9)  # 2 z / T
    40.0
    """
    M0, b, c = loop_matrices(z, **loop)
    bc = np.outer(b, c)

    def margin(k):
        return float(np.max(np.abs(np.linalg.eigvals(M0 - k * bc)))) - 1.0

    command = loop.get("command", "velocity")
    T, d = loop["period"], loop.get("delay", 0.0)
    # natural scale: z for a velocity command; for an acceleration command the
    # limits 2 z / T (no delay) and pi z / (2 d) (long delay) combined
    scale = z if command == "velocity" else z / (T / 2 + 2 * d / math.pi)
    lo = 1e-2 * scale
    if margin(lo) >= 0:
        raise ValueError(f"the loop is not stable at small gains (K = {lo:g}); no critical gain")
    while True:
        hi = lo * 1.1
        if margin(hi) >= 0:
            break
        lo = hi
        if lo > 1e6 * scale:
            raise ValueError("no critical gain below 1e6 times the natural scale")
    k = brentq(margin, lo, hi, xtol=1e-14 * hi, rtol=1e-12)
    poles = np.linalg.eigvals(M0 - k * bc)
    w = poles[np.argmax(np.abs(poles))]
    return CriticalGain(
        z=float(z),
        gain=float(k),
        slope=float(z / k),
        lag=lag_samples(loop.get("delay", 0.0), loop["period"]),
        frequency=abs(float(np.angle(w))) / loop["period"],
        command=command,
    )


def continuous_critical_gain(
    z: float, delay: float, *, tau: float = 0.0, filter_tau: float = 0.0, command: str = "velocity"
) -> tuple[float, float]:
    """``(K*, omega)`` of the continuous loop with a pure delay (Nyquist crossing of -1).

    ``velocity``: ``L(s) = (K/z) e^{-sd} / ((1 + s tau)(1 + s tau_f))``;
    ``acceleration``: ``L(s) = (K/z) e^{-sd} / (s (1 + s tau)(1 + s tau_f))``
    (``tau`` an actuator lag).  Solved for the phase ``-pi`` by ``brentq``;
    for ``tau = tau_f = 0``: ``K* = z`` (velocity) and ``K* = pi z / (2 d)`` (acceleration).
    """
    if command not in COMMANDS:
        raise ValueError(f"command must be one of {COMMANDS}, got {command!r}")
    if not delay > 0:
        raise ValueError("the continuous loop needs a delay > 0")
    target = math.pi if command == "velocity" else math.pi / 2

    def phase(w):
        return w * delay + math.atan(w * tau) + math.atan(w * filter_tau) - target

    w = brentq(phase, 1e-12, target / delay, xtol=1e-15, rtol=1e-14)
    mag = math.hypot(1.0, w * tau) * math.hypot(1.0, w * filter_tau)
    return (z * mag if command == "velocity" else z * w * mag), w


def linearize_fmu(z: float, vz: float = 0.0, *, fmu=None, parameters=None, step: float = 1e-6):
    """``(A, B, vz_cmd_trim)`` of ``VelocityQuadrotor`` at ``(z, vz)`` from the FMU itself.

    FMI 2.0 Model Exchange through FMPy: the trim command makes ``der(vz)`` vanish
    (Newton), then central differences of ``fmi2GetDerivatives`` in the states and
    the input ``vz_cmd``.  ``parameters`` are FMU parameter values (default: the
    FMU's, with gusts and propeller losses as given).  Other states (the onboard loop's
    error integral) are held at 0: ``(A, B)`` is the ``[z, vz]`` block, the whole plant
    while ``vz_integral_gain = 0``.
    """
    from pathlib import Path

    import fmpy

    from ..errors import PycoError
    from ..fmu import FmuSession
    from ..paths import fmu_path

    path = str(fmu or fmu_path("VelocityQuadrotor", 2))
    md = fmpy.read_model_description(path)
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    params = {vrs[k]: float(v) for k, v in (parameters or {}).items()}
    with FmuSession(path, interface="ModelExchange", parameters=params, instance_name="linearize", md=md) as s:
        m = s.fmu
        m.enterContinuousTimeMode()
        order = [d.variable.derivative.name for d in md.derivatives]  # state order
        nx = len(order)

        def f(x, u):
            m.setContinuousStates((fmpy.fmi2.fmi2Real * nx)(*[x.get(n, 0.0) for n in order]), nx)
            m.setReal([vrs["vz_cmd"]], [u])
            d = (fmpy.fmi2.fmi2Real * nx)()
            m.getDerivatives(d, nx)
            return np.array([d[order.index("z")], d[order.index("vz")]])

        x0 = {"z": z, "vz": vz}
        u = vz
        for _ in range(30):  # Newton on der(vz)(u) = 0
            r = f(x0, u)[1]
            drdu = (f(x0, u + step)[1] - f(x0, u - step)[1]) / (2 * step)
            if drdu == 0.0:
                raise PycoError(
                    f"{Path(path).name}: the trim command did not converge at z = {z:g} m: "
                    f"vz_cmd has no effect on der(vz) there (saturated?)"
                )
            du = -r / drdu
            u += du
            if abs(du) < 1e-13:
                break
        else:
            raise PycoError(
                f"{Path(path).name}: the trim command did not converge at z = {z:g} m, vz = {vz:g} m/s "
                f"(last step {du:.3g} m/s, residual der(vz) = {f(x0, u)[1]:.3g} m/s2)"
            )
        A = np.zeros((2, 2))
        for j, name in enumerate(("z", "vz")):
            xp, xm = dict(x0), dict(x0)
            xp[name] += step
            xm[name] -= step
            A[:, j] = (f(xp, u) - f(xm, u)) / (2 * step)
        B = (f(x0, u + step) - f(x0, u - step)) / (2 * step)
    return A, B, u
