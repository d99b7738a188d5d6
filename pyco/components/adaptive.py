"""Adaptive gain: keep the loop on the edge of oscillation.

The paper's outer loop (Section "Distance Estimation in Hover", Eqs. for K_z
and K_z')::

    e_cov(t) = cov_ref - cov(t)
    K(t)     = K'(t) + P K'(t) e_cov(t)          (gain used by the inner loop)
    K'(t+T)  = K'(t) + I K'(t) e_cov(t)          (gain state)

P and I are relative to the current gain state, so that the gain changes faster
at large heights.  Options beyond the paper, off by default: ``error_clip``
limits |e_cov| (onboard implementations clip it to |cov_ref|); ``error_max``
bounds e_cov from above only -- ``error_max = cov_ref`` counts a negative
covariance as zero (no oscillation), which keeps the gain from running away
when, far beyond the edge, the oscillation changes mode and the covariance
changes sign; ``gain_min``/``gain_max`` bound K'.  Defaults and bounds are
those of the scenario table ``[adaptive]`` (:class:`pyco.scenario.schema.Adaptive`).
"""
from __future__ import annotations

import math

from ..scenario.schema import Adaptive as _Table
from ..scenario.schema import check_options
from .base import Component


class AdaptiveGain(Component):
    """Inputs ``cov``, ``cov_ref`` and ``i`` (the last two, unconnected, hold the
    constructor's ``cov_ref`` and ``i``); outputs ``gain, gain_state, cov_error``."""

    inputs = ("cov", "cov_ref", "i")
    input_units = {"cov": "N/s", "cov_ref": "N/s", "i": "s/N"}
    outputs = ("gain", "gain_state", "cov_error")
    units = {"gain": "m/s", "gain_state": "m/s", "cov_error": "N/s"}

    def __init__(self, name, period, *, gain0, p, i, cov_ref=_Table.default("cov_ref"),
                 error_clip=None, error_max=None, gain_min=_Table.default("gain_min"), gain_max=None,
                 offset=0.0):
        super().__init__(name, period, offset)
        if not (isinstance(gain0, (int, float)) and 0 < gain0 < math.inf):
            raise ValueError(f"{name}: gain0 must be > 0, got {gain0!r}")
        check_options(_Table, name, p=p, i=i, cov_ref=cov_ref, error_clip=error_clip, error_max=error_max,
                      gain_min=gain_min, gain_max=gain_max)
        gain_max = math.inf if gain_max is None else gain_max
        if not gain_min < gain_max:
            raise ValueError(f"{name}: gain_min {gain_min} >= gain_max {gain_max}")
        self.gain0 = float(gain0)
        self.p = float(p)
        self.i = float(i)
        self.cov_ref = float(cov_ref)
        self.error_clip = None if error_clip is None else float(error_clip)
        self.error_max = math.inf if error_max is None else float(error_max)
        self.gain_min = float(gain_min)
        self.gain_max = float(gain_max)
        self.input_defaults = {"cov_ref": self.cov_ref, "i": self.i}
        self.reset()

    def reset(self):
        super().reset()
        self._state = self.gain0

    def initial_outputs(self):
        return (self.gain0, self.gain0, 0.0)

    def step(self, t, u):
        cov, ref, i = u
        e = ref - cov
        if self.error_clip is not None:
            e = min(max(e, -self.error_clip), self.error_clip)
        if e > self.error_max:
            e = self.error_max
        k_state = self._state
        gain = k_state + self.p * k_state * e
        self._state = min(max(k_state + i * k_state * e, self.gain_min), self.gain_max)
        return (gain, k_state, e)
