"""Thrust of a perfect constant-divergence landing versus height (the paper's figure of perfect landings)."""

from __future__ import annotations

import numpy as np

from ...fitting import linear_fit
from ...plots import figure_rows
from ..compare import compare, describe
from ..figures import save
from ..paper import paper

#: not stated in the paper for this figure (the reading depends on it)
C2 = 0.1
CASES = {
    "vacuum": {"rho": 0.0},
    "still air": {},
    "wind -1 m/s": {"wind_mean": -1.0},
    "wind +1 m/s": {"wind_mean": 1.0},
}


def _thrusts(me, zs, p, c2) -> np.ndarray:
    """Newton on der(vz)(thrust) = c^4 z at v_z = -c^2 z, at each height."""
    thrusts, thrust = [], p["m"] * p["g"]
    for z in zs:
        target = c2 * c2 * z
        for _ in range(30):
            f0 = me.derivatives([z, -c2 * z], {"thrust": thrust})[1] - target
            f1 = me.derivatives([z, -c2 * z], {"thrust": thrust + 1e-6})[1] - target
            step = f0 / ((f1 - f0) / 1e-6)
            thrust -= step
            if abs(step) < 1e-12:
                break
        thrusts.append(thrust)
    return np.array(thrusts)


def run(ctx) -> dict:
    """The thrusts, solved from the plant FMU's own right-hand side (Model Exchange)."""
    from ...analysis import ModelExchange, default_fmu

    p = paper("perfect_landing_thrust")
    zs = np.linspace(0.0, 10.0, 201)
    curves = {}
    for label, par in CASES.items():
        me = ModelExchange(default_fmu("z"), par)
        try:
            curves[label] = _thrusts(me, zs, p, C2)
        finally:
            me.close()
    return {"zs": zs, "curves": curves}


def numbers(data) -> dict:
    p = paper("perfect_landing_thrust")
    zs, curves, c2 = data["zs"], data["curves"], C2
    target = curves["wind -1 m/s"][0]
    still = curves["still air"]
    k = int(np.argmax(still >= target))
    reading = float(np.interp(target, still[max(k - 1, 0) : k + 1], zs[max(k - 1, 0) : k + 1])) if k else None
    fit = linear_fit(zs, curves["vacuum"])
    m = p["m"]
    rows = [
        compare(
            "still-air height with the thrust of a -1 m/s wind at 0 m",
            reading,
            p["still_air_height_equivalent_to_wind_minus_1_at_0m"],
            "m",
        ),
        compare("vacuum: slope of thrust against height (analytic m c^4)", fit["a"], m * c2**2, "N/m", what="analytic"),
        compare("vacuum: thrust at 0 m (analytic m g)", fit["b"], m * p["g"], "N", what="analytic"),
    ]
    plus_row, plus_one = _plus_one(zs, curves)
    rows.append(plus_row)
    return {
        "title": "Thrust versus height in a perfect constant-divergence landing",
        "section": p["section"],
        "comparisons": rows,
        "failed": [],
        "fits": {"vacuum thrust = a z + b": fit},
        "settings": {"c2": c2, **{k: p[k] for k in ("m", "rho", "C_D", "A")}},
        "notes": "The paper does not state c^2 for this figure; we use 0.1 (the reading depends on it). "
        "The thrusts are solved from the plant FMU's right-hand side (Model Exchange). The paper states two "
        f"drags: this figure's rho = {p['rho']:g}, C_D = {p['C_D']:g}, A = {p['A']:g} (1/2 rho C_D A = "
        f"{0.5 * p['rho'] * p['C_D'] * p['A']:.4f}), used here, and its section 'Simulation''s 1/2 rho C_D A = 0.5 "
        "for all its simulations, used by the simulation experiments (fixed_gain_landing, the detection "
        "sweeps, the hover and the edge landing; the old drag is their variant where it was used before).",
        "_plus_one": plus_one,
        "_data": {"zs": zs, "curves": curves, "target": target, "reading": reading, "c2": c2},
    }


def _plus_one(zs, curves) -> tuple[dict, dict]:
    """The paper: "the curve for a wind of 1 m/s does not even match that in a wind-still environment":
    the share of the +1 m/s curve's heights whose thrust no still-air height of the figure's range gives."""
    plus, still = curves["wind +1 m/s"], curves["still air"]
    outside = (plus < still.min()) | (plus > still.max())
    row = compare(
        "+1 m/s wind: share of heights 0 - 10 m whose thrust no still-air height gives",
        float(np.mean(outside)),
        None,
        "1",
    )
    info = {
        "still": (float(still.min()), float(still.max())),
        "plus": (float(plus.min()), float(plus.max())),
        "zmax": float(zs[-1]),
        "share": row["ours"],
    }
    return row, info


def prose(rec) -> list[str]:
    out = [describe(r) for r in rec["comparisons"][:-1]]
    r = rec["_plus_one"]
    (s0, s1), (p0, p1) = r["still"], r["plus"]
    out.append(
        f"The +1 m/s curve (the paper: it 'does not even match' the still-air one) spans {p0:.2f} - {p1:.2f} N "
        f"over 0 - {r['zmax']:g} m, the still-air curve {s0:.2f} - {s1:.2f} N: at {r['share']:.0%} of the heights "
        "no still-air height within the figure gives the +1 m/s thrust."
    )
    return out


def figure(out, name, d, title) -> list[str]:
    fig, axes = figure_rows(1, height=4.0)
    ax = axes[0]
    for (label, th), st in zip(d["curves"].items(), ("r-", "k:", "b--", "g-."), strict=False):
        ax.plot(d["zs"], th, st, label=label)
    ax.axhline(d["target"], color="0.4", lw=0.8, label="thrust with a -1 m/s wind at 0 m")
    if d["reading"] is not None:
        ax.axvline(d["reading"], color="0.4", lw=0.8, ls="--", label=f"still-air height {d['reading']:.2f} m")
    ax.set_xlabel("height z [m]")
    ax.set_ylabel("thrust u_z' [N]")
    ax.set_title(f"{title}, c^2 = {d['c2']:g} 1/s", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    return save(fig, out, name)
