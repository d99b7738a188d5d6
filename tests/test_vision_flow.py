"""Optical-flow estimate of theta_z = vz/z and theta_x = vx/z against the analytic truth."""

import numpy as np
import pytest

from pyco.vision import Camera, FlowOptions, GroundTexture, Renderer, estimate_flow, procedural_texture

DT = 1.0 / 30.0
#: tolerance on theta (1/s) for one noise-free frame pair at 160 x 120
TOL = 0.01


@pytest.fixture(scope="module")
def renderer():
    return Renderer(Camera(), procedural_texture(0))


def _pair(ren, x, z, vx, vz, dt=DT):
    """Frames at t - dt and t for constant velocity; the newer frame at (x, z)."""
    return ren.render(x - vx * dt, z - vz * dt), ren.render(x, z)


@pytest.mark.parametrize("z", [0.8, 5.0, 40.0])
@pytest.mark.parametrize("theta_z, theta_x", [(-0.25, 0.15), (0.3, -0.1), (-0.05, 0.0)])
def test_known_velocity_gives_vz_over_z(renderer, z, theta_z, theta_x):
    vz, vx = theta_z * z, theta_x * z
    prev, img = _pair(renderer, 12.3, z, vx, vz)
    est = estimate_flow(prev, img, DT, renderer.camera.focal_px)
    assert est.valid
    assert est.theta_z == pytest.approx(vz / z, abs=TOL)
    assert est.theta_x == pytest.approx(vx / z, abs=TOL)
    assert est.tracked >= 30 and est.inlier_ratio > 0.7
    assert est.scale == pytest.approx((z - vz * DT) / z, abs=TOL * DT)


def test_no_motion_gives_zero(renderer):
    prev, img = _pair(renderer, 3.0, 7.0, 0.0, 0.0)
    est = estimate_flow(prev, img, DT, renderer.camera.focal_px)
    assert est.valid
    assert abs(est.theta_z) < 1e-3 and abs(est.theta_x) < 1e-3


def test_no_motion_with_pixel_noise_gives_about_zero():
    ren = Renderer(Camera(pixel_noise_std=2.0), procedural_texture(0))
    rng = np.random.default_rng(0)
    a, b = ren.render(3.0, 7.0, rng=rng), ren.render(3.0, 7.0, rng=rng)
    est = estimate_flow(a, b, DT, ren.camera.focal_px)
    assert est.valid
    assert abs(est.theta_z) < TOL and abs(est.theta_x) < TOL


def test_textureless_ground_gives_no_estimate():
    flat = GroundTexture.from_array(np.full((8, 8), 100.0), 0.1)
    ren = Renderer(Camera(), flat)
    prev, img = _pair(ren, 0.0, 3.0, 0.5, -1.0)
    est = estimate_flow(prev, img, DT, ren.camera.focal_px)
    assert not est.valid
    assert (est.theta_z, est.theta_x, est.inlier_ratio, est.residual) == (0.0, 0.0, 0.0, 0.0)


def test_linear_flow_fit_rejects_outliers(renderer):
    # a corner tracked to a wrong place must not move the estimate
    from pyco.vision import fit_flow_field

    rng = np.random.default_rng(1)
    c = np.array(renderer.camera.center)
    p0 = rng.uniform([5, 5], [155, 115], (40, 2))
    s, shift = 1.01, np.array([0.7, -0.3])
    p1 = c + s * (p0 - c) + shift + rng.normal(0, 0.02, p0.shape)
    p1[:4] += [[3.0, 0.0], [0.0, -4.0], [2.0, 2.0], [-5.0, 1.0]]
    coef, inl, rms = fit_flow_field(p0, p1, tuple(c), FlowOptions())
    assert not inl[:4].any() and inl[4:].mean() > 0.9
    np.testing.assert_allclose(coef[0], shift, atol=0.02)
    np.testing.assert_allclose(np.diag(coef[1:]), [s - 1, s - 1], atol=5e-4)
    np.testing.assert_allclose([coef[1, 1], coef[2, 0]], [0, 0], atol=5e-4)
    assert rms < 0.05


def test_estimate_is_deterministic(renderer):
    prev, img = _pair(renderer, 1.0, 4.0, 0.4, -0.8)
    a = estimate_flow(prev, img, DT, renderer.camera.focal_px)
    b = estimate_flow(prev, img, DT, renderer.camera.focal_px)
    assert (a.theta_z, a.theta_x, a.tracked, a.residual) == (b.theta_z, b.theta_x, b.tracked, b.residual)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(max_corners=0), "max_corners"),
        (dict(min_corners=50), "min_corners"),
        (dict(fb_max=-1.0), "fb_max"),
        (dict(win_size=2), "win_size"),
    ],
)
def test_bad_flow_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FlowOptions(**kwargs)
