"""``[supervisor]``: hover, landing and final landing on the edge of oscillation."""

from __future__ import annotations

from ...components.supervisor import Supervisor
from .board import Board


def wire(b: Board) -> None:
    su, ad = b.scn.supervisor, b.scn.adaptive
    T = b.period
    b.add(
        Supervisor(
            "supervisor",
            T,
            hover_cov_ref=ad.cov_ref,
            epsilon=su.epsilon,
            start_cov=su.start_cov,
            landing=su.landing,
            landing_method=su.landing_method,
            landing_theta_ref=su.landing_theta_ref,
            landing_cov_ref=su.landing_cov_ref,
            ramp_time=su.ramp_time,
            gain_min=su.gain_min,
            min_hover_time=su.min_hover_time,
            hover_i=ad.i,
            landing_i=su.landing_i,
            hold_time=su.hold_time,
            gain_tolerance=su.gain_tolerance,
            theta_tolerance=su.theta_tolerance,
        )
    )
    b.connect("supervisor.cov", "cov.cov")
    # (the supervisor sees the gain one period late: it decides from the previous sample)
    b.connect("supervisor.gain", "adaptive.gain", T)
    b.connect("supervisor.theta", b.loop_measurement, b.delay)
    b.connect("supervisor.z", "plant.z")
    b.connect(f"{b.loop}.theta_ref", "supervisor.theta_ref")
    b.connect("adaptive.cov_ref", "supervisor.cov_ref")
    b.connect("adaptive.i", "supervisor.i")
    b.connect("adaptive.theta_ref", "supervisor.theta_ref")
    b.connect("adaptive.adapt", "supervisor.adapt")
    if b.scn.has("detector"):
        b.connect("supervisor.detected", "detector.detected")
    b.main["phase"] = "supervisor.phase"
    b.settings.update(
        {
            "landing_theta_ref": su.landing_theta_ref,
            "hold_time": su.hold_time,
            "epsilon": su.epsilon,
            "landing_method": su.landing_method,
        }
    )
