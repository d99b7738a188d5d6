"""The robot's landing on the edge of oscillation indoors, in simulation.

First the paper's setup (``scenarios/paper/robot_landing.toml``: I = 0.075 throughout, the
landing from the first |e_cov| < 0.005), then pyco's variant (``scenarios/paper/variants/robot_landing_i002.toml``:
a hover at I = 0.02 until a hold criterion, a ramped set point, the landing at I = 0.075); both scored
as the paper scores, at every landing instant with |e_cov| < 0.005 (:mod:`pyco.reproduce.scoring`)."""

from __future__ import annotations

import numpy as np

from ...fitting import linear_fit
from ..compare import compare, compare_fit, describe_fit, enough, fit_line, variant
from ..context import failed
from ..paper import paper
from . import robot
from . import robot_published as published
from .common import ab, settings, swept_keys

NAME = "robot_landing"
PATH = robot.variant_path("robot_landing")  # pyco's variant; the paper's setup: robot_landing.toml
#: the heights of the analysis' line
HEIGHTS = [0.5, 1.0, 2.0, 3.0, 3.5]
LANDED = ("final_landing", "touchdown")


def run(ctx) -> dict:
    """The sweep and its markers: the landing phase where |e_cov| < epsilon (the paper's rule)."""
    from ... import scenario as sc
    from ..scoring import scored_fit

    scn = sc.load(PATH)
    rows = ctx.sweep(NAME, PATH, quick_overrides=["sweep.seeds=[1, 2]"])["rows"]
    landed = [ctx.timeseries(NAME, r["run_id"], published.COLUMNS) for r in rows if r.get("stop_reason") in LANDED]
    fit = scored_fit(landed, published.rule("landing"), scn.observer.period)
    K, Z = (np.asarray(v) for v in fit["_points"])
    paper_setup = published.published_run(ctx, f"{NAME}_paper_setup", NAME, quick=["sweep.seeds=[1, 2]"])
    return {
        "quick": ctx.quick,
        "rows": rows,
        "K": K,
        "Z": Z,
        "pred": robot.velocity_line(PATH, HEIGHTS),
        "paper_setup": paper_setup,
    }


def numbers(data) -> dict:
    from ... import scenario as sc

    p = paper("robot.indoor_landing")
    scn = sc.load(PATH)
    rows, K, Z, pred = data["rows"], data["K"], data["Z"], data["pred"]
    fit = enough(linear_fit(K, Z))
    fails = failed(rows, lambda r: r.get("stop_reason") in LANDED, swept_keys(rows), lambda r: "did not land")
    n_variant_failed = len(fails)
    ps = data["paper_setup"]
    pfit = published.published_fit(ps, "landing")
    fails = failed(ps["rows"], lambda r: r.get("stop_reason") in LANDED, ["seed"], lambda r: "did not land") + fails
    hover = robot.setup(PATH)  # the landing's markers are the paper's; its hover is pyco's
    setup = variant(f"hover with {hover['setup']}", f"the landing is commenced from pyco's hover: {hover['reason']}")
    label = f"pyco's variant ({setup['setup']})"
    comps = published.published_rows(pfit, "robot.indoor_landing")
    comps += compare_fit("ours against the paper", fit, p["fit"], "1", **setup)
    comps += compare_fit(
        "ours against the loop's analysis", fit, [pred.slope, pred.intercept], "1", what="analysis", **setup
    )
    comps += [compare(robot.ERROR_NAMES[e], fit.get(e), p[e], "m", **setup) for e in ("median_ae", "mae")]
    return {
        "title": f"Robot landing on the edge of oscillation from {scn.plant.parameters.get('z0', 0):g} m",
        "section": paper("robot.section"),
        "comparisons": comps,
        "failed": fails,
        "fits": {published.SETUP_LABEL: _public(pfit), "landing markers z = a K + b": fit},  # the latter: the variant's
        "settings": {**settings(PATH), "paper's setup": settings(ps["path"])["scenario"]},
        "notes": f"Markers: the landing phase where |e_cov| < {scn.supervisor.epsilon:g} (the paper's rule). "
        + robot.unknowns(PATH),
        "_paper_setup": {
            "fit": _public(pfit),
            "label": label,
            "landed": len(ps["rows"]) - sum(1 for r in ps["rows"] if r.get("stop_reason") not in LANDED),
            "runs": len(ps["rows"]),
        },
        "_landing": {
            "quick": data["quick"],
            "pred": pred,
            "runs": len(rows),
            "failed": n_variant_failed,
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
            "extra": {f"{NAME}_paper_setup": _paper_setup_figure(pfit, p["fit"], fit, label)},
        },
    }


def _paper_setup_figure(pfit, paper_fit, vfit, label):
    from functools import partial

    from .robot_figures import scored_figure

    named = [
        (published.SETUP_LABEL, pfit, "k"),
        ("paper", {"a": paper_fit[0], "b": paper_fit[1]}, "g"),
        (label, vfit, "r"),
    ]
    return partial(
        scored_figure,
        points=pfit["_points"],
        lines=[(lab, f["a"], f["b"], c) for lab, f, c in named if f.get("a") is not None],
        title=f"Robot landing, the paper's setup: {published.rule('landing').describe()}",
    )


def prose(rec) -> list[str]:
    d, ps = rec["_landing"], rec["_paper_setup"]
    p = paper("robot.indoor_landing")
    f = ps["fit"]
    fit = rec["fits"]["landing markers z = a K + b"]
    line = f"z = {f['a']:.3f} K {f['b']:+.2f}" if f.get("a") is not None else "no fit"
    errors = f" (median absolute error {f['median_ae']:.2f} m, mean {f['mae']:.2f} m)" if f.get("mae") else ""
    return [
        f"The paper's setup (I = {paper('robot.i'):g} throughout, the landing from the first |e_cov| < "
        f"{paper('robot.epsilon'):g}; scored at {published.rule('landing').describe()}): {line} from {f['n']} "
        f"instants of {ps['runs']} landings{errors}, against the paper's z = {p['fit'][0]:g} K {p['fit'][1]:+g} "
        f"(median {p['median_ae']:g} m, mean {p['mae']:g} m); {ps['landed']} of {ps['runs']} reach the final landing.",
        describe_fit(ps["label"], fit, p["fit"], quick=d["quick"]),
        f"The analysis of this loop predicts {fit_line(d['pred'])} (hover critical gain over "
        f"{HEIGHTS[0]:g} - {HEIGHTS[-1]:g} m).",
        f"{ps['label']}: {d['runs'] - d['failed']} of {d['runs']} landings reached the final landing "
        f"(K <= {d['gain_min']:g}).",
    ]


figure = robot.figure


def _public(fit) -> dict:
    return {k: v for k, v in fit.items() if not k.startswith("_")}
