"""Running a fusion: set up (or resume) the pair, evolve it, measure, write.

:func:`run_fusion` is the assay: :func:`~activetissue.assays.fusion.setup.set_up_fusion`
places the pair, :func:`evolve` runs it (measurements, frames, checkpoints, the plateau
stop) and returns a :class:`FusionRecord`,
:func:`~activetissue.assays.fusion.measure.measure_fusion` fits it and
:func:`~activetissue.assays.fusion.write.write_fusion` writes the summary and figures.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.analysis.fusion import PLATEAU_BOOTSTRAP, aspect_ratio_row, plateau_reached
from activetissue.analysis.tensiometry import preset_units
from activetissue.assays.fusion.measure import measure_fusion
from activetissue.assays.fusion.options import FusionOptions
from activetissue.assays.fusion.record import FusionRecord
from activetissue.assays.fusion.setup import (
    Droplet,
    check_droplet_files,
    set_up_fusion,
)
from activetissue.assays.fusion.write import FILES, draw_snapshot, write_fusion, write_table
from activetissue.io.checkpoint import save_checkpoint
from activetissue.io.trajectory import truncate_after_step
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.simulation import Every, GSDWriter, Progress, Simulation, load_resumable

# Every module of the assay logs as the assay (one name to configure or silence).
logger = logging.getLogger("activetissue.assays.fusion")


def run_identity(
    options: FusionOptions, parameters: ModelParameters, dt: float, seed: int
) -> dict[str, Any]:
    """The settings a checkpoint is written with and a resumed run must share."""
    return {
        "protocol": "fusion",
        "seed": int(seed),
        "dt": float(dt),
        "parameters": parameters.to_dict(),
        **parameters.describe(),
        "overlap": float(options.overlap),
        "measure_steps": options.steps(dt)[0],
        "view_axis": int(options.view_axis),
    }


@dataclass
class RunningPair:
    """A fusion in progress, started or resumed.

    Attributes
    ----------
    sim : Simulation
        The engine.
    rows : list of rows
        ``aspect_ratio.csv`` so far; :func:`evolve` appends to it.
    labels : (N,) int array
        0 for a cell of droplet A, 1 for one of B.
    setup : dict
        The summary's ``setup``.
    mode : {"w", "a"}
        How trajectory.gsd is opened: anew, or to go on with it.
    """

    sim: Simulation
    rows: list[list[float]]
    labels: np.ndarray
    setup: dict[str, Any]
    mode: str


def _start(
    droplet_a: Droplet,
    droplet_b: Droplet,
    options: FusionOptions,
    parameters: ModelParameters,
    dt: float,
    seed: int,
    quiet: bool,
) -> RunningPair:
    setup = set_up_fusion(droplet_a, droplet_b, options, parameters, quiet=quiet)
    sim = Simulation(setup.tissue, parameters, dt=dt, seed=seed)
    rows = [aspect_ratio_row(sim.positions, 0.0, options.view_axis)]
    return RunningPair(sim, rows, setup.labels, setup.info, "w")


def _resume(
    out: Path, identity: dict[str, Any], parameters: ModelParameters, dt: float, seed: int
) -> RunningPair:
    state, meta = load_resumable(out / FILES["checkpoint"], identity, ignore=(), section="run")
    labels = np.asarray(state.pop("labels"))
    rows = [list(r) for r in np.asarray(state.pop("ar_rows"))]
    sim = Simulation(Tissue(state["positions"], state["radii"]), parameters, dt=dt, seed=seed)
    sim.set_state(state)
    traj = out / FILES["trajectory"]
    truncate_after_step(traj, sim.step)
    return RunningPair(sim, rows, labels, meta["setup"], "a" if traj.exists() else "w")


def evolve(
    pair: RunningPair,
    out: Path,
    options: FusionOptions,
    identity: dict[str, Any],
    *,
    progress: Progress | None = None,
) -> FusionRecord:
    """Run the pair to ``options.duration`` (or its plateau); measure, write, checkpoint.

    Every ``measure_every`` τ a row of the aspect ratio, every ``output_every`` a frame of
    trajectory.gsd, every ``checkpoint_every`` a checkpoint (the engine's state, the labels
    and the rows, with aspect_ratio.csv), also at the end and on Ctrl-C.
    """
    sim, rows = pair.sim, pair.rows
    m, o, c, n_total = options.steps(identity["dt"])
    seed = identity["seed"]
    stopped = "duration"

    def checkpoint() -> None:
        state = sim.get_state()
        state["labels"] = pair.labels
        state["ar_rows"] = np.asarray(rows, dtype=float)
        save_checkpoint(out / FILES["checkpoint"], state, {"run": identity, "setup": pair.setup})
        write_table(out, rows)

    def measure_now(_sim: Simulation) -> None:
        rows.append(aspect_ratio_row(sim.positions, sim.time, options.view_axis))

    def checkpoint_and_check(_sim: Simulation) -> bool:
        nonlocal stopped
        checkpoint()
        if options.plateau_stop and plateau_reached(
            rows,
            options.plateau_factor,
            bootstrap=max(options.bootstrap, PLATEAU_BOOTSTRAP),
            seed=seed,
            decay_start=options.decay_start,
        ):
            stopped = "plateau"
            return True
        return False

    traj = out / FILES["trajectory"]
    writer = GSDWriter(traj, o, {**identity, "setup": pair.setup}, mode=pair.mode)
    if pair.mode == "w":
        writer(sim)
    # One run loop (activetissue.simulation): measure, write a frame, checkpoint, in that order.
    actions = [Every(m, measure_now), writer, Every(c, checkpoint_and_check)]
    try:
        sim.run(
            max(0, n_total - sim.step),
            actions,
            progress=progress,
            status=lambda: {"aspect_ratio": rows[-1][1], "aspect_ratio_2d": rows[-1][4]},
        )
        if not sim.stopped and sim.step % m:
            measure_now(sim)  # the last step, when the run does not end on a measurement
    except KeyboardInterrupt:
        checkpoint()
        raise
    finally:
        writer.close()
    checkpoint()
    return FusionRecord(
        rows=rows,
        labels=pair.labels,
        setup=pair.setup,
        positions=sim.positions.copy(),
        time=sim.time,
        steps=sim.step,
        stopped=stopped,
        seed=seed,
        dt=identity["dt"],
        trajectory=traj,
    )


def _options(options: FusionOptions | None, overrides: Mapping[str, Any]) -> FusionOptions:
    """``options`` (default: the defaults) with the keyword overrides of the older call form."""
    return FusionOptions.from_keywords(overrides, options, caller="run_fusion")


def run_fusion(
    droplet_a: Droplet,
    droplet_b: Droplet,
    out_dir: str | os.PathLike[str],
    options: FusionOptions | None = None,
    *,
    parameters: ModelParameters | None = None,
    dt: float = 0.01,
    seed: int = 1,
    resume: bool = False,
    progress: Progress | None = None,
    quiet: bool = False,
    **overrides: Any,
) -> dict[str, Any]:
    """Simulate the fusion of two droplets and fit the decay of their aspect ratio.

    The assay is described in :mod:`activetissue.assays.fusion`.

    Parameters
    ----------
    droplet_a : path, Tissue or None
        The first droplet (a GSD file: its last frame); None prepares one with
        ``options.cells`` cells and the first seed of ``options.droplet_seeds``.
    droplet_b : path, Tissue or None
        The second droplet, likewise (None: the second seed of ``droplet_seeds``).
    out_dir : path
        Receives summary.json, aspect_ratio.csv, aspect_ratio.png, start.png, end.png,
        trajectory.gsd and checkpoint.npz.
    options : FusionOptions, optional
        The placement, the run's length and intervals, the plateau stop, the droplets
        prepared on the fly, the fits, the units and the figures
        (:class:`~activetissue.assays.fusion.FusionOptions`; default: its defaults).
    parameters : ModelParameters, optional
        Model parameters (default: the paper's ectoderm best fit).
    dt : float
        Time step (τ).
    seed : int
        Random seed of the dynamics.
    resume : bool
        Continue from ``out_dir/checkpoint.npz`` (same parameters, seed and set-up).
    progress : callable(t, duration, status) or None
        Called after each measurement; ``status`` has ``aspect_ratio`` and
        ``aspect_ratio_2d``.
    quiet : bool
        Do not print notes to stderr.
    **overrides
        Fields of :class:`~activetissue.assays.fusion.FusionOptions` by name
        (``duration=2000.0``), applied over ``options``: the call form of earlier versions.

    Returns
    -------
    dict
        The summary written to ``summary.json``; its ``options`` are ``options.to_dict()``
        (with the call's ``resume`` and ``quiet``).

    Raises
    ------
    UserError
        An option out of range (naming it), a missing droplet file, a checkpoint written
        with other settings.
    """
    options = _options(options, overrides)
    params = parameters if parameters is not None else ModelParameters()
    units = preset_units(params, options.length_unit_um, options.time_unit_s,
                         options.force_unit_dyn)  # fmt: skip
    if not resume:
        check_droplet_files(droplet_a, droplet_b)  # before the folder is made
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    identity = run_identity(options, params, dt, seed)
    if resume:
        pair = _resume(out, identity, params, dt, seed)
    else:
        # A fresh start: a checkpoint of an earlier run in this folder must not be resumed later.
        (out / FILES["checkpoint"]).unlink(missing_ok=True)
        pair = _start(droplet_a, droplet_b, options, params, dt, seed, quiet)
        if options.figures:
            draw_snapshot(out / FILES["start"], pair.sim.positions, pair.labels, pair.sim.time)
    record = evolve(pair, out, options, identity, progress=progress)
    measurement = measure_fusion(record, options)
    if not measurement.hull.converged and not quiet:
        logger.warning("fusion fit not converged: %s", measurement.hull.message)
    return write_fusion(
        out, record, measurement, options, params, units, resume=resume, quiet=quiet
    )
