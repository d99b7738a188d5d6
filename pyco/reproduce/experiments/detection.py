"""What the three detection experiments share: the sweep, its fit and spreads, why some runs do not detect."""

from __future__ import annotations

import numpy as np

from ...fitting import linear_fit
from ..compare import compare, compare_fit, describe, describe_fit
from ..context import column, detected, failed
from ..figures import scatter
from ..hypotheses import residual_spread, wind_correlation
from ..paper import paper
from .common import WINDS_QUICK, drag_setup, key_label, settings
from .setups import open_parameters, paper_rows, variant_failed, variant_rows

KEYS = ["controller.gain", "plant.parameters.wind_mean"]


def sweep(ctx, name, path) -> dict:
    """The detection sweep ``name`` (winds reduced with --quick): its rows and its own fit."""
    return ctx.sweep(name, path, quick_overrides=[f"sweep.plant.parameters.wind_mean={WINDS_QUICK}"], ok=detected)


def run(ctx, name, path, variant=None, explain=True) -> dict:
    """The sweep of the paper's setup, each run that did not detect rerun for the P loop's offset
    (its mechanism; not with ``explain`` false), and the sweep of pyco's ``variant`` ``(name, path,
    reason)`` beside it."""
    from .. import mechanisms as M

    res = sweep(ctx, name, path)
    rows = res["rows"]
    offsets = []
    for r in rows:
        if not explain or r.get("detection_height") is not None or r["stop_reason"] == "error":
            continue
        ov = [
            f"controller.gain={r['controller.gain']}",
            f"plant.parameters.wind_mean={r['plant.parameters.wind_mean']}",
        ]
        offsets.append({**M.p_loop_offset(path, ov, window=(5.0, 60.0)), "wind_mean": r["plant.parameters.wind_mean"]})
    out = {"name": name, "path": path, "rows": rows, "fit": res["fit"], "offsets": offsets, "quick": ctx.quick}
    if variant is not None:
        vname, vpath, reason = variant
        vres = sweep(ctx, f"{name}_{vpath.stem}", vpath)
        out["variant"] = {"name": vname, "path": vpath, "reason": reason, "rows": vres["rows"], "fit": vres["fit"]}
    return out


def spreads(rows) -> dict:
    """Per gain, the range of the detection heights over the winds (None: no run detected)."""
    out = {}
    for k in sorted({r["controller.gain"] for r in rows}):
        h = column([r for r in rows if r["controller.gain"] == k], "detection_height")
        h = h[np.isfinite(h)]
        out[k] = float(np.ptp(h)) if len(h) else None
    return out


def numbers(data, title) -> dict:
    from ... import scenario as sc

    name, path, rows = data["name"], data["path"], data["rows"]
    p = paper(name)
    # the sweep's own fit (with its columns and units), else one over the detected runs
    fit = data["fit"] or linear_fit(column(rows, "detection_gain"), column(rows, "detection_height"))
    spread = spreads(rows)
    fails = _failed(rows)
    setup = drag_setup(path)
    comps = compare_fit("detection height", fit, p.get("fit"), **setup)
    if "spread_over_winds" in p:
        worst = max((v for v in spread.values() if v is not None), default=None)
        comps.append(
            compare(
                "largest spread of the detection height over the winds", worst, p["spread_over_winds"], "m", **setup
            )
        )
    scn = sc.load(path)
    paper_rows(comps)
    corr = wind_correlation(rows, "detection_height")
    rec_variant = _variant_numbers(data.get("variant"), p)
    comps += rec_variant["comparisons"]
    n_failed = len(fails)  # the paper's setup's; the variant's are listed too
    fails += rec_variant["failed"]
    return {
        "title": title,
        "section": p["section"],
        "comparisons": comps,
        "failed": fails,
        "fits": {"detection height = a K + b": fit, **rec_variant["fits"]},
        "settings": {
            **settings(path),
            "spread_over_winds": spread,
            "wind_correlation": corr,
            **rec_variant["settings"],
        },
        "notes": open_parameters(path),
        "_setup": setup,
        "_detection": {
            "fit": fit,
            "paper_fit": p.get("fit"),
            "quick": data["quick"],
            "rows": len(rows),
            "failed": n_failed,
            "described": len(comps),
            "offsets": data["offsets"],
            "cov_threshold": scn.detector.cov_threshold,
            "forces": _forces(scn.plant.parameters),
            "correlation": corr,
            "variant": rec_variant["summary"],
        },
        "_data": _figure_data(rows, fit, p, path),
    }


def _failed(rows) -> list[dict]:
    """The runs that did not detect, a climb named as such."""
    fails = failed(rows, detected, KEYS, lambda r: "no detection" if r["stop_reason"] != "error" else "the run failed")
    for f in fails:
        if f["stop_reason"] == "runaway" and f["values"].keys() >= {"gain", "wind_mean"}:
            f["why"] = "ran away: climbs instead of landing"
    return fails


def _figure_data(rows, fit, p, path) -> dict:
    """What the scatter draws: the paper's setup's runs, its fit and the paper's."""
    return {
        "rows": rows,
        "fit": fit,
        "paper_fit": p.get("fit"),
        "x": "detection_gain",
        "y": "detection_height",
        "colour": "plant.parameters.wind_mean",
        "colour_label": key_label(path, "plant.parameters.wind_mean"),
        "xlabel": "gain K [m/s]",
        "ylabel": "detection height z [m]",
    }


def _variant_numbers(v, p) -> dict:
    """The variant's rows (its fit against the paper's), failed runs, settings and summary."""
    if v is None:
        return {"comparisons": [], "failed": [], "settings": {}, "summary": None, "fits": {}}
    rows = v["rows"]
    fit = v["fit"] or linear_fit(column(rows, "detection_gain"), column(rows, "detection_height"))
    fails = failed(rows, lambda r: r.get("detection_height") is not None, KEYS, lambda r: "no detection")
    comps = variant_rows(compare_fit("detection height", fit, p.get("fit")), v["name"], v["reason"])
    return {
        "comparisons": comps,
        "failed": variant_failed(fails, v["name"]),
        "settings": {"variant": {"name": v["name"], "reason": v["reason"], **settings(v["path"])}},
        "fits": {f"variant ({v['name']}): detection height = a K + b": fit},
        "summary": {
            "name": v["name"],
            "reason": v["reason"],
            "fit": fit,
            "rows": len(rows),
            "failed": len(fails),
            "correlation": wind_correlation(rows, "detection_height"),
            "spread": residual_spread(rows, "detection_gain", "detection_height"),
        },
    }


def _forces(par) -> str:
    return (
        "the drag and the propeller efficiency"
        if par.get("efficiency_slope") or par.get("efficiency_offset")
        else "the drag"
    )


def prose(rec) -> list[str]:
    d = rec["_detection"]
    comps = rec["comparisons"][: d["described"]]
    n_fail = d["failed"]
    out = [describe_fit("Detection height against gain", d["fit"], d["paper_fit"], quick=d["quick"])]
    out += [describe(c) for c in comps]
    out.append(
        f"{d['rows'] - n_fail} of {d['rows']} runs detected the oscillation"
        + (f"; {n_fail} did not (listed below)." if n_fail else ".")
    )
    out += [_why_no_detection(m, d) for m in d["offsets"]]
    out.append(_correlation_sentence("the paper's setup", d["correlation"]))
    v = d.get("variant")
    if v:
        out.append(
            f"Variant ({v['name']}; {v['reason']}): {v['rows'] - v['failed']} of {v['rows']} runs detect; "
            + describe_fit("its detection height against gain", v["fit"], d["paper_fit"], quick=d["quick"])
        )
        out.append(_correlation_sentence(f"the variant ({v['name']})", v["correlation"]))
    return out


def _correlation_sentence(which: str, c: dict) -> str:
    """The relation of the wind and the detection height, as Pearson's r (computed, not judged by eye)."""
    per = ", ".join(f"K = {k:g}: {'n/a' if r is None else f'{r:+.2f}'}" for k, r in c["per_gain"].items())
    res = c["residual"]
    return (
        f"Wind and detection height in {which} ({c['n']} detecting runs): Pearson's r of the wind with the "
        f"height within each gain {per}; with the residual of the fit on the gain "
        + ("n/a." if res is None else f"{res:+.2f} (r^2 = {res * res:.2f}).")
    )


def _why_no_detection(m: dict, d: dict) -> str:
    """Why a run of a detection sweep did not detect: the P loop's offset.

    The mean extra force of drag (and propeller efficiency) makes the fixed-gain loop hold
    theta = theta* + dF / (m K): a climb, or a descent too slow to reach, within the run, the
    height where the gain oscillates (the sweep's fit).
    """
    forces, dfit = d["forces"], d["fit"]
    verb = "add" if " and " in forces else "adds"
    edge = (
        f" (by the sweep's fit this gain oscillates near z = {dfit['a'] * m['gain'] + dfit['b']:.2f} m)"
        if dfit.get("a") is not None
        else ""
    )
    head = (
        f"K = {m['gain']:g}, wind {m['wind_mean']:+g} m/s: {forces} {verb} a mean force of "
        f"{m['extra_force']:+.3f} N (over 5 - 60 s) to the commanded thrust; a P loop then holds "
        f"theta = theta* + dF/(m K) = {m['theta_ref']:+g} {m['extra_force'] / m['gain']:+.4f} = "
        f"{m['predicted_theta']:+.4f} 1/s (measured mean {m['measured_theta']:+.4f} 1/s). "
    )
    if m["predicted_theta"] > 0:
        return head + (
            f"That is a climb: the extra force exceeds m K c^2 = {m['force_to_climb']:.2f} N, so the vehicle "
            "climbs at a constant relative rate (exponentially), ever farther from the height where this "
            f"gain oscillates{edge} (largest covariance {m['max_cov']:.3g} N/s against the threshold "
            f"{d['cov_threshold']:g}); "
            + (f"it stopped as runaway: {m['runaway']}." if m["runaway"] else f"it ended with {m['stop_reason']}.")
        )
    return head + (
        f"The descent is {abs(m['predicted_theta']):.4f} 1/s instead of {abs(m['theta_ref']):g} "
        f"1/s: within the run's {m['end_time']:.0f} s it reaches only {m['final_height']:.2f} m, "
        f"above the height where this gain oscillates{edge}: no detection."
    )


figure = scatter
