"""``[detector]``: the oscillation detector on the monitored loop."""

from __future__ import annotations

from ...components.detector import OscillationDetector
from .board import Board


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
