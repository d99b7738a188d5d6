"""Velocity-command controller of the paper's robot experiments.

The AR drone of the section "Real-world Experiments" is not thrust-controlled:
the offboard laptop sends a vertical velocity command::

    e     = theta_ref - theta
    vz_cmd = K e                      (m/s; the efference copy v_z')

and the drone's onboard loop tracks it (``VelocityQuadrotor``).  The paper
saturates the command at ``|v_z'| = 0.75 m/s``.  The saturation belongs to the
vehicle's command interface, so it is a parameter of the plant
(``vz_cmd_max``); this controller applies the same bound to its output only so
that its efference copy is the command the vehicle acts on -- pass the plant's
value (``FmuPlant.parameter("vz_cmd_max")``), not a second default.  With
``vz_cmd_max=None`` the output is not limited (the plant still is).

The gain ``K`` is in m (m/s per 1/s).  ``theta_ref`` and ``gain`` are inputs
(supervisor, adaptive gain); unconnected, they hold the constructor's values.
The output ``stamp`` is the time the command was computed, which the
covariance monitor pairs by.
"""

from __future__ import annotations

import math

from ..spec import check_options
from .base import Component
from .options import Controller as _Table


class VelocityController(Component):
    """P controller on theta with a vertical velocity command output.

    Parameters
    ----------
    name, period, offset : see :class:`~pyco.components.base.Component`
    gain : float
        K in m (the value of the unconnected input ``gain``).
    theta_ref : float
        Set point in 1/s (the value of the unconnected input ``theta_ref``).
    vz_cmd_max : float or None
        Saturation of the command magnitude in m/s (the plant's ``vz_cmd_max``).

    Inputs ``theta``, ``theta_ref``, ``gain``; outputs ``vz_cmd`` (m/s),
    ``error`` (1/s), ``stamp`` (s).
    """

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "theta": "measured theta",
        "theta_ref": "set point (unconnected: [controller] theta_ref)",
        "gain": "gain K (unconnected: [controller] gain)",
        "vz_cmd": "vertical velocity command, the efference copy",
        "error": "theta_ref - theta",
        "stamp": "time the command was computed",
    }

    inputs = ("theta", "theta_ref", "gain")
    input_units = {"theta": "1/s", "theta_ref": "1/s", "gain": "m"}
    outputs = ("vz_cmd", "error", "stamp")
    units = {"vz_cmd": "m/s", "error": "1/s", "stamp": "s"}

    def __init__(self, name, period, *, gain, theta_ref=_Table.default("theta_ref"), vz_cmd_max=None, offset=0.0):
        super().__init__(name, period, offset)
        check_options(_Table, name, gain=gain, theta_ref=theta_ref)
        if vz_cmd_max is not None and not (vz_cmd_max > 0 and math.isfinite(vz_cmd_max)):
            raise ValueError(f"{name}: vz_cmd_max must be a positive number of m/s or None, got {vz_cmd_max!r}")
        self.gain = float(gain)
        self.theta_ref = float(theta_ref)
        self.vz_cmd_max = math.inf if vz_cmd_max is None else float(vz_cmd_max)
        self.input_defaults = {"theta_ref": self.theta_ref, "gain": self.gain}
        self.reset()

    def step(self, t, u):
        theta, ref, gain = u
        e = ref - theta
        v = gain * e
        lim = self.vz_cmd_max
        if v > lim:
            v = lim
        elif v < -lim:
            v = -lim
        return (v, e, t)
