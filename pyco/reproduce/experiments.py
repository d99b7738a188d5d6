"""The paper's simulation experiments: each computes a record of numbers and arrays, no drawing.

A record is a dict::

    {"title", "section", "comparisons": [compare(...) rows], "findings": [sentences],
     "failed": [runs that did not detect / converge / land, with their parameters and final state],
     "fits": {...}, "settings": {...}, "notes": str, "_data": {arrays for the figure}}

``_data`` is not written to ``results.json``; :mod:`pyco.reproduce.figures` draws from it.
The paper's numbers come from ``paper.toml`` (:func:`pyco.reproduce.paper.paper`), the
settings from the scenario files the experiments run.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..fitting import linear_fit
from .compare import compare, compare_fit, describe, describe_fit, enough, fit_line
from .context import PAPER, SCENARIOS, Context, column, failed
from .paper import paper


def _settings(path, overrides=()) -> dict:
    """The tables of a scenario file as written (the file is the one source of the settings)."""
    from .. import scenario as sc

    scn = sc.load(path, overrides)
    keep = ("plant", "observer", "controller", "covariance", "detector", "adaptive", "supervisor")
    out: dict = {
        "scenario": str(path.relative_to(SCENARIOS.parent)) if path.is_relative_to(SCENARIOS.parent) else str(path)
    }
    for t in keep:
        if t in scn.raw:
            out[t] = dict(scn.raw[t])
    if overrides:
        out["overrides"] = list(overrides)
    return out


def _key_label(path, key: str) -> str:
    """``key``'s last name with its unit, for a colour bar: a plant parameter's unit is the FMU's."""
    from .. import scenario as sc
    from ..fmu import read_description
    from ..scenario.load import resolve_fmu

    name = key.split(".")[-1]
    if not key.startswith("plant.parameters."):
        return name
    md = read_description(resolve_fmu(sc.load(path)))
    var = next((v for v in md.modelVariables if v.name == name), None)
    unit = var and (var.unit or (var.declaredType.unit if var.declaredType else None))
    return f"{name} [{unit}]" if unit else name


# --------------------------------------------------------------------------- thrust-based
def perfect_landing_thrust(ctx: Context) -> dict:
    """Thrust of a perfect constant-divergence landing versus height (the plant FMU's own
    right-hand side, solved for the thrust that gives a_z = c^4 z at v_z = -c^2 z)."""
    from ..analysis import ModelExchange, default_fmu

    p = paper("perfect_landing_thrust")
    c2 = 0.1  # not stated in the paper (see notes)
    zs = np.linspace(0.0, 10.0, 201)
    cases = {
        "vacuum": {"rho": 0.0},
        "still air": {},
        "wind -1 m/s": {"wind_mean": -1.0},
        "wind +1 m/s": {"wind_mean": 1.0},
    }
    curves = {}
    for label, par in cases.items():
        me = ModelExchange(default_fmu("z"), par)
        try:
            thrusts, thrust = [], p["m"] * p["g"]
            for z in zs:
                target = c2 * c2 * z
                for _ in range(30):  # Newton on der(vz)(thrust) = target
                    f0 = me.derivatives([z, -c2 * z], {"thrust": thrust})[1] - target
                    f1 = me.derivatives([z, -c2 * z], {"thrust": thrust + 1e-6})[1] - target
                    step = f0 / ((f1 - f0) / 1e-6)
                    thrust -= step
                    if abs(step) < 1e-12:
                        break
                thrusts.append(thrust)
            curves[label] = np.array(thrusts)
        finally:
            me.close()
    target = curves["wind -1 m/s"][0]
    still = curves["still air"]
    k = int(np.argmax(still >= target))
    reading = float(np.interp(target, still[max(k - 1, 0) : k + 1], zs[max(k - 1, 0) : k + 1])) if k else None
    fit = linear_fit(zs, curves["vacuum"])
    m = p["m"]
    rows = [
        compare(
            "still-air height with the thrust of a -1 m/s wind at 0 m",
            reading,
            p["still_air_height_equivalent_to_wind_minus_1_at_0m"],
            "m",
        ),
        compare("vacuum: slope of thrust against height (analytic m c^4)", fit["a"], m * c2**2, "N/m", what="analytic"),
        compare("vacuum: thrust at 0 m (analytic m g)", fit["b"], m * p["g"], "N", what="analytic"),
    ]
    return {
        "title": "Thrust versus height in a perfect constant-divergence landing",
        "section": p["section"],
        "comparisons": rows,
        "findings": [describe(r) for r in rows],
        "failed": [],
        "fits": {"vacuum thrust = a z + b": fit},
        "settings": {"c2": c2, **{k: p[k] for k in ("m", "rho", "C_D", "A")}},
        "notes": "The paper does not state c^2 for this figure; we use 0.1 (the reading depends on it). "
        "The thrusts are solved from the plant FMU's right-hand side (Model Exchange).",
        "_data": {"zs": zs, "curves": curves, "target": target, "reading": reading, "c2": c2},
    }


# --------------------------------------------------------------------------- stability
def root_locus(ctx: Context) -> dict:
    from .. import analysis as st
    from ..analysis import default_fmu

    p = paper("root_locus")
    fmu = default_fmu("z")
    drag, theta_ref, T, d = p["drag_per_mass"], -0.01, p["period"], p["delay"]
    discrete, continuous = [], []
    for z in (1.0, 10.0):
        plant = st.plant_at(z, theta_ref * z, drag, 0.0, "z", fmu)
        discrete.append(st.critical_gain_discrete(z, T, vz=theta_ref * z, drag=drag, plant=plant))
        continuous.append(st.continuous_gains(z, d, 2, drag=drag, theta_ref=theta_ref, plant=plant))
    rows = [
        compare(
            f"ZOH critical gain at z = {r.z:g} m (paper's law 2 z / T)",
            r.critical_gain,
            2 * r.z / r.period,
            "m/s",
            what="analytic",
        )
        for r in discrete
    ]
    rows.append(
        compare(
            "continuous loop, onset of oscillation at z = 10 m",
            continuous[1].onset_gain,
            p["continuous_onset_gain_z10"],
            "m/s",
        )
    )
    rows.append(compare("continuous loop, instability at z = 10 m", continuous[1].instability_gain, None, "m/s"))
    return {
        "title": f"Root loci: ZOH loop (T = {T:g} s) and continuous loop with a {d:g} s delay (Pade 2)",
        "section": p["section"],
        "comparisons": rows,
        "findings": [describe(r, close=0.01) for r in rows],
        "failed": [],
        "fits": {},
        "settings": {"period": T, "delay": d, "pade_order": 2, "drag_per_mass": drag, "theta_ref": theta_ref},
        "notes": "Plant linearized from the FMU (Model Exchange).",
        "_data": {"discrete": discrete, "continuous": continuous},
    }


# --------------------------------------------------------------------------- detection
def fixed_gain_landing(ctx: Context) -> dict:
    from .. import scenario as sc

    p = paper("fixed_gain_landing")
    path = SCENARIOS / "fixed_gain_landing.toml"
    r = sc.run(sc.load(path))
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
    findings = [describe(rows[0])]
    if s.get("detection_height") is not None and onset is not None:
        findings.append(
            f"Our detector fires at t = {s['detection_time']:.2f} s, "
            f"{s['detection_time'] - onset_t:.2f} s after the onset, at z = {s['detection_height']:.3f} m "
            "(theta > threshold needs the robot to be climbing); the paper gives no number for its "
            "detection, only the figure's line."
        )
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
        "findings": findings,
        "failed": fails,
        "fits": {},
        "settings": _settings(path),
        "notes": "",
        "_data": {"result": r, "onset": (onset_t, onset)},
    }


WINDS_QUICK = "[-3.0, 0.0, 3.0]"


def _detection(ctx: Context, name: str, path, title: str) -> dict:
    p = paper(name)
    res = ctx.sweep(name, path, quick_overrides=[f"sweep.plant.parameters.wind_mean={WINDS_QUICK}"])
    rows = res["rows"]
    fit = res["fit"] or linear_fit(column(rows, "detection_gain"), column(rows, "detection_height"))
    spreads = {}
    for k in sorted({r["controller.gain"] for r in rows}):
        h = column([r for r in rows if r["controller.gain"] == k], "detection_height")
        h = h[np.isfinite(h)]
        spreads[k] = float(np.ptp(h)) if len(h) else None
    keys = ["controller.gain", "plant.parameters.wind_mean"]
    fails = failed(
        rows,
        lambda r: r.get("detection_height") is not None,
        keys,
        lambda r: "no detection" if r["stop_reason"] != "error" else "the run failed",
    )
    comps = compare_fit("detection height", fit, p.get("fit"))
    if "spread_over_winds" in p:
        worst = max((v for v in spreads.values() if v is not None), default=None)
        comps.append(
            compare("largest spread of the detection height over the winds", worst, p["spread_over_winds"], "m")
        )
    findings = [describe_fit("Detection height against gain", fit, p.get("fit"), quick=ctx.quick)]
    findings += [describe(c) for c in comps]
    findings.append(
        f"{len(rows) - len(fails)} of {len(rows)} runs detected the oscillation"
        + (f"; {len(fails)} did not (listed below)." if fails else ".")
    )
    rec = {
        "title": title,
        "section": p["section"],
        "comparisons": comps,
        "findings": findings,
        "failed": fails,
        "fits": {"detection height = a K + b": fit},
        "settings": {**_settings(path), "spread_over_winds": spreads},
        "notes": "",
        "_data": {
            "rows": rows,
            "fit": fit,
            "paper_fit": p.get("fit"),
            "x": "detection_gain",
            "y": "detection_height",
            "colour": "plant.parameters.wind_mean",
            "colour_label": _key_label(path, "plant.parameters.wind_mean"),
            "xlabel": "gain K [m/s]",
            "ylabel": "detection height z [m]",
        },
    }
    _why_no_detection(rec, path)
    return rec


def _why_no_detection(rec: dict, path) -> None:
    """Why the runs of a detection sweep that did not detect did not: the P loop's offset.

    Each failed run is rerun; the mean extra force of drag (and propeller efficiency) makes the
    fixed-gain loop hold theta = theta* + dF / (m K): a climb, or a descent too slow to reach,
    within the run, the height where the gain oscillates (the sweep's fit).
    """
    from .. import scenario as sc
    from . import mechanisms as M

    scn = sc.load(path)
    par = scn.plant.parameters
    forces = (
        "the drag and the propeller efficiency"
        if par.get("efficiency_slope") or par.get("efficiency_offset")
        else "the drag"
    )
    verb = "add" if " and " in forces else "adds"
    dfit = rec["fits"]["detection height = a K + b"]
    for f in rec["failed"]:
        v = f["values"]
        if "gain" not in v or "wind_mean" not in v or f["stop_reason"] == "error":
            continue
        m = M.p_loop_offset(
            path,
            [f"controller.gain={v['gain']}", f"plant.parameters.wind_mean={v['wind_mean']}"],
            window=(5.0, 60.0),
        )
        climbs = m["predicted_theta"] > 0
        edge = (
            f" (by the sweep's fit this gain oscillates near z = {dfit['a'] * m['gain'] + dfit['b']:.2f} m)"
            if dfit.get("a") is not None
            else ""
        )
        f["why"] = "ran away: climbs instead of landing" if f["stop_reason"] == "runaway" else f["why"]
        rec["findings"].append(
            f"K = {v['gain']:g}, wind {v['wind_mean']:+g} m/s: {forces} {verb} a mean force of "
            f"{m['extra_force']:+.3f} N (over 5 - 60 s) to the commanded thrust; a P loop then holds "
            f"theta = theta* + dF/(m K) = {m['theta_ref']:+g} {m['extra_force'] / m['gain']:+.4f} = "
            f"{m['predicted_theta']:+.4f} 1/s (measured mean {m['measured_theta']:+.4f} 1/s). "
            + (
                f"That is a climb: the extra force exceeds m K c^2 = {m['force_to_climb']:.2f} N, so the vehicle "
                "climbs at a constant relative rate (exponentially), ever farther from the height where this "
                f"gain oscillates{edge} (largest covariance {m['max_cov']:.3g} N/s against the threshold "
                f"{scn.detector.cov_threshold:g}); "
                + (f"it stopped as runaway: {m['runaway']}." if m["runaway"] else f"it ended with {m['stop_reason']}.")
                if climbs
                else f"The descent is {abs(m['predicted_theta']):.4f} 1/s instead of {abs(m['theta_ref']):g} "
                f"1/s: within the run's {m['end_time']:.0f} s it reaches only {m['final_height']:.2f} m, "
                f"above the height where this gain oscillates{edge}: no detection."
            )
        )


def detection_p(ctx: Context) -> dict:
    return _detection(
        ctx, "detection_p", PAPER / "detection_p.toml", "Detection height versus gain, P controller, winds -3 ... 3 m/s"
    )


def detection_pi(ctx: Context) -> dict:
    rec = _detection(ctx, "detection_pi", PAPER / "detection_pi.toml", "Detection height versus gain, PI controller")
    # the paper's claim: with the integrator the detection heights are much closer together than with P
    p_rows = ctx.sweep(
        "detection_p", PAPER / "detection_p.toml", quick_overrides=[f"sweep.plant.parameters.wind_mean={WINDS_QUICK}"]
    )["rows"]
    pi_spread = rec["settings"]["spread_over_winds"]
    for k, v in pi_spread.items():
        h = column([r for r in p_rows if r["controller.gain"] == k], "detection_height")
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
    spread_rows = [c for c in rec["comparisons"] if c.get("claim") and c["paper"]]
    shrink = [c["ours"] / c["paper"] for c in spread_rows]
    if shrink:
        n_ok = sum(1 for c in spread_rows if c["ours"] < c["paper"])
        rec["findings"].append(
            f"The PI controller's spread of the detection height over the winds is "
            f"{min(shrink):.2f} - {max(shrink):.2f} times the P controller's at the same gains: smaller at "
            f"{n_ok} of {len(spread_rows)} gains (the paper claims a direction, not a number: the detection "
            f"heights are much closer together with PI)."
        )
    return rec


def detection_gusts(ctx: Context) -> dict:
    from .. import scenario as sc

    p = paper("detection_gusts")
    rec = _detection(
        ctx,
        "detection_gusts",
        PAPER / "detection_gusts.toml",
        f"Detection height versus gain in gusts (W = {p['gust_amplitude']:g}, "
        f"a = {p['gust_frequency']:g}) with propeller efficiency",
    )
    # the paper's literal b = c = 0.5: how far does the vehicle get?
    ov = [
        f"plant.parameters.efficiency_slope={p['efficiency_slope']}",
        f"plant.parameters.efficiency_offset={p['efficiency_offset']}",
        "controller.gain=30.0",
    ]
    s = sc.run(sc.load(PAPER / "detection_gusts.toml", ov)).summary()
    rec["failed"].append(
        {
            "values": {
                "gain": 30.0,
                "efficiency_slope": p["efficiency_slope"],
                "efficiency_offset": p["efficiency_offset"],
            },
            "stop_reason": s["stop_reason"],
            "end_time": s["end_time"],
            "final_height": s.get("final_height"),
            "why": "the paper's b = c = 0.5",
        }
    )
    scn = rec["settings"]["plant"]["parameters"]
    rec["findings"].append(
        f"With the paper's b = c = {p['efficiency_slope']:g} the efficiency max(u - b v_air u - c v_air, 0) "
        f"vanishes once the air speed reaches about 1/b = {1 / p['efficiency_slope']:g} m/s, which the "
        f"{p['gust_amplitude']:g} m/s gust exceeds: the K = 30 run ends with '{s['stop_reason']}' after "
        f"{s['end_time']:.2f} s. The sweep uses b = {scn.get('efficiency_slope')}, c = "
        f"{scn.get('efficiency_offset')} instead."
    )
    return rec


# --------------------------------------------------------------------------- adaptive gain
def _swept_keys(rows) -> list[str]:
    return [k for k in rows[0] if "." in k or k == "seed"] if rows else []


def _converged_sweep(
    ctx,
    name,
    path,
    title,
    quick,
    paper_fit,
    predicted=None,
    colour="plant.parameters.wind_mean",
    xlabel="gain K at convergence [m/s]",
    section="",
    keys=None,
    unit_a="s",
):
    res = ctx.sweep(name, path, quick_overrides=quick)
    rows = res["rows"]
    ok = [r for r in rows if r.get("stop_reason") == "converged"]
    fit = enough(linear_fit(column(ok, "converged_gain"), column(ok, "converged_height")))
    keys = keys or _swept_keys(rows)
    fails = failed(
        rows,
        lambda r: r.get("stop_reason") == "converged",
        keys,
        lambda r: "did not converge" if r["stop_reason"] != "error" else "the run failed",
    )
    comps = compare_fit("ours against the paper", fit, paper_fit, unit_a)
    findings = [describe_fit("Converged gain and height", fit, paper_fit, quick=ctx.quick)]
    if predicted is not None:
        comps += compare_fit(
            "ours against the loop's analysis", fit, [predicted.slope, predicted.intercept], unit_a, what="analysis"
        )
        findings.append(
            f"The stability analysis of this loop predicts {fit_line(predicted)} "
            f"(critical gain K* over the same heights); our slope is "
            f"{fit['a'] / predicted.slope:.2f} times that."
            if fit.get("a") is not None
            else f"The stability analysis of this loop predicts {fit_line(predicted)}."
        )
    findings.append(
        f"{len(ok)} of {len(rows)} runs converged" + (f"; {len(fails)} did not (listed below)." if fails else ".")
    )
    return {
        "title": title,
        "section": section,
        "comparisons": comps,
        "findings": findings,
        "failed": fails,
        "fits": {"converged height = a K + b": fit},
        "settings": _settings(path),
        "notes": "",
        "_data": {
            "rows": ok,
            "fit": fit,
            "paper_fit": paper_fit,
            "x": "converged_gain",
            "y": "converged_height",
            "colour": colour,
            "colour_label": _key_label(path, colour) if colour else None,
            "xlabel": xlabel,
            "ylabel": "height z [m]",
            "predicted": _ab(predicted),
        },
    }


def _ab(line) -> dict | None:
    return None if line is None else {"a": line.slope, "b": line.intercept}


def _thrust_loop_line(path, heights, theta_ref=0.0, axis="z", wind=0.0):
    """The analysis' edge-of-oscillation line of a scenario's loop (period, delay in samples, drag)."""
    from .. import scenario as sc
    from ..analysis import edge_of_oscillation_line

    scn = sc.load(path)
    T = scn.controller.period or scn.observer.period
    n = int(round(scn.observer.delay / T))
    par = scn.plant.parameters
    from ..fmu import FmuPlant
    from ..scenario.load import resolve_fmu

    plant = FmuPlant(resolve_fmu(scn), parameters=par)
    drag = 0.5 * plant.parameter("rho") * plant.parameter("C_D") * plant.parameter("A") / plant.parameter("m")
    return edge_of_oscillation_line(heights, T, n, drag=drag, theta_ref=theta_ref, axis=axis, wind=wind)


def hover_adaptive(ctx: Context) -> dict:
    from .. import scenario as sc
    from . import mechanisms as M

    p = paper("hover_adaptive")
    path = PAPER / "hover_adaptive.toml"
    quick = ["sweep.plant.parameters.z0=[5.0, 20.0, 50.0]", f"sweep.plant.parameters.wind_mean={WINDS_QUICK}"]
    heights = [5.0, 20.0, 50.0] if ctx.quick else [5.0 * k for k in range(1, 11)]
    pred = _thrust_loop_line(path, heights)
    rec = _converged_sweep(
        ctx,
        "hover_adaptive",
        path,
        "Hover with adaptive gain (the paper's law as published): gain and height at convergence",
        quick,
        p["fit"],
        pred,
        section=p["section"],
    )
    scn = sc.load(path)
    ad = scn.adaptive
    rows = ctx.sweep("hover_adaptive", path, quick_overrides=quick)["rows"]
    keys = _swept_keys(rows)
    fit = rec["fits"]["converged height = a K + b"]
    findings = rec["findings"]

    # 1. z/K against height in still air: the analysis, and the propellers' clip at 0 N
    edges = M.hover_edges(path, heights)
    ok = [e for e in edges if e["stop_reason"] == "converged"]
    if ok:
        dev = max(abs(e["predicted_z_over_k"] / e["z_over_k"] - 1) for e in ok)
        clipped = [e for e in ok if e["clipped"]]
        lo, hi = ok[0], ok[-1]
        findings.append(
            f"In still air the converged z/K {'falls' if hi['z_over_k'] < lo['z_over_k'] else 'rises'} from "
            f"{lo['z_over_k']:.3f} s at {lo['height']:.1f} m to "
            f"{hi['z_over_k']:.3f} s at {hi['height']:.1f} m, while the analysis' z/K* of the loop is "
            f"{lo['analysis_z_over_k']:.4f} - {hi['analysis_z_over_k']:.4f} s at those heights. "
            + (
                f"At {len(clipped)} of {len(ok)} heights (the lowest at {clipped[0]['height']:.1f} m), the commanded "
                "thrust's oscillation on the edge "
                f"(half-range {clipped[0]['thrust_half_range']:.1f} N there, {hi['thrust_half_range']:.1f} N at "
                f"{hi['height']:.1f} m) reaches below 0 N, where the plant clips it (the propellers cannot pull "
                f"down: thrust_effective = max(thrust, 0)); the clip lowers the loop's effective gain by its "
                f"describing function N ({clipped[0]['clip_gain']:.2f} - {min(e['clip_gain'] for e in ok):.2f}), "
                "so the edge needs K = K*/N. "
                if clipped
                else "The commanded thrust stays above 0 N at every height. "
            )
            + f"The prediction z/K = N z/K* (with the measured thrust range) is within {dev:.0%} of the measured "
            f"z/K at every height."
        )
    # 2. the runaways: how they got there
    away = [r for r in rows if r.get("stop_reason") == "runaway"]
    traces = []
    for r in away:
        m = M.hover_runaway(path, r, keys)
        traces.append((r, m))
        vals = ", ".join(f"{k.split('.')[-1]} = {r[k]:g}" for k in keys if k in r)
        flip = m["cause"] == "gain_sign"
        findings.append(
            f"Runaway ({vals}): "
            + (
                f"the commanded thrust first fell below 0 N at t = {m['first_clip_time']:.1f} s "
                f"(z = {m['first_clip_height']:.1f} m); the clipped half-cycles push the vehicle up (it climbed "
                f"{m['climb']:.1f} m, to {m['height']:.1f} m); "
                if m["first_clip_time"] is not None
                else ""
            )
            + f"in the 10 s before the stop the covariance of the saturated cycle was negative in "
            f"{m['negative_cov_share']:.0%} of the samples (then e_cov > cov_ref and the law raises the gain)"
            + (
                f"; at t = {m['end_time']:.2f} s the covariance reached {m['cov_at_stop']:.3g} N/s > cov_ref + 1/P "
                f"= {m['cov_flip']:.3g} N/s, so the gain used, K'(1 + P e_cov), turned negative "
                f"({m['gain_at_stop']:.4g}): the loop's feedback changed sign and the run stopped as runaway."
                if flip
                else f"; it stopped as runaway ({m['cause']}) at t = {m['end_time']:.2f} s."
            )
        )
    # 3. the onboard clip of the covariance error (Paparazzi's optical_flow_landing: |e| <= |cov_ref|)
    clip_ov = [f"adaptive.error_clip={abs(ad.cov_ref)}"]
    res = ctx.sweep("hover_adaptive_error_clip", path, quick_overrides=quick, overrides=clip_ov)
    crow = res["rows"]
    cok = [r for r in crow if r.get("stop_reason") == "converged"]
    cfit = enough(linear_fit(column(cok, "converged_gain"), column(cok, "converged_height")))
    rec["comparisons"] += compare_fit("with the error clip |e_cov| <= cov_ref", cfit, p["fit"])
    n_away = sum(r.get("stop_reason") == "runaway" for r in crow)
    findings.append(
        f"With the covariance error clipped to |e_cov| <= cov_ref = {abs(ad.cov_ref):g} N/s "
        f"(adaptive.error_clip, as onboard in the paper's author's implementation; then "
        f"K'(1 + P e_cov) >= K'(1 - P cov_ref) = {1 - ad.p * abs(ad.cov_ref):.4f} K' > 0): {len(cok)} of "
        f"{len(crow)} runs converge and "
        + (f"{n_away} stopped as runaway (listed below, with their cause)" if n_away else "none runs away")
        + f"; {describe_fit('their fit', cfit, p['fit'], quick=ctx.quick)}"
    )
    rec["fits"]["with the error clip"] = cfit
    rec["failed"] += [
        {**f, "why": f"with the error clip: {f['why']}"}
        for f in failed(crow, lambda r: r.get("stop_reason") == "converged", keys, lambda r: "did not converge")
    ]
    # 4. the intercept: per wind, the drift of the converged height from z0, the analysis in wind
    winds = sorted({r["plant.parameters.wind_mean"] for r in rows if r.get("plant.parameters.wind_mean") is not None})
    if fit.get("a") is not None and winds:
        per: dict[float, dict[str, Any]] = {}
        for w in winds:
            sel = [r for r in rows if r.get("plant.parameters.wind_mean") == w and r.get("stop_reason") == "converged"]
            drift = column(sel, "converged_height") - column(sel, "plant.parameters.z0")
            f = enough(linear_fit(column(sel, "converged_gain"), column(sel, "converged_height")))
            per[w] = {"fit": f, "max_drift": float(np.max(np.abs(drift))) if len(drift) else None}
        still = per.get(0.0, {}).get("fit", {})
        a_lo = _thrust_loop_line(path, heights, wind=min(winds)).slope
        a_hi = _thrust_loop_line(path, heights, wind=max(winds)).slope
        worst = max((w for w in per if per[w]["max_drift"] is not None), key=lambda w: per[w]["max_drift"])
        findings.append(
            f"The intercept: the still-air runs alone give {fit_line(still)}; over the winds the per-wind "
            f"intercepts range {min(v['fit']['b'] for v in per.values() if v['fit'].get('b') is not None):+.2f} - "
            f"{max(v['fit']['b'] for v in per.values() if v['fit'].get('b') is not None):+.2f} m. The wind's drag "
            f"hardly changes the loop's edge (the analysis' z/K* is {a_lo:.4f} s at {min(winds):+g} m/s and "
            f"{a_hi:.4f} s at {max(winds):+g} m/s against {pred.slope:.4f} s in still air); it makes the vehicle "
            f"drift while the gain adapts (converged height up to {per[worst]['max_drift']:.1f} m from z0, at "
            f"{worst:+g} m/s), and the drifted runs are the high ones, where the clip at 0 N lowers z/K most: "
            "z/K falling with height is what puts the line's intercept above 0."
        )
        rec["fits"]["per wind"] = {str(w): v["fit"] for w, v in per.items()}
        conv = [r for r in rows + crow if r.get("stop_reason") == "converged"]
        if conv:
            en = scn.envelope
            limit = [en.height_factor * r["plant.parameters.z0"] + en.height_margin for r in conv]
            use = [r["converged_height"] / lim for r, lim in zip(conv, limit, strict=True)]
            j = int(np.argmax(use))
            findings.append(
                f"The envelope (stop as runaway above {en.height_factor:g} z0 + {en.height_margin:g} m): the "
                f"converged hover that came closest to it ended at {conv[j]['converged_height']:.1f} m from "
                f"z0 = {conv[j]['plant.parameters.z0']:g} m, {use[j]:.0%} of its limit {limit[j]:.0f} m."
            )
        if len(ok) >= 2:
            z_ok = np.array([e["height"] for e in ok])
            k_pred = z_ok / np.array([e["predicted_z_over_k"] for e in ok])
            dline = linear_fit(k_pred, z_ok)
            high = [abs(v) for v in column(rows, "converged_height") - column(rows, "plant.parameters.z0")]
            z0s = column(rows, "plant.parameters.z0")
            split = float(np.median(z0s))
            hi_d = [d for d, z0 in zip(high, z0s, strict=True) if np.isfinite(d) and z0 > split]
            lo_d = [d for d, z0 in zip(high, z0s, strict=True) if np.isfinite(d) and z0 <= split]
            findings.append(
                f"The clip's prediction alone, K = z / (N z/K*) at the still-air heights, gives "
                f"{fit_line(dline)} against the still-air runs' {fit_line(still)}"
                + (
                    f"; the converged height drifted from z0 by {np.mean(hi_d):.1f} m on average above "
                    f"z0 = {split:g} m and {np.mean(lo_d):.1f} m at and below it."
                    if hi_d and lo_d
                    else "."
                )
            )
    rec["mechanism"] = {
        "still_air": edges,
        "runaways": [{k: v for k, v in m.items() if k != "_series"} for _, m in traces],
    }
    rec["_data"]["extra"] = {
        "hover_adaptive_mechanism": lambda f: _draw_hover_mechanism(f, edges, [m for _, m in traces]),
    }
    return rec


def _draw_hover_mechanism(path, edges, traces):
    from .figures import hover_mechanism

    return hover_mechanism(path, edges, traces)


def horizontal_hover(ctx: Context) -> dict:
    p = paper("horizontal_hover")
    path = PAPER / "horizontal_hover.toml"
    heights = [5.0, 20.0, 50.0] if ctx.quick else [5.0, 10.0, 20.0, 30.0, 40.0, 50.0]
    pred = _thrust_loop_line(path, heights, axis="x")
    rec = _converged_sweep(
        ctx,
        "horizontal_hover",
        path,
        "Horizontal (theta_x) loop in hover with adaptive gain K_x",
        ["sweep.plant.parameters.z0=[5.0, 20.0, 50.0]"],
        None,
        pred,
        colour="plant.parameters.z0",
        xlabel="gain K_x at convergence [m/s]",
        section=p["section"],
    )
    from .. import scenario as sc

    T = sc.load(path).observer.period
    fit = rec["fits"]["converged height = a K + b"]
    rec["comparisons"] += compare_fit(
        "ours against the paper's law z = K_x T / 2 (no delay)", fit, [T / 2, 0.0], what="analytic"
    )
    if fit.get("a") is not None:
        rec["findings"].append(
            f"The paper's law z = K_x T / 2 is the ZOH loop without delay (slope {T / 2:g}); our loop has the "
            f"delay of the scenario, and its own analysis gives slope {pred.slope:.4f}, {pred.slope / (T / 2):.1f} "
            f"times the no-delay law: our measured slope {fit['a']:.4f} is {fit['a'] / pred.slope:.2f} times the "
            "analysis' and is to be read against it, not against the paper's law."
        )
    return rec


def _landing_markers(ctx, name, rows, eps, z_split=15.0):
    """(K, z, z0) where the landing phase has |e_cov| < eps (the paper's markers)."""
    ks, zs, z0s, n_runs = [], [], [], 0
    for r in rows:
        if r.get("stop_reason") not in ("final_landing", "touchdown"):
            continue
        ts = ctx.timeseries(name, r["run_id"], ("z", "gain", "phase", "cov_error"))
        keep = (ts["phase"] == 1.0) & (np.abs(ts["cov_error"]) < eps) & (ts["z"] > 0.0)
        ks.append(ts["gain"][keep])
        zs.append(ts["z"][keep])
        z0s.append(np.full(int(keep.sum()), float(r.get("plant.parameters.z0", np.nan))))
        n_runs += 1
    K, Z, Z0 = (np.concatenate(a) if a else np.zeros(0) for a in (ks, zs, z0s))
    return K, Z, Z0, n_runs


def _split_fits(K, Z, z_split):
    lo, hi = z_split > Z, z_split <= Z
    return linear_fit(K[lo], Z[lo]), linear_fit(K[hi], Z[hi]), linear_fit(K, Z)


#: the three landing laws: (sweep folder, overrides of scenarios/paper/edge_landing.toml)
LAWS = {
    "paper's law": ("edge_landing_paper_law", ["adaptive.feedforward=false", "supervisor.landing_i=0.1"]),
    "feed-forward": ("edge_landing", []),
    "exponential": ("edge_landing_exponential", ['supervisor.landing_method="exponential"']),
}


def edge_landing(ctx: Context) -> dict:
    p = paper("edge_landing")
    path = PAPER / "edge_landing.toml"
    from .. import scenario as sc

    scn = sc.load(path)
    eps = scn.supervisor.epsilon
    quick = ["sweep.plant.parameters.z0=[5.0, 15.0, 30.0, 50.0]"]
    laws, comps, findings, fails = {}, [], [], []
    for law, (key, ov) in LAWS.items():
        res = ctx.sweep(key, path, quick_overrides=quick, overrides=ov)
        rows = res["rows"]
        K, Z, Z0, n = _landing_markers(ctx, key, rows, eps)
        below, above, whole = _split_fits(K, Z, 15.0)
        landed = [r for r in rows if r.get("stop_reason") in ("final_landing", "touchdown")]
        fails += [
            {**f, "why": f"{law}: {f['why']}"}
            for f in failed(
                rows,
                lambda r: r.get("stop_reason") in ("final_landing", "touchdown"),
                ["plant.parameters.z0"],
                lambda r: "did not land",
            )
        ]
        laws[law] = {
            "below_15m": below,
            "above_15m": above,
            "whole": whole,
            "landed": len(landed),
            "runs": len(rows),
            "K": K,
            "Z": Z,
            "Z0": Z0,
        }
        ratio = above["a"] / below["a"] if above.get("a") and below.get("a") else None
        findings.append(
            f"{law}: {len(landed)} of {len(rows)} runs landed; {fit_line(whole)} over {whole['n']} "
            f"markers; slope {below.get('a') or float('nan'):.3f} below 15 m and "
            f"{above.get('a') or float('nan'):.3f} above" + (f" (ratio {ratio:.2f})." if ratio else ".")
        )
        comps += compare_fit(law, whole, p["fit"])
    heights = [5.0, 15.0, 30.0, 50.0] if ctx.quick else [5.0 * k for k in range(1, 11)]
    pred = _thrust_loop_line(path, heights, theta_ref=scn.supervisor.landing_theta_ref)
    pred_hover = _thrust_loop_line(path, heights)
    ff = laws["feed-forward"]["whole"]
    comps += compare_fit(
        "feed-forward against the landing loop's analysis", ff, [pred.slope, pred.intercept], what="analysis"
    )
    findings.append(
        f"The analysis of this loop predicts {fit_line(pred)} at the landing's operating "
        f"point (v_z = theta* z) and {fit_line(pred_hover)} in hover; the feed-forward "
        f"landing's slope is {ff['a'] / pred.slope:.2f} times the landing prediction."
        if ff.get("a")
        else "No landing markers."
    )
    findings.append(describe_fit("Feed-forward landing", ff, p["fit"], quick=ctx.quick))
    summary = {law: {k: v for k, v in d.items() if k not in ("K", "Z", "Z0")} for law, d in laws.items()}
    return {
        "title": "Landing on the edge of oscillation: the paper's law, its feed-forward, the exponential gain",
        "section": p["section"],
        "comparisons": comps,
        "findings": findings,
        "failed": fails,
        "fits": summary,
        "settings": _settings(path),
        "notes": f"Markers: the landing phase where |e_cov| < {eps:g} (the paper's rule). 'paper's law' is "
        "the adaptive law alone with the landing I the descent needs; 'feed-forward' multiplies the "
        "gain state by exp(theta* T) each period; 'exponential' schedules K = K_h exp(theta* t) "
        "after the hover (Ho, de Croon et al.). The scenario file says why each setting is chosen.",
        "_data": {"laws": laws, "paper_fit": p["fit"], "predicted": _ab(pred)},
    }


# --------------------------------------------------------------------------- estimates in wind
def thrust_vs_stability(ctx: Context) -> dict:
    """Both height estimates in the same manoeuvre and height window, calibrated out of sample.

    The manoeuvre is the landing on the edge of oscillation from 20 m (theta* = -c^2, so the
    thrust-based u_z / c^4 applies too).  Both estimates are calibrated (z = a x + b) on a
    still-air run with seed 1 and evaluated on other runs: still air with seed 2 and every wind.
    The gain is a distance only while the loop is on the edge of oscillation: the estimates are
    compared at the samples where the covariance holds its set point (|e_cov| < epsilon, the
    markers of the paper's landing figure); the error over every sample of the window is given
    beside.  Beside each wind: the loop's stability analysis with that wind's drag (z/K* at the
    landing's operating point) and, where the landing does not complete, why.
    """
    from .. import scenario as sc
    from . import mechanisms as M

    path = PAPER / "edge_landing.toml"
    winds = [-3.0, -1.0, 0.0, 1.0, 3.0] if not ctx.quick else [-1.0, 0.0, 1.0]
    window = (2.0, 15.0)
    base = sc.load(path)
    eps = base.supervisor.epsilon
    theta_land = base.supervisor.landing_theta_ref
    n_avg = 34  # a 1 s average of the thrust estimate (it is noisy sample to sample)

    def run(wind, seed):
        scn = sc.load(
            path,
            [
                "plant.parameters.z0=20.0",
                f"plant.parameters.wind_mean={wind}",
                f"run.seed={seed}",
                "estimators.thrust=true",
            ],
        )
        r = sc.run(scn)
        land = (r["phase"] == 1.0) & (r["z"] > window[0]) & (r["z"] < window[1])
        t_land = r.time[r["phase"] == 1.0]
        keep = land & (r.time > (t_land[0] + 10.0 if len(t_land) else 0.0))
        edge = keep & (np.abs(r["cov_error"]) < eps)
        zt = np.convolve(r["z_hat_thrust"], np.ones(n_avg) / n_avg, mode="same")
        return r, scn, keep, edge, zt

    r0, _, _, e0, zt0 = run(0.0, 1)
    cal_gain, cal_thrust = linear_fit(r0["gain"][e0], r0["z"][e0]), linear_fit(zt0[e0], r0["z"][e0])
    errors: dict[float, dict[str, Any]] = {}
    samples: dict = {}
    landings: dict = {}
    for w in winds:
        r, scn, keep, edge, zt = run(w, 2)
        z, k = r["z"], r["gain"]
        zg = cal_gain["a"] * k + cal_gain["b"]
        zh = cal_thrust["a"] * zt + cal_thrust["b"]
        heights = z[edge]
        line = (
            _thrust_loop_line(path, np.quantile(heights, [0.1, 0.5, 0.9]), theta_ref=theta_land, wind=w)
            if len(heights) >= 3
            else None
        )
        errors[w] = {
            "gain_based": float(np.mean(np.abs(zg[edge] - z[edge]))) if edge.any() else None,
            "thrust_based": float(np.mean(np.abs(zh[edge] - z[edge]))) if edge.any() else None,
            "gain_based_all_samples": float(np.mean(np.abs(zg[keep] - z[keep]))) if keep.any() else None,
            "samples": int(edge.sum()),
            "samples_all": int(keep.sum()),
            "z_over_k": float(np.median(z[edge] / k[edge])) if edge.any() else None,
            "analysis_z_over_k": line.slope if line is not None else None,
        }
        landings[w] = M.landing_in_wind(r, scn)
        samples[w] = (z[edge][::5], zg[edge][::5], zh[edge][::5])
    comps = []
    for w, e in errors.items():
        comps += [
            compare(
                f"wind {w:+g} m/s: mean absolute error of the gain-based estimate (on the edge)",
                e["gain_based"],
                None,
                "m",
            ),
            compare(
                f"wind {w:+g} m/s: mean absolute error of the thrust-based estimate (on the edge)",
                e["thrust_based"],
                None,
                "m",
            ),
        ]
    good = {w: e for w, e in errors.items() if e["gain_based"] is not None and e["thrust_based"] is not None}
    still = errors.get(0.0, {})
    findings = []
    if good and still.get("gain_based") is not None:
        worst = max(good, key=lambda w: good[w]["gain_based"])
        bound = max(0.5, 2 * still["gain_based"])
        gain_ok = all(e["gain_based"] <= bound for e in good.values())
        thrust_worse = all(e["thrust_based"] > e["gain_based"] for e in good.values())
        findings += [
            f"Calibrated on a still-air run (seed 1) and evaluated on seed 2, on the edge (|e_cov| < {eps:g}, "
            f"{still['samples']} samples in still air), the gain-based estimate errs by "
            f"{still['gain_based']:.2f} m and the thrust-based one by {still['thrust_based']:.2f} m in still air; "
            f"in the wind where the gain-based one errs most ({worst:+g} m/s) by {good[worst]['gain_based']:.2f} m "
            f"and {good[worst]['thrust_based']:.2f} m.",
            f"Over the winds the gain-based error ranges {min(e['gain_based'] for e in good.values()):.2f} - "
            f"{max(e['gain_based'] for e in good.values()):.2f} m (at most max(0.5 m, 2 x still air) = "
            f"{bound:.2f} m: {'yes' if gain_ok else 'no'}), the thrust-based "
            f"{min(e['thrust_based'] for e in good.values()):.2f} - "
            f"{max(e['thrust_based'] for e in good.values()):.2f} m "
            f"(larger than the gain-based in {sum(e['thrust_based'] > e['gain_based'] for e in good.values())} of "
            f"{len(good)} winds).",
        ]
        windy = [w for w in good if w != 0.0]
        grown = [w for w in windy if good[w]["thrust_based"] > still["thrust_based"]]
        findings.append(
            f"The paper says: {paper('thrust_vs_stability.claim')}. Its second half "
            + (
                f"holds here: the gain-based error stays within {bound:.2f} m in every wind. "
                if gain_ok
                else f"does not hold here: the gain-based error exceeds {bound:.2f} m in some wind. "
            )
            + (
                f"Its first half cannot be separated here: on the edge the thrust-based estimate errs "
                f"{still['thrust_based']:.2f} m already in still air (the thrust oscillates by design), and in "
                f"wind its error is larger than in still air in {len(grown)} of {len(windy)} winds"
                + (f" ({', '.join(f'{w:+g}' for w in grown)} m/s)." if grown else ".")
                if thrust_worse
                else "Its first half does not hold here: the thrust-based estimate is not the worse one in every wind."
            )
        )
        an = {w: e for w, e in good.items() if e["analysis_z_over_k"] is not None and e["z_over_k"] is not None}
        if an and 0.0 in an:
            ref = an[0.0]["analysis_z_over_k"]
            shift = max(abs(e["analysis_z_over_k"] / ref - 1) for e in an.values())
            meas = max(abs(e["z_over_k"] / an[0.0]["z_over_k"] - 1) for e in an.values())
            a_txt = ", ".join(f"{w:+g}: {e['analysis_z_over_k']:.4f} s" for w, e in an.items())
            m_txt = ", ".join(f"{w:+g}: {e['z_over_k']:.4f} s" for w, e in an.items())
            findings.append(
                f"The loop's stability analysis with each wind's drag (critical gain at the landing's operating "
                f"point v_z = theta* z, over the heights of the edge samples; the scenario has no propeller "
                f"efficiency loss, b = c = 0) moves z/K* by at most {shift:.1%} between the winds "
                f"({a_txt}); the runs' "
                f"median z/K on the edge moves by at most {meas:.1%} "
                f"({m_txt}). The wind hardly changes "
                "the loop's edge, which is why the gain-based estimate hardly changes."
            )
    for w, e in errors.items():
        L = landings[w]
        all_err = e["gain_based_all_samples"]
        if not L.get("landed_phase"):
            findings.append(
                f"Wind {w:+g} m/s: the hover never converged, no landing phase; the run ended with "
                f"{L['stop_reason']} at {L['end_time']:.1f} s at {L['final_height']:.2f} m"
                + (f" ({L['runaway']})." if L.get("runaway") else ".")
            )
            continue
        stalled = L["highest_after"] > L["lowest_height"] + 1.0
        if stalled:
            findings.append(
                f"Wind {w:+g} m/s: the landing does not complete. The upward drag on the descending vehicle "
                f"({L['drag_at_lowest']:.3f} N at its lowest point, {L['lowest_height']:.2f} m at t = "
                f"{L['lowest_time']:.1f} s) needs a gain of at least F_D/(m c^2) = {L['gain_to_descend']:.2f} for the "
                f"P loop to hold theta* (it holds theta = theta* + F_D/(m K)); the feed-forward of the descent "
                f"lowers the gain by theta* per second whether the vehicle descends or not (gain "
                f"{L['gain_at_lowest']:.2f} there), the loop falls off its edge (mean covariance "
                f"{L['cov_after']:.3g} N/s from there on, against the set point {base.adaptive.cov_ref:g}) "
                "and the vehicle "
                f"climbs back to {L['highest_after']:.1f} m; the run ends with {L['stop_reason']} at "
                f"{L['final_height']:.2f} m. Off the edge the gain is no distance: counted over every sample of "
                f"the window ({e['samples_all']} instead of {e['samples']}) the gain-based error would be "
                f"{all_err:.2f} m."
            )
            # the same landing with the paper's law (no feed-forward, the landing I the descent needs)
            ov = LAWS["paper's law"][1]
            scn_p = sc.load(path, ["plant.parameters.z0=20.0", f"plant.parameters.wind_mean={w}", "run.seed=2", *ov])
            P = M.landing_in_wind(sc.run(scn_p), scn_p)
            if P.get("landed_phase"):
                z_min = (e["analysis_z_over_k"] or 0.0) * L["gain_to_descend"]
                findings.append(
                    f"Wind {w:+g} m/s, the same landing with the paper's law ({', '.join(ov)}): the gain follows "
                    f"the covariance, not an assumed descent; the vehicle gets down to {P['lowest_height']:.2f} m and "
                    f"stays on its edge (mean covariance {P['cov_after']:.3g} N/s from there on, highest "
                    f"{P['highest_after']:.2f} m after it; the run ends with {P['stop_reason']} at "
                    f"{P['final_height']:.2f} m). That floor is the loop's physics: on the edge K = z / (z/K*), so "
                    f"the P loop can hold theta* against the drag only above z = (z/K*) F_D / (m c^2) = "
                    f"{z_min:.2f} m (z/K* = {e['analysis_z_over_k'] or float('nan'):.4f} s from the analysis). The "
                    "climb back is the feed-forward's: it assumes the descent theta* that the wind prevents."
                )
    return {
        "title": "Thrust-based versus stability-based height estimates under wind",
        "section": paper("thrust_vs_stability.section"),
        "comparisons": comps,
        "findings": findings,
        "failed": [
            {
                "values": {"wind_mean": w, "z0": 20.0},
                "stop_reason": L["stop_reason"],
                "end_time": L["end_time"],
                "final_height": L["final_height"],
                "why": f"the landing stalled at {L['lowest_height']:.2f} m and climbed back",
                "runaway": L["runaway"],
            }
            for w, L in landings.items()
            if L.get("landed_phase") and L["highest_after"] > L["lowest_height"] + 1.0
        ]
        + [
            {
                "values": {"wind_mean": w, "z0": 20.0},
                "stop_reason": L["stop_reason"],
                "end_time": L["end_time"],
                "final_height": L["final_height"],
                "why": "the hover never converged, no landing phase",
                "runaway": L["runaway"],
            }
            for w, L in landings.items()
            if not L.get("landed_phase")
        ],
        "fits": {"gain-based calibration": cal_gain, "thrust-based calibration": cal_thrust, "errors": errors},
        "settings": {**_settings(path), "winds": winds, "height_window": list(window), "z0": 20.0},
        "notes": "Same manoeuvre (edge landing from 20 m), same height window, calibration out of sample "
        "(still air, seed 1), both estimates at the same samples: those on the edge of oscillation. The paper "
        "makes this claim in words only. On the edge of oscillation the thrust oscillates by design, which is "
        "what the thrust-based estimate u_z / c^4 sees even in still air (averaged over 1 s).",
        "_data": {"samples": samples, "window": window},
    }


#: the camera hover's converged gains should lie within this relative band of the ideal loop's (issue 17)
CAMERA_BAND = 0.25

#: the camera hover's ablation: each row's overrides on top of the shipped scenario, and what it shows
CAMERA_ABLATION: tuple[tuple[str, list[str], list[str]], ...] = (
    # (label, overrides, keys removed from the scenario: "unset", the published law has none of them)
    (
        "the paper's law, default pairing (1 frame), no floors",
        ["covariance.pairing_offset=1"],
        ["adaptive.gain_min", "adaptive.used_gain_min"],
    ),
    ("default pairing + floors on K' and K (1 m/s)", ["covariance.pairing_offset=1"], []),
    (
        "default pairing + the author's one-sided clip (error_min = -cov_ref)",
        ["covariance.pairing_offset=1", "adaptive.error_min=-0.05"],
        [],
    ),
    (
        "default pairing + a clip on both sides (error_clip = cov_ref)",
        ["covariance.pairing_offset=1", "adaptive.error_clip=0.05"],
        [],
    ),
    ("pairing 3 frames, no floors", [], ["adaptive.gain_min", "adaptive.used_gain_min"]),
    ("pairing 3 frames + floors (the shipped scenario)", [], []),
    ("pairing 2 frames + floors", ["covariance.pairing_offset=2"], []),
    ("pairing 4 frames + floors", ["covariance.pairing_offset=4"], []),
    ("shipped + the author's one-sided clip (error_min = -cov_ref)", ["adaptive.error_min=-0.05"], []),
)


def _span(values, spec) -> str:
    lo, hi = format(min(values), spec), format(max(values), spec)
    return lo if lo == hi else f"{lo} to {hi}"


def _stops(runs) -> dict:
    """``{stop: count}`` of camera-hover rows; a runaway counted by its envelope's cause (``runaway (height)``)."""
    out: dict = {}
    for x in runs:
        key = x["stop_reason"]
        if key == "runaway":
            key = f"runaway ({x.get('runaway_cause') or 'unknown cause'})"
        out[key] = out.get(key, 0) + 1
    return out


def _stops_text(stops: dict) -> str:
    return ", ".join(f"{n} {k}" for k, n in sorted(stops.items()))


def _camera_run(path, overrides, unset=()) -> tuple:
    """One hover run (``unset``: "table.key" removed from the file first): its summary row and result."""
    from .. import scenario as sc
    from ..scenario.load import from_dict, read_toml

    raw = read_toml(path)
    for k in unset:
        table, key = k.split(".")
        raw.get(table, {}).pop(key, None)
    scn = from_dict(raw, overrides, path)
    r = sc.run(scn)
    s = r.summary()
    row = {
        "stop_reason": s["stop_reason"],
        "converged_gain": s.get("converged_gain"),
        "converged_height": s.get("converged_height"),
        "final_height": s.get("final_height"),
        "final_vz": s.get("final_vz"),
        "final_gain": s.get("final_gain"),
        "end_time": s.get("end_time"),
        "max_height": float(np.nanmax(r["z"])),
        "min_gain": float(np.nanmin(r["gain"])),
        "max_gain": float(np.nanmax(r["gain"])),
        "gain_nonpositive": int(np.count_nonzero(r["gain"] <= 0.0)),
        # the envelope's stop (its one-line message, as in a sweep's row): the cause of a runaway
        "runaway": (s.get("runaway") or {}).get("message"),
        "runaway_cause": (s.get("runaway") or {}).get("cause"),
    }
    if s["stop_reason"] == "end_time":
        row["hold"] = _hold_criteria(r, scn)
    return row, r


def _hold_criteria(r, scn) -> dict:
    """Why a hover ran to its end time without converging: the supervisor's criteria
    (:meth:`pyco.components.supervisor.Supervisor.converged`) over every hold window of the run's
    second half, each at its best.

    ``cov_error``: the smallest, over the windows, of the largest |mean covariance error| of the
    window and of its halves (converged needs < ``epsilon``); ``gain_range``: the smallest range of the
    gain over its mean (needs <= ``gain_tolerance``); ``both``: whether one window met both; beside
    them the mean, 5th and 95th percentile of the covariance and the gain's range over that half.
    """
    T = scn.controller.period or scn.observer.period
    sup, ad = scn.supervisor, scn.adaptive
    t, cov = r.at_samples("cov", T)
    _, gain = r.at_samples("gain", T)
    late = t >= t[-1] / 2
    cov, gain = cov[late], gain[late]
    n = max(2, int(np.floor(sup.hold_time / T + 1e-9)) + 1)
    err = ad.cov_ref - cov
    if len(err) < n:
        return {}
    from numpy.lib.stride_tricks import sliding_window_view as windows

    e, g = windows(err, n), windows(gain, n)
    half = n // 2
    worst = np.max(np.abs([e.mean(axis=1), e[:, :half].mean(axis=1), e[:, half:].mean(axis=1)]), axis=0)
    spread = (g.max(axis=1) - g.min(axis=1)) / g.mean(axis=1)
    return {
        "hold_time": sup.hold_time,
        "epsilon": sup.epsilon,
        "gain_tolerance": sup.gain_tolerance,
        "cov_error": float(worst.min()),
        "gain_range": float(spread.min()),
        "both": bool(np.any((worst < sup.epsilon) & (spread <= sup.gain_tolerance))),
        "cov_mean": float(np.mean(cov)),
        "cov_p5": float(np.percentile(cov, 5)),
        "cov_p95": float(np.percentile(cov, 95)),
        "gain_min": float(np.min(gain)),
        "gain_max": float(np.max(gain)),
    }


def _hold_text(h: dict) -> str:
    """A sentence part on :func:`_hold_criteria`: which of the supervisor's criteria the hover missed."""
    if not h:
        return "the run was shorter than a hold window"
    miss = []
    if h["cov_error"] >= h["epsilon"]:
        miss.append(
            f"no hold window of {h['hold_time']:g} s has a mean covariance error below epsilon = {h['epsilon']:g} "
            f"N/s (best {h['cov_error']:.3g})"
        )
    if h["gain_range"] > h["gain_tolerance"]:
        miss.append(
            f"the gain never settles within {h['gain_tolerance']:.0%} over a hold window "
            f"(best {h['gain_range']:.1%} of its mean; {h['gain_min']:.3g} - {h['gain_max']:.3g} m/s)"
        )
    if not miss:
        miss.append(
            "the covariance and the gain settle, but not in the same hold window"
            if not h["both"]
            else "the covariance and the gain settle together; the mean theta is off 0"
        )
    return (
        "over the second half of the run "
        + " and ".join(miss)
        + f", the covariance swinging {h['cov_p5']:+.3f} - {h['cov_p95']:+.3f} N/s (5th - 95th percentile, "
        f"mean {h['cov_mean']:+.3f})"
    )


def _flow_error(r, period) -> dict:
    """The camera's theta against the true theta at its frames (after 1 s): noise, scale, jumps."""
    t, meas = r.at_samples("observer.theta_z", period)
    _, true = r.at_samples("theta_z", period)
    keep = t > 1.0
    m, tr = meas[keep], true[keep]
    err = m - tr
    scale = float(np.dot(tr, m) / np.dot(tr, tr)) if np.dot(tr, tr) > 0 else float("nan")
    return {
        "noise_std": float(np.std(err)),
        "residual_std": float(np.std(m - scale * tr)),
        "scale": scale,
        "max_abs_error": float(np.max(np.abs(err))),
        "max_step": float(np.max(np.abs(np.diff(m)))),
        "max_true_step": float(np.max(np.abs(np.diff(tr)))),
    }


def _pairing_diagnostic(r, period, tau, span=20.0) -> dict | None:
    """The covariance the monitor would compute with each pairing offset, over the first ``span`` s of
    the large oscillation after the onset (from the first frame with |true theta| > 0.1 1/s): thrust
    u[k] against the low-passed theta (what the monitor sees) and the raw camera theta, captured j
    frames later; with the oscillation's period and the filter's lag atan(w tau)/w in frames."""
    t, u = r.at_samples("thrust", period)
    _, true = r.at_samples("theta_z", period)
    _, raw = r.at_samples("observer.theta_z", period)
    _, vz = r.at_samples("vz", period)
    filt = r.at_samples("filter.y", period)[1] if "filter.y" in r else raw
    big = np.flatnonzero(np.abs(true) > 0.1)
    if not len(big):
        return None
    w = (t >= t[big[0]]) & (t < t[big[0]] + span)
    u, raw, filt, vz, tw = u[w], raw[w], filt[w], vz[w], t[w]
    up = tw[1:][(vz[:-1] < 0) & (vz[1:] >= 0)]
    osc = float(np.mean(np.diff(up))) if len(up) > 2 else float("nan")
    omega = 2 * np.pi / osc
    n = len(u)
    return {
        "from": float(t[big[0]]),
        "span": span,
        "period": osc,
        "filter_lag_frames": float(np.arctan(omega * tau) / omega / period),
        "cov_filtered": {j: float(np.cov(u[: n - j], filt[j:])[0, 1]) for j in range(5)},
        "cov_raw": {j: float(np.cov(u[: n - j], raw[j:])[0, 1]) for j in range(5)},
    }


def camera_hover_adaptive(ctx: Context) -> dict:
    """The adaptive hover with the rendered camera, the same loop with an ideal observer carrying
    the camera's measured noise, and the ablation of the safeguards."""
    from .. import scenario as sc

    path = SCENARIOS / "camera_hover_adaptive.toml"
    heights = [2.0, 4.0, 6.0, 8.0, 10.0] if not ctx.quick else [2.0, 6.0, 10.0]
    # the ablation runs the ideal loop (0.1 - 0.5 s a run); --quick over two heights
    ablation_heights = heights if not ctx.quick else [2.0, 6.0]
    period = sc.load(path).observer.period
    ideal = ['observer.kind="ideal"']  # the same period, delay, filter, pairing and law
    rows, ideal_rows = [], []
    with ctx.meter("camera_hover_adaptive", 2 * len(heights), "runs") as meter:
        for i, z0 in enumerate(heights):
            row, r = _camera_run(path, [f"plant.parameters.z0={z0}"])
            r.write(ctx.out / "camera_hover_adaptive" / f"z0_{z0:g}", plot=False)
            row.update({"plant.parameters.z0": z0, **_flow_error(r, period)})
            rows.append(row)
            irow, _ = _camera_run(path, [f"plant.parameters.z0={z0}", *ideal, f"observer.noise_std={row['noise_std']}"])
            irow["plant.parameters.z0"] = z0
            ideal_rows.append(irow)
            meter.update(2 * i + 2)
    conv = [r for r in rows if r["stop_reason"] == "converged"]
    fit = enough(linear_fit(column(conv, "converged_gain"), column(conv, "converged_height")))
    iconv = [r for r in ideal_rows if r["stop_reason"] == "converged"]
    ifit = enough(linear_fit(column(iconv, "converged_gain"), column(iconv, "converged_height")))

    comps, ratios, kz = [], [], []
    for r, ir in zip(rows, ideal_rows, strict=True):
        z0 = r["plant.parameters.z0"]
        comps.append(
            compare(
                f"z0 = {z0:g} m: converged gain, camera against the ideal loop",
                r["converged_gain"],
                ir["converged_gain"],
                "m/s",
                what="ideal loop, camera noise",
            )
        )
        if r["converged_gain"] is not None and ir["converged_gain"] is not None:
            ratios.append((z0, r["converged_gain"] / ir["converged_gain"]))
            kz_cam, kz_ideal = (x["converged_gain"] / x["converged_height"] for x in (r, ir))
            kz.append((z0, kz_cam / kz_ideal))
            comps.append(
                compare(
                    f"z0 = {z0:g} m: converged K/z, camera against the ideal loop",
                    kz_cam,
                    kz_ideal,
                    "1/s",
                    what="ideal loop, camera noise",
                )
            )
    comps += compare_fit("camera hover", fit, None)

    # the ablation, in the ideal loop with the camera's timing and noise (cheap), over the same heights
    noise = float(np.median([r["noise_std"] for r in rows]))
    ablation = []
    for label, over, unset in CAMERA_ABLATION:
        runs = [
            _camera_run(path, [f"plant.parameters.z0={z0}", *ideal, f"observer.noise_std={noise}", *over], unset)[0]
            for z0 in ablation_heights
        ]
        ablation.append(
            {
                "label": label,
                "overrides": over,
                "unset": unset,
                "converged": sum(x["stop_reason"] == "converged" for x in runs),
                "runs": len(runs),
                "max_height_over_z0": max(x["max_height"] / z0 for x, z0 in zip(runs, ablation_heights, strict=True)),
                "min_gain": min(x["min_gain"] for x in runs),
                "max_gain": max(x["max_gain"] for x in runs),
                "gain_nonpositive": sum(x["gain_nonpositive"] for x in runs),
                "errors": sum(x["stop_reason"] == "error" for x in runs),
                # how the runs ended; a runaway by the cause the envelope gave (height, gain_sign, gain)
                "stops": _stops(runs),
                "holds": [x["hold"] for x in runs if "hold" in x],
                "max_final_over_limit": max(
                    (x["final_height"] or 0.0) / (3 * z0 + 10) for x, z0 in zip(runs, ablation_heights, strict=True)
                ),
            }
        )
    # the published configuration with the camera itself, at one height (full run only)
    camera_published = None
    tau = sc.load(path).observer.filter_tau
    z0 = 4.0
    if not ctx.quick:
        pub, rp = _camera_run(path, [f"plant.parameters.z0={z0}", *CAMERA_ABLATION[0][1]], CAMERA_ABLATION[0][2])
        camera_published = {"z0": z0, **pub}
        pairing = _pairing_diagnostic(rp, period, tau)
        pairing_source = f"the camera run with the published configuration from {z0:g} m"
    else:
        over = [f"plant.parameters.z0={z0}", *ideal, f"observer.noise_std={noise}", *CAMERA_ABLATION[0][1]]
        pairing = _pairing_diagnostic(_camera_run(path, over, CAMERA_ABLATION[0][2])[1], period, tau)
        pairing_source = f"the ideal loop with the published configuration from {z0:g} m"

    fails = failed(
        rows,
        lambda r: r["stop_reason"] == "converged",
        ["plant.parameters.z0"],
        lambda r: (
            f"did not converge (highest {r['max_height']:.1f} m, smallest gain {r['min_gain']:.2f} m/s"
            + (f"; {_hold_text(r['hold'])}" if "hold" in r else "")
            + ")"
        ),
    )
    envelope = [r for r in rows if r["max_height"] > 2 * r["plant.parameters.z0"] + 5]
    findings = [
        f"{len(conv)} of {len(rows)} camera hovers converged (z0 = "
        + ", ".join(f"{r['plant.parameters.z0']:g}" for r in rows)
        + f" m); the highest any run flew is {max(r['max_height'] / r['plant.parameters.z0'] for r in rows):.2f} z0"
        f" ({len(envelope)} above 2 z0 + 5 m); the smallest gain used is {min(r['min_gain'] for r in rows):.2f} m/s.",
        "The camera's theta minus the true theta at its frames: std "
        + ", ".join(f"{r['noise_std']:.4f}" for r in rows)
        + " 1/s; a least-squares scale of "
        + ", ".join(f"{r['scale']:.3f}" for r in rows)
        + " with a residual std of "
        + ", ".join(f"{r['residual_std']:.4f}" for r in rows)
        + " 1/s; largest frame-to-frame change of the camera's theta "
        + f"{max(r['max_step'] for r in rows):.3f} 1/s against {max(r['max_true_step'] for r in rows):.3f} 1/s "
        "of the true theta: the camera makes no jumps here, so jump rejection has nothing to reject "
        "(off in the scenario; its mechanism is tested on its own).",
    ]
    if ratios:
        findings.append(
            f"{len(iconv)} of {len(ideal_rows)} runs of the same loop with an ideal observer carrying the camera's "
            "measured noise converged; converged gain camera / ideal: "
            + ", ".join(f"{q:.2f} (z0 = {z0:g} m)" for z0, q in ratios)
            + ". The runs from the same z0 settle at different heights (the first oscillation after the onset "
            "moves the vehicle): converged heights camera "
            + ", ".join(f"{r['converged_height']:.2f}" for r in rows if r["converged_height"] is not None)
            + " m, ideal "
            + ", ".join(f"{r['converged_height']:.2f}" for r in ideal_rows if r["converged_height"] is not None)
            + " m; at the same height, i.e. per converged height, (K/z) camera / (K/z) ideal: "
            + ", ".join(f"{q:.2f} (z0 = {z0:g} m)" for z0, q in kz)
            + "."
        )
    if ratios:
        settled = {r["plant.parameters.z0"]: r["converged_height"] for r in rows}
        settled_ideal = {r["plant.parameters.z0"]: r["converged_height"] for r in ideal_rows}
        off = [(z0, q) for z0, q in ratios if abs(q - 1) > CAMERA_BAND]
        off_kz = [(z0, q) for z0, q in kz if abs(q - 1) > CAMERA_BAND]
        findings.append(
            f"Within {CAMERA_BAND:.0%} of the ideal loop: K/z (the gain at the same height) at "
            f"{len(kz) - len(off_kz)} of {len(kz)} heights"
            + ("" if not off_kz else " (not at z0 = " + ", ".join(f"{z:g} m: {q - 1:+.0%}" for z, q in off_kz) + ")")
            + f"; the converged gains from the same z0 at {len(ratios) - len(off)} of {len(ratios)}"
            + (
                " (not at z0 = "
                + "; ".join(
                    f"{z:g} m: {q - 1:+.0%}, where the camera run settled at {settled[z]:.2f} m and the ideal "
                    f"one at {settled_ideal[z]:.2f} m"
                    for z, q in off
                )
                + ")"
                if off
                else ""
            )
            + "."
        )
    findings.append(describe_fit("Camera hover", fit, None, quick=ctx.quick))
    findings.append(describe_fit("The same loop with the ideal observer", ifit, None, quick=ctx.quick))
    base, fix = ablation[0], ablation[5]
    lag = f"{pairing['filter_lag_frames']:.2f} frames" if pairing is not None else "its lag"
    findings.append(
        f"Mechanism of the old fly-aways (ablation below, the ideal loop with the camera's timing and noise): "
        f"with the default pairing the covariance pairs each thrust with a low-passed theta that lags it "
        f"by the filter ({lag}), so in the large oscillation after the onset the covariance is negative, "
        f"the law raises the gain while the vehicle oscillates (largest gain {base['max_gain']:.0f} m/s) and it "
        f"climbs (up to {base['max_height_over_z0']:.2f} z0); {base['converged']} of {base['runs']} converge; "
        f"the runs end: {_stops_text(base['stops'])}"
        + (
            f"; the gain went through zero at {base['gain_nonpositive']} samples (min {base['min_gain']:.3g} m/s)."
            if base["gain_nonpositive"]
            else f"; the gain stayed positive until the stop (smallest {base['min_gain']:.3g} m/s)."
        )
        + f" Pairing 3 frames later (1 + the filter's lag + half a frame, rounded) with the floors: "
        f"{fix['converged']} of {fix['runs']} converge, highest {fix['max_height_over_z0']:.2f} z0."
    )
    floors, one_sided, both, shipped_one_sided = ablation[1], ablation[2], ablation[3], ablation[8]
    two, four = ablation[6], ablation[7]
    findings.append(
        f"The pairing offset's margin: 2 frames converge {two['converged']} of {two['runs']} (highest "
        f"{two['max_height_over_z0']:.2f} z0; {_stops_text(two['stops'])}), 3 frames {fix['converged']} of "
        f"{fix['runs']}, 4 frames {four['converged']} of {four['runs']} (highest {four['max_height_over_z0']:.2f} z0)."
    )
    if base["gain_nonpositive"]:
        floor_text = (
            f"the floors on K' and K keep the loop's sign ({floors['gain_nonpositive']} samples with K <= 0 "
            f"against {base['gain_nonpositive']} without them, smallest gain {floors['min_gain']:.3g} m/s)"
        )
    else:
        floor_text = (
            f"the floors on K' and K (1 m/s) are not reached here: without them the gain stays positive too "
            f"(smallest {base['min_gain']:.3g} m/s, with them {floors['min_gain']:.3g} m/s; the floors' mechanism "
            "is tested on its own, tests/test_safeguards.py)"
        )
    findings.append(
        f"The safeguards against the failures they address: {floor_text}; they do not stop the climb (up to "
        f"{floors['max_height_over_z0']:.2f} z0, {floors['converged']} of {floors['runs']} converge; "
        f"{_stops_text(floors['stops'])}): they address the symptom, not the cause. The author's one-sided clip "
        f"(error_min = -cov_ref) caps the lowering of the gain but not its raising, which this covariance "
        f"(negative in a large oscillation) drives: highest {one_sided['max_height_over_z0']:.2f} z0, largest gain "
        f"{one_sided['max_gain']:.0f} m/s, {one_sided['converged']} of {one_sided['runs']} converge "
        f"({_stops_text(one_sided['stops'])}); on the shipped scenario it lets the runs climb to "
        f"{shipped_one_sided['max_height_over_z0']:.2f} z0 against {fix['max_height_over_z0']:.2f} z0 without it "
        f"(the author's covariance, of the thrust and the divergence it was computed from, is about "
        f"-K var(divergence) <= 0, so his raising side is bounded by the set point). "
        f"A clip on both sides (error_clip = cov_ref) bounds the climb "
        f"to {both['max_height_over_z0']:.2f} z0 but converges {both['converged']} of {both['runs']} "
        f"({_stops_text(both['stops'])})."
    )
    cov_ref = sc.load(path).adaptive.cov_ref
    verdict = {  # (covariance held in every run, gain settled in every run) -> what failed
        (True, False): "the covariance holds its set point; the gain does not settle within the tolerance in "
        "every run (it hunts about its edge).",
        (False, True): "the gain settles but the covariance does not hold its set point.",
        (False, False): "in some run the covariance does not hold its set point, in some the gain does not settle.",
        (True, True): "each settles in some window, not both in the same one (or the mean theta is off 0).",
    }
    for a in ablation:
        hs = [h for h in a["holds"] if h]
        if not hs:
            continue
        h0 = hs[0]
        findings.append(
            f"Ablation, {a['label']}: its {len(hs)} run{'s' if len(hs) != 1 else ''} that reached the end time "
            f"without converging, over the second half of each run, best hold window ({h0['hold_time']:g} s): "
            f"mean covariance error {_span([h['cov_error'] for h in hs], '.3g')} N/s (converged needs < "
            f"{h0['epsilon']:g}), gain range {_span([100 * h['gain_range'] for h in hs], '.1f')} % of its mean "
            f"(needs <= {h0['gain_tolerance']:.0%}); the covariance's mean "
            f"{_span([h['cov_mean'] for h in hs], '+.3f')} N/s against the set point {cov_ref:g}, "
            f"swinging {min(h['cov_p5'] for h in hs):+.3f} - {max(h['cov_p95'] for h in hs):+.3f} N/s "
            "(5th - 95th percentile): "
            + verdict[
                (
                    all(h["cov_error"] < h["epsilon"] for h in hs),
                    all(h["gain_range"] <= h["gain_tolerance"] for h in hs),
                )
            ]
        )
    if pairing is not None:
        pf, pr = pairing["cov_filtered"], pairing["cov_raw"]
        findings.append(
            f"The pairing, measured ({pairing_source}, the {pairing['span']:g} s of large oscillation from "
            f"{pairing['from']:.1f} s, period {pairing['period']:.2f} s): the covariance of the thrust u[k] with "
            f"the low-passed theta captured j frames later is "
            + ", ".join(f"{pf[j]:+.3f}" for j in range(1, 5))
            + " N/s for j = 1..4, with the unfiltered theta "
            + ", ".join(f"{pr[j]:+.3f}" for j in range(1, 5))
            + f" N/s; the filter's lag at this period is {pairing['filter_lag_frames']:.2f} frames. With the "
            + (
                "default j = 1 the law sees a negative covariance in an oscillation far beyond the edge."
                if pf[1] < 0
                else f"default j = 1 the covariance is {pf[1]:+.3f} N/s here, not negative."
            )
        )
    if camera_published is not None:
        cp = camera_published
        ends = cp["stop_reason"] + (f" ({cp['runaway']})" if cp.get("runaway") else "")
        same = cp["stop_reason"] != "converged"
        findings.append(
            f"The camera itself with the published configuration (z0 = {cp['z0']:g} m) "
            + ("fails as the ideal loop does" if same else "converges")
            + f": {ends} at {cp['end_time']:.0f} s, highest {cp['max_height']:.1f} m, "
            f"{cp['gain_nonpositive']} samples with K <= 0 (smallest gain {cp['min_gain']:.3g} m/s)"
            + (": the camera is not the cause, the loop's covariance pairing is." if same else ".")
        )
    table = [
        "Ablation (ideal observer, camera timing and noise "
        f"{noise:.4f} 1/s, z0 = " + ", ".join(f"{z:g}" for z in ablation_heights) + " m):",
        "",
        "| configuration | converged | highest z / z0 | smallest gain K [m/s] | largest gain K [m/s] "
        "| samples with K <= 0 | runs failed |",
        "|---|---|---|---|---|---|---|",
    ]
    for a in ablation:
        table.append(
            f"| {a['label']} | {a['converged']} of {a['runs']} | {a['max_height_over_z0']:.3g} | "
            f"{a['min_gain']:.3g} | {a['max_gain']:.3g} | {a['gain_nonpositive']} | {a['errors']} |"
        )
    notes = "\n".join(table) + (
        "\n\nThe paper's law as published: `adaptive.gain_min = 0`, no `used_gain_min`, `error_min`, "
        "`error_clip` or `error_max`, `observer.jump_max` unset, `covariance.pairing_offset = 1` (the "
        "first row). 'runs failed': the FMU stopped on non-finite derivatives (see the largest gain)."
    )
    data: dict = {
        "camera": [r for r in rows if r["stop_reason"] == "converged"],
        "ideal": [r for r in ideal_rows if r["stop_reason"] == "converged"],
        "fit": fit,
        "ideal_fit": ifit,
        "failed": [r for r in rows if r["stop_reason"] != "converged"],
    }
    return {
        "title": "Hover with adaptive gain, thrust-commanded plant, rendered camera in the loop",
        "section": "Real-world experiments (the paper's drone with a camera); here a simulation of a "
        "thrust-commanded plant with a rendered camera and OpenCV flow, beside the same loop with an "
        "ideal observer",
        "comparisons": comps,
        "findings": findings,
        "failed": fails,
        "fits": {"converged height = a K + b": fit, "ideal loop: converged height = a K + b": ifit},
        "settings": _settings(path),
        "notes": notes,
        "rows": rows,
        "ideal_rows": ideal_rows,
        "ablation": ablation,
        "camera_published": camera_published,
        "pairing": pairing,
        "_data": data,
    }
