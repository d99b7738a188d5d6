"""The robot's hover outdoors (gusts) with the adaptive gain, in simulation."""

from __future__ import annotations

from ..paper import paper
from . import robot

NAME = "robot_outdoor_hover"


def run(ctx) -> dict:
    return robot.hover_run(ctx, NAME)


def numbers(data) -> dict:
    p = paper("robot.outdoor_hover")
    rec = robot.hover_numbers(data, "robot.outdoor_hover", "Robot hover outdoors (gusts) with adaptive gain")
    rec["notes"] = (
        "The paper's outdoor markers are instants with cov in "
        f"[{p['marker_cov'][0]:g}, {p['marker_cov'][1]:g}]; ours are the converged (K, z) of each "
        "hover (the same rule as indoors). The gust is our choice (see the scenario file)."
    )
    return rec


prose = robot.hover_prose
figure = robot.figure
