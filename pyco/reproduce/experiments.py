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

import numpy as np

from ..sweep import linear_fit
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
        compare(f"ZOH critical gain at z = {r.z:g} m (paper's law 2 z / T)", r.critical_gain, 2 * r.z / r.period, "m/s")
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
    return {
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
            "xlabel": "gain K [m/s]",
            "ylabel": "detection height z [m]",
        },
    }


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
                    f"K = {k:g}: spread over the winds, PI against P", v, float(np.ptp(h)), "m", what="P controller"
                )
            )
    shrink = [c["ours"] / c["paper"] for c in rec["comparisons"] if c.get("what") == "P controller" and c["paper"]]
    if shrink:
        rec["findings"].append(
            f"The PI controller's spread of the detection height over the winds is "
            f"{min(shrink):.2f} - {max(shrink):.2f} times the P controller's at the same gains "
            f"(the paper: the detection heights are much closer together)."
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
            "xlabel": xlabel,
            "ylabel": "height z [m]",
            "predicted": _ab(predicted),
        },
    }


def _ab(line) -> dict | None:
    return None if line is None else {"a": line.slope, "b": line.intercept}


def _thrust_loop_line(path, heights, theta_ref=0.0, axis="z"):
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
    return edge_of_oscillation_line(heights, T, n, drag=drag, theta_ref=theta_ref, axis=axis)


def hover_adaptive(ctx: Context) -> dict:
    p = paper("hover_adaptive")
    path = PAPER / "hover_adaptive.toml"
    quick = ["sweep.plant.parameters.z0=[5.0, 20.0, 50.0]", f"sweep.plant.parameters.wind_mean={WINDS_QUICK}"]
    heights = [5.0, 20.0, 50.0] if ctx.quick else [5.0 * k for k in range(1, 11)]
    pred = _thrust_loop_line(path, heights)
    return _converged_sweep(
        ctx,
        "hover_adaptive",
        path,
        "Hover with adaptive gain: gain and height at convergence",
        quick,
        p["fit"],
        pred,
        section=p["section"],
    )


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
    """
    from .. import scenario as sc

    path = PAPER / "edge_landing.toml"
    winds = [-3.0, -1.0, 0.0, 1.0, 3.0] if not ctx.quick else [-1.0, 0.0, 1.0]
    window = (2.0, 15.0)

    def run(wind, seed):
        r = sc.run(
            sc.load(
                path,
                [
                    "plant.parameters.z0=20.0",
                    f"plant.parameters.wind_mean={wind}",
                    f"run.seed={seed}",
                    "estimators.thrust=true",
                ],
            )
        )
        land = (r["phase"] == 1.0) & (r["z"] > window[0]) & (r["z"] < window[1])
        t_land = r.time[r["phase"] == 1.0]
        keep = land & (r.time > (t_land[0] + 10.0 if len(t_land) else 0.0))
        n = 34  # a 1 s average of the thrust estimate (it is noisy sample to sample)
        zt = np.convolve(r["z_hat_thrust"], np.ones(n) / n, mode="same")
        return r["z"][keep], r["gain"][keep], zt[keep]

    z, k, zt = run(0.0, 1)
    cal_gain, cal_thrust = linear_fit(k, z), linear_fit(zt, z)
    errors, samples = {}, {}
    for w in winds:
        z, k, zt = run(w, 2)
        zg = cal_gain["a"] * k + cal_gain["b"]
        zh = cal_thrust["a"] * zt + cal_thrust["b"]
        errors[w] = {
            "gain_based": float(np.mean(np.abs(zg - z))),
            "thrust_based": float(np.mean(np.abs(zh - z))),
            "samples": int(len(z)),
        }
        samples[w] = (z[::20], zg[::20], zh[::20])
    comps = []
    for w, e in errors.items():
        comps += [
            compare(f"wind {w:+g} m/s: mean absolute error of the gain-based estimate", e["gain_based"], None, "m"),
            compare(f"wind {w:+g} m/s: mean absolute error of the thrust-based estimate", e["thrust_based"], None, "m"),
        ]
    still = errors.get(0.0, {})
    worst = max(winds, key=lambda w: errors[w]["thrust_based"])
    findings = [
        f"Calibrated on a still-air run (seed 1) and evaluated on seed 2, the gain-based estimate errs by "
        f"{still.get('gain_based', float('nan')):.2f} m and the thrust-based one by "
        f"{still.get('thrust_based', float('nan')):.2f} m in still air; in the worst wind ({worst:+g} m/s) by "
        f"{errors[worst]['gain_based']:.2f} m and {errors[worst]['thrust_based']:.2f} m.",
        f"Over the winds the gain-based error ranges {min(e['gain_based'] for e in errors.values()):.2f} - "
        f"{max(e['gain_based'] for e in errors.values()):.2f} m, the thrust-based "
        f"{min(e['thrust_based'] for e in errors.values()):.2f} - "
        f"{max(e['thrust_based'] for e in errors.values()):.2f} m (the paper: "
        f"{paper('thrust_vs_stability.claim')}).",
    ]
    return {
        "title": "Thrust-based versus stability-based height estimates under wind",
        "section": paper("thrust_vs_stability.section"),
        "comparisons": comps,
        "findings": findings,
        "failed": [],
        "fits": {"gain-based calibration": cal_gain, "thrust-based calibration": cal_thrust},
        "settings": {**_settings(path), "winds": winds, "height_window": list(window), "z0": 20.0},
        "notes": "Same manoeuvre (edge landing from 20 m), same height window, calibration out of sample "
        "(still air, seed 1). The paper makes this claim in words only. On the edge of oscillation the "
        "thrust oscillates by design, which is what the thrust-based estimate u_z / c^4 sees even in "
        "still air (averaged over 1 s).",
        "_data": {"samples": samples, "window": window},
    }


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


def _camera_run(path, overrides, unset=()) -> tuple:
    """One hover run (``unset``: "table.key" removed from the file first): its summary row and result."""
    from .. import scenario as sc
    from ..scenario.load import from_dict, read_toml

    raw = read_toml(path)
    for k in unset:
        table, key = k.split(".")
        raw.get(table, {}).pop(key, None)
    r = sc.run(from_dict(raw, overrides, path))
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
    }
    return row, r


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
        lambda r: f"did not converge (highest {r['max_height']:.1f} m, smallest gain {r['min_gain']:.2f} m/s)",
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
    findings.append(describe_fit("Camera hover", fit, None, quick=ctx.quick))
    findings.append(describe_fit("The same loop with the ideal observer", ifit, None, quick=ctx.quick))
    base, fix = ablation[0], ablation[5]
    lag = f"{pairing['filter_lag_frames']:.2f} frames" if pairing is not None else "its lag"
    findings.append(
        f"Mechanism of the old fly-aways (ablation below, the ideal loop with the camera's timing and noise): "
        f"with the default pairing the covariance pairs each thrust with a low-passed theta that lags it "
        f"by the filter ({lag}), so in the large oscillation after the onset the covariance is negative, "
        f"the law raises the gain while the vehicle oscillates, it climbs (up to {base['max_height_over_z0']:.0f} z0) "
        f"and a covariance spike finally drives K = K'(1 + P e) through zero ({base['gain_nonpositive']} samples "
        f"with K <= 0, min {base['min_gain']:.0f} m/s); {base['converged']} of {base['runs']} converge. "
        f"Pairing 3 frames later (1 + the filter's lag + half a frame, rounded) with the floors: "
        f"{fix['converged']} of {fix['runs']} converge, highest {fix['max_height_over_z0']:.2f} z0."
    )
    floors, one_sided, both, shipped_one_sided = ablation[1], ablation[2], ablation[3], ablation[8]
    two, four = ablation[6], ablation[7]
    findings.append(
        f"The pairing offset's margin: 2 frames converge {two['converged']} of {two['runs']} (highest "
        f"{two['max_height_over_z0']:.2f} z0), 3 frames {fix['converged']} of {fix['runs']}, 4 frames "
        f"{four['converged']} of {four['runs']} (highest {four['max_height_over_z0']:.2f} z0)."
    )
    findings.append(
        f"The safeguards against the failures they address: the floors on K' and K keep the loop's sign "
        f"({floors['gain_nonpositive']} samples with K <= 0, smallest {floors['min_gain']:.3g} m/s) but not the "
        f"climb (up to {floors['max_height_over_z0']:.0f} z0, {floors['converged']} of {floors['runs']} converge): "
        f"they stop the symptom, not the cause. The author's one-sided clip (error_min = -cov_ref) caps the "
        f"lowering of the gain but not its raising, which this covariance (negative in a large oscillation) "
        f"drives: {one_sided['errors']} of {one_sided['runs']} runs end with non-finite derivatives, highest "
        f"{one_sided['max_height_over_z0']:.0f} z0; on the shipped scenario it lets the runs climb to "
        f"{shipped_one_sided['max_height_over_z0']:.2f} z0 against {fix['max_height_over_z0']:.2f} z0 without it "
        f"(the author's covariance, of the thrust and the divergence it was computed from, is about "
        f"-K var(divergence) <= 0, so his raising side is bounded by the set point). "
        f"A clip on both sides (error_clip = cov_ref) bounds the climb "
        f"to {both['max_height_over_z0']:.2f} z0 but converges {both['converged']} of {both['runs']}."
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
            "default j = 1 the law sees a negative covariance in an oscillation far beyond the edge."
        )
    if camera_published is not None:
        cp = camera_published
        findings.append(
            f"The camera itself with the published configuration (z0 = {cp['z0']:g} m) fails in the same way: "
            f"{cp['stop_reason']} at {cp['end_time']:.0f} s, highest {cp['max_height']:.0f} m, "
            f"{cp['gain_nonpositive']} samples with K <= 0 (min {cp['min_gain']:.0f} m/s): "
            "the camera is not the cause, the loop's covariance pairing is."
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
