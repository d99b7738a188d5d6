"""``[controller]``: the divergence controller of the vertical loop and the thrust to the plant."""
from __future__ import annotations

from ...components.controller import DivergenceController
from .board import Board


def wire(b: Board) -> None:
    ct = b.scn.controller
    b.add(DivergenceController("controller", b.period, kind=ct.kind, gain=ct.gain, integral_gain=ct.integral_gain,
                               theta_ref=ct.theta_ref, mass=b.mass, g=b.g, thrust_min=ct.thrust_min,
                               thrust_max=ct.thrust_max))
    b.connect("controller.theta", b.measurement, b.delay)
    b.connect("plant.thrust", "controller.thrust", ct.actuator_delay)
    b.main.update({"theta_measured": "controller.theta", "thrust": "controller.thrust"})
    if "thrust_effective" in b.plant.outputs:
        b.main["thrust_effective"] = "plant.thrust_effective"
    b.main.update({"theta_ref": "controller.theta_ref", "gain": "controller.gain"})
    b.settings.update({"gain": ct.gain, "theta_ref": ct.theta_ref, "controller": ct.kind,
                       "integral_gain": ct.integral_gain})
