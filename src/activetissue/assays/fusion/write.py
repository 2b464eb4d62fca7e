"""Writing a fusion run: aspect_ratio.csv, the figures and summary.json."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from activetissue.analysis.fusion import (
    COLUMNS,
    decay_summary,
    excess_fall_times,
    rescaled_decay_time,
    young_rescaling,
)
from activetissue.analysis.shape import hull_aspect_ratio
from activetissue.assays.common import write_csv_atomic
from activetissue.assays.fusion.options import FusionOptions
from activetissue.io.jsonio import write_json
from activetissue.paper import fusion_values

if TYPE_CHECKING:
    from activetissue.analysis.tensiometry import RelaxationFit, SimulationUnits
    from activetissue.assays.fusion.measure import FusionMeasurement
    from activetissue.assays.fusion.record import FusionRecord
    from activetissue.model.parameters import ModelParameters

PAPER_FUSION = fusion_values()
"""The paper's simulated fusion (:func:`activetissue.paper.fusion_values`)."""

FILES = {
    "aspect_ratio": "aspect_ratio.csv",
    "figure": "aspect_ratio.png",
    "start": "start.png",
    "end": "end.png",
    "trajectory": "trajectory.gsd",
    "checkpoint": "checkpoint.npz",
}
"""What a fusion run writes in its folder (the summary's ``files``)."""


def write_table(out: Path, rows: list[list[float]]) -> None:
    """``aspect_ratio.csv``: one row per measurement
    (:data:`~activetissue.analysis.fusion.COLUMNS`)."""
    write_csv_atomic(out / FILES["aspect_ratio"], pd.DataFrame(rows, columns=COLUMNS))


def draw_snapshot(path: Path, positions: np.ndarray, labels: np.ndarray, time: float) -> None:
    """The pair's centres, coloured by droplet, with their hull and its axes (R)."""
    from activetissue.plots import save_figure
    from activetissue.plots.assays import plot_hull_snapshot

    fig = plot_hull_snapshot(positions, hull=hull_aspect_ratio(positions), labels=labels,
                             title=f"fusion, t = {time:g} τ")  # fmt: skip
    save_figure(fig, path, dpi=120)


def draw_aspect_ratio(
    path: Path, data: np.ndarray, fit3: RelaxationFit, fit2: RelaxationFit, title: str
) -> None:
    """The hull's AR and its projection's against time, with their fits."""
    from activetissue.plots import save_figure
    from activetissue.plots.assays import plot_aspect_ratio

    fig = plot_aspect_ratio(data[:, 0], data[:, 1], fit=fit3, aspect_ratio_2d=data[:, 4],
                            fit_2d=fit2, title=title)  # fmt: skip
    save_figure(fig, path, dpi=120)


def recorded_options(options: FusionOptions, *, resume: bool, quiet: bool) -> dict[str, Any]:
    """The summary's ``options``: every field, and the call's ``resume`` and ``quiet``.

    ``resume`` and ``quiet`` are not options; earlier summaries recorded them beside the
    options, and later ones keep them there.
    """
    return {**options.to_dict(), "resume": resume, "quiet": quiet}


def fusion_summary(
    record: FusionRecord,
    measurement: FusionMeasurement,
    options: FusionOptions,
    parameters: ModelParameters,
    units: SimulationUnits,
    *,
    resume: bool,
    quiet: bool,
) -> dict[str, Any]:
    """What ``summary.json`` holds: the run, its options and setup, the fits, the geometry."""
    data = record.data
    summary: dict[str, Any] = {
        "protocol": "fusion",
        "status": "complete",
        "stopped": record.stopped,
        "seed": int(record.seed),
        "dt": float(record.dt),
        "parameters": parameters.to_dict(),
        **parameters.describe(),
        "options": recorded_options(options, resume=resume, quiet=quiet),
        "setup": record.setup,
        "units": units.to_dict(),
        "time": record.time,
        "steps": record.steps,
        "aspect_ratio": {
            "initial": data[0, 1],
            "final": data[-1, 1],
            "initial_2d": data[0, 4],
            "final_2d": data[-1, 4],
            "measurements": len(data),
            # when the excess AR − 1 falls to 90 %, 1/2 and 1/e of its start (τ; read from
            # the record smoothed over 1,000 τ, not fitted)
            "excess_fall_times": excess_fall_times(data[:, 0], data[:, 1]),
        },
        **decay_summary(measurement.hull, units),
        "rescaled_decay_time": rescaled(measurement.hull, record, options, parameters, units),
        "projected": {
            **decay_summary(measurement.projected, units),
            "rescaled_decay_time": rescaled(
                measurement.projected, record, options, parameters, units
            ),
        },
        "paper": PAPER_FUSION,
        "geometry": measurement.geometry,
        "files": dict(FILES),
    }
    if measurement.classification is not None:
        summary["classification"] = measurement.classification
    return summary


def model_tension(
    options: FusionOptions, parameters: ModelParameters
) -> tuple[float | None, float | None, str]:
    """The model's surface tension γ_sim (K), its error and where it comes from: the
    ``surface_tension`` option, else the one the parameters' preset records, else none."""
    if options.surface_tension is not None:
        return options.surface_tension, options.surface_tension_error, "the surface_tension option"
    name = parameters.preset()
    if name is not None:
        from activetissue.presets import load_preset

        gamma = load_preset(name).surface_tension
        if gamma is not None:
            source = gamma.get("source") or "recorded"
            return gamma["value"], gamma.get("error"), f"preset {name}: {source}"
    return None, None, ""


def rescaled(
    fit: RelaxationFit,
    record: FusionRecord,
    options: FusionOptions,
    parameters: ModelParameters,
    units: SimulationUnits,
) -> dict[str, Any]:
    """τ_f in the experiment's minutes: by Young's relation with the model's own γ
    (:func:`model_tension`), or with the fixed ratios when ``tension_ratio`` is set."""
    if options.tension_ratio is not None:
        return rescaled_decay_time(fit, units, options.radius_ratio, options.tension_ratio)
    gamma, gamma_err, source = model_tension(options, parameters)
    setup = record.setup
    radius = 0.5 * (float(setup["outer_radius_a"]) + float(setup["outer_radius_b"]))
    out = young_rescaling(
        fit.tau if fit.converged else None,
        fit.tau_error if fit.converged else None,
        units,
        gamma_sim=gamma,
        gamma_sim_error=gamma_err,
        radius_sim=radius,
        tension_source=source or None,
    )
    if gamma is None:
        out["note"] = (
            "no surface tension of the model: give surface_tension (K, from `activetissue "
            "tension`), use a preset that records one, or tension_ratio=23 (the paper's)"
        )
    elif not fit.converged:
        out["note"] = f"no converged fit of the aspect ratio: {fit.message}"
    return out


def write_fusion(
    out: Path,
    record: FusionRecord,
    measurement: FusionMeasurement,
    options: FusionOptions,
    parameters: ModelParameters,
    units: SimulationUnits,
    *,
    resume: bool = False,
    quiet: bool = False,
) -> dict[str, Any]:
    """Draw aspect_ratio.png and end.png (with ``options.figures``) and write summary.json.

    Returns the summary.
    """
    if options.figures:
        setup = record.setup
        title = f"fusion of {setup['cells_a']} + {setup['cells_b']} cells"
        draw_aspect_ratio(
            out / FILES["figure"], record.data, measurement.hull, measurement.projected, title
        )
        draw_snapshot(out / FILES["end"], record.positions, record.labels, record.time)
    summary = fusion_summary(
        record, measurement, options, parameters, units, resume=resume, quiet=quiet
    )
    write_json(out / "summary.json", summary)
    return summary
