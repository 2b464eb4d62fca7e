"""Surface tension without plates: a periodic slab of tissue and the Kirkwood–Buff route.

The slab fills a periodic cube of side L between two free surfaces normal to z: its
thickness h = L / ``tiles`` at packing fraction 1, the rest of the box empty, so the cells
are periodic in x and y and meet no image across z (the gap is wider than any contact). It
is a minimised periodic packing (FIRE, no activity, Γ = 0, as for a droplet) cut along z
and tiled in x and y (:func:`prepare_slab`); then the tissue runs at the model's parameters for
``equilibrate`` τ and the virial of every pair force is sampled every ``sample_every`` τ
for ``duration`` τ. γ = ⟨2 W_zz − W_xx − W_yy⟩ / (4 L²) (:mod:`activetissue.analysis.tension`),
its error by 10 blocks in time, and the profiles of density and P_N − P_T across the slab,
in bins of z from the slab's middle (the circular mean of z, so a drifting slab is
followed).

This is the reference the tensiometer is checked against: no plates, no contact radius, no
fit. The one assumption is that the slab stays a slab (a thin one can break into a
cylinder or a droplet): the summary reports the slab's thickness at the start and the end
and the cells that left it.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from activetissue import _checks
from activetissue.analysis.tensiometry import preset_units
from activetissue.analysis.tension import slab_tension
from activetissue.assays.droplet import minimize_fire
from activetissue.assays.tension_options import TensionOptions
from activetissue.errors import UserError
from activetissue.io.jsonio import json_clean, write_json
from activetissue.model.parameters import ModelParameters, sample_radii
from activetissue.model.state import Tissue
from activetissue.simulation import Every, Progress, Simulation

GAP_MIN = 4.0
"""Smallest empty gap (R) between the slab and its periodic image in z: two contact
diameters, so no cell reaches across it."""


def prepare_slab(
    n_cells: int,
    seed: int,
    *,
    tiles: int = 2,
    radius_width: float = 0.1,
) -> tuple[Tissue, float, float]:
    """A slab of about ``n_cells`` cells; returns (tissue, box side L, thickness h).

    A periodic cube of side h holding n_cells / tiles² cells at packing fraction 1 is
    minimised (FIRE, Γ = 0, no activity) and tiled tiles × tiles times in x and y: a bulk
    packing cut along z, in a cube of side L = tiles · h that leaves an empty gap of
    (tiles − 1) h in z. The cut faces become the two free surfaces once the run starts.

    Parameters
    ----------
    n_cells : int
        Number of cells wanted; the slab has tiles² · (n_cells // tiles²).
    seed : int
        Seed of the random positions and radii.
    tiles : int
        Copies of the minimised cube along x and along y (>= 2): L / h.
    radius_width : float
        Full width of the triangular radius distribution (R).
    """
    _checks.integer("tiles", tiles, minimum=2)
    per_tile = n_cells // (tiles * tiles)
    rng = np.random.default_rng([seed, 0x51AB])
    radii = sample_radii(max(per_tile, 2), rng, radius_width)
    h = float((4.0 / 3.0 * np.pi * np.sum(radii**3)) ** (1.0 / 3.0))
    passive = ModelParameters(
        adhesion=0.0, active_force=0.0, persistence_time=1.0, boundary="periodic", box_length=h
    )
    reach = 2.0 * (2.0 * radii.max() + passive.skin)
    if h < max(reach, GAP_MIN):
        need = math.ceil(tiles * tiles * per_tile * (max(reach, GAP_MIN) / h) ** 3)
        raise UserError(
            f"cells: {n_cells} cells make a slab {h:.2g} R thick with {tiles}×{tiles} tiles; "
            f"need at least {need} cells"
        )
    cube = Tissue(rng.uniform(0.0, h, size=(per_tile, 3)), radii)
    sim = Simulation(cube, passive, seed=seed)
    minimize_fire(sim)
    base = np.mod(sim.positions, h)
    side = tiles * h
    shifts = [
        np.array([a * h, b * h, 0.5 * (side - h)]) for a in range(tiles) for b in range(tiles)
    ]
    pos = np.concatenate([base + shift for shift in shifts])
    return Tissue(pos, np.tile(radii, tiles * tiles)), side, h


def slab_coordinates(z: np.ndarray, side: float) -> np.ndarray:
    """z relative to the slab's middle (R), in [−L/2, L/2): the circular mean of z."""
    angle = 2.0 * np.pi * z / side
    centre = side / (2.0 * np.pi) * math.atan2(np.sin(angle).mean(), np.cos(angle).mean())
    return np.mod(z - centre + 0.5 * side, side) - 0.5 * side


def run_tension(
    out: str | os.PathLike[str] | None,
    options: TensionOptions | None = None,
    *,
    parameters: ModelParameters | None = None,
    seed: int = 1,
    dt: float = 0.01,
    progress: Progress | None = None,
    quiet: bool = False,
    **keywords: Any,
) -> dict[str, Any]:
    """Surface tension of a slab of tissue (see the module notes); writes into ``out``.

    Parameters
    ----------
    out : path or None
        Output folder: ``summary.json``, ``profile.csv``, ``tension.csv`` and
        ``tension.png`` (None: write nothing, return the summary).
    options : TensionOptions or None
        The slab and its sampling (:class:`~activetissue.assays.tension_options.TensionOptions`:
        ``cells``, ``tiles``, ``equilibrate`` and ``duration`` in τ, ``sample_every`` in τ,
        ``bins``); default: its defaults.
    parameters : ModelParameters or None
        The model (default: the default preset); the boundary is set to the slab's box.
    seed : int
        Seed of the slab and of the run.
    dt : float
        Time step (τ).
    progress : callable(t, total, status) or None
        After every chunk (:data:`activetissue.simulation.Progress`).
    quiet : bool
        No figure when True.
    **keywords
        Fields of ``options`` by name (``cells=200, duration=40.0``), replacing its values.

    Returns
    -------
    dict
        The summary: ``surface_tension`` {value, error, unit "K", contact, active,
        physical {value, error, unit "dyn/cm"}}, the run's setup, seed and parameters, and
        ``options`` (:meth:`TensionOptions.to_dict`).

    Raises
    ------
    TypeError
        A keyword that is no option.
    UserError
        A value out of range, naming it.
    """
    opts = TensionOptions.from_keywords(keywords, options, caller="run_tension")
    params = parameters if parameters is not None else ModelParameters()
    cells, tiles, bins = opts.cells, opts.tiles, opts.bins
    equilibrate, duration = opts.equilibrate, opts.duration
    every, n_samples = opts.samples(dt)
    params.validate(dt)
    t0 = time.perf_counter()
    slab, side, h = prepare_slab(cells, seed, tiles=tiles)
    run_params = dataclasses.replace(params, boundary="periodic", box_length=side)
    sim = Simulation(slab, run_params, dt=dt, seed=seed)
    sim.run(round(equilibrate / dt), progress=progress)
    edges = np.linspace(-0.5 * side, 0.5 * side, bins + 1)
    contact, active, counts, times = [], [], [], []
    thickness = []

    def sample(s: Simulation) -> None:
        z = slab_coordinates(s.positions[:, 2], side)
        cell_bins = np.clip(np.searchsorted(edges, z, side="right") - 1, 0, bins - 1)
        v = s.virial(cell_bins, bins)
        contact.append(v["contact_profile"])
        active.append(v["active_profile"])
        counts.append(np.bincount(cell_bins, minlength=bins))
        times.append(s.time)
        thickness.append(float(np.sqrt(12.0) * z.std()))

    sim.run(n_samples * every, [Every(every, sample)], progress=progress)
    result = slab_tension(
        np.array(contact), np.array(active), side * side, edges=edges, counts=np.array(counts)
    )
    z_end = slab_coordinates(sim.positions[:, 2], side)
    left = int(np.sum(np.abs(z_end) > 0.5 * h + 3.0))
    units = preset_units(params)
    summary: dict[str, Any] = {
        "protocol": "tension",
        "seed": seed,
        "parameters": run_params.to_dict(),
        **params.describe(),
        "cells": slab.n_cells,
        "tiles": tiles,
        "box_length": side,
        "area": side * side,
        "slab_thickness": {"initial": h, "start": thickness[0], "end": thickness[-1], "unit": "R"},
        "cells_outside_slab": left,
        "equilibrate": equilibrate,
        "duration": duration,
        "sample_every": every * dt,
        "samples": len(times),
        "dt": dt,
        "surface_tension": units.quantity(
            result.value,
            result.error,
            "K",
            "dyn/cm",
            contact=result.contact,
            active=result.active,
            method="Kirkwood-Buff: <2 W_zz - W_xx - W_yy> / (4 A), 10 blocks in time",
        ),
        "units": dataclasses.asdict(units),
        "options": opts.to_dict(),
        "wall_time_s": time.perf_counter() - t0,
    }
    if out is not None:
        write_outputs(Path(out), summary, result, times, quiet)
    return summary


def write_outputs(out: Path, summary: dict, result: Any, times: list, quiet: bool) -> None:
    """summary.json, profile.csv, tension.csv and (unless quiet) tension.png, atomically."""
    import pandas as pd

    from activetissue.assays.common import write_csv_atomic

    out.mkdir(parents=True, exist_ok=True)
    profile = pd.DataFrame(
        {
            "z": result.z,
            "density": result.density,
            "stress_difference": result.stress_difference,
        }
    )
    write_csv_atomic(out / "profile.csv", profile)
    write_csv_atomic(out / "tension.csv", pd.DataFrame({"time": times, "gamma": result.samples}))
    if not quiet:
        from activetissue.plots.tension import plot_tension

        plot_tension(result, out / "tension.png", summary["surface_tension"], times)
    write_json(out / "summary.json", json_clean(summary))
