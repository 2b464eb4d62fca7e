"""A finished compression read back from its files and measured again.

The run's options come back as the typed object (:func:`recorded_options`), so a later
analysis reads ``opts.hold_time``, not a dictionary key, whatever version wrote the run.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue.analysis.compression import compression_measurements
from activetissue.analysis.shape import CompressionGeometry
from activetissue.analysis.tensiometry import SimulationUnits, force_balance
from activetissue.assays.compression.options import CompressionOptions
from activetissue.errors import UserError
from activetissue.io.trajectory import read_trajectory
from activetissue.model.walls import Walls, cell_wall_forces

RECORD_DEFAULTS = {"closing": "top"}
"""Options a run's record may predate: a run made before both plates closed closed the
top one only (the paper's)."""


def recorded_options(summary: Mapping[str, Any]) -> CompressionOptions:
    """The options a run's ``summary.json`` records, as the object it ran with.

    Keys a later version added are ignored; a key the record predates takes its value of
    then (:data:`RECORD_DEFAULTS`), else its default; a value an earlier version accepted
    and today's checks refuse takes its default (:meth:`~activetissue.options.Options.from_record`).
    """
    return CompressionOptions.from_record({**RECORD_DEFAULTS, **(summary.get("options") or {})})


def compression_geometry_from_trajectory(
    run_dir: str | os.PathLike[str],
    summary: dict[str, Any],
    force_table: pd.DataFrame,
) -> dict[str, Any]:
    """R1, R2, R3 of a finished run from its trajectory's frames in the geometry window.

    The walls are rebuilt from the summary's set-up and options; the top wall's height at
    each frame is read from the force table.
    """
    opts, setup = recorded_options(summary), summary["setup"]
    t_stop = float(setup["stop_time"])
    t_from = opts.plateau_start(t_stop)
    traj = read_trajectory(Path(run_dir) / "trajectory.gsd")
    z_bottom = float(setup.get("z_bottom_target", setup["z_bottom"]))  # the hold's
    walls = Walls(
        z_bottom,
        setup["z_top_initial"],
        radius=opts.wall_radius,
        spacing=opts.wall_spacing,
        stiffness=opts.wall_stiffness,
        law=opts.wall_law,
    )
    z_edges = np.arange(z_bottom, setup["z_top_target"] + opts.profile_bin, opts.profile_bin)
    sampler = CompressionGeometry(z_edges, mode=opts.profile_mode, sectors=opts.sectors)
    tt = force_table["time"].to_numpy(float)
    zz = force_table["top_wall_z"].to_numpy(float)
    for k in np.nonzero(traj.times >= t_from - 1e-9)[0]:
        pos = traj.positions[k]
        z_top = float(np.interp(traj.times[k], tt, zz))
        top = np.any(cell_wall_forces(pos, traj.radii, walls, z_top) != 0, axis=1)
        bot = np.any(cell_wall_forces(pos, traj.radii, walls, walls.z_bottom) != 0, axis=1)
        sampler.sample(pos, traj.radii, top, bot)
    return sampler.result(opts.profile_margin)


def analyze_compression_run(
    run_dir: str | os.PathLike[str],
    *,
    units: SimulationUnits | None = None,
    fit_delay: float | None = None,
    bootstrap: int = 100,
    geometry: bool = True,
) -> dict[str, Any]:
    """Re-analyse a finished compression (``force.csv``, ``trajectory.gsd``, ``summary.json``).

    Parameters
    ----------
    run_dir : path
        The run's folder.
    units : SimulationUnits, optional
        Physical units (default: the run's own).
    fit_delay : float, optional
        Start of the relaxation fit after the stop (τ); default the run's option.
    bootstrap : int
        Block-bootstrap refits of the relaxation fit.
    geometry : bool
        Measure R1–R3 again from the trajectory's frames (else take the summary's).

    Returns
    -------
    dict
        The measurements of
        :func:`~activetissue.analysis.compression.compression_measurements` beside the
        run's record (seed, cells, parameters, hold, strain, closing, stop time).
    """
    d = Path(run_dir)
    summary_path = d / "summary.json"
    if not summary_path.is_file():
        raise UserError(f"{d}: no summary.json (not a finished compression run)")
    summary = json.loads(summary_path.read_text())
    opts = recorded_options(summary)
    table = pd.read_csv(d / "force.csv")
    if units is None:
        u = summary.get("units", {})
        units = SimulationUnits.from_dict(u)
    t_stop = summary["setup"].get("stop_time")
    if t_stop is None:
        raise UserError(f"{d}: the plate never reached its target (status {summary['status']})")
    geo = (
        compression_geometry_from_trajectory(d, summary, table)
        if geometry
        else {k: summary["geometry"].get(k, math.nan) for k in ("R1", "R2", "R3")}
    )
    if not geometry:
        geo.update(summary["geometry"], errors={"R1": None, "R2": None, "R3": None})
    measured = compression_measurements(
        table["time"].to_numpy(float),
        table["force_top"].to_numpy(float),
        table["top_wall_z"].to_numpy(float),
        float(t_stop),
        geo,
        units,
        setup=summary["setup"],
        fit_delay=opts.fit_delay if fit_delay is None else fit_delay,
        bootstrap=bootstrap,
        seed=int(summary.get("seed", 0)),
    )
    plateau_start = opts.plateau_start(t_stop)
    balance = force_balance(
        table["time"].to_numpy(float),
        table["force_top"].to_numpy(float),
        table["force_bottom"].to_numpy(float),
        plateau_start,
    )
    return {
        "source": str(d),
        "closing": opts.closing,
        "force_balance": balance,
        "seed": summary.get("seed"),
        "cells": summary.get("droplet", {}).get("cells"),
        "parameters": summary.get("parameters"),
        "hold_time": opts.hold_time,
        "strain": opts.strain,
        "stop_time": t_stop,
        "duration": float(table["time"].iloc[-1]),
        "units": units.to_dict(),
        "status": summary.get("status"),
        **measured.fields,
    }
