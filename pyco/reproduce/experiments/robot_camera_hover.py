"""The robot's hover with the camera in the loop (15 Hz), in simulation."""

from __future__ import annotations

from . import robot

NAME = "robot_camera_hover"


def run(ctx) -> dict:
    return robot.hover_run(ctx, NAME, [2.0, 3.0, 4.0, 5.0], [2.0, 3.0, 4.0])


def numbers(data) -> dict:
    return robot.hover_numbers(data, "robot.indoor_hover", "Robot hover with the camera in the loop (15 Hz)")


prose = robot.hover_prose
figure = robot.figure
