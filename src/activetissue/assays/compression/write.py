"""The files of a compression run: ``force.csv``, ``summary.json``'s record, ``force.png``.

``trajectory.gsd`` is written as the run goes
(:func:`~activetissue.assays.compression.run.compress`), each frame carrying
:func:`run_header`.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from activetissue.analysis.relaxation import RelaxationFit
from activetissue.analysis.tensiometry import SimulationUnits
from activetissue.assays.common import write_csv_atomic
from activetissue.assays.compression.measure import PAPER_COMPRESSION
from activetissue.assays.compression.options import CompressionOptions
from activetissue.model.parameters import ModelParameters

if TYPE_CHECKING:
    from activetissue.assays.compression.record import CompressionRecord
    from activetissue.assays.compression.setup import CompressionSetup

FORCE_COLUMNS = ("time", "top_wall_z", "force_top", "force_bottom", "bottom_wall_z")
"""Columns of ``force.csv``: τ, R, K·R (on the top wall, >= 0), K·R (bottom, <= 0), R."""


def run_header(
    options: CompressionOptions,
    parameters: ModelParameters,
    *,
    dt: float,
    seed: int,
    quiet: bool = False,
) -> dict[str, Any]:
    """The run's identity: protocol, seed, dt, model parameters and options (as recorded).

    ``quiet`` is not an option; earlier records held it beside them, and still do.
    """
    return {
        "protocol": "compression",
        "seed": int(seed),
        "dt": float(dt),
        "parameters": parameters.to_dict(),
        **parameters.describe(),
        "options": {**options.to_dict(), "quiet": bool(quiet)},
    }


def write_force_table(
    path: str | os.PathLike[str], record: CompressionRecord, record_every: int
) -> None:
    """``force.csv``: every ``record_every``-th step of the force log (:data:`FORCE_COLUMNS`)."""
    table = np.column_stack([record.time, record.log, record.bottom_z])[::record_every]
    write_csv_atomic(path, pd.DataFrame(table, columns=list(FORCE_COLUMNS)))


def compression_summary(
    header: dict[str, Any],
    record: CompressionRecord,
    setup: CompressionSetup,
    droplet: dict[str, Any],
    units: SimulationUnits,
    t_stop: float | None,
) -> dict[str, Any]:
    """The summary's record of a run, before its measurements are added.

    Parameters
    ----------
    header : dict
        :func:`run_header`.
    record : CompressionRecord
        The run's status and steps.
    setup : CompressionSetup
        The plates' heights and targets and the droplet's rotation.
    droplet : dict
        Its source, cells and roundness.
    units : SimulationUnits
        The run's physical units.
    t_stop : float or None
        When the walls stopped (τ).
    """
    return {
        "protocol": header["protocol"],
        "status": record.status,
        **header,
        "droplet": droplet,
        "units": units.to_dict(),
        "setup": {
            **setup.plates,
            "stop_time": t_stop,
            "steps": record.steps,
            "rotation": setup.rotation.tolist(),
        },
        "paper": PAPER_COMPRESSION,
        "files": {"force": "force.csv", "trajectory": "trajectory.gsd", "figure": "force.png"},
    }


def write_force_figure(
    path: str | os.PathLike[str],
    record: CompressionRecord,
    fit: RelaxationFit | None,
    t_stop: float | None,
    *,
    title: str,
) -> None:
    """``force.png``: the force on the top wall, the wall's height and the relaxation fit."""
    from activetissue.plots import save_figure
    from activetissue.plots.assays import plot_force_curve

    fig = plot_force_curve(
        record.time,
        record.log[:, 1],
        fit=fit,
        stop_time=t_stop,
        wall_z=record.log[:, 0],
        title=title,
    )
    save_figure(fig, path, dpi=120)
