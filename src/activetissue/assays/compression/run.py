"""The simulated compression: :func:`run_compression`, and its run loop :func:`compress`.

:func:`run_compression` chains the steps of the assay: the options resolved
(:class:`~activetissue.assays.compression.options.CompressionOptions`), the droplet placed
(:func:`~activetissue.assays.compression.setup.place_droplet`), the plates closed and held
(:func:`compress`, which returns a :class:`CompressionRecord`), the run measured
(:func:`~activetissue.assays.compression.measure.measure_compression`) and its files
written (:mod:`~activetissue.assays.compression.write`).
"""

from __future__ import annotations

import dataclasses
import logging
import os
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.analysis.shape import CompressionGeometry
from activetissue.analysis.tensiometry import preset_units
from activetissue.assays.common import load_droplet
from activetissue.assays.compression.measure import measure_compression, stop_time
from activetissue.assays.compression.options import CompressionOptions
from activetissue.assays.compression.record import CompressionRecord
from activetissue.assays.compression.setup import CompressionSetup, place_droplet
from activetissue.assays.compression.write import (
    compression_summary,
    run_header,
    write_force_figure,
    write_force_table,
)
from activetissue.assays.droplet.measure import roundness
from activetissue.errors import SimulationUnstable
from activetissue.io.jsonio import write_json
from activetissue.io.trajectory import TrajectoryWriter, make_frame
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.model.walls import Walls, cell_wall_forces
from activetissue.simulation import Every, Progress, Simulation

logger = logging.getLogger(__name__)


def _wall_frame(sim: Simulation, walls: Walls, header: dict[str, Any]):
    extent = float(np.abs(sim.positions[:, :2]).max() + 2.0)
    sites = np.concatenate(
        [walls.sites(sim.bottom_wall, extent), walls.sites(sim.top_wall, extent)]
    )
    return make_frame(
        sim.positions,
        sim.radii,
        step=sim.step,
        time=sim.time,
        parameters=header,
        extra_positions=sites,
        extra_radii=np.full(len(sites), walls.radius),
        extra_type="wall",
    )


def compress(
    setup: CompressionSetup,
    options: CompressionOptions,
    parameters: ModelParameters,
    trajectory: str | os.PathLike[str],
    *,
    dt: float,
    seed: int,
    header: dict[str, Any],
    progress: Progress | None = None,
) -> CompressionRecord:
    """Close the plates, hold them, and record the forces, the frames and the geometry.

    Parameters
    ----------
    setup : CompressionSetup
        The droplet and walls in place, and the assay's steps.
    options : CompressionOptions
        Output and geometry sampling (``output_every``, ``geometry_window``, the profile).
    parameters : ModelParameters
        Model parameters.
    trajectory : path
        GSD file written with a frame (cells and wall particles) every ``output_every``.
    dt : float
        Time step (τ).
    seed : int
        Random seed of the run.
    header : dict
        The run's record stored with each frame (:func:`~.write.run_header`).
    progress : callable(t, t_total, status) or None
        Called after every output frame; ``status`` has ``force`` (mean over the last
        interval, K·R) and ``wall_z`` (R).

    Returns
    -------
    CompressionRecord
        A run that went unstable returns what it had, with the failure.
    """
    plates, walls, o = setup.plates, setup.walls, options
    sim = Simulation(
        setup.tissue,
        parameters,
        dt=dt,
        seed=seed,
        walls=walls,
        wall_speed=setup.speed,
        wall_target=plates["z_top_target"],
    )
    n_total, n_bottom = setup.n_total, setup.n_bottom
    log = np.zeros((n_total, 3))
    bottom_z = setup.bottom_heights(dt)
    chunk = max(1, int(round(o.output_every / dt)))
    geometry_from = setup.n_approach + int(round((1.0 - o.geometry_window) * setup.n_hold))
    z_edges = np.arange(
        plates["z_bottom_target"], plates["z_top_target"] + o.profile_bin, o.profile_bin
    )
    sampler = CompressionGeometry(z_edges, mode=o.profile_mode, sectors=o.sectors)
    failure: SimulationUnstable | None = None
    done = frames = 0

    def keep_log(values: np.ndarray | None, first: int) -> None:
        nonlocal done
        if values is not None:
            log[first : first + len(values)] = values
            done = first + len(values)

    with TrajectoryWriter(trajectory, mode="w") as traj:

        def write_frame(s: Simulation) -> None:
            nonlocal frames
            traj.append(_wall_frame(s, walls, header))
            frames += 1

        def sample_geometry(s: Simulation) -> None:
            if s.step - 1 >= geometry_from:
                pos, rad = s.positions, s.radii
                top = np.any(cell_wall_forces(pos, rad, walls, s.top_wall) != 0, axis=1)
                bot = np.any(cell_wall_forces(pos, rad, walls, s.bottom_wall) != 0, axis=1)
                sampler.sample(pos, rad, top, bot)

        def move_bottom(s: Simulation) -> None:
            # The engine moves only the top wall; the bottom one follows step by step.
            s.set_bottom_wall(bottom_z[min(s.step, n_total - 1)])

        write_frame(sim)
        try:
            # One run loop (activetissue.simulation); the engine's per-step wall forces go to `log`.
            # While the bottom wall moves the loop goes step by step (a few hundred steps).
            actions = [Every(chunk, write_frame), Every(chunk, sample_geometry)]
            for steps, extra in ((n_bottom, [Every(1, move_bottom)]), (n_total - n_bottom, [])):
                sim.run(
                    steps,
                    actions + extra,
                    progress=progress,
                    status=lambda: {
                        "force": float(log[max(done - chunk, 0) : done, 1].mean()),
                        "wall_z": sim.top_wall,
                    },
                    on_advance=keep_log,
                )
            if n_total % chunk:
                write_frame(sim)  # the last frame, when the run does not end on an output
                sample_geometry(sim)
        except SimulationUnstable as exc:
            failure = exc
    return CompressionRecord(log[:done], bottom_z[:done], dt, frames, sampler, failure)


def run_compression(
    droplet: str | os.PathLike[str] | Tissue,
    out_dir: str | os.PathLike[str],
    options: CompressionOptions | None = None,
    *,
    parameters: ModelParameters | None = None,
    dt: float = 0.01,
    seed: int = 1,
    progress: Progress | None = None,
    quiet: bool = False,
    **overrides: Any,
) -> dict[str, Any]:
    """Simulate a tensiometer compression and measure τ_r, F_eq, R1–R3 and γ.

    ``run_compression(droplet, out, hold_time=300, strain=0.2)`` and
    ``run_compression(droplet, out, CompressionOptions(hold_time=300, strain=0.2))`` are the
    same run.

    Parameters
    ----------
    droplet : path or Tissue
        The droplet (GSD file from ``prepare_droplet``; its last frame) or a Tissue.
    out_dir : path
        Created if needed; receives summary.json, force.csv, trajectory.gsd, force.png.
    options : CompressionOptions, optional
        The assay and its measurement (default: the defaults of every field).
    parameters : ModelParameters, optional
        Model parameters (default: the paper's ectoderm best fit).
    dt : float
        Time step (τ).
    seed : int
        Random seed of the run.
    progress : callable(t, t_total, status) or None
        Called after every output frame; ``status`` has ``force`` (mean over the last
        interval, K·R) and ``wall_z`` (R).
    quiet : bool
        Do not log notes (fit problems, an unround droplet, unbalanced plates).
    **overrides
        Fields of :class:`CompressionOptions` (``hold_time=300``), applied on ``options``.

    Returns
    -------
    dict
        The summary written to ``summary.json``; its ``options`` are
        :meth:`CompressionOptions.to_dict` of the run, the wall spacing resolved.

    Raises
    ------
    TypeError
        A keyword that is no option (as Python reports an unknown keyword argument).
    UserError
        A value out of range, naming it; a missing droplet file.
    SimulationUnstable
        After the outputs of the steps done are written.
    """
    opts = CompressionOptions.from_keywords(overrides, options, caller="run_compression")
    params = parameters if parameters is not None else ModelParameters()
    params.validate(dt)  # as the engine will, but before the folder is made
    units = preset_units(params, opts.length_unit_um, opts.time_unit_s, opts.force_unit_dyn)
    tissue, source = load_droplet(droplet)  # before the folder: a bad path
    out = Path(out_dir)  # leaves no empty folder behind
    out.mkdir(parents=True, exist_ok=True)
    setup = place_droplet(tissue, opts, dt)
    # Recorded as run: an unset wall spacing is that of area fraction 1.
    opts = dataclasses.replace(opts, wall_spacing=setup.walls.lattice_spacing)
    header = run_header(opts, params, dt=dt, seed=seed, quiet=quiet)
    trajectory = out / "trajectory.gsd"
    record = compress(
        setup, opts, params, trajectory, dt=dt, seed=seed, header=header, progress=progress
    )
    write_force_table(out / "force.csv", record, opts.record_every)
    t_stop = stop_time(record, setup.plates)
    droplet_record = {
        "source": source,
        "cells": setup.tissue.n_cells,
        "roundness": roundness(setup.tissue.positions),
    }
    summary = compression_summary(header, record, setup, droplet_record, units, t_stop)
    r = droplet_record["roundness"]
    if not r["round"] and not quiet:
        logger.warning(
            "compression: the droplet is not round (hull asphericity %.3g, %.2g x a ball's)",
            r["asphericity"],
            r["ratio"],
        )
    fields, fit = measure_compression(record, setup, opts, units, t_stop, seed=seed, quiet=quiet)
    summary.update(fields)
    title = f"compression of {setup.tissue.n_cells} cells, strain {opts.strain:g}, seed {seed}"
    write_force_figure(out / "force.png", record, fit, t_stop, title=title)
    write_json(out / "summary.json", summary)
    if record.failure is not None:  # the outputs so far are written; the caller learns why
        raise record.failure
    return summary
