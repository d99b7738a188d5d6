"""The paper's robot experiments in simulation: a velocity-commanded vehicle (VelocityQuadrotor).

The AR drone took vertical velocity commands ``v_z' = K (theta* - theta)`` from 15 Hz
images 1 - 1.5 s late.  For this loop the stability analysis
(:mod:`pyco.analysis.velocity`) gives a critical gain proportional to the height,
``K* = z / s`` with a dimensionless ``s`` that depends on the delay and the onboard
velocity loop's lag; a thrust-controlled loop has ``K* = z / s'`` with ``s'`` in
seconds (``T / 2`` without delay).  The report compares both with the paper's fits.
"""

from __future__ import annotations

import numpy as np

from ..sweep import linear_fit
from .compare import compare, compare_fit, describe_fit, enough, fit_line
from .context import PAPER, Context, failed
from .experiments import _ab, _converged_sweep, _settings, _swept_keys, _thrust_loop_line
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


def velocity_line(path, heights) -> _Line:
    """The analysis' prediction for the robot loop of ``path``: a least-squares line through K*(z).

    At each height the plant is linearized from the FMU itself (Model Exchange, with the
    scenario's parameters), then sampled at the scenario's period with its delay.
    """
    from .. import scenario as sc
    from ..analysis.velocity import critical_gain, linearize_fmu
    from ..scenario.load import resolve_fmu

    scn = sc.load(path)
    loop = _loop(path)
    params = {k: v for k, v in scn.plant.parameters.items() if k not in ("z0", "vz0")}
    ks = []
    for z in heights:
        A, B, _ = linearize_fmu(z, 0.0, fmu=resolve_fmu(scn), parameters=params)
        ks.append(
            critical_gain(
                z, period=loop["period"], delay=loop["delay"], filter_tau=loop["filter_tau"], plant=(A, B)
            ).gain
        )
    a, b = np.polyfit(np.array(ks), np.asarray(heights, float), 1)
    return _Line(a, b)


def _heights(ctx, full, quick):
    return quick if ctx.quick else full


HOVER_HEIGHTS = [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0]
HOVER_HEIGHTS_QUICK = [2.0, 2.5, 3.5, 4.5, 5.0]


def _robot_hover(ctx: Context, name: str, paper_key: str, title: str, full, quick, errors=("median_ae",)) -> dict:
    """A hover sweep of a robot scenario: converged (K, z), the paper's real-drone fit, the loop's analysis."""
    p = paper(paper_key)
    path = PAPER / f"{name}.toml"
    heights = _heights(ctx, full, quick)
    pred = velocity_line(path, heights)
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
    return rec


def robot_hover(ctx: Context) -> dict:
    rec = _robot_hover(
        ctx,
        "robot_hover",
        "robot.indoor_hover",
        "Robot (velocity commands) hover with adaptive gain",
        HOVER_HEIGHTS,
        HOVER_HEIGHTS_QUICK,
        errors=("median_ae", "mae"),
    )
    from .. import scenario as sc

    pred = velocity_line(PAPER / "robot_hover.toml", _heights(ctx, HOVER_HEIGHTS, HOVER_HEIGHTS_QUICK))
    thrust_path = PAPER / "hover_adaptive.toml"
    thrust = _thrust_loop_line(thrust_path, [5.0, 20.0, 50.0])
    th = sc.load(thrust_path).observer
    loop = _loop(PAPER / "robot_hover.toml")
    rec["findings"].append(
        f"Why the robot's slope is so much larger than the simulations': for a velocity command K is in m and the "
        f"critical gain is K* = z / {pred.slope:.3f} (delay {loop['delay']:g} s, onboard lag tau = "
        f"{loop['tau']:g} s), a pure number; for the thrust-controlled simulations K is in m/s and K* = z / "
        f"{thrust.slope:.4f} s (T = {th.period:g} s, delay {th.delay:g} s). The ratio of the slopes, "
        f"{pred.slope / thrust.slope:.1f} per second, compares a number with a time: it comes from commanding a "
        "velocity instead of a thrust, not from the longer delay alone."
    )
    return rec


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
