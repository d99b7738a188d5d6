"""Why runs fail: the mechanisms behind runaways, non-convergence and the wind effect, in numbers.

Each function reruns the few runs it needs (a run of the ideal-observer loop takes a
fraction of a second) and returns numbers and arrays; the sentences are made in
:mod:`pyco.reproduce.experiments`, the drawing in :mod:`pyco.reproduce.figures`.

* :func:`clip_gain` -- the describing function of the propellers' clip at 0 N: the
  commanded thrust ``m (g + u)`` oscillates about the hover thrust with a half-range
  ``U``; the plant produces ``max(thrust, 0)`` (the propellers cannot pull down), so once
  ``U`` exceeds the mean thrust the loop's effective gain drops by the first-harmonic
  gain ``N`` of that one-sided clip, and the edge of oscillation needs ``K = K* / N``.
* :func:`hover_edges` -- the adaptive hover at several heights: the converged ``z / K``
  beside the analysis' ``z / K*`` and the clip's prediction ``N z / K*``.
* :func:`hover_runaway` -- one hover run that ran away: when the thrust first clipped,
  how far the vehicle climbed, the covariance that turned the gain negative.
* :func:`p_loop_offset` -- a fixed-gain P loop under a steady extra force: it settles at
  ``theta = theta* + dF / (m K)`` (``dF``: the mean force of drag and propeller
  efficiency), which is a climb when ``dF > m K c^2``.
* :func:`landing_in_wind` -- the edge landing in a steady wind: where the descent stops,
  the drag there against the loop's authority ``m K c^2``.
"""

from __future__ import annotations

import math

import numpy as np


def clip_gain(mean: float, half_range: float) -> float:
    """First-harmonic gain of ``max(x, 0)`` for ``x = mean + U sin(wt)`` (``U = half_range``).

    The clip removes the part of the cycle below 0, at ``mean`` below the centre: 1 while
    ``U <= mean``; else ``(1 + (2/pi) (asin r + r sqrt(1 - r^2))) / 2`` with ``r = mean / U``
    (half the loss of a symmetric saturation at +-mean).
    """
    if half_range <= mean or half_range <= 0:
        return 1.0
    r = max(mean, 0.0) / half_range
    return 0.5 * (1.0 + (2.0 / math.pi) * (math.asin(r) + r * math.sqrt(1.0 - r * r)))


def _load(path, overrides):
    from .. import scenario as sc

    return sc.load(path, list(overrides))


def _plant(scn) -> tuple[float, float]:
    """The plant's mass and ``1/2 rho C_D A`` (from the FMU's parameters and the scenario's values)."""
    from ..fmu import FmuPlant
    from ..scenario.load import resolve_fmu

    plant = FmuPlant(resolve_fmu(scn), parameters=scn.plant.parameters)
    m = scn.controller.mass or plant.parameter("m")
    return m, 0.5 * plant.parameter("rho") * plant.parameter("C_D") * plant.parameter("A")


def hover_edges(path, heights, overrides=(), *, hold=None) -> list[dict]:
    """Still-air adaptive hovers from ``heights``: converged ``z/K`` against the analysis and the clip.

    For each height: the converged gain and height, the analysis' critical gain ``K*`` of the
    loop at the converged height (:func:`pyco.analysis.edge_of_oscillation_line`), the
    commanded thrust's mean and half-range over the last ``hold`` seconds before the
    convergence (default: the supervisor's ``hold_time``), the clip's gain ``N`` and the
    predicted ``z/K = N z/K*``.
    """
    from .. import scenario as sc
    from ..analysis import critical_gain_discrete

    out = []
    for z0 in heights:
        scn = _load(path, [*overrides, f"plant.parameters.z0={z0}", "plant.parameters.wind_mean=0.0"])
        r = sc.run(scn)
        s = r.summary()
        T = scn.controller.period or scn.observer.period
        n = int(round(scn.observer.delay / T))
        row = {"z0": float(z0), "stop_reason": s["stop_reason"]}
        if s["stop_reason"] == "converged":
            z, k, tc = s["converged_height"], s["converged_gain"], s["converged_time"]
            h = hold if hold is not None else max(scn.supervisor.hold_time, 2 * T)
            t, u = r.at_samples("thrust", T)
            u = u[(t > tc - h) & (t <= tc)]
            mean, half = float(np.mean(u)), float((np.max(u) - np.min(u)) / 2)
            m, half_rho_cda = _plant(scn)
            drag = half_rho_cda / m
            kstar = critical_gain_discrete(z, T, drag=drag, delay_samples=n).critical_gain
            N = clip_gain(mean, half)
            row.update(
                {
                    "height": z,
                    "gain": k,
                    "z_over_k": z / k,
                    "critical_gain": kstar,
                    "analysis_z_over_k": z / kstar,
                    "thrust_mean": mean,
                    "thrust_half_range": half,
                    "clipped": half > mean,
                    "clip_gain": N,
                    "predicted_z_over_k": N * z / kstar,
                    "drift": z - float(z0),
                }
            )
        out.append(row)
    return out


def _overrides(row, keys):
    return [f"{k}={row[k]!r}" for k in keys if k in row and row[k] is not None]


def hover_runaway(path, row, keys) -> dict:
    """Rerun a hover that ran away (``row``: its sweep row) and say how it got there.

    Returns the time and height where the commanded thrust first went below 0 N (the
    propellers' clip), the height at the stop and the climb from ``z0``, the share of
    negative covariances in the 10 s before the stop, the covariance at the stop against
    ``cov_ref + 1/P`` (above it the gain used, ``K' (1 + P e)``, is negative), the runaway
    cause, and the series (``t, z, gain, thrust, cov``) for a figure.
    """
    from .. import scenario as sc

    scn = _load(path, _overrides(row, keys))
    r = sc.run(scn)
    s = r.summary()
    T = scn.controller.period or scn.observer.period
    t, u = r.at_samples("thrust", T)
    _, cov = r.at_samples("cov", T)
    _, z = r.at_samples("z", T)
    _, gain = r.at_samples("gain", T)
    below = np.nonzero(u < 0)[0]
    end = float(t[-1])
    last = t > end - 10.0
    ad = scn.adaptive
    away = s.get("runaway") or {}
    return {
        "z0": float(z[0]),
        "stop_reason": s["stop_reason"],
        "cause": away.get("cause"),
        "end_time": end,
        "first_clip_time": float(t[below[0]]) if len(below) else None,
        "first_clip_height": float(z[below[0]]) if len(below) else None,
        "height": float(z[-1]),
        "climb": float(z[-1] - z[0]),
        "negative_cov_share": float(np.mean(cov[last] < 0)),
        "cov_at_stop": float(cov[-1]),
        "cov_flip": ad.cov_ref + (1.0 / ad.p if ad.p > 0 else math.inf),
        "gain_at_stop": float(gain[-1]),
        "_series": {"t": t, "z": z, "gain": gain, "thrust": u, "cov": cov},
    }


def p_loop_offset(path, overrides, window=(5.0, 60.0)) -> dict:
    """A fixed-gain P run under drag and propeller efficiency: the mean extra force and the theta it holds.

    ``dF`` is the time mean, over ``window``, of what the plant adds to the commanded thrust
    (``thrust_effective - thrust``, the efficiency) plus the drag; a P loop
    ``u = K (theta* - theta)`` then holds ``theta = theta* + dF / (m K)``.  Returned beside the
    measured mean theta, the largest covariance and the run's stop.
    """
    from .. import scenario as sc

    scn = _load(path, overrides)
    r = sc.run(scn)
    s = r.summary()
    t = r.time
    m, half_rho_cda = _plant(scn)
    v_air = r["plant.v_air"]
    extra = r["thrust_effective"] - r["thrust"] + half_rho_cda * v_air * np.abs(v_air)
    keep = (t >= window[0]) & (t <= min(window[1], t[-1]))

    def mean(x):
        tt = t[keep]
        return float(np.trapezoid(x[keep], tt) / (tt[-1] - tt[0])) if len(tt) > 1 else float("nan")

    K, ref = scn.controller.gain, scn.controller.theta_ref
    dF = mean(extra)
    return {
        "gain": K,
        "theta_ref": ref,
        "extra_force": dF,
        "predicted_theta": ref + dF / (m * K),
        "measured_theta": mean(r["theta_z"]),
        "force_to_climb": -m * K * ref,
        "max_cov": float(np.max(r["cov"])),
        "stop_reason": s["stop_reason"],
        "end_time": s["end_time"],
        "final_height": s.get("final_height"),
        "runaway": (s.get("runaway") or {}).get("message"),
    }


def landing_in_wind(r, scn) -> dict:
    """An edge landing's descent in wind: where it stops descending, the drag there and the loop's authority.

    The P loop holds ``theta = theta* + F_D / (m K)`` under the drag ``F_D``; once the gain is
    below ``F_D / (m c^2)`` the vehicle cannot descend.  Returns the lowest height of the
    landing phase and its time, the drag and the gain there, the gain ``F_D / (m c^2)``, the
    highest height after it, and the stop.
    """
    phase = r["phase"]
    land = phase >= 1.0
    z = r["z"]
    t = r.time
    away = next((e[3].get("message") for e in r.event_times("runaway")), None)
    end = {"final_height": float(z[-1]), "end_time": float(t[-1]), "stop_reason": r.stop_reason, "runaway": away}
    if not land.any():
        return {"landed_phase": False, **end}
    i = int(np.argmin(np.where(land, z, np.inf)))
    m, half_rho_cda = _plant(scn)
    v_air = r["plant.v_air"]
    drag = float(half_rho_cda * v_air[i] * abs(v_air[i]))
    c2 = -scn.supervisor.landing_theta_ref
    return {
        "landed_phase": True,
        "lowest_height": float(z[i]),
        "lowest_time": float(t[i]),
        "drag_at_lowest": drag,
        "gain_at_lowest": float(r["gain"][i]),
        "gain_to_descend": drag / (m * c2) if c2 > 0 else None,
        "highest_after": float(np.max(z[i:])),
        "cov_after": float(np.mean(r["cov"][i:])),
        **end,
    }
