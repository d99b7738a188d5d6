"""The robot's landing on the edge of oscillation indoors, in simulation."""

from __future__ import annotations

import numpy as np

from ...sweep import linear_fit
from ..compare import compare, compare_fit, describe_fit, enough, fit_line, variant
from ..context import PAPER, failed
from ..paper import paper
from . import robot
from .common import ab, settings, swept_keys

NAME = "robot_landing"
PATH = PAPER / "robot_landing.toml"
#: the heights of the analysis' line
HEIGHTS = [0.5, 1.0, 2.0, 3.0, 3.5]
LANDED = ("final_landing", "touchdown")


def run(ctx) -> dict:
    """The sweep and its markers: the landing phase where |e_cov| < epsilon (the paper's rule)."""
    from ... import scenario as sc

    eps = sc.load(PATH).supervisor.epsilon
    rows = ctx.sweep(NAME, PATH, quick_overrides=["sweep.seeds=[1, 2]"])["rows"]
    ks, zs = [], []
    for r in rows:
        if r.get("stop_reason") not in LANDED:
            continue
        ts = ctx.timeseries(NAME, r["run_id"], ("z", "gain", "phase", "cov_error"))
        keep = (ts["phase"] == 1.0) & (np.abs(ts["cov_error"]) < eps)
        ks.append(ts["gain"][keep])
        zs.append(ts["z"][keep])
    K = np.concatenate(ks) if ks else np.zeros(0)
    Z = np.concatenate(zs) if zs else np.zeros(0)
    return {"quick": ctx.quick, "rows": rows, "K": K, "Z": Z, "pred": robot.velocity_line(PATH, HEIGHTS)}


def numbers(data) -> dict:
    from ... import scenario as sc

    p = paper("robot.indoor_landing")
    scn = sc.load(PATH)
    rows, K, Z, pred = data["rows"], data["K"], data["Z"], data["pred"]
    fit = enough(linear_fit(K, Z))
    fails = failed(rows, lambda r: r.get("stop_reason") in LANDED, swept_keys(rows), lambda r: "did not land")
    hover = robot.setup(PATH)  # the landing's markers are the paper's; its hover is pyco's
    setup = variant(f"hover with {hover['setup']}", f"the landing is commenced from pyco's hover: {hover['reason']}")
    comps = compare_fit("ours against the paper", fit, p["fit"], "1", **setup)
    comps += compare_fit(
        "ours against the loop's analysis", fit, [pred.slope, pred.intercept], "1", what="analysis", **setup
    )
    comps.append(compare("median absolute error of the fit", fit.get("median_ae"), p["median_ae"], "m", **setup))
    return {
        "title": f"Robot landing on the edge of oscillation from {scn.plant.parameters.get('z0', 0):g} m",
        "section": paper("robot.section"),
        "comparisons": comps,
        "failed": fails,
        "fits": {"landing markers z = a K + b": fit},
        "settings": settings(PATH),
        "notes": f"Markers: the landing phase where |e_cov| < {scn.supervisor.epsilon:g} (the paper's rule).",
        "_landing": {
            "quick": data["quick"],
            "pred": pred,
            "runs": len(rows),
            "failed": len(fails),
            "gain_min": scn.supervisor.gain_min,
        },
        "_data": {
            "rows": [{"converged_gain": k, "converged_height": z} for k, z in zip(K, Z, strict=True)],
            "fit": fit,
            "paper_fit": p["fit"],
            "x": "converged_gain",
            "y": "converged_height",
            "colour": None,
            "xlabel": "gain K [m]",
            "ylabel": "height z [m]",
            "predicted": ab(pred),
        },
    }


def prose(rec) -> list[str]:
    d = rec["_landing"]
    fit = rec["fits"]["landing markers z = a K + b"]
    return [
        describe_fit("Robot landing", fit, paper("robot.indoor_landing")["fit"], quick=d["quick"]),
        f"The analysis of this loop predicts {fit_line(d['pred'])} (hover critical gain over "
        f"{HEIGHTS[0]:g} - {HEIGHTS[-1]:g} m).",
        f"{d['runs'] - d['failed']} of {d['runs']} landings reached the final landing (K <= {d['gain_min']:g}).",
    ]


figure = robot.figure
