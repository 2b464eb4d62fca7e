"""Measuring a fusion: the fits of the aspect ratio, the pair's geometry, its classification.

:func:`measure_fusion` measures a run just made (its record); :func:`analyze_fusion_run`
measures a run folder, finished or still running, and rescales τ_f by Young's relation
with a measured surface tension. The array computations are
:mod:`activetissue.analysis.fusion`'s.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from activetissue.analysis.fusion import (
    decay_start_time,
    decay_summary,
    fit_fusion_decay,
    young_rescaling,
)
from activetissue.analysis.relaxation import RelaxationFit, plateau_check
from activetissue.analysis.shape import classify_fusion, fusion_geometry
from activetissue.analysis.tensiometry import SimulationUnits, preset_units
from activetissue.assays.fusion.options import FusionOptions
from activetissue.errors import UserError
from activetissue.io.checkpoint import load_checkpoint
from activetissue.model.parameters import ModelParameters

if TYPE_CHECKING:
    from activetissue.assays.fusion.record import FusionRecord


@dataclass(frozen=True)
class FusionMeasurement:
    """The fits and the geometry of a fusion run.

    Attributes
    ----------
    hull : RelaxationFit
        AR(t) = AR_∞ + A exp(−t/τ_f) of the 3D hull's aspect ratio (τ).
    projected : RelaxationFit
        The same of the 2D projection's.
    geometry : dict
        :func:`fusion_geometry_series` of the trajectory.
    classification : dict or None
        :func:`activetissue.analysis.shape.classify_fusion`; None with fewer than two
        frames.
    """

    hull: RelaxationFit
    projected: RelaxationFit
    geometry: dict[str, list[float]]
    classification: dict[str, Any] | None


def fusion_geometry_series(
    trajectory: str | os.PathLike[str], cells_a: int, *, max_frames: int = 400
) -> dict[str, list[float]]:
    """Centre distance, neck radius, crossed fraction and gyration AR at trajectory frames.

    Cells 0 … ``cells_a`` − 1 are droplet A
    (:func:`~activetissue.assays.fusion.place_droplets`). At most ``max_frames`` frames,
    evenly spread, are read. The file is read from a copy, so a run that is still appending
    to it is not disturbed. Lengths in R, times in τ.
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


def classification(
    aspect_ratio: np.ndarray, geometry: dict[str, list[float]]
) -> dict[str, Any] | None:
    """Fusion against inter-diffusion from the AR and the geometry; None below two frames."""
    if len(geometry["time"]) < 2 or len(aspect_ratio) < 2:
        return None
    return classify_fusion(
        aspect_ratio,
        geometry["centre_distance"],
        geometry["neck_radius"],
        geometry["crossed_fraction"],
    ).to_dict()


def measure_fusion(record: FusionRecord, options: FusionOptions) -> FusionMeasurement:
    """Fit the hull's and the projection's AR of a run just made, read its geometry.

    The fits' block bootstrap takes ``options.bootstrap`` refits, seeded with the run's
    seed.
    """
    data = record.data
    t = data[:, 0]
    kw = {"decay_start": options.decay_start, "bootstrap": options.bootstrap, "seed": record.seed}
    hull = fit_fusion_decay(t, data[:, 1], **kw)
    projected = fit_fusion_decay(t, data[:, 4], **kw)
    geometry = fusion_geometry_series(record.trajectory, record.setup["cells_a"])
    return FusionMeasurement(hull, projected, geometry, classification(data[:, 1], geometry))


def recorded_run(run_dir: Path) -> tuple[dict[str, Any] | None, dict[str, Any]]:
    """A run folder's summary (None while it runs) and its record: the summary, else the
    checkpoint's settings with its ``setup``."""
    summary_path = run_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else None
    meta: dict[str, Any] = {}
    if summary is None and (run_dir / "checkpoint.npz").is_file():
        _, meta = load_checkpoint(run_dir / "checkpoint.npz")
    return summary, summary or {**meta.get("run", {}), "setup": meta.get("setup", {})}


def recorded_units(summary: dict[str, Any] | None, run: dict[str, Any]) -> SimulationUnits:
    """The units a run recorded, else those of its parameters' preset."""
    u = (summary or {}).get("units")
    if u:
        return SimulationUnits.from_dict(u)
    params = run.get("parameters") or {}
    return preset_units(ModelParameters.from_dict(params) if params else ModelParameters())


def analyze_fusion_run(
    run_dir: str | os.PathLike[str],
    *,
    gamma_sim: float | None = None,
    gamma_sim_error: float | None = None,
    units: SimulationUnits | None = None,
    time_unit_error_s: float = 0.0,
    bootstrap: int = 100,
    seed: int = 0,
    decay_start: str | None = None,
) -> dict[str, Any]:
    """Analyse a fusion run, finished or still running (its checkpointed measurements).

    The aspect ratio (3D hull and 2D projection) from ``aspect_ratio.csv`` fitted with
    exp + const (and the plateau check); centre distance, neck radius, crossed fraction from
    the trajectory; fusion against inter-diffusion; τ_f rescaled by Young's relation with
    the measured ``gamma_sim`` (K). Units default to the run's preset's. The run's
    :class:`~activetissue.assays.fusion.FusionOptions` are read back from its summary;
    ``decay_start`` (``"contact"`` or ``"onset"``) defaults to the run's own.
    """
    d = Path(run_dir)
    table_path = d / "aspect_ratio.csv"
    if not table_path.is_file():
        raise UserError(f"{d}: no aspect_ratio.csv (not a fusion run)")
    table = pd.read_csv(table_path)
    summary, run = recorded_run(d)
    options = (
        FusionOptions.from_record(summary["options"])
        if summary is not None and "options" in summary
        else None
    )
    setup = run.get("setup", {})
    units = units if units is not None else recorded_units(summary, run)
    t = table["time"].to_numpy(float)
    ar3 = table["aspect_ratio"].to_numpy(float)
    ar2 = table["aspect_ratio_2d"].to_numpy(float)
    radius_sim = 0.5 * (
        float(setup.get("outer_radius_a", math.nan)) + float(setup.get("outer_radius_b", math.nan))
    )
    geo = fusion_geometry_series(d / "trajectory.gsd", int(setup.get("cells_a", 0)) or len(t))
    res: dict[str, Any] = {
        "source": str(d),
        # a summary older than the table: the run was resumed and is running again
        "finished": summary is not None and float(summary.get("time", -1)) >= float(t[-1]),
        "time": float(t[-1]) if len(t) else 0.0,
        "duration": options.duration if options is not None else None,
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
    if decay_start is None:
        decay_start = options.decay_start if options is not None else "contact"
    res["aspect_ratio"]["decay_start"] = decay_start
    res["aspect_ratio"]["onset"] = decay_start_time(t, ar3, "onset")
    fits = {}
    for key, name, y in (("3d", "hull", ar3), ("2d", "projected", ar2)):
        f = fit_fusion_decay(t, y, decay_start=decay_start, bootstrap=bootstrap, seed=seed)
        res[name] = {**decay_summary(f, units), "plateau": plateau_check(t, y, f).to_dict()}
        fits[key] = f
    res["decay_time"] = res["hull"]["decay_time"]
    f3 = fits["3d"]
    res["rescaled_decay_time"] = young_rescaling(
        f3.tau if f3.converged else None,
        f3.tau_error if f3.converged else None,
        units,
        gamma_sim=gamma_sim,
        gamma_sim_error=gamma_sim_error,
        radius_sim=radius_sim,
        time_unit_error_s=time_unit_error_s,
    )
    kind = classification(ar3, geo)
    if kind is not None:
        res["classification"] = kind
    return res
