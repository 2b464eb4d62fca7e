"""The one run loop: actions on triggers, recording, stopping, resume, and bit-identity."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from activetissue.errors import UserError
from activetissue.model.integrator import Engine
from activetissue.model.parameters import ModelParameters
from activetissue.simulation import (
    Checkpointer,
    Every,
    GSDWriter,
    Simulation,
    resume_from_checkpoint,
    run_loop,
)


def test_run_is_bit_identical_to_advancing_by_hand(small_droplet):
    params = ModelParameters()
    ref = Engine(small_droplet, params, seed=3)
    frames = [ref.positions.copy()]
    for _ in range(6):
        ref.advance(50)
        frames.append(ref.positions.copy())
    sim = Simulation(small_droplet, params, seed=3)
    traj = sim.run(300, record_every=50)
    assert traj.n_frames == 7 and np.array_equal(traj.steps, np.arange(0, 301, 50))
    assert np.allclose(traj.times, traj.steps * 0.01)
    for a, b in zip(traj.positions, frames, strict=True):
        assert np.array_equal(a, b)  # the loop's chunking changes nothing
    tracks = traj.to_tracks()
    assert (tracks.n_tracks, tracks.n_frames) == (small_droplet.n_cells, 7)
    assert (tracks.time_unit, tracks.length_unit) == ("tau", "R")
    assert np.array_equal(tracks.positions[:, -1], ref.positions)


def test_actions_fire_on_their_own_triggers_and_can_stop(small_droplet):
    sim = Simulation(small_droplet, ModelParameters(), seed=1)
    seen: dict[str, list[int]] = {"a": [], "b": [], "c": []}
    actions = [
        Every(30, lambda s: seen["a"].append(s.step)),
        Every(70, lambda s: seen["b"].append(s.step)),
        Every(50, lambda s: seen["c"].append(s.step), phase=20),
    ]
    progress: list[tuple[float, float]] = []
    stopped = run_loop(sim, 200, actions, progress=lambda t, tot, _s: progress.append((t, tot)))
    assert not stopped and sim.step == 200
    assert seen["a"] == list(range(30, 201, 30))
    assert seen["b"] == [70, 140]
    assert seen["c"] == [20, 70, 120, 170]
    assert progress[-1] == pytest.approx((2.0, 2.0))
    assert all(b >= a for (a, _), (b, _) in itertools.pairwise(progress))
    # an action that returns True ends the run after its step
    sim2 = Simulation(small_droplet, ModelParameters(), seed=1)
    assert run_loop(sim2, 1000, [Every(40, lambda s: s.step >= 120)])
    assert sim2.step == 120


def test_bad_triggers_are_one_line_errors(small_droplet):
    sim = Simulation(small_droplet, ModelParameters(), seed=1)
    with pytest.raises(UserError, match="every"):
        run_loop(sim, 10, [Every(0, lambda s: None)])
    with pytest.raises(UserError, match="steps"):
        run_loop(sim, -1)
    with pytest.raises(UserError, match="steps"):
        sim.run(2.5)  # type: ignore[arg-type]


def test_resume_from_checkpoint_is_bit_identical(small_droplet, tmp_path):
    params = ModelParameters()
    meta = {"seed": 5, "steps": 400}
    whole = Simulation(small_droplet, params, seed=5)
    whole.run(400)
    first = Simulation(small_droplet, params, seed=5)
    writer = GSDWriter(tmp_path / "t.gsd", every=100, parameters=meta)
    writer(first)
    first.run(300, actions=[writer, Checkpointer(tmp_path / "c.npz", 200, meta)])
    writer.close()
    # the interrupted run wrote frames up to step 300, its checkpoint is at step 200
    again = Simulation(small_droplet, params, seed=5)
    resume_from_checkpoint(again, tmp_path / "c.npz", {**meta, "steps": 999}, tmp_path / "t.gsd")
    assert again.step == 200
    again.run(200)
    assert np.array_equal(again.positions, whole.positions)
    from activetissue.io.trajectory import read_trajectory

    assert list(read_trajectory(tmp_path / "t.gsd").steps) == [0, 100, 200]
    with pytest.raises(UserError, match="other settings"):
        resume_from_checkpoint(again, tmp_path / "c.npz", {"seed": 6})


def test_run_says_whether_an_action_stopped_it(small_droplet):
    sim = Simulation(small_droplet, ModelParameters(), seed=2)
    seen = []
    sim.run(100, [Every(10, lambda s: seen.append(s.step))])
    assert not sim.stopped and sim.step == 100 and seen == list(range(10, 101, 10))
    sim.run(100, [Every(30, lambda s: s.step >= 160)])
    assert sim.stopped and sim.step == 180  # stops after the action that says so
    sim.run(10)
    assert not sim.stopped  # each run starts afresh


def test_run_passes_each_chunk_to_on_advance_and_status_to_progress(small_droplet):
    sim = Simulation(small_droplet, ModelParameters(), seed=2)
    chunks, shown = [], []
    sim.run(
        60,
        [Every(25, lambda s: None)],
        on_advance=lambda result, first: chunks.append(first),
        progress=lambda t, total, status: shown.append(status),
        status=lambda: {"step": sim.step},
    )
    assert chunks == [0, 25, 50]  # chunks end where an action is due, and at the end
    assert shown == [{"step": 25}, {"step": 50}, {"step": 60}]


def test_the_engine_is_not_the_run_loop():
    import warnings

    from activetissue.model import integrator

    assert issubclass(Simulation, Engine) and Simulation is not Engine
    assert not hasattr(Engine, "run")  # the engine only steps
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        old = integrator.Simulation
    assert old is Engine and caught and caught[0].category is DeprecationWarning


def test_a_checkpoint_past_the_trajectorys_frames_is_not_resumed(small_droplet, tmp_path):
    """An earlier run's checkpoint beside a new run's frames: not one run, refused."""
    params = ModelParameters()
    meta = {"seed": 5, "steps": 400}
    first = Simulation(small_droplet, params, seed=5)
    first.run(200, actions=[Checkpointer(tmp_path / "c.npz", 200, meta)])  # at step 200
    writer = GSDWriter(tmp_path / "t.gsd", every=50, parameters=meta)
    again = Simulation(small_droplet, params, seed=5)
    writer(again)
    again.run(150, actions=[writer])  # frames 0 to 150
    writer.close()
    frames = (tmp_path / "t.gsd").read_bytes()
    resumed = Simulation(small_droplet, params, seed=5)
    with pytest.raises(UserError, match="at step 200: they are not one run") as caught:
        resume_from_checkpoint(resumed, tmp_path / "c.npz", meta, tmp_path / "t.gsd", every=50)
    assert "resume=False" in str(caught.value) and "--force" in caught.value.cli_message()
    assert resumed.step == 0 and (tmp_path / "t.gsd").read_bytes() == frames
    # A checkpoint between two frames is one run's: frames every 30 steps end at 180.
    other = Simulation(small_droplet, params, seed=5)
    writer = GSDWriter(tmp_path / "u.gsd", every=30, parameters=meta)
    writer(other)
    other.run(200, actions=[writer])
    writer.close()
    resume_from_checkpoint(resumed, tmp_path / "c.npz", meta, tmp_path / "u.gsd", every=30)
    assert resumed.step == 200
