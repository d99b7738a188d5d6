"""Adaptive gain: keep the loop on the edge of oscillation.

The paper's outer loop (Section "Distance Estimation in Hover", Eqs. for K_z
and K_z')::

    e_cov(t) = cov_ref - cov(t)
    K(t)     = K'(t) + P K'(t) e_cov(t)          (gain used by the inner loop)
    K'(t+T)  = K'(t) + I K'(t) e_cov(t)          (gain state)

P and I are relative to the current gain state, so that the gain changes faster
at large heights.  Options beyond the paper, off by default (so that the law is
the published one): ``error_clip`` limits |e_cov|; ``error_max`` bounds e_cov
from above only -- ``error_max = cov_ref`` counts a negative covariance as zero
(no oscillation), which keeps the gain from running away when, far beyond the
edge, the oscillation changes mode and the covariance changes sign;
``error_min`` bounds e_cov from below only, the side that lowers the gain
(``error_min = -|cov_ref|`` is the author's onboard clip: a covariance far
beyond its set point lowers the gain by at most ``I |cov_ref|`` per period and
the gain used stays ``K >= K' (1 - P |cov_ref|)``); ``gain_min``/``gain_max``
bound the state K'; ``used_gain_min`` floors the gain used K, so that no
covariance error, however large, flips the sign of the loop (without it
``K = K'(1 + P e)`` is negative once ``e < -1/P``).  The order is: clip e
(error_clip, then error_max, then error_min), form K and K', bound K' to
[gain_min, gain_max] and K to at least used_gain_min.  Defaults and bounds are
those of the scenario table ``[adaptive]`` (:class:`pyco.components.options.Adaptive`).

Feed-forward of the descent (``feedforward``, off by default).  The edge gain
is proportional to the height, and in a landing at ``theta = theta_ref`` (= -c^2)
the height falls as ``z(t) = z(t0) exp(theta_ref (t - t0))``; the paper's law
can only follow that through a persistent covariance error (``I |e_cov| >= c^2 T``),
so the gain lags the descent and the (K, z) relation bends.  With the
feed-forward the gain state is multiplied by ``exp(theta_ref T)`` each period::

    K'(t+T) = K'(t) (1 + I e_cov(t)) exp(theta_ref(t) T)

and the covariance loop only corrects on top.  ``theta_ref`` is an input (the
loop's current set point, wired from the supervisor), 0 when unconnected.

Covariance loop off (input ``adapt`` < 0.5, default 1): e_cov is not used,
``K = K'`` and ``K'(t+T) = K'(t) exp(theta_ref(t) T)`` -- the exponential-gain
landing of Ho, de Croon et al. (Paparazzi's ``optical_flow_landing``):
after the hover has found the edge gain K_h, ``K(t) = K_h exp(theta* (t - t_l))``
(with a set-point ramp, the exponent is the integral of the ramped set point,
which is what the height follows).
"""

from __future__ import annotations

import math

from ..spec import check_options
from .base import Component
from .options import Adaptive as _Table


class AdaptiveGain(Component):
    """Inputs ``cov``, ``cov_ref``, ``i``, ``theta_ref`` and ``adapt`` (unconnected,
    ``cov_ref`` and ``i`` hold the constructor's values, ``theta_ref`` the
    constructor's ``theta_ref`` (0) and ``adapt`` 1); outputs ``gain, gain_state, cov_error``."""

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "cov": "covariance (thrust loop; a velocity loop: m/s2)",
        "cov_ref": "covariance set point (unconnected: [adaptive] cov_ref)",
        "i": "I of the outer loop (unconnected: [adaptive] i)",
        "theta_ref": "the loop's set point, for the feed-forward (unconnected: [controller] theta_ref)",
        "adapt": "covariance loop on (>= 0.5) or off (the exponential descent)",
        "gain": "gain K used by the loop",
        "gain_state": "gain state K'",
        "cov_error": "covariance error after the safeguards",
    }

    inputs = ("cov", "cov_ref", "i", "theta_ref", "adapt")
    input_units = {"cov": "N/s", "cov_ref": "N/s", "i": "s/N", "theta_ref": "1/s", "adapt": "1"}
    outputs = ("gain", "gain_state", "cov_error")
    units = {"gain": "m/s", "gain_state": "m/s", "cov_error": "N/s"}

    def __init__(
        self,
        name,
        period,
        *,
        gain0,
        p,
        i,
        cov_ref=_Table.default("cov_ref"),
        error_clip=None,
        error_max=None,
        error_min=None,
        gain_min=_Table.default("gain_min"),
        used_gain_min=None,
        gain_max=None,
        feedforward=_Table.default("feedforward"),
        theta_ref=0.0,
        offset=0.0,
    ):
        super().__init__(name, period, offset)
        if not (isinstance(gain0, (int, float)) and 0 < gain0 < math.inf):
            raise ValueError(f"{name}: gain0 must be > 0, got {gain0!r}")
        check_options(
            _Table,
            name,
            p=p,
            i=i,
            cov_ref=cov_ref,
            error_clip=error_clip,
            error_max=error_max,
            error_min=error_min,
            gain_min=gain_min,
            used_gain_min=used_gain_min,
            gain_max=gain_max,
            feedforward=feedforward,
        )
        if not (isinstance(theta_ref, (int, float)) and math.isfinite(theta_ref)):
            raise ValueError(f"{name}: theta_ref must be a finite number, got {theta_ref!r}")
        gain_max = math.inf if gain_max is None else gain_max
        if not gain_min < gain_max:
            raise ValueError(f"{name}: gain_min {gain_min} >= gain_max {gain_max}")
        self.gain0 = float(gain0)
        self.p = float(p)
        self.i = float(i)
        self.cov_ref = float(cov_ref)
        self.error_clip = None if error_clip is None else float(error_clip)
        self.error_max = math.inf if error_max is None else float(error_max)
        self.error_min = -math.inf if error_min is None else float(error_min)
        if not self.error_min <= self.error_max:
            raise ValueError(f"{name}: error_min {error_min} > error_max {error_max}")
        self.used_gain_min = -math.inf if used_gain_min is None else float(used_gain_min)
        self.gain_min = float(gain_min)
        self.gain_max = float(gain_max)
        self.feedforward = bool(feedforward)
        self.input_defaults = {"cov_ref": self.cov_ref, "i": self.i, "theta_ref": float(theta_ref), "adapt": 1.0}
        self.reset()

    def reset(self):
        super().reset()
        self._state = self.gain0

    def initial_outputs(self):
        return (self.gain0, self.gain0, 0.0)

    def step(self, t, u):
        cov, ref, i, theta_ref, adapt = u
        k_state = self._state
        e = ref - cov
        if self.error_clip is not None:
            e = min(max(e, -self.error_clip), self.error_clip)
        if e > self.error_max:
            e = self.error_max
        if e < self.error_min:
            e = self.error_min
        if adapt < 0.5:  # covariance loop off (e only reported): the exponential schedule of the descent
            self._state = min(max(k_state * math.exp(theta_ref * self.period), self.gain_min), self.gain_max)
            return (k_state, k_state, e)
        gain = max(k_state + self.p * k_state * e, self.used_gain_min)
        new = k_state + i * k_state * e
        if self.feedforward:
            new *= math.exp(theta_ref * self.period)
        self._state = min(max(new, self.gain_min), self.gain_max)
        return (gain, k_state, e)
