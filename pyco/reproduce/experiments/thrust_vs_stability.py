"""Thrust-based versus stability-based height estimates under wind (the paper's introduction and discussion).

Both estimates are taken in the same manoeuvre and height window and calibrated out of sample.
The manoeuvre is the landing on the edge of oscillation from 20 m (theta* = -c^2, so the
thrust-based u_z / c^4 applies too).  Both estimates are calibrated (z = a x + b) on a
still-air run with seed 1 and evaluated on other runs: still air with seed 2 and every wind.
The gain is a distance only while the loop is on the edge of oscillation: the estimates are
compared at the samples where the covariance holds its set point (|e_cov| < epsilon, the
markers of the paper's landing figure); the error over every sample of the window is given
beside.  Beside each wind: the loop's stability analysis with that wind's drag (z/K* at the
landing's operating point) and, where the landing does not complete, why.
"""

from __future__ import annotations

import numpy as np

from ...fitting import linear_fit
from ...plots import figure_rows
from ..compare import compare
from ..figures import save
from ..paper import paper
from .common import settings, thrust_loop_line
from .edge_landing import LANDED, LAWS, PATH

#: pyco's variant of the adaptive law alone (no feed-forward, the landing I the descent needs)
ADAPTIVE_LAW = "adaptive law, landing I = 0.1"

WINDOW = (2.0, 15.0)
Z0 = 20.0
#: a 1 s average of the thrust estimate (it is noisy sample to sample)
N_AVG = 34


def _landing(wind, seed) -> dict:
    """The edge landing from 20 m in ``wind``: its result and the samples of the window (all, on the edge)."""
    from ... import scenario as sc

    base = sc.load(PATH)
    scn = sc.load(
        PATH,
        [
            f"plant.parameters.z0={Z0}",
            f"plant.parameters.wind_mean={wind}",
            f"run.seed={seed}",
            "estimators.thrust=true",
        ],
    )
    r = sc.run(scn)
    land = (r["phase"] == 1.0) & (r["z"] > WINDOW[0]) & (r["z"] < WINDOW[1])
    t_land = r.time[r["phase"] == 1.0]
    keep = land & (r.time > (t_land[0] + 10.0 if len(t_land) else 0.0))
    edge = keep & (np.abs(r["cov_error"]) < base.supervisor.epsilon)
    zt = np.convolve(r["z_hat_thrust"], np.ones(N_AVG) / N_AVG, mode="same")
    return {"r": r, "scn": scn, "keep": keep, "edge": edge, "zt": zt}


def _paper_law_in_wind(wind) -> dict:
    """The same landing with the adaptive law alone (no feed-forward, the landing I the descent needs)."""
    from ... import scenario as sc
    from .. import mechanisms as M

    ov = LAWS[ADAPTIVE_LAW][1]
    scn = sc.load(PATH, [f"plant.parameters.z0={Z0}", f"plant.parameters.wind_mean={wind}", "run.seed=2", *ov])
    return M.landing_in_wind(sc.run(scn), scn)


def _stalled(L) -> bool:
    return bool(L.get("landed_phase")) and L["highest_after"] > L["lowest_height"] + 1.0


def run(ctx) -> dict:
    from ... import scenario as sc
    from .. import mechanisms as M

    winds = [-3.0, -1.0, 0.0, 1.0, 3.0] if not ctx.quick else [-1.0, 0.0, 1.0]
    theta_land = sc.load(PATH).supervisor.landing_theta_ref
    cal = _landing(0.0, 1)
    per = {}
    for w in winds:
        x = _landing(w, 2)
        heights = x["r"]["z"][x["edge"]]
        x["line"] = (
            thrust_loop_line(PATH, np.quantile(heights, [0.1, 0.5, 0.9]), theta_ref=theta_land, wind=w)
            if len(heights) >= 3
            else None
        )
        x["landing"] = M.landing_in_wind(x["r"], x["scn"])
        x["paper_law"] = _paper_law_in_wind(w) if _stalled(x["landing"]) else None
        per[w] = x
    return {"winds": winds, "calibration": cal, "per_wind": per}


def _errors(x, cal_gain, cal_thrust) -> tuple[dict, tuple]:
    """The estimates' mean absolute errors of one run (on the edge, and over the whole window)."""
    r, keep, edge = x["r"], x["keep"], x["edge"]
    z, k = r["z"], r["gain"]
    zg = cal_gain["a"] * k + cal_gain["b"]
    zh = cal_thrust["a"] * x["zt"] + cal_thrust["b"]
    e = {
        "gain_based": float(np.mean(np.abs(zg[edge] - z[edge]))) if edge.any() else None,
        "thrust_based": float(np.mean(np.abs(zh[edge] - z[edge]))) if edge.any() else None,
        "gain_based_all_samples": float(np.mean(np.abs(zg[keep] - z[keep]))) if keep.any() else None,
        "samples": int(edge.sum()),
        "samples_all": int(keep.sum()),
        "z_over_k": float(np.median(z[edge] / k[edge])) if edge.any() else None,
        "analysis_z_over_k": x["line"].slope if x["line"] is not None else None,
    }
    return e, (z[edge], zg[edge], zh[edge])


def _failed(landings) -> list[dict]:
    def row(w, L, why):
        return {
            "values": {"wind_mean": w, "z0": Z0},
            "stop_reason": L["stop_reason"],
            "end_time": L["end_time"],
            "final_height": L["final_height"],
            "why": why,
            "runaway": L["runaway"],
        }

    return [
        row(w, L, f"the landing stalled at {L['lowest_height']:.2f} m and climbed back")
        for w, L in landings.items()
        if _stalled(L)
    ] + [
        row(w, L, "the hover never converged, no landing phase")
        for w, L in landings.items()
        if not L.get("landed_phase")
    ]


def _paper_law_failed(paper_law) -> list[dict]:
    """The reruns with the paper's law that did not land (every run of the experiment is counted)."""
    return [
        {
            "values": {"wind_mean": w, "z0": Z0, "law": "paper's law"},
            "stop_reason": P["stop_reason"],
            "end_time": P["end_time"],
            "final_height": P["final_height"],
            "why": "the same landing with the paper's law did not land",
            "runaway": P["runaway"],
        }
        for w, P in paper_law.items()
        if P is not None and P["stop_reason"] not in LANDED
    ]


def numbers(data) -> dict:
    from ... import scenario as sc

    c = data["calibration"]
    e0, r0 = c["edge"], c["r"]
    cal_gain, cal_thrust = linear_fit(r0["gain"][e0], r0["z"][e0]), linear_fit(c["zt"][e0], r0["z"][e0])
    errors, samples = {}, {}
    for w, x in data["per_wind"].items():
        errors[w], samples[w] = _errors(x, cal_gain, cal_thrust)
    landings = {w: x["landing"] for w, x in data["per_wind"].items()}
    comps = []
    for w, e in errors.items():
        for which in ("gain", "thrust"):
            comps.append(
                compare(
                    f"wind {w:+g} m/s: mean absolute error of the {which}-based estimate (on the edge)",
                    e[f"{which}_based"],
                    None,
                    "m",
                )
            )
        comps.append(
            compare(
                f"wind {w:+g} m/s: mean absolute error of the gain-based estimate (all samples)",
                e["gain_based_all_samples"],
                None,
                "m",
            )
        )
    base = sc.load(PATH)
    return {
        "title": "Thrust-based versus stability-based height estimates under wind",
        "section": paper("thrust_vs_stability.section"),
        "comparisons": comps,
        "failed": _failed(landings) + _paper_law_failed({w: x["paper_law"] for w, x in data["per_wind"].items()}),
        "fits": {"gain-based calibration": cal_gain, "thrust-based calibration": cal_thrust, "errors": errors},
        "settings": {**settings(PATH), "winds": data["winds"], "height_window": list(WINDOW), "z0": Z0},
        "notes": "Same manoeuvre (edge landing from 20 m), same height window, calibration out of sample "
        "(still air, seed 1), both estimates at the same samples: those on the edge of oscillation. The paper "
        "makes this claim in words only. On the edge of oscillation the thrust oscillates by design, which is "
        "what the thrust-based estimate u_z / c^4 sees even in still air (averaged over 1 s).",
        "_tvs": {
            "landings": landings,
            "paper_law": {w: x["paper_law"] for w, x in data["per_wind"].items()},
            "eps": base.supervisor.epsilon,
            "cov_ref": base.adaptive.cov_ref,
        },
        "_data": {"samples": samples, "window": WINDOW},
    }


def prose(rec) -> list[str]:
    errors = rec["fits"]["errors"]
    good = {w: e for w, e in errors.items() if e["gain_based"] is not None and e["thrust_based"] is not None}
    still = errors.get(0.0, {})
    out = []
    if good and still.get("gain_based") is not None:
        out += _estimate_sentences(good, still, rec["_tvs"]["eps"])
        out += _analysis_sentences(good)
    for w, e in errors.items():
        out += _landing_sentences(w, e, rec["_tvs"])
    return out


def _estimate_sentences(good, still, eps) -> list[str]:
    worst = max(good, key=lambda w: good[w]["gain_based"])
    bound = max(0.5, 2 * still["gain_based"])
    gain_ok = all(e["gain_based"] <= bound for e in good.values())
    thrust_worse = all(e["thrust_based"] > e["gain_based"] for e in good.values())
    gains = [e["gain_based"] for e in good.values()]
    thrusts = [e["thrust_based"] for e in good.values()]
    out = [
        f"Calibrated on a still-air run (seed 1) and evaluated on seed 2, on the edge (|e_cov| < {eps:g}, "
        f"{still['samples']} samples in still air), the gain-based estimate errs by "
        f"{still['gain_based']:.2f} m and the thrust-based one by {still['thrust_based']:.2f} m in still air; "
        f"in the wind where the gain-based one errs most ({worst:+g} m/s) by {good[worst]['gain_based']:.2f} m "
        f"and {good[worst]['thrust_based']:.2f} m.",
        f"Over the winds the gain-based error ranges {min(gains):.2f} - "
        f"{max(gains):.2f} m (at most max(0.5 m, 2 x still air) = "
        f"{bound:.2f} m: {'yes' if gain_ok else 'no'}), the thrust-based "
        f"{min(thrusts):.2f} - {max(thrusts):.2f} m "
        f"(larger than the gain-based in {sum(e['thrust_based'] > e['gain_based'] for e in good.values())} of "
        f"{len(good)} winds).",
    ]
    windy = [w for w in good if w != 0.0]
    grown = [w for w in windy if good[w]["thrust_based"] > still["thrust_based"]]
    second = (
        f"holds on the edge samples: the gain-based error stays within {bound:.2f} m in every wind. "
        if gain_ok
        else f"does not hold on the edge samples: the gain-based error exceeds {bound:.2f} m in some wind. "
    )
    second += _all_samples_sentence(good, bound)
    first = (
        f"Its first half cannot be separated here: on the edge the thrust-based estimate errs "
        f"{still['thrust_based']:.2f} m already in still air (the thrust oscillates by design), and in "
        f"wind its error is larger than in still air in {len(grown)} of {len(windy)} winds"
        + (f" ({', '.join(f'{w:+g}' for w in grown)} m/s)." if grown else ".")
        if thrust_worse
        else "Its first half does not hold here: the thrust-based estimate is not the worse one in every wind."
    )
    out.append(f"The paper says: {paper('thrust_vs_stability.claim')}. Its second half " + second + first)
    return out


def _all_samples_sentence(good, bound) -> str:
    """The claim's second half over every sample of the window, not only those on the edge."""
    every = {w: e["gain_based_all_samples"] for w, e in good.items() if e["gain_based_all_samples"] is not None}
    if not every:
        return ""
    over = [w for w, v in every.items() if v > bound]
    return (
        f"Over all samples of the window (not only those on the edge) the gain-based error is "
        f"{min(every.values()):.2f} - {max(every.values()):.2f} m: "
        + (
            f"within {bound:.2f} m in every wind, so it holds there too. "
            if not over
            else f"above {bound:.2f} m in {len(over)} of {len(every)} winds "
            f"({', '.join(f'{w:+g}' for w in over)} m/s), so over all samples it does not hold. "
        )
    )


def _analysis_sentences(good) -> list[str]:
    an = {w: e for w, e in good.items() if e["analysis_z_over_k"] is not None and e["z_over_k"] is not None}
    if not (an and 0.0 in an):
        return []
    ref = an[0.0]["analysis_z_over_k"]
    shift = max(abs(e["analysis_z_over_k"] / ref - 1) for e in an.values())
    meas = max(abs(e["z_over_k"] / an[0.0]["z_over_k"] - 1) for e in an.values())
    a_txt = ", ".join(f"{w:+g}: {e['analysis_z_over_k']:.4f} s" for w, e in an.items())
    m_txt = ", ".join(f"{w:+g}: {e['z_over_k']:.4f} s" for w, e in an.items())
    return [
        f"The loop's stability analysis with each wind's drag (critical gain at the landing's operating "
        f"point v_z = theta* z, over the heights of the edge samples; the scenario has no propeller "
        f"efficiency loss, b = c = 0) moves z/K* by at most {shift:.1%} between the winds "
        f"({a_txt}); the runs' "
        f"median z/K on the edge moves by at most {meas:.1%} "
        f"({m_txt}). The wind hardly changes "
        "the loop's edge, which is why the gain-based estimate hardly changes."
    ]


def _landing_sentences(w, e, tvs) -> list[str]:
    L = tvs["landings"][w]
    if not L.get("landed_phase"):
        return [
            f"Wind {w:+g} m/s: the hover never converged, no landing phase; the run ended with "
            f"{L['stop_reason']} at {L['end_time']:.1f} s at {L['final_height']:.2f} m"
            + (f" ({L['runaway']})." if L.get("runaway") else ".")
        ]
    if not _stalled(L):
        return []
    out = [
        f"Wind {w:+g} m/s: the landing does not complete. The upward drag on the descending vehicle "
        f"({L['drag_at_lowest']:.3f} N at its lowest point, {L['lowest_height']:.2f} m at t = "
        f"{L['lowest_time']:.1f} s) needs a gain of at least F_D/(m c^2) = {L['gain_to_descend']:.2f} for the "
        f"P loop to hold theta* (it holds theta = theta* + F_D/(m K)); the feed-forward of the descent "
        f"lowers the gain by theta* per second whether the vehicle descends or not (gain "
        f"{L['gain_at_lowest']:.2f} there), the loop falls off its edge (mean covariance "
        f"{L['cov_after']:.3g} N/s from there on, against the set point {tvs['cov_ref']:g}) "
        "and the vehicle "
        f"climbs back to {L['highest_after']:.1f} m; the run ends with {L['stop_reason']} at "
        f"{L['final_height']:.2f} m. Off the edge the gain is no distance: counted over every sample of "
        f"the window ({e['samples_all']} instead of {e['samples']}) the gain-based error would be "
        f"{e['gain_based_all_samples']:.2f} m."
    ]
    P = tvs["paper_law"][w]
    if P.get("landed_phase"):
        z_min = (e["analysis_z_over_k"] or 0.0) * L["gain_to_descend"]
        ov = ", ".join(LAWS[ADAPTIVE_LAW][1])
        out.append(
            f"Wind {w:+g} m/s, the same landing with the adaptive law alone ({ov}): the gain "
            f"follows the covariance, not an assumed descent; the vehicle gets down to {P['lowest_height']:.2f} m and "
            f"stays on its edge (mean covariance {P['cov_after']:.3g} N/s from there on, highest "
            f"{P['highest_after']:.2f} m after it; the run ends with {P['stop_reason']} at "
            f"{P['final_height']:.2f} m). That floor is the loop's physics: on the edge K = z / (z/K*), so "
            f"the P loop can hold theta* against the drag only above z = (z/K*) F_D / (m c^2) = "
            f"{z_min:.2f} m (z/K* = {e['analysis_z_over_k'] or float('nan'):.4f} s from the analysis). The "
            "climb back is the feed-forward's: it assumes the descent theta* that the wind prevents."
        )
    return out


def figure(out, name, d, title) -> list[str]:
    fig, axes = figure_rows(1, height=4.5)
    ax = axes[0]
    for w, (z, zg, zh) in d["samples"].items():
        ax.plot(z, zg, "o", ms=2.5, label=f"gain-based, wind {w:+g}")
        ax.plot(z, zh, "x", ms=3, label=f"thrust-based, wind {w:+g}")
    lo, hi = d["window"]
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.8, label="true height")
    ax.set_xlabel("true height z [m]")
    ax.set_ylabel("estimated height [m] (calibrated on another run)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    ax.grid(True, alpha=0.3)
    return save(fig, out, name)
