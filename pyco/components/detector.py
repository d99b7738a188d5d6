"""Oscillation detector (the paper's detection of self-induced oscillations).

Fires at the first sample where both ``cov(thrust, theta) > cov_threshold`` and
``theta > theta_threshold`` (paper: 0.01 for both; 0.1 for the covariance in
gusty wind).  A positive theta means the robot goes *up* during a descent, and
a positive covariance means it thrusts less when it descends too fast: together
they mark the onset of the loop's self-induced oscillation.  The detection is
recorded as an event with the time, the true height and the gain; with
``stop=True`` the run stops (``stop_reason = "detector"``).
"""
from __future__ import annotations

from .base import Component


class OscillationDetector(Component):
    """Inputs ``cov, theta, z`` and ``gain`` (z and gain are recorded, not used; with
    ``gain_input=False`` the constant ``gain`` is recorded); output ``detected``."""

    outputs = ("detected",)
    units = {"detected": "1"}

    def __init__(self, name, period, *, cov_threshold=0.01, theta_threshold=0.01, stop=True,
                 gain_input=True, gain=float("nan"), offset=0.0):
        super().__init__(name, period, offset)
        self.inputs = ("cov", "theta", "z", "gain") if gain_input else ("cov", "theta", "z")
        self.gain = float(gain)
        self.cov_threshold = float(cov_threshold)
        self.theta_threshold = float(theta_threshold)
        self.stop = bool(stop)
        self.reset()

    def reset(self):
        super().reset()
        self._detected = False

    def step(self, t, u):
        if not self._detected and u[0] > self.cov_threshold and u[1] > self.theta_threshold:
            self._detected = True
            self.events.append((t, "detection", {"height": u[2], "gain": u[3] if len(u) > 3 else self.gain, "cov": u[0], "theta": u[1]}))
            if self.stop:
                self.stop_request = "detector"
        return (1.0 if self._detected else 0.0,)
