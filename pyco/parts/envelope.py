"""``[envelope]``: the envelope of the experiment; a run that leaves it stops as ``runaway``.

Always wired (its defaults when the table is absent) unless ``enabled = false``.  The
component reads the plant's ``z, vz`` and, with an adaptive gain, the gain the loop
uses; it has no outputs, so it changes nothing in a run that stays inside.
"""

from __future__ import annotations

from ..components.envelope import CAUSES, Envelope, runaway_details
from ..components.fmu_part import FmuAdapter
from ..components.options import Envelope as EnvelopeTable
from ..events import RUNAWAY
from .board import Board
from .declare import FmuSlot, PartSpec, Summary, SummaryField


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


class EnvelopeFmu(FmuAdapter):
    """A user's envelope FMU (it has no outputs the loop reads): its extra output ``runaway``
    rising above 0.5 is the event ``runaway`` and the stop ``runaway``; the cause is its output
    ``cause`` (1 + the position in :data:`pyco.components.envelope.CAUSES`), the start height
    and limit its ``z_start`` and ``height_limit``, the message and the state pyco's (the
    table's limits, the inputs at that sample; for the cause ``gain`` the first sample of the
    gain at or below ``gain_floor``, as the inputs show it).  ``cause``, ``z_start`` and
    ``height_limit`` may be mapped to "": pyco then takes the first z and the table's limit,
    and a cause it cannot name is ``unknown``."""

    extra_outputs = ("runaway", "cause", "z_start", "height_limit")
    optional_extras = ("cause", "z_start", "height_limit")

    def reset(self) -> None:
        self.stopped, self.low_since = False, None
        self.z0: float | None = None

    def after_step(self, part, t, u, y, extra) -> None:
        e, z, gain = self.replaced, u["z"], u.get("gain")
        if self.stopped:
            return
        if self.z0 is None:
            self.z0 = z
        if gain is not None and gain > e.gain_floor:
            self.low_since = None
        elif gain is not None and self.low_since is None:
            self.low_since = t
        if (extra["runaway"] or 0.0) <= 0.5:
            return
        self.stopped = True
        code = int(round(extra["cause"])) if extra["cause"] is not None else 0
        cause = CAUSES[code - 1] if 1 <= code <= len(CAUSES) else "unknown"
        z_start: float = z if self.z0 is None else self.z0
        z_start = z_start if extra["z_start"] is None else extra["z_start"]
        limit = e.height_factor * max(z_start, 0.0) + e.height_margin
        limit = limit if extra["height_limit"] is None else extra["height_limit"]
        details = runaway_details(e, cause, t, z, u["vz"], gain, z_start, limit, self.low_since)
        part.events.append((t, RUNAWAY, details))
        part.stop_request = RUNAWAY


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
    fmu_slots=(FmuSlot("envelope", adapter=EnvelopeFmu),),
)
