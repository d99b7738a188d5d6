"""Supervisor of the stability-based landing: hover, landing, final landing.

The paper's strategy of landing on the edge of oscillation (Section "Distance
Estimation During Landing"):

``hover`` (phase 0)
    ``theta_ref = 0`` while the adaptive gain raises the gain until the
    covariance reaches its hover set point ``hover_cov_ref``.  The phase ends
    when ``|cov_ref - cov| < epsilon`` (the paper's hover criterion, 0.005), or,
    with ``start_cov`` set, when ``cov >= start_cov`` (the paper's simulated
    landings start once the hover covariance reaches 0.2).  Without a landing
    phase the run then stops with ``stop_reason = "converged"``.
``landing`` (phase 1)
    ``theta_ref = landing_theta_ref`` (= -c^2) and ``cov_ref = landing_cov_ref``.
    The set point is ramped linearly over ``ramp_time`` seconds (onboard
    implementations do this: a step excites a transient while the gain sits
    near its critical value).  The outer loop's integral gain can be raised
    for the landing (``landing_i``): to follow a descent at theta = -c^2 the
    gain must fall by c^2 per second, which the adaptive law can only do with
    ``I |e_cov| >= c^2 T``.
    ``landing_method = "exponential"`` (Ho, de Croon et al.; Paparazzi's
    ``optical_flow_landing`` has it beside the adaptive one): the covariance
    loop is switched off for the descent (output ``adapt = 0``) and the
    adaptive gain schedules ``K(t) = K_h exp(theta* (t - t_landing))`` from the
    edge gain K_h found by the hover (see :mod:`pyco.components.adaptive`).
``final_landing`` (phase 2)
    Entered when the gain drops to ``gain_min`` or an oscillation is detected
    (input ``detected``); the run stops with ``stop_reason = "final_landing"``.

Convergence of the hover (the end of phase 0 without ``start_cov``) needs
more than one sample near the set point, since the covariance also crosses its
set point inside a growing oscillation.  On the edge the covariance of a short
window is itself noisy (sample to sample its error scatters by about 0.03 around
a set point of 0.05 in the ideal hover, far beyond the paper's epsilon = 0.005),
so the test is on its mean over the oscillation: over the last ``hold_time``
seconds the mean covariance error of the whole hold and of each of its halves
is within ``epsilon`` (a covariance that holds its set point, not one that grows
or falls through it: a growing oscillation's two halves differ), the gain's
range is within ``gain_tolerance`` of its mean (the outer loop has
settled), and the mean measured theta is within ``theta_tolerance`` of 0 (the
robot hovers rather than climbs or sinks).  A ``hold_time`` of two oscillation
periods makes each half one period.  ``hold_time = 0`` is the paper's
instantaneous criterion on the single sample.

Every phase change is an event ``phase`` with the time, the true height and
the gain.  Inputs ``cov, gain, theta, z, detected`` (``theta`` is the robot's
measurement, ``z`` is only recorded in the events; unconnected, ``theta`` and
``detected`` hold 0); outputs ``theta_ref, cov_ref, phase, i, adapt`` (the
outer loop's I for the adaptive gain: ``hover_i``, then ``landing_i``; ``adapt``
is 1 while the covariance loop runs, 0 in an exponential descent).

A run that ends in the hover without converging is reported by
:meth:`pyco.results.Result.summary` as ``converged: false`` with the final
covariance error and gain.  Defaults and
bounds are those of the scenario table ``[supervisor]``
(:class:`pyco.components.options.Supervisor`).
"""

from __future__ import annotations

import math
from collections import deque

from ..events import CONVERGED, PHASE
from ..spec import check_options
from .base import Component
from .options import Adaptive as _Adaptive
from .options import Supervisor as _Table

HOVER, LANDING, FINAL = 0, 1, 2
PHASE_NAMES = {HOVER: "hover", LANDING: "landing", FINAL: "final_landing"}


class Supervisor(Component):
    inputs = ("cov", "gain", "theta", "z", "detected")

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "cov": "covariance",
        "gain": "gain of the loop",
        "theta": "measured theta",
        "z": "true height (recorded in pyco's events)",
        "detected": "oscillation detected (> 0.5)",
        "theta_ref": "set point of the loop",
        "cov_ref": "covariance set point",
        "phase": "0 hover, 1 landing, 2 final landing",
        "i": "I of the outer loop",
        "adapt": "1: covariance loop on, 0: exponential descent",
    }
    input_defaults = {"theta": 0.0, "detected": 0.0}
    outputs = ("theta_ref", "cov_ref", "phase", "i", "adapt")
    units = {"theta_ref": "1/s", "cov_ref": "N/s", "phase": "1", "i": "s/N", "adapt": "1"}

    def __init__(
        self,
        name,
        period,
        *,
        hover_cov_ref=_Adaptive.default("cov_ref"),
        epsilon=_Table.default("epsilon"),
        start_cov=None,
        landing=_Table.default("landing"),
        landing_method=_Table.default("landing_method"),
        landing_theta_ref=_Table.default("landing_theta_ref"),
        landing_cov_ref=None,
        ramp_time=_Table.default("ramp_time"),
        gain_min=_Table.default("gain_min"),
        min_hover_time=_Table.default("min_hover_time"),
        hover_i=0.0,
        landing_i=None,
        hold_time=_Table.default("hold_time"),
        gain_tolerance=_Table.default("gain_tolerance"),
        theta_tolerance=_Table.default("theta_tolerance"),
        offset=0.0,
    ):
        super().__init__(name, period, offset)
        check_options(
            _Table,
            name,
            epsilon=epsilon,
            start_cov=start_cov,
            landing=landing,
            landing_method=landing_method,
            landing_theta_ref=landing_theta_ref,
            landing_cov_ref=landing_cov_ref,
            ramp_time=ramp_time,
            gain_min=gain_min,
            min_hover_time=min_hover_time,
            landing_i=landing_i,
            hold_time=hold_time,
            gain_tolerance=gain_tolerance,
            theta_tolerance=theta_tolerance,
        )
        landing_cov_ref = hover_cov_ref if landing_cov_ref is None else landing_cov_ref
        self.hold_time = float(hold_time)
        self.gain_tolerance = float(gain_tolerance)
        self.theta_tolerance = float(theta_tolerance)
        self._hold = max(1, int(math.floor(self.hold_time / self.period + 1e-9)) + 1)
        self.hover_cov_ref = float(hover_cov_ref)
        self.epsilon = float(epsilon)
        self.start_cov = None if start_cov is None else float(start_cov)
        self.landing = bool(landing)
        self.landing_method = str(landing_method)
        self._landing_adapt = 0.0 if self.landing_method == "exponential" else 1.0
        self.landing_theta_ref = float(landing_theta_ref)
        self.landing_cov_ref = float(landing_cov_ref)
        self.ramp_time = float(ramp_time)
        self.gain_min = float(gain_min)
        self.min_hover_time = float(min_hover_time)
        self.hover_i = float(hover_i)
        self.landing_i = self.hover_i if landing_i is None else float(landing_i)
        self.reset()

    def reset(self):
        super().reset()
        self._phase = HOVER
        self._t_landing = None
        self._window: deque = deque(maxlen=self._hold)  # (cov error, gain, theta)

    def initial_outputs(self):
        return (0.0, self.hover_cov_ref, float(HOVER), self.hover_i, 1.0)

    def _enter(self, phase, t, z, gain):
        self._phase = phase
        self.events.append((t, PHASE, {"phase": PHASE_NAMES[phase], "height": z, "gain": gain}))

    def converged(self) -> bool:
        """The hover criterion over the last ``hold_time`` (see the module docstring)."""
        w = self._window
        if len(w) < self._hold:
            return False
        if self._hold == 1:
            return abs(w[-1][0]) < self.epsilon
        errors = [e for e, _, _ in w]
        half = len(errors) // 2
        for part in (errors, errors[:half], errors[half:]):
            if abs(sum(part) / len(part)) >= self.epsilon:
                return False
        gains = [g for _, g, _ in w]
        mean_gain = sum(gains) / len(gains)
        if mean_gain <= 0 or (max(gains) - min(gains)) > self.gain_tolerance * mean_gain:
            return False
        return abs(sum(th for _, _, th in w) / len(w)) <= self.theta_tolerance

    def step(self, t, u):
        cov, gain, theta, z, detected = u
        if self._phase == HOVER:
            self._window.append((self.hover_cov_ref - cov, gain, theta))
            if self.start_cov is not None:
                done = cov >= self.start_cov
            else:
                done = self.converged()
            if done and t >= self.min_hover_time:
                if self.landing:
                    self._enter(LANDING, t, z, gain)
                    self._t_landing = t
                else:
                    self.events.append((t, CONVERGED, {"height": z, "gain": gain, "cov": cov}))
                    self.stop_request = "converged"
        elif self._phase == LANDING and (gain <= self.gain_min or detected > 0.5):
            self._enter(FINAL, t, z, gain)
            self.stop_request = "final_landing"
        if self._phase == HOVER:
            return (0.0, self.hover_cov_ref, float(HOVER), self.hover_i, 1.0)
        ref = self.landing_theta_ref
        if self.ramp_time > 0 and self._t_landing is not None:
            ref *= min((t - self._t_landing) / self.ramp_time, 1.0)
        return (ref, self.landing_cov_ref, float(self._phase), self.landing_i, self._landing_adapt)
