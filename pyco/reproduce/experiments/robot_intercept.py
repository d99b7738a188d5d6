"""Which mechanism could give the paper's +1.1 m intercept of the robot's hover: one sweep per hypothesis."""

from __future__ import annotations

import numpy as np

from ...fitting import linear_fit
from ...plots import figure_rows
from ..compare import INTERCEPT_TOLERANCE as NEAR
from ..compare import compare, enough, fit_line, variant
from ..figures import save
from ..paper import paper
from . import robot
from .common import settings

NAME = "robot_intercept"
PATH = robot.variant_path("robot_hover")  # the hover as it is: pyco's variant
#: the intercept's hypotheses: divergence scale factors, thrust lags (s) and integral gains (1/s^2) of
#: the onboard loop, exponents of a height-dependent camera noise and its level at 3 m (1/s), the sonar's
#: scale error
DIV_SCALES = (0.8, 1.25)
THRUST_LAGS = (0.1, 0.3)
INTEGRAL_GAINS = (2.0, 4.0)
NOISE_EXPONENTS = (-1.0, 0.0, 1.0)
NOISE_AT_3M = 0.03
SONAR_SCALE = 0.02
AIR_TEMPERATURE = 293.15  # K, for the sonar's scale error
#: seeds of each hypothesis' sweep (the hover's own sweep has one)
INTERCEPT_SEEDS = [1, 2]


def _fit_rows(rows, scale=1.0) -> dict:
    """The fit z = a K + b over the converged rows (K reported as the gain over ``scale``), with its points."""
    ok = [r for r in rows if r.get("stop_reason") == "converged"]
    K = np.array([float(r["converged_gain"]) / scale for r in ok])
    Z = np.array([float(r["converged_height"]) for r in ok])
    fit = enough(linear_fit(K, Z))
    fit["converged"] = len(ok)
    fit["runs"] = len(rows)
    fit["_points"] = (K.tolist(), Z.tolist())
    return fit


def _public(fit) -> dict:
    return {k: v for k, v in fit.items() if not k.startswith("_")}


def _div_scale_overrides(scn, c) -> list[str]:
    """The hover with theta_hat = c theta, as the same loop with every gain-side setting rescaled.

    With ``theta_hat = c theta`` the command is ``-K c theta`` and the monitor sees
    ``c cov(v, theta)``; the loop is the unscaled one with gain ``c K`` and, in the
    relative law, ``P -> c P``, ``I -> c I``, ``cov* -> cov*/c``, ``epsilon -> epsilon/c``,
    noise and theta tolerance ``/c``.  The gain the robot reports is the simulated one over ``c``.
    """
    return [
        f"controller.gain={scn.controller.gain * c!r}",
        f"adaptive.p={scn.adaptive.p * c!r}",
        f"adaptive.i={scn.adaptive.i * c!r}",
        f"adaptive.cov_ref={scn.adaptive.cov_ref / c!r}",
        f"supervisor.epsilon={scn.supervisor.epsilon / c!r}",
        f"supervisor.theta_tolerance={scn.supervisor.theta_tolerance / c!r}",
        f"observer.noise_std={scn.observer.noise_std / c!r}",
    ]


def _vehicle_line(zs, **vehicle) -> dict:
    """Linear and saturated lines of the loop with another onboard loop (``vehicle_matrices`` keywords)."""
    from ... import scenario as sc
    from ...analysis.saturation import sampled_critical_gain, saturated_edge_gain, step_overshoot, vehicle_matrices
    from ...analysis.velocity import lag_samples

    scn = sc.load(PATH)
    lp = robot.loop(PATH)
    n = lag_samples(lp["delay"], lp["period"])
    A, B, C = vehicle_matrices(tau=lp["tau"], **vehicle)
    ks, edges = [], []
    for z in zs:
        k, w = sampled_critical_gain(z, A, B, C, period=lp["period"], lag=n)
        ks.append(k)
        edges.append(
            saturated_edge_gain(
                z,
                critical=k,
                frequency=w,
                lag=n,
                period=lp["period"],
                cov_ref=scn.adaptive.cov_ref,
                v_max=robot.v_max(PATH),
            )
        )
    lin = np.polyfit(ks, zs, 1)
    ok = [e for e in edges if e.reachable]
    sat = np.polyfit([e.gain for e in ok], [e.z for e in ok], 1) if len(ok) >= 2 else (None, None)
    return {"linear": (float(lin[0]), float(lin[1])), "saturated": tuple(sat), "overshoot": step_overshoot(A, B, C)}


def _hypotheses(ctx, scn, zs, grid, seeds) -> list[tuple]:
    """(hypothesis, setting, fit) of each hypothesis' sweep."""
    table = []
    for c in DIV_SCALES:
        res = ctx.sweep(f"robot_intercept_scale_{c:g}", PATH, overrides=[*grid, *_div_scale_overrides(scn, c)])
        table.append(("divergence scale (div_factor)", f"theta_hat = {c:g} theta", _fit_rows(res["rows"], c)))
    for ki in INTEGRAL_GAINS:
        res = ctx.sweep(
            f"robot_intercept_pi_{ki:g}", PATH, overrides=[*grid, f"plant.parameters.vz_integral_gain={ki!r}"]
        )
        table.append(("onboard loop that overshoots (PI)", f"vz_integral_gain = {ki:g} 1/s^2", _fit_rows(res["rows"])))
    for alpha in NOISE_EXPONENTS[::2] if ctx.quick else NOISE_EXPONENTS:
        rows = []
        for z in zs:
            sigma = NOISE_AT_3M * (z / 3.0) ** alpha
            ov = [f"sweep.plant.parameters.z0=[{z!r}]", seeds, f"observer.noise_std={sigma!r}"]
            rows += ctx.sweep(f"robot_intercept_noise_{alpha:g}_{z:g}", PATH, overrides=ov)["rows"]
        table.append(
            ("camera noise growing with height", f"sigma = {NOISE_AT_3M:g} (z / 3 m)^{alpha:g} 1/s", _fit_rows(rows))
        )
    return table


def run(ctx) -> dict:
    from ... import scenario as sc

    scn = sc.load(PATH)
    zs = robot.heights(ctx)
    seeds = f"sweep.seeds={INTERCEPT_SEEDS[:1] if ctx.quick else INTERCEPT_SEEDS}"
    grid = [f"sweep.plant.parameters.z0={zs}", seeds]
    base = _fit_rows(ctx.sweep("robot_intercept_base", PATH, overrides=grid)["rows"])
    table = _hypotheses(ctx, scn, zs, grid, seeds)
    crit = robot.critical(PATH, zs)
    scaled = [(c, *robot.saturated_line(PATH, zs, crit=crit, cov_ref=scn.adaptive.cov_ref / c)) for c in DIV_SCALES]
    unscaled_top = robot.saturated_line(PATH, zs[-1:], crit=crit[-1:])[1][-1].ratio
    vehicles = [
        (f"A thrust lag of {lag:g} s behind the onboard loop (not in the FMU)", _vehicle_line(zs, thrust_lag=lag))
        for lag in THRUST_LAGS
    ]
    vehicles += [
        (
            f"A proportional-integral onboard loop, k_i = {ki:g} 1/s^2 (simulated above)",
            _vehicle_line(zs, integral_gain=ki),
        )
        for ki in INTEGRAL_GAINS
    ]
    return {
        "heights": zs,
        "seeds": seeds,
        "base": base,
        "table": table,
        "scaled": scaled,
        "unscaled_top": unscaled_top,
        "vehicles": vehicles,
    }


def numbers(data) -> dict:
    p = paper("robot.indoor_hover")
    base, table = data["base"], data["table"]
    hover = robot.setup(PATH)
    comps = [
        compare(
            "intercept b, the hover as it is",
            base.get("b"),
            p["fit"][1],
            "m",
            relative=False,
            measure="intercept b",
            **hover,
        )
    ]
    for hyp, setting, fit in table:
        why = variant(f"{hyp}: {setting}", f"a hypothesis for the intercept, on pyco's hover ({hover['setup']})")
        q = f"intercept b, {hyp}: {setting}"
        comps.append(compare(q, fit.get("b"), p["fit"][1], "m", relative=False, measure="intercept b", **why))
    return {
        "title": "The robot's intercept: hypotheses, one sweep each",
        "section": paper("robot.section"),
        "comparisons": comps,
        "failed": [],
        "fits": {f"{h}: {s}": _public(f) for h, s, f in table} | {"hover as it is": _public(base)},
        "settings": settings(PATH),
        "_intercept": data,
        "_data": {
            "series": [("hover as it is", base)] + [(f"{h}: {s}", f) for h, s, f in table],
            "paper_fit": p["fit"],
        },
        "notes": f"Heights z0 = {', '.join(format(z, 'g') for z in data['heights'])} m; `{data['seeds']}`. "
        + robot.unknowns(PATH),
    }


def prose(rec) -> list[str]:
    d = rec["_intercept"]
    p = paper("robot.indoor_hover")
    base, b0 = d["base"], d["base"].get("b")
    out = [_hypothesis_sentence(hyp, setting, fit, base) for hyp, setting, fit in d["table"]]
    out += [_scale_sentence(c, line, edges, d) for c, line, edges in d["scaled"] if line is not None]
    out += [_vehicle_sentence(what, v) for what, v in d["vehicles"]]
    moved = [(h, s, f) for h, s, f in d["table"] if f.get("b") is not None]
    if moved and b0 is not None:
        h, s, f = max(moved, key=lambda x: x[2]["b"] - b0)
        near = [x for x in moved if abs(x[2]["b"] - p["fit"][1]) <= NEAR]
        out.append(
            f"Of the simulated hypotheses, {h} ({s}) raises the intercept most, by {f['b'] - b0:+.2f} m to "
            f"{f['b']:+.2f} m, with the slope at {f['a']:.3f} against the paper's {p['fit'][0]:g}; "
            f"{len(near)} of {len(moved)} come within {NEAR:g} m of the paper's {p['fit'][1]:+.1f} m."
        )
    if base.get("a") is not None:
        out.append(
            f"Sonar against true height: a sonar reading z + d moves the intercept by d and leaves the slope; the "
            f"paper's {p['fit'][1]:+.1f} m would need d = {p['fit'][1] - base['b']:+.2f} m over ours. A scale error "
            f"of {SONAR_SCALE:.0%} (the speed of sound, proportional to the root of the air temperature, over "
            f"{2 * SONAR_SCALE * AIR_TEMPERATURE:.0f} K at {AIR_TEMPERATURE:g} K) moves the intercept by "
            f"{SONAR_SCALE * base['b']:+.3f} m."
        )
    return out


def _hypothesis_sentence(hyp, setting, fit, base) -> str:
    b0 = base.get("b")
    if fit.get("b") is None or b0 is None:
        return f"{hyp}, {setting}: {fit['converged']} of {fit['runs']} converge, no fit."
    return (
        f"{hyp}, {setting}: {fit['converged']} of {fit['runs']} converge, {fit_line(fit)}; the intercept "
        f"moves by {fit['b'] - b0:+.2f} m and the slope by {fit['a'] / base['a'] - 1:+.0%} against the "
        f"hover as it is ({fit_line(base)})."
    )


def _scale_sentence(c, line, edges, d) -> str:
    return (
        f"Divergence scale {c:g}, by the describing function: the scaled loop is the unscaled one with "
        f"gain c K and set point cov*/c (robot_intercept._div_scale_overrides), so the linear edge K = K*/c scales "
        f"the slope by c and keeps the intercept at 0, while the set point's command grows as "
        f"1/sqrt(c) (at {d['heights'][-1]:g} m {edges[-1].ratio:.2f} of the limit against "
        f"{d['unscaled_top']:.2f}): "
        f"z = {line.slope * c:.3f} K {line.intercept:+.2f}."
    )


def _vehicle_sentence(what, d) -> str:
    sa, sb = d["saturated"]
    return (
        f"{what} (step overshoot {d['overshoot']:.0%}), by the analysis: linear z = {d['linear'][0]:.3f} K "
        f"{d['linear'][1]:+.2f} (the vehicle's dynamics do not depend on the height, so K* stays proportional to "
        "z and the intercept 0), with the saturation's describing function "
        + (f"z = {sa:.3f} K {sb:+.2f}." if sa is not None else "no line.")
    )


def figure(out, name, d, title) -> list[str]:
    """Converged (K, z) and the fit of each hypothesis' sweep, beside the paper's line; a fit on another's
    line is drawn in its own dash pattern and says so in the legend."""
    from .robot_figures import draw_lines

    fig, axes = figure_rows(1, height=4.5)
    ax = axes[0]
    top = max([max(f["_points"][0], default=0.0) for _, f in d["series"]] + [1.0]) * 1.1
    xs = np.linspace(0.0, top, 50)
    lines = []
    for k, (label, fit) in enumerate(d["series"]):
        colour = f"C{k % 10}"
        K, Z = fit["_points"]
        ax.plot(K, Z, "o", ms=3, color=colour)
        if fit.get("a") is not None:
            lines.append((label, fit["a"], fit["b"], colour))
    lines.append(("paper", d["paper_fit"][0], d["paper_fit"][1], "k"))
    draw_lines(ax, xs, lines)
    ax.set_xlabel("gain K at convergence [m]")
    ax.set_ylabel("height z [m]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=5)
    return save(fig, out, name)
