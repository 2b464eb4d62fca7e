"""What the engine's speed work must keep: the checks the faster passes fold into a row or
a move, the trajectory whichever way the blocks run (threads or the calling thread), the
choice between the two ways, and the cold-start message."""

import os
import subprocess
import sys

import numba
import numpy as np
import pytest

from activetissue.errors import SimulationUnstable, UserError
from activetissue.model import integrator
from activetissue.model import kernels as K
from activetissue.model.integrator import Engine, ThreadChoice
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue

BEST_FIT = ModelParameters(adhesion=0.04, active_force=0.88, persistence_time=0.07)


@pytest.fixture
def two_threads(monkeypatch):
    """Two numba threads, and blocks even for a small droplet."""
    monkeypatch.setattr(integrator, "SERIAL_BELOW", 0)
    before = numba.get_num_threads()
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    yield numba.get_num_threads()
    numba.set_num_threads(before)


def test_non_finite_position_stops_the_run_at_its_step(small_droplet):
    # A cell at NaN is in contact with nothing, so no pair force shows it: the move must.
    sim = Engine(small_droplet, BEST_FIT, seed=1)
    sim.advance(20)
    sim.positions[7] = np.nan
    with pytest.raises(SimulationUnstable, match=r"step 20\b.*non-finite"):
        sim.advance(10)


def test_coincident_centres_are_an_overlap():
    pos = np.array([[0.0, 0, 0], [0.0, 0, 0], [1.5, 0, 0]])
    params = ModelParameters(active_force=0.0, persistence_time=0.07)
    with pytest.raises(SimulationUnstable, match=r"step 0\b.*overlap"):
        Engine(Tissue(pos, np.ones(3)), params).advance(3)


def test_adhesion_beyond_the_fixed_point_range_refused():
    params = ModelParameters(adhesion=2.0 * K.CONTACT_RANGE, persistence_time=0.07)
    with pytest.raises(UserError, match=r"model\.adhesion"):
        Engine(Tissue(np.array([[0.0, 0, 0], [1.5, 0, 0]]), np.ones(2)), params)


class _Alternate(ThreadChoice):
    """Switches between the two ways at every list lifetime."""

    def __init__(self) -> None:
        super().__init__()
        self.calls = 0
        self.used: set[bool] = set()

    def pick(self) -> bool:
        self.calls += 1
        self.used.add(self.calls % 2 == 0)
        return self.calls % 2 == 0


@pytest.mark.parametrize("scope", ["per_cell", "per_pair"])
def test_switching_threads_on_and_off_does_not_change_trajectory(small_droplet, two_threads, scope):
    params = ModelParameters(**{**BEST_FIT.to_dict(), "active_scope": scope})
    sim = Engine(small_droplet, params, seed=1)
    choice = sim._threads = _Alternate()
    sim.advance(300)
    assert choice.used == {True, False} or two_threads == 1
    numba.set_num_threads(1)
    plain = Engine(small_droplet, params, seed=1)
    plain.advance(300)
    assert np.array_equal(sim.positions, plain.positions)


def test_thread_choice_runs_the_faster_way_and_retries_the_other():
    choice = ThreadChoice()
    cost = {True: 3.0, False: 1.0}  # seconds per particle-step: threads 3× slower
    ways = []
    for _ in range(400):
        way = choice.pick()
        ways.append(way)
        choice.record(way, cost[way] * 1e5, 100_000)
    settled = ways[2 * (ThreadChoice.SAMPLES + 1) :]
    assert not choice.best
    assert settled.count(True) >= 2  # tried again ...
    assert settled.count(True) < len(settled) / ThreadChoice.TRY_FIRST  # ... ever more rarely
    # The load changes: the threads become the faster way, and are found to be.
    cost = {True: 0.5, False: 1.0}
    for _ in range(2 * ThreadChoice.TRY_MOST):
        way = choice.pick()
        choice.record(way, cost[way] * 1e5, 100_000)
    assert choice.best


def test_short_calls_are_not_timed():
    choice = ThreadChoice()
    choice.record(True, 1.0, ThreadChoice.MIN_WORK - 1)
    assert choice.seen[True] == 0


def test_cold_start_message(tmp_path):
    # Here the kernels have run; in a process with an empty numba cache they must compile.
    Engine(Tissue(np.array([[0.0, 0, 0], [1.5, 0, 0]]), np.ones(2)), BEST_FIT).advance(1)
    assert integrator.cold_start_message() is None
    code = (
        "from activetissue.model.integrator import cold_start_message as m; "
        "print(m()); print(m(per_pair=True, threaded=True))"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout.splitlines()
    assert out[0].startswith("compiling the engine (numba)")
    assert "per_pair" in out[1] and "several threads" in out[1]


def test_each_law_and_ring_point_is_a_compiled_copy_looked_up_once(small_droplet, monkeypatch):
    # A call through the dispatcher retypes the literal arguments (milliseconds a call, a
    # minimiser's thousands of force calls): the engine looks its copy up once per kind.
    looked_up = []
    compiled_copy = K.compiled_copy

    def counting(kernel, args, choices):
        looked_up.append((kernel, choices))
        return compiled_copy(kernel, args, choices)

    monkeypatch.setattr(K, "compiled_copy", counting)
    sim = Engine(small_droplet, BEST_FIT, seed=1)
    for _ in range(3):
        sim.advance(5)
        sim.compute_forces()
    assert len(looked_up) == 2  # run_steps and compute_forces, once each
    assert {choices for _, choices in looked_up} == {(K.LAW_HARMONIC, K.RING_PER_STEP)}
    # the copy of each choice is its own compiled function, with the choices as constants
    args = (np.int64(0), sim._cell_order_arrays(), sim._nlist, sim._renewal_arrays(), 0, sim._prm)
    sigs = {K.signature(K._rows_block, args, (law, K.RING_PER_STEP)) for law in (0, 1)}
    assert len(sigs) == 2
    assert all(str(sig[-2]).startswith("Literal[int]") for sig in sigs)


def test_cold_start_message_knows_the_compiled_copy_of_a_run(small_droplet):
    # The check compares a compiled signature's last arguments with the run's choices.
    sim = Engine(small_droplet, BEST_FIT, seed=1)
    sim.advance(2)
    assert integrator.kernels_cached(choices=K.compiled_choices(sim.kernel_parameters))
    assert integrator.cold_start_message(choices=K.compiled_choices(sim.kernel_parameters)) is None
