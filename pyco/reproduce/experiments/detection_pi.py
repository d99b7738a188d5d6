"""Detection height versus gain with a PI controller (the paper's figure of detected heights, right),
and the paper's claim that the heights lie much closer together than with P."""

from __future__ import annotations

import numpy as np

from ..compare import compare
from ..context import PAPER, column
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


def numbers(data) -> dict:
    rec = detection.numbers(data, TITLE)
    # the paper's claim: with the integrator the detection heights are much closer together than with P
    for k, v in rec["settings"]["spread_over_winds"].items():
        h = column([r for r in data["p_rows"] if r["controller.gain"] == k], "detection_height")
        h = h[np.isfinite(h)]
        if v is not None and len(h):
            rec["comparisons"].append(
                compare(
                    f"K = {k:g}: spread over the winds, PI against P",
                    v,
                    float(np.ptp(h)),
                    "m",
                    what="P controller",
                    claim="smaller",
                )
            )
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
