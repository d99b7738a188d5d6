"""Height estimators compared in the paper.

``ThrustHeightEstimator`` -- van Breugel's thrust-based estimate (Eq. 6): in a
perfect constant-divergence landing (theta = -c^2, d theta/dt = 0) the
acceleration command is proportional to the height::

    z_hat = u_z / c^4,   u_z = thrust / m - g

It is undefined in hover (c = 0): the estimate is then held (0 before the
first valid value) and ``valid`` is 0.

``GainHeightEstimator`` -- the stability-based estimate: on the edge of
oscillation the gain is proportional to the height, ``z_hat = a K + b``.  The
factor belongs to the loop (period, delay, covariance window and set point), so
``a, b`` have no default: they come from a calibration of the same loop
(:mod:`pyco.calibration`, ``pyco calibrate``) or are given by hand.
"""

from __future__ import annotations

from ..constants import G
from ..spec import check_options
from .base import Component
from .options import Estimators as _Table


class ThrustHeightEstimator(Component):
    """Inputs ``thrust, theta_ref`` (unconnected, ``theta_ref`` holds the constructor's value);
    outputs ``z_hat, valid``."""

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "thrust": "thrust",
        "theta_ref": "set point -c^2",
        "z_hat": "height estimate",
        "valid": "1 while c^2 > min_c2",
    }

    inputs = ("thrust", "theta_ref")
    input_units = {"thrust": "N", "theta_ref": "1/s"}
    outputs = ("z_hat", "valid")
    units = {"z_hat": "m", "valid": "1"}

    def __init__(self, name, period, *, mass=1.0, g=G, min_c2=1e-6, theta_ref=0.0, offset=0.0):
        super().__init__(name, period, offset)
        self.input_defaults = {"theta_ref": float(theta_ref)}
        if not mass > 0:
            raise ValueError(f"{name}: mass must be > 0 kg, got {mass!r}")
        self.mass = float(mass)
        self.g = float(g)
        self.min_c2 = float(min_c2)
        self.reset()

    def reset(self):
        super().reset()
        self._z = 0.0

    def step(self, t, u):
        thrust, theta_ref = u
        c2 = -theta_ref
        if c2 <= self.min_c2:
            return (self._z, 0.0)
        self._z = (thrust / self.mass - self.g) / (c2 * c2)
        return (self._z, 1.0)


class GainHeightEstimator(Component):
    """Input ``gain``; output ``z_hat = a gain + b`` (``a`` in s, ``b`` in m, both required)."""

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "gain": "gain of the loop",
        "z_hat": "height estimate",
    }

    inputs = ("gain",)
    outputs = ("z_hat",)
    units = {"z_hat": "m"}

    def __init__(self, name, period, *, a, b, offset=0.0):
        super().__init__(name, period, offset)
        if a is None or b is None:
            raise ValueError(f"{name}: a and b are required (a calibration of this loop), got a={a!r}, b={b!r}")
        check_options(_Table, name, gain_a=a, gain_b=b)
        self.a = float(a)
        self.b = float(b)

    def step(self, t, u):
        return (self.a * u[0] + self.b,)
