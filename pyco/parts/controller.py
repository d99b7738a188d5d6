"""``[controller]``: the controller of the vertical loop and its command to the plant.

A plant with the input ``thrust`` gets the divergence controller (thrust =
m (g + K e), the efference copy in N); a velocity-commanded plant (input
``vz_cmd``, the paper's robot) gets the velocity controller v_z' = K e, whose
command is bounded by the plant's own ``vz_cmd_max``.
"""

from __future__ import annotations

from ..components.controller import DivergenceController
from ..components.options import Controller
from ..components.velocity import VelocityController
from ..errors import ScenarioError
from ..panels import Line, Panel
from .board import Board
from .declare import FinalValue, PartSpec, TitleSetting


def wire(b: Board) -> None:
    ct = b.scn.controller
    if "thrust" in b.plant.inputs:
        b.add(
            DivergenceController(
                "controller",
                b.period,
                kind=ct.kind,
                gain=ct.gain,
                integral_gain=ct.integral_gain,
                theta_ref=ct.theta_ref,
                mass=b.mass,
                g=b.g,
                thrust_min=ct.thrust_min,
                thrust_max=ct.thrust_max,
            )
        )
        b.provide("command", "controller.thrust")
        b.connect("plant.thrust", b.command, ct.actuator_delay)
        b.main.update({"theta_measured": "controller.theta", "thrust": b.command})
        if "thrust_effective" in b.plant.outputs:
            b.main["thrust_effective"] = "plant.thrust_effective"
    elif "vz_cmd" in b.plant.inputs:
        bad = [
            k
            for k, v in (
                ("kind", ct.kind != "P"),
                ("thrust_min", ct.thrust_min is not None),
                ("thrust_max", ct.thrust_max is not None),
                ("integral_gain", ct.integral_gain != 0),
            )
            if v
        ]
        if bad:
            raise ScenarioError(
                f"{b.where('controller', bad[0])}: not used by a velocity-commanded plant "
                f'({b.plant.path.name} has the input vz_cmd), expected it unset (kind = "P")'
            )
        vmax = b.plant.parameter("vz_cmd_max") if b.plant.has_parameter("vz_cmd_max") else None
        b.add(VelocityController("controller", b.period, gain=ct.gain, theta_ref=ct.theta_ref, vz_cmd_max=vmax))
        b.provide("command", "controller.vz_cmd")
        b.connect("plant.vz_cmd", b.command, ct.actuator_delay)
        b.main.update({"theta_measured": "controller.theta", "vz_cmd": b.command})
        if "thrust" in b.plant.outputs:
            b.main["thrust"] = "plant.thrust"
    else:
        raise ScenarioError(
            f"{b.where('plant', 'fmu')}: {b.plant.path.name} has neither a thrust nor a vz_cmd "
            f"input (inputs: {', '.join(b.plant.inputs)}), expected a quadrotor plant"
        )
    b.connect("controller.theta", b.measurement, b.delay)
    b.main.update({"theta_ref": "controller.theta_ref", "gain": "controller.gain"})
    b.settings.update(
        {
            "gain": ct.gain,
            "theta_ref": ct.theta_ref,
            "controller": ct.kind,
            "integral_gain": ct.integral_gain,
            "command": b.command.split(".")[1],
        }
    )


_THIN = {"lw": 1.0}


def _thrust_label(r) -> str:
    from .horizontal import horizontal_loop

    if "vz_cmd" in r:
        return "of the onboard velocity loop"
    return "commanded by the vertical loop (fixed gain)" if horizontal_loop(r) else "commanded (efference copy)"


def _k(r) -> str:
    from .horizontal import horizontal_loop

    return "K_x" if horizontal_loop(r) else "K"


def _gain_label(r) -> str:
    from .horizontal import horizontal_loop

    return "gain K_x of the horizontal loop" if horizontal_loop(r) else "gain K"


#: theta_z as measured and its set point, the command, the gain (the adaptive gain adds its state)
PANELS = (
    Panel(
        "theta_z",
        "theta_z",
        (
            Line("theta_z", "true v_z / z", {"color": "k", "lw": 1.0}),
            Line("theta_measured", "measured (as the controller sees it)", {"color": "m", "lw": 0.8, "ls": "--"}),
            Line("theta_ref", "set point theta_z*", {"color": "0.4", "lw": 0.8, "ls": ":"}),
        ),
        order=20,
    ),
    Panel("vz_cmd", "velocity command v_z'", (Line("vz_cmd", "commanded (efference copy)", _THIN),), order=40),
    Panel(
        "thrust",
        lambda r: "thrust" if "vz_cmd" in r else "thrust u_z'",
        (Line("thrust", _thrust_label, _THIN),),
        order=50,
    ),
    Panel("gain", lambda r: f"gain {_k(r)}", (Line("gain", _gain_label, _THIN),), order=80),
)


def _gain_title(r) -> str:
    from .horizontal import horizontal_loop

    return "vertical K_z = {:g} (fixed)" if horizontal_loop(r) else "K = {:g}"


def _gain_not_positive(result) -> list[str]:
    """The loop's gain at or below 0 (the loop then pushes away from its set point)."""
    if "gain" not in result.main:
        return []
    blocks = [(int((c <= 0).sum()), float(c.min())) for c in result.chunks("gain")]
    bad = sum(b[0] for b in blocks)
    if not bad:
        return []
    return [f"the gain was <= 0 at {bad} of {len(result)} samples (min {min(b[1] for b in blocks):.4g})"]


PART = PartSpec(
    name="controller",
    table=Controller,
    order=20,
    wire=wire,
    required=True,
    fmu_component="controller",
    finals=(
        FinalValue("gain", "final_gain", "gain of the monitored loop at the end", rank=30, column=True, printed=True),
        FinalValue("thrust", "final_thrust", "thrust (efference copy, or the plant's thrust) at the end", rank=50),
    ),
    warnings=(_gain_not_positive,),
    panels=PANELS,
    title=(TitleSetting("gain", _gain_title, rank=10), TitleSetting("theta_ref", "theta* = {:g} 1/s", rank=30)),
)
