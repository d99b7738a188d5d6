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

from ..events import DETECTION
from ..spec import check_options
from .base import Component
from .options import Detector as _Table


class OscillationDetector(Component):
    """Inputs ``cov, theta, z, gain`` (z and gain are recorded in the detection event,
    not used; unconnected, ``gain`` holds the constructor's value); output ``detected``."""

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "cov": "covariance",
        "theta": "measured theta",
        "z": "true height (recorded at the detection)",
        "gain": "gain (recorded at the detection; unconnected: [controller] gain)",
        "detected": "1 from the detection on",
    }

    inputs = ("cov", "theta", "z", "gain")
    input_units = {"cov": "N/s", "theta": "1/s", "z": "m", "gain": "m/s"}

    outputs = ("detected",)
    units = {"detected": "1"}

    def __init__(
        self,
        name,
        period,
        *,
        cov_threshold=_Table.default("cov_threshold"),
        theta_threshold=_Table.default("theta_threshold"),
        stop=_Table.default("stop"),
        gain=float("nan"),
        offset=0.0,
    ):
        super().__init__(name, period, offset)
        check_options(_Table, name, cov_threshold=cov_threshold, theta_threshold=theta_threshold, stop=stop)
        self.gain = float(gain)
        self.input_defaults = {"gain": self.gain}
        self.cov_threshold = float(cov_threshold)
        self.theta_threshold = float(theta_threshold)
        self.stop = bool(stop)
        self.reset()

    def reset(self):
        super().reset()
        self._detected = False

    def step(self, t, u):
        cov, theta, z, gain = u
        if not self._detected and cov > self.cov_threshold and theta > self.theta_threshold:
            self._detected = True
            self.events.append((t, DETECTION, {"height": z, "gain": gain, "cov": cov, "theta": theta}))
            if self.stop:
                self.stop_request = "detector"
        return (1.0 if self._detected else 0.0,)
