"""Detection height versus gain with a P controller in winds (the paper's figure of detected heights, left)."""

from __future__ import annotations

from ..context import PAPER
from . import detection
from .setups import DRAG_REASON, VARIANTS

NAME = "detection_p"
PATH = PAPER / "detection_p.toml"
#: pyco's variant beside the paper's setup: (name, scenario, reason)
VARIANT = (
    "drag 0.0376",
    VARIANTS / "detection_p_drag0376.toml",
    DRAG_REASON,
)
TITLE = "Detection height versus gain, P controller, winds -3 ... 3 m/s"


def run(ctx) -> dict:
    return detection.run(ctx, NAME, PATH, VARIANT)


def numbers(data) -> dict:
    return detection.numbers(data, TITLE)


prose = detection.prose
figure = detection.figure
