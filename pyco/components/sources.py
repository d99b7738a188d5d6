"""Signal sources: constants and a clock.

``Constant`` provides fixed values where a component expects an input (a set
point without a supervisor, x = 0 for a camera above a vertical plant).
``Clock`` outputs its own firing time; run at an observer's period it stamps
each capture, so a receiver behind a delay knows which instant a value is of.
"""

from __future__ import annotations

from .base import Component


class Constant(Component):
    """Outputs the given ``values`` (name -> number) at every sample."""

    inputs = ()

    def __init__(self, name, period, values, *, units=None, offset=0.0):
        super().__init__(name, period, offset)
        self.outputs = tuple(values)
        self._values = tuple(float(v) for v in values.values())
        self.units = dict(units or {})

    def initial_outputs(self):
        return self._values

    def step(self, t, u):
        return self._values


class Clock(Component):
    """Outputs ``stamp``, the time it fired (s)."""

    inputs = ()
    outputs = ("stamp",)
    units = {"stamp": "s"}

    def step(self, t, u):
        return (t,)
