"""``[observer]``: the ideal observer or the camera, the optional jump rejection and low-pass filter."""

from __future__ import annotations

from ..components.filters import JumpLimiter, LowPassFilter
from ..components.observer import IdealObserver
from ..components.options import Observer
from ..components.sources import Clock, Constant
from ..errors import ScenarioError
from ..panels import Line, Panel
from .board import NOISE_STREAM, PIXEL_STREAM, TEXTURE_STREAM, Board, stream_seed
from .declare import VALID, FmuSlot, PartSpec, never_valid


def wire(b: Board) -> None:
    ob = b.scn.observer
    seed = b.scn.seed
    if ob.kind == "ideal":
        b.add(
            IdealObserver(
                "observer", ob.period, noise_std=ob.noise_std, seed=stream_seed(seed, NOISE_STREAM), planar=b.planar
            )
        )
        b.connect("observer.z", "plant.z")
        b.connect("observer.vz", "plant.vz")
        if b.planar:
            b.connect("observer.vx", "plant.vx")
        b.provide("stamp", "observer.stamp")
    else:
        from ..vision.component import CameraObserver

        try:
            cam = CameraObserver(
                "observer",
                ob.period,
                resolution=tuple(ob.resolution),
                fov_deg=ob.fov_deg,
                max_corners=ob.max_corners,
                min_corners=ob.min_corners,
                pixel_noise_std=ob.pixel_noise_std,
                exposure=ob.exposure,
                texture=ob.texture,
                texture_extent=ob.texture_extent,
                texture_seed=stream_seed(seed, TEXTURE_STREAM),
                seed=stream_seed(seed, PIXEL_STREAM),
            )
        except ValueError as exc:
            raise ScenarioError(f"{b.where('observer')}: {exc}") from None
        b.add(cam)
        b.connect("observer.z", "plant.z")
        b.connect("observer.vz", "plant.vz")
        if "x" in b.plant.outputs:
            b.connect("observer.x", "plant.x")
            b.connect("observer.vx", "plant.vx")
        else:  # a vertical plant: the camera stays above x = 0
            b.add(Constant("ground", ob.period, {"x": 0.0, "vx": 0.0}, units={"x": "m", "vx": "m/s"}))
            b.connect("observer.x", "ground.x")
            b.connect("observer.vx", "ground.vx")
        # the camera does not stamp its frames: a clock at the frame rate does
        b.add(Clock("frame_clock", ob.period))
        b.provide("stamp", "frame_clock.stamp")
        b.main.update(
            {
                "tracked": "observer.tracked",
                "inlier_ratio": "observer.inlier_ratio",
                "flow_residual": "observer.residual",
                "flow_valid": "observer.valid",
            }
        )
    _wire_measurement(b)


def _wire_measurement(b: Board) -> None:
    """The loops' measurements: the observer's theta, or the low-pass filter's output."""
    ob = b.scn.observer
    measurement = "observer.theta_z"
    if ob.jump_max is not None:  # the safeguard acts on the raw measurement, before the low-pass
        b.add(JumpLimiter("jump", ob.period, jump_max=ob.jump_max, jump_step=ob.jump_step, unit="1/s"))
        b.connect("jump.x", measurement)
        measurement = "jump.y"
        b.main["theta_rejected"] = "jump.rejected"
    if ob.filter_tau > 0:
        b.add(LowPassFilter("filter", ob.period, tau=ob.filter_tau, unit="1/s"))
        b.connect("filter.x", measurement)
        measurement = "filter.y"
    b.provide("measurement", measurement)
    b.provide("measurement_x", "observer.theta_x")


def _ideal_only(b: Board) -> None:
    """``[observer] fmu`` replaces the ideal observer (the camera's images and flow are no FMU)."""
    if b.scn.observer.kind != "ideal":
        raise ScenarioError(
            f'{b.where("observer", "fmu")}: replaces the ideal observer, expected kind = "ideal" '
            f'(got "{b.scn.observer.kind}"; the camera observer is pyco\'s own)'
        )


#: the camera's tracked corners
PANELS = (Panel("tracked", "tracked corners", (Line("tracked", "tracked", {"lw": 1.0}),), order=90, unit_of=""),)


PART = PartSpec(
    name="observer",
    table=Observer,
    order=10,
    wire=wire,
    required=True,
    warnings=(
        never_valid(
            "flow_valid",
            "no camera frame gave a valid flow estimate: the controller never received a measurement",
        ),
    ),
    codes=(VALID,),
    panels=PANELS,
    fmu_slots=(
        FmuSlot("observer", check=_ideal_only),
        FmuSlot("jump", prefix="jump_"),
        FmuSlot("filter", prefix="filter_"),
    ),
)
