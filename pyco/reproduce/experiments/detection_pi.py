"""Detection height versus gain with a PI controller (the paper's figure of detected heights, right),
and the paper's claim that the heights lie much closer together than with P."""

from __future__ import annotations

import numpy as np

from ..compare import compare
from ..context import PAPER
from . import detection, detection_p
from .setups import DRAG_REASON, VARIANTS

NAME = "detection_pi"
PATH = PAPER / "detection_pi.toml"
#: pyco's variant beside the paper's setup: (name, scenario, reason)
VARIANT = (
    "drag 0.0376",
    VARIANTS / "detection_pi_drag0376.toml",
    DRAG_REASON,
)
TITLE = "Detection height versus gain, PI controller"


def run(ctx) -> dict:
    data = detection.run(ctx, NAME, PATH, VARIANT)
    data["p_rows"] = detection.sweep(ctx, detection_p.NAME, detection_p.PATH)["rows"]
    return data


def _heights(rows, k) -> dict:
    """Wind -> detection height of the runs at gain ``k`` that detected."""
    return {
        r["plant.parameters.wind_mean"]: r["detection_height"]
        for r in rows
        if r["controller.gain"] == k and r.get("detection_height") is not None
    }


def numbers(data) -> dict:
    rec = detection.numbers(data, TITLE)
    # the paper's claim: with the integrator the detection heights are much closer together than with P;
    # like with like: the spread over the winds at which both controllers detect (with the paper's drag
    # the P loop does not detect in the upward winds, which would shrink its spread by leaving them out)
    common = {}
    for k in rec["settings"]["spread_over_winds"]:
        pi, pp = _heights(data["rows"], k), _heights(data["p_rows"], k)
        winds = sorted(set(pi) & set(pp))
        common[k] = len(winds)
        if len(winds) >= 2:
            row = compare(
                f"K = {k:g}: spread over the {len(winds)} winds both detect in, PI against P",
                float(np.ptp([pi[w] for w in winds])),
                float(np.ptp([pp[w] for w in winds])),
                "m",
                what="P controller",
                claim="smaller",
                **rec["_setup"],
            )
            rec["comparisons"].append(row)
    rec["settings"]["winds_both_detect"] = common
    return rec


def prose(rec) -> list[str]:
    out = detection.prose(rec)
    spread_rows = [c for c in rec["comparisons"] if c.get("claim") and c["paper"]]
    shrink = [c["ours"] / c["paper"] for c in spread_rows]
    if shrink:
        n_ok = sum(1 for c in spread_rows if c["ours"] < c["paper"])
        out.append(
            f"The PI controller's spread of the detection height over the winds is "
            f"{min(shrink):.2f} - {max(shrink):.2f} times the P controller's at the same gains: smaller at "
            f"{n_ok} of {len(spread_rows)} gains (the paper claims a direction, not a number: the detection "
            f"heights are much closer together with PI)."
        )
    return out


figure = detection.figure
