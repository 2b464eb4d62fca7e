"""Hull aspect ratio (3D and 2D), circle fits, profiles and image segmentation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from skimage.draw import disk, ellipse

from activetissue.analysis.shape import (
    azimuthal_profile,
    contact_radius,
    fit_aspect_ratio,
    fit_circle,
    fit_profile_circle,
    hull_aspect_ratio,
    mask_aspect_ratio,
    projected_aspect_ratio,
    segment_aggregate,
)
from activetissue.errors import UserError


def _sphere(n: int, rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1)[:, None]


def _ball(n: int, rng: np.random.Generator) -> np.ndarray:
    return _sphere(n, rng) * rng.uniform(0, 1, (n, 1)) ** (1 / 3)


def test_sphere_ellipsoid_and_two_balls():
    rng = np.random.default_rng(0)
    s = _sphere(4000, rng)
    h = hull_aspect_ratio(s)
    # Major -> 2 (diameter); minor -> 2 x inscribed radius of the polyhedral hull (< 1).
    assert h.major == pytest.approx(2.0, abs=5e-3)
    assert 0.97 < h.minor / 2 < 1.0
    assert h.aspect_ratio == pytest.approx(1.0, abs=0.03)
    # Ellipsoid a:b:b (and a:b:c) -> a/b (a/c).
    assert hull_aspect_ratio(s * [2.0, 1.0, 1.0]).aspect_ratio == pytest.approx(2.0, rel=0.03)
    assert hull_aspect_ratio(s * [3.0, 2.0, 1.5]).aspect_ratio == pytest.approx(2.0, rel=0.03)
    # Two touching unit balls: major 4, minor 2 (the largest ball about the contact point).
    b = np.concatenate([_sphere(4000, rng), _ball(2000, rng)])
    two = np.concatenate([b - np.array([1.0, 0, 0]), b + np.array([1.0, 0, 0])])
    h2 = hull_aspect_ratio(two)
    assert h2.major == pytest.approx(4.0, abs=0.02)
    assert h2.aspect_ratio == pytest.approx(2.0, rel=0.04)
    # The axes are reported consistently.
    assert np.linalg.norm(h2.major_ends[0] - h2.major_ends[1]) == pytest.approx(h2.major)
    assert 2 * np.linalg.norm(h2.minor_foot - h2.centre) == pytest.approx(h2.minor)


def test_hull_by_hand_square_and_rectangle():
    # Square of side 2 centred at 0: major = diagonal 2√2, minor = 2 -> AR √2.
    sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [0, 0]], float)
    h = hull_aspect_ratio(sq)
    assert h.major == pytest.approx(2 * math.sqrt(2))
    assert h.minor == pytest.approx(2.0)
    # Off-centre centre: the inscribed circle shrinks to the nearest edge.
    assert hull_aspect_ratio(sq, centre=np.array([0.5, 0.0])).minor == pytest.approx(1.0)
    with pytest.raises(UserError, match="centre"):
        hull_aspect_ratio(sq, centre=np.array([3.0, 0.0]))
    with pytest.raises(UserError, match="degenerate"):
        hull_aspect_ratio(np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0.0]]))


def test_projected_aspect_ratio():
    rng = np.random.default_rng(1)
    pts = _sphere(3000, rng) * [2.0, 1.0, 0.5]
    assert projected_aspect_ratio(pts, view_axis=2).aspect_ratio == pytest.approx(2.0, rel=0.02)
    assert projected_aspect_ratio(pts, view_axis=1).aspect_ratio == pytest.approx(4.0, rel=0.02)
    assert projected_aspect_ratio(pts, view_axis=0).aspect_ratio == pytest.approx(2.0, rel=0.02)


def _image(shape=(240, 320)) -> np.ndarray:
    return np.zeros(shape)


@pytest.mark.parametrize("polarity", ["bright", "dark", "auto"])
def test_images_disk_ellipse_two_disks(polarity):
    rng = np.random.default_rng(2)

    def render(img):
        img = img + rng.normal(0, 0.15, img.shape)
        if polarity == "dark" or (polarity == "auto" and rng.uniform() < 0.5):
            img = 1.0 - img  # dark aggregate on a bright background
            return img, "dark" if polarity == "dark" else "auto"
        return img, polarity

    img = _image()
    img[disk((120, 160), 60)] = 1.0
    im, pol = render(img)
    m = segment_aggregate(im, polarity=pol)
    assert m.sum() == pytest.approx(math.pi * 60**2, rel=0.03)
    assert mask_aspect_ratio(m).aspect_ratio == pytest.approx(1.0, abs=0.03)

    img = _image()
    img[ellipse(120, 160, 40, 90)] = 1.0  # semi-axes: 40 rows, 90 columns
    im, pol = render(img)
    h = mask_aspect_ratio(segment_aggregate(im, polarity=pol), pixel_size=0.5)
    assert h.aspect_ratio == pytest.approx(90 / 40, rel=0.03)
    assert h.major == pytest.approx(0.5 * 180, rel=0.02)  # pixel size applied

    img = _image()
    for c in (120, 200):  # two disks of radius 45, centres 80 apart
        img[disk((120, c), 45)] = 1.0
    im, pol = render(img)
    h = mask_aspect_ratio(segment_aggregate(im, polarity=pol))
    # Stadium hull: major = 80 + 2*45, minor = 2*45 (circle about the centroid).
    assert h.aspect_ratio == pytest.approx(170 / 90, rel=0.03)


def test_segmentation_keeps_largest_component_and_fills_holes():
    img = _image()
    img[disk((120, 160), 50)] = 1.0
    img[disk((120, 160), 15)] = 0.0  # a hole
    img[disk((20, 20), 8)] = 1.0  # debris
    m = segment_aggregate(img, sigma=1.0, polarity="bright")
    assert not m[20, 20]
    assert m[120, 160]
    assert m.sum() == pytest.approx(math.pi * 50**2, rel=0.03)
    assert not segment_aggregate(np.ones((50, 50))).any()
    with pytest.raises(UserError, match="polarity"):
        segment_aggregate(img, polarity="sideways")


def test_circle_fit_and_profile():
    rng = np.random.default_rng(4)
    phi = rng.uniform(-1.0, 1.0, 40)
    x, y = 1.5 + 7.0 * np.cos(phi), -2.0 + 7.0 * np.sin(phi)
    xc, yc, r, rms = fit_circle(x + rng.normal(0, 1e-3, 40), y)
    assert (xc, yc, r) == pytest.approx((1.5, -2.0, 7.0), abs=0.01)
    assert rms < 2e-3
    # Profile circle: R1 = r_c + R2, radius at the equator = R1.
    z = np.linspace(-5, 5, 11)
    prof = -1.2 + np.sqrt(10.1**2 - z**2)  # the paper's R2 = 10.1, R1 = 8.9
    pc = fit_profile_circle(z, prof)
    assert pc.R2 == pytest.approx(10.1, rel=1e-6)
    assert pc.R1 == pytest.approx(8.9, rel=1e-6)
    assert pc.radius_at(7.73) == pytest.approx(-1.2 + math.sqrt(10.1**2 - 7.73**2), rel=1e-6)


def test_azimuthal_profile_of_a_cylinder_and_contact_radius():
    # Points on a cylinder of radius 4 (plus interior points): r(z) = 4 in every bin.
    rng = np.random.default_rng(5)
    n = 4000
    th = rng.uniform(0, 2 * np.pi, n)
    rad = np.where(rng.uniform(size=n) < 0.5, 4.0, rng.uniform(0, 4.0, n))
    pts = np.column_stack([rad * np.cos(th), rad * np.sin(th), rng.uniform(-3, 3, n)])
    prof = azimuthal_profile(pts, np.linspace(-3, 3, 7), sectors=8)
    assert np.allclose(prof, 4.0, atol=0.02)
    env = azimuthal_profile(pts, np.linspace(-3, 3, 7), radii=np.full(n, 1.0), mode="envelope")
    assert np.allclose(env, 5.0, atol=0.05)
    # Uniform disc of radius 5: sqrt(2 <rho^2>) = 5.
    r = 5.0 * np.sqrt(rng.uniform(size=20000))
    a = rng.uniform(0, 2 * np.pi, r.size)
    assert contact_radius(np.column_stack([r * np.cos(a), r * np.sin(a)]), (0, 0)) == (
        pytest.approx(5.0, rel=0.01)
    )


def test_fit_aspect_ratio_recovers_decay():
    rng = np.random.default_rng(6)
    t = np.linspace(0, 2000, 201)
    ar = 1.1 + 0.8 * np.exp(-t / 400.0) + rng.normal(0, 0.01, t.size)
    f = fit_aspect_ratio(t, ar, t0=0.0, bootstrap=50)
    assert f.converged
    assert abs(f.tau - 400.0) < 3 * f.tau_error
    assert abs(f.plateau - 1.1) < 3 * f.plateau_error


def test_cap_heights_and_rest_orientation():
    # A ball of cells with one cell dangling 3 R below: the robust bottom ignores it
    # (moves by at most 1/8 of its protrusion), and the rest orientation turns it away.
    from activetissue.analysis.shape import cap_heights, rest_orientation

    rng = np.random.default_rng(8)
    pts = _ball(600, rng) * 6.0
    radii = np.ones(len(pts))
    top0, bottom0 = cap_heights(pts, radii)
    k = int(np.argmin(pts[:, 2]))
    pts[k] = [0.0, 0.0, pts[:, 2].min() - 3.0]
    top, bottom = cap_heights(pts, radii)
    assert top == pytest.approx(top0)
    assert bottom0 - 3.0 / 8 - 1e-9 <= bottom <= bottom0 + 1e-9
    rot = rest_orientation(pts, radii)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) == pytest.approx(1.0)

    def poke(p):
        return cap_heights(p, radii)[1] - (p[:, 2] - radii).min()

    assert poke(pts @ rot.T) < 0.5 < poke(pts)


def _ball_at(n: int, radius: float, centre, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    return np.asarray(centre) + u * radius * rng.uniform(0, 1, (n, 1)) ** (1 / 3)


def test_fusion_geometry_of_two_touching_balls():
    from activetissue.analysis.shape import fusion_geometry, neck_radius

    a = _ball_at(2000, 5.0, [-5.0, 0, 0], 1)
    b = _ball_at(2000, 5.0, [5.0, 0, 0], 2)
    pos = np.concatenate([a, b])
    labels = np.repeat([0, 1], 2000)
    g = fusion_geometry(pos, labels)
    assert g.centre_distance == pytest.approx(10.0, abs=0.2)
    assert g.crossed_fraction == 0.0
    assert g.gyration_aspect_ratio > 1.5
    # touching balls: the mid-plane cuts only their tips, a small neck
    assert g.neck_radius < 4.5  # tips cut by the ±1 R band, plus one cell radius
    one = _ball_at(4000, 6.3, [0, 0, 0], 3)
    assert neck_radius(one, np.array([-3.0, 0, 0]), np.array([3.0, 0, 0])) > 5.0
    with pytest.raises(UserError):
        fusion_geometry(pos, np.zeros(len(pos)))


def test_classify_fusion_tells_rounding_from_inter_diffusion():
    from activetissue.analysis.shape import classify_fusion

    t = np.linspace(0, 1, 50)
    fused = classify_fusion(2.0 - 0.8 * t, 10 - 4 * t, 3 + 3 * t, 0.2 * t)
    assert fused.verdict == "fusion" and fused.aspect_ratio_change < 0
    mixed = classify_fusion(np.full(50, 2.8), 10 - 1 * t, np.full(50, 5.0), 0.1 * t)
    assert mixed.verdict == "inter-diffusion"
    still = classify_fusion(np.full(50, 2.8), np.full(50, 10.0), np.full(50, 5.0), np.zeros(50))
    assert still.verdict == "neither" and "hull AR" in still.reason
