"""Detection height versus gain in gusts with propeller efficiency (the paper's figure of gusts): the
paper's setup (b = c = 0.5), pyco's variant (b = c = 0.05), and the paper's claim of a slightly
higher uncertainty than in constant wind (the residual spread about the fit, against the P sweep's)."""

from __future__ import annotations

import numpy as np

from ..compare import compare
from ..context import PAPER
from ..hypotheses import residual_spread
from ..paper import paper
from . import detection, detection_p
from .setups import VARIANTS, variant_rows

NAME = "detection_gusts"
PATH = PAPER / "detection_gusts.toml"
#: pyco's variant beside the paper's setup: (name, scenario, reason)
VARIANT = (
    "b = c = 0.05",
    VARIANTS / "detection_gusts_b005.toml",
    "with the paper's b = c = 0.5 the propeller efficiency vanishes once the air speed exceeds about "
    "2 m/s, which the 4 m/s gust alone exceeds",
)


def _title() -> str:
    p = paper(NAME)
    return (
        f"Detection height versus gain in gusts (W = {p['gust_amplitude']:g}, "
        f"a = {p['gust_frequency']:g}) with propeller efficiency"
    )


def run(ctx) -> dict:
    """The paper's setup (its runs lose their thrust: no offsets rerun), the variant, the P sweep."""
    data = detection.run(ctx, NAME, PATH, VARIANT, explain=False)
    data["p_rows"] = detection.sweep(ctx, detection_p.NAME, detection_p.PATH)["rows"]
    return data


def numbers(data) -> dict:
    rec = detection.numbers(data, _title())
    rows = data["rows"]
    stops: dict = {}
    for r in rows:
        stops[r["stop_reason"]] = stops.get(r["stop_reason"], 0) + 1
    ends = [r["end_time"] for r in rows if r.get("detection_height") is None and r.get("end_time") is not None]
    gust = residual_spread(data["variant"]["rows"], "detection_gain", "detection_height")
    const = residual_spread(data["p_rows"], "detection_gain", "detection_height")
    g, c = gust["fit"]["residual_std"], const["fit"]["residual_std"]
    rows_out = [
        compare(
            "residual spread about the fit, gusts against constant wind", g, c, "m", what="P controller", claim="larger"
        )
    ]
    top = max(gust["per"]) if gust["per"] else None
    if top is not None and top in const["per"]:
        rows_out.append(
            compare(
                f"K = {top:g}: residual spread, gusts against constant wind",
                gust["per"][top],
                const["per"][top],
                "m",
                what="P controller",
                claim="larger",
            )
        )
    rec["comparisons"] += variant_rows(rows_out, VARIANT[0], VARIANT[2])
    rec["_gusts"] = {
        "stops": stops,
        "longest": max(ends) if ends else None,
        "gust": gust,
        "constant": const,
        "slope": paper(NAME)["efficiency_slope"],
    }
    return rec


def prose(rec) -> list[str]:
    p = paper(NAME)
    d = rec["_gusts"]
    stops = ", ".join(f"{n} {k}" for k, n in sorted(d["stops"].items()))
    out = detection.prose(rec)
    out.append(
        f"The paper's setup: with b = c = {d['slope']:g} the efficiency max(u - b v_air u - c v_air, 0) vanishes "
        f"once the air speed reaches about 1/b = {1 / d['slope']:g} m/s, which the {p['gust_amplitude']:g} m/s "
        f"gust exceeds; its runs end: {stops}"
        + (f" (those that do not detect within {d['longest']:.1f} s at the latest)." if d["longest"] else ".")
    )
    g, c = d["gust"], d["constant"]
    if g["fit"]["residual_std"] is not None and c["fit"]["residual_std"] is not None:
        per = ", ".join(
            f"K = {k:g}: {v:.3f} against {c['per'].get(k, np.nan):.3f} m" for k, v in g["per"].items() if v is not None
        )
        out.append(
            f"The uncertainty: the residual spread about the fit is {g['fit']['residual_std']:.3f} m in the gusts "
            f"(variant b = c = 0.05, {g['fit']['n']} runs) against {c['fit']['residual_std']:.3f} m in constant wind "
            f"(the paper's P setup, {c['fit']['n']} runs), {g['fit']['residual_std'] / c['fit']['residual_std']:.2f} "
            f"times; per gain {per} (the paper: slightly higher, especially for larger gains)."
        )
    return out


figure = detection.figure
