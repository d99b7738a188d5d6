"""Covariance monitor: cov(thrust, theta) over the last N samples.

The paper (Section "Detection of Self-Induced Oscillations") detects the onset of
self-induced oscillations with the covariance of the efference copy u_z' (thrust)
and theta_z over the previous 20 time steps.  Which thrust is paired with which
theta matters, and three methods are offered:

``aligned`` (default)
    Each thrust is paired with the measurement of the physical instant it acts
    on, which reaches the robot one transport delay later (the receiver knows
    the capture time from the observer's ``stamp``): the thrust held over
    ``[t, t + T)`` with the theta captured ``offset`` periods after ``t`` --
    by default ``offset = 1``, the end of its hold interval, the first
    measurement that reflects it.  While the loop tracks its set point, thrust
    reacts to old measurements and the covariance is a small negative number;
    at the onset of oscillation the delayed reaction is in phase with theta and
    the covariance turns positive -- the paper's detection signal.  (With
    ``offset = 0``, the thrust and theta of the same instant, the covariance
    stays about zero at the edge of oscillation: theta integrates the thrust,
    which puts the two 90 degrees apart, and the hold's half-sample lag makes
    it slightly negative.)
``current``
    Each thrust with the measurement it was computed from (the latest one the
    controller saw).  With a P controller ``thrust = m (g + K (theta_ref -
    theta))``, so this covariance is ``-m K var(theta)`` -- never positive; it
    measures the excitation, not the phase.
``theta_past``
    cov(theta[k - lag], theta[k]) of the measurements the controller sees, as
    some onboard implementations do (no thrust needed); ``lag`` defaults to one
    sample.

The covariance is the sample covariance (1/(N-1), as ``numpy.cov`` and
Matlab's ``cov``) of the last ``window`` pairs; it is 0 until ``window`` pairs
exist.  The thrust reaches the monitor through a connection delayed by one
control period (the monitor uses past thrusts only), which breaks the loop
thrust -> covariance -> adaptive gain -> thrust.
"""

from __future__ import annotations

from collections import deque

from ..spec import check_options
from .base import Component
from .options import Covariance as _Table

METHODS = ("aligned", "current", "theta_past")


def sample_cov(xs, ys) -> float:
    """Sample covariance (1/(n-1)) of two equal-length sequences."""
    n = len(xs)
    mx = sum(xs) / n
    my = sum(ys) / n
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / (n - 1)


class CovarianceMonitor(Component):
    """cov(thrust, theta) over the last ``window`` pairs.

    Inputs ``thrust``, ``thrust_stamp`` (when the thrust was computed),
    ``theta`` (the delayed measurement) and ``theta_stamp`` (when it was
    captured).  ``aligned`` uses all four; ``current`` does not use
    ``theta_stamp`` and ``theta_past`` uses ``theta`` only: the inputs a method
    does not use may be left unconnected.  ``pairing_offset`` (aligned): the
    theta captured this many periods after the thrust.  Outputs ``cov`` and
    ``pairs`` (pairs in the window).  Defaults and bounds are those of the
    scenario table ``[covariance]`` (:class:`pyco.components.options.Covariance`).
    """

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "thrust": "efference copy: thrust in N (a velocity loop: vz_cmd in m/s)",
        "thrust_stamp": "time the thrust was computed",
        "theta": "measured theta",
        "theta_stamp": "time theta was captured",
        "cov": "sample covariance of the window: N/s (a velocity loop: m/s2; theta_past: 1/s2)",
        "pairs": "pairs in the window",
    }

    inputs = ("thrust", "thrust_stamp", "theta", "theta_stamp")

    outputs = ("cov", "pairs")
    units = {"cov": "N/s", "pairs": "1"}

    def __init__(
        self,
        name,
        period,
        *,
        window=_Table.default("window"),
        method=_Table.default("method"),
        lag=_Table.default("lag"),
        pairing_offset=_Table.default("pairing_offset"),
        offset=0.0,
    ):
        super().__init__(name, period, offset)
        check_options(_Table, name, window=window, method=method, lag=lag, pairing_offset=pairing_offset)
        self.pairing_offset = pairing_offset
        self._shift = pairing_offset * self.period if method == "aligned" else 0.0
        self.window = window
        self.method = method
        self.lag = lag
        if method == "aligned":
            self.input_defaults = {}
        elif method == "current":
            self.input_defaults = {"theta_stamp": 0.0}
        else:
            self.input_defaults = {"thrust": 0.0, "thrust_stamp": 0.0, "theta_stamp": 0.0}
            self.units = {"cov": "1/s2", "pairs": "1"}
        self.reset()

    def reset(self):
        super().reset()
        self._xs: deque[float] = deque(maxlen=self.window)
        self._ys: deque[float] = deque(maxlen=self.window)
        self._thrusts: deque[tuple[float, float]] = deque(maxlen=4096)  # (stamp, thrust)
        self._pending: deque[tuple[float, float]] = deque()  # (stamp, theta) waiting for the thrust of that instant
        self._last_theta_stamp = None
        self._hist: deque[float] = deque(maxlen=self.lag + 1)

    def _pair(self):
        th = self._thrusts
        pend = self._pending
        while pend and th and th[-1][0] >= pend[0][0] - self._shift - 1e-9:
            s, theta = pend.popleft()
            # the thrust applied at s - shift: the latest one computed at or before it
            s_thrust = s - self._shift + 1e-9
            thrust = None
            for stamp, value in reversed(th):
                if stamp <= s_thrust:
                    thrust = value
                    break
            if thrust is not None:
                self._xs.append(thrust)
                self._ys.append(theta)

    def step(self, t, u):
        thrust, tstamp, theta, theta_stamp = u
        if self.method == "theta_past":
            self._hist.append(theta)
            if len(self._hist) > self.lag:
                self._xs.append(self._hist[0])
                self._ys.append(theta)
        else:
            if not self._thrusts or tstamp > self._thrusts[-1][0]:
                self._thrusts.append((tstamp, thrust))
            stamp = theta_stamp if self.method == "aligned" else t
            if self._last_theta_stamp is None or stamp > self._last_theta_stamp:
                self._pending.append((stamp, theta))
                self._last_theta_stamp = stamp
            self._pair()
        n = len(self._xs)
        if n < self.window:
            return (0.0, float(n))
        return (sample_cov(self._xs, self._ys), float(n))
