"""Detection height versus gain with a P controller in winds (the paper's figure of detected heights, left)."""

from __future__ import annotations

from ..context import PAPER
from . import detection

NAME = "detection_p"
PATH = PAPER / "detection_p.toml"
TITLE = "Detection height versus gain, P controller, winds -3 ... 3 m/s"


def run(ctx) -> dict:
    return detection.run(ctx, NAME, PATH)


def numbers(data) -> dict:
    return detection.numbers(data, TITLE)


prose = detection.prose
figure = detection.figure
