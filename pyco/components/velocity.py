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

The gain ``K`` is in m (m/s per 1/s).  ``theta_ref`` and ``gain`` are constants
or inputs (supervisor, adaptive gain); the output ``stamp`` is the time the
command was computed, which the covariance monitor pairs by.
"""
from __future__ import annotations

import math

from .base import Component


class VelocityController(Component):
    """P controller on theta with a vertical velocity command output.

    Parameters
    ----------
    name, period, offset : see :class:`~pyco.components.base.Component`
    gain : float
        K in m (used when ``gain_input`` is False).
    theta_ref : float
        Set point in 1/s (used when ``theta_ref_input`` is False).
    vz_cmd_max : float or None
        Saturation of the command magnitude in m/s (the plant's ``vz_cmd_max``).
    gain_input, theta_ref_input : bool
        Read the gain / set point from inputs ``gain`` / ``theta_ref``.

    Inputs ``theta`` (then ``theta_ref``, ``gain`` when enabled); outputs
    ``vz_cmd`` (m/s), ``error`` (1/s), ``stamp`` (s).
    """

    outputs = ("vz_cmd", "error", "stamp")
    units = {"vz_cmd": "m/s", "error": "1/s", "stamp": "s"}

    def __init__(self, name, period, *, gain=1.0, theta_ref=0.0, vz_cmd_max=None,
                 gain_input=False, theta_ref_input=False, offset=0.0):
        super().__init__(name, period, offset)
        if vz_cmd_max is not None and not (vz_cmd_max > 0 and math.isfinite(vz_cmd_max)):
            raise ValueError(f"{name}: vz_cmd_max must be a positive number of m/s or None, "
                             f"got {vz_cmd_max!r}")
        self.gain = float(gain)
        self.theta_ref = float(theta_ref)
        self.vz_cmd_max = math.inf if vz_cmd_max is None else float(vz_cmd_max)
        self.gain_input = bool(gain_input)
        self.theta_ref_input = bool(theta_ref_input)
        self.inputs = ("theta",) + (("theta_ref",) if theta_ref_input else ()) \
            + (("gain",) if gain_input else ())
        self.reset()

    def step(self, t, u):
        k = 1
        if self.theta_ref_input:
            ref = u[k]
            k += 1
        else:
            ref = self.theta_ref
        gain = u[k] if self.gain_input else self.gain
        e = ref - u[0]
        v = gain * e
        lim = self.vz_cmd_max
        if v > lim:
            v = lim
        elif v < -lim:
            v = -lim
        return (v, e, t)
