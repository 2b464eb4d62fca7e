"""The demo: a droplet at a calibrated preset, its glassy dynamics beside the experiment.

Prepares a droplet (rounded under the default reading), runs it at the preset (default
``ectoderm``), analyses the run like the paper (20 τ transient discarded) and puts D, α,
t_c, τ* and φ in natural and physical units beside the tissue's measured values.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from activetissue import _checks
from activetissue.analysis.contacts import contact_network
from activetissue.analysis.glassy import SIMULATION_TRANSIENT
from activetissue.assays.droplet.run import prepare_droplet
from activetissue.assays.droplet.write import save_droplet
from activetissue.assays.run.options import RunOptions
from activetissue.assays.run.run import run_simulation
from activetissue.io.trajectory import read_frame
from activetissue.model.parameters import ModelParameters
from activetissue.paper import experiment, value
from activetissue.pipelines.analyze import analyze_path
from activetissue.presets import load_preset

DEMO_DT = 0.01


def run_demo(
    out_dir: str | os.PathLike[str],
    *,
    cells: int = 1000,
    time: float = 420.0,
    seed: int = 1,
    preset: str = "ectoderm",
    progress: Callable[[str, int, int], None] | None = None,
) -> dict[str, Any]:
    """Prepare, run and analyse a droplet at ``preset``; returns the demo's record.

    Parameters
    ----------
    out_dir : path-like
        Receives ``droplet.gsd``, ``run/`` (trajectory, run.json) and ``analysis/``.
    cells : int
        Cells in the droplet.
    time : float
        Run length (τ), the 20 τ transient included.
    seed : int
        Seed of the droplet and of the run.
    preset : str
        Parameter preset (:mod:`activetissue.presets`).
    progress : callable(stage, done, total) or None
        ``stage`` is ``"rounding"`` (τ) or ``"run"`` (steps).

    Returns
    -------
    dict
        ``summary`` (the analysis), ``record`` (run.json), ``structure`` (clusters, contacts
        of the last frame), ``comparison`` (rows: quantity, simulation in natural units,
        in physical units, experiment), ``preset`` and ``droplet``.
    """
    # Every argument is checked before the droplet is made: a refused one leaves nothing.
    _checks.integer("cells", cells, minimum=2)
    _checks.number("time", time, minimum=SIMULATION_TRANSIENT, strict=True)
    _checks.integer("seed", seed, minimum=0)
    out = Path(out_dir)
    loaded = load_preset(preset)
    params = ModelParameters.from_dict({"preset": preset})
    steps = round(time / DEMO_DT)
    config = RunOptions(
        initial=str(out / "droplet.gsd"),
        steps=steps,
        dt=DEMO_DT,
        output_every=100,
        checkpoint_every=steps,
        seed=seed,
        model=params,
    )
    config.validate()

    def rounding(t: float, t_max: float, _status: str) -> None:
        if progress is not None:
            progress("rounding", int(t), int(t_max))

    # The demo's droplet is the paper's rounded cube (its record and the README's numbers).
    tissue, report = prepare_droplet(cells, seed, initial_shape="cube", progress=rounding)
    out.mkdir(parents=True, exist_ok=True)
    save_droplet(out / "droplet.gsd", tissue, report)

    def running(t: float, total: float, _status: str) -> None:
        if progress is not None:
            progress("run", round(t / config.dt), round(total / config.dt))

    record = run_simulation(config, out / "run", tissue=tissue, progress=running)
    summary = analyze_path(out / "run" / "trajectory.gsd", out / "analysis")
    positions, radii, _ = read_frame(out / "run" / "trajectory.gsd")
    network = contact_network(positions, radii)
    return {
        "preset": loaded.to_dict(),
        "droplet": {
            "cells": cells,
            "rounding_time": report.rounding_time,
            "rounded": report.rounded,
            "asphericity": [report.asphericity_initial, report.asphericity_final],
            "asphericity_ball": report.asphericity_ball,
        },
        "record": record,
        "summary": summary,
        "structure": network.to_dict(),
        "comparison": comparison(summary, preset),
    }


def comparison(summary: dict[str, Any], preset: str = "ectoderm") -> list[dict[str, Any]]:
    """Rows (quantity, natural, physical, experiment) of an analysed run at a preset.

    Physical units use the preset's R (µm) and τ (s); the physical error adds their errors
    to the measurement's, with their powers (D ∝ R²/τ, t_c ∝ τ), and ``statistical_error``
    is the measurement's alone. The experiment is the tissue the preset was calibrated to
    (``ectoderm`` for presets without a tissue of their own).
    """
    from activetissue.units import power_relative_error

    loaded = load_preset(preset)
    tissue = loaded.calibration.get("tissue") or preset
    tissue = tissue if tissue in ("ectoderm", "mesendoderm") else "ectoderm"
    measured = experiment(tissue)
    r_um, tau_min = loaded.length_unit_um, loaded.time_unit_s / 60.0
    rel_r = loaded.unit_error("length_unit_um") / loaded.length_unit_um
    rel_t = loaded.unit_error("time_unit_s") / loaded.time_unit_s

    def quantity(key: str) -> dict[str, Any]:
        return summary.get(key) or {}

    def scaled(field: dict[str, Any], factor: float, unit: str, rel: float) -> dict[str, Any]:
        out = {k: v for k, v in field.items() if k in ("resolved", "reason")}
        for k in ("value", "error", "upper_bound", "lower_bound"):
            if field.get(k) is not None:
                out[k] = field[k] * factor
        if out.get("value") is not None:
            own = out.get("error") or 0.0
            out["statistical_error"] = out.get("error")
            out["error"] = math.hypot(own, abs(out["value"]) * rel)
            out["units_relative_error"] = rel
        return {**out, "unit": unit}

    d_factor = r_um**2 / tau_min
    d_rel = power_relative_error((2, -1), (rel_r, rel_t))
    return [
        {
            "quantity": "D",
            "natural": quantity("D"),
            "physical": scaled(quantity("D"), d_factor, "um^2/min", d_rel),
            "experiment": {**_entry(measured["D_um2_per_min"]), "unit": "um^2/min"},
        },
        {"quantity": "alpha", "natural": quantity("alpha"), "physical": None, "experiment": None},
        {
            "quantity": "t_c",
            "natural": quantity("t_c"),
            "physical": scaled(quantity("t_c"), tau_min, "min", rel_t),
            "experiment": {"value": value(measured["crossover_time_min"]), "unit": "min"},
        },
        {
            "quantity": "tau_star",
            "natural": quantity("tau_star"),
            "physical": None,
            "experiment": (
                {"value": value(measured["tau_star"])} if "tau_star" in measured else None
            ),
        },
        {
            "quantity": "phi",
            "natural": quantity("phi"),
            "physical": None,
            "experiment": {"value": value(measured.get("packing_fraction", 1.0))},
        },
    ]


def _entry(entry: Any) -> dict[str, Any]:
    if isinstance(entry, dict):
        return {"value": float(entry["value"]), "error": entry.get("error")}
    return {"value": float(entry), "error": None}


def format_demo(result: dict[str, Any]) -> str:
    """The demo's table as text: natural units, physical units (their errors include the
    preset's unit errors), experiment."""
    from activetissue.analysis.glassy import format_quantity

    preset = result["preset"]
    model, units = preset["model"], preset["units"]
    tau_s = units["time_unit_s"]["value"]
    lines = [
        f"preset {preset['name']}: Γ {model['adhesion']:g}, σ {model['active_force']:g}, "
        f"p_t {model['persistence_time']:g} ({model.get('active_scope', 'default')}, "
        f"{model.get('ring_point', 'default')} ring point); τ = {tau_s:g} s, "
        f"R = {units['length_unit_um']['value']:g} µm",
        f"{'':10}{'simulation':>44}  {'physical':>40}  {'experiment':>16}",
    ]
    for row in result["comparison"]:
        nat = format_quantity(row["natural"])
        phys = format_quantity(row["physical"]) if row["physical"] else ""
        measured = format_quantity(row["experiment"]) if row["experiment"] else ""
        lines.append(f"{row['quantity']:<10}{nat:>44}  {phys:>40}  {measured:>16}")
    lines.append(
        f"physical errors include the units' (τ ± {units['time_unit_s'].get('error', 0):g} s, "
        f"R ± {units['length_unit_um'].get('error', 0):g} µm) beside the run's own"
    )
    structure = result["structure"]
    lines.append(
        f"structure: {structure['clusters']} cluster(s), {structure['isolated']} isolated cells, "
        f"{structure['contacts_per_cell']:.1f} contacts per cell, "
        f"mean overlap {structure['mean_overlap']:.2f} R"
    )
    return "\n".join(lines)
