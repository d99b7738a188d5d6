"""The paper's zoom on its indoor hover: the gain rising from 2.2 at 4.5 m until the covariance holds.

The paper (its figure "Signals during a part of the indoor hover experiment"): the drone has
just ascended to about 4.5 m with ``K = 2.2``; the covariance is about 0, so ``K'`` grows;
"around t = 174 s" of the flight the covariance reaches its set point and ``K'`` settles
"around 4.6".  Here the same manoeuvre (``scenarios/paper/robot_zoom.toml``): the start gain,
the time to the set point (from the start of the hover: the paper's t is a time of its
flight, whose start of the zoom the text does not give) and the settled gain, beside the
analysis of this loop (the critical gain at 4.5 m, linear and with the command saturation)
and the law's own growth while the covariance is 0, ``K'(t + T) = K' (1 + I cov*)``.
"""

from __future__ import annotations

import math

import numpy as np

from ..compare import compare
from ..context import PAPER, Context
from ..paper import paper
from ..scoring import sample_mask
from . import robot
from .common import settings
from .robot import critical, saturated_line

NAME = "robot_zoom"
SCENARIO = PAPER / f"{NAME}.toml"


def run(ctx: Context) -> dict:
    from ... import scenario as sc

    scn = sc.load(SCENARIO)
    from .robot_published import flew

    res = ctx.sweep(NAME, SCENARIO, ok=flew)  # the hover has no stop: it reached its goal if it flew to the end
    (row,) = res["rows"]
    names = ("z", "theta_z", "theta_measured", "gain", "gain_state", "cov", "cov_ref")
    ts = ctx.timeseries(NAME, row["run_id"], names)
    m = sample_mask(ts["time"], scn.observer.period)
    z0 = float(scn.plant.parameters["z0"])
    crit = critical(SCENARIO, [z0])
    _, edges = saturated_line(SCENARIO, [z0], crit=crit)
    return {
        "row": row,
        "series": {k: np.asarray(ts[k])[m] for k in ("time", *names)},
        "z0": z0,
        "start_gain": float(scn.controller.gain),
        "cov_ref": scn.adaptive.cov_ref,
        "i": scn.adaptive.i,
        "period": scn.observer.period,
        "critical": crit[0].gain,
        "saturated": edges[0].gain,
    }


def numbers(data: dict) -> dict:
    p = paper("robot.zoom")
    s = data["series"]
    t, cov, g = s["time"], s["cov"], s["gain_state"]
    hit = np.flatnonzero(cov >= data["cov_ref"])
    t_set = float(t[hit[0]]) if len(hit) else None
    late = t >= t[-1] / 2
    settled = float(np.median(g[late]))
    spread = [float(x) for x in np.percentile(g[late], [5, 95])]
    # the law with cov = 0: K' grows by (1 + I cov*) per sample
    per_second = math.log1p(data["i"] * data["cov_ref"]) / data["period"]
    law_time = math.log(settled / data["start_gain"]) / per_second
    comps = [
        compare("settled gain K' (median over the second half)", settled, p["settled_gain"], "m"),
        compare(
            "settled gain K' against the critical gain K* at the start height",
            settled,
            data["critical"],
            "m",
            what="analysis",
        ),
    ]
    if math.isfinite(data["saturated"]):
        comps.append(
            compare(
                "settled gain K' against the edge gain with the saturation (describing function)",
                settled,
                data["saturated"],
                "m",
                what="analysis",
            )
        )
    nums = {
        "t_set": t_set,
        "gain_at_set": float(g[hit[0]]) if len(hit) else None,
        "peak_gain": float(np.max(g)),
        "settled": settled,
        "spread": spread,
        "law_time": law_time,
        "per_second": per_second,
        "z_range": [float(np.min(s["z"])), float(np.max(s["z"]))],
        **{k: data[k] for k in ("z0", "start_gain", "cov_ref", "i", "critical", "saturated")},
    }
    return {
        "title": f"Robot hover at {data['z0']:g} m from K = {data['start_gain']:g} (the paper's zoom)",
        "section": paper("robot.section") + ", " + p["section"],
        "comparisons": comps,
        "failed": [],
        "fits": {},
        "settings": settings(SCENARIO),
        "notes": (
            f"The paper's t = {p['set_point_time']:g} s is a time of its whole flight; the text does not say when "
            "the zoomed part (the adaptive hover at 4.5 m) starts, so the time to the set point cannot be compared. "
            + robot.unknowns(SCENARIO)
        ),
        "_numbers": nums,
        "_data": {"series": data["series"], "numbers": nums},
    }


def prose(rec: dict) -> list[str]:
    n = rec["_numbers"]
    p = paper("robot.zoom")
    out = [
        f"From K = {n['start_gain']:g} at {n['z0']:g} m the covariance "
        + (
            f"first reaches its set point {n['cov_ref']:g} after {n['t_set']:.1f} s, with K' = {n['gain_at_set']:.2f}"
            if n["t_set"] is not None
            else f"never reaches its set point {n['cov_ref']:g}"
        )
        + f"; K' peaks at {n['peak_gain']:.2f} and settles at {n['settled']:.2f} (5th-95th percentile "
        f"{n['spread'][0]:.2f}-{n['spread'][1]:.2f} over the second half) against the paper's {p['settled_gain']:g}, "
        f"a rise by {n['settled'] / n['start_gain']:.2f} times against the paper's "
        f"{p['settled_gain'] / p['start_gain']:.2f}; the height stays within "
        f"{n['z_range'][0]:.2f}-{n['z_range'][1]:.2f} m."
    ]
    out.append(
        f"While the covariance is 0 the law multiplies K' by 1 + I cov* = {1 + n['i'] * n['cov_ref']:g} each sample "
        f"({n['per_second']:.4f} per second): from {n['start_gain']:g} to the settled {n['settled']:.2f} it needs "
        f"{n['law_time']:.1f} s; the covariance reaches its set point only after the oscillation has grown through "
        f"the delay and the window, so K' overshoots. The linear analysis puts the critical gain at "
        f"{n['z0']:g} m at K* = {n['critical']:.2f}"
        + (
            f", the describing function of the saturation at {n['saturated']:.2f}"
            if math.isfinite(n["saturated"])
            else ", and with the saturation no gain holds the set point there"
        )
        + "."
    )
    return out


def figure(out, name, d, title) -> list[str]:
    from ...plots import figure_rows
    from ..figures import save

    s, n = d["series"], d["numbers"]
    fig, axes = figure_rows(4, height=1.9)
    t = s["time"]
    axes[0].plot(t, s["z"], "k-", lw=0.9, label="height z")
    axes[1].plot(t, s["theta_measured"], color="m", lw=0.7, label="theta used for control")
    axes[1].plot(t, s["theta_z"], color="y", lw=0.7, alpha=0.8, label="true theta")
    axes[2].plot(t, s["gain"], color="lime", lw=0.8, label="K")
    axes[2].plot(t, s["gain_state"], "g--", lw=1.0, label="K'")
    axes[2].axhline(paper("robot.zoom")["settled_gain"], color="0.4", ls=":", lw=0.8, label="the paper's 4.6")
    axes[3].plot(t, s["cov"], "b-.", lw=0.8, label="cov(v_z', theta)")
    axes[3].axhline(n["cov_ref"], color="k", ls=":", lw=0.8, label="set point")
    if n["t_set"] is not None:
        for ax in axes:
            ax.axvline(n["t_set"], color="0.5", lw=0.6)
    for ax, lab in zip(axes, ("z [m]", "theta [1/s]", "gain [m]", "cov"), strict=True):
        ax.set_ylabel(lab, fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6, loc="upper right")
    axes[3].set_xlabel("time since the hover started [s] (grey: the covariance first reaches its set point)")
    axes[0].set_title(title, fontsize=9)
    return save(fig, out, name)
