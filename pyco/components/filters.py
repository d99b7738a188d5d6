"""First-order low-pass filter (the paper's real-world pipeline filters theta).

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
