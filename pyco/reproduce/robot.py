"""The paper's robot experiments in simulation: a velocity-commanded vehicle (VelocityQuadrotor).

The AR drone took vertical velocity commands ``v_z' = K (theta* - theta)`` from 15 Hz
images 1 - 1.5 s late.  For this loop the stability analysis
(:mod:`pyco.analysis.velocity`) gives a critical gain proportional to the height,
``K* = z / s`` with a dimensionless ``s`` that depends on the delay and the onboard
velocity loop's lag; a thrust-controlled loop has ``K* = z / s'`` with ``s'`` in
seconds (``T / 2`` without delay).  The report compares both with the paper's fits.
"""

from __future__ import annotations

import math

import numpy as np

from ..fitting import linear_fit
from .compare import compare, compare_fit, describe_fit, enough, fit_line
from .context import PAPER, Context, failed
from .experiments import _ab, _converged_sweep, _settings, _swept_keys
from .paper import paper


def _loop(path):
    """Period, delay, tau and filter of a robot scenario's loop (read from the scenario and its FMU)."""
    from .. import scenario as sc
    from ..fmu import FmuPlant
    from ..scenario.load import resolve_fmu

    scn = sc.load(path)
    plant = FmuPlant(resolve_fmu(scn), parameters=scn.plant.parameters)
    return {
        "period": scn.controller.period or scn.observer.period,
        "delay": scn.observer.delay,
        "tau": plant.parameter("tau"),
        "filter_tau": scn.observer.filter_tau,
    }


class _Line:
    """A predicted line z = slope K + intercept (like analysis.GainHeightLine)."""

    def __init__(self, slope, intercept=0.0):
        self.slope, self.intercept = float(slope), float(intercept)


def _critical(path, heights):
    """The linear analysis at each height: :class:`~pyco.analysis.velocity.CriticalGain` list.

    At each height the plant is linearized from the FMU itself (Model Exchange, with the
    scenario's parameters), then sampled at the scenario's period with its delay.
    """
    from .. import scenario as sc
    from ..analysis.velocity import critical_gain, linearize_fmu
    from ..scenario.load import resolve_fmu

    scn = sc.load(path)
    loop = _loop(path)
    params = {k: v for k, v in scn.plant.parameters.items() if k not in ("z0", "vz0")}
    out = []
    for z in heights:
        A, B, _ = linearize_fmu(z, 0.0, fmu=resolve_fmu(scn), parameters=params)
        out.append(
            critical_gain(z, period=loop["period"], delay=loop["delay"], filter_tau=loop["filter_tau"], plant=(A, B))
        )
    return out


def velocity_line(path, heights) -> _Line:
    """The analysis' prediction for the robot loop of ``path``: a least-squares line through K*(z)."""
    ks = [c.gain for c in _critical(path, heights)]
    a, b = np.polyfit(np.array(ks), np.asarray(heights, float), 1)
    return _Line(a, b)


def _v_max(path) -> float:
    from .. import scenario as sc
    from ..fmu import FmuPlant
    from ..scenario.load import resolve_fmu

    scn = sc.load(path)
    return float(FmuPlant(resolve_fmu(scn), parameters=scn.plant.parameters).parameter("vz_cmd_max"))


def saturated_line(path, heights, *, critical=None, cov_ref=None):
    """The describing function's prediction with the command saturation: ``(line, edges)``.

    ``edges``: one :class:`~pyco.analysis.saturation.SaturatedEdge` per height (the gain that
    holds the scenario's cov*, or ``cov_ref``, with the plant's ``vz_cmd_max``); the line is fitted through the
    reachable ones (``None`` if fewer than two).
    """
    from .. import scenario as sc
    from ..analysis.saturation import saturated_edge_gain

    scn = sc.load(path)
    crit = critical if critical is not None else _critical(path, heights)
    vmax = _v_max(path)
    edges = [
        saturated_edge_gain(
            c.z,
            critical=c.gain,
            frequency=c.frequency,
            lag=c.lag,
            period=_loop(path)["period"],
            cov_ref=scn.adaptive.cov_ref if cov_ref is None else cov_ref,
            v_max=vmax,
        )
        for c in crit
    ]
    ok = [e for e in edges if e.reachable]
    if len(ok) < 2:
        return None, edges
    a, b = np.polyfit([e.gain for e in ok], [e.z for e in ok], 1)
    return _Line(a, b), edges


def _outer_setup(path, z=3.0) -> dict:
    """The keywords of :func:`~pyco.analysis.saturation.outer_loop_margin` but ``p`` and ``i``."""
    from .. import scenario as sc
    from ..analysis.saturation import growth_slope
    from ..analysis.velocity import linearize_fmu
    from ..scenario.load import resolve_fmu

    scn = sc.load(path)
    loop = _loop(path)
    params = {k: v for k, v in scn.plant.parameters.items() if k not in ("z0", "vz0")}
    A, B, _ = linearize_fmu(z, 0.0, fmu=resolve_fmu(scn), parameters=params)
    kw = {"period": loop["period"], "delay": loop["delay"], "filter_tau": loop["filter_tau"], "plant": (A, B)}
    (crit,) = _critical(path, [z])
    return {
        "cov_ref": scn.adaptive.cov_ref,
        "period": loop["period"],
        "lag": crit.lag,
        "window": scn.covariance.window,
        "sigma_slope": growth_slope(z, crit.gain, **kw),
    }


def outer_loop(path, i=None, p=None, z=3.0):
    """The adaptive outer loop's phase margin below the saturation (the scenario's P, I, cov*, window;
    or ``p``, ``i``)."""
    from .. import scenario as sc
    from ..analysis.saturation import outer_loop_margin

    ad = sc.load(path).adaptive
    return outer_loop_margin(p=ad.p if p is None else p, i=ad.i if i is None else i, **_outer_setup(path, z))


def _heights(ctx, full, quick):
    return quick if ctx.quick else full


HOVER_HEIGHTS = [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0]
HOVER_HEIGHTS_QUICK = [2.0, 2.5, 3.5, 4.5, 5.0]


def _robot_hover(ctx: Context, name: str, paper_key: str, title: str, full, quick, errors=("median_ae",)) -> dict:
    """A hover sweep of a robot scenario: converged (K, z), the paper's real-drone fit, the loop's analysis
    (linear, and with the command saturation's describing function)."""
    p = paper(paper_key)
    path = PAPER / f"{name}.toml"
    heights = _heights(ctx, full, quick)
    crit = _critical(path, heights)
    a, b = np.polyfit([c.gain for c in crit], np.asarray(heights, float), 1)
    pred = _Line(a, b)
    rec = _converged_sweep(
        ctx,
        name,
        path,
        title,
        [f"sweep.plant.parameters.z0={heights}"],
        p["fit"],
        pred,
        colour="plant.parameters.z0",
        xlabel="gain K at convergence [m]",
        section=paper("robot.section"),
        unit_a="1",
    )
    fit = rec["fits"]["converged height = a K + b"]
    names = {"median_ae": "median absolute error of the fit", "mae": "mean absolute error of the fit"}
    for e in errors:
        rec["comparisons"].append(compare(names[e], fit.get(e), p[e], "m"))
    sat, edges = saturated_line(path, heights, critical=crit)
    rec["findings"] += _saturation_findings(path, sat, edges, pred)
    by_z0 = {e.z: e for e in edges}
    pairs = [
        (float(r["plant.parameters.z0"]), float(r["converged_gain"]))
        for r in rec["_data"]["rows"]
        if float(r["plant.parameters.z0"]) in by_z0
    ]
    if pairs:
        rec["findings"].append(
            "Converged gain over the linear K* of the starting height, ours against the describing function: "
            + "; ".join(
                f"{z:g} m: {k / by_z0[z].critical:.3f} ({by_z0[z].gain / by_z0[z].critical:.3f})"
                for z, k in sorted(pairs)
            )
            + "."
        )
    if sat is not None:
        rec["comparisons"] += compare_fit(
            "ours against the saturated loop (describing function)",
            fit,
            [sat.slope, sat.intercept],
            "1",
            what="analysis",
        )
    rec["_data"]["saturated"] = None if sat is None else {"a": sat.slope, "b": sat.intercept}
    return rec


def _saturation_findings(path, sat, edges, linear) -> list[str]:
    """Sentences on the describing function's prediction (see :mod:`pyco.analysis.saturation`)."""
    vmax = _v_max(path)
    top = edges[-1]
    out = []
    below = [e.z for e in edges if e.ratio <= 1.0]
    # r grows as sqrt(z): the set point's command reaches the limit at z (1/r)^2 and 4/pi at z (4/(pi r))^2
    z_sat = top.z / top.ratio**2
    z_max = top.z * (4 / math.pi / top.ratio) ** 2
    out.append(
        f"The command saturation ({vmax:g} m/s), by its describing function: holding cov* needs a theta "
        f"amplitude of {top.amplitude:.3f} 1/s at {top.z:g} m (g = {top.g:.2f}, the phase of the pairing), a "
        f"command fundamental of {top.ratio:.2f} times the limit there; it reaches the limit above "
        f"z = {z_sat:.2f} m (the gain holds at K* below: {len(below)} of {len(edges)} heights), and no gain "
        f"reaches the set point above z = {z_max:.2f} m (a square wave's fundamental, 4/pi of the limit). "
        f"At {top.z:g} m it predicts K = {top.gain / top.critical:.3f} K*; over these heights "
        + (f"{fit_line(sat)} against the linear {fit_line(linear)}." if sat is not None else "no line.")
    )
    return out


def _hunting(ts) -> dict:
    """Period (s, from the zero crossings of ln K' about its mean) and range of K' and cov over the last half."""
    t = np.asarray(ts["time"])
    late = t >= t[-1] / 2
    g = np.log(np.asarray(ts["gain_state"])[late])
    x = g - g.mean()
    s = np.signbit(x)
    crossings = np.flatnonzero(s[1:] != s[:-1])
    tt = t[late]
    period = 2 * (tt[crossings[-1]] - tt[crossings[0]]) / (len(crossings) - 1) if len(crossings) >= 3 else None
    cov = np.asarray(ts["cov"])[late]
    return {
        "period": period,
        "gain_state": (float(np.exp(g.min())), float(np.exp(g.max()))),
        "cov": (float(np.percentile(cov, 5)), float(np.percentile(cov, 95))),
    }


def _span(values, spec) -> str:
    lo, hi = format(min(values), spec), format(max(values), spec)
    return lo if lo == hi else f"{lo}-{hi}"


def _z0s(rows) -> str:
    return ", ".join(format(float(r["plant.parameters.z0"]), "g") for r in rows)


def _published_law(ctx: Context, path, heights) -> list[str]:
    """The hover with the paper's I: which heights hunt, and the outer loop's analysis of why."""
    from .. import scenario as sc

    i_paper = paper("robot.i")
    scn = sc.load(path)
    name = "robot_hover_published_i"
    res = ctx.sweep(
        name, path, overrides=[f"adaptive.i={i_paper}", "sweep.timeseries=true", f"sweep.plant.parameters.z0={heights}"]
    )
    rows = res["rows"]
    bad = [r for r in rows if r.get("stop_reason") != "converged"]
    ok = [r for r in rows if r.get("stop_reason") == "converged"]
    from ..analysis.saturation import outer_loop_margin

    ours, theirs = outer_loop(path), outer_loop(path, i=i_paper)
    setup = _outer_setup(path)
    best = max(
        ((p, outer_loop_margin(p=p, i=i_paper, **setup).margin) for p in np.arange(0.5, 15.0, 0.1)), key=lambda x: x[1]
    )
    text = (
        f"Why the hover needs I = {scn.adaptive.i:g} instead of the paper's {i_paper:g} (P = {scn.adaptive.p:g}, "
        f"cov* = {scn.adaptive.cov_ref:g}): with the paper's I, {len(ok)} of {len(rows)} hovers converge"
    )
    if ok:
        text += f" (from z0 = {_z0s(ok)} m)"
    if bad:
        hunts = [_hunting(ctx.timeseries(name, r["run_id"], ("gain_state", "cov"))) for r in bad]
        periods = [h["period"] for h in hunts if h["period"] is not None]
        lo_g = min(h["gain_state"][0] / h["gain_state"][1] for h in hunts)
        text += (
            f"; from z0 = {_z0s(bad)} m the gain hunts: over the "
            f"last half of each run K' swings by up to a factor {1 / lo_g:.2f} and cov between "
            f"{min(h['cov'][0] for h in hunts):.3f} and {max(h['cov'][1] for h in hunts):.3f} (5th-95th percentile)"
            + (f", with a period of {_span(periods, '.1f')} s" if periods else "")
        )
    text += (
        f". Below the saturation the oscillation's amplitude integrates the gain's excess over K*, and the law "
        f"integrates the covariance error: the linearized outer loop (pyco.analysis.saturation) has a phase "
        f"margin of {theirs.margin:.1f} deg at I = {i_paper:g} (crossover period {theirs.period:.1f} s) and "
        f"{ours.margin:.1f} deg at I = {scn.adaptive.i:g} (period {ours.period:.1f} s); at I = {i_paper:g} no P "
        f"makes it positive (at best {best[1]:.1f} deg, P = {best[0]:.1f})."
    )
    if ok:
        r = [e.ratio for e in saturated_line(path, [float(x["plant.parameters.z0"]) for x in ok])[1]]
        text += (
            f" From z0 = {_z0s(ok)} m the set point's command is {_span(r, '.2f')} of the limit (describing "
            "function): near or beyond the limit the saturation bounds the oscillation's swings, its amplitude "
            "follows the gain, and the paper's I converges."
        )
    return [text]


def _velocity_or_delay(path) -> str:
    """The slope of the robot loop against a thrust-commanded loop with the same period and delay."""
    from .. import scenario as sc
    from ..analysis.velocity import critical_gain

    loop = _loop(path)
    (vel,) = _critical(path, [3.0])
    acc = critical_gain(3.0, period=loop["period"], delay=loop["delay"], command="acceleration")
    th = sc.load(PAPER / "hover_adaptive.toml")
    sim = critical_gain(3.0, period=th.observer.period, delay=th.observer.delay, command="acceleration")
    return (
        f"Velocity command or delay: the robot loop (T = {loop['period']:.4f} s, delay {loop['delay']:g} s = "
        f"{vel.lag} samples, onboard lag tau = {loop['tau']:g} s) has z/K* = {vel.slope:.3f} (K in m); a "
        f"thrust-commanded loop with the same period and delay has z/K* = {acc.slope:.3f} s (K in m/s), and the "
        f"thrust loop of the paper's simulations (T = {th.observer.period:g} s, delay {th.observer.delay:g} s) "
        f"{sim.slope:.4f} s. The delay alone raises the slope {acc.slope / sim.slope:.1f} times; commanding a "
        f"velocity instead of a thrust changes the number by a further {vel.slope / acc.slope - 1:+.1%} "
        "(and its unit)."
    )


def robot_hover(ctx: Context) -> dict:
    heights = _heights(ctx, HOVER_HEIGHTS, HOVER_HEIGHTS_QUICK)
    rec = _robot_hover(
        ctx,
        "robot_hover",
        "robot.indoor_hover",
        "Robot (velocity commands) hover with adaptive gain",
        HOVER_HEIGHTS,
        HOVER_HEIGHTS_QUICK,
        errors=("median_ae", "mae"),
    )
    path = PAPER / "robot_hover.toml"
    # quick: the lowest and the highest height (one that hunts, one that converges)
    rec["findings"] += _published_law(ctx, path, [heights[0], heights[-1]] if ctx.quick else heights)
    rec["findings"].append(_velocity_or_delay(path))
    return rec


#: the intercept's hypotheses (robot_intercept): divergence scale factors, thrust lags (s) and
#: integral gains (1/s^2) of the onboard loop, exponents of a height-dependent camera noise and
#: its level at 3 m (1/s), the sonar's scale error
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


def _vehicle_line(path, heights, **vehicle) -> dict:
    """Linear and saturated lines of the loop with another onboard loop (``vehicle_matrices`` keywords)."""
    from .. import scenario as sc
    from ..analysis.saturation import sampled_critical_gain, saturated_edge_gain, step_overshoot, vehicle_matrices
    from ..analysis.velocity import lag_samples

    scn = sc.load(path)
    loop = _loop(path)
    n = lag_samples(loop["delay"], loop["period"])
    A, B, C = vehicle_matrices(tau=loop["tau"], **vehicle)
    ks, edges = [], []
    for z in heights:
        k, w = sampled_critical_gain(z, A, B, C, period=loop["period"], lag=n)
        ks.append(k)
        edges.append(
            saturated_edge_gain(
                z,
                critical=k,
                frequency=w,
                lag=n,
                period=loop["period"],
                cov_ref=scn.adaptive.cov_ref,
                v_max=_v_max(path),
            )
        )
    lin = np.polyfit(ks, heights, 1)
    ok = [e for e in edges if e.reachable]
    sat = np.polyfit([e.gain for e in ok], [e.z for e in ok], 1) if len(ok) >= 2 else (None, None)
    return {
        "linear": (float(lin[0]), float(lin[1])),
        "saturated": tuple(sat),
        "overshoot": step_overshoot(A, B, C),
    }


def _vehicle_sentence(what, d) -> str:
    sa, sb = d["saturated"]
    return (
        f"{what} (step overshoot {d['overshoot']:.0%}), by the analysis: linear z = {d['linear'][0]:.3f} K "
        f"{d['linear'][1]:+.2f} (the vehicle's dynamics do not depend on the height, so K* stays proportional to "
        "z and the intercept 0), with the saturation's describing function "
        + (f"z = {sa:.3f} K {sb:+.2f}." if sa is not None else "no line.")
    )


def robot_intercept(ctx: Context) -> dict:
    """Which mechanism could give the paper's +1.1 m intercept: one sweep per hypothesis."""
    from .. import scenario as sc

    p = paper("robot.indoor_hover")
    path = PAPER / "robot_hover.toml"
    scn = sc.load(path)
    heights = _heights(ctx, HOVER_HEIGHTS, HOVER_HEIGHTS_QUICK)
    seeds = f"sweep.seeds={INTERCEPT_SEEDS[:1] if ctx.quick else INTERCEPT_SEEDS}"
    grid = [f"sweep.plant.parameters.z0={heights}", seeds]
    base = _fit_rows(ctx.sweep("robot_intercept_base", path, overrides=grid)["rows"])
    table = []  # (hypothesis, setting, fit)

    for c in DIV_SCALES:
        res = ctx.sweep(f"robot_intercept_scale_{c:g}", path, overrides=[*grid, *_div_scale_overrides(scn, c)])
        table.append(("divergence scale (div_factor)", f"theta_hat = {c:g} theta", _fit_rows(res["rows"], c)))
    for ki in INTEGRAL_GAINS:
        res = ctx.sweep(
            f"robot_intercept_pi_{ki:g}", path, overrides=[*grid, f"plant.parameters.vz_integral_gain={ki!r}"]
        )
        table.append(("onboard loop that overshoots (PI)", f"vz_integral_gain = {ki:g} 1/s^2", _fit_rows(res["rows"])))
    for alpha in NOISE_EXPONENTS[::2] if ctx.quick else NOISE_EXPONENTS:
        rows = []
        for z in heights:
            sigma = NOISE_AT_3M * (z / 3.0) ** alpha
            res = ctx.sweep(
                f"robot_intercept_noise_{alpha:g}_{z:g}",
                path,
                overrides=[f"sweep.plant.parameters.z0=[{z!r}]", seeds, f"observer.noise_std={sigma!r}"],
            )
            rows += res["rows"]
        table.append(
            ("camera noise growing with height", f"sigma = {NOISE_AT_3M:g} (z / 3 m)^{alpha:g} 1/s", _fit_rows(rows))
        )
    comps, findings = [], []
    b0 = base.get("b")
    comps.append(compare("intercept b, the hover as it is", b0, p["fit"][1], "m", relative=False))
    for hyp, setting, fit in table:
        comps.append(compare(f"intercept b, {hyp}: {setting}", fit.get("b"), p["fit"][1], "m", relative=False))
        if fit.get("b") is not None and b0 is not None:
            findings.append(
                f"{hyp}, {setting}: {fit['converged']} of {fit['runs']} converge, {fit_line(fit)}; the intercept "
                f"moves by {fit['b'] - b0:+.2f} m and the slope by {fit['a'] / base['a'] - 1:+.0%} against the "
                f"hover as it is ({fit_line(base)})."
            )
        else:
            findings.append(f"{hyp}, {setting}: {fit['converged']} of {fit['runs']} converge, no fit.")
    crit = _critical(path, heights)
    for c in DIV_SCALES:
        line, edges = saturated_line(path, heights, critical=crit, cov_ref=scn.adaptive.cov_ref / c)
        if line is not None:
            findings.append(
                f"Divergence scale {c:g}, by the describing function: the scaled loop is the unscaled one with "
                f"gain c K and set point cov*/c (robot._div_scale_overrides), so the linear edge K = K*/c scales "
                f"the slope by c and keeps the intercept at 0, while the set point's command grows as "
                f"1/sqrt(c) (at {heights[-1]:g} m {edges[-1].ratio:.2f} of the limit against "
                f"{saturated_line(path, heights[-1:], critical=crit[-1:])[1][-1].ratio:.2f}): "
                f"z = {line.slope * c:.3f} K {line.intercept:+.2f}."
            )
    for lag in THRUST_LAGS:
        findings.append(
            _vehicle_sentence(
                f"A thrust lag of {lag:g} s behind the onboard loop (not in the FMU)",
                _vehicle_line(path, heights, thrust_lag=lag),
            )
        )
    for ki in INTEGRAL_GAINS:
        findings.append(
            _vehicle_sentence(
                f"A proportional-integral onboard loop, k_i = {ki:g} 1/s^2 (simulated above)",
                _vehicle_line(path, heights, integral_gain=ki),
            )
        )
    moved = [(h, s, f) for h, s, f in table if f.get("b") is not None]
    if moved and b0 is not None:
        h, s, f = max(moved, key=lambda x: x[2]["b"] - b0)
        near = [x for x in moved if abs(x[2]["b"] - p["fit"][1]) <= 0.3]
        findings.append(
            f"Of the simulated hypotheses, {h} ({s}) raises the intercept most, by {f['b'] - b0:+.2f} m to "
            f"{f['b']:+.2f} m, with the slope at {f['a']:.3f} against the paper's {p['fit'][0]:g}; "
            f"{len(near)} of {len(moved)} come within 0.3 m of the paper's {p['fit'][1]:+.1f} m."
        )
    if base.get("a") is not None:
        findings.append(
            f"Sonar against true height: a sonar reading z + d moves the intercept by d and leaves the slope; the "
            f"paper's {p['fit'][1]:+.1f} m would need d = {p['fit'][1] - base['b']:+.2f} m over ours. A scale error "
            f"of {SONAR_SCALE:.0%} (the speed of sound, proportional to the root of the air temperature, over "
            f"{2 * SONAR_SCALE * AIR_TEMPERATURE:.0f} K at {AIR_TEMPERATURE:g} K) moves the intercept by "
            f"{SONAR_SCALE * base['b']:+.3f} m."
        )
    return {
        "title": "The robot's intercept: hypotheses, one sweep each",
        "section": paper("robot.section"),
        "comparisons": comps,
        "findings": findings,
        "failed": [],
        "fits": {f"{h}: {s}": _public(f) for h, s, f in table} | {"hover as it is": _public(base)},
        "settings": _settings(path),
        "_data": {
            "series": [("hover as it is", base)] + [(f"{h}: {s}", f) for h, s, f in table],
            "paper_fit": p["fit"],
        },
        "notes": f"Heights z0 = {', '.join(format(z, 'g') for z in heights)} m; `{seeds}`.",
    }


def robot_outdoor_hover(ctx: Context) -> dict:
    p = paper("robot.outdoor_hover")
    rec = _robot_hover(
        ctx,
        "robot_outdoor_hover",
        "robot.outdoor_hover",
        "Robot hover outdoors (gusts) with adaptive gain",
        HOVER_HEIGHTS,
        HOVER_HEIGHTS_QUICK,
    )
    rec["notes"] = (
        "The paper's outdoor markers are instants with cov in "
        f"[{p['marker_cov'][0]:g}, {p['marker_cov'][1]:g}]; ours are the converged (K, z) of each "
        "hover (the same rule as indoors). The gust is our choice (see the scenario file)."
    )
    return rec


def robot_camera_hover(ctx: Context) -> dict:
    return _robot_hover(
        ctx,
        "robot_camera_hover",
        "robot.indoor_hover",
        "Robot hover with the camera in the loop (15 Hz)",
        [2.0, 3.0, 4.0, 5.0],
        [2.0, 3.0, 4.0],
    )


def robot_landing(ctx: Context) -> dict:
    p = paper("robot.indoor_landing")
    path = PAPER / "robot_landing.toml"
    from .. import scenario as sc

    scn = sc.load(path)
    eps = scn.supervisor.epsilon
    res = ctx.sweep("robot_landing", path, quick_overrides=["sweep.seeds=[1, 2]"])
    rows = res["rows"]
    ks, zs = [], []
    for r in rows:
        if r.get("stop_reason") not in ("final_landing", "touchdown"):
            continue
        ts = ctx.timeseries("robot_landing", r["run_id"], ("z", "gain", "phase", "cov_error"))
        keep = (ts["phase"] == 1.0) & (np.abs(ts["cov_error"]) < eps)
        ks.append(ts["gain"][keep])
        zs.append(ts["z"][keep])
    K = np.concatenate(ks) if ks else np.zeros(0)
    Z = np.concatenate(zs) if zs else np.zeros(0)
    fit = enough(linear_fit(K, Z))
    heights = [0.5, 1.0, 2.0, 3.0, 3.5]
    pred = velocity_line(path, heights)
    fails = failed(
        rows,
        lambda r: r.get("stop_reason") in ("final_landing", "touchdown"),
        _swept_keys(rows),
        lambda r: "did not land",
    )
    comps = compare_fit("ours against the paper", fit, p["fit"], "1")
    comps += compare_fit("ours against the loop's analysis", fit, [pred.slope, pred.intercept], "1", what="analysis")
    comps.append(compare("median absolute error of the fit", fit.get("median_ae"), p["median_ae"], "m"))
    findings = [
        describe_fit("Robot landing", fit, p["fit"], quick=ctx.quick),
        f"The analysis of this loop predicts {fit_line(pred)} (hover critical gain over "
        f"{heights[0]:g} - {heights[-1]:g} m).",
        f"{len(rows) - len(fails)} of {len(rows)} landings reached the final landing (K <= "
        f"{scn.supervisor.gain_min:g}).",
    ]
    return {
        "title": f"Robot landing on the edge of oscillation from {scn.plant.parameters.get('z0', 0):g} m",
        "section": paper("robot.section"),
        "comparisons": comps,
        "findings": findings,
        "failed": fails,
        "fits": {"landing markers z = a K + b": fit},
        "settings": _settings(path),
        "notes": f"Markers: the landing phase where |e_cov| < {eps:g} (the paper's rule).",
        "_data": {
            "rows": [{"converged_gain": k, "converged_height": z} for k, z in zip(K[::5], Z[::5], strict=True)],
            "fit": fit,
            "paper_fit": p["fit"],
            "x": "converged_gain",
            "y": "converged_height",
            "colour": None,
            "xlabel": "gain K [m]",
            "ylabel": "height z [m]",
            "predicted": _ab(pred),
        },
    }
