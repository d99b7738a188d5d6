"""Downward-looking pinhole camera over a flat textured ground.

With level attitude the camera's optical axis points straight down and the
image of the ground plane is a scale and a translation of the ground texture.
Image axes: column ``u`` to the right along ground ``+X``, row ``v`` down the
image along ground ``-Y`` (camera frame x right, y down, z forward = down;
right-handed).  A ground point ``(X, Y)`` seen from ``(x, y)`` at height ``z``
lands at

    u = cx + f (X - x) / z,        v = cy - f (Y - y) / z,

with pixel centres at integer coordinates, ``cx = (W - 1)/2``,
``cy = (H - 1)/2`` and ``f = (W/2) / tan(fov/2)`` (``fov`` horizontal, square
pixels).  In normalized image coordinates ``x_n = (u - cx)/f = (X - x)/z``,
so ``d x_n/dt = -v_x/z - x_n v_z/z = -theta_x - x_n theta_z``: the image
expands (divergence ``D = -theta_z > 0``) when the camera descends.

Rendering samples every texture layer with ``cv2.warpAffine`` (bilinear,
on a periodically padded tile) at the mip level chosen by the ground-sample
distance ``g = z/f``: level of detail ``log2(g/texel) + lod_bias``, blending
the two nearest levels linearly (trilinear mipmapping), which is the
anti-aliasing.  The default ``lod_bias`` of one octave makes the finer of the
two blended levels have texels of at least one pixel (a prefilter about the
size of the pixel footprint, like a lens PSF); sharper images alias and make
the Lucas-Kanade interpolation bias larger (without corner dithering, the
theta_z gain bias measured 2.6 % with ``lod_bias=0`` against 1.6 % with 1 at
160 x 120).  The geometry is exact to float32 precision: OpenCV 5's
``warpAffine`` interpolates float32 images at unquantized coordinates (OpenCV
4 rounds them to 1/32 texel).  Motion blur averages sub-frames over the exposure window
ending at the frame instant; pixel noise is Gaussian, added before the
8-bit quantization.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from .texture import GroundTexture

#: most sub-frames averaged for motion blur
MAX_BLUR_SUBFRAMES = 16
#: mip level-of-detail bias (octaves): > 0 samples blurrier levels, like a lens PSF
LOD_BIAS = 1.0


@dataclass(frozen=True)
class Camera:
    """A downward pinhole camera.

    Parameters
    ----------
    resolution : (int, int)
        Image width and height in pixels.
    fov_deg : float
        Horizontal field of view in degrees, in (0, 180).
    pixel_noise_std : float, optional
        Standard deviation of additive Gaussian pixel noise, grey levels.
    exposure : float, optional
        Exposure time in seconds (motion-blur window ending at the frame
        instant); 0 means an instantaneous shutter.
    """

    resolution: tuple = (160, 120)
    fov_deg: float = 60.0
    pixel_noise_std: float = 0.0
    exposure: float = 0.0

    def __post_init__(self):
        res = self.resolution
        if (
            not isinstance(res, (tuple, list))
            or len(res) != 2
            or not all(isinstance(r, (int, np.integer)) and not isinstance(r, bool) for r in res)
            or min(res) < 16
        ):
            raise ValueError(f"resolution must be two integers (width, height) of at least 16 pixels, got {res!r}")
        object.__setattr__(self, "resolution", (int(res[0]), int(res[1])))
        if not (_is_number(self.fov_deg) and 0.0 < self.fov_deg < 180.0):
            raise ValueError(f"fov_deg must be a number of degrees in (0, 180), got {self.fov_deg!r}")
        if not (_is_number(self.pixel_noise_std) and self.pixel_noise_std >= 0):
            raise ValueError(
                f"pixel_noise_std must be a non-negative number of grey levels, got {self.pixel_noise_std!r}"
            )
        if not (_is_number(self.exposure) and self.exposure >= 0):
            raise ValueError(f"exposure must be a non-negative number of seconds, got {self.exposure!r}")

    @property
    def width(self) -> int:
        return self.resolution[0]

    @property
    def height(self) -> int:
        return self.resolution[1]

    @property
    def focal_px(self) -> float:
        """Focal length in pixels, ``(W/2) / tan(fov/2)``."""
        return 0.5 * self.width / math.tan(math.radians(self.fov_deg) / 2)

    @property
    def center(self) -> tuple:
        """Principal point ``(cx, cy)`` in pixels (the image centre)."""
        return (0.5 * (self.width - 1), 0.5 * (self.height - 1))


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool) and math.isfinite(v)


class Renderer:
    """Renders images of one texture through one camera.

    Keeps, per used (layer, mip level), a copy of the tile padded with its own
    periodic continuation, large enough that every bilinear sample of a frame
    falls inside it: ``cv2.warpAffine`` then runs on its in-bounds fast path
    (a periodic border is several times slower).  Padded copies are made on
    first use.

    Parameters
    ----------
    camera : Camera
    texture : GroundTexture
    """

    def __init__(self, camera: Camera, texture: GroundTexture, *, lod_bias: float = LOD_BIAS):
        self.camera = camera
        self.lod_bias = float(lod_bias)
        self.texture = texture
        self._padded: dict = {}
        w, h = camera.resolution
        # every sampled level has a = g / (tau 2**l) < 2 texels per pixel
        self._pad = (math.ceil(2 * (h - 1)) + 3, math.ceil(2 * (w - 1)) + 3)
        self._acc = np.empty((h, w), np.float32)
        self._tmp = np.empty((h, w), np.float32)

    def _tile(self, k: int, level: int) -> np.ndarray:
        key = (k, level)
        tile = self._padded.get(key)
        if tile is None:
            base = self.texture.layers[k].levels[level]
            th, tw = base.shape
            ph, pw = self._pad
            reps = (1 + -(-ph // th), 1 + -(-pw // tw))
            tile = np.ascontiguousarray(np.tile(base, reps)[: th + ph, : tw + pw])
            self._padded[key] = tile
        return tile

    def render_float(self, x: float, z: float, y: float = 0.0) -> np.ndarray:
        """Noise-free, instantaneous image (float32 grey levels, not clipped).

        Parameters
        ----------
        x, z, y : float
            Camera position (m): horizontal ``x``, height ``z > 0``, and ``y``.

        Returns
        -------
        numpy.ndarray
            ``(H, W)`` float32; a new array.
        """
        if not (z > 0 and math.isfinite(z)):
            raise ValueError(f"render: height z must be positive and finite, got {z!r}")
        camera, texture = self.camera, self.texture
        w, h = camera.resolution
        cx, cy = camera.center
        g = z / camera.focal_px  # ground-sample distance, m per pixel
        acc = np.full((h, w), texture.mean, dtype=np.float32)
        tmp = self._tmp
        for k, layer in enumerate(texture.layers):
            nlev = len(layer.levels)
            lod = math.log2(g / layer.texel) + self.lod_bias  # level of detail: log2(level-0 texels per pixel)
            if lod >= nlev:  # finer than every level: its mean, 0
                continue
            picks: tuple[tuple[int, float], ...]
            if lod <= 0:
                picks = ((0, 1.0),)
            else:  # trilinear: blend the two nearest levels
                l0 = int(lod)
                frac = lod - l0
                picks = ((l0, 1.0 - frac), (l0 + 1, frac))
            for level, weight in picks:
                if level >= nlev or weight <= 0.0:
                    continue
                th, tw = layer.levels[level].shape
                scale = float(1 << level)
                a = g / (layer.texel * scale)
                # level-l texel coordinates of the ground point under pixel (u, v):
                #   p = ((x + (u - cx) g)/tau + 0.5)/2**l - 0.5 = a u + bu
                #   q = ((y - (v - cy) g)/tau + 0.5)/2**l - 0.5 = -a v + bv
                # reduced modulo the tile period into the padded tile
                bu = (((x - cx * g) / layer.texel + 0.5) / scale - 0.5) % tw
                qmin = (((y + cy * g) / layer.texel + 0.5) / scale - 0.5 - a * (h - 1)) % th
                m = np.array([[a, 0.0, bu], [0.0, -a, qmin + a * (h - 1)]])
                cv2.warpAffine(
                    self._tile(k, level),
                    m,
                    (w, h),
                    dst=tmp,
                    flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                    borderMode=cv2.BORDER_REPLICATE,
                )
                cv2.scaleAdd(tmp, weight, acc, dst=acc)
        return acc

    def render(
        self,
        x: float,
        z: float,
        *,
        y: float = 0.0,
        vx: float = 0.0,
        vz: float = 0.0,
        vy: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """8-bit image at the end of the exposure; see :func:`render`."""
        camera = self.camera
        e = camera.exposure
        n = 1
        if e > 0:
            f = camera.focal_px
            half = 0.5 * math.hypot(camera.width, camera.height)
            blur_px = e * (f * math.hypot(vx, vy) + half * abs(vz)) / z
            n = min(MAX_BLUR_SUBFRAMES, max(1, math.ceil(2 * blur_px)))
        if n == 1:
            dt = 0.5 * e
            img = self.render_float(x - vx * dt, z - vz * dt, y - vy * dt)
        else:
            img = np.zeros((camera.height, camera.width), np.float32)
            for i in range(n):
                dt = e * (1.0 - (i + 0.5) / n)  # time before the frame instant
                img += self.render_float(x - vx * dt, z - vz * dt, y - vy * dt)
            img *= 1.0 / n
        if camera.pixel_noise_std > 0:
            if rng is None:
                raise ValueError("render: pixel_noise_std > 0 needs an rng (numpy.random.Generator)")
            img += (rng.standard_normal(img.shape) * camera.pixel_noise_std).astype(np.float32)
        # saturate and round to 8 bits
        return cv2.addWeighted(img, 1.0, img, 0.0, 0.0, dtype=cv2.CV_8U)


def render(
    camera: Camera,
    texture: GroundTexture,
    x: float,
    z: float,
    *,
    y: float = 0.0,
    vx: float = 0.0,
    vz: float = 0.0,
    vy: float = 0.0,
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """Render the 8-bit image taken at the end of the exposure at ``(x, y, z)``.

    With ``camera.exposure > 0`` the image is the mean of sub-frames taken at
    the midpoints of equal slices of ``[t - exposure, t]``, the camera moving
    back along ``(vx, vy, vz)``; the number of slices grows with the blur
    length in pixels (at most 16).  Pixel noise, if any, is drawn from
    ``rng`` (required when ``camera.pixel_noise_std > 0``).  For many frames
    keep a :class:`Renderer` instead (it caches padded tiles).

    Parameters
    ----------
    camera : Camera
    texture : GroundTexture
    x, z : float
        Camera position at the frame instant (m); ``z`` is the height above
        the ground (> 0).
    y, vx, vz, vy : float, optional
        Lateral position (m) and velocity (m/s), for the motion blur.
    rng : numpy.random.Generator, optional
        Pixel-noise generator.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` uint8 image.

    Examples
    --------
    >>> from pyco.vision import Camera, procedural_texture, render
    >>> render(Camera(), procedural_texture(0), x=0.0, z=2.0).shape
    (120, 160)
    """
    return Renderer(camera, texture).render(x, z, y=y, vx=vx, vz=vz, vy=vy, rng=rng)
