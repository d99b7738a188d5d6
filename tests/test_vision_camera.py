"""Camera model and ground textures: geometry against the pinhole formula."""

import math

import cv2
import numpy as np
import pytest

from pyco.vision import Camera, GroundTexture, Renderer, load_texture, procedural_texture, render


def _dot_texture(n=64, texel=0.1, at=(20, 37)):
    """A dark tile with one bright texel at (row, col) = at."""
    a = np.zeros((n, n))
    a[at] = 255.0
    return GroundTexture.from_array(a, texel)


@pytest.mark.parametrize("dx, dy, z", [(0.0, 0.0, 2.0), (0.4123, -0.27, 2.5), (-0.5, 0.3, 1.7), (0.61, 0.4, 3.0)])
def test_dot_lands_where_the_pinhole_formula_says(dx, dy, z):
    # ground point of the dot: X = col * texel, Y = row * texel; pinhole projection
    # u = cx + f (X - x)/z, v = cy - f (Y - y)/z, f = (W/2)/tan(fov/2), c = ((W-1)/2, (H-1)/2)
    texel, (row, col) = 0.1, (20, 37)
    cam = Camera(resolution=(160, 120), fov_deg=60.0)
    f = 80.0 / math.tan(math.radians(30.0))
    X, Y = col * texel, row * texel
    x, y = X + dx, Y + dy  # camera position near the dot
    u_expect = 79.5 + f * (X - x) / z
    v_expect = 59.5 - f * (Y - y) / z
    img = Renderer(cam, _dot_texture(texel=texel, at=(row, col))).render_float(x, z, y)
    # the bilinear texel is a separable tent, symmetric about the dot: its centroid is the dot
    w = np.clip(img - img.min(), 0, None)
    vv, uu = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    u_c, v_c = (w * uu).sum() / w.sum(), (w * vv).sum() / w.sum()
    assert u_c == pytest.approx(u_expect, abs=0.02)
    assert v_c == pytest.approx(v_expect, abs=0.02)
    # and the brightest pixel is a nearest pixel
    v_max, u_max = np.unravel_index(np.argmax(img), img.shape)
    assert abs(u_max - u_expect) <= 0.5 and abs(v_max - v_expect) <= 0.5


def test_integer_pixel_translation_is_an_exact_image_shift():
    # moving the camera by k ground-sample distances z/f shifts the image by k pixels
    cam = Camera()
    ren = Renderer(cam, procedural_texture(0))
    z = 3.7
    g = z / cam.focal_px
    a = ren.render_float(10.0, z)
    b = ren.render_float(10.0 + 3 * g, z)
    np.testing.assert_allclose(b[:, :-3], a[:, 3:], atol=1e-3)


def test_procedural_texture_has_corners_from_0p3_to_60_m():
    cam = Camera()
    ren = Renderer(cam, procedural_texture(0))
    for z in (0.3, 1.0, 5.0, 20.0, 60.0):
        img = ren.render(1.0, z)
        assert img.std() > 20, z
        pts = cv2.goodFeaturesToTrack(img, 40, 0.01, 10)
        assert pts is not None and len(pts) == 40, z


def test_render_is_deterministic_and_seeded():
    cam = Camera(pixel_noise_std=3.0, exposure=0.01)
    a = render(cam, procedural_texture(1), 0.5, 4.0, vx=1.0, vz=-1.0, rng=np.random.default_rng(7))
    b = render(cam, procedural_texture(1), 0.5, 4.0, vx=1.0, vz=-1.0, rng=np.random.default_rng(7))
    c = render(cam, procedural_texture(1), 0.5, 4.0, vx=1.0, vz=-1.0, rng=np.random.default_rng(8))
    assert a.dtype == np.uint8 and a.shape == (120, 160)
    assert a.tobytes() == b.tobytes()
    assert a.tobytes() != c.tobytes()
    assert procedural_texture(3).layers[0].levels[0].tobytes() != procedural_texture(4).layers[0].levels[0].tobytes()


def test_texture_from_image_file(tmp_path):
    rng = np.random.default_rng(0)
    img = cv2.GaussianBlur(rng.uniform(0, 255, (300, 200)).astype(np.float32), (0, 0), 2)
    img = cv2.normalize(img, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    path = tmp_path / "ground.png"
    cv2.imwrite(str(path), img)
    tex = load_texture(path, extent=8.0)
    (layer,) = tex.layers
    h, w = layer.levels[0].shape
    assert (w, h) == (256, 256)  # resampled to powers of two
    assert tex.mean == pytest.approx(img.mean(), abs=1.0)
    assert layer.texel * w == pytest.approx(8.0)  # the ground extent is kept


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(resolution=(-160, 120)), "resolution"),
        (dict(resolution=(160,)), "resolution"),
        (dict(fov_deg=0.0), "fov_deg"),
        (dict(fov_deg=180.0), "fov_deg"),
        (dict(pixel_noise_std=-1.0), "pixel_noise_std"),
        (dict(exposure=-0.01), "exposure"),
    ],
)
def test_bad_camera_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Camera(**kwargs)


def test_missing_texture_file_names_the_path(tmp_path):
    path = tmp_path / "no_such_texture.png"
    with pytest.raises(ValueError, match="no_such_texture.png"):
        load_texture(path, extent=10.0)


def test_render_needs_positive_height():
    with pytest.raises(ValueError, match="height"):
        render(Camera(), procedural_texture(0), 0.0, 0.0)
