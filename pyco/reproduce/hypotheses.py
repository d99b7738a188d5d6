"""The unstated details of the paper's simulations, tested as hypotheses: reruns that say which
detail moves a number and by how much, and the mechanisms behind the misses.

Nothing here is a default tuned to the paper: each function runs the paper's setup (a shipped
scenario under ``scenarios/paper/``) with one detail changed and returns the numbers; the
experiment modules put them beside the paper's and write the sentences.
"""

from __future__ import annotations

import numpy as np

from .context import PAPER, SCENARIOS

#: one period of the edge oscillation of the paper's loop: 4 x (delay + T/2) (the start transient
#: is skipped for two of them)
_PERIOD_OF_EDGE = 4 * (0.15 + 0.015)


# --------------------------------------------------------------------------- fixed-gain onset
def onsets(r, theta_ref: float, visible: float = 0.05, critical: float | None = None) -> dict:
    """The onset of the oscillation of a fixed-gain landing ``r`` by three definitions.

    ``visible``: the first instant, after the start's transient, with |theta - theta*| >
    ``visible``; ``first_climb``: the first instant the descending vehicle moves up;
    ``detection``: pyco's detector (cov and theta above their thresholds).  With ``critical``
    (a height), ``critical_passed`` is the instant the landing passes it: from there the
    sampled loop is unstable, and the oscillation grows until it is seen.
    """
    t, z, vz = r.time, r["z"], r["vz"]
    err = np.abs(vz / z - theta_ref)
    late = t > 2 * _PERIOD_OF_EDGE
    seen = np.nonzero(late & (err > visible) & (z < 0.5 * z[0]))[0]
    up = np.nonzero((vz > 0) & late)[0]
    below = np.nonzero(z < critical)[0] if critical is not None else np.array([], int)
    s = r.summary()

    def at(idx):
        return {"height": float(z[idx[0]]), "time": float(t[idx[0]])} if len(idx) else None

    return {
        "visible": at(seen),
        "first_climb": at(up),
        "detection": (
            {"height": s["detection_height"], "time": s["detection_time"]}
            if s.get("detection_height") is not None
            else None
        ),
        "critical_passed": at(below),
        "visible_threshold": visible,
    }


KINDS = ("sampled_delayed", "zoh_only", "pade_onset", "pade_instability")


def critical_heights(gain: float, period: float, delay: float, drag: float, theta_ref: float, kinds=KINDS) -> dict:
    """Heights at which the fixed gain ``gain`` meets the loop's critical gains, at the landing's
    operating point (v = theta* z): the sampled-and-delayed loop (whole frames), the ZOH-only
    loop, and the continuous loop with a second-order Pade delay (onset of oscillation: complex
    poles; instability: the imaginary axis).  K*/z depends on z (drag, v = theta* z): each height
    is the root of K*(z) = gain; None where there is none between 5 cm and 20 m."""
    from scipy.optimize import brentq

    from .. import analysis as st
    from ..errors import PycoError

    fmu = st.default_fmu("z")
    frames = int(round(delay / period))

    def ratio(z, which):
        plant = st.plant_at(z, theta_ref * z, drag, 0.0, "z", fmu)
        if which in ("sampled_delayed", "zoh_only"):
            n = frames if which == "sampled_delayed" else 0
            return (
                st.critical_gain_discrete(
                    z, period, vz=theta_ref * z, drag=drag, delay_samples=n, plant=plant
                ).critical_gain
                / z
            )
        c = st.continuous_gains(z, delay, 2, drag=drag, theta_ref=theta_ref, plant=plant)
        return (c.onset_gain if which == "pade_onset" else c.instability_gain) / z

    out: dict = {}
    for which in kinds:
        try:  # K*(z) = gain: bracketed between 5 cm and 20 m (above, the landing's drag exceeds m g)
            z = brentq(lambda z, w=which: ratio(z, w) * z - gain, 0.05, 20.0, xtol=1e-4)
        except (ValueError, PycoError):
            out[which] = None
            continue
        out[which] = {"height": float(z), "gain_over_height": float(gain / z)}
    out["frames"] = frames
    out["delay_over_period"] = delay / period
    return out


def fixed_gain_hypotheses(quick: bool = False) -> dict:
    """The fixed-gain landing (``scenarios/fixed_gain_landing.toml``) with one unstated detail
    changed at a time: the delay in whole frames, measurement noise, the detector's window (the
    stated delay, 0.15 s, is exactly 5 frames of 0.03 s: whole and exact are the same here).
    Each entry: the changed detail, the onsets of :func:`onsets`, and (for the delay) the
    sampled-and-delayed loop's critical height."""
    from .. import scenario as sc

    path = SCENARIOS / "fixed_gain_landing.toml"
    scn = sc.load(path)
    T, d, K = scn.observer.period, scn.observer.delay, scn.controller.gain
    ref = scn.controller.theta_ref
    par = scn.plant.parameters
    drag = 0.5 * par["rho"] * par["C_D"] * par["A"] / par["m"]
    keep = ["detector.stop=false", f"run.end_time={scn.run.end_time}"]

    def one(ov, critical=None):
        return onsets(sc.run(sc.load(path, keep + ov)), ref, critical=critical)

    crit = critical_heights(K, T, d, drag, ref)
    z_crit = crit["sampled_delayed"]["height"] if crit["sampled_delayed"] else None
    base = one([], z_crit)
    cases: list[dict] = []
    for frames in (4, 6) if quick else (3, 4, 6, 7):
        c = critical_heights(K, T, frames * T, drag, ref, ("sampled_delayed",))["sampled_delayed"]
        o = one([f"observer.delay={frames * T!r}"], c["height"] if c else None)
        cases.append({"detail": "delay", "value": f"{frames} frames ({frames * T:.2f} s)", **o, "critical": c})
    for noise in (1e-3,) if quick else (1e-4, 1e-3, 5e-3):
        cases.append({"detail": "measurement noise", "value": f"{noise:g} 1/s", **one([f"observer.noise_std={noise}"])})
    for window in (10,) if quick else (10, 40):
        cases.append(
            {"detail": "covariance window", "value": f"{window} samples", **one([f"covariance.window={window}"])}
        )
    return {
        "base": base,
        "critical": crit,
        "cases": cases,
        "gain": K,
        "period": T,
        "delay": d,
        "theta_ref": ref,
        "drag": drag,
    }


# --------------------------------------------------------------------------- fits and statistics
def line(x, y) -> dict:
    """Least-squares line y = a x + b with the residuals' standard deviation and n (None below 2)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) < 2 or np.ptp(x) == 0:
        return {"a": None, "b": None, "residual_std": None, "n": int(len(x))}
    a, b = np.polyfit(x, y, 1)
    res = y - (a * x + b)
    return {
        "a": float(a),
        "b": float(b),
        "residual_std": float(np.std(res, ddof=2) if len(x) > 2 else 0.0),
        "n": int(len(x)),
    }


def wind_correlation(
    rows, y: str, gain_key: str = "controller.gain", wind_key: str = "plant.parameters.wind_mean"
) -> dict:
    """How the wind relates to ``y`` (the detection height) once the gain is accounted for:
    Pearson's r of the wind with ``y`` within each gain, and with the residual of the fit of
    ``y`` on the gain over all runs."""
    ks = np.array([r.get(gain_key, np.nan) for r in rows], float)
    ws = np.array([r.get(wind_key, np.nan) for r in rows], float)
    ys = np.array([np.nan if r.get(y) is None else r[y] for r in rows], float)
    ok = np.isfinite(ks) & np.isfinite(ws) & np.isfinite(ys)
    per = {}
    for k in sorted(set(ks[ok])):
        sel = ok & (ks == k)
        per[float(k)] = _pearson(ws[sel], ys[sel])
    fit = line(ks[ok], ys[ok])
    resid = ys[ok] - (fit["a"] * ks[ok] + fit["b"]) if fit["a"] is not None else np.array([])
    return {"per_gain": per, "residual": _pearson(ws[ok], resid), "fit": fit, "n": int(ok.sum())}


def _pearson(x, y) -> float | None:
    if len(x) < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return None
    return float(np.corrcoef(x, y)[0, 1])


def residual_spread(rows, x: str, y: str, by: str = "controller.gain") -> dict:
    """The spread of ``y`` about the fit on ``x``: the residuals' standard deviation over all
    points and within each value of ``by`` (the gain)."""
    xs = np.array([np.nan if r.get(x) is None else r[x] for r in rows], float)
    ys = np.array([np.nan if r.get(y) is None else r[y] for r in rows], float)
    fit = line(xs, ys)
    per = {}
    if fit["a"] is not None:
        res = ys - (fit["a"] * xs + fit["b"])
        for k in sorted({r.get(by) for r in rows if r.get(by) is not None}):
            sel = np.array([r.get(by) == k for r in rows]) & np.isfinite(res)
            per[float(k)] = float(np.std(res[sel], ddof=1)) if sel.sum() > 1 else None
    return {"fit": fit, "per": per}


# --------------------------------------------------------------------------- the hover
def hover_amplitudes(path, heights, overrides=(), span: float = 2 * _PERIOD_OF_EDGE) -> list[dict]:
    """The hover's oscillation on the edge: half the range of z (and of the commanded thrust) over
    the last ``span`` seconds before the stop (two periods of the edge oscillation), in still
    air, for each start height."""
    from .. import scenario as sc

    out = []
    for z0 in heights:
        r = sc.run(sc.load(path, [*overrides, f"plant.parameters.z0={z0}", "plant.parameters.wind_mean=0.0"]))
        sel = r.time > r.time[-1] - span
        out.append(
            {
                "z0": float(z0),
                "stop_reason": r.stop_reason,
                "height": float(r["z"][-1]),
                "amplitude": float(np.ptp(r["z"][sel]) / 2),
                "thrust_half_range": float(np.ptp(r["thrust"][sel]) / 2),
                "thrust_min": float(np.min(r["thrust"][sel])),
            }
        )
    return out


def hover_rule_runs(path, heights, overrides=()) -> list[dict]:
    """The still-air hover from each height with ``overrides`` (a stop rule, an I, a clip): the
    gain and height where it stops."""
    from .. import scenario as sc

    out = []
    for z0 in heights:
        s = sc.run(sc.load(path, [*overrides, f"plant.parameters.z0={z0}", "plant.parameters.wind_mean=0.0"])).summary()
        out.append(
            {
                "z0": float(z0),
                "stop_reason": s["stop_reason"],
                "gain": s.get("converged_gain"),
                "height": s.get("converged_height"),
                "end_time": s["end_time"],
            }
        )
    return out


def per_wind_fits(rows, x="converged_gain", y="converged_height", wind_key="plant.parameters.wind_mean") -> dict:
    """The fit of each wind's converged runs, and each wind's largest drift from z0."""
    out = {}
    for w in sorted({r[wind_key] for r in rows if r.get(wind_key) is not None}):
        sel = [r for r in rows if r.get(wind_key) == w and r.get("stop_reason") == "converged"]
        drift = [abs(r[y] - r["plant.parameters.z0"]) for r in sel if r.get(y) is not None]
        out[float(w)] = {
            **line([r[x] for r in sel], [r[y] for r in sel]),
            "converged": len(sel),
            "runs": sum(1 for r in rows if r.get(wind_key) == w),
            "max_drift": max(drift) if drift else None,
        }
    return out


# --------------------------------------------------------------------------- the edge landing
#: the readings of the paper's start condition, as overrides of scenarios/paper/edge_landing.toml
EDGE_READINGS = {
    "the text: hover regulates cov* = 0.05, landing at the first cov >= 0.2 (the paper's setup)": [],
    "the text, other reading: hover regulates cov* = 0.2, landing at the first cov >= 0.2": ["adaptive.cov_ref=0.2"],
    "the caption: landing at the first cov >= 0.05": ["supervisor.start_cov=0.05"],
}


def edge_landing_path():
    return PAPER / "edge_landing.toml"
