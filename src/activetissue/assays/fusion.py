"""Aggregate fusion: two droplets fuse; the aspect ratio of the pair decays.

Simulated protocol (the model: docs/model.md)
---------------------------------------------
1. Two droplets (files, tissues, or prepared on the fly with different seeds) are centred
   on the x axis, their centres of mass a distance R_a + R_b − ``overlap`` apart, R the
   outer radius of each (:func:`activetissue.analysis.structure.outer_radius`: the
   equivalent-sphere radius of the hull of the centres plus the mean cell radius), so
   their outer radii overlap by ``overlap`` (0.5 R). Cells 0 … N_a − 1 are droplet A.
2. The pair evolves freely under the model. Every ``measure_every`` τ the aspect ratio
   of the 3D convex hull of all centres is measured
   (:func:`activetissue.analysis.shape.hull_aspect_ratio`), with the 2D version of its
   projection along ``view_axis`` (z: seen from above, the fusion axis in the image).
3. AR(t) = AR_∞ + A exp(−t/τ_f) is fitted (block-bootstrap errors). τ_f is rescaled to
   the experiment by Young's relation dr_a/dt ∝ γ/(η V^(1/3)):
   τ_exp = τ_f · (R_exp/R_sim) / (γ_exp/γ_sim) (paper: ≈ 2 and ≈ 23), in minutes via τ.
4. Checkpoints (``checkpoint.npz``: the engine state and the AR series so far) are written
   every ``checkpoint_every`` τ, at the end, and on Ctrl-C; ``resume=True`` continues a run
   bit-identically (the trajectory is cut back to the checkpoint), also to a longer
   ``duration``. With ``plateau_stop`` the run ends once the fit has converged and the run
   has lasted ``plateau_factor`` × τ_f (AR within e^-3 ≈ 5 % of its plateau by default).

:func:`analyze_fusion_movie` measures the same aspect ratio on an experimental movie.
"""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue import _checks
from activetissue.analysis.relaxation import plateau_check
from activetissue.analysis.shape import (
    classify_fusion,
    fit_aspect_ratio,
    fusion_geometry,
    hull_aspect_ratio,
    mask_aspect_ratio,
    projected_aspect_ratio,
    segment_aggregate,
)
from activetissue.analysis.tensiometry import (
    RelaxationFit,
    SimulationUnits,
    preset_units,
    quantity_with_physical,
)
from activetissue.assays.common import load_droplet, write_csv_atomic
from activetissue.errors import UserError
from activetissue.io.checkpoint import load_checkpoint, save_checkpoint
from activetissue.io.jsonio import write_json
from activetissue.io.trajectory import truncate_after_step
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.paper import fusion_values
from activetissue.simulation import Every, GSDWriter, Progress, Simulation, load_resumable
from activetissue.units import quantity_dict, to_unit

logger = logging.getLogger(__name__)
PAPER_FUSION = fusion_values()
"""The paper's simulated fusion (:func:`activetissue.paper.fusion_values`)."""
COLUMNS = ["time", "aspect_ratio", "major", "minor", "aspect_ratio_2d", "major_2d", "minor_2d"]
_NOT_OPTIONS = ("droplet_a", "droplet_b", "out_dir", "parameters", "dt", "seed", "progress")


def place_droplets(
    a: Tissue, b: Tissue, overlap: float = 0.5
) -> tuple[Tissue, np.ndarray, dict[str, float]]:
    """Put droplets A (at −x) and B (at +x) so their outer radii overlap by ``overlap`` (R).

    Returns the combined tissue (A's cells first), labels (0 for A, 1 for B) and the
    placement (outer radii and centre separation, R).
    """
    from activetissue.analysis.structure import outer_radius

    ra = outer_radius(a.positions, a.radii, method="hull")
    rb = outer_radius(b.positions, b.radii, method="hull")
    sep = ra + rb - overlap
    if sep <= 0:
        raise UserError(f"overlap: {overlap} is larger than the droplets' radii ({ra + rb:.3g})")
    pa = a.positions - a.positions.mean(axis=0) + [-0.5 * sep, 0.0, 0.0]
    pb = b.positions - b.positions.mean(axis=0) + [0.5 * sep, 0.0, 0.0]
    tissue = Tissue(np.concatenate([pa, pb]), np.concatenate([a.radii, b.radii]))
    labels = np.repeat([0, 1], [a.n_cells, b.n_cells])
    return tissue, labels, {"outer_radius_a": ra, "outer_radius_b": rb, "separation": sep}


def measure(positions: np.ndarray, time: float, view_axis: int = 2) -> list[float]:
    """One row of ``aspect_ratio.csv``: time, 3D AR, major, minor, 2D AR, major, minor."""
    h3 = hull_aspect_ratio(positions)
    h2 = projected_aspect_ratio(positions, view_axis)
    return [time, h3.aspect_ratio, h3.major, h3.minor, h2.aspect_ratio, h2.major, h2.minor]


def _prepare(
    source, cells: int, seed: int, shape: str, params: ModelParameters
) -> tuple[Tissue, str]:
    if source is None:
        from activetissue.assays.droplet import prepare_droplet, rounding_parameters

        # A carved ball settles under the fusion's own parameters; a cube is rounded under
        # the paper's rounding parameters of the reading.
        rounding = (
            params
            if shape == "ball"
            else rounding_parameters(params.active_scope, params.ring_point)
        )
        tissue, _ = prepare_droplet(cells, seed, initial_shape=shape, rounding=rounding)
        return tissue, f"prepared (cells={cells}, seed={seed}, initial_shape={shape})"
    return load_droplet(source)


def _fit_summary(
    fit: RelaxationFit, units: SimulationUnits, radius_ratio: float, tension_ratio: float
) -> dict[str, Any]:
    ok = fit.converged
    tau = fit.tau if ok else None
    err = fit.tau_error if ok else None
    scale = radius_ratio / tension_ratio
    return {
        "fit": fit.to_dict(),
        "decay_time": quantity_with_physical(
            tau, err, "tau", units.time_s / 60, "min", note="" if ok else fit.message
        ),
        "AR_inf": quantity_dict(
            fit.plateau if ok else None, fit.plateau_error if ok else None, "1"
        ),
        "rescaled_decay_time": quantity_dict(
            None if tau is None else units.time_min(tau) * scale,
            None if err is None else units.time_min(err) * scale,
            "min",
            formula="tau_f * (R_exp/R_sim) / (gamma_exp/gamma_sim) * tau_unit",
            radius_ratio=radius_ratio,
            tension_ratio=tension_ratio,
        ),
    }


def run_fusion(
    droplet_a: str | os.PathLike[str] | Tissue | None,
    droplet_b: str | os.PathLike[str] | Tissue | None,
    out_dir: str | os.PathLike[str],
    *,
    parameters: ModelParameters | None = None,
    dt: float = 0.01,
    seed: int = 1,
    overlap: float = 0.5,
    duration: float = 1000.0,
    measure_every: float = 10.0,
    output_every: float | None = None,
    checkpoint_every: float = 500.0,
    plateau_stop: bool = False,
    plateau_factor: float = 3.0,
    resume: bool = False,
    cells: int = 1000,
    droplet_seeds: tuple[int, int] = (1, 2),
    droplet_shape: str = "ball",
    view_axis: int = 2,
    bootstrap: int = 200,
    radius_ratio: float = 2.0,
    tension_ratio: float = 23.0,
    length_unit_um: float | None = None,
    time_unit_s: float | None = None,
    force_unit_dyn: float | None = None,
    figures: bool = True,
    progress: Progress | None = None,
    quiet: bool = False,
) -> dict[str, Any]:
    """Simulate the fusion of two droplets and fit the decay of their aspect ratio.

    Parameters
    ----------
    droplet_a : path, Tissue or None
        The first droplet (a GSD file: its last frame); None prepares one with ``cells``
        cells and the first seed of ``droplet_seeds``.
    droplet_b : path, Tissue or None
        The second droplet, likewise (None: the second seed of ``droplet_seeds``).
    out_dir : path
        Receives summary.json, aspect_ratio.csv, aspect_ratio.png, start.png, end.png,
        trajectory.gsd and checkpoint.npz.
    parameters : ModelParameters, optional
        Model parameters (default: the paper's ectoderm best fit).
    dt : float
        Time step (τ).
    seed : int
        Random seed of the dynamics.
    overlap : float
        Overlap (R) of the droplets' outer radii at the start.
    duration : float
        Total simulated time (τ); a resumed run may be given a longer one.
    measure_every : float
        Interval (τ) between aspect-ratio measurements.
    output_every : float, optional
        Interval (τ) between trajectory frames (default 10 × ``measure_every``); rounded to
        a multiple of ``measure_every``, as is ``checkpoint_every``.
    checkpoint_every : float
        Interval (τ) between checkpoints.
    plateau_stop : bool
        Stop once the fit has converged, τ_f and the amplitude are 3 bootstrap errors from
        zero and t >= ``plateau_factor`` × τ_f. The hull AR can level off before the pair
        has fused: at the ectoderm preset a 2 × 1,000-cell pair's AR settles from 2.12 to
        about 2.0 within ~5,000 τ while the centres keep approaching (docs/reproduction.md),
        so check ``geometry`` before trusting a plateau stop.
    plateau_factor : float
        How many decay times τ_f to run before ``plateau_stop`` stops the run.
    resume : bool
        Continue from ``out_dir/checkpoint.npz`` (same parameters, seed and set-up).
    cells : int
        Number of cells of each droplet prepared on the fly.
    droplet_seeds : (int, int)
        Seeds of the two droplets prepared on the fly.
    droplet_shape : {"ball", "cube"}
        How droplets prepared on the fly start: ``"ball"`` (default) carves each from a
        packing and lets its surface settle for 100 τ under ``parameters``; ``"cube"`` is
        the paper's cube rounded under the reading's rounding parameters, which keeps a
        hull asphericity ~1.8× a ball's (:func:`activetissue.assays.droplet.prepare_droplet`).
        The summary's ``setup.roundness`` says how round both droplets were.
    view_axis : int
        Axis (0, 1, 2) the 2D projection looks along.
    bootstrap : int
        Block-bootstrap refits for the fit errors.
    radius_ratio : float
        R_exp/R_sim of the aggregates, for the rescaled time (paper: 2).
    tension_ratio : float
        γ_exp/γ_sim, for the rescaled time (paper: 23).
    length_unit_um : float, optional
        R in µm; default: that of the parameters' preset (:mod:`activetissue.presets`), or
        of the default preset for a custom set.
    time_unit_s : float, optional
        τ in s; default as for ``length_unit_um``.
    force_unit_dyn : float, optional
        K·R in dyn; default as for ``length_unit_um``.
    figures : bool
        Draw start.png, end.png and aspect_ratio.png (about a second each).
    progress : callable(t, duration, status) or None
        Called after each measurement; ``status`` has ``aspect_ratio`` and
        ``aspect_ratio_2d``.
    quiet : bool
        Do not print notes to stderr.

    Returns
    -------
    dict
        The summary written to ``summary.json``.
    """
    arguments = dict(locals())  # first: only the call's arguments
    params = parameters if parameters is not None else ModelParameters()
    _checks.positive("duration", duration)
    _checks.positive("measure_every", measure_every)
    _checks.positive("checkpoint_every", checkpoint_every)
    _checks.positive("overlap", overlap, allow_zero=True)
    _checks.positive("plateau_factor", plateau_factor)
    if view_axis not in (0, 1, 2):
        raise UserError(f"view_axis: {view_axis!r} must be 0, 1 or 2")
    units = preset_units(params, length_unit_um, time_unit_s, force_unit_dyn)
    for droplet in (droplet_a, droplet_b) if not resume else ():
        if isinstance(droplet, str | os.PathLike) and not Path(droplet).is_file():
            raise UserError(f"{droplet}: no such GSD file")  # before the folder is made
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    m = max(1, int(round(measure_every / dt)))
    o = m * max(1, int(round((output_every or 10 * measure_every) / (m * dt))))
    c = m * max(1, int(round(checkpoint_every / (m * dt))))
    n_total = int(round(duration / dt))
    ckpt_path, traj_path = out / "checkpoint.npz", out / "trajectory.gsd"
    run = {
        "protocol": "fusion",
        "seed": int(seed),
        "dt": float(dt),
        "parameters": params.to_dict(),
        **params.describe(),
        "overlap": float(overlap),
        "measure_steps": m,
        "view_axis": int(view_axis),
    }

    if resume:
        state, meta = load_resumable(ckpt_path, run, ignore=(), section="run")
        labels = np.asarray(state.pop("labels"))
        rows = [list(r) for r in np.asarray(state.pop("ar_rows"))]
        setup = meta["setup"]
        sim = Simulation(Tissue(state["positions"], state["radii"]), params, dt=dt, seed=seed)
        sim.set_state(state)
        truncate_after_step(traj_path, sim.step)
        mode = "a" if traj_path.exists() else "w"
    else:
        if droplet_shape not in ("ball", "cube"):
            raise UserError(f"droplet_shape: {droplet_shape!r} must be 'ball' or 'cube'")
        a, src_a = _prepare(droplet_a, cells, droplet_seeds[0], droplet_shape, params)
        b, src_b = _prepare(droplet_b, cells, droplet_seeds[1], droplet_shape, params)
        tissue, labels, placement = place_droplets(a, b, overlap)
        from activetissue.assays.droplet import roundness

        shapes = {"a": roundness(a.positions), "b": roundness(b.positions)}
        setup = {
            **placement,
            "droplet_a": src_a,
            "droplet_b": src_b,
            "cells_a": a.n_cells,
            "cells_b": b.n_cells,
            "roundness": shapes,
            "droplets_round": all(v["round"] for v in shapes.values()),
        }
        if not setup["droplets_round"] and not quiet:
            logger.warning(
                "fusion: the droplets are not round (hull asphericity %.3g and %.3g, %.2g and "
                "%.2g x a ball's; gyration axis ratios %.3g and %.3g)",
                shapes["a"]["asphericity"],
                shapes["b"]["asphericity"],
                shapes["a"]["ratio"],
                shapes["b"]["ratio"],
                shapes["a"]["gyration_ratio"],
                shapes["b"]["gyration_ratio"],
            )
        sim = Simulation(tissue, params, dt=dt, seed=seed)
        rows = [measure(sim.positions, 0.0, view_axis)]
        mode = "w"
    record = {**run, "setup": setup}

    def checkpoint() -> None:
        state = sim.get_state()
        state["labels"] = labels
        state["ar_rows"] = np.asarray(rows, dtype=float)
        save_checkpoint(ckpt_path, state, {"run": run, "setup": setup})
        write_csv_atomic(out / "aspect_ratio.csv", pd.DataFrame(rows, columns=COLUMNS))

    def snapshot(name: str) -> None:
        if figures:
            from activetissue.plots.assays import plot_hull_snapshot

            plot_hull_snapshot(sim.positions, out / name, hull=hull_aspect_ratio(sim.positions),
                               labels=labels, title=f"fusion, t = {sim.time:g} τ")  # fmt: skip

    if not resume:
        snapshot("start.png")
    stopped = "duration"

    def measure_now(_sim: Simulation) -> None:
        rows.append(measure(sim.positions, sim.time, view_axis))

    def checkpoint_and_check(_sim: Simulation) -> bool:
        nonlocal stopped
        checkpoint()
        if plateau_stop and _plateau_reached(
            rows, plateau_factor, bootstrap=max(bootstrap, PLATEAU_BOOTSTRAP), seed=seed
        ):
            stopped = "plateau"
            return True
        return False

    writer = GSDWriter(traj_path, o, record, mode=mode)
    if mode == "w":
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

    data = np.asarray(rows, dtype=float)
    fit3 = fit_aspect_ratio(data[:, 0], data[:, 1], t0=0.0, bootstrap=bootstrap, seed=seed)
    fit2 = fit_aspect_ratio(data[:, 0], data[:, 4], t0=0.0, bootstrap=bootstrap, seed=seed)
    if not fit3.converged and not quiet:
        logger.warning("fusion fit not converged: %s", fit3.message)
    if figures:
        from activetissue.plots.assays import plot_aspect_ratio

        title = f"fusion of {setup['cells_a']} + {setup['cells_b']} cells"
        plot_aspect_ratio(data[:, 0], data[:, 1], out / "aspect_ratio.png", fit=fit3,
                          aspect_ratio_2d=data[:, 4], fit_2d=fit2, title=title)  # fmt: skip
    snapshot("end.png")
    summary: dict[str, Any] = {
        "protocol": "fusion",
        "status": "complete",
        "stopped": stopped,
        "seed": int(seed),
        "dt": float(dt),
        "parameters": params.to_dict(),
        **params.describe(),
        "options": {k: v for k, v in arguments.items() if k not in _NOT_OPTIONS},
        "setup": setup,
        "units": units.to_dict(),
        "time": sim.time,
        "steps": sim.step,
        "aspect_ratio": {
            "initial": data[0, 1],
            "final": data[-1, 1],
            "initial_2d": data[0, 4],
            "final_2d": data[-1, 4],
            "measurements": len(data),
        },
        **_fit_summary(fit3, units, radius_ratio, tension_ratio),
        "projected": _fit_summary(fit2, units, radius_ratio, tension_ratio),
        "paper": PAPER_FUSION,
        "geometry": fusion_geometry_series(traj_path, setup["cells_a"]),
        "files": {
            "aspect_ratio": "aspect_ratio.csv",
            "figure": "aspect_ratio.png",
            "start": "start.png",
            "end": "end.png",
            "trajectory": "trajectory.gsd",
            "checkpoint": "checkpoint.npz",
        },
    }
    g = summary["geometry"]
    if len(g["time"]) >= 2:
        summary["classification"] = classify_fusion(
            data[:, 1], g["centre_distance"], g["neck_radius"], g["crossed_fraction"]
        ).to_dict()
    write_json(out / "summary.json", summary)
    return summary


PLATEAU_PRECISION = 3.0
"""A run stops at its plateau only once τ_f and the decay's amplitude are each at least this
many block-bootstrap errors from zero."""


PLATEAU_BOOTSTRAP = 50
"""Fewest block-bootstrap refits behind a plateau stop (the run's ``bootstrap`` if more, with
its seed, so that a run stops only where its final fit finds the plateau too)."""


def _plateau_reached(
    rows: list[list[float]], factor: float, bootstrap: int = PLATEAU_BOOTSTRAP, seed: int = 0
) -> bool:
    """The AR has decayed (amplitude > 0) for ``factor`` fitted decay times.

    A converged fit of a *rising* aspect ratio (a dumbbell filling into a cylinder, or
    inter-diffusion) is no plateau of fusion, however long ago its time constant. The fit's
    errors are block-bootstrap ones, as in the final fit: the covariance errors ignore that
    the AR's noise is correlated over hundreds of τ and call a decay time determined that
    the final fit then finds undetermined. A fit that only just converges does not stop
    the run either (:data:`PLATEAU_PRECISION`): another bootstrap could undo it.
    """
    data = np.asarray(rows, dtype=float)
    if len(data) < 10:
        return False
    fit = fit_aspect_ratio(data[:, 0], data[:, 1], t0=0.0, bootstrap=bootstrap, seed=seed)
    if not (fit.converged and fit.amplitude > 0 and data[-1, 0] >= factor * fit.tau):
        return False
    return bool(
        fit.tau >= PLATEAU_PRECISION * fit.tau_error
        and fit.amplitude >= PLATEAU_PRECISION * fit.amplitude_error
    )


# -- analysis of a (finished or running) fusion -----------------------------------------------
def fusion_geometry_series(
    trajectory: str | os.PathLike[str], cells_a: int, *, max_frames: int = 400
) -> dict[str, list[float]]:
    """Centre distance, neck radius, crossed fraction and gyration AR at trajectory frames.

    Cells 0 … ``cells_a`` − 1 are droplet A (:func:`place_droplets`). At most
    ``max_frames`` frames, evenly spread, are read. The file is read from a copy, so a run
    that is still appending to it is not disturbed. Lengths in R, times in τ.
    """
    from activetissue.io.trajectory import read_trajectory

    src = Path(trajectory)
    out: dict[str, list[float]] = {
        k: [] for k in ("time", "centre_distance", "neck_radius", "crossed_fraction",
                        "gyration_aspect_ratio")
    }  # fmt: skip
    if not src.is_file():
        return out
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "trajectory.gsd"
        shutil.copyfile(src, copy)
        try:
            import gsd.hoomd

            with gsd.hoomd.open(str(copy), mode="r") as f:
                n = len(f)
        except Exception:  # a frame cut off mid-write: nothing readable
            return out
        if n == 0:
            return out
        stride = max(1, int(math.ceil(n / max_frames)))
        traj = read_trajectory(copy, stride=stride)
    labels = (np.arange(traj.n_cells) >= cells_a).astype(int)
    for t, pos in zip(traj.times, traj.positions, strict=True):
        g = fusion_geometry(pos, labels)
        out["time"].append(float(t))
        for k, v in g.to_dict().items():
            out[k].append(float(v))
    return out


def young_rescaling(
    tau_f: float | None,
    tau_f_error: float | None,
    units: SimulationUnits,
    *,
    gamma_sim: float | None,
    gamma_sim_error: float | None,
    radius_sim: float,
    time_unit_error_s: float = 0.0,
) -> dict[str, Any]:
    """τ_f in experimental minutes by Young's relation dr_a/dt ∝ γ/(η V^(1/3)).

    τ_exp = τ_f · τ_unit · (R_exp/R_sim) / (γ_exp/γ_sim), with γ_sim the measured tension
    (K, converted to dyn/cm by the units), R_sim the droplets' outer radius (R, converted
    to µm) and R_exp = the paper's R_exp/R_sim (≈ 2) × its 1,000-cell droplet's radius
    (10 R of 8 µm): 160 µm. Relative errors of τ_f, γ_sim, γ_exp and τ_unit are added in
    quadrature.
    """
    from activetissue.paper import paper_values, value

    pv = paper_values()
    exp = pv["experiment"]["ectoderm"]
    g_exp = exp["surface_tension_dyn_per_cm"]
    cells = pv["simulation"]["fusion"]["cells_per_droplet"]
    r_paper_um = cells ** (1 / 3) * value(
        pv["simulation"]["best_fit"]["ectoderm"]["length_unit_um"]
    )
    r_exp_um = 2.0 * r_paper_um
    r_sim_um = radius_sim * units.length_um
    info: dict[str, Any] = {
        "formula": "tau_f * tau_unit * (R_exp/R_sim) / (gamma_exp/gamma_sim)",
        "R_exp_um": r_exp_um,
        "R_exp_note": "the paper's R_exp/R_sim ~ 2 at its 1,000-cell droplets (10 R of 8 um)",
        "R_sim_um": r_sim_um,
        "radius_ratio": r_exp_um / r_sim_um,
        "gamma_exp_dyn_per_cm": value(g_exp),
        "gamma_sim_dyn_per_cm": None
        if gamma_sim is None
        else units.tension_dyn_per_cm_of(gamma_sim),
    }
    if gamma_sim is None or not gamma_sim > 0:
        return quantity_dict(None, None, "min", note="no positive measured surface tension",
                             **info)  # fmt: skip
    ratio = value(g_exp) / units.tension_dyn_per_cm_of(gamma_sim)
    info["tension_ratio"] = ratio
    if tau_f is None:
        return quantity_dict(None, None, "min", note="no converged fit of the aspect ratio",
                             **info)  # fmt: skip
    t = units.time_min(tau_f) * info["radius_ratio"] / ratio
    rel = [
        (tau_f_error or 0.0) / tau_f,
        (gamma_sim_error or 0.0) / gamma_sim,
        float(g_exp["error"]) / float(g_exp["value"]) if isinstance(g_exp, dict) else 0.0,
        time_unit_error_s / units.time_s,
    ]
    return quantity_dict(t, t * math.sqrt(sum(r * r for r in rel)), "min", **info)


def analyze_fusion_run(
    run_dir: str | os.PathLike[str],
    *,
    gamma_sim: float | None = None,
    gamma_sim_error: float | None = None,
    units: SimulationUnits | None = None,
    time_unit_error_s: float = 0.0,
    bootstrap: int = 100,
    seed: int = 0,
) -> dict[str, Any]:
    """Analyse a fusion run, finished or still running (its checkpointed measurements).

    The aspect ratio (3D hull and 2D projection) from ``aspect_ratio.csv`` fitted with
    exp + const (and the plateau check); centre distance, neck radius, crossed fraction from
    the trajectory; fusion against inter-diffusion; τ_f rescaled by Young's relation with
    the measured ``gamma_sim`` (K). Units default to the run's preset's.
    """
    d = Path(run_dir)
    table_path = d / "aspect_ratio.csv"
    if not table_path.is_file():
        raise UserError(f"{d}: no aspect_ratio.csv (not a fusion run)")
    table = pd.read_csv(table_path)
    summary = (
        json.loads((d / "summary.json").read_text()) if (d / "summary.json").is_file() else None
    )
    meta: dict[str, Any] = {}
    if summary is None and (d / "checkpoint.npz").is_file():
        _, meta = load_checkpoint(d / "checkpoint.npz")
    run = summary or {**meta.get("run", {}), "setup": meta.get("setup", {})}
    setup = run.get("setup", {})
    params = run.get("parameters") or {}
    if units is None:
        u = (summary or {}).get("units")
        if u:
            units = SimulationUnits(u["length_um"], u["time_s"], u["force_dyn"])
        else:
            units = preset_units(ModelParameters.from_dict(params) if params else ModelParameters())
    t = table["time"].to_numpy(float)
    ar3 = table["aspect_ratio"].to_numpy(float)
    ar2 = table["aspect_ratio_2d"].to_numpy(float)
    fits = {}
    for key, y in (("3d", ar3), ("2d", ar2)):
        f = fit_aspect_ratio(t, y, t0=0.0, bootstrap=bootstrap, seed=seed)
        fits[key] = (f, plateau_check(t, y, f))
    radius_sim = 0.5 * (
        float(setup.get("outer_radius_a", math.nan)) + float(setup.get("outer_radius_b", math.nan))
    )
    geo = fusion_geometry_series(d / "trajectory.gsd", int(setup.get("cells_a", 0)) or len(t))
    res: dict[str, Any] = {
        "source": str(d),
        # a summary older than the table: the run was resumed and is running again
        "finished": summary is not None and float(summary.get("time", -1)) >= float(t[-1]),
        "time": float(t[-1]) if len(t) else 0.0,
        "duration": float((run.get("options") or {}).get("duration", math.nan))
        if summary
        else None,
        "measurements": len(t),
        "cells": [setup.get("cells_a"), setup.get("cells_b")],
        "setup": setup,
        "units": units.to_dict(),
        "aspect_ratio": {
            "initial": float(ar3[0]) if len(t) else None,
            "final": float(ar3[-1]) if len(t) else None,
            "initial_2d": float(ar2[0]) if len(t) else None,
            "final_2d": float(ar2[-1]) if len(t) else None,
        },
        "geometry": geo,
    }
    for key, (f, plat) in fits.items():
        if f.converged and f.amplitude <= 0:  # a rising AR is no fusion decay
            f = replace(
                f,
                converged=False,
                message=(
                    f"the aspect ratio rises (amplitude {f.amplitude:.3g} < 0, tau {f.tau:.3g}): "
                    "no fusion decay"
                ),
            )
            fits[key] = (f, plat)
        part = _fit_summary(f, units, 2.0, 23.0)
        part.pop("rescaled_decay_time")
        part["plateau"] = plat.to_dict()
        res["projected" if key == "2d" else "hull"] = part
    res["decay_time"] = res["hull"]["decay_time"]
    f3 = fits["3d"][0]
    ok = f3.converged
    res["rescaled_decay_time"] = young_rescaling(
        f3.tau if ok else None,
        f3.tau_error if ok else None,
        units,
        gamma_sim=gamma_sim,
        gamma_sim_error=gamma_sim_error,
        radius_sim=radius_sim,
        time_unit_error_s=time_unit_error_s,
    )
    if len(geo["time"]) >= 2 and len(t) >= 2:
        res["classification"] = classify_fusion(
            ar3, geo["centre_distance"], geo["neck_radius"], geo["crossed_fraction"]
        ).to_dict()
    res["_fits"] = {"3d": f3, "2d": fits["2d"][0]}
    return res


# -- experimental movies --------------------------------------------------------------------
def analyze_fusion_movie(
    tif_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    pixel_size: str | float,
    frame_interval: str | float,
    sigma: float = 2.0,
    polarity: str = "auto",
    first_frame: int = 0,
    bootstrap: int = 200,
    seed: int = 0,
) -> dict[str, Any]:
    """Aspect ratio of a fusing aggregate pair in a 2D TIFF movie, and its decay fit.

    Parameters
    ----------
    tif_path : path
        A TIFF stack (frames, rows, cols), grey or RGB (averaged to grey).
    out_dir : path
        Receives summary.json, aspect_ratio.csv, aspect_ratio.png and overlay.png (hull
        on the first and last frames).
    pixel_size : str or float
        Pixel size, e.g. "0.86um" (a bare number is µm).
    frame_interval : str or float
        Time between frames, e.g. "2min" (a bare number is min).
    sigma : float
        Width (pixels) of the Gaussian smoothing before the segmentation
        (:func:`activetissue.analysis.shape.segment_aggregate`).
    polarity : {"auto", "bright", "dark"}
        Whether the aggregate is brighter or darker than the background ("auto": found from
        the image).
    first_frame : int
        Frames before this one are ignored (t = 0 at this frame).
    bootstrap : int
        Block-bootstrap refits of the fit (0: covariance errors only).
    seed : int
        Seed of the bootstrap.

    Returns
    -------
    dict
        The summary written to ``summary.json``; τ_f in min.
    """
    import tifffile

    px = to_unit(pixel_size, "um", what="pixel_size")
    dt_min = to_unit(frame_interval, "min", what="frame_interval")
    if not px > 0 or not dt_min > 0:
        raise UserError("pixel_size, frame_interval: must be > 0")
    path = Path(tif_path)
    if not path.is_file():
        raise UserError(f"{path}: no such TIFF file")
    try:
        stack = np.asarray(tifffile.imread(path))
    except Exception as exc:  # tifffile raises several types for a bad file
        raise UserError(f"{path}: not a readable TIFF ({exc})") from None
    if stack.ndim == 4 and stack.shape[-1] in (3, 4):
        stack = stack[..., :3].mean(axis=-1)
    if stack.ndim == 2:
        stack = stack[None]
    if stack.ndim != 3:
        raise UserError(f"{path}: expected a stack of 2D frames, got shape {stack.shape}")
    if not 0 <= first_frame < len(stack):
        raise UserError(f"first_frame: {first_frame} out of range (movie has {len(stack)})")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows, hulls = [], []
    for k in range(first_frame, len(stack)):
        mask = segment_aggregate(stack[k], sigma=sigma, polarity=polarity)
        if mask.sum() < 3:
            raise UserError(f"{path}: frame {k}: nothing segmented (try polarity or sigma)")
        h = mask_aspect_ratio(mask, px)
        hulls.append(h)
        rows.append(
            [
                k,
                (k - first_frame) * dt_min,
                h.aspect_ratio,
                h.major,
                h.minor,
                float(mask.sum()) * px**2,
            ]
        )
    table = pd.DataFrame(
        rows, columns=["frame", "time_min", "aspect_ratio", "major_um", "minor_um", "area_um2"]
    )
    write_csv_atomic(out / "aspect_ratio.csv", table)
    fit = fit_aspect_ratio(
        table["time_min"].to_numpy(),
        table["aspect_ratio"].to_numpy(),
        t0=0.0,
        bootstrap=bootstrap,
        seed=seed,
    )
    from activetissue.plots.assays import plot_aspect_ratio, plot_image_overlay

    plot_aspect_ratio(
        table["time_min"],
        table["aspect_ratio"],
        out / "aspect_ratio.png",
        fit=fit,
        time_unit="min",
        label="2D hull (image)",
        title=path.name,
    )
    plot_image_overlay(
        [stack[first_frame], stack[-1]],
        [hulls[0], hulls[-1]],
        out / "overlay.png",
        pixel_size=px,
        titles=[f"frame {first_frame}", f"frame {len(stack) - 1}"],
    )
    ok = fit.converged
    summary = {
        "protocol": "fusion_movie",
        "source": str(path),
        "frames": len(rows),
        "options": {
            "pixel_size_um": px,
            "frame_interval_min": dt_min,
            "sigma": sigma,
            "polarity": polarity,
            "first_frame": first_frame,
            "bootstrap": bootstrap,
            "seed": seed,
        },
        "segmentation": "Gaussian smoothing, Otsu threshold, largest component, holes filled",
        "minor_axis": "twice the largest circle about the mask centroid inside the hull",
        "aspect_ratio": {"initial": rows[0][2], "final": rows[-1][2]},
        "fit": fit.to_dict(),
        "decay_time": quantity_dict(
            fit.tau if ok else None,
            fit.tau_error if ok else None,
            "min",
            note="" if ok else fit.message,
        ),
        "AR_inf": quantity_dict(
            fit.plateau if ok else None, fit.plateau_error if ok else None, "1"
        ),
        "files": {
            "aspect_ratio": "aspect_ratio.csv",
            "figure": "aspect_ratio.png",
            "overlay": "overlay.png",
        },
    }
    write_json(out / "summary.json", summary)
    return summary
