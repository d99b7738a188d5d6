"""Camera and optical-flow vision: theta_z = v_z/z and theta_x = v_x/z from images.

A synthetic downward pinhole camera over a textured flat ground
(:mod:`~pyco.vision.texture`, :mod:`~pyco.vision.camera`), the paper's
corner / Lucas-Kanade / flow-field pipeline (:mod:`~pyco.vision.flow`) and
the co-simulation component :class:`~pyco.vision.component.CameraObserver`.
"""

from .camera import Camera, Renderer, render
from .flow import FlowEstimate, FlowOptions, detect_corners, estimate_flow, fit_flow_field, track
from .texture import GroundTexture, Layer, load_texture, procedural_texture

__all__ = [
    "Camera",
    "Renderer",
    "render",
    "FlowEstimate",
    "FlowOptions",
    "detect_corners",
    "estimate_flow",
    "fit_flow_field",
    "track",
    "GroundTexture",
    "Layer",
    "load_texture",
    "procedural_texture",
    "CameraObserver",
]


def __getattr__(name):  # lazy: the component pulls in pyco.components
    if name == "CameraObserver":
        from .component import CameraObserver

        return CameraObserver
    raise AttributeError(f"module 'pyco.vision' has no attribute {name!r}")
