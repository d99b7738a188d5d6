"""Detection height versus gain in gusts with propeller efficiency (the paper's figure of gusts)."""

from __future__ import annotations

from ..context import PAPER
from ..paper import paper
from . import detection

NAME = "detection_gusts"
PATH = PAPER / "detection_gusts.toml"
#: the gain of the run with the paper's literal efficiency b = c = 0.5
LITERAL_GAIN = 30.0


def _title() -> str:
    p = paper(NAME)
    return (
        f"Detection height versus gain in gusts (W = {p['gust_amplitude']:g}, "
        f"a = {p['gust_frequency']:g}) with propeller efficiency"
    )


def run(ctx) -> dict:
    """The sweep, and one run with the paper's literal b = c = 0.5: how far does the vehicle get?"""
    from ... import scenario as sc

    p = paper(NAME)
    data = detection.run(ctx, NAME, PATH)
    ov = [
        f"plant.parameters.efficiency_slope={p['efficiency_slope']}",
        f"plant.parameters.efficiency_offset={p['efficiency_offset']}",
        f"controller.gain={LITERAL_GAIN}",
    ]
    data["literal"] = sc.run(sc.load(PATH, ov)).summary()
    return data


def numbers(data) -> dict:
    p = paper(NAME)
    rec = detection.numbers(data, _title())
    s = data["literal"]
    rec["failed"].append(
        {
            "values": {
                "gain": LITERAL_GAIN,
                "efficiency_slope": p["efficiency_slope"],
                "efficiency_offset": p["efficiency_offset"],
            },
            "stop_reason": s["stop_reason"],
            "end_time": s["end_time"],
            "final_height": s.get("final_height"),
            "why": "the paper's b = c = 0.5",
        }
    )
    rec["_literal"] = s
    return rec


def prose(rec) -> list[str]:
    p = paper(NAME)
    s = rec["_literal"]
    scn = rec["settings"]["plant"]["parameters"]
    return detection.prose(rec) + [
        f"With the paper's b = c = {p['efficiency_slope']:g} the efficiency max(u - b v_air u - c v_air, 0) "
        f"vanishes once the air speed reaches about 1/b = {1 / p['efficiency_slope']:g} m/s, which the "
        f"{p['gust_amplitude']:g} m/s gust exceeds: the K = {LITERAL_GAIN:g} run ends with '{s['stop_reason']}' after "
        f"{s['end_time']:.2f} s. The sweep uses b = {scn.get('efficiency_slope')}, c = "
        f"{scn.get('efficiency_offset')} instead."
    ]


figure = detection.figure
