"""Root loci of the ZOH loop and of the continuous loop with a delay (the paper's figure of root loci)."""

from __future__ import annotations

from pathlib import Path

from ..compare import compare, describe
from ..paper import paper

THETA_REF = -0.01
PADE_ORDER = 2


def run(ctx) -> dict:
    """The critical gains at 1 and 10 m, the plant linearized from the FMU (Model Exchange)."""
    from ... import analysis as st
    from ...analysis import default_fmu

    p = paper("root_locus")
    fmu = default_fmu("z")
    drag, T, d = p["drag_per_mass"], p["period"], p["delay"]
    discrete, continuous = [], []
    for z in (1.0, 10.0):
        plant = st.plant_at(z, THETA_REF * z, drag, 0.0, "z", fmu)
        discrete.append(st.critical_gain_discrete(z, T, vz=THETA_REF * z, drag=drag, plant=plant))
        continuous.append(st.continuous_gains(z, d, PADE_ORDER, drag=drag, theta_ref=THETA_REF, plant=plant))
    return {"discrete": discrete, "continuous": continuous}


def numbers(data) -> dict:
    p = paper("root_locus")
    discrete, continuous = data["discrete"], data["continuous"]
    T, d = p["period"], p["delay"]
    rows = [
        compare(
            f"ZOH critical gain at z = {r.z:g} m (paper's law 2 z / T)",
            r.critical_gain,
            2 * r.z / r.period,
            "m/s",
            what="analytic",
        )
        for r in discrete
    ]
    rows.append(
        compare(
            "continuous loop, onset of oscillation at z = 10 m",
            continuous[1].onset_gain,
            p["continuous_onset_gain_z10"],
            "m/s",
        )
    )
    rows.append(compare("continuous loop, instability at z = 10 m", continuous[1].instability_gain, None, "m/s"))
    return {
        "title": f"Root loci: ZOH loop (T = {T:g} s) and continuous loop with a {d:g} s delay (Pade 2)",
        "section": p["section"],
        "comparisons": rows,
        "failed": [],
        "fits": {},
        "settings": {
            "period": T,
            "delay": d,
            "pade_order": PADE_ORDER,
            "drag_per_mass": p["drag_per_mass"],
            "theta_ref": THETA_REF,
        },
        "notes": "Plant linearized from the FMU (Model Exchange).",
        "_data": data,
    }


def prose(rec) -> list[str]:
    return [describe(r, close=0.01) for r in rec["comparisons"]]


def figure(out, name, d, title) -> list[str]:
    from ...analysis import write_root_locus_plots

    return [Path(f).name for f in write_root_locus_plots(str(out), "z", d["discrete"], d["continuous"])]
