"""Rotational symmetry: the model must not know where the lab's axes are.

Statistical tests (see :mod:`tests.model.isotropy`): random rotations of one droplet give
an isotropic mean shape, long axes that keep to no lab axis and equal per-axis MSDs; in a
periodic bulk, symmetries of the cube applied to one packing give an isotropic mean active
stress. Every ring-point reading and contact law must pass. The ``lab_frame`` reading, an
angle held in a frame built from the lab axes (the engine's behaviour before the readings
existed), must fail, which shows that each test can.
"""

from dataclasses import replace

import numpy as np
import pytest

from activetissue.assays.droplet.run import prepare_droplet
from activetissue.assays.droplet.setup import minimize_fire, random_cube, rounding_parameters
from activetissue.model.integrator import Engine
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from tests.model.isotropy import (
    LONG_AXIS_LIMIT,
    cube_rotations,
    droplet_runs,
    shared_anisotropy,
)

RUNS = 8
# Fluid points of each scope, where the lab-frame bias is strongest: the paper's rounding
# point (per_cell) and a fluid per_pair tissue (σ = 1 collapses per_pair into clumps).
FLUID = {
    "per_cell": {"active_force": 1.0, "persistence_time": 0.1},
    "per_pair": {"active_force": 0.15, "persistence_time": 0.5},
}
DROPLET_STEPS = {"per_cell": 5000, "per_pair": 10000}
READINGS = [
    (scope, ring, law)
    for scope in ("per_cell", "per_pair")
    for ring in ("per_step", "persistent")
    for law in ("harmonic", "hertz")
]
# The suite runs the harmonic law and the per_cell bulk; ``pytest -m slow`` the rest.
SLOW = pytest.mark.slow


def marked(cases, slow):
    return [pytest.param(*c, marks=SLOW) if slow(*c) else c for c in cases]


def params(scope, ring, law="harmonic", **kw):
    # FLUID's σ are unit-variance σ (the fluid points were chosen under that normalisation)
    kw = {"xi_normalization": "unit_variance", **kw}
    return ModelParameters(
        adhesion=0.04, active_scope=scope, ring_point=ring, contact_law=law, **FLUID[scope], **kw
    )


@pytest.fixture(scope="module")
def droplet():
    rounding = replace(rounding_parameters(), xi_normalization="unit_variance")
    tissue, _ = prepare_droplet(
        300,
        seed=1,
        initial_shape="cube",
        rounding=rounding,
        min_rounding_time=50.0,
        max_rounding_time=100.0,
    )
    return tissue


@pytest.fixture(scope="module")
def packing():
    """400 cells at packing fraction 1 in a periodic cube (minimised, no activity)."""
    cube, box = random_cube(400, 3)
    passive = ModelParameters(
        adhesion=0.0, active_force=0.0, persistence_time=1.0, boundary="periodic", box_length=box
    )
    sim = Engine(cube, passive, seed=3)
    minimize_fire(sim)
    return Tissue(np.mod(sim.positions, box), cube.radii), box


def droplet_verdict(runs):
    """Shared anisotropies of the shape and the per-axis MSD, and the long axes' mean
    alignment with the lab axes."""
    return (
        shared_anisotropy(runs["gyration"]),
        shared_anisotropy(runs["msd"]),
        runs["long_axis"].mean(axis=0),
    )


@pytest.mark.parametrize(
    ("scope", "ring", "law"), marked(READINGS, lambda s, r, law: law == "hertz")
)
def test_droplet_shape_and_msd_are_isotropic(droplet, scope, ring, law):
    runs = droplet_runs(droplet, params(scope, ring, law), RUNS, DROPLET_STEPS[scope])
    shape, msd, alignment = droplet_verdict(runs)
    assert shape == {}, f"mean gyration tensor has a lab-frame part (t: {shape})"
    assert msd == {}, f"per-axis MSDs differ (t: {msd})"
    assert alignment.max() < LONG_AXIS_LIMIT, f"long axes keep to a lab axis: {alignment}"


@pytest.mark.parametrize("scope", ["per_cell", "per_pair"])
def test_lab_frame_ring_point_fails_the_droplet_test(droplet, scope):
    runs = droplet_runs(droplet, params(scope, "lab_frame"), RUNS, DROPLET_STEPS[scope])
    shape, _, alignment = droplet_verdict(runs)
    assert "xx" in shape and shape["xx"] > 0  # stretched along x
    assert "zz" in shape and shape["zz"] < 0  # flattened along z
    assert alignment[0] > LONG_AXIS_LIMIT  # the long axis is x
    # The per-axis MSDs see the bias only weakly at this length (per_cell: t = 4.4 on xx,
    # -5.0 on zz, under the limit of 6), so they are not asserted here.


def bulk_runs(packing, p, steps=5000, every=50):
    """One run for each of the 24 symmetries of the cube applied to the packing: the
    time-mean active virial stress and the displacement tensor Σ Δr ⊗ Δr / N at the end
    (unwrapped, drift removed).

    The stress is sampled as the step applies it (the engine's virial, after the step's
    renewals). Draws that have just expired, read before their renewal, would add a
    spurious share of the old pulls: with them 8 runs showed the lab-frame bias at
    t = −10, without them at t = −3.4; all 24 symmetries resolve it (t = −8).
    """
    tissue, box = packing
    centre = box / 2.0
    stress, msd = [], []
    for k, rot in enumerate(cube_rotations()):
        start = np.mod((tissue.positions - centre) @ rot.T + centre, box)
        sim = Engine(Tissue(start, tissue.radii), p, seed=k + 1)
        samples = []
        disp = np.zeros_like(start)
        last = start.copy()
        for _ in range(steps // every):
            sim.advance(every)
            # the engine's virial, checked against tests/model/isotropy.active_virial
            samples.append(sim.virial()["active"] / box**3)
            step = sim.positions - last
            disp += step - box * np.rint(step / box)
            last = sim.positions.copy()
        disp -= disp.mean(axis=0)
        stress.append(np.mean(samples, axis=0))
        msd.append(disp.T @ disp / len(disp))
    return np.array(stress), np.array(msd)


@pytest.mark.parametrize(
    ("scope", "ring"),
    marked([(s, r) for s, r, law in READINGS if law == "harmonic"], lambda s, r: s == "per_pair"),
)
def test_bulk_active_stress_is_isotropic(packing, scope, ring):
    box = packing[1]
    p = params(scope, ring, boundary="periodic", box_length=box)
    stress, msd = bulk_runs(packing, p)
    assert np.all(np.trace(stress, axis1=1, axis2=2) < 0)  # contractile: tension
    found = shared_anisotropy(stress)
    assert found == {}, f"mean active stress has a lab-frame part (t: {found})"
    found = shared_anisotropy(msd)
    assert found == {}, f"per-axis MSDs differ (t: {found})"


def test_lab_frame_ring_point_fails_the_bulk_stress_test(packing):
    box = packing[1]
    p = params("per_cell", "lab_frame", boundary="periodic", box_length=box)
    stress, _ = bulk_runs(packing, p)
    assert shared_anisotropy(stress)  # t = -8.0 on xx, 5.4 on zz


def test_cube_rotations_are_the_24_proper_symmetries():
    rots = cube_rotations()
    assert len(rots) == 24
    assert len({tuple(r.ravel()) for r in rots}) == 24
    for r in rots:
        np.testing.assert_allclose(r @ r.T, np.eye(3))
        assert np.linalg.det(r) == pytest.approx(1.0)


def test_shared_anisotropy_detects_a_common_part_and_not_noise():
    rng = np.random.default_rng(0)
    noise = np.array([np.eye(3) + 0.05 * (a + a.T) for a in rng.normal(size=(RUNS, 3, 3))])
    assert shared_anisotropy(noise) == {}
    biased = noise + np.diag([0.4, 0.0, -0.4])
    assert set(shared_anisotropy(biased)) >= {"xx", "zz"}
