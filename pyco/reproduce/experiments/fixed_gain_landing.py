"""A fixed-gain landing and the detection of its self-induced oscillations (the paper's detection figure)."""

from __future__ import annotations

import numpy as np

from ..compare import CLOSE, compare, describe
from ..context import SCENARIOS
from ..figures import save_as
from ..paper import paper
from .common import drag_setup, settings
from .setups import hypothesis, open_parameters, paper_rows

PATH = SCENARIOS / "fixed_gain_landing.toml"


def run(ctx) -> dict:
    """The landing, and the hypotheses on its onset (the delay in frames, noise, the window) with the
    critical heights of the loop's analyses (:func:`pyco.reproduce.hypotheses.fixed_gain_hypotheses`)."""
    from ... import scenario as sc
    from ..hypotheses import fixed_gain_hypotheses

    return {"result": sc.run(sc.load(PATH)), "hypotheses": fixed_gain_hypotheses(ctx.quick)}


def numbers(data) -> dict:
    p = paper("fixed_gain_landing")
    r = data["result"]
    s = r.summary()
    # the onset: the first instant the descending robot moves up (its height starts to oscillate)
    up = np.nonzero((r["vz"] > 0) & (r.time > 0.5))[0]
    onset = float(r["z"][up[0]]) if len(up) else None
    onset_t = float(r.time[up[0]]) if len(up) else None
    rows = [
        compare("height at the onset of oscillation (first climb)", onset, p["onset_height"], "m", **drag_setup(PATH)),
        compare(
            "height at our detection (cov > threshold and theta > threshold)", s.get("detection_height"), None, "m"
        ),
        compare("time of the onset (first climb)", onset_t, None, "s"),
        compare("time of our detection", s.get("detection_time"), None, "s"),
    ]
    paper_rows(rows)
    h = data["hypotheses"]
    rows += _analysis_rows(h, p["onset_height"])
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
        "notes": open_parameters(PATH),
        "_detection": (s.get("detection_time"), s.get("detection_height")),
        "_hypotheses": h,
        "_paper_onset": p["onset_height"],
        "hypotheses": {k: v for k, v in h.items()},
        "_data": {
            "result": r,
            "onset": (onset_t, onset),
            "extra": {"fixed_gain_reconciliation": lambda f: reconciliation_figure(f, h, p["onset_height"])},
        },
    }


def _analysis_rows(h: dict, onset_height: float) -> list[dict]:
    """The critical heights (listed, not compared: they are no onset) and the hypotheses' first climbs
    against the paper's onset."""
    rows = []
    for key, what in (
        ("sampled_delayed", "the sampled-and-delayed loop (the runs' loop)"),
        ("pade_instability", "the continuous loop with a Pade delay, instability"),
    ):
        if h["critical"][key]:
            rows.append(compare(f"critical height of {what}", h["critical"][key]["height"], None, "m"))
    paper_rows(rows)
    for c in h["cases"]:
        climb = c["first_climb"]
        row = compare(
            f"hypothesis {c['detail']} = {c['value']}: onset (first climb)",
            climb["height"] if climb else None,
            onset_height,
            "m",
            **hypothesis(f"{c['detail']} = {c['value']}"),
        )
        rows.append(row)
    return rows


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
    return out + [reconciliation(rec["_hypotheses"], rec["_paper_onset"])]


def reconciliation(h: dict, paper_onset: float) -> str:
    """The one paragraph that puts the paper's onset, ours, our detection and the critical heights together."""
    b, c = h["base"], h["critical"]
    sd, pade_i, pade_o, zoh = c["sampled_delayed"], c["pade_instability"], c["pade_onset"], c["zoh_only"]
    passed = b["critical_passed"]
    climb, det, seen = b["first_climb"], b["detection"], b["visible"]
    text = (
        f"Reconciliation: the paper sees the height oscillate from about {paper_onset:g} m; in pyco the landing "
        f"(K = {h['gain']:g}, T = {h['period']:g} s, delay {h['delay']:g} s = {h['delay'] / h['period']:.3f} "
        f"frames: whole and exact are the same) first climbs at {climb['height']:.3f} m, its |theta - theta*| "
        f"first exceeds {b['visible_threshold']:g} 1/s at {seen['height']:.3f} m and the detector fires at "
        f"{det['height']:.3f} m. The loop the runs fly (sampled, {c['frames']}-frame delay, at v = theta* z) is "
        f"unstable below {sd['height']:.2f} m (K*/z = {sd['gain_over_height']:.2f} 1/s); the continuous loop "
        f"with a Pade delay below {pade_i['height']:.2f} m"
        + (
            f" (its poles turn complex, the onset of oscillation in the paper's root locus, "
            f"below {pade_o['height']:.1f} m)"
            if pade_o
            else ""
        )
        + f"; the ZOH loop without the delay only below {zoh['height']:.2f} m. "
    )
    if passed and climb:
        text += (
            f"The landing passes {sd['height']:.2f} m at t = {passed['time']:.2f} s and climbs first at "
            f"t = {climb['time']:.2f} s: without noise the oscillation grows for "
            f"{climb['time'] - passed['time']:.1f} s "
            f"from the start transient's residue before it shows, while z falls by the factor "
            f"{sd['height'] / climb['height']:.1f}. "
        )
    moved = [(x, x["first_climb"]["height"]) for x in h["cases"] if x["first_climb"]]

    def names(sel):
        return "; ".join(f"{x['detail']} {x['value']}" for x, _ in sel) or "none"

    near = [(x, z) for x, z in moved if abs(z - paper_onset) <= CLOSE * paper_onset]
    above = [(x, z) for x, z in moved if z > (1 + CLOSE) * paper_onset]
    return text + (
        "With one unstated detail changed the first climb moves to: "
        + "; ".join(f"{x['detail']} {x['value']}: {z:.2f} m" for x, z in moved)
        + f". Within {CLOSE:.0%} of the paper's {paper_onset:g} m: {names(near)}; above it: {names(above)} "
        "(tested hypotheses, none adopted)."
    )


def reconciliation_figure(path, h: dict, paper_onset: float) -> list[str]:
    """The heights of the reconciliation on one axis: the paper's onset, pyco's onsets and detection,
    the critical heights of the analyses, and the first climbs of the hypotheses."""
    from ...plots import figure_rows

    fig, axes = figure_rows(1, height=3.6)
    ax = axes[0]
    b, c = h["base"], h["critical"]
    items = [("paper's onset", paper_onset, "k")]
    items += [
        (f"pyco: {k.replace('_', ' ')}", b[k]["height"], "tab:red")
        for k in ("first_climb", "visible", "detection")
        if b[k]
    ]
    items += [
        (f"critical: {k.replace('_', ' ')}", c[k]["height"], "tab:blue")
        for k in ("sampled_delayed", "pade_instability", "zoh_only")
        if c[k]
    ]
    items += [
        (f"hypothesis {x['detail']} {x['value']}", x["first_climb"]["height"], "tab:green")
        for x in h["cases"]
        if x["first_climb"]
    ]
    ys = np.arange(len(items))
    ax.scatter([v for _, v, _ in items], ys, c=[col for _, _, col in items], s=28, zorder=3)
    ax.set_yticks(ys, [lab for lab, _, _ in items], fontsize=6)
    ax.axvline(paper_onset, color="k", lw=0.8, ls=":")
    ax.set_xlabel("height z [m]")
    ax.set_xscale("log")
    ax.set_title(f"Fixed-gain landing K = {h['gain']:g}: onset, detection and critical heights", fontsize=8)
    fig.subplots_adjust(left=0.34, bottom=0.16, right=0.97)
    save_as(fig, path)
    return [path.name]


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
    save_as(fig, out / f"{name}.png")
    return [f"{name}.png"]
