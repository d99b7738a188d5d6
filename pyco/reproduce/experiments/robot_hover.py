"""The robot's (velocity commands) hover with the adaptive gain indoors, in simulation; the hover with
the paper's I and why it hunts; the slope against a thrust-commanded loop."""

from __future__ import annotations

import numpy as np

from ..context import PAPER
from ..paper import paper
from . import robot

NAME = "robot_hover"
PATH = PAPER / "robot_hover.toml"
PUBLISHED_I = "robot_hover_published_i"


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


def _published_run(ctx, zs) -> dict:
    """The hover with the paper's I: its runs, the hunts of those that do not converge, the outer loop's margins."""
    from ...analysis.saturation import outer_loop_margin

    i_paper = paper("robot.i")
    ov = [f"adaptive.i={i_paper}", "sweep.timeseries=true", f"sweep.plant.parameters.z0={zs}"]
    rows = ctx.sweep(PUBLISHED_I, PATH, overrides=ov)["rows"]
    bad = [r for r in rows if r.get("stop_reason") != "converged"]
    ok = [r for r in rows if r.get("stop_reason") == "converged"]
    setup = robot.outer_setup(PATH)
    scan = [(p, outer_loop_margin(p=p, i=i_paper, **setup).margin) for p in np.arange(0.5, 15.0, 0.1)]
    return {
        "i": i_paper,
        "ok": ok,
        "bad": bad,
        "hunts": [_hunting(ctx.timeseries(PUBLISHED_I, r["run_id"], ("gain_state", "cov"))) for r in bad],
        "ours": robot.outer_loop(PATH),
        "theirs": robot.outer_loop(PATH, i=i_paper),
        "best": max(scan, key=lambda x: x[1]),
        "ratios": [e.ratio for e in robot.saturated_line(PATH, [float(x["plant.parameters.z0"]) for x in ok])[1]]
        if ok
        else [],
    }


def _velocity_or_delay() -> dict:
    """The robot loop's slope against a thrust-commanded loop with the same period and delay."""
    from ... import scenario as sc
    from ...analysis.velocity import critical_gain

    lp = robot.loop(PATH)
    (vel,) = robot.critical(PATH, [3.0])
    acc = critical_gain(3.0, period=lp["period"], delay=lp["delay"], command="acceleration")
    th = sc.load(PAPER / "hover_adaptive.toml")
    sim = critical_gain(3.0, period=th.observer.period, delay=th.observer.delay, command="acceleration")
    return {"loop": lp, "vel": vel, "acc": acc, "sim": sim, "period": th.observer.period, "delay": th.observer.delay}


def run(ctx) -> dict:
    zs = robot.heights(ctx)
    data = robot.hover_run(ctx, NAME)
    # quick: the lowest and the highest height (one that hunts, one that converges)
    data["published"] = _published_run(ctx, [zs[0], zs[-1]] if ctx.quick else zs)
    data["velocity_or_delay"] = _velocity_or_delay()
    return data


def numbers(data) -> dict:
    from ... import scenario as sc

    rec = robot.hover_numbers(
        data, "robot.indoor_hover", "Robot (velocity commands) hover with adaptive gain", errors=("median_ae", "mae")
    )
    ad = sc.load(PATH).adaptive
    rec["_published"] = {**data["published"], "scenario": (ad.i, ad.p, ad.cov_ref)}
    rec["_velocity_or_delay"] = data["velocity_or_delay"]
    return rec


def prose(rec) -> list[str]:
    return robot.hover_prose(rec) + [
        _published_sentence(rec["_published"]),
        _velocity_sentence(rec["_velocity_or_delay"]),
    ]


def _published_sentence(d) -> str:
    """The hover with the paper's I: which heights hunt, and the outer loop's analysis of why."""
    i_ours, p_ours, cov_ref = d["scenario"]
    i_paper, ok, bad, ours, theirs, best = d["i"], d["ok"], d["bad"], d["ours"], d["theirs"], d["best"]
    text = (
        f"Why the hover needs I = {i_ours:g} instead of the paper's {i_paper:g} (P = {p_ours:g}, "
        f"cov* = {cov_ref:g}): with the paper's I, {len(ok)} of {len(ok) + len(bad)} hovers converge"
    )
    if ok:
        text += f" (from z0 = {_z0s(ok)} m)"
    if bad:
        hunts = d["hunts"]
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
        f"{ours.margin:.1f} deg at I = {i_ours:g} (period {ours.period:.1f} s); at I = {i_paper:g} no P "
        f"makes it positive (at best {best[1]:.1f} deg, P = {best[0]:.1f})."
    )
    if ok:
        text += (
            f" From z0 = {_z0s(ok)} m the set point's command is {_span(d['ratios'], '.2f')} of the limit (describing "
            "function): near or beyond the limit the saturation bounds the oscillation's swings, its amplitude "
            "follows the gain, and the paper's I converges."
        )
    return text


def _velocity_sentence(d) -> str:
    lp, vel, acc, sim = d["loop"], d["vel"], d["acc"], d["sim"]
    return (
        f"Velocity command or delay: the robot loop (T = {lp['period']:.4f} s, delay {lp['delay']:g} s = "
        f"{vel.lag} samples, onboard lag tau = {lp['tau']:g} s) has z/K* = {vel.slope:.3f} (K in m); a "
        f"thrust-commanded loop with the same period and delay has z/K* = {acc.slope:.3f} s (K in m/s), and the "
        f"thrust loop of the paper's simulations (T = {d['period']:g} s, delay {d['delay']:g} s) "
        f"{sim.slope:.4f} s. The delay alone raises the slope {acc.slope / sim.slope:.1f} times; commanding a "
        f"velocity instead of a thrust changes the number by a further {vel.slope / acc.slope - 1:+.1%} "
        "(and its unit)."
    )


figure = robot.figure
