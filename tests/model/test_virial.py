"""The pair virial against a brute-force sum and against the energy's strain derivative."""

import numpy as np
import pytest

from activetissue.model.integrator import Engine
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from tests.conftest import random_cluster
from tests.model.isotropy import active_virial


def contact_virial(pos, radii, adhesion, box=None, law="harmonic"):
    """Σ_pairs (r_i − r_j) ⊗ f_i of the contact forces, O(N²)."""
    w = np.zeros((3, 3))
    for i in range(len(pos)):
        d = pos[i + 1 :] - pos[i]
        if box is not None:
            d -= box * np.rint(d / box)
        dist = np.linalg.norm(d, axis=1)
        delta = radii[i] + radii[i + 1 :] - dist
        on = delta > 0
        rep = delta[on] ** 1.5 if law == "hertz" else delta[on]
        f_i = -(rep - adhesion)[:, None] * d[on] / dist[on][:, None]
        w += np.einsum("ka,kb->ab", -d[on], f_i)
    return w


@pytest.mark.parametrize("ring", ["per_step", "persistent"])
@pytest.mark.parametrize("scope", ["per_cell", "per_pair"])
@pytest.mark.parametrize("law", ["harmonic", "hertz"])
def test_virial_matches_brute_force(scope, ring, law):
    tissue = random_cluster(4, 120, 7.0)
    p = ModelParameters(
        adhesion=0.04,
        active_force=0.8,
        persistence_time=0.07,
        active_scope=scope,
        ring_point=ring,
        contact_law=law,
    )
    sim = Engine(tissue, p, seed=3)
    sim.advance(37)  # mid-window, after some renewals
    v = sim.virial()
    np.testing.assert_allclose(
        v["contact"], contact_virial(sim.positions, sim.radii, 0.04, law=law), atol=1e-10
    )
    np.testing.assert_allclose(v["active"], active_virial(sim, None), atol=1e-9)
    assert np.abs(v["active"]).max() > 1.0  # there are pulls to sum


def test_virial_periodic_and_profile_bins_sum_to_the_total():
    tissue = random_cluster(5, 150, 8.0)
    p = ModelParameters(
        adhesion=0.04, active_force=0.8, persistence_time=0.07, boundary="periodic", box_length=8.0
    )
    sim = Engine(tissue, p, seed=2)
    sim.advance(20)
    bins = np.clip((np.mod(sim.positions[:, 2], 8.0) // 2.0).astype(int), 0, 3)
    v = sim.virial(bins, 4)
    np.testing.assert_allclose(v["contact_profile"].sum(axis=0), v["contact"], atol=1e-12)
    np.testing.assert_allclose(v["active_profile"].sum(axis=0), v["active"], atol=1e-12)
    np.testing.assert_allclose(
        v["contact"], contact_virial(sim.positions, sim.radii, 0.04, box=8.0), atol=1e-10
    )
    np.testing.assert_allclose(v["active"] / 8.0**3, active_virial(sim, 8.0), atol=1e-12)


@pytest.mark.parametrize("law", ["harmonic", "hertz"])
def test_contact_virial_is_minus_the_energy_strain_derivative(law):
    # Under r -> diag(1+e, 1+e, (1+e)^-2) r, dE/de = -(W_xx + W_yy - 2 W_zz): the virial is
    # the energy's response to strain (the mechanical route to surface tension rests on it).
    tissue = random_cluster(6, 100, 6.0)
    p = ModelParameters(adhesion=0.05, active_force=0.0, persistence_time=1.0, contact_law=law)

    def energy(e):
        f = np.array([1 + e, 1 + e, (1 + e) ** -2])
        return Engine(Tissue(tissue.positions * f, tissue.radii), p).contact_energy()

    h = 1e-6
    de = (energy(h) - energy(-h)) / (2 * h)
    w = Engine(tissue, p).virial()["contact"]
    assert de == pytest.approx(-(w[0, 0] + w[1, 1] - 2 * w[2, 2]), rel=1e-6)
    assert abs(de) > 1.0


def test_virial_leaves_the_trajectory_unchanged():
    tissue = random_cluster(7, 80, 6.0)
    p = ModelParameters(adhesion=0.04, active_force=0.8, persistence_time=0.07)
    a = Engine(tissue, p, seed=9)
    b = Engine(tissue, p, seed=9)
    for _ in range(5):
        a.advance(13)
        a.virial()
        b.advance(13)
    assert np.array_equal(a.positions, b.positions)
