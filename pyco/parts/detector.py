"""``[detector]``: the oscillation detector on the monitored loop."""

from __future__ import annotations

from ..components.detector import OscillationDetector
from ..components.fmu_part import FmuAdapter
from ..components.options import Detector
from ..events import DETECTION
from ..panels import HLine, Panel
from .board import Board
from .declare import Codes, FmuSlot, PartSpec, Summary, SummaryField


def wire(b: Board) -> None:
    de = b.scn.detector
    gain = b.scn.controller.gain if b.axis == "z" else b.scn.horizontal.gain
    b.add(
        OscillationDetector(
            "detector",
            b.period,
            cov_threshold=de.cov_threshold,
            theta_threshold=de.theta_threshold,
            stop=de.stop,
            gain=gain,
        )
    )
    b.connect("detector.cov", "cov.cov")
    b.connect("detector.theta", b.loop_measurement, b.delay)
    b.connect("detector.z", "plant.z")
    if b.scn.has("adaptive"):
        b.connect("detector.gain", "adaptive.gain")
    b.main["detected"] = "detector.detected"
    b.settings.update({"cov_threshold": de.cov_threshold, "theta_threshold": de.theta_threshold})


def _summary(result, s: dict) -> dict:
    """The first detection: its time, the true height and the gain there."""
    det = result.event_times(DETECTION)
    if not det:
        return {}
    t, _component, _kind, d = det[0]
    return {"detection_time": t, "detection_height": d.get("height"), "detection_gain": d.get("gain")}


def _lines(s: dict) -> list[str]:
    if "detection_time" not in s:
        return []
    return [
        f"oscillation detected at t = {s['detection_time']:.3f} s, "
        f"z = {s['detection_height']:.3f} m, gain = {s['detection_gain']:.3f}"
    ]


class DetectorFmu(FmuAdapter):
    """A user's detector FMU: its output ``detected`` rising above 0.5 is the detection event
    (height, gain, cov, theta: the inputs at that sample) and, with ``stop``, the stop ``detector``."""

    def reset(self) -> None:
        self.detected = False

    def after_step(self, part, t, u, y, extra) -> None:
        if not self.detected and y["detected"] > 0.5:
            self.detected = True
            part.events.append(
                (t, DETECTION, {"height": u["z"], "gain": u["gain"], "cov": u["cov"], "theta": u["theta"]})
            )
            if self.replaced.stop:
                part.stop_request = "detector"


def _title(result, s: dict) -> str:
    if s.get("detection_height") is None:
        return ""
    from .horizontal import horizontal_loop

    k = "K_x" if horizontal_loop(result) else "K"
    return f"detection at z = {s['detection_height']:.2f} m, {k} = {s['detection_gain']:.1f}"


#: the detector's flag (also read by a supervisor: ``supervisor.detected``)
DETECTED = Codes(
    "detected",
    {0: "no oscillation detected", 1: "oscillation detected (covariance and theta above their thresholds)"},
)

#: added to the covariance's panel: the detector's threshold
PANELS = (
    Panel(
        "cov",
        "",
        (),
        hlines=(
            HLine(
                lambda r: r.settings.get("cov_threshold"),
                lambda r: f"detector threshold {r.settings['cov_threshold']:g}",
                {"color": "r", "lw": 0.7, "ls": "-."},
            ),
        ),
    ),
)


PART = PartSpec(
    name="detector",
    table=Detector,
    order=60,
    wire=wire,
    needs=("covariance",),
    events=(DETECTION,),
    summary=(
        Summary(
            _summary,
            (
                SummaryField("detection_time", "time of the first detection", unit_of="time"),
                SummaryField("detection_height", "true height z at the first detection", unit_of="z"),
                SummaryField("detection_gain", "gain of the monitored loop at the first detection", unit_of="gain"),
            ),
            rank=20,
            lines=_lines,
            title=_title,
        ),
    ),
    codes=(DETECTED,),
    panels=PANELS,
    fmu_slots=(FmuSlot("detector", adapter=DetectorFmu),),
)
