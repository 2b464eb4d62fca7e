"""Forces against hand calculations and a brute-force O(N²) reference."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from activetissue.model.integrator import Engine
from activetissue.model.parameters import RING_POINTS, ModelParameters
from activetissue.model.state import Tissue
from tests.model.reference import forces as reference_forces
from tests.model.reference import ring_point

PASSIVE = {"active_force": 0.0, "persistence_time": 0.07}


def contact_forces(pos, radii, adhesion, **kw):
    params = ModelParameters(adhesion=adhesion, **PASSIVE, **kw)
    return Engine(Tissue(np.array(pos, float), np.array(radii, float)), params).compute_forces()


def test_two_spheres_repulsive():
    # d = 1.5, R = 1, 1: δ = 0.5 > Γ = 0.04 → push apart with 0.46 each.
    f = contact_forces([[0, 0, 0], [1.5, 0, 0]], [1, 1], 0.04)
    np.testing.assert_allclose(f, [[-0.46, 0, 0], [0.46, 0, 0]], atol=1e-14)


def test_two_spheres_attractive_within_adhesion():
    # d = 1.98: δ = 0.02 < Γ = 0.04 → "snap to contact" attraction of 0.02.
    f = contact_forces([[0, 0, 0], [0, 1.98, 0]], [1, 1], 0.04)
    np.testing.assert_allclose(f, [[0, 0.02, 0], [0, -0.02, 0]], atol=1e-14)


def test_two_spheres_hertz_by_hand():
    # d = 1.5: δ = 0.5, Hertz DMT repulsion δ^{3/2} − Γ = 0.35355… − 0.04 each way.
    f = contact_forces([[0, 0, 0], [1.5, 0, 0]], [1, 1], 0.04, contact_law="hertz")
    mag = 0.5**1.5 - 0.04
    np.testing.assert_allclose(f, [[-mag, 0, 0], [mag, 0, 0]], atol=1e-13)
    # δ = 0.09 < Γ^{2/3} ≈ 0.117: the same constant adhesion wins, the pair attracts.
    f = contact_forces([[0, 0, 0], [0, 1.91, 0]], [1, 1], 0.04, contact_law="hertz")
    mag = 0.09**1.5 - 0.04
    assert mag < 0
    np.testing.assert_allclose(f, [[0, -mag, 0], [0, mag, 0]], atol=1e-13)


@pytest.mark.parametrize("law", ["harmonic", "hertz"])
def test_contact_force_is_minus_energy_gradient(law):
    pos, radii = _random_cluster(5, 30, 5.0)
    params = ModelParameters(adhesion=0.04, **PASSIVE, contact_law=law)
    sim = Engine(Tissue(pos, radii), params)
    f = sim.compute_forces()
    h = 1e-6
    for i, axis in [(0, 0), (7, 1), (19, 2)]:
        energies = []
        for sign in (1, -1):
            moved = pos.copy()
            moved[i, axis] += sign * h
            energies.append(Engine(Tissue(moved, radii), params).contact_energy())
        assert -(energies[0] - energies[1]) / (2 * h) == pytest.approx(f[i, axis], abs=1e-6)


def test_two_spheres_separated():
    f = contact_forces([[0, 0, 0], [0, 0, 2.01]], [1, 1], 0.04)
    assert np.all(f == 0.0)


def test_polydisperse_pair_along_diagonal():
    # R = 0.95 and 1.05, d = √3·0.9 ≈ 1.5588: δ = 2 − 1.5588; F = (δ − Γ) along n.
    d = np.sqrt(3) * 0.9
    delta = 2.0 - d
    n = np.ones(3) / np.sqrt(3)
    f = contact_forces([[0, 0, 0], [0.9, 0.9, 0.9]], [0.95, 1.05], 0.1)
    np.testing.assert_allclose(f[0], -(delta - 0.1) * n, atol=1e-14)
    np.testing.assert_allclose(f[1], (delta - 0.1) * n, atol=1e-14)


def test_three_spheres_superpose():
    # Middle sphere pushed by both neighbours; a chain along x with d = 1.8 and 1.9.
    pos = [[0, 0, 0], [1.8, 0, 0], [3.7, 0, 0]]
    f = contact_forces(pos, [1, 1, 1], 0.0)
    np.testing.assert_allclose(f[:, 0], [-0.2, 0.2 - 0.1, 0.1], atol=1e-14)
    np.testing.assert_allclose(f[:, 1:], 0.0, atol=1e-15)


def test_three_spheres_triangle_polydisperse():
    # Equilateral triangle of side 1.9 with radii 1, 1, 1.05: each pair δ by hand.
    s = 1.9
    pos = np.array([[0, 0, 0], [s, 0, 0], [s / 2, s * np.sqrt(3) / 2, 0]])
    radii = np.array([1.0, 1.0, 1.05])
    g = 0.04
    expected = np.zeros((3, 3))
    for i, j in [(0, 1), (0, 2), (1, 2)]:
        n = (pos[j] - pos[i]) / s
        delta = radii[i] + radii[j] - s
        expected[i] -= (delta - g) * n
        expected[j] += (delta - g) * n
    np.testing.assert_allclose(contact_forces(pos, radii, g), expected, atol=1e-14)


def test_ring_point_on_both_surfaces_and_unit_direction():
    rng = np.random.default_rng(3)
    for _ in range(200):
        ri = rng.normal(size=3)
        Ri, Rj = rng.uniform(0.9, 1.1, 2)
        u = rng.normal(size=3)
        rj = ri + rng.uniform(0.3, Ri + Rj - 1e-3) * u / np.linalg.norm(u)
        th = rng.uniform(0, 2 * np.pi)
        p, _, _ = ring_point(ri, rj, Ri, Rj, np.cos(th), np.sin(th))
        if abs(np.linalg.norm(rj - ri) ** 2 + Ri**2 - Rj**2) > 2 * np.linalg.norm(rj - ri) * Ri:
            continue  # one sphere inside the other: no ring
        assert np.linalg.norm(p - ri) == pytest.approx(Ri, abs=1e-12)
        assert np.linalg.norm(p - rj) == pytest.approx(Rj, abs=1e-12)


@pytest.mark.parametrize("ring", RING_POINTS)
def test_kernel_active_direction_is_unit_and_on_ring(ring):
    # One pair; the active force on the puller has magnitude |σξ| and points at the ring.
    pos = np.array([[0.1, -0.2, 0.3], [1.2, 0.5, -0.4]])
    radii = np.array([1.0, 1.04])
    params = ModelParameters(
        adhesion=0.0,
        active_force=0.88,
        persistence_time=0.07,
        active_scope="per_pair",
        ring_point=ring,
    )
    sim = Engine(Tissue(pos, radii), params, seed=5)
    f = sim.compute_forces()
    draws = sim.active_draws()
    d = pos[1] - pos[0]
    dist = np.linalg.norm(d)
    contact = -(radii.sum() - dist) * d / dist
    active = f[0] - contact
    amp = draws["amplitude"][0]
    assert np.linalg.norm(active) == pytest.approx(abs(amp), rel=1e-12)
    if ring == "persistent":
        u = draws["direction"][0]
        assert np.linalg.norm(u) == pytest.approx(1.0, abs=1e-12)
        p, _, _ = ring_point(pos[0], pos[1], radii[0], radii[1], u)
    else:
        p, _, _ = ring_point(pos[0], pos[1], radii[0], radii[1], draws["cos"][0], draws["sin"][0])
    centre = pos[0] if amp > 0 else pos[1]
    direction = (p - centre) / np.linalg.norm(p - centre)
    np.testing.assert_allclose(active, amp * direction, atol=1e-12)


def _random_cluster(seed, n, spread):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, spread, size=(n, 3))
    radii = rng.triangular(0.95, 1.0, 1.05, size=n)
    return pos, radii


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31),
    n=st.integers(2, 60),
    density=st.floats(0.3, 1.5),
    adhesion=st.floats(0.0, 0.2),
    scope=st.sampled_from(["per_pair", "per_cell"]),
    law=st.sampled_from(["harmonic", "hertz"]),
    ring=st.sampled_from(RING_POINTS),
)
def test_cell_list_matches_brute_force_free(seed, n, density, adhesion, scope, law, ring):
    spread = (4 / 3 * np.pi * n / density) ** (1 / 3)
    pos, radii = _random_cluster(seed, n, spread)
    params = ModelParameters(
        adhesion=adhesion,
        active_force=0.7,
        persistence_time=0.07,
        active_scope=scope,
        contact_law=law,
        ring_point=ring,
    )
    sim = Engine(Tissue(pos, radii), params, seed=seed)
    f = sim.compute_forces()
    draws = sim.active_draws()
    if scope == "per_pair":
        ref = reference_forces(pos, radii, adhesion, draws=draws, law=law)
    else:
        ref = reference_forces(pos, radii, adhesion, per_cell=draws, law=law)
    np.testing.assert_allclose(f, ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("ring", RING_POINTS)
@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), n=st.integers(10, 80), box=st.floats(6.5, 12.0))
def test_cell_list_matches_brute_force_periodic(ring, seed, n, box):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-box, 2 * box, size=(n, 3))  # unwrapped images too
    radii = rng.triangular(0.95, 1.0, 1.05, size=n)
    params = ModelParameters(
        adhesion=0.04,
        active_force=0.88,
        persistence_time=0.07,
        active_scope="per_pair",
        boundary="periodic",
        box_length=box,
        ring_point=ring,
    )
    sim = Engine(Tissue(pos, radii), params, seed=seed)
    f = sim.compute_forces()
    ref = reference_forces(pos, radii, 0.04, draws=sim.active_draws(), box=box)
    np.testing.assert_allclose(f, ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("scope", ["per_pair", "per_cell"])
def test_total_force_vanishes_and_centre_of_mass_is_fixed(scope):
    pos, radii = _random_cluster(11, 150, 8.5)
    params = ModelParameters(
        adhesion=0.04, active_force=0.88, persistence_time=0.07, active_scope=scope
    )
    sim = Engine(Tissue(pos, radii), params, seed=2)
    com0 = sim.positions.mean(axis=0)
    for _ in range(60):
        sim.advance(1)
        assert np.abs(sim.force.sum(axis=0)).max() < 1e-11
    np.testing.assert_allclose(sim.positions.mean(axis=0), com0, atol=1e-12)
