"""What the robot experiments share: the velocity-commanded loop's analysis and the hover sweep.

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

from ..compare import compare, compare_fit, fit_line, variant
from ..context import PAPER
from ..figures import scatter
from ..paper import paper
from .common import converged_numbers, converged_prose

HOVER_HEIGHTS = [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0]
HOVER_HEIGHTS_QUICK = [2.0, 2.5, 3.5, 4.5, 5.0]
ERROR_NAMES = {"median_ae": "median absolute error of the fit", "mae": "mean absolute error of the fit"}


def heights(ctx, full=HOVER_HEIGHTS, quick=HOVER_HEIGHTS_QUICK):
    return quick if ctx.quick else full


def loop(path):
    """Period, delay, tau and filter of a robot scenario's loop (read from the scenario and its FMU)."""
    from ... import scenario as sc
    from ...fmu import FmuPlant
    from ...scenario.load import resolve_fmu

    scn = sc.load(path)
    plant = FmuPlant(resolve_fmu(scn), parameters=scn.plant.parameters)
    return {
        "period": scn.controller.period or scn.observer.period,
        "delay": scn.observer.delay,
        "tau": plant.parameter("tau"),
        "filter_tau": scn.observer.filter_tau,
    }


class Line:
    """A predicted line z = slope K + intercept (like analysis.GainHeightLine)."""

    def __init__(self, slope, intercept=0.0):
        self.slope, self.intercept = float(slope), float(intercept)


def critical(path, zs):
    """The linear analysis at each height: :class:`~pyco.analysis.velocity.CriticalGain` list.

    At each height the plant is linearized from the FMU itself (Model Exchange, with the
    scenario's parameters), then sampled at the scenario's period with its delay.
    """
    from ... import scenario as sc
    from ...analysis.velocity import critical_gain, linearize_fmu
    from ...scenario.load import resolve_fmu

    scn = sc.load(path)
    lp = loop(path)
    params = {k: v for k, v in scn.plant.parameters.items() if k not in ("z0", "vz0")}
    out = []
    for z in zs:
        A, B, _ = linearize_fmu(z, 0.0, fmu=resolve_fmu(scn), parameters=params)
        out.append(critical_gain(z, period=lp["period"], delay=lp["delay"], filter_tau=lp["filter_tau"], plant=(A, B)))
    return out


def velocity_line(path, zs) -> Line:
    """The analysis' prediction for the robot loop of ``path``: a least-squares line through K*(z)."""
    ks = [c.gain for c in critical(path, zs)]
    a, b = np.polyfit(np.array(ks), np.asarray(zs, float), 1)
    return Line(a, b)


def v_max(path) -> float:
    from ... import scenario as sc
    from ...fmu import FmuPlant
    from ...scenario.load import resolve_fmu

    scn = sc.load(path)
    return float(FmuPlant(resolve_fmu(scn), parameters=scn.plant.parameters).parameter("vz_cmd_max"))


def saturated_line(path, zs, *, crit=None, cov_ref=None):
    """The describing function's prediction with the command saturation: ``(line, edges)``.

    ``edges``: one :class:`~pyco.analysis.saturation.SaturatedEdge` per height (the gain that
    holds the scenario's cov*, or ``cov_ref``, with the plant's ``vz_cmd_max``); the line is fitted through the
    reachable ones (``None`` if fewer than two).
    """
    from ... import scenario as sc
    from ...analysis.saturation import saturated_edge_gain

    scn = sc.load(path)
    crit = crit if crit is not None else critical(path, zs)
    vmax = v_max(path)
    edges = [
        saturated_edge_gain(
            c.z,
            critical=c.gain,
            frequency=c.frequency,
            lag=c.lag,
            period=loop(path)["period"],
            cov_ref=scn.adaptive.cov_ref if cov_ref is None else cov_ref,
            v_max=vmax,
        )
        for c in crit
    ]
    ok = [e for e in edges if e.reachable]
    if len(ok) < 2:
        return None, edges
    a, b = np.polyfit([e.gain for e in ok], [e.z for e in ok], 1)
    return Line(a, b), edges


def outer_setup(path, z=3.0) -> dict:
    """The keywords of :func:`~pyco.analysis.saturation.outer_loop_margin` but ``p`` and ``i``."""
    from ... import scenario as sc
    from ...analysis.saturation import growth_slope
    from ...analysis.velocity import linearize_fmu
    from ...scenario.load import resolve_fmu

    scn = sc.load(path)
    lp = loop(path)
    params = {k: v for k, v in scn.plant.parameters.items() if k not in ("z0", "vz0")}
    A, B, _ = linearize_fmu(z, 0.0, fmu=resolve_fmu(scn), parameters=params)
    kw = {"period": lp["period"], "delay": lp["delay"], "filter_tau": lp["filter_tau"], "plant": (A, B)}
    (crit,) = critical(path, [z])
    return {
        "cov_ref": scn.adaptive.cov_ref,
        "period": lp["period"],
        "lag": crit.lag,
        "window": scn.covariance.window,
        "sigma_slope": growth_slope(z, crit.gain, **kw),
    }


def outer_loop(path, i=None, p=None, z=3.0):
    """The adaptive outer loop's phase margin below the saturation (the scenario's P, I, cov*, window;
    or ``p``, ``i``)."""
    from ... import scenario as sc
    from ...analysis.saturation import outer_loop_margin

    ad = sc.load(path).adaptive
    return outer_loop_margin(p=ad.p if p is None else p, i=ad.i if i is None else i, **outer_setup(path, z))


# --------------------------------------------------------------------------- a robot hover sweep
def hover_run(ctx, name, full=HOVER_HEIGHTS, quick=HOVER_HEIGHTS_QUICK) -> dict:
    """A hover sweep of a robot scenario, and the loop's analysis (linear, and with the saturation)."""
    path = PAPER / f"{name}.toml"
    zs = heights(ctx, full, quick)
    crit = critical(path, zs)
    a, b = np.polyfit([c.gain for c in crit], np.asarray(zs, float), 1)
    rows = ctx.sweep(name, path, quick_overrides=[f"sweep.plant.parameters.z0={zs}"])["rows"]
    sat, edges = saturated_line(path, zs, crit=crit)
    return {
        "name": name,
        "path": path,
        "quick": ctx.quick,
        "rows": rows,
        "pred": Line(a, b),
        "sat": sat,
        "edges": edges,
    }


def setup(path) -> dict:
    """pyco's robot hover against the paper's: its I and its scoring (the converged runs)."""
    from ... import scenario as sc

    i = sc.load(path).adaptive.i
    i_paper = paper("robot.i")
    what = f"I = {i:g}, " if i != i_paper else ""
    return variant(
        f"{what}converged runs",
        (f"pyco's I = {i:g} instead of the paper's {i_paper:g} (the paper's hunts, robot_hover); " if what else "")
        + "the fit is over each run's converged (K, z), the paper's over every instant with |e_cov| < epsilon",
    )


def hover_numbers(data, paper_key, title, errors=("median_ae",)) -> dict:
    """The record of a robot hover: the converged (K, z) against the paper's real-drone fit and the analysis."""
    p = paper(paper_key)
    sat = data["sat"]
    rec = converged_numbers(
        data["rows"],
        data["path"],
        title,
        p["fit"],
        data["pred"],
        colour="plant.parameters.z0",
        xlabel="gain K at convergence [m]",
        section=paper("robot.section"),
        unit_a="1",
        quick=data["quick"],
        setup=setup(data["path"]),
    )
    fit = rec["fits"]["converged height = a K + b"]
    for e in errors:
        rec["comparisons"].append(compare(ERROR_NAMES[e], fit.get(e), p[e], "m", **setup(data["path"])))
    pred = data["pred"]
    # the describing function's line, where it is another line than the linear one (at heights below the
    # saturation it is the same: compared once, not counted twice)
    if sat is not None and (sat.slope, sat.intercept) != (pred.slope, pred.intercept):
        rec["comparisons"] += compare_fit(
            "ours against the saturated loop (describing function)",
            fit,
            [sat.slope, sat.intercept],
            "1",
            what="analysis",
            **setup(data["path"]),
        )
    by_z0 = {e.z: e for e in data["edges"]}
    rec["_robot"] = {
        "vmax": v_max(data["path"]),
        "sat": sat,
        "edges": data["edges"],
        "pairs": [
            (float(r["plant.parameters.z0"]), float(r["converged_gain"]))
            for r in rec["_data"]["rows"]
            if float(r["plant.parameters.z0"]) in by_z0
        ],
    }
    rec["_data"]["saturated"] = None if sat is None else {"a": sat.slope, "b": sat.intercept}
    return rec


def hover_prose(rec) -> list[str]:
    r = rec["_robot"]
    out = converged_prose(rec) + saturation_sentences(r["vmax"], r["sat"], r["edges"], rec["_converged"]["predicted"])
    by_z0 = {e.z: e for e in r["edges"]}
    if r["pairs"]:
        out.append(
            "Converged gain over the linear K* of the starting height, ours against the describing function: "
            + "; ".join(
                f"{z:g} m: {k / by_z0[z].critical:.3f} ({by_z0[z].gain / by_z0[z].critical:.3f})"
                for z, k in sorted(r["pairs"])
            )
            + "."
        )
    return out


def saturation_sentences(vmax, sat, edges, linear) -> list[str]:
    """Sentences on the describing function's prediction (see :mod:`pyco.analysis.saturation`)."""
    top = edges[-1]
    below = [e.z for e in edges if e.ratio <= 1.0]
    # r grows as sqrt(z): the set point's command reaches the limit at z (1/r)^2 and 4/pi at z (4/(pi r))^2
    z_sat = top.z / top.ratio**2
    z_max = top.z * (4 / math.pi / top.ratio) ** 2
    return [
        f"The command saturation ({vmax:g} m/s), by its describing function: holding cov* needs a theta "
        f"amplitude of {top.amplitude:.3f} 1/s at {top.z:g} m (g = {top.g:.2f}, the phase of the pairing), a "
        f"command fundamental of {top.ratio:.2f} times the limit there; it reaches the limit above "
        f"z = {z_sat:.2f} m (the gain holds at K* below: {len(below)} of {len(edges)} heights), and no gain "
        f"reaches the set point above z = {z_max:.2f} m (a square wave's fundamental, 4/pi of the limit). "
        f"At {top.z:g} m it predicts K = {top.gain / top.critical:.3f} K*; over these heights "
        + (f"{fit_line(sat)} against the linear {fit_line(linear)}." if sat is not None else "no line.")
    ]


figure = scatter
