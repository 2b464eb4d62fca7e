"""A plain run: :func:`run_simulation` runs a configuration from its initial frame
(:func:`~activetissue.assays.run.setup.start_simulation`) with its trajectory, checkpoints
and record (:func:`~activetissue.assays.run.measure.measure_run`,
:func:`~activetissue.assays.run.write.write_record`); :func:`run_plain` is the same as
``activetissue run`` calls it.

Outputs in the run's folder:

- ``trajectory.gsd``: a frame at step 0 and every ``output_every`` steps (flushed);
- ``checkpoint.npz``: the full state at the start, every ``checkpoint_every`` steps and at
  the end (with ``checkpoint_every = 0``, at the end only), so a run stopped at any point
  can be resumed;
- ``run.json``: parameters, seed, version, steps, wall time, particle-steps per second
  and the run's status (``finished``, ``running``, ``unstable`` with step and reason).

``resume=True`` continues from the checkpoint bit-identically: frames written after the
checkpoint are dropped and written again; a run already finished is left as it is. A run
that does not resume first removes an earlier run's checkpoint, which would otherwise be
resumed with this run's frames.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from pathlib import Path
from typing import Any

from activetissue import __version__
from activetissue.assays.run.measure import measure_run
from activetissue.assays.run.options import RunOptions
from activetissue.assays.run.record import CHECKPOINT, RECORD, TRAJECTORY, RunRecord
from activetissue.assays.run.setup import start_simulation
from activetissue.assays.run.write import write_record
from activetissue.errors import SimulationUnstable
from activetissue.io.checkpoint import save_checkpoint
from activetissue.io.trajectory import last_frame_step
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.simulation import (
    Checkpointer,
    GSDWriter,
    Progress,
    Simulation,
    resume_from_checkpoint,
)


def _record(
    config: RunOptions,
    sim: Simulation,
    status: str,
    wall: float,
    steps_run: int,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The record of ``sim``'s run as it stands, measured."""
    record = RunRecord(config, status, sim.n_cells, sim.step, sim.time, wall, steps_run)
    return measure_run(dataclasses.replace(record, extra=dict(extra or {})))


def run_simulation(
    config: RunOptions,
    out_dir: str | os.PathLike[str],
    *,
    resume: bool = False,
    progress: Progress | None = None,
    tissue: Tissue | None = None,
) -> dict[str, Any]:
    """Run ``config`` writing into ``out_dir``; returns the run record (``run.json``).

    Parameters
    ----------
    config : RunOptions
        Validated configuration; ``config.initial`` is read unless ``tissue`` is given.
    out_dir : path-like
        Output folder (created).
    resume : bool
        Continue from ``out_dir/checkpoint.npz`` (its parameters must match); a run already
        finished returns its record, writing nothing.
    progress : callable(t, total, status) or None
        Called after every chunk, times in τ (:data:`activetissue.simulation.Progress`).
    tissue : Tissue or None
        Start from this tissue instead of reading ``config.initial``.

    Raises
    ------
    SimulationUnstable
        After recording the failure in ``run.json``; the trajectory keeps every frame
        written before it.
    UserError
        ``resume`` with no checkpoint, one written with other settings, or one past the
        trajectory's frames.
    """
    if tissue is None:
        config.validate()
    else:
        config.model.validate(config.dt)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    params_record = {**config.to_dict(), **config.model.describe(), "version": __version__}
    sim = start_simulation(config, tissue)
    traj_path = out / TRAJECTORY
    ckpt_path = out / CHECKPOINT
    record_path = out / RECORD
    if resume:
        resume_from_checkpoint(
            sim, ckpt_path, config.to_dict(), traj_path, every=config.output_every
        )
        earlier = _read_record(record_path)
        if (
            sim.step >= config.steps
            and earlier.get("status") == "finished"
            and earlier.get("steps_done") == sim.step
        ):
            return earlier  # nothing left to run: the finished run stays as it is
        last_frame = last_frame_step(traj_path)
    else:
        # An earlier run's checkpoint would be resumed with this run's frames.
        ckpt_path.unlink(missing_ok=True)
        last_frame = None
    start_step = sim.step
    t0 = time.perf_counter()
    # The record says "running" before any frame or checkpoint of this run is written, so an
    # earlier run's "finished" never stands beside them.
    write_record(out, _record(config, sim, "running", 0.0, 0))
    writer = GSDWriter(traj_path, config.output_every, params_record, mode="a" if resume else "w")
    actions: list[Any] = [writer]
    if config.checkpoint_every:
        checkpointer = Checkpointer(ckpt_path, config.checkpoint_every, config.to_dict())
        actions.append(checkpointer)
    try:
        try:
            if not resume:
                writer(sim)
                last_frame = sim.step
                if config.checkpoint_every:
                    checkpointer(sim)  # step 0: an interrupt before the first period resumes
            sim.run(max(0, config.steps - sim.step), actions, progress=progress)
        except SimulationUnstable as exc:
            wall = time.perf_counter() - t0
            extra = {"unstable_step": exc.step, "reason": exc.reason}
            rec = _record(config, sim, "unstable", wall, sim.step - start_step, extra)
            write_record(out, rec)
            raise
        except KeyboardInterrupt:
            wall = time.perf_counter() - t0
            rec = _record(config, sim, "interrupted", wall, sim.step - start_step)
            write_record(out, rec)
            raise
        # The last frame, when the run does not end on an output step and the trajectory
        # does not hold it yet (a resumed run with no step left may).
        if sim.step % config.output_every and (sim.step > start_step or last_frame != sim.step):
            writer(sim)
    finally:
        writer.close()
    save_checkpoint(ckpt_path, sim.get_state(), config.to_dict())
    wall = time.perf_counter() - t0
    rec = _record(config, sim, "finished", wall, sim.step - start_step)
    write_record(out, rec)
    return rec


def _read_record(path: Path) -> dict[str, Any]:
    """The run record at ``path``; empty when there is none or it does not read."""
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return record if isinstance(record, dict) else {}


def run_plain(
    out: str | os.PathLike[str],
    options: RunOptions | None = None,
    *,
    parameters: ModelParameters | None = None,
    progress: Progress | None = None,
    quiet: bool = False,
    resume: bool = False,
    **keywords: Any,
) -> dict[str, Any]:
    """A plain run of ``options`` (:func:`run_simulation`) into ``out``, as every assay's run
    is called.

    Parameters
    ----------
    out : path-like
        Output folder (created).
    options : RunOptions or None
        The configuration (its ``initial`` is required).
    parameters : ModelParameters or None
        The model, in place of ``options.model`` (None: that one).
    progress : callable(t, total, status) or None
        Called after every chunk, times in τ.
    quiet : bool
        Accepted as every assay's run takes it; a run writes no figure.
    resume : bool
        Continue from ``out/checkpoint.npz`` (:func:`run_simulation`).
    **keywords
        Fields of ``options`` by name (``steps=200``), replacing its values.

    Returns
    -------
    dict
        The run record (``run.json``).

    Raises
    ------
    TypeError
        A keyword that is no field.
    UserError
        A value out of range, naming it; a ``resume`` that cannot (:func:`run_simulation`).
    """
    changes = {**keywords, **({"model": parameters} if parameters is not None else {})}
    config = RunOptions.from_keywords(changes, options, caller="run_plain")
    return run_simulation(config, out, resume=resume, progress=progress)
