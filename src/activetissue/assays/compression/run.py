"""Parallel-plate compression: the tissue surface tensiometer (TST), simulated and measured.

Simulated protocol (the walls: docs/model.md, "Tensiometer walls")
------------------------------------------------------------------
1. The droplet is centred at the origin. Its initial z-radius r_z is half the distance
   between the top and bottom of its surface, each measured robustly as the azimuthal
   average of the highest (lowest) cell surface z_i ± R_i in the central column
   (:func:`cap_heights`), so that one protruding cell does not set the strain. Two walls
   (triangular lattices of wall particles, :class:`activetissue.model.walls.Walls`; a cell
   touches a wall when its centre comes within R_i + R_w of a wall particle) are placed
   clear of every cell, so neither touches the droplet: the top wall ``initial_gap``
   (0.5 R) above the highest cell surface, the bottom wall ``bottom_gap`` (0.05 R) below
   the lowest. The bottom gap is small on purpose: the dynamics is overdamped against a
   fixed background, so the top wall cannot carry the droplet (drag N) across a gap at
   1 R/τ — it indents its top, and the droplet reaches the bottom wall only by drifting
   at F/N. So that the bottom wall meets the droplet's bulk and not a protruding cell, the
   droplet is first turned onto its flattest bottom (``orient``; the model is isotropic).
   ``setup.bottom_clearance`` reports how far the bottom surface starts above the wall.
   With ``closing="both"`` (the default) the bottom wall starts ``initial_gap`` below the
   lowest cell surface instead, as the top one starts above the highest.
2. ``closing="top"`` (the paper's): the bottom wall stays fixed; the top wall moves down at
   ``wall_speed`` (R/τ) until the gap between the wall surfaces (the planes z_w ± R_w) is
   the initial extent less ``strain`` × r_z, i.e. the droplet is compressed in z by
   ``strain`` of its initial z-radius; the wall then stays there for ``hold_time`` (τ).
   ``closing="both"``: both walls move at ``wall_speed``/2 towards the middle of the
   droplet's surfaces until the same gap is reached. Under ``"top"`` the top wall pushes
   the whole droplet down through the fixed background, so its force is part drag until
   the droplet rests on the bottom wall; closing both walls leaves no net push, and the
   two walls' forces balance at the plateau (``force_balance`` in the summary).
   Cell–wall force (engine): k_w [(d/(R_i + R_w))⁻³ − 1] for d < R_i + R_w, the paper's
   "δ⁻³ − 1" read with δ the distance over the contact distance; ``wall_law="harmonic"``
   gives k_w (R_i + R_w − d).
3. At every step the net z-force of the cells on the top wall (>= 0, upwards) and on the
   bottom wall (<= 0) is recorded with the wall height (``force.csv``); frames with the
   wall particles (type ``wall``) go to ``trajectory.gsd``.

Measurements
------------
- F(t) after the stop is fitted with F_eq + A exp(−(t − t_stop)/τ_r)
  (:func:`activetissue.analysis.tensiometry.fit_relaxation`, block-bootstrap errors);
  ``fit_delay`` starts the fit later, past the fast transient right after the stop.
- Over the last ``geometry_window`` fraction of the hold, at every output frame: the
  azimuthally averaged profile r(z) of the cell centres (or of the cell surfaces, option),
  and the cells touching the upper wall. A circle fitted to the time-averaged profile
  between the two contact layers gives R2 (its radius, the radius of curvature at the
  equator) and R1 = r_c + R2 (the equatorial radius); R3, the radius of the contact disc,
  is √(2⟨ρ²⟩) of the centres of the cells touching the upper wall (the paper used "which
  cells are in contact with the upper plate"); the circle's radius at the contact layer
  is reported as ``R3_circle``. Errors: standard error over 5 blocks of frames.
- γ by the contact form of Laplace's law F_eq/(π R3²) = (1/R2 + 1/R1) γ (the paper's for
  simulations) and, for comparison, the modified form F_eq/(π R1²) = (1/R2 − 1/R1) γ.
  ``surface_tension_cap`` uses the contact form with R3 the disc of the squeeze's cap,
  √(d (2 R1 − d)) with d half the compression (``R3_cap``): once the stress has relaxed
  about one cell touches a plate at a time, too few to measure the disc by.
- Physical units from R, τ and the force unit (defaults 8 µm, 4 s, 3e-4 dyn).

:func:`analyze_compression_curve` applies the same relaxation fit to an experimental
tensiometer curve, with the modified Laplace law and a Hertz fit of the loading.
"""

from __future__ import annotations

import logging
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue import _checks
from activetissue.analysis.relaxation import analyze_relaxation, fit_relaxation
from activetissue.analysis.shape import CompressionGeometry, cap_heights, rest_orientation
from activetissue.analysis.tensiometry import (
    SimulationUnits,
    cap_radius,
    fit_hertz,
    force_balance,
    preset_units,
    propagate_error,
    quantity_with_physical,
    surface_tension_contact,
    surface_tension_equatorial,
)
from activetissue.assays.common import load_droplet, write_csv_atomic
from activetissue.assays.droplet import roundness
from activetissue.errors import SimulationUnstable, UserError
from activetissue.io.jsonio import write_json
from activetissue.io.trajectory import TrajectoryWriter, make_frame, read_trajectory
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.model.walls import WALL_LAWS, Walls, cell_wall_forces
from activetissue.paper import compression_values
from activetissue.simulation import Every, Progress, Simulation
from activetissue.units import quantity_dict

logger = logging.getLogger(__name__)
PAPER_COMPRESSION = compression_values()
"""The paper's simulated tensiometer (:func:`activetissue.paper.compression_values`)."""
positive_number = _checks.positive  # also importable under this name
_NOT_OPTIONS = ("droplet_path_or_tissue", "out_dir", "parameters", "dt", "seed", "progress")


# -- set-up ------------------------------------------------------------------------------
CLOSINGS = ("both", "top")
"""How the plates close: both towards the droplet's middle, or the top one only (paper)."""


def plate_setup(
    tissue: Tissue,
    *,
    strain: float,
    wall_radius: float,
    initial_gap: float,
    bottom_gap: float,
    closing: str = "top",
) -> dict[str, float]:
    """Initial wall heights and both walls' targets (lengths R); see the module notes."""
    z = tissue.positions[:, 2]
    z_top_s, z_bot_s = cap_heights(tissue.positions, tissue.radii)
    r_z = 0.5 * (z_top_s - z_bot_s)
    z_top = float((z + tissue.radii).max()) + wall_radius + initial_gap
    if closing == "both":
        # Symmetric about the middle of the surfaces; each wall starts as far from the
        # droplet as the top one does.
        z_bottom = float((z - tissue.radii).min()) - wall_radius - initial_gap
        half = (1.0 - 0.5 * strain) * r_z + wall_radius
        middle = 0.5 * (z_top_s + z_bot_s)
        target, bottom_target = middle + half, middle - half
    else:
        z_bottom = float((z - tissue.radii).min()) - wall_radius - bottom_gap
        target = z_bottom + 2.0 * wall_radius + (2.0 - strain) * r_z
        bottom_target = z_bottom
    return {
        "closing": closing,
        "initial_z_radius": r_z,
        "surface_top": z_top_s,
        "surface_bottom": z_bot_s,
        "bottom_clearance": z_bot_s - (z_bottom + wall_radius),
        "z_bottom": z_bottom,
        "z_bottom_target": bottom_target,
        "z_top_initial": z_top,
        "z_top_target": target,
        "compression": strain * r_z,
    }


def _wall_frame(sim: Simulation, walls: Walls, run_record: dict[str, Any]):
    extent = float(np.abs(sim.positions[:, :2]).max() + 2.0)
    sites = np.concatenate(
        [walls.sites(sim.bottom_wall, extent), walls.sites(sim.top_wall, extent)]
    )
    return make_frame(
        sim.positions,
        sim.radii,
        step=sim.step,
        time=sim.time,
        parameters=run_record,
        extra_positions=sites,
        extra_radii=np.full(len(sites), walls.radius),
        extra_type="wall",
    )


# -- the simulated compression ---------------------------------------------------------------
def run_compression(
    droplet_path_or_tissue: str | os.PathLike[str] | Tissue,
    out_dir: str | os.PathLike[str],
    *,
    parameters: ModelParameters | None = None,
    dt: float = 0.01,
    seed: int = 1,
    wall_speed: float = 1.0,
    closing: str = "both",
    strain: float = 0.10,
    hold_time: float = 500.0,
    wall_radius: float = 0.5,
    wall_stiffness: float = 1.0,
    wall_law: str = "inverse_cube",
    wall_spacing: float | None = None,
    initial_gap: float = 0.5,
    bottom_gap: float = 0.05,
    orient: bool = True,
    record_every: int = 1,
    output_every: float = 5.0,
    geometry_window: float = 0.5,
    fit_delay: float = 0.0,
    profile_mode: str = "centres",
    profile_bin: float = 1.0,
    profile_margin: float = 0.5,
    sectors: int = 8,
    bootstrap: int = 200,
    length_unit_um: float | None = None,
    time_unit_s: float | None = None,
    force_unit_dyn: float | None = None,
    progress: Progress | None = None,
    quiet: bool = False,
) -> dict[str, Any]:
    """Simulate a tensiometer compression and measure τ_r, F_eq, R1–R3 and γ.

    Parameters
    ----------
    droplet_path_or_tissue : path or Tissue
        The droplet (GSD file from ``prepare_droplet``; its last frame) or a Tissue.
    out_dir : path
        Created if needed; receives summary.json, force.csv, trajectory.gsd, force.png.
    parameters : ModelParameters, optional
        Model parameters (default: the paper's ectoderm best fit).
    dt : float
        Time step (τ).
    seed : int
        Random seed of the run.
    wall_speed : float
        Speed (R/τ) at which the gap between the walls closes: of the top wall alone, or
        half of it for each wall when both close.
    closing : {"both", "top"}
        ``"both"`` (default): both walls close towards the middle of the droplet at
        ``wall_speed``/2 each, so no net force pushes the droplet through the fixed
        background and at the plateau the two walls' forces balance. ``"top"``: the
        paper's protocol, the bottom wall fixed just below the droplet and the top wall
        moving at ``wall_speed``; the droplet is then pushed down at F/N against the
        background until it rests on the bottom wall.
    strain : float
        Compression as a fraction of the initial z-radius (0 < strain < 1).
    hold_time : float
        Time the wall is held after it stops (τ).
    wall_radius : float
        Radius R_w of the wall particles (R).
    wall_stiffness : float
        Stiffness k_w of the wall–cell contact (K·R).
    wall_law : {"inverse_cube", "harmonic"}
        Force law of the wall–cell contact.
    wall_spacing : float, optional
        Lattice spacing of the wall particles (R); default: area fraction 1.
    initial_gap : float
        Clearance (R) between the top wall and the highest cell at the start.
    bottom_gap : float
        Clearance (R) between the bottom wall and the lowest cell at the start (kept small,
        see the module notes).
    orient : bool
        Turn the droplet onto its flattest bottom first (:func:`rest_orientation`).
    record_every : int
        Steps between rows of force.csv (1: every step).
    output_every : float
        Interval (τ) between trajectory frames and geometry samples.
    geometry_window : float
        Fraction of the hold, at its end, over which R1–R3 are averaged.
    fit_delay : float
        Start the relaxation fit this long (τ) after the stop (default 0, the paper's). A
        few τ leave out the fast microscopic transient that follows a fast compression,
        which otherwise dominates a single-exponential fit.
    profile_mode : {"centres", "envelope"}
        Profile of the cell centres (paper) or of the cell surfaces.
    profile_bin : float
        z-bin width of the profile (R).
    profile_margin : float
        Margin (R) of the profile left out next to each contact layer.
    sectors : int
        Azimuthal sectors of the profile.
    bootstrap : int
        Block-bootstrap refits for the relaxation fit's errors.
    length_unit_um : float, optional
        R in µm; default: that of the parameters' preset (:mod:`activetissue.presets`), or
        of the default preset for a custom set.
    time_unit_s : float, optional
        τ in s; default as for ``length_unit_um``.
    force_unit_dyn : float, optional
        K·R in dyn; default as for ``length_unit_um``.
    progress : callable(t, t_total, status) or None
        Called after every output frame; ``status`` has ``force`` (mean over the last
        interval, K·R) and ``wall_z`` (R).
    quiet : bool
        Do not print notes (fit problems) to stderr.

    Returns
    -------
    dict
        The summary written to ``summary.json``.
    """
    arguments = dict(locals())  # first: only the call's arguments
    params = parameters if parameters is not None else ModelParameters()
    _checks.positive("wall_speed", wall_speed)
    _checks.positive("hold_time", hold_time)
    _checks.positive("output_every", output_every)
    _checks.positive("fit_delay", fit_delay, allow_zero=True)
    _checks.positive("initial_gap", initial_gap, allow_zero=True)
    _checks.positive("bottom_gap", bottom_gap, allow_zero=True)
    _checks.positive("profile_bin", profile_bin)
    _checks.positive("profile_margin", profile_margin, allow_zero=True)
    if not 0.0 < _checks.positive("strain", strain) < 1.0:
        raise UserError(f"strain: {strain} must be between 0 and 1")
    if not 0.0 < _checks.positive("geometry_window", geometry_window) <= 1.0:
        raise UserError(f"geometry_window: {geometry_window} must be in (0, 1]")
    if output_every > geometry_window * hold_time:
        raise UserError(
            f"output_every: {output_every} leaves no frame in the last {geometry_window:g} of "
            f"the hold to measure R1-R3 (must be <= {geometry_window * hold_time:g})"
        )
    if isinstance(record_every, bool) or not isinstance(record_every, int) or record_every < 1:
        raise UserError(f"record_every: expected an integer >= 1, got {record_every!r}")
    if wall_law not in WALL_LAWS:
        raise UserError(f"wall_law: {wall_law!r} is not one of {', '.join(WALL_LAWS)}")
    if closing not in CLOSINGS:
        raise UserError(f"closing: {closing!r} is not one of {', '.join(CLOSINGS)}")
    units = preset_units(params, length_unit_um, time_unit_s, force_unit_dyn)
    tissue, source = load_droplet(droplet_path_or_tissue)  # before the folder: a bad path
    out = Path(out_dir)  # leaves no empty folder behind
    out.mkdir(parents=True, exist_ok=True)
    centred = tissue.positions - tissue.positions.mean(axis=0)
    rotation = rest_orientation(tissue.positions, tissue.radii) if orient else np.eye(3)
    tissue = Tissue(centred @ rotation.T, tissue.radii)
    setup = plate_setup(
        tissue,
        strain=strain,
        wall_radius=wall_radius,
        initial_gap=initial_gap,
        bottom_gap=bottom_gap,
        closing=closing,
    )
    walls = Walls(
        setup["z_bottom"],
        setup["z_top_initial"],
        radius=wall_radius,
        spacing=wall_spacing,
        stiffness=wall_stiffness,
        law=wall_law,
    )
    speed = wall_speed if closing == "top" else 0.5 * wall_speed
    sim = Simulation(
        tissue,
        params,
        dt=dt,
        seed=seed,
        walls=walls,
        wall_speed=speed,
        wall_target=setup["z_top_target"],
    )
    travel = setup["z_top_initial"] - setup["z_top_target"]
    travel_bottom = setup["z_bottom_target"] - setup["z_bottom"]
    n_bottom = int(math.ceil(travel_bottom / (speed * dt) - 1e-9)) if travel_bottom > 0 else 0
    n_approach = max(int(math.ceil(travel / (speed * dt) - 1e-9)), n_bottom)
    n_hold = int(round(hold_time / dt))
    n_total = n_approach + n_hold + 1
    # Every keyword option, as given (the droplet, paths and callbacks excluded).
    options = {k: v for k, v in arguments.items() if k not in _NOT_OPTIONS}
    options["wall_spacing"] = walls.lattice_spacing
    run_record = {
        "protocol": "compression",
        "seed": int(seed),
        "dt": float(dt),
        "parameters": params.to_dict(),
        **params.describe(),
        "options": options,
    }

    log = np.zeros((n_total, 3))
    bottom_z = np.full(n_total, setup["z_bottom_target"])
    bottom_z[:n_bottom] = np.minimum(
        setup["z_bottom"] + speed * dt * np.arange(n_bottom), setup["z_bottom_target"]
    )
    chunk = max(1, int(round(output_every / dt)))
    geometry_from = n_approach + int(round((1.0 - geometry_window) * n_hold))
    z_edges = np.arange(setup["z_bottom_target"], setup["z_top_target"] + profile_bin, profile_bin)
    sampler = CompressionGeometry(z_edges, mode=profile_mode, sectors=sectors)
    status = "complete"
    failure: SimulationUnstable | None = None
    done = 0

    def keep_log(values: np.ndarray | None, first: int) -> None:
        nonlocal done
        if values is not None:
            log[first : first + len(values)] = values
            done = first + len(values)

    with TrajectoryWriter(out / "trajectory.gsd", mode="w") as traj:

        def write_frame(s: Simulation) -> None:
            traj.append(_wall_frame(s, walls, run_record))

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
            status = f"unstable: {exc}"
    time = np.arange(done) * dt
    columns = ["time", "top_wall_z", "force_top", "force_bottom", "bottom_wall_z"]
    table = np.column_stack([time, log[:done], bottom_z[:done]])[::record_every]
    write_csv_atomic(out / "force.csv", pd.DataFrame(table, columns=columns))
    reached = np.nonzero(
        (log[:done, 0] <= setup["z_top_target"] + 1e-12)
        & (bottom_z[:done] >= setup["z_bottom_target"] - 1e-12)
    )[0]
    i_stop = int(reached[0]) if len(reached) else None
    t_stop = None if i_stop is None else float(time[i_stop])

    summary: dict[str, Any] = {
        "protocol": "compression",
        "status": status,
        "seed": int(seed),
        "dt": float(dt),
        "parameters": params.to_dict(),
        **params.describe(),
        "options": options,
        "droplet": {
            "source": source,
            "cells": tissue.n_cells,
            "roundness": roundness(tissue.positions),
        },
        "units": units.to_dict(),
        "setup": {**setup, "stop_time": t_stop, "steps": done, "rotation": rotation.tolist()},
        "paper": PAPER_COMPRESSION,
        "files": {"force": "force.csv", "trajectory": "trajectory.gsd", "figure": "force.png"},
    }
    if not summary["droplet"]["roundness"]["round"] and not quiet:
        r = summary["droplet"]["roundness"]
        logger.warning(
            "compression: the droplet is not round (hull asphericity %.3g, %.2g x a ball's)",
            r["asphericity"],
            r["ratio"],
        )
    fit = None
    if i_stop is not None and status == "complete":
        plateau_start = t_stop + (1.0 - geometry_window) * hold_time
        balance = force_balance(time[:done], log[:done, 1], log[:done, 2], plateau_start)
        summary["force_balance"] = balance
        geo = sampler.result(profile_margin)
        summary["plates"] = {
            "cells_touching_top": geo.get("contacts_top_mean"),
            "cells_touching_bottom": geo.get("contacts_bottom_mean"),
            "R3_top": geo.get("R3"),
            "R3_bottom": geo.get("R3_bottom"),
            "R3_paper": PAPER_COMPRESSION["R3"],
            "unit": "R",
        }
        if balance["balanced"] is False and not quiet:
            d = balance["difference"]
            logger.warning(
                "compression: the plates' forces do not balance on the plateau: top %.3g, "
                "bottom %.3g K·R (difference %.3g ± %.2g)",
                balance["top"]["value"],
                balance["bottom"]["value"],
                d["value"],
                d["error"],
            )
        res = compression_measurements(
            time[:done],
            log[:done, 1],
            log[:done, 0],
            t_stop,
            geo,
            units,
            setup=setup,
            fit_delay=fit_delay,
            bootstrap=bootstrap,
            seed=seed,
        )
        fit = res.pop("_fit")
        summary.update(res)
        if not fit.converged and not quiet:
            logger.warning("compression fit not converged: %s", fit.message)
    from activetissue.plots.assays import plot_force_curve

    plot_force_curve(
        time,
        log[:done, 1],
        out / "force.png",
        fit=fit,
        stop_time=t_stop,
        wall_z=log[:done, 0],
        title=f"compression of {tissue.n_cells} cells, strain {strain:g}, seed {seed}",
    )
    write_json(out / "summary.json", summary)
    if failure is not None:  # the outputs so far are written; the caller learns why
        raise failure
    return summary


def r1_r2_fitted(geo: dict[str, Any]) -> tuple[bool, str]:
    """Whether the profile circle determines R1 and R2, and if not why (with the numbers).

    Fitted: a circle through >= 4 profile bins, 0 < R2 <= 3 R1 (a flatter side profile has
    no curvature to measure) and R2's block error below half of R2.
    """
    r1, r2 = geo.get("R1", math.nan), geo.get("R2", math.nan)
    err = (geo.get("errors") or {}).get("R2")
    points = geo.get("circle_points", 0) or 0
    if not (math.isfinite(r1) and math.isfinite(r2)):
        return False, (
            "no circle: fewer than 3 profile bins between the contact layers "
            f"(z {geo.get('z_contact_bottom', math.nan):.3g} to "
            f"{geo.get('z_contact_top', math.nan):.3g} R)"
        )
    if points < 4:
        return False, f"the circle rests on only {points} profile bins"
    if not 0 < r2 <= 3 * r1:
        return False, (
            f"the side profile is nearly flat: R2 = {r2:.3g} R against R1 = {r1:.3g} R "
            "(R2 > 3 R1), no curvature at the equator to measure"
        )
    if err is not None and math.isfinite(err) and err > 0.5 * r2:
        return False, f"R2 = {r2:.3g} ± {err:.2g} R is not determined (error > R2/2)"
    return True, ""


def hertz_from_loading(
    time: np.ndarray,
    force: np.ndarray,
    wall_z: np.ndarray,
    t_stop: float,
    radius: float,
    units: SimulationUnits,
    *,
    poisson_ratio: float = 0.5,
    max_points: int = 2000,
) -> dict[str, Any]:
    """Young's modulus from the loading (plate travel to the stop) by Hertz, K/R and Pa.

    d is the top plate's travel from its start; the contact point d0 is fitted
    (:func:`activetissue.analysis.tensiometry.fit_hertz`, two plates, ν = 0.5, R the
    droplet's initial z-radius). The loading is viscous as well as elastic (the plate moves
    at ``wall_speed`` through an overdamped tissue), so this is an upper bound of the
    elastic modulus. Pa: E (K/R) × force unit / (length unit)², since 1 dyn/cm² = 0.1 Pa.
    """
    t = np.asarray(time, float)
    f = np.asarray(force, float)
    z = np.asarray(wall_z, float)
    load = (t <= t_stop) & np.isfinite(f)
    touched = np.nonzero(load & (f > 0))[0]
    to_pa = units.force_dyn / (units.length_um * 1e-4) ** 2 * 0.1
    convention = "F = (4/3) E/(1 - nu^2) sqrt(R) (d/2)^(3/2), nu = 0.5, d0 fitted"
    if len(touched) < 4:
        return quantity_with_physical(
            None,
            None,
            "K/R",
            to_pa,
            "Pa",
            convention=convention,
            note=f"only {len(touched)} loading samples in contact",
        )
    i0 = max(int(touched[0]) - 20, 0)
    idx = np.arange(i0, int(np.nonzero(load)[0][-1]) + 1)
    if len(idx) > max_points:
        idx = idx[np.linspace(0, len(idx) - 1, max_points).astype(int)]
    travel = z[0] - z[idx]
    hz = fit_hertz(travel, f[idx], radius, poisson_ratio=poisson_ratio, geometry="two_plates")
    ok = hz.converged
    return quantity_with_physical(
        hz.young_modulus if ok else None,
        hz.young_modulus_error if ok else None,
        "K/R",
        to_pa,
        "Pa",
        convention=convention,
        points=hz.n_points,
        contact_offset=hz.contact_offset if ok else None,
        note="" if ok else hz.message,
    )


def compression_measurements(
    time: np.ndarray,
    force: np.ndarray,
    wall_z: np.ndarray,
    t_stop: float,
    geo: dict[str, Any],
    units: SimulationUnits,
    *,
    setup: dict[str, Any] | None = None,
    fit_delay: float = 0.0,
    bootstrap: int = 200,
    seed: int = 0,
    aic_threshold: float = 10.0,
) -> dict[str, Any]:
    """Every measurement of one compression from its force curve and plateau geometry.

    τ_r of the single exponential + constant (the paper's); the two-exponential fit and
    the AIC comparison (:mod:`activetissue.analysis.relaxation`); F_eq of the preferred
    model; the plateau check; R1, R2, R3 and γ by both Laplace forms (and, when R1, R2 are
    not fitted, the contact form with R1 = R2 = the largest radius of the profile); the
    Hertz modulus of the loading. Returns summary fields (the single fit under ``_fit``).
    """
    t = np.asarray(time, float)
    f = np.asarray(force, float)
    ana = analyze_relaxation(t, f, t0=t_stop + fit_delay, bootstrap=bootstrap, seed=seed,
                             threshold=aic_threshold)  # fmt: skip
    fit, double = ana.single, ana.double
    best = ana.preferred
    res = _measurements(fit, best, geo, units)
    res["_fit"] = fit
    res["relaxation"] = ana.to_dict()
    res["preferred_model"] = ana.comparison.preferred
    res["plateau"] = ana.plateau.to_dict()
    tmin = units.time_s / 60
    for key, tau, err in (
        ("relaxation_time_fast", double.tau_fast, double.errors[2]),
        ("relaxation_time_slow", double.tau_slow, double.errors[4]),
    ):
        ok = double.converged
        res[key] = quantity_with_physical(
            tau if ok else None, err if ok else None, "tau", tmin, "min",
            note="" if ok else double.message,
        )  # fmt: skip
    res["F_eq_single"] = quantity_with_physical(
        fit.plateau if fit.converged else None,
        fit.plateau_error if fit.converged else None,
        "K*R",
        units.force_dyn,
        "dyn",
    )
    radius = (setup or {}).get("initial_z_radius")
    if radius:
        res["young_modulus"] = hertz_from_loading(t, f, wall_z, t_stop, radius, units)
    if (setup or {}).get("compression"):
        res.update(_cap_form(res, 0.5 * float(setup["compression"]), units))
    return res


def _cap_form(res: dict[str, Any], depth: float, units: SimulationUnits) -> dict[str, Any]:
    """The contact form with R3 from the squeeze's geometry instead of the touching cells.

    Once the stress has relaxed about one cell touches each plate at a time, and √(2⟨ρ²⟩)
    of so few cells is a noisy, high estimate of the contact disc; the disc of a sphere of
    radius R1 flattened by ``depth`` (half the compression, R) on each side is
    √(depth (2 R1 − depth)) (docs/reproduction.md, section 6).
    """
    F, R1, R2 = res["F_eq"], res["R1"], res["R2"]
    r3 = gamma = gamma_err = None
    note = ""
    if F["value"] is None:
        note = "not computed: no converged relaxation fit"
    elif not R1.get("fitted"):
        note = f"not computed: R1, R2 not fitted ({R1.get('note', '')})"
    else:
        r3 = cap_radius(R1["value"], depth)
        args = {"F_eq": F["value"], "R1": R1["value"], "R2": R2["value"]}

        def law(F_eq: float, R1: float, R2: float) -> float:
            return surface_tension_contact(F_eq, R1, R2, cap_radius(R1, depth))

        gamma = law(**args)
        gamma_err = propagate_error(
            law, args, {"F_eq": F["error"], "R1": R1["error"], "R2": R2["error"]}
        )
    return {
        "R3_cap": quantity_with_physical(r3, None, "R", units.length_um, "um", depth=depth),
        "surface_tension_cap": quantity_with_physical(
            gamma, gamma_err, "K", units.tension_dyn_per_cm, "dyn/cm",
            law="F_eq/(pi R3^2) = (1/R2 + 1/R1) gamma, R3 = sqrt(d (2 R1 - d)), d = half the "
            "compression", note=note,
        ),
    }  # fmt: skip


def _measurements(fit, best, geo: dict[str, Any], units: SimulationUnits) -> dict[str, Any]:
    """Summary fields from the relaxation fit and the plateau geometry.

    ``fit`` is the single exponential (τ_r), ``best`` the preferred model (F_eq, γ).
    """
    ok = fit.converged
    tau = fit.tau if ok else None
    tau_err = fit.tau_error if ok else None
    okb = best is not None and best.converged
    F = best.plateau if okb else None
    F_err = best.plateau_error if okb else None
    e = geo["errors"]
    L = units.length_um
    fitted, why = r1_r2_fitted(geo)
    res: dict[str, Any] = {
        "fit": fit.to_dict(),
        "relaxation_time": quantity_with_physical(
            tau, tau_err, "tau", units.time_s / 60, "min", note="" if ok else fit.message
        ),
        "F_eq": quantity_with_physical(F, F_err, "K*R", units.force_dyn, "dyn"),
        "R1": quantity_with_physical(geo["R1"], e["R1"], "R", L, "um", fitted=fitted, note=why),
        "R2": quantity_with_physical(geo["R2"], e["R2"], "R", L, "um", fitted=fitted, note=why),
        "R3": quantity_with_physical(
            geo["R3"],
            e["R3"],
            "R",
            L,
            "um",
            note=(
                ""
                if geo["contacts_top_mean"] >= 3
                else f"only {geo['contacts_top_mean']:.2g} cells touch the upper plate on average; "
                "R3 (mean over frames with contacts) is poorly determined"
            ),
        ),
        "R3_circle": quantity_with_physical(geo.get("R3_circle"), None, "R", L, "um"),
        "geometry": {k: v for k, v in geo.items() if k != "errors"},
    }
    if ok:
        res["relaxation_time"]["covariance_error"] = fit.covariance_errors[2]
    R_max = geo.get("profile_max", math.nan)
    values = {"F_eq": F if okb else math.nan, "R1": geo["R1"], "R2": geo["R2"], "R3": geo["R3"]}
    errors = {"F_eq": F_err, "R1": e["R1"], "R2": e["R2"], "R3": e["R3"]}
    laws = (
        ("surface_tension", surface_tension_contact, "F_eq R1 R2 R3",
         "F_eq/(pi R3^2) = (1/R2 + 1/R1) gamma", values),
        ("surface_tension_equatorial", surface_tension_equatorial, "F_eq R1 R2",
         "F_eq/(pi R1^2) = (1/R2 - 1/R1) gamma", values),
        ("surface_tension_R3", surface_tension_contact, "F_eq R1 R2 R3",
         "F_eq/(pi R3^2) = (2/R_max) gamma, R1 = R2 = R_max the largest profile radius",
         {**values, "R1": R_max, "R2": R_max}),
    )  # fmt: skip
    for key, law, names, text, vals in laws:
        args = {k: vals[k] for k in names.split()}
        gamma = gamma_err = None
        note = "" if okb else "not computed: no converged relaxation fit"
        if key != "surface_tension_R3" and okb and not fitted:
            note = f"not computed: R1, R2 not fitted ({why})"
        elif okb and not all(math.isfinite(v) for v in args.values()):
            note = "not computed: geometry undetermined"
        elif okb:
            try:
                gamma = law(**args)
                errs = errors if key != "surface_tension_R3" else {**errors, "R1": 0, "R2": 0}
                gamma_err = propagate_error(law, args, errs)
            except UserError as exc:  # the equatorial form needs R2 < R1
                note = str(exc)
        res[key] = quantity_with_physical(
            gamma, gamma_err, "K", units.tension_dyn_per_cm, "dyn/cm", law=text, note=note
        )
    return res


# -- analysis of a finished run ------------------------------------------------------------
def compression_geometry_from_trajectory(
    run_dir: str | os.PathLike[str],
    summary: dict[str, Any],
    force_table: pd.DataFrame,
) -> dict[str, Any]:
    """R1, R2, R3 of a finished run from its trajectory's frames in the geometry window.

    The walls are rebuilt from the summary's set-up and options; the top wall's height at
    each frame is read from the force table.
    """
    opts, setup = summary["options"], summary["setup"]
    hold = float(opts["hold_time"])
    t_stop = float(setup["stop_time"])
    t_from = t_stop + (1.0 - float(opts.get("geometry_window", 0.5))) * hold
    traj = read_trajectory(Path(run_dir) / "trajectory.gsd")
    z_bottom = float(setup.get("z_bottom_target", setup["z_bottom"]))  # the hold's
    walls = Walls(
        z_bottom,
        setup["z_top_initial"],
        radius=float(opts.get("wall_radius", 0.5)),
        spacing=opts.get("wall_spacing"),
        stiffness=float(opts.get("wall_stiffness", 1.0)),
        law=str(opts.get("wall_law", "inverse_cube")),
    )
    bin_w = float(opts.get("profile_bin", 1.0))
    z_edges = np.arange(z_bottom, setup["z_top_target"] + bin_w, bin_w)
    sampler = CompressionGeometry(
        z_edges, mode=str(opts.get("profile_mode", "centres")), sectors=int(opts.get("sectors", 8))
    )
    tt = force_table["time"].to_numpy(float)
    zz = force_table["top_wall_z"].to_numpy(float)
    for k in np.nonzero(traj.times >= t_from - 1e-9)[0]:
        pos = traj.positions[k]
        z_top = float(np.interp(traj.times[k], tt, zz))
        top = np.any(cell_wall_forces(pos, traj.radii, walls, z_top) != 0, axis=1)
        bot = np.any(cell_wall_forces(pos, traj.radii, walls, walls.z_bottom) != 0, axis=1)
        sampler.sample(pos, traj.radii, top, bot)
    return sampler.result(float(opts.get("profile_margin", 0.5)))


def analyze_compression_run(
    run_dir: str | os.PathLike[str],
    *,
    units: SimulationUnits | None = None,
    fit_delay: float | None = None,
    bootstrap: int = 100,
    geometry: bool = True,
) -> dict[str, Any]:
    """Re-analyse a finished compression (``force.csv``, ``trajectory.gsd``, ``summary.json``).

    Returns the measurements of :func:`compression_measurements` beside the run's record
    (seed, cells, parameters, hold, stop time); ``units`` defaults to the run's own.
    """
    d = Path(run_dir)
    summary_path = d / "summary.json"
    if not summary_path.is_file():
        raise UserError(f"{d}: no summary.json (not a finished compression run)")
    import json

    summary = json.loads(summary_path.read_text())
    table = pd.read_csv(d / "force.csv")
    if units is None:
        u = summary.get("units", {})
        units = SimulationUnits(u["length_um"], u["time_s"], u["force_dyn"])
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
    delay = float(summary["options"].get("fit_delay", 0.0)) if fit_delay is None else fit_delay
    res = compression_measurements(
        table["time"].to_numpy(float),
        table["force_top"].to_numpy(float),
        table["top_wall_z"].to_numpy(float),
        float(t_stop),
        geo,
        units,
        setup=summary["setup"],
        fit_delay=delay,
        bootstrap=bootstrap,
        seed=int(summary.get("seed", 0)),
    )
    fit = res.pop("_fit")
    window = float(summary["options"].get("geometry_window", 0.5))
    plateau_start = float(t_stop) + (1.0 - window) * float(summary["options"]["hold_time"])
    balance = force_balance(
        table["time"].to_numpy(float),
        table["force_top"].to_numpy(float),
        table["force_bottom"].to_numpy(float),
        plateau_start,
    )
    return {
        "source": str(d),
        "closing": summary["options"].get("closing", "top"),  # older runs: the paper's
        "force_balance": balance,
        "seed": summary.get("seed"),
        "cells": summary.get("droplet", {}).get("cells"),
        "parameters": summary.get("parameters"),
        "hold_time": summary["options"].get("hold_time"),
        "strain": summary["options"].get("strain"),
        "stop_time": t_stop,
        "duration": float(table["time"].iloc[-1]),
        "units": units.to_dict(),
        "status": summary.get("status"),
        **res,
        "_fit": fit,
    }


SEED_KEYS = (
    "relaxation_time",
    "relaxation_time_fast",
    "relaxation_time_slow",
    "F_eq",
    "F_eq_single",
    "R1",
    "R2",
    "R3",
    "surface_tension",
    "surface_tension_equatorial",
    "surface_tension_R3",
    "surface_tension_cap",
    "young_modulus",
)


def combine_seeds(runs: list[dict[str, Any]], keys: tuple[str, ...] = SEED_KEYS) -> dict[str, Any]:
    """Mean ± standard deviation over runs (seeds) of each measurement, sim and physical.

    A run whose value is missing does not count; ``n`` says how many did. The standard
    deviation (the spread of single runs) is the error; ``sem`` is that over √n.
    """
    out: dict[str, Any] = {"runs": len(runs)}
    for key in keys:
        vals, phys, unit, punit, notes = [], [], None, None, []
        for r in runs:
            q = r.get(key) or {}
            unit = q.get("unit", unit)
            if q.get("value") is None:
                if q.get("note"):
                    notes.append(q["note"])
                continue
            vals.append(float(q["value"]))
            p = q.get("physical") or {}
            punit = p.get("unit", punit)
            if p.get("value") is not None:
                phys.append(float(p["value"]))
        entry: dict[str, Any] = {"n": len(vals), "values": vals, "unit": unit}

        def stats(v: list[float]) -> tuple[float | None, float | None, float | None]:
            if not v:
                return None, None, None
            sd = float(np.std(v, ddof=1)) if len(v) > 1 else None
            return float(np.mean(v)), sd, None if sd is None else sd / math.sqrt(len(v))

        entry["value"], entry["error"], entry["sem"] = stats(vals)
        if punit is not None:
            pv, pe, ps = stats(phys)
            entry["physical"] = {"value": pv, "error": pe, "sem": ps, "unit": punit}
        if notes:
            entry["notes"] = sorted(set(notes))
        out[key] = entry
    out["plateau_reached"] = sum(bool((r.get("plateau") or {}).get("reached")) for r in runs)
    out["preferred_model"] = [r.get("preferred_model") for r in runs]
    out["r1_r2_fitted"] = sum(bool((r.get("R1") or {}).get("fitted")) for r in runs)
    return out


# -- experimental tensiometer curves ----------------------------------------------------------
def _pick_column(
    table: pd.DataFrame,
    given: str | None,
    names: tuple[str, ...],
    what: str,
    path: Path,
    fallback: int | None,
) -> str | None:
    if given is not None:
        if given not in table.columns:
            raise UserError(f"{path}: no column {given!r} ({what}_column)")
        return given
    lower = {str(c).strip().lower(): c for c in table.columns}
    for n in names:
        for key, col in lower.items():
            if (
                key == n
                or key.startswith(n + " ")
                or key.startswith(n + "_")
                or key.startswith(n + "(")
            ):
                return col
    if fallback is not None and table.shape[1] > fallback:
        return table.columns[fallback]
    return None


def _length_um(value: str | float, default_unit: str, what: str) -> float:
    from activetissue.units import convert, parse_quantity

    q = parse_quantity(value, default_unit, kind="length", what=what)
    v = convert(q.value, q.unit, "um")
    if not v > 0:
        raise UserError(f"{what}: {value!r} must be > 0")
    return v


def analyze_compression_curve(
    csv_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    R1: str | float | None = None,
    R2: str | float | None = None,
    length_unit: str = "um",
    time_unit: str = "s",
    force_unit: str = "dyn",
    time_column: str | None = None,
    force_column: str | None = None,
    displacement_column: str | None = None,
    plate_speed: float | None = None,
    stop_time: float | None = None,
    fit_delay: float = 0.0,
    aggregate_radius: str | float | None = None,
    poisson_ratio: float = 0.5,
    hertz_geometry: str = "two_plates",
    bootstrap: int = 200,
    seed: int = 0,
) -> dict[str, Any]:
    """Analyse an experimental tensiometer curve: relaxation, γ (modified law), Hertz E.

    Parameters
    ----------
    csv_path : path
        CSV with a time column and a force column (found by name — ``time``/``t`` and
        ``force``/``f`` — or the first two columns), optionally a plate displacement.
    out_dir : path
        Receives summary.json and force.png.
    R1 : str or float, optional
        Equatorial radius (e.g. "180um"; a bare number in ``length_unit``).
    R2 : str or float, optional
        Radius of curvature at the equator (likewise); with both R1 and R2,
        γ = F_eq / (π R1² (1/R2 − 1/R1)).
    length_unit : str
        Unit of bare lengths and of the displacement column.
    time_unit : str
        Unit of the time column.
    force_unit : str
        Unit of the force column: dyn, N, mN, uN, nN or mg of balance reading.
    time_column : str, optional
        Name of the time column when not found automatically.
    force_column : str, optional
        Name of the force column when not found automatically.
    displacement_column : str, optional
        Name of the plate-displacement column when not found automatically.
    plate_speed : float, optional
        Plate speed (``length_unit`` per ``time_unit``) to build the displacement from the
        start of the record when there is no displacement column.
    stop_time : float, optional
        When the plate stopped (``time_unit``); default the time of the force peak.
    fit_delay : float
        Start the relaxation fit this long (``time_unit``) after the stop.
    aggregate_radius : str or float, optional
        Undeformed radius for the Hertz fit (default R1).
    poisson_ratio : float
        Poisson ratio ν of the Hertz fit: F = (4/3) E* √R δ³ᐟ², E = E* (1 − ν²).
    hertz_geometry : {"two_plates", "sphere_on_plate"}
        δ = d/2 between two plates, δ = d for a sphere on a plate (d the plate travel).
    bootstrap : int
        Block-bootstrap refits of the relaxation fit (0: covariance errors only).
    seed : int
        Seed of the bootstrap.

    Returns
    -------
    dict
        The summary written to ``summary.json``.
    """
    arguments = dict(locals())  # first: only the call's arguments
    from dataclasses import replace

    from activetissue.analysis.tensiometry import fit_hertz, force_to_dyn
    from activetissue.plots.assays import plot_force_curve
    from activetissue.units import conversion_factor

    path = Path(csv_path)
    if not path.is_file():
        raise UserError(f"{path}: no such CSV file")
    try:
        table = pd.read_csv(path, sep=None, engine="python")
    except Exception as exc:  # pandas raises several types for a bad file
        raise UserError(f"{path}: not a readable CSV ({exc})") from None
    tcol = _pick_column(table, time_column, ("time", "t"), "time", path, 0)
    fcol = _pick_column(table, force_column, ("force", "f"), "force", path, 1)
    dcol = _pick_column(
        table, displacement_column, ("displacement", "d"), "displacement", path, None
    )
    try:
        t = pd.to_numeric(table[tcol]).to_numpy(float)
        raw_force = pd.to_numeric(table[fcol]).to_numpy(float)
    except (ValueError, TypeError):
        raise UserError(f"{path}: columns {tcol!r}, {fcol!r} must be numeric") from None
    force = force_to_dyn(raw_force, force_unit)
    if len(t) < 10:
        raise UserError(f"{path}: only {len(t)} rows (need >= 10)")
    sec = conversion_factor(time_unit, "s")
    t_s = t * sec
    inverted = bool(force[np.nanargmax(np.abs(force))] < 0)  # balances read compression < 0
    if inverted:
        force = -force
    i_stop = (
        int(np.nanargmax(force))
        if stop_time is None
        else int(np.searchsorted(t_s, stop_time * sec))
    )
    if not 0 <= i_stop < len(t) - 6:
        raise UserError(f"stop_time: {stop_time} leaves too few points after it")
    t0 = float(t_s[i_stop]) + _checks.positive("fit_delay", fit_delay, allow_zero=True) * sec
    fit = fit_relaxation(t_s, force, t0=t0, bootstrap=bootstrap, seed=seed)
    ok = fit.converged
    summary: dict[str, Any] = {
        "protocol": "compression_curve",
        "source": str(path),
        "columns": {"time": str(tcol), "force": str(fcol), "displacement": dcol},
        "force_inverted": inverted,
        "stop_time_s": float(t_s[i_stop]),
        "fit": fit.to_dict(),
        "relaxation_time": quantity_dict(
            fit.tau if ok else None,
            fit.tau_error if ok else None,
            "s",
            minutes=fit.tau / 60 if ok else None,
            note="" if ok else fit.message,
        ),
        "F_eq": quantity_dict(
            fit.plateau if ok else None, fit.plateau_error if ok else None, "dyn"
        ),
        "options": {k: v for k, v in arguments.items() if k not in ("csv_path", "out_dir")},
    }
    r1 = None if R1 is None else _length_um(R1, length_unit, "R1")
    r2 = None if R2 is None else _length_um(R2, length_unit, "R2")
    gamma = {
        "value": None,
        "error": None,
        "unit": "dyn/cm",
        "law": "F_eq/(pi R1^2) = (1/R2 - 1/R1) gamma",
        "R1_um": r1,
        "R2_um": r2,
    }
    if r1 is not None and r2 is not None and ok:
        vals = {"F_eq": fit.plateau, "R1": r1 * 1e-4, "R2": r2 * 1e-4}  # dyn, cm
        gamma["value"] = surface_tension_equatorial(**vals)
        gamma["error"] = propagate_error(
            surface_tension_equatorial, vals, {"F_eq": fit.plateau_error}
        )
    else:
        gamma["note"] = "give R1 and R2" if ok else fit.message
    summary["surface_tension"] = gamma
    radius = aggregate_radius if aggregate_radius is not None else R1
    share = "d/2 (two plates)" if hertz_geometry == "two_plates" else "d (sphere on plate)"
    convention = f"F = (4/3) E* sqrt(R) delta^(3/2), E = E* (1 - nu^2), delta = {share}"
    young: dict[str, Any] = {"value": None, "error": None, "unit": "Pa", "convention": convention}
    disp = None
    if dcol is not None:
        disp = pd.to_numeric(table[dcol]).to_numpy(float) * conversion_factor(length_unit, "um")
    elif plate_speed is not None:
        speed_um_s = (
            _checks.positive("plate_speed", plate_speed)
            * conversion_factor(length_unit, "um")
            / sec
        )
        disp = speed_um_s * (t_s - t_s[0])
    if disp is not None and radius is not None:
        load = slice(0, i_stop + 1)
        r_um = _length_um(radius, length_unit, "aggregate_radius")
        hz = fit_hertz(
            np.abs(disp[load] - disp[0]) * 1e-4,
            force[load],
            r_um * 1e-4,
            poisson_ratio=poisson_ratio,
            geometry=hertz_geometry,
        )
        if hz.converged:  # dyn/cm^2 -> Pa
            young.update(
                value=hz.young_modulus * 0.1,
                error=hz.young_modulus_error * 0.1,
                contact_offset_um=hz.contact_offset * 1e4,
                points=hz.n_points,
            )
        else:
            young["note"] = hz.message
    else:
        young["note"] = "needs a displacement column or plate_speed, and aggregate_radius or R1"
    summary["young_modulus"] = young
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scale = 1 / 60 if t_s[-1] > 600 else 1.0  # long records are plotted in minutes
    tfit = replace(fit, t0=fit.t0 * scale, window=fit.window * scale, tau=fit.tau * scale)
    plot_force_curve(
        t_s * scale,
        force,
        out / "force.png",
        fit=tfit,
        stop_time=float(t_s[i_stop] * scale),
        time_unit="min" if scale != 1 else "s",
        force_unit="dyn",
        title=path.name,
    )
    write_json(out / "summary.json", summary)
    return summary
