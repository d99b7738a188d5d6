"""Ground textures for the synthetic downward camera.

The ground is an infinite, periodic, flat texture described as a stack of
*layers*.  Every layer is a tileable image (a torus) with a texel size in
metres and a box-filtered mip pyramid; the ground brightness at a point is the
texture's mean plus the sum of all layers at that point.  The procedural
default is a self-similar stack: layer ``k`` has texels ``ratio**k`` times
larger than layer 0 and holds band-pass noise two octaves wide, so that the
layers together cover every scale from millimetres to tens of metres with
equal contrast per octave (a 1/f, scale-invariant texture).  A downward camera
therefore sees statistically the same picture, with corners, at every height
of the texture's range.

Coordinates: texel ``(row i, column j)`` of level 0 of a layer with texel size
``tau`` sits at ground point ``X = j tau``, ``Y = i tau`` (and repeats with the
tile period).  Level ``l`` of the pyramid averages ``2**l x 2**l`` level-0
texels, so its texel ``j`` is centred at level-0 coordinate
``2**l j + (2**l - 1)/2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

#: texel size (m) of the finest procedural layer
PROCEDURAL_TEXEL = 1.0e-3
#: scale ratio between successive procedural layers
PROCEDURAL_RATIO = 4
#: number of procedural layers: texels from 1 mm to 4.1 m, features from 2 mm to 130 m
PROCEDURAL_LAYERS = 7
#: tile size (texels) of a procedural layer
PROCEDURAL_TILE = 256
#: central feature wavelength of a procedural layer, in texels
PROCEDURAL_WAVELENGTH = 8.0
#: mip levels kept per procedural layer; coarser levels are ~0 and fade out
PROCEDURAL_LEVELS = 5
#: contrast (grey levels, standard deviation) of one procedural layer
PROCEDURAL_CONTRAST = 28.0
#: mean grey level of the ground
GROUND_MEAN = 128.0


@dataclass(frozen=True)
class Layer:
    """One periodic layer of a ground texture.

    Attributes
    ----------
    texel : float
        Size of a level-0 texel on the ground, in metres.
    levels : tuple of numpy.ndarray
        Mip pyramid, float32, zero mean, in grey levels; ``levels[l]`` has
        ``2**l`` times fewer texels per side than ``levels[0]``.  Beyond the
        last level the layer contributes its mean, zero.
    """

    texel: float
    levels: tuple


@dataclass(frozen=True)
class GroundTexture:
    """A flat ground texture: ``mean + sum(layers)`` (grey levels).

    Attributes
    ----------
    layers : tuple of Layer
        The layers, any order.
    mean : float
        Mean grey level.
    """

    layers: tuple
    mean: float = GROUND_MEAN

    @classmethod
    def from_array(cls, image, texel: float, *, pad_to_pow2: bool = False) -> GroundTexture:
        """Make a one-layer texture from a 2-D array of grey levels.

        Parameters
        ----------
        image : array_like
            2-D array (rows = ground Y, columns = ground X), repeated
            periodically over the ground.  Its side lengths must be powers of
            two (the mip pyramid halves them) unless ``pad_to_pow2`` is set,
            in which case the image is resampled (``cv2.INTER_AREA`` /
            ``INTER_CUBIC``) to the nearest powers of two first and ``texel``
            is adjusted so that the ground extent is unchanged.
        texel : float
            Ground size of one texel (m).
        pad_to_pow2 : bool, optional
            Resample to power-of-two sides (default False).

        Returns
        -------
        GroundTexture
        """
        img = np.asarray(image, dtype=np.float32)
        if img.ndim != 2 or min(img.shape) < 2:
            raise ValueError(f"texture image must be a 2-D array of at least 2x2, got shape {img.shape}")
        if not (math.isfinite(texel) and texel > 0):
            raise ValueError(f"texture texel size must be a positive number of metres, got {texel!r}")
        h, w = img.shape
        if pad_to_pow2:
            h2 = 1 << max(1, round(math.log2(h)))
            w2 = 1 << max(1, round(math.log2(w)))
            if (h2, w2) != (h, w):
                interp = cv2.INTER_AREA if h2 * w2 < h * w else cv2.INTER_CUBIC
                img = np.asarray(cv2.resize(img, (w2, h2), interpolation=interp), dtype=np.float32)
                texel = texel * w / w2
                h, w = h2, w2
        if h & (h - 1) or w & (w - 1):
            raise ValueError(f"texture sides must be powers of two, got {w}x{h}")
        mean = float(img.mean())
        levels = mip_pyramid(img - mean, min_side=2)
        return cls(layers=(Layer(texel=float(texel), levels=levels),), mean=mean)


def mip_pyramid(tile: np.ndarray, *, max_levels: int | None = None, min_side: int = 2) -> tuple:
    """Box-filtered mip pyramid of a periodic tile.

    Level ``l + 1`` is the mean of the 2 x 2 blocks of level ``l`` (the
    classic mipmap; it keeps the tile periodic).

    Parameters
    ----------
    tile : numpy.ndarray
        2-D float array with power-of-two sides.
    max_levels : int, optional
        Keep at most this many levels (default: down to ``min_side``).
    min_side : int, optional
        Smallest side length kept (default 2).

    Returns
    -------
    tuple of numpy.ndarray
        float32 levels, finest first.
    """
    levels = [np.ascontiguousarray(tile, dtype=np.float32)]
    while min(levels[-1].shape) >= 2 * min_side and (max_levels is None or len(levels) < max_levels):
        a = levels[-1]
        h, w = a.shape
        b = a.reshape(h // 2, 2, w // 2, 2).mean(axis=(1, 3), dtype=np.float64)
        levels.append(b.astype(np.float32))
    return tuple(levels)


def bandpass_tile(rng: np.random.Generator, size: int, wavelength: float, octaves: float = 2.0) -> np.ndarray:
    """Periodic band-pass noise tile with unit standard deviation.

    White Gaussian noise is filtered in the Fourier domain (so the tile wraps
    seamlessly) with the amplitude window ``cos(pi d / (2 w)) / k`` for
    ``|d| <= w``, where ``d = log2(lambda / wavelength)`` is the distance in
    octaves from the central wavelength, ``w = octaves`` and ``k`` the spatial
    frequency.  Windows of layers spaced ``2**octaves`` apart sum to one in
    power, so a stack of layers has a continuous 1/f spectrum.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of the white noise.
    size : int
        Tile side in texels.
    wavelength : float
        Central wavelength in texels.
    octaves : float, optional
        Half-width of the band in octaves (default 2).

    Returns
    -------
    numpy.ndarray
        float64 array ``(size, size)``, zero mean, unit standard deviation.
    """
    noise = rng.standard_normal((size, size))
    k = np.hypot(*np.meshgrid(np.fft.fftfreq(size), np.fft.fftfreq(size), indexing="ij"))
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.log2(1.0 / (k * wavelength))
        window = np.where(np.abs(d) <= octaves, np.cos(np.pi * d / (2 * octaves)), 0.0)
    window[0, 0] = 0.0
    window[k > 0] /= k[k > 0]
    tile = np.real(np.fft.ifft2(np.fft.fft2(noise) * window))
    tile -= tile.mean()
    return tile / tile.std()


def procedural_texture(
    seed: int = 0,
    *,
    layers: int = PROCEDURAL_LAYERS,
    texel: float = PROCEDURAL_TEXEL,
    ratio: int = PROCEDURAL_RATIO,
    tile: int = PROCEDURAL_TILE,
    contrast: float = PROCEDURAL_CONTRAST,
) -> GroundTexture:
    """The default seeded, multi-scale ground texture.

    Layer ``k`` (``k = 0 .. layers-1``) has texel size ``texel * ratio**k``
    and holds :func:`bandpass_tile` noise centred on a wavelength of 8 texels,
    two octaves wide on each side, with standard deviation ``contrast``.  With
    the defaults, features range from 2 mm to 130 m: a 160 x 120 camera with
    a 60 degree field of view finds corners from below 0.3 m up to beyond
    60 m of height.

    Parameters
    ----------
    seed : int, optional
        Seed of the noise (``numpy.random.default_rng``); same seed, same
        texture, byte for byte.
    layers, texel, ratio, tile, contrast : optional
        Number of layers, finest texel size (m), scale ratio between layers,
        tile side (texels, a power of two), grey-level standard deviation
        of one layer.

    Returns
    -------
    GroundTexture
    """
    if tile & (tile - 1) or tile < 16:
        raise ValueError(f"texture tile must be a power of two >= 16, got {tile!r}")
    rng = np.random.default_rng(seed)
    octaves = math.log2(ratio)
    out = []
    for k in range(layers):
        t = bandpass_tile(rng, tile, PROCEDURAL_WAVELENGTH, octaves) * contrast
        out.append(Layer(texel=texel * ratio**k, levels=mip_pyramid(t, max_levels=PROCEDURAL_LEVELS)))
    return GroundTexture(layers=tuple(out), mean=GROUND_MEAN)


def load_texture(path, *, extent: float) -> GroundTexture:
    """Load an image file as a periodic ground texture.

    The image is read in grey levels, resampled to power-of-two sides and
    tiled over the ground; ``extent`` is the ground width (m) of one copy.

    Parameters
    ----------
    path : str or os.PathLike
        Image file readable by ``cv2.imread`` (PNG, JPEG, ...).
    extent : float
        Ground width of the image in metres (> 0).

    Returns
    -------
    GroundTexture

    Raises
    ------
    ValueError
        If the file does not exist or cannot be read as an image.
    """
    from ..images import read_image

    try:  # bounded, not empty, a size range (pyco.images)
        img = read_image(path)
    except ValueError as exc:
        raise ValueError(f"texture: {exc}") from None
    if not (isinstance(extent, (int, float)) and math.isfinite(extent) and extent > 0):
        raise ValueError(f"texture_extent must be a positive number of metres, got {extent!r}")
    return GroundTexture.from_array(img, extent / img.shape[1], pad_to_pow2=True)
