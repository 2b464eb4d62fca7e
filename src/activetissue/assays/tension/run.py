"""The tension assay's run: :func:`run_tension` chains the slab
(:func:`~activetissue.assays.tension.setup.prepare_slab`), its run (:func:`sample_slab`,
which returns a :class:`~activetissue.assays.tension.record.TensionRecord`), the
measurement (:func:`~activetissue.assays.tension.measure.measure_tension`) and the files
(:func:`~activetissue.assays.tension.write.write_tension`)."""

from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.assays.tension.measure import measure_tension
from activetissue.assays.tension.options import TensionOptions
from activetissue.assays.tension.record import TensionRecord
from activetissue.assays.tension.setup import prepare_slab, slab_coordinates
from activetissue.assays.tension.write import write_tension
from activetissue.model.parameters import ModelParameters
from activetissue.simulation import Every, Progress, Simulation


def sample_slab(
    options: TensionOptions,
    parameters: ModelParameters,
    *,
    seed: int,
    dt: float,
    progress: Progress | None = None,
) -> TensionRecord:
    """Prepare the slab, run it for ``options.equilibrate`` τ, then sample its virial every
    ``options.sample_every`` τ for ``options.duration`` τ.

    Parameters
    ----------
    options : TensionOptions
        The slab and its sampling.
    parameters : ModelParameters
        The model; the run takes it in the slab's periodic box.
    seed : int
        Seed of the slab and of the run.
    dt : float
        Time step (τ).
    progress : callable(t, total, status) or None
        After every chunk (:data:`activetissue.simulation.Progress`).
    """
    started = time.perf_counter()
    bins = options.bins
    every, n_samples = options.samples(dt)
    parameters.validate(dt)
    slab, side, h = prepare_slab(options.cells, seed, tiles=options.tiles)
    run_params = dataclasses.replace(parameters, boundary="periodic", box_length=side)
    sim = Simulation(slab, run_params, dt=dt, seed=seed)
    sim.run(round(options.equilibrate / dt), progress=progress)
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
    return TensionRecord(
        contact=np.array(contact),
        active=np.array(active),
        counts=np.array(counts),
        times=times,
        thickness=thickness,
        edges=edges,
        z_end=slab_coordinates(sim.positions[:, 2], side),
        side=side,
        thickness_initial=h,
        cells=slab.n_cells,
        parameters=parameters,
        run_parameters=run_params,
        seed=seed,
        dt=dt,
        every=every,
        started=started,
    )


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
    """Surface tension of a slab of tissue (see :mod:`activetissue.assays.tension`); writes
    into ``out``.

    Parameters
    ----------
    out : path or None
        Output folder: ``summary.json``, ``profile.csv``, ``tension.csv`` and
        ``tension.png`` (None: write nothing, return the summary).
    options : TensionOptions or None
        The slab and its sampling (:class:`~activetissue.assays.tension.options.TensionOptions`:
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
    record = sample_slab(opts, params, seed=seed, dt=dt, progress=progress)
    result, summary = measure_tension(record, opts)
    if out is not None:
        write_tension(Path(out), summary, result, record.times, quiet)
    return summary
