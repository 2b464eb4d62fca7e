"""Run a droplet and measure it as the paper does (the tracks, phase and sensitivity stages).

:func:`measure_frames` is the sweeps' observable
(:func:`activetissue.sweep.observables.measure`) with the paper's settings, so it sits
above ``sweep`` in the layers; the g(r) of a droplet is
:func:`activetissue.analysis.structure.droplet_gofr`.

The stages that sweep (phase, sensitivity) give their points to the sweep executor:
:func:`stage_spec` builds the :class:`~activetissue.sweep.spec.SweepSpec` of a stage's
points (its own design points, seeds and droplets, so a point runs exactly as
:func:`run_and_measure` runs it from the stored droplet), and :func:`run_points` runs it on
the context's scheduler into a store that a later run resumes.

:func:`fit_parameters` is what the figures draw of an assay's fit record (the compression
and fusion stages).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.reproduce.context import Context
from activetissue.reproduce.sizes import DT

if TYPE_CHECKING:
    from activetissue.sweep.spec import SweepSpec, Task

PAPER_OBSERVABLES: dict[str, Any] = {
    "measure": ["D", "alpha", "t_c", "tau_star", "phi", "clusters"],
    "remove_rotation": True,
    "t_c_min_lag": 0.0,
    "phi_frames": 20,
    "phi_method": "hull",
}
"""The sweeps' ``[observables]`` table of the paper's measurement (:func:`measure_frames`)."""
CURVE_POINTS = 64
"""Log-spaced lags kept of the MSD and α₂ curves."""


def measure_frames(frames: np.ndarray, times: np.ndarray, radii: np.ndarray) -> dict[str, Any]:
    """D, α, t_c, τ*, α₂ max, φ and clusters of recorded frames, as the paper measures them.

    The sweeps' observable (:func:`activetissue.sweep.observables.measure`): MSD and α₂ by
    :class:`~activetissue.analysis.glassy.GlassyDynamics` (rigid rotation removed, R = 1),
    φ from the hull averaged over 20 frames, clusters of the last frame's contact network;
    ``curve_*`` are 64 log-spaced lags of the MSD and α₂.
    """
    from activetissue.sweep.observables import measure

    out = measure(frames, times, radii, PAPER_OBSERVABLES, curve_points=CURVE_POINTS)
    out["D_resolved"] = bool(out["D_resolved"])
    out["t_c_resolved"] = bool(out["t_c_resolved"])
    out.pop("phi_error", None)
    out.pop("largest_cluster", None)
    out.pop("D_fit", None)
    return out


def run_and_measure(
    ctx: Context,
    tissue: Tissue,
    params: ModelParameters,
    duration: float,
    transient: float,
    seed: int,
    *,
    gofr_frames: int = 0,
    status: str = "",
) -> dict[str, Any]:
    """Run a droplet, record a frame every 1 τ after the transient, measure like the paper."""
    from activetissue.analysis.structure import droplet_gofr
    from activetissue.simulation import Every, Simulation

    simulation = Simulation(tissue, params, dt=DT, seed=seed)
    n_cells = tissue.n_cells
    transient_steps = int(round(transient / DT))
    simulation.run(transient_steps)
    ctx.tracker.add(n_cells * transient_steps, message=status)
    n_frames = frame_count(duration, transient)
    frames = np.empty((n_frames, n_cells, 3))
    frames[0] = simulation.positions
    every = int(round(1.0 / DT))
    next_frame = [1]

    def record(running: Simulation) -> None:
        k = next_frame[0]
        frames[k] = running.positions
        next_frame[0] += 1
        if k % 20 == 0 or k == n_frames - 1:
            ctx.tracker.add(n_cells * every * (k - (k - 1) // 20 * 20), message=status)

    simulation.run((n_frames - 1) * every, [Every(every, record, phase=transient_steps)])
    out = measure_frames(frames, np.arange(n_frames) * 1.0, simulation.radii)
    if gofr_frames:
        out["gofr"] = droplet_gofr(frames[-gofr_frames:])
    return out


def frame_count(duration: float, transient: float) -> int:
    """Frames :func:`run_and_measure` records: one every 1 τ from the end of the transient."""
    return int(round((duration - transient) / 1.0)) + 1


def stage_spec(
    ctx: Context,
    name: str,
    points: Sequence[dict[str, float]],
    sizes: dict[str, Any],
    seeds: Sequence[int],
) -> SweepSpec:
    """A stage's points as a sweep that runs them as :func:`run_and_measure` does.

    Parameters
    ----------
    ctx : Context
        The base parameters and the droplets (``DIR/droplets/``).
    name : str
        The stage (the sweep's name).
    points : sequence of dict
        Model values of each point (the stage's design points, used as given).
    sizes : dict
        ``cells``, ``duration`` and ``transient`` (τ).
    seeds : sequence of int
        Replicate k of every point runs on seed ``seeds[k]`` from the droplet of
        ``sizes["cells"]`` cells prepared with that seed (the stage's own seeds, not the
        sweeps' derived ones).
    """
    from activetissue.sweep.spec import spec_from_dict

    every = int(round(1.0 / DT))
    transient_steps = int(round(sizes["transient"] / DT))
    steps = transient_steps + (frame_count(sizes["duration"], sizes["transient"]) - 1) * every
    data = {
        "name": name,
        "seed": int(ctx.seed),
        "seeds": len(seeds),
        "replicate_seeds": [int(s) for s in seeds],
        "run": {
            "dt": DT,
            "steps": steps,
            "transient": sizes["transient"],
            "output_interval": every * DT,
            "cells": int(sizes["cells"]),
        },
        "model": ctx.params.to_dict(),
        "points": [dict(p) for p in points],
        "droplet": {"paths": [str(ctx.droplet_file(sizes["cells"], s)) for s in seeds]},
        "observables": dict(PAPER_OBSERVABLES),
        "output": {"curve_points": CURVE_POINTS},
        # Run in this process (no scheduler): on its threads.
        "execution": {"threads": 0},
    }
    return spec_from_dict(data, source=name)


def store_dir(ctx: Context, spec: SweepSpec) -> Path:
    """The store of a stage's sweep: ``DIR/<stage>/runs-<digest>``, one per run configuration,
    base model, droplets and seeds, so a changed size starts a new store and its points
    accumulate in it."""
    from activetissue.sweep.spec import derive_seed

    return ctx.out / spec.name / f"runs-{derive_seed(spec.fingerprint()) % 16**8:08x}"


def run_points(ctx: Context, spec: SweepSpec, label: Callable[[Task], str]) -> list[dict[str, Any]]:
    """Run the missing rows of ``spec`` on the context's scheduler; every row, in task order.

    Rows already finished in the store (:func:`store_dir`) are not run again. Without a
    scheduler the runs go one after the other in this process, on its threads; with one
    (``"local"``, ``"slurm"`` or an address) they go to the cluster. Each row is counted in
    the tracker as it arrives, with ``label(task)`` as its message.
    """
    from activetissue.sweep.execute import execute_spec
    from activetissue.sweep.store import finished_keys, read_store

    store = store_dir(ctx, spec)
    tasks = spec.tasks()
    per_run = float(spec.run.cells or 0) * spec.run.steps
    reused = len(finished_keys(store) & {t.key for t in tasks})
    if reused:
        ctx.tracker.add(per_run * reused, message=f"{spec.name}: {reused} runs from the store")
    execute_spec(
        spec,
        store,
        scheduler=ctx.scheduler or "serial",
        workers=ctx.workers,
        resume=True,
        progress=False,
        on_row=lambda task, _row: ctx.tracker.add(per_run, message=label(task)),
    )
    by_key = {r["key"]: r for r in read_store(store).to_dict("records")}
    missing = [t.key for t in tasks if t.key not in by_key]
    if missing:
        raise RuntimeError(f"{spec.name}: {len(missing)} runs gave no row (store {store})")
    return [by_key[t.key] for t in tasks]


def mean_sd(values: Sequence[float | None]) -> tuple[float | None, float | None, int]:
    """Mean, standard deviation (None for one value) and count of the finite values."""
    finite = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    if not finite:
        return None, None, 0
    sd = float(np.std(finite, ddof=1)) if len(finite) > 1 else None
    return float(np.mean(finite)), sd, len(finite)


def fit_parameters(fit: dict[str, Any]) -> dict[str, Any]:
    """What a figure draws of a fit's record (``RelaxationFit.to_dict()``): t0, plateau,
    amplitude, tau and whether it converged."""
    return {
        "t0": fit.get("t0"),
        "plateau": fit.get("plateau"),
        "amplitude": fit.get("amplitude"),
        "tau": fit.get("tau"),
        "converged": bool(fit.get("converged")),
    }
