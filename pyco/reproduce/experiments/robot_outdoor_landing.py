"""The robot's outdoor landings on the edge of oscillation at cov* = 0.005 (the paper's last figure).

The paper shows two outdoor landings with the gain regulated to ``cov = 0.005`` and says only
"again showing a linear relationship"; it gives no fit.  Here the same procedure as indoors
(``scenarios/paper/robot_outdoor_landing.toml``: the landing starts at the first
``|e_cov| < 0.005``, P = 2, I = 0.075, the automatic landing at K <= 0.5) in gusts, scored
over every landing instant with ``|e_cov| < 0.005``.  With cov* = 0.005 that band is
``0 < cov < 0.01``: the first positive covariance starts the landing, and while the
covariance is about 0 the law raises the gain only by ``I cov*`` per sample.
"""

from __future__ import annotations

import math

import numpy as np

from ..compare import compare
from ..context import Context, failed
from ..paper import paper
from ..scoring import sample_mask
from .common import settings
from .robot import unknowns
from .robot_published import published_fit, published_run

NAME = "robot_outdoor_landing"
LANDED = ("final_landing", "touchdown")


def run(ctx: Context) -> dict:
    from ... import scenario as sc
    from .robot import critical

    data = published_run(ctx, NAME, NAME, quick=())
    scn = sc.load(data["path"])
    (crit,) = critical(data["path"], [float(scn.plant.parameters["z0"])])
    data.update(cov_ref=scn.adaptive.cov_ref, i=scn.adaptive.i, gain_min=scn.supervisor.gain_min, slope=crit.slope)
    return data


def _descent(ts, period) -> dict:
    """Start of the landing (time, height, gain) and the median relative descent rate -vz/z in it (1/s)."""
    m = sample_mask(ts["time"], period) & (np.asarray(ts["phase"]) == 1.0)
    if not m.any():
        return {}
    t, z, g = np.asarray(ts["time"])[m], np.asarray(ts["z"])[m], np.asarray(ts["gain"])[m]
    rate = -np.diff(np.log(z)) / np.diff(t)
    return {"t0": float(t[0]), "z0": float(z[0]), "k0": float(g[0]), "rate": float(np.median(rate))}


def numbers(data: dict) -> dict:
    p = paper("robot.outdoor_landing")
    fit = published_fit(data, "landing")
    K, Z = (np.asarray(v) for v in fit["_points"])
    r = float(np.corrcoef(K, Z)[0, 1]) if len(K) > 2 and np.ptp(K) > 0 else None
    starts = [_descent(ts, data["period"]) for ts in data["series"]]
    growth = math.log1p(data["i"] * data["cov_ref"]) / data["period"]
    rel = "a linear relation"
    comps = [
        compare("slope a of the landing markers (the paper: a > 0)", fit.get("a"), 0.0, "1", what=rel, claim="larger"),
        compare("correlation of K and z over the markers (the paper: > 0)", r, 0.0, "1", what=rel, claim="larger"),
    ]
    fails = failed(data["rows"], lambda r: r.get("stop_reason") in LANDED, ["seed"], lambda r: "did not land")
    nums = {
        "fit": {k: v for k, v in fit.items() if not k.startswith("_")},
        "r": r,
        "starts": starts,
        "growth": growth,
        "slope": data["slope"],
        "cov_ref": data["cov_ref"],
        "i": data["i"],
        "gain_min": data["gain_min"],
        "final_heights": [row.get("final_height") for row in data["rows"]],
        "landings": len(data["rows"]),
        "paper_landings": p["landings"],
    }
    return {
        "title": f"Robot landings on the edge outdoors, cov* = {data['cov_ref']:g}",
        "section": paper("robot.section") + ", " + p["section"],
        "comparisons": comps,
        "failed": fails,
        "fits": {"landing markers z = a K + b": nums["fit"]},
        "settings": settings(data["path"]),
        "notes": "Markers: every landing instant with |e_cov| < 0.005 (the indoor rule; the paper states none for "
        "its outdoor landings). The start height 3.5 m and the gusts are our choices (the scenario file). "
        + unknowns(data["path"]),
        "_numbers": nums,
        "_data": {"K": K, "Z": Z, "fit": fit, "per_run": fit["per_run"]},
    }


def prose(rec: dict) -> list[str]:
    n = rec["_numbers"]
    f = n["fit"]
    s = [x for x in n["starts"] if x]
    out = [
        f"{n['landings']} landings (the paper: {n['paper_landings']}): "
        + (
            f"the markers give z = {f['a']:.3f} K {f['b']:+.2f} from {f['n']} instants (correlation {n['r']:.2f})"
            if f.get("a") is not None
            else f"no fit ({f['n']} instants)"
        )
        + "; the runs end at "
        + ", ".join(f"{float(h):.2f} m" for h in n["final_heights"])
        + "."
    ]
    if s:
        k0, z0 = min(x["k0"] for x in s), max(x["z0"] for x in s)
        out.append(
            f"The landing starts after {_span([x['t0'] for x in s], '.1f')} s at "
            f"K = {_span([x['k0'] for x in s], '.2f')} "
            f"(with cov* = {n['cov_ref']:g} the first |e_cov| < 0.005 is the first positive covariance), far below "
            f"the critical gain of the start height, K* = z / {n['slope']:.3f} = {z0 / n['slope']:.2f} there. With "
            f"the covariance near 0 the law raises the gain by {n['growth']:.4f} per second (ln(1 + I cov*) / T) "
            f"while the descent lowers the height, and K* with it, by {_span([x['rate'] for x in s], '.3f')} per "
            f"second (median -vz/z): the edge comes down to the gain (at z = {n['slope']:.3f} K, "
            f"{n['slope'] * k0:.2f} m for K = {k0:.2f}) instead of the gain following the edge, and the markers "
            "(0 < cov < 0.01) are the instants before any oscillation, K rising while z falls."
        )
    return out


def figure(out, name, d, title) -> list[str]:
    from ...plots import figure_rows
    from ..figures import save

    fig, axes = figure_rows(1, height=4.0)
    ax = axes[0]
    K, Z, fit = d["K"], d["Z"], d["fit"]
    start = 0
    for i, n in enumerate(d["per_run"]):
        ax.scatter(K[start : start + n], Z[start : start + n], s=6, alpha=0.6, label=f"landing {i + 1} ({n} instants)")
        start += n
    if fit.get("a") is not None and len(K):
        xs = np.linspace(0.0, float(np.max(K)) * 1.1, 50)
        ax.plot(xs, fit["a"] * xs + fit["b"], "k--", lw=1.1, label=f"fit: z = {fit['a']:.3f} K {fit['b']:+.2f}")
    ax.set_xlabel("gain K [m]")
    ax.set_ylabel("height z [m]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return save(fig, out, name)


def _span(values, spec) -> str:
    lo, hi = format(min(values), spec), format(max(values), spec)
    return lo if lo == hi else f"{lo}-{hi}"
