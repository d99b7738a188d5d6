"""First-order low-pass filter (the paper's real-world pipeline filters theta) and
the rejection of measurement jumps (:class:`JumpLimiter`).

The exact zero-order-hold discretization of ``tau dy/dt = x - y`` at period T:

    y[k] = y[k-1] + alpha (x[k] - y[k-1]),   alpha = 1 - exp(-T / tau)

``tau = 0`` passes the input through.  The first sample initializes ``y`` to
the input (no start-up transient from zero).
"""

from __future__ import annotations

import math

from .base import Component


class LowPassFilter(Component):
    """First-order low-pass filter with time constant ``tau`` (s).

    Inputs ``x``; outputs ``y``.
    """

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "x": "input",
        "y": "filtered output",
    }

    inputs = ("x",)
    outputs = ("y",)

    def __init__(self, name, period, *, tau, unit="", offset=0.0):
        super().__init__(name, period, offset)
        if not (isinstance(tau, (int, float)) and tau >= 0 and math.isfinite(tau)):
            raise ValueError(f"{name}: tau must be >= 0 s, got {tau!r}")
        self.tau = float(tau)
        self.alpha = 1.0 - math.exp(-self.period / self.tau) if self.tau > 0 else 1.0
        self.units = {"y": unit}
        self.reset()

    def reset(self):
        super().reset()
        self._y = None

    def step(self, t, u):
        x = u[0]
        y = x if self._y is None else self._y + self.alpha * (x - self._y)
        self._y = y
        return (y,)


class JumpLimiter(Component):
    """Rejection of jumps in a measurement (a safeguard of onboard implementations).

    A sample ``x[k]`` that differs from the last accepted value ``y[k-1]`` by
    more than ``jump_max`` is rejected: the output moves ``jump_step`` towards
    it instead (``jump_step = 0`` holds the previous value)::

        y[k] = x[k]                                   if |x[k] - y[k-1]| <= jump_max
        y[k] = y[k-1] + jump_step sign(x[k] - y[k-1])  otherwise

    Holding alone would lock the output out of a genuine change larger than
    ``jump_max``; a step of, for example, ``jump_max / 2`` (the author's onboard code)
    follows it at that rate.  The first sample is accepted.  Output ``rejected``
    is 1 for a rejected sample, else 0.

    Inputs ``x``; outputs ``y, rejected``.
    """

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "x": "measurement",
        "y": "accepted (or stepped) measurement",
        "rejected": "1 for a rejected sample, else 0",
    }

    inputs = ("x",)
    outputs = ("y", "rejected")

    def __init__(self, name, period, *, jump_max, jump_step=0.0, unit="", offset=0.0):
        super().__init__(name, period, offset)
        if not (isinstance(jump_max, (int, float)) and 0 < jump_max < math.inf):
            raise ValueError(f"{name}: jump_max must be > 0, got {jump_max!r}")
        if not (isinstance(jump_step, (int, float)) and 0 <= jump_step < jump_max):
            raise ValueError(f"{name}: jump_step must be >= 0 and < jump_max ({jump_max}), got {jump_step!r}")
        self.jump_max = float(jump_max)
        self.jump_step = float(jump_step)
        self.units = {"y": unit, "rejected": "1"}
        self.reset()

    def reset(self):
        super().reset()
        self._y = None

    def step(self, t, u):
        x = u[0]
        y = self._y
        if y is None or abs(x - y) <= self.jump_max:
            self._y = x
            return (x, 0.0)
        y = y + math.copysign(self.jump_step, x - y)
        self._y = y
        return (y, 1.0)
