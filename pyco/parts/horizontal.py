"""``[horizontal]``: the horizontal loop of the paper's appendix (planar plant)."""

from __future__ import annotations

from ..components.controller import DivergenceController
from ..components.options import Horizontal
from ..panels import Line, Panel
from .board import Board
from .declare import FmuSlot, PartSpec, TitleSetting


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


def horizontal_loop(result) -> bool:
    """Whether the result's adapted loop is the horizontal one (the gain K_x on cov(u_x', theta_x))."""
    return "thrust_x" in result and str(result.main.get("gain", "")).startswith("horizontal.")


#: theta_x as measured and its set point, the horizontal thrust
PANELS = (
    Panel(
        "theta_x",
        "theta_x",
        (
            Line("theta_x", "true v_x / z", {"color": "k", "lw": 1.0}),
            Line("theta_x_measured", "measured (as the controller sees it)", {"color": "m", "lw": 0.8, "ls": "--"}),
            Line("theta_ref_x", "set point theta_x*", {"color": "0.4", "lw": 0.8, "ls": ":"}),
        ),
        order=30,
        when=lambda r: "thrust_x" in r,
    ),
    Panel("thrust_x", "thrust u_x'", (Line("thrust_x", "commanded by the horizontal loop", {"lw": 1.0}),), order=60),
)


PART = PartSpec(
    name="horizontal",
    table=Horizontal,
    order=30,
    wire=wire,
    panels=PANELS,
    title=(TitleSetting("gain_x", "horizontal K_x = {:g} at the start (adapted)", rank=20),),
    fmu_slots=(FmuSlot("horizontal"),),
)
