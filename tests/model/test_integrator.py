"""Reproducibility of the integrator: seeds, threads, list rebuilds, checkpoints."""

import numba
import numpy as np
import pytest

from activetissue.errors import SimulationUnstable, UserError
from activetissue.model import integrator
from activetissue.model.integrator import Engine
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue

BEST_FIT = ModelParameters(adhesion=0.04, active_force=0.88, persistence_time=0.07)


def run(tissue, params=BEST_FIT, steps=300, seed=1, **kw):
    sim = Engine(tissue, params, seed=seed, **kw)
    sim.advance(steps)
    return sim


def test_same_seed_identical_other_seed_different(small_droplet):
    a = run(small_droplet).positions
    b = run(small_droplet).positions
    c = run(small_droplet, seed=2).positions
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


@pytest.mark.parametrize("ring", ["per_step", "persistent"])
@pytest.mark.parametrize("scope", ["per_pair", "per_cell"])
def test_thread_count_does_not_change_trajectory(small_droplet, scope, ring, monkeypatch):
    # One thread runs one block on the calling thread; two threads split the cells into
    # blocks with their own accumulators (forced here even for a small droplet).
    monkeypatch.setattr(integrator, "SERIAL_BELOW", 0)
    params = ModelParameters(
        adhesion=0.04, active_force=0.88, persistence_time=0.07, active_scope=scope, ring_point=ring
    )
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = run(small_droplet, params).positions
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = run(small_droplet, params).positions
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one, two)


def test_neighbour_list_skin_does_not_change_trajectory(small_droplet):
    # The force sum order is canonical, so when lists are rebuilt cannot matter.
    # Two skins far apart (the default 0.8 and 0.3) rebuild at different steps.
    a = run(small_droplet, BEST_FIT).positions
    b = run(small_droplet, ModelParameters(**{**BEST_FIT.to_dict(), "skin": 0.3})).positions
    assert BEST_FIT.skin != 0.3
    assert np.array_equal(a, b)


def test_a_renewal_in_a_row_of_over_64_slots_chooses_as_in_a_short_row(small_droplet):
    # A renewal reads its contacts from the contact row's 64-bit mask; a longer row (here
    # a skin of 2.5 R: about 90 slots) tests its row again. The partner, and so the
    # trajectory, must not depend on which way it went.
    a = run(small_droplet, BEST_FIT).positions
    wide = run(small_droplet, ModelParameters(**{**BEST_FIT.to_dict(), "skin": 2.5}))
    assert np.diff(wide._offsets.astype(np.int64)).max() > 64
    assert int(np.diff(run(small_droplet, BEST_FIT)._offsets.astype(np.int64)).max()) <= 64
    assert np.array_equal(a, wide.positions)


@pytest.mark.parametrize(
    ("renewal", "ring"),
    [("deterministic", "per_step"), ("poisson", "per_step"), ("deterministic", "persistent")],
)
@pytest.mark.parametrize("scope", ["per_pair", "per_cell"])
def test_resume_from_state_is_bit_identical(small_droplet, renewal, ring, scope):
    params = ModelParameters(
        adhesion=0.04,
        active_force=0.88,
        persistence_time=0.07,
        renewal=renewal,
        active_scope=scope,
        ring_point=ring,
    )
    full = run(small_droplet, params, steps=400)
    half = run(small_droplet, params, steps=173)
    state = {k: np.array(v) for k, v in half.get_state().items()}
    resumed = Engine(small_droplet, params, seed=1)
    resumed.set_state(state)
    resumed.advance(400 - 173)
    assert resumed.step == 400
    assert np.array_equal(resumed.positions, full.positions)


def test_chunking_of_advance_does_not_matter(small_droplet):
    a = run(small_droplet, steps=200).positions
    sim = Engine(small_droplet, BEST_FIT, seed=1)
    for n in (1, 2, 3, 50, 144):
        sim.advance(n)
    assert np.array_equal(sim.positions, a)


def test_passive_pair_relaxes_to_contact_distance():
    # Overdamped harmonic pair: δ − Γ decays as exp(−2t) (each cell moves at rate 1).
    pos = np.array([[0.0, 0, 0], [1.6, 0, 0]])
    params = ModelParameters(adhesion=0.04, active_force=0.0, persistence_time=0.07)
    sim = Engine(Tissue(pos, np.ones(2)), params, dt=0.001)
    sim.advance(1000)  # t = 1
    d = sim.positions[1, 0] - sim.positions[0, 0]
    excess = (2.0 - 1.6 - 0.04) * (1 - 2 * 0.001) ** 1000  # Euler's discrete decay
    assert 2.0 - d - 0.04 == pytest.approx(excess, rel=1e-9)


def test_blow_up_stops_with_step():
    pos = np.array([[0.0, 0, 0], [1e-3, 0, 0]])
    params = ModelParameters(
        adhesion=0.0, active_force=0.0, persistence_time=0.07, max_step_displacement=1e-4
    )
    sim = Engine(Tissue(pos, np.ones(2)), params)
    with pytest.raises(SimulationUnstable, match="step 0"):
        sim.advance(10)


def test_overlap_bound_stops_run():
    pos = np.array([[0.0, 0, 0], [0.5, 0, 0]])
    params = ModelParameters(active_force=0.0, persistence_time=0.07, max_overlap=1.0)
    with pytest.raises(SimulationUnstable, match="max_overlap"):
        Engine(Tissue(pos, np.ones(2)), params).advance(5)


def test_far_wanderer_does_not_break_cell_list(small_droplet):
    tissue = small_droplet.copy()
    tissue.positions[0] = [1e5, -3e4, 2e5]  # a cell far away
    sim = run(tissue, steps=50)
    assert np.all(np.isfinite(sim.positions))
    np.testing.assert_array_equal(sim.positions[0], tissue.positions[0])  # alone: no force


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"active_force": -0.1}, "active_force"),
        ({"adhesion": -0.01}, "adhesion"),
        ({"persistence_time": 0.005}, "persistence_time"),
        ({"active_scope": "both"}, "active_scope"),
        ({"xi_normalization": "unit"}, "xi_normalization"),
        ({"renewal": "sometimes"}, "renewal"),
        ({"boundary": "periodic"}, "box_length"),
    ],
)
def test_bad_parameters_refused(kwargs, field):
    params = ModelParameters(**kwargs)
    with pytest.raises(UserError, match=field):
        Engine(Tissue(np.array([[0.0, 0, 0], [3, 0, 0]]), np.ones(2)), params)


def test_bad_dt_and_cells_refused():
    tissue = Tissue(np.array([[0.0, 0, 0], [3, 0, 0]]), np.ones(2))
    with pytest.raises(UserError, match="dt"):
        Engine(tissue, BEST_FIT, dt=0.0)
    with pytest.raises(UserError, match="cells"):
        Tissue(np.zeros((1, 3)), np.ones(1))


@pytest.mark.parametrize("scope", ["per_pair", "per_cell"])
def test_memory_order_does_not_change_trajectory(small_droplet, scope):
    # The engine re-sorts cells spatially at every list rebuild; the public arrays stay in
    # the original order and the run is bit-identical to one kept in the original order.
    params = ModelParameters(
        adhesion=0.04, active_force=0.88, persistence_time=0.07, active_scope=scope
    )
    sorted_run = run(small_droplet, params)
    plain = run(small_droplet, params, reorder=False)
    assert not np.array_equal(sorted_run._ids, np.arange(small_droplet.n_cells))
    assert np.array_equal(plain._ids, np.arange(small_droplet.n_cells))
    assert np.array_equal(sorted_run.positions, plain.positions)
    assert np.array_equal(sorted_run.force, plain.force)
    for key, value in plain.get_state().items():
        assert np.array_equal(sorted_run.get_state()[key], value), key


def test_momentum_exact_with_blocks(small_droplet, monkeypatch):
    # Fixed-point sums: the total pair force is exactly zero, whatever the blocks.
    monkeypatch.setattr(integrator, "SERIAL_BELOW", 0)
    params = ModelParameters(adhesion=0.04, active_force=0.88, persistence_time=0.07)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        sim = run(small_droplet, params, steps=50)
        if numba.get_num_threads() > 1:
            assert sim._nlist[2].shape[0] - 1 > 1  # several blocks
        f = sim.compute_forces()
        fixed = np.round(f * 2.0**44).astype(np.int64)
        assert np.all(fixed.sum(axis=0) == 0)
    finally:
        numba.set_num_threads(before)


def test_blocks_split_the_work_not_the_cells():
    # Half the cells have 20 list slots, half none: equal work, not equal cell counts.
    n = 4000
    rows = np.where(np.arange(n) < n // 2, 20, 0)
    offsets = np.concatenate(([0], np.cumsum(rows)))
    blocks = integrator.split_blocks(offsets, 2)
    work = offsets[blocks] + integrator.CELL_WEIGHT * blocks
    halves = np.diff(work)
    assert blocks[0] == 0 and blocks[-1] == n
    assert abs(halves[0] - halves[1]) <= 2 * (20 + integrator.CELL_WEIGHT)
    assert blocks[1] < n // 2  # an even split by cells would put it at n / 2
