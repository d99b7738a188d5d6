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
``final_landing`` (phase 2)
    Entered when the gain drops to ``gain_min`` or an oscillation is detected
    (input ``detected``); the run stops with ``stop_reason = "final_landing"``.

Every phase change is an event ``phase`` with the time, the true height and
the gain.  Inputs ``cov, gain, z, detected``; outputs ``theta_ref, cov_ref,
phase, i`` (the outer loop's I for the adaptive gain: ``hover_i``, then ``landing_i``); input ``detected`` with ``detected_input=True``.
"""
from __future__ import annotations

from .base import Component

HOVER, LANDING, FINAL = 0, 1, 2
PHASE_NAMES = {HOVER: "hover", LANDING: "landing", FINAL: "final_landing"}


class Supervisor(Component):
    outputs = ("theta_ref", "cov_ref", "phase", "i")
    units = {"theta_ref": "1/s", "cov_ref": "N/s", "phase": "1", "i": "1"}

    def __init__(self, name, period, *, hover_cov_ref=0.05, epsilon=0.005, start_cov=None,
                 landing=True, landing_theta_ref=-0.05, landing_cov_ref=0.05, ramp_time=0.0,
                 gain_min=0.0, min_hover_time=0.0, detected_input=False, hover_i=0.0, landing_i=None,
                 offset=0.0):
        super().__init__(name, period, offset)
        self.inputs = ("cov", "gain", "z", "detected") if detected_input else ("cov", "gain", "z")
        if not epsilon > 0:
            raise ValueError(f"{name}: epsilon must be > 0, got {epsilon!r}")
        if not ramp_time >= 0:
            raise ValueError(f"{name}: ramp_time must be >= 0 s, got {ramp_time!r}")
        self.hover_cov_ref = float(hover_cov_ref)
        self.epsilon = float(epsilon)
        self.start_cov = None if start_cov is None else float(start_cov)
        self.landing = bool(landing)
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

    def initial_outputs(self):
        return (0.0, self.hover_cov_ref, float(HOVER), self.hover_i)

    def _enter(self, phase, t, z, gain):
        self._phase = phase
        self.events.append((t, "phase", {"phase": PHASE_NAMES[phase], "height": z, "gain": gain}))

    def step(self, t, u):
        cov, gain, z = u[0], u[1], u[2]
        detected = u[3] if len(u) > 3 else 0.0
        if self._phase == HOVER:
            if self.start_cov is not None:
                done = cov >= self.start_cov
            else:
                done = abs(self.hover_cov_ref - cov) < self.epsilon
            if done and t >= self.min_hover_time:
                if self.landing:
                    self._enter(LANDING, t, z, gain)
                    self._t_landing = t
                else:
                    self.events.append((t, "converged", {"height": z, "gain": gain, "cov": cov}))
                    self.stop_request = "converged"
        elif self._phase == LANDING:
            if gain <= self.gain_min or detected > 0.5:
                self._enter(FINAL, t, z, gain)
                self.stop_request = "final_landing"
        if self._phase == HOVER:
            return (0.0, self.hover_cov_ref, float(HOVER), self.hover_i)
        ref = self.landing_theta_ref
        if self.ramp_time > 0 and self._t_landing is not None:
            ref *= min((t - self._t_landing) / self.ramp_time, 1.0)
        return (ref, self.landing_cov_ref, float(self._phase), self.landing_i)
