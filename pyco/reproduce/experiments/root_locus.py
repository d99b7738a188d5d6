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
    frames = int(round(d / T))
    discrete, delayed, continuous = [], [], []
    for z in (1.0, 10.0):
        plant = st.plant_at(z, THETA_REF * z, drag, 0.0, "z", fmu)
        discrete.append(st.critical_gain_discrete(z, T, vz=THETA_REF * z, drag=drag, plant=plant))
        delayed.append(st.critical_gain_discrete(z, T, vz=THETA_REF * z, drag=drag, delay_samples=frames, plant=plant))
        continuous.append(st.continuous_gains(z, d, PADE_ORDER, drag=drag, theta_ref=THETA_REF, plant=plant))
    return {"discrete": discrete, "delayed": delayed, "frames": frames, "continuous": continuous}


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
    rows += [
        compare(
            f"sampled loop with the {data['frames']}-sample delay (the runs' loop), critical gain at z = {r.z:g} m",
            r.critical_gain,
            None,
            "m/s",
        )
        for r in data["delayed"]
    ]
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
    """The paper's two root loci (the ZOH loop without delay, the continuous loop with a Pade delay) and,
    beside them, the root locus of the loop the runs fly: sampled at T with the delay in whole samples."""
    from ...analysis import plot_root_locus, write_root_locus_plots
    from ...analysis.rootlocus import discrete_root_loci
    from ...plots import save_figure

    files = [Path(f).name for f in write_root_locus_plots(str(out), "z", d["discrete"], d["continuous"])]
    for T, loci in discrete_root_loci(d["delayed"]).items():
        fig = plot_root_locus(
            loci,
            title=f"the runs' loop (z): T = {T * 1000:.0f} ms, {d['frames']}-sample delay "
            f"({d['frames'] * T * 1000:.0f} ms)",
        )
        path = Path(out) / f"root_locus_discrete_delayed_z_{d['frames']}samples.png"
        save_figure(fig, path)
        files.append(path.name)
    return files
