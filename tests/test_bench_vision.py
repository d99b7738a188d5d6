"""``pyco bench vision`` reports speed as a ratio against bare OpenCV on the same frames, measured in one run."""

from __future__ import annotations

import math

from pyco.vision.bench import flow_vs_opencv


def test_the_flow_is_timed_against_bare_opencv_on_the_same_frames():
    r = flow_vs_opencv((160, 120), frames=10, repeats=1)
    assert r["frames"] == 10
    assert r["pyco_s_per_frame"] > 0 and r["opencv_s_per_frame"] > 0
    assert math.isclose(r["ratio"], r["pyco_s_per_frame"] / r["opencv_s_per_frame"])


def test_the_printed_speed_has_no_absolute_target():
    import inspect

    from pyco.cli import bench

    source = inspect.getsource(bench.cmd_bench_vision)
    assert "frames/s" in source and "target >=" not in source
