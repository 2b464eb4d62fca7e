"""One sweep run: simulate a droplet at one parameter point and measure its observables.

:func:`run_task` is what a worker executes. It starts from the droplet, discards the
transient (20 τ by default), records the cell centres every ``output_interval`` and, from
them, measures (:func:`measure`):

* the MSD (time-origin averaged over all cells, centre-of-mass drift removed) and from it D
  (R²/τ) and α by the sweep's estimator (``observables.estimator``: the diffusive window by
  default, :func:`~activetissue.analysis.dynamics.diffusive_estimate`), with the window's
  lags, and the paper's window estimates (lags whose MSD ranks between the 80 % and 90 %
  largest) beside them as ``D_paper`` and ``alpha_paper``;
* the non-Gaussian parameter α₂(t) and t_c, the lag (τ) of its maximum at lags ≥
  ``t_c_min_lag``; τ* = D t_c / R² with R = 1 (the mean cell radius);
* φ = Σ V_i / V_aggregate, averaged over ``phi_frames`` frames evenly spread over the
  analysed part, with the convex-hull outer radius (:func:`activetissue.analysis.structure.
  packing_fraction`); its error is the paper's one-cell-radius uncertainty;
* the largest overlap δ_ij (R) seen in any recorded frame, the mean overlap of contacts and
  the mean number of contacts per cell.

A run that blows up (:class:`~activetissue.errors.SimulationUnstable`) is a result, not a
crash: its row has status ``unstable``, the step and the reason. Any other exception gives
a row with status ``error`` and the message, so one bad point never stops a sweep.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from activetissue import __version__
from activetissue.errors import SimulationUnstable
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.sweep.spec import DropletSource, PointRun
from activetissue.sweep.store import write_row


@contextlib.contextmanager
def limit_threads(threads: int | None) -> Iterator[None]:
    """Run numba's parallel kernels on at most ``threads`` threads inside the block.

    Why: numba's parallel kernels busy-wait, so with more threads than free cores (several
    workers on one machine) a small droplet runs about ten times slower.
    """
    if threads is None:
        yield
        return
    import numba

    previous = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        numba.set_num_threads(previous)


def prepare_droplet_arrays(
    source: dict[str, Any], attempts: int = 5, threads: int | None = None
) -> dict[str, Any]:
    """Prepare the droplet ``source`` (cells, seed) and return it as stored in a GSD file.

    The arrays are passed through a GSD file (float32 positions, as every cached droplet is
    read back), so a run gives the same result whether its droplet was just prepared or
    read from the cache. A preparation that blows up is retried with a derived seed (the
    seed used is recorded in ``info``).

    Returns
    -------
    dict
        ``positions`` (N, 3) and ``radii`` (N,) in R, ``info`` (the preparation report).
    """
    from activetissue.assays.droplet.run import prepare_droplet
    from activetissue.assays.droplet.write import save_droplet
    from activetissue.io.trajectory import read_frame

    src = DropletSource(**source)
    last: Exception | None = None
    for attempt in range(attempts):
        seed = int(src.seed or 0) + 1_000_003 * attempt  # deterministic retries
        try:
            with limit_threads(threads):
                # The paper's rounded cube: a store's droplets are identified without their
                # shape (DropletSource.identity), so it stays the one every store was run on.
                tissue, report = prepare_droplet(
                    int(src.cells or 0),
                    seed,
                    initial_shape="cube",
                    rounding=ModelParameters.from_dict(src.rounding) if src.rounding else None,
                    max_rounding_time=src.max_rounding_time,
                )
        except SimulationUnstable as exc:
            last = exc
            continue
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "droplet.gsd"
            save_droplet(path, tissue, report)
            positions, radii, info = read_frame(path)
        info = {**info, "requested_seed": src.seed, "seed_used": seed, "attempts": attempt + 1}
        return {"positions": positions, "radii": radii, "info": info}
    raise RuntimeError(f"droplet of {src.cells} cells (seed {src.seed}) unstable: {last}")


def _overlaps(sim: Any) -> tuple[float, float, int]:
    """Largest and mean overlap (R) of the current contacts, and their number."""
    i, j = sim.contacts()
    if len(i) == 0:
        return 0.0, 0.0, 0
    d = np.linalg.norm(sim.positions[j] - sim.positions[i], axis=1)
    delta = sim.radii[i] + sim.radii[j] - d
    return float(delta.max()), float(delta.mean()), len(i)


def simulate(
    positions: np.ndarray,
    radii: np.ndarray,
    model: dict[str, Any],
    run: PointRun,
    seed: int,
    trajectory: str | None = None,
) -> dict[str, Any]:
    """Run one droplet and record its frames after the transient.

    Returns
    -------
    dict
        ``frames`` (n_frames, N, 3) positions in R, ``times`` (τ, from the end of the
        transient), ``radii``, ``max_overlap``, ``mean_overlap``, ``contacts_per_cell``.

    Raises
    ------
    SimulationUnstable
        With ``.partial`` set to the overlap statistics gathered up to the failure.
    """
    from activetissue.simulation import Every, Simulation

    params = ModelParameters.from_dict(model)
    sim = Simulation(Tissue(positions, radii), params, dt=run.dt, seed=seed)
    n_frames = (run.steps - run.transient_steps) // run.output_every + 1
    frames = np.empty((n_frames, sim.n_cells, 3))
    stats = {"max": 0.0, "mean_sum": 0.0, "contacts_sum": 0, "n": 0}
    writer = None
    if trajectory is not None:
        from activetissue.io.trajectory import TrajectoryWriter

        writer = TrajectoryWriter(trajectory)
    record = {"model": model, "seed": seed, "dt": run.dt}

    def observe(k: int) -> None:
        frames[k] = sim.positions
        dmax, dmean, nc = _overlaps(sim)
        stats["max"] = max(stats["max"], dmax)
        stats["mean_sum"] += dmean * nc
        stats["contacts_sum"] += nc
        stats["n"] += 1
        if writer is not None:
            from activetissue.io.trajectory import make_frame

            writer.append(
                make_frame(
                    sim.positions, sim.radii, step=sim.step, time=sim.time, parameters=record
                )
            )

    k_frame = [0]

    def observe_frame(_sim: Any) -> None:
        observe(k_frame[0])
        k_frame[0] += 1

    try:
        # Frames at the end of the transient, then every output_every steps after it.
        sim.run(run.transient_steps)
        observe_frame(sim)
        later = Every(run.output_every, observe_frame, phase=run.transient_steps)
        sim.run((n_frames - 1) * run.output_every, [later])
    except SimulationUnstable as exc:
        raise exc.with_partial(max_overlap=stats["max"]) from None
    finally:
        if writer is not None:
            writer.close()
    n = max(stats["n"], 1)
    return {
        "frames": frames,
        "times": np.arange(n_frames) * run.output_interval,
        "radii": sim.radii.copy(),
        "max_overlap": stats["max"],
        "mean_overlap": stats["mean_sum"] / max(stats["contacts_sum"], 1),
        "contacts_per_cell": 2.0 * stats["contacts_sum"] / (n * sim.n_cells),
    }


def _curve_indices(n_lags: int, points: int) -> np.ndarray:
    """About ``points`` log-spaced lag indices in [1, n_lags − 1] (unique)."""
    if n_lags <= 1:
        return np.zeros(0, dtype=np.int64)
    idx = np.unique(np.round(np.geomspace(1, n_lags - 1, points)).astype(np.int64))
    return idx


def measure(
    frames: np.ndarray,
    times: np.ndarray,
    radii: np.ndarray,
    config: dict[str, Any],
    curve_points: int = 64,
    fft_workers: int = 1,
) -> dict[str, Any]:
    """Observables of a recorded droplet run (the one place that calls the analysis).

    Parameters
    ----------
    frames : ndarray (n_frames, N, 3)
        Cell centres (R), evenly spaced in time.
    times : ndarray (n_frames,)
        Frame times (τ).
    radii : ndarray (N,)
        Cell radii (R).
    config : dict
        The sweep's ``observables`` table (:func:`activetissue.sweep.spec._observables`).
    curve_points : int
        Lags of the MSD and α₂ curves kept in the row.
    fft_workers : int
        Threads of the MSD's FFTs.

    Returns
    -------
    dict
        Row columns: D (R²/τ), alpha, t_c (τ), tau_star, phi, phi_error, alpha2_max,
        D_resolved, t_c_resolved (the raw t_c is kept; D is NaN where not resolved),
        D_upper_bound (R²/τ), D_lag_min and D_lag_max (τ, the window read), D_paper (R²/τ)
        and alpha_paper (the paper's window), curve_lag (τ), curve_msd (R²), curve_alpha2;
        ``clusters`` and
        ``largest_cluster`` (fraction of the cells) of the last frame's contact network;
        ``detached``: cells without any contact for 10 τ or more.
    """
    from activetissue.analysis.glassy import GlassyDynamics
    from activetissue.analysis.structure import packing_fraction
    from activetissue.io.tracks import tracks_from_frames

    wanted = set(config.get("measure", ()))
    out: dict[str, Any] = {}
    if wanted & {"D", "alpha", "t_c", "tau_star"}:
        from activetissue.analysis.dynamics import DiffusiveWindow

        gd = GlassyDynamics(
            radius=1.0,
            min_lag=float(config.get("t_c_min_lag", 0.0)),
            remove_rotation=bool(config.get("remove_rotation", False)),
            estimator=str(config.get("estimator", "diffusive")),
            diffusive_window=DiffusiveWindow(**config.get("diffusive_window", {})),
            fft_workers=fft_workers,
            n_bootstrap=0,  # a sweep's errors are its seeds' scatter
        ).compute(tracks_from_frames(frames, times))
        out.update(D_resolved=gd.resolved.D, t_c_resolved=gd.resolved.t_c)
        out.update(
            D=gd.D,
            alpha=gd.alpha,
            t_c=gd.t_c,
            tau_star=gd.tau_star,
            alpha2_max=gd.alpha2_max,
            D_upper_bound=gd.window.upper_bound,
            D_lag_min=gd.window.lag_min,
            D_lag_max=gd.window.lag_max,
            D_paper=gd.D_paper,
            alpha_paper=gd.alpha_paper,
        )
        res = gd.msd_result
        idx = _curve_indices(len(res.lag), curve_points)
        out.update(
            curve_lag=res.lag[idx].tolist(),
            curve_msd=res.msd[idx].tolist(),
            curve_alpha2=res.alpha2[idx].tolist(),
        )
    if "phi" in wanted:
        picks = np.unique(
            np.linspace(0, len(frames) - 1, int(config.get("phi_frames", 20))).astype(int)
        )
        method = str(config.get("phi_method", "hull"))
        vals = [packing_fraction(frames[k], radii, method) for k in picks]
        out["phi"] = float(np.mean([v.phi for v in vals]))
        out["phi_error"] = float(np.mean([v.error for v in vals]))
    if "clusters" in wanted:
        from activetissue.analysis.contacts import contact_network

        net = contact_network(frames[-1], radii)
        out["clusters"] = net.clusters
        out["largest_cluster"] = net.largest_cluster / max(len(radii), 1)
    if "detached" in wanted:
        from activetissue.analysis.contacts import detached_cells

        interval = float(times[1] - times[0]) if len(times) > 1 else 1.0
        out["detached"] = detached_cells(frames, radii, interval, 10.0)
    return out


def base_row(task: dict[str, Any]) -> dict[str, Any]:
    """The identifying columns of a task's row (parameters, seed, configuration)."""
    run = PointRun(**task["run"])
    droplet = DropletSource(**task["droplet"])
    record = {
        "model": task["model"],
        "seed": task["seed"],
        "replicate": task["replicate"],
        "run": run.to_dict(),
        "droplet": droplet.identity(),
        "observables": task["observables"],
        "sweep": task["sweep"],
        "sweep_seed": task["sweep_seed"],
    }
    row = {
        "key": task["key"],
        "sweep": task["sweep"],
        "point": task["point"],
        "replicate": task["replicate"],
        "seed": task["seed"],
        "cells": droplet.cells if droplet.cells is not None else -1,
        "dt": run.dt,
        "steps": run.steps,
        "transient": run.transient,
        "duration": run.duration,
        "output_interval": run.output_interval,
        "droplet": droplet.name,
        "sweep_seed": task["sweep_seed"],
        "version": __version__,
        "parameters": json.dumps(record, sort_keys=True),
    }
    for k, v in task["model"].items():
        row[f"model.{k}"] = v
    return row


def _finished_row(path: Path) -> dict[str, Any] | None:
    if not path.is_file():
        return None
    import pyarrow.parquet as pq

    from activetissue.sweep.store import FINISHED

    try:
        row = pq.read_table(path).to_pylist()[0]
    except Exception:  # unreadable: run again and overwrite it
        return None
    return row if row.get("status") in FINISHED else None


def run_task(
    task: dict[str, Any],
    droplet: dict[str, Any],
    rows: str | None = None,
    threads: int | None = None,
    trajectories: str | None = None,
) -> dict[str, Any]:
    """Execute one sweep run and return its row (also written to ``rows`` if given).

    Parameters
    ----------
    task : dict
        :meth:`activetissue.sweep.spec.Task.to_dict`.
    droplet : dict
        ``positions`` (N, 3) and ``radii`` (N,) of the starting droplet (R).
    rows : str, optional
        Directory of the row files (a shared filesystem): the worker writes its row as soon
        as it is done, so a killed driver loses nothing.
    threads : int, optional
        Threads for numba and the FFTs in this worker (1 per worker process by default).
    trajectories : str, optional
        Directory for the run's GSD trajectory (``output.trajectories``).
    """
    if rows is not None:
        done = _finished_row(Path(rows) / f"{task['key']}.parquet")
        if done is not None:
            # Already done (a worker that died after writing its row, before the scheduler
            # heard of it): never run a finished point twice.
            return done
    start = time.perf_counter()
    row = base_row(task)
    try:
        run = PointRun(**task["run"])
        traj = None
        if trajectories is not None and task["output"].get("trajectories"):
            os.makedirs(trajectories, exist_ok=True)
            traj = os.path.join(trajectories, f"{task['key']}.gsd")
        cells = len(droplet["radii"])
        row["cells"] = cells
        with limit_threads(threads):
            rec = simulate(
                droplet["positions"], droplet["radii"], task["model"], run, task["seed"], traj
            )
        row.update(
            max_overlap=rec["max_overlap"],
            mean_overlap=rec["mean_overlap"],
            contacts_per_cell=rec["contacts_per_cell"],
        )
        with limit_threads(threads):
            obs = measure(
                rec["frames"],
                rec["times"],
                rec["radii"],
                task["observables"],
                curve_points=int(task["output"].get("curve_points", 64)),
                fft_workers=threads or -1,
            )
        if "max_overlap" not in task["observables"].get("measure", ()):
            row["max_overlap"] = math.nan
        row.update(obs)
        row.update(status="ok", stable=True)
    except SimulationUnstable as exc:
        partial = exc.partial
        row.update(
            status="unstable",
            stable=False,
            unstable_step=exc.step,
            reason=exc.reason,
            max_overlap=partial.get("max_overlap", math.nan),
        )
    except Exception as exc:  # one bad point must not stop the sweep: record it
        row.update(status="error", stable=False, reason=f"{type(exc).__name__}: {exc}"[:500])
    row["wall_time"] = time.perf_counter() - start
    if rows is not None:
        write_row(rows, row)
    return row
