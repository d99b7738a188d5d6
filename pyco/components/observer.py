"""Ideal optical-flow observer: the true relative velocities plus seeded noise.

Implements the paper's visual observables (Eq. 1 and the appendix):

    theta_z = v_z / z        (relative vertical velocity, minus the divergence D)
    theta_x = v_x / z        (ventral flow, planar plant only)

each with additive zero-mean Gaussian noise of standard deviation ``noise_std``
drawn from ``numpy.random.default_rng(seed)``.  The output ``stamp`` is the
time the observation was taken, so that a receiver behind a transport delay
knows which physical instant a value belongs to.
"""

from __future__ import annotations

import numpy as np

from ..spec import check_options
from .base import Component
from .options import Observer as _Table

_BLOCK = 4096


class IdealObserver(Component):
    """Observer of ``theta_z`` (and ``theta_x`` with ``planar=True``).

    Parameters
    ----------
    name, period, offset : see :class:`~pyco.components.base.Component`
    noise_std : float
        Standard deviation of the additive Gaussian noise in 1/s (default 0).
    seed : int
        Seed of the noise generator.
    planar : bool
        Also observe ``theta_x = vx / z`` (inputs ``z, vz, vx``).
    """

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "z": "height",
        "vz": "vertical velocity",
        "vx": "horizontal velocity",
        "theta_z": "relative vertical velocity vz / z plus noise",
        "theta_x": "ventral flow vx / z plus noise (planar; else 0)",
        "stamp": "time the observation was taken",
    }

    #: every input and output it can have (an instance that is not ``planar`` has no ``vx``, ``theta_x``)
    inputs: tuple[str, ...] = ("z", "vz", "vx")
    outputs: tuple[str, ...] = ("theta_z", "theta_x", "stamp")
    units = {"theta_z": "1/s", "theta_x": "1/s", "stamp": "s"}

    def __init__(self, name, period, *, noise_std=_Table.default("noise_std"), seed=0, planar=False, offset=0.0):
        super().__init__(name, period, offset)
        check_options(_Table, name, noise_std=noise_std)
        self.noise_std = float(noise_std)
        self.seed = int(seed)
        self.planar = bool(planar)
        self.inputs = ("z", "vz", "vx") if planar else ("z", "vz")
        self.outputs = ("theta_z", "theta_x", "stamp") if planar else ("theta_z", "stamp")
        self.reset()

    def reset(self):
        super().reset()
        self._rng = np.random.default_rng(self.seed)
        self._noise = []

    def _draw(self):
        if not self._noise:
            self._noise = (self._rng.standard_normal(_BLOCK) * self.noise_std).tolist()[::-1]
        return self._noise.pop()

    def step(self, t, u):
        z = u[0]
        tz = u[1] / z
        if self.noise_std:
            tz += self._draw()
        if self.planar:
            tx = u[2] / z
            if self.noise_std:
                tx += self._draw()
            return (tz, tx, t)
        return (tz, t)
