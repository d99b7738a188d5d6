"""Divergence (relative-velocity) controller and the efference copy.

The paper's constant-divergence control law (Section "Relation between control
stability, gain, and height") with an optional integral term::

    e   = theta_ref - theta
    u_z = K e + I * integral(e dt)                     (acceleration command)
    thrust = m (g + u_z)                               (efference copy u_z', N)

For the horizontal loop of the appendix (``axis="x"``) there is no gravity:
``thrust = m u_x``.  The thrust may be saturated to ``[thrust_min,
thrust_max]``; while saturated the integral does not wind up.  ``theta_ref``
and ``gain`` are inputs (from a supervisor and an adaptive gain); unconnected,
they hold the constructor's values.  The output ``stamp`` is the time the
thrust was computed.  Defaults and bounds of the options are those of the
scenario table ``[controller]`` (:class:`pyco.components.options.Controller`).
"""

from __future__ import annotations

import math

from ..constants import G
from ..spec import check_options
from .base import Component
from .options import Controller as _Table


class DivergenceController(Component):
    """P or PI controller on theta with thrust output.

    Inputs ``theta`` (the measurement), ``theta_ref`` and ``gain`` (unconnected:
    the constant values given here); outputs ``u, thrust, error, stamp``.

    Parameters
    ----------
    kind : {"P", "PI"}
    gain : float
        Proportional gain K (the value of the unconnected input ``gain``).
    integral_gain : float
        I (PI only), in 1/s per 1/s.
    theta_ref : float
        Set point in 1/s (the value of the unconnected input ``theta_ref``).
    mass, g : float
        The robot's model of its mass (kg) and gravity (m/s2) for the efference copy.
    axis : {"z", "x"}
    thrust_min, thrust_max : float, optional
        Saturation of the thrust in N.
    """

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "theta": "measured theta",
        "theta_ref": "set point (from a supervisor; unconnected: [controller] theta_ref)",
        "gain": "gain K (from the adaptive gain; unconnected: [controller] gain)",
        "u": "acceleration command u_z",
        "thrust": "thrust m (g + u_z), the efference copy",
        "error": "theta_ref - theta",
        "stamp": "time the thrust was computed",
    }

    inputs = ("theta", "theta_ref", "gain")
    input_units = {"theta": "1/s", "theta_ref": "1/s", "gain": "m/s"}

    units = {"u": "m/s2", "thrust": "N", "error": "1/s", "stamp": "s"}
    outputs = ("u", "thrust", "error", "stamp")

    def __init__(
        self,
        name,
        period,
        *,
        gain,
        kind=_Table.default("kind"),
        integral_gain=_Table.default("integral_gain"),
        theta_ref=_Table.default("theta_ref"),
        mass=1.0,
        g=G,
        axis="z",
        thrust_min=None,
        thrust_max=None,
        offset=0.0,
    ):
        super().__init__(name, period, offset)
        check_options(
            _Table,
            name,
            kind=kind,
            gain=gain,
            integral_gain=integral_gain,
            theta_ref=theta_ref,
            mass=mass,
            thrust_min=thrust_min,
            thrust_max=thrust_max,
        )
        if axis not in ("z", "x"):
            raise ValueError(f"{name}: axis must be 'z' or 'x', got {axis!r}")
        if thrust_min is not None and thrust_max is not None and thrust_min >= thrust_max:
            raise ValueError(f"{name}: thrust_min {thrust_min} >= thrust_max {thrust_max}")
        self.kind = kind
        self.gain = float(gain)
        self.integral_gain = float(integral_gain) if kind == "PI" else 0.0
        self.theta_ref = float(theta_ref)
        self.mass = float(mass)
        self.g = float(g) if axis == "z" else 0.0
        self.axis = axis
        self.thrust_min = -math.inf if thrust_min is None else float(thrust_min)
        self.thrust_max = math.inf if thrust_max is None else float(thrust_max)
        self.input_defaults = {"theta_ref": self.theta_ref, "gain": self.gain}
        self.reset()

    def reset(self):
        super().reset()
        self._integral = 0.0

    def initial_outputs(self):
        return (0.0, self.mass * self.g, 0.0, 0.0)

    def step(self, t, u):
        theta, ref, gain = u
        e = ref - theta
        integral = self._integral + e * self.period  # backward-Euler integral of e
        uz = gain * e + self.integral_gain * integral
        thrust = self.mass * (self.g + uz)
        if thrust > self.thrust_max or thrust < self.thrust_min:
            thrust = min(max(thrust, self.thrust_min), self.thrust_max)
            uz = thrust / self.mass - self.g  # saturated: the integral is not updated
        else:
            self._integral = integral
        return (uz, thrust, e, t)
