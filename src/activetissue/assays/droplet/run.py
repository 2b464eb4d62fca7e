"""The droplet's run: :func:`round_droplet`, the rounding stage (the run loop, returning the
:class:`~activetissue.assays.droplet.record.DropletReport`); :func:`prepare_droplet`, which
chains the cells placed (:func:`~activetissue.assays.droplet.setup.place_cells`), their
rounding and its verdict (:func:`~activetissue.assays.droplet.measure.measure_droplet`); and
:func:`run_droplet`, the same written into a folder (``activetissue droplet``)."""

from __future__ import annotations

import math
import os
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from activetissue import _checks
from activetissue.assays.droplet.measure import hull_shape, measure_droplet, stationary
from activetissue.assays.droplet.options import DropletOptions
from activetissue.assays.droplet.record import DropletReport
from activetissue.assays.droplet.setup import (
    DropletStart,
    place_cells,
    rounding_parameters,
    spatial_order,
)
from activetissue.assays.droplet.write import save_droplet
from activetissue.errors import UserError
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.simulation import Every, Progress, Simulation


def round_droplet(
    start: DropletStart,
    parameters: ModelParameters,
    options: DropletOptions,
    *,
    cells: int,
    seed: int,
    progress: Progress | None = None,
) -> tuple[Tissue, DropletReport]:
    """Evolve the placed cells freely under ``parameters`` until their shape is stationary
    (no trend in the hull volume or asphericity over ``options.window`` τ, after
    ``options.min_rounding_time`` τ) or ``options.max_rounding_time`` τ have passed.

    Returns the cells, recentred on their centre of mass and sorted spatially, and the
    report of the stage (its verdict, ``rounded``, is :func:`measure_droplet`'s).
    """
    dt = options.dt
    report = DropletReport(
        cells, seed, start.box_length, asdict(start.minimisation), options.initial_shape
    )
    report.rounding = parameters.to_dict()
    free = Simulation(start.tissue, parameters, dt=dt, seed=seed)
    vol0, sph0 = hull_shape(free.positions)
    report.asphericity_initial = 1.0 - sph0
    history = [(0.0, vol0, 1.0 - sph0)]
    chunk = max(1, round(options.check_every / dt))
    n_window = max(2, round(options.window / options.check_every))
    min_time = min(options.min_rounding_time, options.max_rounding_time)

    def check_shape(sim: Simulation) -> bool:
        vol, sph = hull_shape(sim.positions)
        history.append((sim.time, vol, 1.0 - sph))
        if sim.time >= min_time - 1e-9 and len(history) > n_window:
            report.stationary = bool(stationary(np.array(history[-n_window:]), options.tolerance))
        return report.stationary

    n_checks = math.ceil(options.max_rounding_time / dt / chunk - 1e-9)
    free.run(
        n_checks * chunk,
        [Every(chunk, check_shape)],
        progress=progress,
        status=lambda: f"asphericity {history[-1][2]:.3f}",
    )
    report.rounding_time = free.time
    report.asphericity_final = history[-1][2]
    report.hull_volume_final = history[-1][1]
    report.history = [list(h) for h in history]
    pos = free.positions - free.positions.mean(axis=0)
    order = spatial_order(pos)
    return Tissue(pos[order], free.radii[order]), report


def prepare_droplet(
    n_cells: int = 1000,
    seed: int = 0,
    options: DropletOptions | None = None,
    *,
    rounding: ModelParameters | None = None,
    progress: Progress | None = None,
    **fields: Any,
) -> tuple[Tissue, DropletReport]:
    """Prepare a rounded droplet of ``n_cells`` cells.

    ``prepare_droplet(300, 1, initial_shape="cube", max_rounding_time=20.0)`` and
    ``prepare_droplet(300, 1, DropletOptions(initial_shape="cube", max_rounding_time=20.0))``
    are the same preparation.

    Parameters
    ----------
    n_cells : int
        Number of cells.
    seed : int
        Seed of the random cube and of the rounding run.
    options : DropletOptions, optional
        How the droplet is prepared (default: the defaults of every field): the radii
        (``radius_width`` in R, ``radius_width_reading``), the ``initial_shape``
        (``"ball"`` or ``"cube"``), the rounding stage's time step ``dt`` and its length
        (``min_rounding_time``, ``max_rounding_time``, τ) and the stationarity test
        (``check_every`` and ``window`` in τ, ``tolerance``).
    rounding : ModelParameters or None
        Parameters of the rounding stage; default: for a ball the default preset (its
        surface settles at the parameters it will run at), for a cube
        :func:`~activetissue.assays.droplet.setup.rounding_parameters` of the default
        reading (the paper's σ 1, p_t 0.1).
    progress : callable(t, total, status) or None
        Called with the time rounded so far and the longest rounding time (τ).
    **fields
        Fields of :class:`~activetissue.assays.droplet.options.DropletOptions`
        (``initial_shape="cube"``, ``max_rounding_time=20.0``), applied on ``options``.

    Returns
    -------
    (Tissue, DropletReport)
        Centres recentred on the centre of mass and sorted spatially.

    Raises
    ------
    TypeError
        A keyword that is no option (as Python reports an unknown keyword argument).
    UserError
        A value out of range, naming it (a :class:`ValueError`).
    """
    # Checked before the minimisation, which takes seconds for large droplets.
    o = DropletOptions.from_keywords(fields, options, caller="prepare_droplet")
    start = place_cells(n_cells, seed, o)
    ball = o.initial_shape == "ball"
    params = rounding or (ModelParameters() if ball else rounding_parameters())
    tissue, report = round_droplet(start, params, o, cells=n_cells, seed=seed, progress=progress)
    return tissue, measure_droplet(report)


def run_droplet(
    out: str | os.PathLike[str] | None,
    options: DropletOptions | None = None,
    *,
    parameters: ModelParameters | None = None,
    cells: int = 1000,
    seed: int = 0,
    progress: Progress | None = None,
    quiet: bool = False,
    **keywords: Any,
) -> dict[str, Any]:
    """Prepare a droplet (:func:`prepare_droplet`) and write it as ``out/droplet.gsd``.

    Parameters
    ----------
    out : path or None
        Output folder, made once the droplet is (None: write nothing, return the summary).
    options : DropletOptions or None
        How the droplet is prepared; default: its defaults.
    parameters : ModelParameters or None
        The model a ball's surface settles under (default: the default preset). A cube is
        rounded under the paper's rounding parameters
        (:func:`~activetissue.assays.droplet.setup.rounding_parameters`) and refuses them.
    cells : int
        Number of cells N.
    seed : int
        Seed of the random packing and of the rounding run.
    progress : callable(t, total, status) or None
        Called with the time rounded so far and the longest rounding time (τ).
    quiet : bool
        Accepted as every assay's run takes it; a droplet writes no figure.
    **keywords
        Fields of ``options`` by name (``initial_shape="cube"``), replacing its values.

    Returns
    -------
    dict
        What the droplet file records of its preparation
        (:meth:`~activetissue.assays.droplet.record.DropletReport.summary`).

    Raises
    ------
    TypeError
        A keyword that is no option.
    UserError
        A value out of range, naming it, or ``parameters`` for a cube.
    """
    opts = DropletOptions.from_keywords(keywords, options, caller="run_droplet")
    _checks.integer("cells", cells, minimum=2)
    _checks.integer("seed", seed, minimum=0)
    if parameters is not None and opts.initial_shape == "cube":
        raise UserError(
            "model: a cube is rounded under the paper's rounding parameters; a preset or model "
            "keys are for a ball"
        )
    tissue, report = prepare_droplet(cells, seed, opts, rounding=parameters, progress=progress)
    if out is not None:
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        save_droplet(folder / "droplet.gsd", tissue, report)
    return report.summary()
