"""``[envelope]``: the envelope of the experiment; a run that leaves it stops as ``runaway``.

Always wired (its defaults when the table is absent) unless ``enabled = false``.  The
component reads the plant's ``z, vz`` and, with an adaptive gain, the gain the loop
uses; it has no outputs, so it changes nothing in a run that stays inside.
"""

from __future__ import annotations

from ..components.envelope import Envelope
from ..components.options import Envelope as EnvelopeTable
from ..events import RUNAWAY
from .board import Board
from .declare import PartSpec, Summary, SummaryField


def wire(b: Board) -> None:
    en = b.scn.envelope
    if not en.enabled:
        return
    watch_gain = b.scn.has("adaptive")
    b.add(
        Envelope(
            "envelope",
            b.period,
            height_factor=en.height_factor,
            height_margin=en.height_margin,
            gain_floor=en.gain_floor,
            gain_time=en.gain_time,
            drift_speed=en.drift_speed,
            watch_gain=watch_gain,
        )
    )
    b.connect("envelope.z", "plant.z")
    b.connect("envelope.vz", "plant.vz")
    if watch_gain:
        b.connect("envelope.gain", "adaptive.gain")


def _summary(result, s: dict) -> dict:
    """The sample that left the envelope: its time, cause, message and state."""
    away = result.event_times(RUNAWAY)
    return {"runaway": {"time": away[0][0], **away[0][3]}} if away else {}


def _lines(s: dict) -> list[str]:
    return [f"runaway: {s['runaway']['message']}"] if "runaway" in s else []


PART = PartSpec(
    name="envelope",
    table=EnvelopeTable,
    order=90,
    wire=wire,
    always=True,
    events=(RUNAWAY,),
    summary=(
        Summary(
            _summary,
            (
                SummaryField(
                    "runaway",
                    "the sample that left the envelope: time, cause, message, height, vz, gain, z_start, height_limit",
                    kind="message",
                    stop_reason="runaway",
                ),
            ),
            rank=60,
            lines=_lines,
        ),
    ),
)
