"""CameraObserver through the master's step interface."""

import math

import cv2
import numpy as np
import pytest

from pyco.components.base import Component
from pyco.vision.component import CameraObserver

FPS = 30.0


def _descent(n, z0=12.0, theta_z=-0.2, vx=0.8):
    """Exponential descent (constant theta_z) with a constant horizontal speed."""
    for k in range(n):
        t = k / FPS
        z = z0 * math.exp(theta_z * t)
        yield t, (vx * t, z, vx, theta_z * z)


def _run(cam, n, **kw):
    cam.reset()
    return [(t, u, tuple(cam.step(t, u))) for t, u in _descent(n, **kw)]


def test_interface():
    cam = CameraObserver("cam", 1 / FPS)
    assert isinstance(cam, Component)
    assert cam.inputs == ("x", "z", "vx", "vz")
    assert cam.outputs == ("theta_z", "theta_x", "tracked", "inlier_ratio", "residual", "valid")
    assert [cam.units[o] for o in cam.outputs] == ["1/s", "1/s", "1", "1", "1", "1"]
    assert tuple(cam.initial_outputs()) == (0.0,) * 6


@pytest.mark.parametrize("prime", [False, True])
def test_tracks_theta_along_a_descent(prime):
    cam = CameraObserver("cam", 1 / FPS, prime=prime)
    out = _run(cam, 45)
    if not prime:
        assert out[0][2] == (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # first frame: no estimate
    # primed: the first frame is compared with one rendered a period earlier
    for t, (_x, z, vx, vz), y in out[0 if prime else 1 :]:
        assert y[5] == 1.0
        # truth at the frame instant; tolerance: the constant-velocity relation is exact and
        # the exponential descent changes vz/z by theta_z**2 dt = 0.0013 1/s over a frame
        assert y[0] == pytest.approx(vz / z, abs=0.01), t
        assert y[1] == pytest.approx(vx / z, abs=0.01), t
        assert y[2] >= 20 and 0 < y[3] <= 1 and 0 < y[4] < 0.2
        assert all(math.isfinite(v) for v in y)


def test_corner_reuse_also_tracks_theta():
    cam = CameraObserver("cam", 1 / FPS, redetect_below=25)
    for _t, (_x, z, vx, vz), y in _run(cam, 30)[1:]:
        assert y[0] == pytest.approx(vz / z, abs=0.01)
        assert y[1] == pytest.approx(vx / z, abs=0.01)


def test_seeded_runs_are_byte_identical():
    kw = dict(pixel_noise_std=2.0, exposure=0.005, seed=5, texture_seed=2)
    a = CameraObserver("a", 1 / FPS, **kw)
    b = CameraObserver("b", 1 / FPS, **kw)
    ra, rb = _run(a, 12), _run(b, 12)
    assert [r[2] for r in ra] == [r[2] for r in rb]
    assert a.last_image.tobytes() == b.last_image.tobytes()
    # reset restores the initial state: the same run again
    assert [r[2] for r in _run(a, 12)] == [r[2] for r in ra]
    c = CameraObserver("c", 1 / FPS, **{**kw, "seed": 6})
    _run(c, 12)
    assert c.last_image.tobytes() != a.last_image.tobytes()


def test_motion_blur_still_tracks_theta():
    # a 10 ms exposure smears the image by ~1 px; the frame then shows the scene at mid-exposure,
    # where vz/z differs from the value at the frame instant by theta_z**2 * 5 ms = 2e-4 1/s
    cam = CameraObserver("cam", 1 / FPS, exposure=0.01)
    sharp = CameraObserver("sharp", 1 / FPS)
    out = _run(cam, 10)
    _run(sharp, 10)
    assert cam.last_image.tobytes() != sharp.last_image.tobytes()
    for _t, (_x, z, vx, vz), y in out[1:]:
        assert y[5] == 1.0
        assert y[0] == pytest.approx(vz / z, abs=0.01)
        assert y[1] == pytest.approx(vx / z, abs=0.01)


def test_no_ground_holds_the_last_estimate():
    cam = CameraObserver("cam", 1 / FPS)
    out = _run(cam, 5)
    last = out[-1][2]
    y = tuple(cam.step(5 / FPS, (0.0, 0.0, 0.0, -1.0)))  # touchdown: z = 0
    assert y == (last[0], last[1], 0.0, 0.0, 0.0, 0.0)
    y = tuple(cam.step(6 / FPS, (0.0, float("nan"), 0.0, 0.0)))
    assert y[:2] == last[:2] and y[5] == 0.0
    y = tuple(cam.step(7 / FPS, (0.0, 5.0, 0.0, 0.0)))  # first frame again: no pair yet
    assert y[5] == 0.0 and y[:2] == last[:2]


def test_textureless_file_gives_no_estimate(tmp_path):
    path = tmp_path / "flat.png"
    cv2.imwrite(str(path), np.full((64, 64), 90, np.uint8))
    cam = CameraObserver("cam", 1 / FPS, texture=str(path))
    for _, _, y in _run(cam, 4):
        assert y == (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def test_image_file_texture_tracks_theta(tmp_path):
    rng = np.random.default_rng(0)
    img = cv2.GaussianBlur(rng.uniform(0, 255, (512, 512)).astype(np.float32), (0, 0), 1.5)
    img = cv2.normalize(img, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    path = tmp_path / "gravel.png"
    cv2.imwrite(str(path), img)
    cam = CameraObserver("cam", 1 / FPS, texture=path, texture_extent=20.0)
    for _t, (_x, z, vx, vz), y in _run(cam, 10, z0=4.0)[1:]:
        assert y[5] == 1.0
        assert y[0] == pytest.approx(vz / z, abs=0.01)
        assert y[1] == pytest.approx(vx / z, abs=0.01)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(resolution=(-160, 120)), "resolution"),
        (dict(resolution=(160, 0)), "resolution"),
        (dict(fov_deg=0), "fov_deg"),
        (dict(fov_deg=190.0), "fov_deg"),
        (dict(max_corners=10, min_corners=20), "min_corners"),
        (dict(texture="/nonexistent/dir/ground_tex.png"), "/nonexistent/dir/ground_tex.png"),
        (dict(pixel_noise_std=-1), "pixel_noise_std"),
    ],
)
def test_bad_options_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CameraObserver("cam", 1 / FPS, **kwargs)


def test_unknown_option_is_an_error():
    with pytest.raises(TypeError, match="win_sise"):
        CameraObserver("cam", 1 / FPS, win_sise=11)
