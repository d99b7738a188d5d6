"""Optical flow of a downward camera and the flow-field fit for theta_z, theta_x.

The pipeline of the paper's experiments (section "Real-world Experiments",
after de Croon 2013 with the second-order terms omitted as in Alkowatly
2014): at most N = 40 Shi-Tomasi corners, tracked into the next image by
pyramidal Lucas-Kanade, and the spatial gradient of the flow field of a flat
surface.

Flow model.  In normalized image coordinates ``x_n = (u - cx)/f``,
``y_n = (v - cy)/f`` a corner at ``(x_n, y_n)`` in the previous image moves to

    x_n' = x_n + a + b x_n + c y_n,        y_n' = y_n + d + e x_n + f y_n

(the linear flow model ``u = a + b x + c y``, ``v = d + e x + f y``, fitted by
least squares with iterative outlier rejection).  For level flight over flat
ground, the exact relation between two frames taken at heights ``z_prev`` and
``z`` after a horizontal displacement ``(dx, dy)`` is

    x_n' = s x_n - dx/z,    y_n' = s y_n + dy/z,    s = z_prev / z,

so ``b = f = s - 1``, ``c = e = 0``, ``a = -dx/z``, ``d = dy/z``.

Discrete relations.  ``theta_z = v_z/z`` at the time of the *newer* frame,
with the velocity constant over the frame interval ``dt``
(``z_prev = z - v_z dt``), gives exactly

    theta_z = (1 - s)/dt = -(b + f)/(2 dt),    theta_x = -a/dt,    theta_y = d/dt.

The alternatives are biased against the truth at the frame time:
``(1/s - 1)/dt`` is exactly ``v_z/z_prev`` (the older frame; relative bias
``+theta_z dt``, 1.7 % at 0.5 1/s and 30 frames/s) and ``-ln(s)/dt`` is exact
for a constant-theta_z (exponential) descent, ``theta_z (1 + theta_z dt/2)``
for constant velocity (0.8 %).  ``(1 - s)/dt`` is used; its bias for a
constant-theta_z descent is ``-theta_z dt/2`` relative, second order in the
change of v_z/z over one frame.  The divergence is ``D = -theta_z``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from ..components.options import Observer as _Observer

#: median of a 2-D isotropic Gaussian residual norm, in units of its per-axis sigma
_RAYLEIGH_MEDIAN = math.sqrt(2.0 * math.log(2.0))


def _r2_dither(n: int) -> np.ndarray:
    """First ``n`` points of the R2 low-discrepancy sequence, centred: ``(n, 1, 2)`` in [-0.5, 0.5)."""
    g = 1.32471795724474602596  # plastic number, root of x**3 = x + 1
    i = np.arange(1, n + 1)[:, None]
    return (np.mod(0.5 + i * np.array([1 / g, 1 / g**2]), 1.0) - 0.5).astype(np.float32).reshape(n, 1, 2)


#: sub-pixel start offsets of detected corners (see FlowOptions.dither)
_DITHER = _r2_dither(4096)


@dataclass(frozen=True)
class FlowOptions:
    """Options of the corner detector, the tracker and the flow-field fit.

    Parameters
    ----------
    max_corners : int
        Most Shi-Tomasi corners detected (the paper: 40).
    min_corners : int
        Fewer inliers than this give no estimate (at least 3).
    quality_level : float
        ``cv2.goodFeaturesToTrack`` quality level (relative to the best corner).
    min_distance : float or None
        Smallest distance between corners, pixels; ``None``: width / 16.
    block_size : int
        Shi-Tomasi structure-tensor window, pixels.
    win_size : int
        Lucas-Kanade window side, pixels.
    max_level : int
        Lucas-Kanade pyramid levels above the image.
    lk_iterations, lk_epsilon : int, float
        Lucas-Kanade stopping criteria (iterations, pixel change).
    fb_max : float
        Forward-backward check: a corner tracked forward and back must come
        home within this many pixels.
    outlier_k : float
        Fit residuals beyond ``outlier_k`` robust sigmas are outliers.
    outlier_floor : float
        Residuals below this (pixels) are never outliers.
    dither : bool
        Move the detected corners (which ``cv2.goodFeaturesToTrack`` returns
        at integer pixels) by fixed sub-pixel offsets in [-0.5, 0.5) taken
        from a low-discrepancy (R2) sequence before tracking.  Lucas-Kanade
        on bilinearly interpolated 8-bit images has a bias of up to ~0.02 px
        that depends on the fractional parts of the start and end positions;
        from integer start positions it always pushes small displacements
        outwards (an over-estimated divergence of ~2.5 % at 160 x 120 and
        30 frames/s); spread start positions turn it into zero-mean noise.
        (``cv2.cornerSubPix`` does the same but costs as much as the
        detection.)
    prefilter_sigma : float
        Gaussian blur (pixels) applied to both images before detection and
        tracking (0: none); smoother images lower the interpolation bias.
    """

    max_corners: int = _Observer.default("max_corners")
    min_corners: int = _Observer.default("min_corners")
    quality_level: float = 0.01
    min_distance: float | None = None
    block_size: int = 5
    win_size: int = 11
    max_level: int = 2
    lk_iterations: int = 30
    lk_epsilon: float = 0.01
    fb_max: float = 0.5
    outlier_k: float = 3.0
    outlier_floor: float = 0.05
    dither: bool = True
    prefilter_sigma: float = 0.0

    def __post_init__(self):
        def _int(name, lo):
            v = getattr(self, name)
            if not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= lo):
                raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")

        def _pos(name, allow_zero=False):
            v = getattr(self, name)
            ok = (
                isinstance(v, (int, float, np.floating, np.integer))
                and not isinstance(v, bool)
                and math.isfinite(v)
                and (v >= 0 if allow_zero else v > 0)
            )
            if not ok:
                raise ValueError(f"{name} must be a {'non-negative' if allow_zero else 'positive'} number, got {v!r}")

        _int("max_corners", 3)
        _int("min_corners", 3)
        if self.min_corners > self.max_corners:
            raise ValueError(f"min_corners ({self.min_corners}) must not exceed max_corners ({self.max_corners})")
        _pos("quality_level")
        if self.quality_level >= 1:
            raise ValueError(f"quality_level must be in (0, 1), got {self.quality_level!r}")
        if self.min_distance is not None:
            _pos("min_distance", allow_zero=True)
        _int("block_size", 3)
        _int("win_size", 5)
        _int("max_level", 0)
        _int("lk_iterations", 1)
        _pos("lk_epsilon")
        _pos("fb_max")
        _pos("outlier_k")
        _pos("outlier_floor", allow_zero=True)
        _pos("prefilter_sigma", allow_zero=True)
        if not isinstance(self.dither, (bool, np.bool_)):
            raise ValueError(f"dither must be True or False, got {self.dither!r}")


@dataclass(frozen=True)
class FlowEstimate:
    """Result of :func:`estimate_flow` for one frame pair.

    Attributes
    ----------
    theta_z, theta_x, theta_y : float
        ``v_z/z``, ``v_x/z``, ``v_y/z`` at the newer frame (1/s); 0 when not
        valid (never NaN).
    tracked : int
        Corners that passed Lucas-Kanade and the forward-backward check.
    inlier_ratio : float
        Inliers of the flow-field fit / tracked corners (0 when not valid).
    residual : float
        RMS residual of the inliers, pixels (0 when not valid).
    valid : bool
        True when at least ``min_corners`` inliers gave a fit.
    scale : float
        Image scale ratio ``s = z_prev/z`` (1 when not valid).
    points : numpy.ndarray
        The inliers' positions in the newer image, ``(n, 1, 2)`` float32
        (for tracking them on into the next frame).
    """

    theta_z: float = 0.0
    theta_x: float = 0.0
    theta_y: float = 0.0
    tracked: int = 0
    inlier_ratio: float = 0.0
    residual: float = 0.0
    valid: bool = False
    scale: float = 1.0
    points: np.ndarray = field(default_factory=lambda: np.empty((0, 1, 2), np.float32), repr=False)


def prefilter(img: np.ndarray, options: FlowOptions) -> np.ndarray:
    """Gaussian blur of ``options.prefilter_sigma`` pixels (the image itself if 0)."""
    if options.prefilter_sigma <= 0:
        return img
    return cv2.GaussianBlur(img, (0, 0), options.prefilter_sigma)


def detect_corners(img: np.ndarray, options: FlowOptions = FlowOptions()) -> np.ndarray:
    """Shi-Tomasi corners (``cv2.goodFeaturesToTrack``).

    Parameters
    ----------
    img : numpy.ndarray
        8-bit grey image.
    options : FlowOptions, optional

    Returns
    -------
    numpy.ndarray
        ``(n, 1, 2)`` float32 pixel positions, ``n <= options.max_corners``.
    """
    md = options.min_distance if options.min_distance is not None else img.shape[1] / 16.0
    pts = cv2.goodFeaturesToTrack(img, options.max_corners, options.quality_level, md, blockSize=options.block_size)
    if pts is None:
        return np.empty((0, 1, 2), np.float32)
    pts = pts.astype(np.float32, copy=False)
    if options.dither:
        pts = pts + _DITHER[: len(pts)]
    return pts


def track(prev_img: np.ndarray, img: np.ndarray, points: np.ndarray, options: FlowOptions = FlowOptions()) -> tuple:
    """Pyramidal Lucas-Kanade with a forward-backward check.

    Parameters
    ----------
    prev_img, img : numpy.ndarray
        8-bit grey images, older and newer.
    points : numpy.ndarray
        ``(n, 1, 2)`` float32 positions in ``prev_img``.
    options : FlowOptions, optional

    Returns
    -------
    p0, p1 : numpy.ndarray
        ``(m, 2)`` positions in ``prev_img`` and ``img`` of the ``m`` corners
        tracked both ways and back within ``options.fb_max`` pixels.
    """
    if len(points) == 0:
        e = np.empty((0, 2), np.float32)
        return e, e
    win = (options.win_size, options.win_size)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, options.lk_iterations, options.lk_epsilon)
    p1, st1, _ = cv2.calcOpticalFlowPyrLK(
        prev_img, img, points, None, winSize=win, maxLevel=options.max_level, criteria=crit
    )
    # backward, from the forward result, starting at the original corner
    p0b, st0, _ = cv2.calcOpticalFlowPyrLK(
        img,
        prev_img,
        p1,
        points.copy(),
        winSize=win,
        maxLevel=options.max_level,
        criteria=crit,
        flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
    )
    p0 = points.reshape(-1, 2)
    p1 = p1.reshape(-1, 2)
    fb = np.hypot(*(p0b.reshape(-1, 2) - p0).T)
    h, w = img.shape[:2]
    inside = (p1[:, 0] >= 0) & (p1[:, 0] <= w - 1) & (p1[:, 1] >= 0) & (p1[:, 1] <= h - 1)
    ok = (st1.ravel() == 1) & (st0.ravel() == 1) & (fb < options.fb_max) & inside
    return p0[ok], p1[ok]


def fit_flow_field(p0: np.ndarray, p1: np.ndarray, center: tuple, options: FlowOptions = FlowOptions()) -> tuple:
    """Robust least-squares fit of the linear flow model, in pixels.

    Fits ``p1 - p0 = A + B (p0 - center)`` (``A`` 2-vector, ``B`` 2 x 2; the
    model ``u = a + b x + c y``, ``v = d + e x + f y``) by least squares,
    then drops corners whose residual exceeds ``outlier_k`` robust sigmas
    and refits the rest, until the inlier set no longer changes.  The robust
    sigma is the median residual norm of *all* corners divided by
    ``sqrt(2 ln 2)`` (the median of the norm of a 2-D Gaussian residual), so
    that up to half the corners may be outliers and the inliers are not
    trimmed away iteration after iteration; the threshold is never below
    ``outlier_floor`` pixels.

    Parameters
    ----------
    p0, p1 : numpy.ndarray
        ``(n, 2)`` matched positions (pixels), older and newer image.
    center : (float, float)
        Principal point (pixels).
    options : FlowOptions, optional

    Returns
    -------
    coef : numpy.ndarray or None
        ``(3, 2)``: rows ``(A, B[:, 0], B[:, 1])`` — i.e. ``[[a, d], [b, e],
        [c, f]]`` with ``a, d`` in pixels; None if fewer than
        ``min_corners`` inliers remain.
    inliers : numpy.ndarray
        Boolean mask of the inliers.
    rms : float
        RMS residual norm of the inliers (pixels).
    """
    n = len(p0)
    if n < options.min_corners:
        return None, np.zeros(n, bool), 0.0
    X = np.empty((n, 3))
    X[:, 0] = 1.0
    X[:, 1:] = p0
    X[:, 1] -= center[0]
    X[:, 2] -= center[1]
    Y = np.subtract(p1, p0, dtype=np.float64)
    inl = np.ones(n, bool)
    k_min = options.min_corners
    for _ in range(20):
        Xi = X[inl]
        try:
            coef = np.linalg.solve(Xi.T @ Xi, Xi.T @ Y[inl])
        except np.linalg.LinAlgError:  # corners on a line: no fit
            return None, inl, 0.0
        res = X @ coef
        res -= Y
        r2 = np.einsum("ij,ij->i", res, res)
        ri = np.sort(r2)  # all corners: no shrinking by trimming
        med = math.sqrt(0.5 * (ri[(n - 1) // 2] + ri[n // 2]))  # median residual norm
        thr = max(options.outlier_k * med / _RAYLEIGH_MEDIAN, options.outlier_floor)
        new = r2 <= thr * thr
        if np.array_equal(new, inl):
            break
        inl = new
        if np.count_nonzero(inl) < k_min:
            return None, inl, 0.0
    m = np.count_nonzero(inl)
    rms = math.sqrt(float(r2[inl].sum()) / m)
    return coef, inl, rms


def estimate_flow(
    prev_img: np.ndarray,
    img: np.ndarray,
    dt: float,
    focal_px: float,
    *,
    center: tuple | None = None,
    options: FlowOptions = FlowOptions(),
    points: np.ndarray | None = None,
) -> FlowEstimate:
    """Estimate theta_z = v_z/z and theta_x = v_x/z from two frames.

    Corners are detected in ``prev_img`` (unless ``points`` are given),
    tracked into ``img`` (:func:`track`), the flow model is fitted
    (:func:`fit_flow_field`) and ``theta_z = -(b + f)/(2 dt)``,
    ``theta_x = -a/(f_px dt)``, ``theta_y = d/(f_px dt)`` (see the module
    notes for the exact discrete relations).

    Parameters
    ----------
    prev_img, img : numpy.ndarray
        8-bit grey images, the older first.
    dt : float
        Time between the frames (s, > 0).
    focal_px : float
        Focal length in pixels.
    center : (float, float), optional
        Principal point; default the image centre ``((W-1)/2, (H-1)/2)``.
    options : FlowOptions, optional
    points : numpy.ndarray, optional
        ``(n, 1, 2)`` float32 corners in ``prev_img`` to track instead of
        detecting new ones.

    Returns
    -------
    FlowEstimate
        ``valid`` False (and thetas 0) when fewer than ``min_corners``
        corners survive.

    Examples
    --------
    >>> from pyco.vision import Camera, procedural_texture, render, estimate_flow
    >>> cam, tex = Camera(), procedural_texture(0)
    >>> z, vz, dt = 5.0, -1.0, 1 / 30
    >>> a = render(cam, tex, 0.0, z - vz * dt)
    >>> b = render(cam, tex, 0.0, z)
    >>> est = estimate_flow(a, b, dt, cam.focal_px)
    >>> abs(est.theta_z - vz / z) < 0.01
    True
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"estimate_flow: dt must be a positive number of seconds, got {dt!r}")
    if center is None:
        h, w = img.shape[:2]
        center = (0.5 * (w - 1), 0.5 * (h - 1))
    if options.prefilter_sigma > 0:
        prev_img = prefilter(prev_img, options)
        img = prefilter(img, options)
    if points is None:
        points = detect_corners(prev_img, options)
    p0, p1 = track(prev_img, img, points, options)
    coef, inl, rms = fit_flow_field(p0, p1, center, options)
    if coef is None:
        return FlowEstimate(tracked=len(p0))
    (a, d), (b, e), (c, f) = coef
    s = 1.0 + 0.5 * (b + f)
    return FlowEstimate(
        theta_z=float((1.0 - s) / dt),
        theta_x=float(-a / (focal_px * dt)),
        theta_y=float(d / (focal_px * dt)),
        tracked=len(p0),
        inlier_ratio=float(inl.sum() / len(p0)),
        residual=rms,
        valid=True,
        scale=float(s),
        points=np.ascontiguousarray(p1[inl].reshape(-1, 1, 2), dtype=np.float32),
    )
