"""The paper's hover setup (``scenarios/paper/hover_adaptive.toml``): its sweep and fit, the
oscillation amplitudes, the wind's influence (per-wind fits), and the unstated details tested as
hypotheses (the outer loop's I, the caption's stop rule, measurement noise) in still air."""

from __future__ import annotations

import numpy as np

from ..compare import compare, compare_fit, describe_fit, fit_line
from ..context import PAPER, failed
from ..hypotheses import hover_amplitudes, hover_rule_runs, line, per_wind_fits
from ..paper import paper
from .common import WINDS_QUICK, converged_fit, swept_keys
from .setups import hypothesis, paper_rows

NAME = "hover_adaptive"
PATH = PAPER / "hover_adaptive.toml"
QUICK = ["sweep.plant.parameters.z0=[5.0, 20.0, 50.0]", f"sweep.plant.parameters.wind_mean={WINDS_QUICK}"]
#: the unstated details, one at a time (overrides of the paper's setup), run in still air
HYPOTHESES = {
    "I = 0.02": ["adaptive.i=0.02"],
    "I = 0.1": ["adaptive.i=0.1"],
    "I = 0.5": ["adaptive.i=0.5"],
    "the caption's stop rule: the first cov >= 0.05": ["supervisor.start_cov=0.05"],
    "measurement noise 0.02 1/s": ["observer.noise_std=0.02"],
    "the thrust clip at 0 N": ["plant.parameters.thrust_min=0.0"],
}
HYPOTHESES_QUICK = ("I = 0.1", "the caption's stop rule: the first cov >= 0.05", "the thrust clip at 0 N")


def run(ctx) -> dict:
    """The sweep, the amplitudes at the paper's two heights, the hypotheses' still-air runs."""
    rows = ctx.sweep(NAME, PATH, quick_overrides=QUICK)["rows"]
    heights = [z for z, _ in paper(NAME)["amplitude"]]
    hyp_heights = [10.0] if ctx.quick else [10.0, 30.0, 50.0]
    names = HYPOTHESES_QUICK if ctx.quick else tuple(HYPOTHESES)
    return {
        "rows": rows,
        "amplitudes": hover_amplitudes(PATH, heights),
        "base": hover_rule_runs(PATH, hyp_heights),
        "hypotheses": {n: hover_rule_runs(PATH, hyp_heights, HYPOTHESES[n]) for n in names},
        "quick": ctx.quick,
    }


def _z_over_k(runs) -> float | None:
    v = [r["height"] / r["gain"] for r in runs if r["gain"]]
    return float(np.mean(v)) if v else None


def _line(runs) -> dict:
    """z = a K + b through the still-air stops of a hypothesis (its slope and intercept)."""
    ok = [r for r in runs if r["gain"]]
    return line([r["gain"] for r in ok], [r["height"] for r in ok])


def numbers(data) -> dict:
    """Rows (the paper's setup), failed runs, fits and the numbers the prose needs."""
    p = paper(NAME)
    rows = data["rows"]
    fit = converged_fit(rows)
    comps = compare_fit("ours against the paper", fit, p["fit"], "s")
    for a in data["amplitudes"]:
        ref = dict(p["amplitude"]).get(a["z0"])
        comps.append(compare(f"oscillation amplitude of z at {a['z0']:g} m (still air)", a["amplitude"], ref, "m"))
    paper_rows(comps)
    base = _z_over_k(data["base"])
    hyp = []
    for n, runs in data["hypotheses"].items():
        hyp.append(
            compare(
                f"hypothesis {n}: z/K at the stop (still air)",
                _z_over_k(runs),
                p["fit"][0],
                "s",
                measure="slope a",
                **hypothesis(n),
            )
        )
    still = [r for r in rows if r.get("plant.parameters.wind_mean") == 0.0]
    fails = failed(rows, lambda r: r.get("stop_reason") == "converged", swept_keys(rows), lambda r: "did not converge")
    per = per_wind_fits(rows)
    return {
        "comparisons": comps + hyp,
        "failed": fails,
        "fits": {"paper's setup: converged height = a K + b": fit, "paper's setup, still air": converged_fit(still)},
        "per_wind": {str(w): v for w, v in per.items()},
        "_paper_hover": {
            "fit": fit,
            "paper_fit": p["fit"],
            "runs": len(rows),
            "converged": sum(r.get("stop_reason") == "converged" for r in rows),
            "still": converged_fit(still),
            "per_wind": per,
            "amplitudes": data["amplitudes"],
            "paper_amplitude": p["amplitude"],
            "base": base,
            "hypotheses": {n: _z_over_k(r) for n, r in data["hypotheses"].items()},
            "hypothesis_lines": {"the paper's setup": _line(data["base"])}
            | {n: _line(r) for n, r in data["hypotheses"].items()},
            "quick": data["quick"],
        },
        "_paper_rows": [r for r in rows if r.get("stop_reason") == "converged"],
    }


def _amplitude_scaling(amps, paper_amp) -> str:
    """The mechanism of the amplitudes: on the edge the covariance is held at cov* and the oscillation's
    frequency and phase are set by T and the delay, so sigma_theta^2 ~ cov* / (m K) ~ 1/z (K ~ z) and the
    height swings by theta z / omega ~ sqrt(z): the ratio of two heights' amplitudes is sqrt(z1 / z0)."""
    if len(amps) < 2 or not amps[0]["amplitude"]:
        return ""
    lo, hi = amps[0], amps[-1]
    ref = dict(paper_amp)
    return (
        f"The amplitude grows from {lo['z0']:g} to {hi['z0']:g} m by {hi['amplitude'] / lo['amplitude']:.2f} times; "
        f"with the covariance held at cov* and the oscillation's frequency set by T and the delay, "
        f"sigma_theta^2 ~ cov*/(m K) ~ 1/z and the height swings as sqrt(z): sqrt({hi['z0']:g}/{lo['z0']:g}) = "
        f"{(hi['z0'] / lo['z0']) ** 0.5:.2f}; the paper's amplitudes grow by {ref[hi['z0']] / ref[lo['z0']]:.2f} times."
    )


def prose(d: dict) -> list[str]:
    """The paper's setup's sentences, every number from ``d`` (``numbers(...)["_paper_hover"]``)."""
    out = [
        f"The paper's setup (first instant |e_cov| < 0.005, I = 0.005, 1/2 rho C_D A = 0.5): {d['converged']} of "
        f"{d['runs']} runs converge; " + describe_fit("their fit", d["fit"], d["paper_fit"], quick=d["quick"])
    ]
    amp = "; ".join(
        f"at {a['z0']:g} m {a['amplitude']:.3f} m (commanded thrust {a['thrust_min']:+.1f} N at its lowest)"
        for a in d["amplitudes"]
    )
    out.append(f"The oscillation on the edge (half the range of z over the last two periods before the stop): {amp}.")
    out.append(_amplitude_scaling(d["amplitudes"], d["paper_amplitude"]))
    per = d["per_wind"]
    fits = [
        f"{w:+g} m/s: {v['converged']}/{v['runs']}"
        + (f", z = {v['a']:.3f} K {v['b']:+.2f}" if v["a"] is not None else "")
        for w, v in per.items()
    ]
    drift = [(w, v["max_drift"]) for w, v in per.items() if v["max_drift"] is not None]
    worst = max(drift, key=lambda x: x[1]) if drift else None
    out.append(
        f"The wind (converged/runs and fit per wind): {'; '.join(fits)}; the still-air runs alone: "
        f"{fit_line(d['still'])}"
        + (
            f"; the largest drift of the converged height from z0: {worst[1]:.1f} m at {worst[0]:+g} m/s."
            if worst
            else "."
        )
    )
    if d["base"] is not None:
        moved = "; ".join(f"{n}: {v:.4f} s" for n, v in d["hypotheses"].items() if v is not None)
        out.append(
            f"Hypotheses on the slope (still air, z/K at the stop; the paper's slope {d['paper_fit'][0]:g} s, the "
            f"paper's setup {d['base']:.4f} s): {moved} (tested, none adopted)."
        )
        lines = "; ".join(
            f"{n}: z = {v['a']:.3f} K {v['b']:+.2f}" for n, v in d["hypothesis_lines"].items() if v["a"] is not None
        )
        out.append(f"The same still-air stops as lines (slope and intercept; the paper's z = 0.06 K - 0.2): {lines}.")
    return out
