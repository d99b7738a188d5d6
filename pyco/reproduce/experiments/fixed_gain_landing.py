"""A fixed-gain landing and the detection of its self-induced oscillations (the paper's detection figure)."""

from __future__ import annotations

import numpy as np

from ...plots import save_figure
from ..compare import compare, describe
from ..context import SCENARIOS
from ..paper import paper
from .common import settings

PATH = SCENARIOS / "fixed_gain_landing.toml"


def run(ctx) -> dict:
    from ... import scenario as sc

    return {"result": sc.run(sc.load(PATH))}


def numbers(data) -> dict:
    p = paper("fixed_gain_landing")
    r = data["result"]
    s = r.summary()
    # the onset: the first instant the descending robot moves up (its height starts to oscillate)
    up = np.nonzero((r["vz"] > 0) & (r.time > 0.5))[0]
    onset = float(r["z"][up[0]]) if len(up) else None
    onset_t = float(r.time[up[0]]) if len(up) else None
    rows = [
        compare("height at the onset of oscillation (first climb)", onset, p["onset_height"], "m"),
        compare(
            "height at our detection (cov > threshold and theta > threshold)", s.get("detection_height"), None, "m"
        ),
        compare("time of the onset (first climb)", onset_t, None, "s"),
        compare("time of our detection", s.get("detection_time"), None, "s"),
    ]
    fails = (
        []
        if s.get("detection_height") is not None
        else [
            {
                "values": {"gain": p["gain"]},
                "stop_reason": s["stop_reason"],
                "final_height": s.get("final_height"),
                "why": "no detection",
            }
        ]
    )
    return {
        "title": f"Fixed-gain landing, K = {p['gain']:g}, c^2 = {p['c2']:g}, and the detection of "
        "self-induced oscillations",
        "section": p["section"],
        "comparisons": rows,
        "failed": fails,
        "fits": {},
        "settings": settings(PATH),
        "notes": "",
        "_detection": (s.get("detection_time"), s.get("detection_height")),
        "_data": {"result": r, "onset": (onset_t, onset)},
    }


def prose(rec) -> list[str]:
    out = [describe(rec["comparisons"][0])]
    t_det, z_det = rec["_detection"]
    onset_t, onset = rec["_data"]["onset"]
    if z_det is not None and onset is not None:
        out.append(
            f"Our detector fires at t = {t_det:.2f} s, "
            f"{t_det - onset_t:.2f} s after the onset, at z = {z_det:.3f} m "
            "(theta > threshold needs the robot to be climbing); the paper gives no number for its "
            "detection, only the figure's line."
        )
    return out


def figure(out, name, d, title) -> list[str]:
    fig = d["result"].plot().figure
    t, z = d["onset"]
    if t is not None:
        for ax in fig.axes:
            ax.axvline(t, color="tab:purple", lw=0.8, ls="--")
        fig.axes[0].annotate(
            f"onset (first climb), z = {z:.2f} m",
            (t, 0.95),
            xycoords=("data", "axes fraction"),
            fontsize=6,
            color="tab:purple",
            rotation=90,
            va="top",
            ha="right",
        )
    save_figure(fig, out / f"{name}.png")
    return [f"{name}.png"]
