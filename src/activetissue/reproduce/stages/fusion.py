"""Fusion: two droplets fuse (Fig. 5F), or an existing run (finished or not) is read.

:func:`~activetissue.assays.fusion.run_fusion` on two balls carved from a packing and
settled under the preset, or the run in ``fusion_run``. The measurement is the assay's: a
finished run's ``summary.json`` (:func:`measured_run`), or, for a run still going (no
summary of its present length yet), :func:`~activetissue.assays.fusion.analyze_fusion_run`
of its record so far. τ_f is rescaled by Young's relation with the measured surface
tension (the slab's, else the plates'); ``aspect_ratio.csv`` and the trajectory are read
only for the figures.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.assays.fusion.options import FusionOptions
from activetissue.errors import UserError
from activetissue.paper import paper_values
from activetissue.reproduce.cache import options_match, resumable, run_summary
from activetissue.reproduce.claims import Answer, Claim, agree_text, agreement, fmt
from activetissue.reproduce.context import Context
from activetissue.reproduce.measure import fit_parameters
from activetissue.reproduce.sizes import DT

NAME = "fusion"
CACHE_KEYS = ("duration", "cells", "droplet_shape")
"""The options a run in the stage's folder must share to be reused."""
BOOTSTRAP = 30
"""Block-bootstrap refits of the aspect ratio's fits (the errors of τ_f)."""
DECAY_KEYS = ("fit", "decay_time", "AR_inf")
"""The keys of a fit's measurement in a fusion summary (the hull's, the projection's)."""


def work(sizes: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps (none for an existing run)."""
    steps = sizes.get("duration", 0.0) / DT
    return 0.0 if opts.get("run") else 2 * sizes["cells"] * steps


def fusion_options(ctx: Context, sizes: dict[str, Any]) -> FusionOptions:
    """The stage's fusion: two balls of ``sizes["cells"]`` cells carved from a packing and
    settled under the preset (round droplets), run for ``sizes["duration"]`` τ, its fits
    with :data:`BOOTSTRAP` refits."""
    return FusionOptions.from_overrides(
        {
            "cells": sizes["cells"],
            "droplet_seeds": (ctx.seed, ctx.seed + 1),
            "droplet_shape": "ball",
            "duration": sizes["duration"],
            "measure_every": sizes["measure_every"],
            "bootstrap": BOOTSTRAP,
            "figures": False,
            **{k: sizes[k] for k in ("plateau_stop", "checkpoint_every") if k in sizes},
        }
    )


def reusable(run_dir: Path, options: FusionOptions) -> bool:
    """Whether the run in ``run_dir`` has a summary with the ``options``' length, droplet
    size and droplet shape (:data:`CACHE_KEYS`): then it is the stage's run, not made
    again."""
    return options_match(run_dir, {k: getattr(options, k) for k in CACHE_KEYS})


def _simulate(ctx: Context, sizes: dict[str, Any], run_dir: Path) -> None:
    """Run (or go on with) the fusion in ``run_dir`` unless a run with these options is
    there."""
    from activetissue.assays.fusion import run_fusion

    options = fusion_options(ctx, sizes)
    if reusable(run_dir, options):
        return
    last = {"t": 0.0}

    def progress(t: float, _total: float, status: dict[str, Any]) -> None:
        ctx.tracker.add(
            2 * sizes["cells"] * (t - last["t"]) / DT,
            message="fusion",
            aspect_ratio=status.get("aspect_ratio"),
        )
        last["t"] = t

    run_fusion(
        None,
        None,
        run_dir,
        options,
        parameters=ctx.params,
        seed=ctx.seed,
        resume=resumable(run_dir),
        progress=progress,
        quiet=True,
    )


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """The assay's measurement of the fusion, τ_f rescaled with the measured γ, the series
    and fits for the figure, and the snapshots."""
    import pandas as pd

    from activetissue.analysis.fusion import young_rescaling
    from activetissue.assays.fusion import analyze_fusion_run

    run_dir = Path(opts["run"]) if opts.get("run") else ctx.out / "fusion" / "run"
    if not opts.get("run"):
        _simulate(ctx, opts["sizes"], run_dir)
    gamma = opts.get("gamma_sim") or {}
    time_unit_error = ctx.unit_errors.get("time_unit_s", 0.0)
    if not (run_dir / "aspect_ratio.csv").is_file():
        raise UserError(f"{run_dir}: no aspect_ratio.csv (not a fusion run)")
    table = pd.read_csv(run_dir / "aspect_ratio.csv")
    summary = run_summary(run_dir)
    if finished(summary, table):
        result = measured_run(run_dir, summary)
        hull = result["decay_time"]
        setup = result["setup"]
        radius = 0.5 * (
            float(setup.get("outer_radius_a", math.nan))
            + float(setup.get("outer_radius_b", math.nan))
        )
        result["rescaled_decay_time"] = young_rescaling(
            hull["value"],
            hull["error"],
            ctx.units,
            gamma_sim=gamma.get("value"),
            gamma_sim_error=gamma.get("error"),
            radius_sim=radius,
            time_unit_error_s=time_unit_error,
        )
        fits = {"3d": result["hull"]["fit"], "2d": result["projected"]["fit"]}
    else:  # still running: the assay measures the record so far
        result = analyze_fusion_run(
            run_dir,
            gamma_sim=gamma.get("value"),
            gamma_sim_error=gamma.get("error"),
            units=ctx.units,
            time_unit_error_s=time_unit_error,
            bootstrap=BOOTSTRAP,
        )
        fits = {"3d": result["hull"]["fit"], "2d": result["projected"]["fit"]}
    step = max(1, len(table) // 1500)
    result["series"] = {
        key: table[key].to_numpy(float)[::step].tolist()
        for key in ("time", "aspect_ratio", "aspect_ratio_2d")
    }
    result["fit_params"] = {key: fit_parameters(fit) for key, fit in fits.items()}
    result["gamma_sim"] = gamma
    snapshots(run_dir, ctx.out / "fusion" / "snapshots.npz", result["setup"].get("cells_a"))
    result["snapshots"] = "fusion/snapshots.npz"
    return result


def finished(summary: dict[str, Any] | None, table: Any) -> bool:
    """Whether ``summary`` (a run's ``summary.json``) measures the whole of ``table`` (its
    ``aspect_ratio.csv``): a run resumed and running again has more rows than its summary."""
    if summary is None:
        return False
    measurements = (summary.get("aspect_ratio") or {}).get("measurements")
    if measurements is not None:
        return len(table) <= measurements
    return float(summary.get("time", -1)) >= float(table["time"].iloc[-1])


def measured_run(run_dir: Path, summary: dict[str, Any]) -> dict[str, Any]:
    """The assay's measurement of the finished fusion in ``run_dir`` (its ``summary``):
    the record (time, cells, setup, units), the aspect ratio, the hull's and the
    projection's fits and τ_f, the geometry and the classification."""
    setup = summary.get("setup") or {}
    aspect_ratio = summary.get("aspect_ratio") or {}
    projected = summary.get("projected") or {}
    options = FusionOptions.from_record(summary["options"]) if "options" in summary else None
    result: dict[str, Any] = {
        "source": str(run_dir),
        "finished": True,
        "time": float(summary["time"]),
        "duration": options.duration if options is not None else None,
        "measurements": aspect_ratio.get("measurements"),
        "cells": [setup.get("cells_a"), setup.get("cells_b")],
        "setup": setup,
        "units": summary.get("units"),
        "aspect_ratio": aspect_ratio,
        "geometry": summary.get("geometry"),
        "hull": {key: summary.get(key) for key in DECAY_KEYS},
        "projected": {key: projected.get(key) for key in DECAY_KEYS},
        "decay_time": summary.get("decay_time"),
    }
    if summary.get("classification") is not None:
        result["classification"] = summary["classification"]
    return result


def snapshots(run_dir: Path, dest: Path, cells_a: int | None) -> None:
    """Positions at the first, middle and last trajectory frames (for the figure)."""
    import shutil
    import tempfile

    import gsd.hoomd

    from activetissue.io.jsonio import atomic_path
    from activetissue.io.trajectory import read_trajectory

    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "t.gsd"
        shutil.copyfile(run_dir / "trajectory.gsd", copy)
        with gsd.hoomd.open(str(copy), mode="r") as trajectory_file:
            frame_count = len(trajectory_file)
        frames = {}
        for name, index in (("start", 0), ("middle", frame_count // 2), ("end", frame_count - 1)):
            trajectory = read_trajectory(copy, start=index, stop=index + 1)
            frames[f"{name}_positions"] = trajectory.positions[0]
            frames[f"{name}_time"] = np.array(float(trajectory.times[0]))
    first_droplet = cells_a or len(frames["start_positions"]) // 2
    labels = (np.arange(len(frames["start_positions"])) >= first_droplet).astype(int)
    # An open file: given a name, np.savez would add ".npz" to the temporary one.
    with atomic_path(dest) as tmp, open(tmp, "wb") as handle:
        np.savez(handle, labels=labels, **frames)


def claims() -> list[Claim]:
    """The stage's claims: the droplets fuse, τ_f (3D, 2D, rescaled), centres and neck."""
    values = paper_values()
    simulation = values["simulation"]["fusion"]
    fusion_time = values["experiment"]["ectoderm"]["fusion_time_min"]
    return [
        Claim(
            "fusion.fuses",
            "two droplets fuse (the union rounds up, AR falls)",
            "yes (AR ≈ 2.3 → plateau)",
            "yes (AR ≈ 2 → 1)",
        ),
        Claim(
            "fusion.tau_f_hull",
            "τ_f, 3D hull AR, exp + const (τ)",
            f"{simulation['decay_time']:g}",
            "—",
        ),
        Claim("fusion.tau_f_projected", "τ_f, 2D projection (τ)", "—", "—"),
        Claim(
            "fusion.tau_f_rescaled",
            "τ_f rescaled by Young's relation (min)",
            f"{simulation['rescaled_decay_time_min']:g}",
            fmt(fusion_time["value"], fusion_time["error"]),
        ),
        Claim("fusion.centres_neck", "centres of mass approach, neck grows", "—", "—"),
    ]


def _decay_text(decay_time: dict[str, Any]) -> str:
    if decay_time["value"] is None:
        return f"not fitted: {decay_time.get('note', '')}"
    return f"{fmt(decay_time['value'], decay_time['error'])} τ"


def answers(result: dict[str, Any], summary: dict[str, Any]) -> dict[str, Answer]:
    """The verdict, τ_f of the hull and of the projection, τ_f in minutes, the geometry."""
    values = paper_values()
    simulation = values["simulation"]["fusion"]
    fusion_time = values["experiment"]["ectoderm"]["fusion_time_min"]
    verdict = result.get("classification") or {}
    state = "finished" if result.get("finished") else "still running"
    text = (
        f"{verdict.get('verdict', '—')} after {result['time']:g} τ ({state}): "
        f"{verdict.get('reason', '')}"
    )
    fused = "yes" if verdict.get("verdict") == "fusion" else "no"
    values_fused = {"classification": verdict, "aspect_ratio": result["aspect_ratio"]}
    out = {"fusion.fuses": Answer(text, fused, values_fused)}
    hull = result["hull"]["decay_time"]
    agrees, _ = agree_text(
        [("paper", agreement(hull["value"], hull["error"], float(simulation["decay_time"])))]
    )
    out["fusion.tau_f_hull"] = Answer(_decay_text(hull), agrees, {"activetissue": hull})
    projected = result["projected"]["decay_time"]
    out["fusion.tau_f_projected"] = Answer(_decay_text(projected), "—", {"activetissue": projected})
    rescaled = result["rescaled_decay_time"]
    value, error = rescaled["value"], rescaled["error"]
    agrees, _ = agree_text(
        [
            ("experiment", agreement(value, error, fusion_time["value"], fusion_time["error"])),
            ("paper", agreement(value, error, float(simulation["rescaled_decay_time_min"]))),
        ]
    )
    if value is not None:
        text = fmt(value, error)
    else:
        text = f"not computed: {rescaled.get('note', '')}"
    if rescaled.get("tension_ratio"):
        text += (
            f" (γ_exp/γ_sim = {rescaled['tension_ratio']:.3g}, "
            f"R_exp/R_sim = {rescaled['radius_ratio']:.2g})"
        )
    out["fusion.tau_f_rescaled"] = Answer(text, agrees, {"activetissue": rescaled})
    geometry = result["geometry"]
    if geometry["time"]:
        text = (
            f"centres {geometry['centre_distance'][0]:.3g} → "
            f"{geometry['centre_distance'][-1]:.3g} R, neck "
            f"{geometry['neck_radius'][0]:.3g} → {geometry['neck_radius'][-1]:.3g} R, "
            f"{100 * geometry['crossed_fraction'][-1]:.0f} % of cells across the mid-plane"
        )
    else:
        text = "no trajectory frames"
    out["fusion.centres_neck"] = Answer(text, "—", {})
    return out
