"""Hover with the adaptive gain: gain and height at convergence (the paper's figure of the hover sim).

The paper's setup first (:mod:`.hover_paper`: its sweep, amplitudes, winds and hypotheses), then
pyco's variant (``scenarios/paper/variants/hover_adaptive_hold.toml``: the hold criterion, I = 0.02,
the drag 0.0376) with the mechanism of its intercept (the propellers' clip at 0 N, the drift in
wind) and of its runaways."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...fitting import linear_fit
from ...plots import figure_rows
from ..compare import compare_fit, describe_fit, fit_line, variant
from ..context import column, failed
from ..figures import save_as, scatter
from ..paper import paper
from . import hover_paper
from .common import WINDS_QUICK, converged_fit, converged_numbers, converged_prose, swept_keys, thrust_loop_line
from .setups import VARIANTS, open_parameters, variant_failed, variant_rows

NAME = "hover_adaptive"
#: pyco's variant (its sweep folder, scenario and reason)
VARIANT_SWEEP = "hover_adaptive_hold"
PATH = VARIANTS / "hover_adaptive_hold.toml"
VARIANT = "hold criterion, I = 0.02, drag 0.0376"
REASON = (
    "the paper's first instant |e_cov| < 0.005 can be a crossing inside a growing oscillation; the hold "
    "criterion needs the covariance held for two periods with the gain settled; I = 0.02 reaches the edge "
    "four times sooner; the perfect-landing figure's drag makes the hover drift 13 times less in wind"
)
QUICK = ["sweep.plant.parameters.z0=[5.0, 20.0, 50.0]", f"sweep.plant.parameters.wind_mean={WINDS_QUICK}"]
TITLE = "Hover with adaptive gain: gain and height at convergence (the paper's setup, and pyco's variant)"


def _heights(quick) -> list[float]:
    return [5.0, 20.0, 50.0] if quick else [5.0 * k for k in range(1, 11)]


def run(ctx) -> dict:
    """The paper's setup, then the variant (:func:`run_variant`)."""
    return {"paper": hover_paper.run(ctx), **run_variant(ctx)}


def run_variant(ctx) -> dict:
    """The variant's sweep, its still-air edges and runaways rerun, the sweep with the error clip, the
    analysis' lines."""
    from ... import scenario as sc
    from .. import mechanisms as M

    heights = _heights(ctx.quick)
    pred = thrust_loop_line(PATH, heights)
    rows = ctx.sweep(VARIANT_SWEEP, PATH, quick_overrides=QUICK)["rows"]
    keys = swept_keys(rows)
    edges = M.hover_edges(PATH, heights)
    traces = [(r, M.hover_runaway(PATH, r, keys)) for r in rows if r.get("stop_reason") == "runaway"]
    ad = sc.load(PATH).adaptive
    clip_ov = [f"adaptive.error_clip={abs(ad.cov_ref)}"]
    crow = ctx.sweep("hover_adaptive_error_clip", PATH, quick_overrides=QUICK, overrides=clip_ov)["rows"]
    winds = sorted({r["plant.parameters.wind_mean"] for r in rows if r.get("plant.parameters.wind_mean") is not None})
    wind_slopes = (
        (thrust_loop_line(PATH, heights, wind=min(winds)).slope, thrust_loop_line(PATH, heights, wind=max(winds)).slope)
        if winds
        else None
    )
    return {
        "quick": ctx.quick,
        "pred": pred,
        "rows": rows,
        "keys": keys,
        "edges": edges,
        "traces": traces,
        "clip_rows": crow,
        "winds": winds,
        "wind_slopes": wind_slopes,
    }


def numbers(data) -> dict:
    """The paper's setup's rows first, then the variant's (labelled), its failed runs listed too."""
    rec = numbers_variant(data)
    variant_rows(rec["comparisons"], VARIANT, REASON)
    rec["failed"] = variant_failed(rec["failed"], VARIANT)
    pap = hover_paper.numbers(data["paper"])
    rec["comparisons"] = pap["comparisons"] + rec["comparisons"]
    rec["failed"] = pap["failed"] + rec["failed"]
    rec["fits"] = {**pap["fits"], **{f"variant: {k}": v for k, v in rec["fits"].items()}}
    rec["per_wind_paper_setup"] = pap["per_wind"]
    rec["_paper_hover"] = pap["_paper_hover"]
    rec["notes"] = f"The paper's setup (scenarios/paper/hover_adaptive.toml): {open_parameters(hover_paper.PATH)}"
    variant_data = rec["_data"]
    rec["_data"] = {
        **variant_data,
        "rows": pap["_paper_rows"],
        "fit": pap["_paper_hover"]["fit"],
        "predicted": None,
        "extra": {
            f"{NAME}_variant": lambda f: scatter(
                f.parent, f.stem, {**variant_data, "extra": None}, f"variant: {VARIANT}"
            ),
            **variant_data["extra"],
        },
    }
    return rec


def numbers_variant(data) -> dict:
    from ... import scenario as sc

    p = paper(NAME)
    rows, crow, keys = data["rows"], data["clip_rows"], data["keys"]
    scn = sc.load(PATH)
    setup = _setup(scn)
    rec = converged_numbers(
        rows, PATH, TITLE, p["fit"], data["pred"], section=p["section"], quick=data["quick"], setup=setup
    )
    cfit = converged_fit(crow)
    clip = variant(
        f"{setup['setup']} + the error clip",
        "the onboard clip of the covariance error in the paper's author's implementation (adaptive.error_clip), "
        "which the paper's law does not have",
    )
    rec["comparisons"] += compare_fit("with the error clip |e_cov| <= cov_ref", cfit, p["fit"], **clip)
    rec["fits"]["with the error clip"] = cfit
    rec["failed"] += [
        {**f, "why": f"with the error clip: {f['why']}"}
        for f in failed(crow, lambda r: r.get("stop_reason") == "converged", keys, lambda r: "did not converge")
    ]
    rec["_hover"] = {
        "edges": data["edges"],
        "runaways": [(r, m) for r, m in data["traces"]],
        "keys": keys,
        "clip": {"fit": cfit, "converged": _n_converged(crow), "runs": len(crow), "runaway": _n_away(crow)},
        "cov_ref": scn.adaptive.cov_ref,
        "p": scn.adaptive.p,
        "pred": data["pred"],
    }
    rec["_hover"].update(_wind_numbers(data, rec["fits"]["converged height = a K + b"], scn.envelope))
    if "per_wind" in rec["_hover"]:
        rec["fits"]["per wind"] = {str(w): v["fit"] for w, v in rec["_hover"]["per_wind"].items()}
    edges, traces = data["edges"], [m for _, m in data["traces"]]
    rec["mechanism"] = {
        "still_air": edges,
        "runaways": [{k: v for k, v in m.items() if k != "_series"} for m in traces],
    }
    rec["_data"]["extra"] = {f"{NAME}_mechanism": lambda f: mechanism_figure(f, edges, traces)}
    return rec


def _setup(scn) -> dict:
    """pyco's hover against the paper's: its stop rule, and the settings the paper does not give."""
    sup, ad = scn.supervisor, scn.adaptive
    return variant(
        VARIANT,
        f"{REASON}: pyco's stop rule (the covariance within epsilon = {sup.epsilon:g} and the gain within "
        f"{sup.gain_tolerance:.0%} over {sup.hold_time:g} s) instead of the paper's first instant with "
        f"|e_cov| < {paper(NAME)['epsilon']:g}; I = {ad.i:g} and measurement noise "
        f"{scn.observer.noise_std:g} 1/s are pyco's choices (the scenario file says why)",
    )


def _n_converged(rows) -> int:
    return sum(r.get("stop_reason") == "converged" for r in rows)


def _n_away(rows) -> int:
    return sum(r.get("stop_reason") == "runaway" for r in rows)


def _wind_numbers(data, fit, envelope) -> dict:
    """Per wind: the fit and the largest drift from z0; the envelope's closest call; the clip's line."""
    rows, winds = data["rows"], data["winds"]
    if fit.get("a") is None or not winds:
        return {}
    per: dict = {}
    for w in winds:
        sel = [r for r in rows if r.get("plant.parameters.wind_mean") == w and r.get("stop_reason") == "converged"]
        drift = column(sel, "converged_height") - column(sel, "plant.parameters.z0")
        f = converged_fit(sel)
        per[w] = {"fit": f, "max_drift": float(np.max(np.abs(drift))) if len(drift) else None}
    out: dict = {"per_wind": per, "wind_slopes": data["wind_slopes"]}
    conv = [r for r in rows + data["clip_rows"] if r.get("stop_reason") == "converged"]
    if conv:
        out["envelope"] = _closest_to_envelope(conv, envelope)
    ok = [e for e in data["edges"] if e["stop_reason"] == "converged"]
    if len(ok) >= 2:
        out["clip_line"] = _clip_line(rows, ok)
    return out


def _closest_to_envelope(conv, envelope) -> dict:
    """The converged hover that came closest to the envelope's height limit."""
    limit = [envelope.height_factor * r["plant.parameters.z0"] + envelope.height_margin for r in conv]
    use = [r["converged_height"] / lim for r, lim in zip(conv, limit, strict=True)]
    j = int(np.argmax(use))
    return {
        "factor": envelope.height_factor,
        "margin": envelope.height_margin,
        "height": conv[j]["converged_height"],
        "z0": conv[j]["plant.parameters.z0"],
        "use": use[j],
        "limit": limit[j],
    }


def _clip_line(rows, ok) -> dict:
    """The clip's prediction K = z / (N z/K*) at the still-air heights, and the mean drift above and below."""
    z_ok = np.array([e["height"] for e in ok])
    k_pred = z_ok / np.array([e["predicted_z_over_k"] for e in ok])
    high = [abs(v) for v in column(rows, "converged_height") - column(rows, "plant.parameters.z0")]
    z0s = column(rows, "plant.parameters.z0")
    split = float(np.median(z0s))
    return {
        "line": linear_fit(k_pred, z_ok),
        "split": split,
        "above": [d for d, z0 in zip(high, z0s, strict=True) if np.isfinite(d) and z0 > split],
        "below": [d for d, z0 in zip(high, z0s, strict=True) if np.isfinite(d) and z0 <= split],
    }


def prose(rec) -> list[str]:
    """The paper's setup's sentences, then the variant's."""
    return hover_paper.prose(rec["_paper_hover"]) + [f"Variant ({VARIANT}; {REASON}):"] + prose_variant(rec)


def prose_variant(rec) -> list[str]:
    h = rec["_hover"]
    out = converged_prose(rec)
    ok = [e for e in h["edges"] if e["stop_reason"] == "converged"]
    if ok:
        out.append(_edges_sentence(ok))
    out += [_runaway_sentence(r, m, h["keys"]) for r, m in h["runaways"]]
    out.append(_clip_sentence(h, rec["_quick"]))
    if "per_wind" in h:
        out += _wind_sentences(h, rec["_converged"]["fit"])
    return out


def _edges_sentence(ok) -> str:
    """z/K against height in still air: the analysis, and the propellers' clip at 0 N."""
    dev = max(abs(e["predicted_z_over_k"] / e["z_over_k"] - 1) for e in ok)
    clipped = [e for e in ok if e["clipped"]]
    lo, hi = ok[0], ok[-1]
    clip = (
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
    return (
        f"In still air the converged z/K {'falls' if hi['z_over_k'] < lo['z_over_k'] else 'rises'} from "
        f"{lo['z_over_k']:.3f} s at {lo['height']:.1f} m to "
        f"{hi['z_over_k']:.3f} s at {hi['height']:.1f} m, while the analysis' z/K* of the loop is "
        f"{lo['analysis_z_over_k']:.4f} - {hi['analysis_z_over_k']:.4f} s at those heights. "
        + clip
        + f"The prediction z/K = N z/K* (with the measured thrust range) is within {dev:.0%} of the measured "
        f"z/K at every height."
    )


def _runaway_sentence(r, m, keys) -> str:
    """A runaway: how it got there."""
    vals = ", ".join(f"{k.split('.')[-1]} = {r[k]:g}" for k in keys if k in r)
    clip = (
        f"the commanded thrust first fell below 0 N at t = {m['first_clip_time']:.1f} s "
        f"(z = {m['first_clip_height']:.1f} m); the clipped half-cycles push the vehicle up (it climbed "
        f"{m['climb']:.1f} m, to {m['height']:.1f} m); "
        if m["first_clip_time"] is not None
        else ""
    )
    stop = (
        f"; at t = {m['end_time']:.2f} s the covariance reached {m['cov_at_stop']:.3g} N/s > cov_ref + 1/P "
        f"= {m['cov_flip']:.3g} N/s, so the gain used, K'(1 + P e_cov), turned negative "
        f"({m['gain_at_stop']:.4g}): the loop's feedback changed sign and the run stopped as runaway."
        if m["cause"] == "gain_sign"
        else f"; it stopped as runaway ({m['cause']}) at t = {m['end_time']:.2f} s."
    )
    return (
        f"Runaway ({vals}): "
        + clip
        + f"in the 10 s before the stop the covariance of the saturated cycle was negative in "
        f"{m['negative_cov_share']:.0%} of the samples (then e_cov > cov_ref and the law raises the gain)" + stop
    )


def _clip_sentence(h, quick) -> str:
    """The onboard clip of the covariance error (Paparazzi's optical_flow_landing: |e| <= |cov_ref|)."""
    c, cov_ref = h["clip"], abs(h["cov_ref"])
    return (
        f"With the covariance error clipped to |e_cov| <= cov_ref = {cov_ref:g} N/s "
        f"(adaptive.error_clip, as onboard in the paper's author's implementation; then "
        f"K'(1 + P e_cov) >= K'(1 - P cov_ref) = {1 - h['p'] * cov_ref:.4f} K' > 0): {c['converged']} of "
        f"{c['runs']} runs converge and "
        + (f"{c['runaway']} stopped as runaway (listed below, with their cause)" if c["runaway"] else "none runs away")
        + f"; {describe_fit('their fit', c['fit'], paper(NAME)['fit'], quick=quick)}"
    )


def _wind_sentences(h, fit) -> list[str]:
    """The intercept: per wind, the drift of the converged height from z0, the analysis in wind."""
    per, (a_lo, a_hi) = h["per_wind"], h["wind_slopes"]
    winds = list(per)
    still = per.get(0.0, {}).get("fit", {})
    worst = max((w for w in per if per[w]["max_drift"] is not None), key=lambda w: per[w]["max_drift"])
    bs = [v["fit"]["b"] for v in per.values() if v["fit"].get("b") is not None]
    out = [
        f"The intercept: the still-air runs alone give {fit_line(still)}; over the winds the per-wind "
        f"intercepts range {min(bs):+.2f} - {max(bs):+.2f} m. The wind's drag "
        f"hardly changes the loop's edge (the analysis' z/K* is {a_lo:.4f} s at {min(winds):+g} m/s and "
        f"{a_hi:.4f} s at {max(winds):+g} m/s against {h['pred'].slope:.4f} s in still air); it makes the vehicle "
        f"drift while the gain adapts (converged height up to {per[worst]['max_drift']:.1f} m from z0, at "
        f"{worst:+g} m/s), and the drifted runs are the high ones, where the clip at 0 N lowers z/K most: "
        "z/K falling with height is what puts the line's intercept above 0."
    ]
    if "envelope" in h:
        e = h["envelope"]
        out.append(
            f"The envelope (stop as runaway above {e['factor']:g} z0 + {e['margin']:g} m): the "
            f"converged hover that came closest to it ended at {e['height']:.1f} m from "
            f"z0 = {e['z0']:g} m, {e['use']:.0%} of its limit {e['limit']:.0f} m."
        )
    if "clip_line" in h:
        c = h["clip_line"]
        out.append(
            f"The clip's prediction alone, K = z / (N z/K*) at the still-air heights, gives "
            f"{fit_line(c['line'])} against the still-air runs' {fit_line(still)}"
            + (
                f"; the converged height drifted from z0 by {np.mean(c['above']):.1f} m on average above "
                f"z0 = {c['split']:g} m and {np.mean(c['below']):.1f} m at and below it."
                if c["above"] and c["below"]
                else "."
            )
        )
    return out


figure = scatter


def mechanism_figure(path: Path, edges, traces) -> list[str]:
    """The hover's z/K against height (measured, the analysis, the clip's prediction) and the runaways."""
    ok = [e for e in edges if e.get("stop_reason") == "converged"]
    if not ok and not traces:
        return []
    fig, _ = figure_rows(1)
    fig.clf()
    fig.set_size_inches(10, 3.6)
    axes = fig.subplots(1, 2 if traces else 1, squeeze=False)[0]
    _z_over_k_axes(axes[0], ok)
    if traces:
        _runaway_axes(axes[1], traces)
    fig.tight_layout()
    save_as(fig, path)
    return [Path(path).name]


def _z_over_k_axes(ax, ok) -> None:
    if ok:
        h = [e["height"] for e in ok]
        ax.plot(h, [e["z_over_k"] for e in ok], "ko-", ms=4, label="ours: converged z/K (still air)")
        ax.plot(h, [e["analysis_z_over_k"] for e in ok], "r-.", label="analysis: z/K*")
        ax.plot(h, [e["predicted_z_over_k"] for e in ok], "b--", label="analysis with the clip at 0 N: N z/K*")
    ax.set_xlabel("height z [m]", fontsize=8)
    ax.set_ylabel("z / K [s]", fontsize=8)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=6)
    ax.set_title("hover on the edge: the propellers' clip at 0 N lowers z/K", fontsize=8)


def _runaway_axes(ax, traces) -> None:
    for m in traces:
        d = m["_series"]
        ax.plot(d["t"], d["z"], lw=0.9, label=f"z0 = {m['z0']:g} m ({m['cause']})")
        if m.get("first_clip_time") is not None:
            ax.plot([m["first_clip_time"]], [m["first_clip_height"]], "kv", ms=4)
    ax.set_xlabel("time [s] (triangles: the thrust first clipped at 0 N; lines end at the stop)", fontsize=7)
    ax.set_ylabel("height z [m]", fontsize=8)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=6)
