"""``[horizontal]``: the horizontal loop of the paper's appendix (planar plant)."""

from __future__ import annotations

from ..components.controller import DivergenceController
from ..components.options import Horizontal
from .board import Board
from .declare import PartSpec


def wire(b: Board) -> None:
    hz = b.scn.horizontal
    b.add(
        DivergenceController(
            "horizontal",
            b.period,
            kind=hz.kind,
            gain=hz.gain,
            integral_gain=hz.integral_gain,
            theta_ref=hz.theta_ref,
            mass=b.mass,
            g=b.g,
            axis="x",
        )
    )
    b.connect("horizontal.theta", b.measurement_x, b.delay)
    b.connect("plant.thrust_x", "horizontal.thrust")
    b.main.update(
        {"theta_x_measured": "horizontal.theta", "thrust_x": "horizontal.thrust", "gain_x": "horizontal.gain"}
    )
    b.settings.update({"gain_x": hz.gain, "theta_x_ref": hz.theta_ref})
    if b.axis == "x":  # the monitored loop's gain and set point are the main ones
        b.main.update({"gain": "horizontal.gain", "theta_ref_x": "horizontal.theta_ref"})


PART = PartSpec(name="horizontal", table=Horizontal, order=30, wire=wire)
