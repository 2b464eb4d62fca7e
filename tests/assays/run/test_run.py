"""The run protocol: trajectory, record, checkpoint and resume."""

import json

import numpy as np
import pytest

from activetissue.assays.run.options import RunOptions
from activetissue.assays.run.run import run_simulation
from activetissue.errors import SimulationUnstable, UserError
from activetissue.io.trajectory import read_trajectory
from activetissue.model.parameters import ModelParameters


def config(path, **kw):
    base = {
        "initial": str(path),
        "steps": 300,
        "output_every": 50,
        "checkpoint_every": 100,
        "seed": 5,
        "model": ModelParameters(),
    }
    base.update(kw)
    return RunOptions(**base)


def test_run_writes_trajectory_record_and_checkpoint(tmp_path, small_droplet_file):
    rec = run_simulation(config(small_droplet_file), tmp_path)
    traj = read_trajectory(tmp_path / "trajectory.gsd")
    assert traj.n_frames == 7 and traj.n_cells == 150
    np.testing.assert_allclose(traj.times, np.arange(7) * 0.5)
    assert traj.parameters["seed"] == 5
    assert traj.parameters["model"]["active_force"] == ModelParameters().active_force
    assert traj.parameters["preset"] == "ectoderm" and "per_cell" in traj.parameters["reading"]
    on_disk = json.loads((tmp_path / "run.json").read_text())
    assert on_disk["status"] == "finished" and on_disk["steps_done"] == 300
    assert on_disk["preset"] == "ectoderm" and on_disk["reading"].startswith("per_cell")
    assert on_disk["particle_steps_per_s"] > 0 and on_disk == json.loads(json.dumps(rec))
    assert (tmp_path / "checkpoint.npz").exists()


def test_interrupted_run_resumes_identically(tmp_path, small_droplet_file):
    full = tmp_path / "full"
    run_simulation(config(small_droplet_file), full)
    part = tmp_path / "part"
    # a run killed after step 200 (its checkpoint at 200, frames up to 250 written)
    run_simulation(config(small_droplet_file, steps=250), part)
    run_simulation(config(small_droplet_file, steps=200), part / "ck")
    (part / "checkpoint.npz").write_bytes((part / "ck" / "checkpoint.npz").read_bytes())
    run_simulation(config(small_droplet_file), part, resume=True)
    a = read_trajectory(full / "trajectory.gsd")
    b = read_trajectory(part / "trajectory.gsd")
    assert list(b.steps) == list(a.steps)
    np.testing.assert_array_equal(a.positions, b.positions)


def test_resume_with_other_parameters_refused(tmp_path, small_droplet_file):
    run_simulation(config(small_droplet_file), tmp_path)
    other = config(small_droplet_file, model=ModelParameters(active_force=0.5))
    with pytest.raises(UserError, match="other settings"):
        run_simulation(other, tmp_path, resume=True)


def test_unstable_run_keeps_frames_and_records_step(tmp_path, small_droplet_file):
    bad = config(small_droplet_file, model=ModelParameters(max_step_displacement=0.05))
    with pytest.raises(SimulationUnstable):
        run_simulation(bad, tmp_path)
    rec = json.loads((tmp_path / "run.json").read_text())
    assert rec["status"] == "unstable" and "unstable_step" in rec
    assert read_trajectory(tmp_path / "trajectory.gsd").n_frames >= 1
