"""The robot's hover outdoors (gusts) with the adaptive gain, in simulation.

First the paper's setup (I = 0.075, every instant with cov within [0.005, 0.015] scored:
``scenarios/paper/robot_outdoor_hover.toml``), then pyco's variant (I = 0.02, one
converged (K, z) per hover: ``scenarios/paper/variants/robot_outdoor_hover_i002.toml``)."""

from __future__ import annotations

from ..paper import paper
from . import robot
from . import robot_published as published

NAME = "robot_outdoor_hover"


def run(ctx) -> dict:
    data = robot.hover_run(ctx, NAME, path=robot.variant_path(NAME))
    data["paper_setup"] = published.published_hover_run(
        ctx,
        scenario=NAME,
        variant=NAME,
        quick_heights=published.QUICK_HEIGHTS,
        kind="outdoor",
    )
    return data


def numbers(data) -> dict:
    from ... import scenario as sc

    p = paper("robot.outdoor_hover")
    rec = robot.hover_numbers(data, "robot.outdoor_hover", "Robot hover outdoors (gusts) with adaptive gain")
    rec["notes"] = (
        "The paper's outdoor markers are the instants with cov in "
        f"[{p['marker_cov'][0]:g}, {p['marker_cov'][1]:g}] (its setup's rows); pyco's variant scores one converged "
        "(K, z) per hover. The gust is our choice (see the scenario files). " + rec["notes"]
    )
    i = sc.load(data["path"]).adaptive.i
    return published.merge_paper_setup(rec, data["paper_setup"], "robot.outdoor_hover", NAME, i)


def prose(rec) -> list[str]:
    return published.published_hover_prose(rec["_paper_setup"], "robot.outdoor_hover") + robot.hover_prose(rec)


figure = robot.figure
