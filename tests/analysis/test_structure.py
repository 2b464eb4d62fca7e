"""g(r) with edge correction, outer radius, packing fraction, Voronoi volumes, asphericity."""

import math

import numpy as np
import pytest

from activetissue.analysis.structure import (
    asphericity,
    hull_depth,
    outer_radius,
    packing_fraction,
    pair_correlation,
    voronoi_volumes,
)
from activetissue.errors import UserError


def uniform_ball(n: int, radius: float, dim: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-radius, radius, size=(4 * n, dim))
    return pts[np.sum(pts**2, axis=1) < radius**2][:n]


def fcc_ball(radius: float, nn: float = 1.0, seed: int = 0) -> np.ndarray:
    """FCC lattice points within ``radius``, nearest-neighbour distance ``nn``, turned at random."""
    a = nn * math.sqrt(2.0)
    m = int(radius / a) + 2
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    cells = np.stack(np.meshgrid(*[np.arange(-m, m + 1)] * 3, indexing="ij"), -1).reshape(-1, 3)
    pts = (cells[:, None, :] + base[None]).reshape(-1, 3) * a
    pts = pts[np.sum(pts**2, axis=1) <= radius**2]
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return pts @ q.T


def test_ideal_gas_in_a_sphere_has_g_equal_to_1_at_all_r():
    pts = uniform_ball(20000, 10.0, 3, seed=1)
    gr = pair_correlation(pts, 2.5, dr=0.1)
    expected = gr.n_reference * gr.density * np.diff(4 / 3 * np.pi * gr.edges**3)
    assert np.all(np.abs(gr.g - 1) < 4.5 / np.sqrt(expected) + 0.005)
    assert np.mean(gr.g[10:]) == pytest.approx(1.0, abs=0.01)
    assert gr.density == pytest.approx(20000 / (4 / 3 * np.pi * 1000), rel=0.02)
    sphere = pair_correlation(pts, 2.5, dr=0.1, surface="sphere")
    assert np.mean(sphere.g[10:]) == pytest.approx(1.0, abs=0.01)
    # Without the edge correction, cells near the surface miss neighbours at large r.
    plain = pair_correlation(pts, 2.5, dr=0.1, surface="none")
    assert plain.g[-1] < 0.9


def test_ideal_gas_in_a_disk():
    pts = uniform_ball(20000, 10.0, 2, seed=2)
    gr = pair_correlation(pts, 2.0, dr=0.1)
    assert np.mean(gr.g[5:]) == pytest.approx(1.0, abs=0.015)


def test_fcc_ball_peaks_at_the_lattice_shells():
    pts = fcc_ball(8.0)
    gr = pair_correlation(pts, 2.6, dr=0.03)
    assert gr.n_reference > 100
    per_ref = gr.counts / gr.n_reference
    # Shells at a·sqrt(n) hold 12, 6, 24, 12, 24, 8 neighbours (n = 1 … 6).
    for n, neighbours in zip(range(1, 7), (12, 6, 24, 12, 24, 8), strict=True):
        k = int(math.sqrt(n) / 0.03)
        assert per_ref[k] == pytest.approx(neighbours, abs=1e-9)
        assert gr.g[k] > 2
    occupied = np.flatnonzero(gr.counts)
    assert len(occupied) == 6
    # Number density of FCC with nearest-neighbour distance 1: 4 / (√2)³. (Counting lattice
    # points in a region bounded by lattice planes is off by a surface term of ~10 %.)
    assert gr.density == pytest.approx(4 / 2**1.5, rel=0.12)


def test_fcc_voronoi_volumes():
    pts = fcc_ball(8.0)
    idx, vols = voronoi_volumes(pts, margin=1.5)
    assert len(idx) > 500
    np.testing.assert_allclose(vols, 2**1.5 / 4, rtol=1e-8)  # a³/4 per FCC site
    assert np.all(hull_depth(pts)[idx] >= 1.5)


def test_packing_fraction_follows_its_definition():
    pts = uniform_ball(50000, 10.0, 3, seed=7)
    radii = np.random.default_rng(7).uniform(0.2, 0.4, len(pts))
    cells = np.sum(4 / 3 * np.pi * radii**3)
    for method in ("hull", "radial"):
        phi = packing_fraction(pts, radii, method)
        # Both estimators find the radius 10 of the ball the centres fill, plus R̄ = 0.3.
        assert phi.outer_radius == pytest.approx(10.3, rel=0.01)
        assert phi.phi == pytest.approx(cells / (4 / 3 * np.pi * 10.3**3), rel=0.03)
        assert phi.error == pytest.approx(3 * phi.phi * radii.mean() / phi.outer_radius)
        assert phi.method == method


def test_packing_fraction_of_a_large_fcc_ball_of_touching_spheres():
    pts = fcc_ball(20.0)
    phi = packing_fraction(pts, 0.5)  # touching spheres: bulk φ = π/√18 = 0.74
    # The outermost half-cells leave gaps at the surface, so φ is a few per cent lower.
    assert 0.94 < phi.phi / (math.pi / math.sqrt(18)) < 1.0
    small = packing_fraction(fcc_ball(8.0), 0.5)
    assert small.phi < phi.phi  # the surface weighs more in a smaller ball


def test_outer_radius_of_a_uniform_ball():
    pts = uniform_ball(5000, 10.0, 3, seed=3)
    assert outer_radius(pts, method="radial") == pytest.approx(10.0, rel=0.02)
    assert outer_radius(pts, method="hull") == pytest.approx(10.0, rel=0.03)
    assert outer_radius(pts, 1.0, method="hull") == pytest.approx(
        outer_radius(pts, method="hull") + 1.0
    )
    with pytest.raises(UserError):
        outer_radius(pts, method="mean")


def test_hull_depth_of_a_cube():
    pts = np.array([[x, y, z] for x in (0, 4) for y in (0, 4) for z in (0, 4)] + [[1, 2, 2]])
    depth = hull_depth(pts.astype(float))
    assert depth[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(depth[:-1], 0.0, atol=1e-12)


def test_pruned_interior_test_agrees_with_exact_depth():
    from activetissue.analysis.structure import _hull, _interior

    pts = uniform_ball(8000, 10.0, 3, seed=8) * np.array([1.4, 1.0, 0.7]) + 3.0
    for margin in (0.5, 2.0, 5.0):
        mask, volume = _interior(pts, _hull(pts), margin)
        np.testing.assert_array_equal(mask, hull_depth(pts) >= margin)
        assert volume > 0


def test_asphericity_of_balls_ellipsoids_and_lines():
    ball = uniform_ball(40000, 1.0, 3, seed=4)
    g = asphericity(ball)
    assert g.relative_anisotropy < 0.002
    assert g.radius_of_gyration == pytest.approx(math.sqrt(3 / 5), rel=0.01)
    ellipsoid = ball * np.array([2.0, 1.0, 1.0])
    g = asphericity(ellipsoid)
    assert g.asphericity == pytest.approx(0.6, rel=0.03)  # λ = (4, 1, 1)/5
    assert g.relative_anisotropy == pytest.approx(0.25, rel=0.03)
    line = np.column_stack([np.linspace(0, 1, 50), np.zeros(50), np.zeros(50)])
    line[:, 1] += 1e-9 * np.arange(50) % 3  # keep it a valid point cloud
    assert asphericity(line).relative_anisotropy == pytest.approx(1.0, rel=1e-6)


def test_bad_inputs_are_user_errors():
    pts = uniform_ball(200, 3.0, 3, seed=5)
    with pytest.raises(UserError, match="inside"):
        pair_correlation(pts, 10.0)
    with pytest.raises(UserError):
        pair_correlation(pts[:3], 1.0)
    with pytest.raises(UserError):
        pair_correlation(np.full((10, 3), np.nan), 1.0)
    with pytest.raises(UserError):
        pair_correlation(pts, 1.0, surface="box")


def test_g_of_r_of_many_points_is_one_far_out():
    # The 100,000-point timing target lives in bench/analysis.py (no wall clock in tests).
    pts = uniform_ball(20000, 17.0, 3, seed=6)  # about one point per unit volume
    gr = pair_correlation(pts, 5.0, dr=0.05)
    assert np.mean(gr.g[20:]) == pytest.approx(1.0, abs=0.02)
