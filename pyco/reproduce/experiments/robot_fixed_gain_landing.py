"""The robot's fixed-gain landings (the paper's "Indoor Experiments", first figure).

The paper lands the AR drone at ``theta* = -0.1`` with ``K = 1, 2, 3`` and marks the first
instant at which ``cov(v_z', theta)`` reaches 0.1 (which triggers the drone's automatic
landing); its claim: "higher gains lead to an instability at larger heights".  It gives no
numbers.  Here: the same landings (``scenarios/paper/robot_fixed_gain_landing.toml``), the
height at which the covariance first reaches 0.1 (the paper's mark) and first exceeds 0.01
(an earlier sign), beside the height at which the linear analysis of this loop puts the
instability, ``z* = (z/K*) K`` (:mod:`pyco.analysis.velocity`).
"""

from __future__ import annotations

import numpy as np

from ..compare import compare, variant
from ..context import PAPER, Context, detected, failed
from ..paper import paper
from ..scoring import sample_mask
from . import robot
from .common import settings
from .robot import critical

NAME = "robot_fixed_gain_landing"
SCENARIO = PAPER / f"{NAME}.toml"
#: an earlier sign of the oscillation than the paper's mark (the detection threshold of the paper's simulations)
EARLY_COV = 0.01


def run(ctx: Context) -> dict:
    """The three landings (their time series) and the analysis' slope z/K* of this loop."""
    from ... import scenario as sc

    scn = sc.load(SCENARIO)
    res = ctx.sweep(NAME, SCENARIO, overrides=["sweep.timeseries=true"], ok=detected)
    traces = []
    for r in res["rows"]:
        ts = ctx.timeseries(NAME, r["run_id"], ("z", "cov"))
        m = sample_mask(ts["time"], scn.observer.period)
        traces.append({"row": r, "t": ts["time"][m], "z": ts["z"][m], "cov": ts["cov"][m]})
    (crit,) = critical(SCENARIO, [1.0])
    return {
        "traces": traces,
        "slope": crit.slope,
        "threshold": scn.detector.cov_threshold,
        "theta_ref": scn.controller.theta_ref,
        "z0": float(scn.plant.parameters["z0"]),
    }


def _first(t, z, cov, level):
    """Time and height of the first sample with cov >= level (None, None if none)."""
    hit = np.flatnonzero(np.asarray(cov) >= level)
    return (None, None) if not len(hit) else (float(t[hit[0]]), float(z[hit[0]]))


def _per_gain(tr, data) -> dict:
    """One landing's numbers: where cov first reaches the paper's mark and the earlier level."""
    k = float(tr["row"]["controller.gain"])
    t_mark, z_mark = _first(tr["t"], tr["z"], tr["cov"], data["threshold"])
    _, z_early = _first(tr["t"], tr["z"], tr["cov"], EARLY_COV)
    return {
        "gain": k,
        "mark_time": t_mark,
        "mark_height": z_mark,
        "early_height": z_early,
        "critical_height": data["slope"] * k,
        "stop_reason": tr["row"].get("stop_reason"),
        "final_height": tr["row"].get("final_height"),
        "max_cov": float(np.max(tr["cov"])),
    }


def numbers(data: dict) -> dict:
    p = paper("robot.fixed_gain_landing")
    per_gain = [_per_gain(tr, data) for tr in data["traces"]]
    per_gain.sort(key=lambda g: g["gain"])
    comps = []
    early = variant(
        f"onset at cov = {EARLY_COV:g}",
        f"an earlier sign of the oscillation than the paper's mark (cov = {EARLY_COV:g}, the detection threshold of "
        "the paper's simulations): how the onset is defined",
    )
    for key, level, setup in (("mark_height", data["threshold"], {}), ("early_height", EARLY_COV, early)):
        for lo, hi in zip(per_gain, per_gain[1:], strict=False):
            comps.append(
                compare(
                    f"height at cov = {level:g}, K = {hi['gain']:g} against K = {lo['gain']:g} (the paper: higher)",
                    hi[key],
                    lo[key],
                    "m",
                    what=f"K = {lo['gain']:g}",
                    claim="larger",
                    **setup,
                )
            )
    for g in per_gain:
        comps.append(
            compare(
                f"height at cov = {data['threshold']:g}, K = {g['gain']:g}, against the analysis' critical height",
                g["mark_height"],
                g["critical_height"],
                "m",
                what="analysis",
            )
        )
    by_gain = {g["gain"]: g for g in per_gain}
    rows = [tr["row"] for tr in data["traces"]]
    fails = failed(
        rows,
        detected,
        ["controller.gain"],
        lambda r: (
            f"cov never reached {data['threshold']:g} (at most {by_gain[float(r['controller.gain'])]['max_cov']:.3f})"
        ),
    )
    return {
        "title": f"Robot fixed-gain landings, K = {', '.join(format(g['gain'], 'g') for g in per_gain)}",
        "section": paper("robot.section") + ", " + p["section"],
        "comparisons": comps,
        "failed": fails,
        "fits": {},
        "settings": settings(SCENARIO),
        "notes": (
            f"The paper gives only its figure (gains {p['gains']}, theta* = {p['theta_ref']:g} 1/s, the mark at "
            f"cov = {p['cov_mark']:g}) and the claim that higher gains become unstable at larger heights; the "
            "start height, the delay, the window and the noise are our choices (the scenario file lists them). "
            + robot.unknowns(SCENARIO)
        ),
        "_numbers": {"per_gain": per_gain, "slope": data["slope"], "z0": data["z0"], "threshold": data["threshold"]},
        "_data": {"traces": data["traces"], "per_gain": per_gain, "threshold": data["threshold"]},
    }


def prose(rec: dict) -> list[str]:
    n = rec["_numbers"]
    g = n["per_gain"]
    out = [
        f"From {n['z0']:g} m: "
        + "; ".join(
            f"K = {x['gain']:g}: "
            + (
                f"cov reaches {n['threshold']:g} at {x['mark_height']:.2f} m (t = {x['mark_time']:.1f} s)"
                if x["mark_height"] is not None
                else f"cov never reaches {n['threshold']:g} (at most {x['max_cov']:.3f}; {x['stop_reason']})"
            )
            + (f", exceeds {EARLY_COV:g} at {x['early_height']:.2f} m" if x["early_height"] is not None else "")
            + f", the analysis' critical height {x['critical_height']:.2f} m"
            for x in g
        )
        + "."
    ]
    for key, level, what in (
        ("mark_height", n["threshold"], "the paper's mark"),
        ("early_height", EARLY_COV, "an earlier sign (our choice)"),
    ):
        seen = [x for x in g if x[key] is not None]
        pairs = list(zip(seen, seen[1:], strict=False))
        higher = sum(b[key] > a[key] for a, b in pairs)
        out.append(
            f"The paper's claim (higher gains, instability at larger heights), on the heights at cov = {level:g} "
            f"({what}): the higher gain is higher in {higher} of {len(pairs)} pairs of landings that reach it "
            f"({len(g) - len(seen)} of {len(g)} never do)."
        )
    out.append(f"The analysis' critical height z* = {n['slope']:.3f} K rises with K by construction.")
    return out


def figure(out, name, d, title) -> list[str]:
    from ...plots import figure_rows
    from ..figures import save

    fig, axes = figure_rows(2, height=3.0)
    for tr, g, style in zip(d["traces"], d["per_gain"], ("g-", "b-.", "r--"), strict=False):
        axes[0].plot(tr["t"], tr["z"], style, lw=1.0, label=f"K = {g['gain']:g}")
        axes[1].plot(tr["t"], tr["cov"], style, lw=1.0)
        if g["mark_time"] is not None:
            for ax in axes:
                ax.axvline(g["mark_time"], color=style[0], ls=":", lw=0.9)
        axes[0].axhline(g["critical_height"], color=style[0], lw=0.6, alpha=0.5)
    axes[1].axhline(d["threshold"], color="0.4", lw=0.8, label=f"cov = {d['threshold']:g}")
    axes[0].set_ylabel("height z [m]")
    axes[1].set_ylabel("cov(v_z', theta)")
    axes[1].set_xlabel("time [s] (dotted: cov first reaches the mark; faint: the analysis' critical height)")
    axes[0].set_title(title, fontsize=9)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    return save(fig, out, name)
