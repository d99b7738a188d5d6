"""The camera observer: a co-simulation component that sees the ground.

At every frame instant the master hands the true plant state; the component
renders what the downward camera sees (:mod:`pyco.vision.camera`) and
estimates ``theta_z = v_z/z`` and ``theta_x = v_x/z`` from this frame and the
previous one (:mod:`pyco.vision.flow`), as in the paper's real-world
experiments (at most 40 Shi-Tomasi corners, pyramidal Lucas-Kanade, the
spatial gradient of the flow field of a flat surface).  The processing
delay is not modelled here: the master releases the outputs ``delay``
seconds after the frame through a delayed connection, and a low-pass filter,
if wanted, is a separate component.
"""

from __future__ import annotations

import functools
import math
from dataclasses import fields

import numpy as np

from ..components.base import Component
from ..components.options import Observer as _Table
from .camera import LOD_BIAS, Camera, Renderer
from .flow import FlowOptions, estimate_flow
from .texture import GroundTexture, load_texture, procedural_texture

#: below this height (m) the camera renders nothing and gives no estimate
MIN_HEIGHT = 1.0e-3
#: default ground width (m) of an image-file texture
TEXTURE_EXTENT = _Table.default("texture_extent")

_FLOW_KEYS = tuple(f.name for f in fields(FlowOptions) if f.name not in ("max_corners", "min_corners"))


@functools.lru_cache(maxsize=8)
def _procedural(seed: int) -> GroundTexture:
    return procedural_texture(seed)


class CameraObserver(Component):
    """Downward camera + optical-flow estimate of ``theta_z`` and ``theta_x``.

    Inputs ``(x, z, vx, vz)``: the true plant state at the frame instant
    (m, m, m/s, m/s; ``z`` the height, up positive).  The velocities only
    shape the motion blur over the exposure window ending at the frame
    instant.  Outputs:

    ``theta_z``, ``theta_x`` (1/s)
        ``v_z/z`` and ``v_x/z`` estimated from the last two frames; when a
        frame gives no estimate (the first frame, too few corners, no
        ground in view) the previous values are held (0 initially).
    ``tracked``
        Corners tracked (Lucas-Kanade and forward-backward check passed).
    ``inlier_ratio``
        Inliers of the flow-field fit / tracked corners (0 without estimate).
    ``residual``
        RMS residual of the fit in pixels (0 without estimate).
    ``valid``
        1 when this frame gave an estimate, else 0.

    Corners are detected afresh in every frame (as in the paper's pipeline)
    unless ``redetect_below`` is set: then the inliers are tracked on into
    the next frame and new corners are detected only when fewer than
    ``redetect_below`` remain (cheaper, but the corners crowd to the image
    centre during a climb).

    Parameters
    ----------
    name, period, offset : see :class:`~pyco.components.base.Component`
        ``period`` is the frame interval (1/frame rate).
    resolution : (int, int)
        Image width and height in pixels (default (160, 120)).
    fov_deg : float
        Horizontal field of view in degrees, in (0, 180) (default 60).
    max_corners, min_corners : int
        At most this many corners (default 40, the paper's); fewer inliers
        than ``min_corners`` give no estimate (defaults: the ``[observer]`` table's).
    pixel_noise_std : float
        Gaussian pixel noise, grey levels (default 0).
    exposure : float
        Exposure time in s, the motion-blur window (default 0).
    texture : str or os.PathLike, optional
        Image file tiled over the ground instead of the procedural texture.
    texture_extent : float
        Ground width of that image in metres (default 10).
    texture_seed : int
        Seed of the procedural texture (default 0).
    seed : int
        Seed of the pixel noise (``numpy.random.default_rng``; default 0).
    redetect_below : int, optional
        Track corners on and re-detect only below this many (default: detect
        in every frame).
    lod_bias : float
        Mip level-of-detail bias of the renderer (default 1).
    prime : bool
        At the very first frame, also render the frame of one period earlier
        from the state extrapolated back at constant velocity, so that the
        first frame already gives an estimate -- as if the camera had been
        running before the simulation started (default True).  Without it the
        first estimate comes one frame late and theta reads 0 until then.
    **flow_options
        Any other field of :class:`~pyco.vision.flow.FlowOptions`
        (``win_size``, ``max_level``, ``fb_max``, ``quality_level``,
        ``min_distance``, ``block_size``, ``outlier_k``, ``dither``, ...).

    Raises
    ------
    ValueError
        For an invalid option (the message names it) or a missing texture file
        (the message names the path).
    TypeError
        For an unknown option.
    """

    inputs = ("x", "z", "vx", "vz")
    outputs = ("theta_z", "theta_x", "tracked", "inlier_ratio", "residual", "valid")
    units = {"theta_z": "1/s", "theta_x": "1/s", "tracked": "1", "inlier_ratio": "1", "residual": "1", "valid": "1"}

    def __init__(
        self,
        name,
        period,
        offset=0.0,
        *,
        resolution=tuple(_Table.default("resolution")),
        fov_deg=_Table.default("fov_deg"),
        max_corners=_Table.default("max_corners"),
        min_corners=_Table.default("min_corners"),
        pixel_noise_std=_Table.default("pixel_noise_std"),
        exposure=_Table.default("exposure"),
        texture=None,
        texture_extent=_Table.default("texture_extent"),
        texture_seed=0,
        seed=0,
        redetect_below=None,
        lod_bias=LOD_BIAS,
        prime=True,
        **flow_options,
    ):
        super().__init__(name, period, offset)
        unknown = sorted(set(flow_options) - set(_FLOW_KEYS))
        if unknown:
            raise TypeError(
                f"{name}: unknown option(s) {', '.join(unknown)}; known flow options: {', '.join(_FLOW_KEYS)}"
            )
        try:
            if isinstance(resolution, list):
                resolution = tuple(resolution)
            self.camera = Camera(
                resolution=resolution, fov_deg=fov_deg, pixel_noise_std=pixel_noise_std, exposure=exposure
            )
            self.options = FlowOptions(max_corners=max_corners, min_corners=min_corners, **flow_options)
            if not (isinstance(lod_bias, (int, float)) and math.isfinite(lod_bias) and lod_bias >= 0):
                raise ValueError(f"lod_bias must be a non-negative number of octaves, got {lod_bias!r}")
            if redetect_below is not None and not (
                isinstance(redetect_below, int) and self.options.min_corners <= redetect_below
            ):
                raise ValueError(
                    f"redetect_below must be None or an integer >= min_corners "
                    f"({self.options.min_corners}), got {redetect_below!r}"
                )
            if not isinstance(texture_seed, (int, np.integer)) or isinstance(texture_seed, bool):
                raise ValueError(f"texture_seed must be an integer, got {texture_seed!r}")
            if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
                raise ValueError(f"seed must be an integer, got {seed!r}")
            if texture is None:
                tex = _procedural(int(texture_seed))
            else:
                tex = load_texture(texture, extent=texture_extent)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
        self.texture_path = texture
        self.seed = int(seed)
        self.redetect_below = redetect_below
        self.prime = bool(prime)
        self.renderer = Renderer(self.camera, tex, lod_bias=lod_bias)
        self.reset()

    def reset(self) -> None:
        super().reset()
        self._rng = np.random.default_rng(self.seed)
        self._prev_img: np.ndarray | None = None
        self._prev_t: float | None = None
        self._points: np.ndarray | None = None
        self._theta = (0.0, 0.0)
        #: the last frame rendered (uint8), for inspection
        self.last_image: np.ndarray | None = None

    def _none(self, tracked=0):
        return (self._theta[0], self._theta[1], float(tracked), 0.0, 0.0, 0.0)

    def step(self, t, u):
        x, z, vx, vz = (float(v) for v in u)
        if not (math.isfinite(x) and math.isfinite(z) and z > MIN_HEIGHT and math.isfinite(vx) and math.isfinite(vz)):
            self._prev_img = None  # no ground in view: the next frame starts afresh
            self._points = None
            return self._none()
        if self.prime and self._prev_t is None:
            zp = z - vz * self.period
            if zp > MIN_HEIGHT:
                self._prev_img = self.renderer.render(x - vx * self.period, zp, vx=vx, vz=vz, rng=self._rng)
                self._prev_t = t - self.period
        img = self.renderer.render(x, z, vx=vx, vz=vz, rng=self._rng)
        self.last_image = img
        prev, prev_t = self._prev_img, self._prev_t
        self._prev_img, self._prev_t = img, t
        if prev is None or not t > prev_t:
            self._points = None
            return self._none()
        est = estimate_flow(
            prev,
            img,
            t - prev_t,
            self.camera.focal_px,
            center=self.camera.center,
            options=self.options,
            points=self._points,
        )
        if self.redetect_below is not None and est.valid and len(est.points) >= self.redetect_below:
            self._points = est.points
        else:
            self._points = None
        if not est.valid:
            return self._none(est.tracked)
        self._theta = (est.theta_z, est.theta_x)
        return (est.theta_z, est.theta_x, float(est.tracked), est.inlier_ratio, est.residual, 1.0)
