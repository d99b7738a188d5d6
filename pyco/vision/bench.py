"""``pyco bench vision``: accuracy and speed of the camera + optical-flow pipeline.

Accuracy: over a grid of heights from 0.5 to 50 m and of theta_z, theta_x in
[-0.5, 0.5] 1/s, a pair of frames 1/30 s apart is rendered for a camera
moving at constant velocity ``(v_x, v_z) = (theta_x z, theta_z z)`` (the
newer frame at height ``z``, at a seeded random ``x``), and the estimates are
compared with the truth ``v_z/z`` and ``v_x/z`` at the newer frame.  Reported
per quantity: the relative bias ``sum(e theta)/sum(theta**2)`` (the error of
the estimate's gain, the slope of estimate against truth minus one), the
mean error and the RMSE ``sqrt(mean(e**2))``, with ``e`` = estimate - truth,
over valid estimates; the summary (``--json``) is for ``|theta_z|,
|theta_x| <= 0.3`` and heights from 1 to 30 m.

Speed, as ratios measured in the same run (the machine's speed cancels): on the same
pre-rendered frames of a descent, the time of :func:`~pyco.vision.flow.estimate_flow`
against bare OpenCV doing the least a flow needs (``cv2.goodFeaturesToTrack`` and one
forward ``cv2.calcOpticalFlowPyrLK`` with the same corner and window settings), at
160 x 120 and 320 x 240, on one core (``cv2.setNumThreads(1)``).  The frames per second
of whole :class:`~pyco.vision.component.CameraObserver` steps (render + estimate) are
printed beside, as what this machine did, not against a target.
"""

from __future__ import annotations

import math
import time
from typing import Any

import cv2
import numpy as np

from .camera import Camera, Renderer
from .component import CameraObserver, _procedural
from .flow import FlowOptions, estimate_flow

#: frame rate of the accuracy bench (frames/s)
FRAME_RATE = 30.0
#: heights of the accuracy grid (m)
HEIGHTS = (0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 40.0, 50.0)
#: theta_z and theta_x values of the accuracy grid (1/s)
THETAS = (-0.5, -0.4, -0.3, -0.2, -0.1, -0.05, 0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5)
#: height bands of the table (m)
BANDS = ((0.5, 1.0), (1.0, 3.0), (3.0, 10.0), (10.0, 30.0), (30.0, 50.0))
#: summary selection: |theta| bound (1/s) and height range (m)
SUMMARY_THETA = 0.3
SUMMARY_Z = (1.0, 30.0)


def accuracy_cases(resolution=(160, 120), *, seed: int = 0, texture_seed: int = 0) -> np.ndarray:
    """Estimate theta over the bench grid.

    Parameters
    ----------
    resolution : (int, int), optional
    seed, texture_seed : int, optional
        Seed of the camera positions and of the procedural texture.

    Returns
    -------
    numpy.ndarray
        One row per case: ``z, theta_z, theta_x, est_theta_z, est_theta_x,
        valid``.
    """
    cam = Camera(resolution=tuple(resolution))
    ren = Renderer(cam, _procedural(texture_seed))
    opts = FlowOptions()
    rng = np.random.default_rng(seed)
    dt = 1.0 / FRAME_RATE
    rows = []
    for z in HEIGHTS:
        for tz in THETAS:
            for tx in THETAS:
                x = rng.uniform(-1000.0, 1000.0)
                vz, vx = tz * z, tx * z
                prev = ren.render(x - vx * dt, z - vz * dt)
                img = ren.render(x, z)
                e = estimate_flow(prev, img, dt, cam.focal_px, center=cam.center, options=opts)
                rows.append((z, tz, tx, e.theta_z, e.theta_x, float(e.valid)))
    return np.array(rows)


def error_stats(truth: np.ndarray, est: np.ndarray) -> dict:
    """Relative bias, mean error and RMSE of ``est`` against ``truth``.

    ``bias_rel = sum(e truth) / sum(truth**2)`` with ``e = est - truth``
    (0 if every truth is 0), ``bias = mean(e)``, ``rmse = sqrt(mean(e**2))``.
    """
    e = est - truth
    den = float(np.sum(truth**2))
    return {
        "bias_rel": float(np.sum(e * truth) / den) if den > 0 else 0.0,
        "bias": float(np.mean(e)) if len(e) else 0.0,
        "rmse": float(np.sqrt(np.mean(e**2))) if len(e) else 0.0,
        "n": int(len(e)),
    }


def select(rows: np.ndarray, zlo: float, zhi: float, theta_max: float, *, closed: bool = True) -> tuple:
    """Valid rows with ``zlo <= z <= zhi`` (``< zhi`` unless ``closed``) and
    ``|theta_z|, |theta_x| <= theta_max``; also the number of cases selected
    before dropping the invalid ones."""
    z, tz, tx, valid = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 5]
    m = (
        (z >= zlo)
        & ((z <= zhi) if closed else (z < zhi))
        & (np.abs(tz) <= theta_max + 1e-12)
        & (np.abs(tx) <= theta_max + 1e-12)
    )
    return rows[m & (valid > 0)], int(np.count_nonzero(m))


def frames_per_second(resolution, *, frames: int = 600, texture_seed: int = 0) -> float:
    """Frames per second of CameraObserver steps (render + estimate) on a descent.

    The camera descends at theta_z = -0.3 1/s from 20 m while drifting at
    theta_x = 0.1 1/s, at 30 frames/s; the first (untimed) frames warm the
    renderer's caches.
    """
    cam = CameraObserver("camera", 1.0 / FRAME_RATE, resolution=tuple(resolution), texture_seed=texture_seed)
    cam.reset()
    z0, theta_z, theta_x = 20.0, -0.3, 0.1

    def state(k):
        t = k / FRAME_RATE
        z = z0 * math.exp(theta_z * t)
        return t, (theta_x * z0 * (math.exp(theta_z * t) - 1.0) / theta_z, z, theta_x * z, theta_z * z)

    for k in range(10):
        cam.step(*state(k))
    states = [state(k) for k in range(10, 10 + frames)]
    t0 = time.perf_counter()
    for t, u in states:
        cam.step(t, u)
    return frames / (time.perf_counter() - t0)


def _descent_frames(resolution, frames: int, texture_seed: int = 0) -> tuple[list, Camera]:
    """The frames of the descent of :func:`frames_per_second`, rendered once."""
    cam = Camera(resolution=tuple(resolution))
    ren = Renderer(cam, _procedural(texture_seed))
    z0, theta_z, theta_x = 20.0, -0.3, 0.1
    imgs = []
    for k in range(frames + 1):
        t = k / FRAME_RATE
        z = z0 * math.exp(theta_z * t)
        imgs.append(ren.render(theta_x * z0 * (math.exp(theta_z * t) - 1.0) / theta_z, z))
    return imgs, cam


def flow_vs_opencv(resolution, *, frames: int = 600, repeats: int = 3) -> dict:
    """Seconds per frame pair of ``estimate_flow`` and of bare OpenCV on the same frames, and their ratio.

    Bare OpenCV: ``cv2.goodFeaturesToTrack`` with the same corner settings and one forward
    ``cv2.calcOpticalFlowPyrLK`` with the same window, pyramid and stopping criteria -- no
    prefilter, no backward check, no fit.  Both are timed alternately, best of ``repeats``.
    """
    imgs, cam = _descent_frames(resolution, frames)
    opts = FlowOptions()
    dt = 1.0 / FRAME_RATE
    md = opts.min_distance if opts.min_distance is not None else cam.resolution[0] / 16.0
    win = (opts.win_size, opts.win_size)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, opts.lk_iterations, opts.lk_epsilon)
    pairs = list(zip(imgs[:-1], imgs[1:], strict=True))

    def pyco_flow():
        for prev, img in pairs:
            estimate_flow(prev, img, dt, cam.focal_px, center=cam.center, options=opts)

    def bare():
        for prev, img in pairs:
            pts = cv2.goodFeaturesToTrack(prev, opts.max_corners, opts.quality_level, md, blockSize=opts.block_size)
            if pts is not None:
                cv2.calcOpticalFlowPyrLK(prev, img, pts, None, winSize=win, maxLevel=opts.max_level, criteria=crit)

    best = {"pyco": math.inf, "opencv": math.inf}
    for _ in range(repeats):
        for name, fn in (("pyco", pyco_flow), ("opencv", bare)):
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], (time.perf_counter() - t0) / len(pairs))
    return {
        "pyco_s_per_frame": best["pyco"],
        "opencv_s_per_frame": best["opencv"],
        "ratio": best["pyco"] / best["opencv"],
        "frames": len(pairs),
    }


def run_bench(*, frames: int = 600) -> dict:
    """Run the whole bench; returns the summary and the per-band tables."""
    cv2.setNumThreads(1)
    out: dict[str, Any] = {"fps": {}, "flow_vs_opencv": {}, "bands": {}}
    for res in ((160, 120), (320, 240)):
        out["fps"][f"{res[0]}x{res[1]}"] = frames_per_second(res, frames=frames)
        out["flow_vs_opencv"][f"{res[0]}x{res[1]}"] = flow_vs_opencv(res, frames=frames)
    rows = accuracy_cases((160, 120))
    sel, n_all = select(rows, SUMMARY_Z[0], SUMMARY_Z[1], SUMMARY_THETA)
    out["theta_z"] = error_stats(sel[:, 1], sel[:, 3])
    out["theta_x"] = error_stats(sel[:, 2], sel[:, 4])
    out["valid"] = len(sel) / n_all if n_all else 0.0
    # the discrete relation: the other candidates, from the same scale ratios s = 1 - theta_z dt
    allv, _ = select(rows, SUMMARY_Z[0], SUMMARY_Z[1], 0.5)
    dt = 1.0 / FRAME_RATE
    s = 1.0 - allv[:, 3] * dt
    # relative error at theta_z = -0.5 and +0.5 (the candidates differ by even powers of theta_z,
    # which the gain bias sum(e theta)/sum(theta^2) cannot see)
    out["relations"] = {}
    for name, fn in (
        ("(1 - s)/dt", lambda s: (1.0 - s) / dt),
        ("-ln(s)/dt", lambda s: -np.log(s) / dt),
        ("(1/s - 1)/dt", lambda s: (1.0 / s - 1.0) / dt),
    ):
        est = fn(s)
        out["relations"][name] = tuple(float(np.mean(est[allv[:, 1] == th]) / th - 1.0) for th in (-0.5, 0.5))
    for theta_max in (SUMMARY_THETA, 0.5):
        for lo, hi in BANDS + ((HEIGHTS[0], HEIGHTS[-1]),):
            s, n = select(rows, lo, hi, theta_max, closed=hi == HEIGHTS[-1])
            out["bands"][(theta_max, lo, hi)] = {
                "valid": len(s) / n if n else 0.0,
                "theta_z": error_stats(s[:, 1], s[:, 3]),
                "theta_x": error_stats(s[:, 2], s[:, 4]),
            }
    return out
