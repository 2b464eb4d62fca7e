"""The driver: each stage in turn (or from its cache), then summary.json and the report."""

from __future__ import annotations

import logging
import os
import time
import traceback
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_write, write_json
from activetissue.model.parameters import ModelParameters
from activetissue.paper import paper_values, value
from activetissue.reproduce.cache import (
    cached_result,
    file_stamp,
    save_result,
    settings_changed,
)
from activetissue.reproduce.context import Context, Tracker
from activetissue.reproduce.options import ReproduceOptions
from activetissue.reproduce.render import render_html, render_markdown
from activetissue.reproduce.sizes import snap, stage_sizes
from activetissue.reproduce.stages import DEFAULT_STAGES, MODULES, STAGES, rows
from activetissue.simulation import Progress

logger = logging.getLogger(__name__)


def report_rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The table's rows from the stage results (numbers in ``values``, text formatted): each
    stage's claims in turn (:func:`~activetissue.reproduce.stages.rows`)."""
    return [row for name in STAGES for row in rows(name, summary)]


def work(stage: str, sizes: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost of a stage in cell-steps (for the progress and its ETA)."""
    return MODULES[stage].work(sizes, opts) if stage in MODULES else 0.0


def measured_gamma(
    compression: dict[str, Any] | None, tension: dict[str, Any] | None = None
) -> dict[str, Any] | None:
    """The measured γ (K) for Young's rescaling: the slab's (no plates, no fit) when the
    tension stage ran, else the compression stage's contact form, else its R3 alternative.

    ``compression`` and ``tension`` are the stages' records.
    """
    if tension and tension.get("status") == "ok":
        gamma = tension["result"]["surface_tension"]
        if gamma.get("value") is not None and gamma["value"] > 0:
            return {"value": gamma["value"], "error": gamma.get("error"), "law": "slab", "n": 1}
    if not compression or compression.get("status") != "ok":
        return None
    combined = compression["result"]["combined"]
    for key in ("surface_tension", "surface_tension_R3"):
        gamma = combined.get(key) or {}
        if gamma.get("value") is not None and gamma["value"] > 0:
            error = gamma.get("error")
            if error is None and gamma.get("values"):
                error = abs(gamma["value"])  # one seed: no spread, take 100 %
            return {"value": gamma["value"], "error": error, "law": key, "n": gamma.get("n")}
    return None


def stage_options(
    params: ModelParameters,
    common: dict[str, Any],
    sizes: dict[str, dict[str, Any]],
    *,
    compression_runs: Sequence[str | os.PathLike[str]] | None,
    fusion_run: str | os.PathLike[str] | None,
    readings: bool | Sequence[tuple[str, str]],
) -> dict[str, dict[str, Any]]:
    """Every stage's options: what its cache is matched against."""
    simulation = paper_values()["simulation"]
    jammed, best_fit = simulation["jammed_example"], simulation["best_fit"]["ectoderm"]
    force_ratio = value(jammed["active_force"]) / value(best_fit["active_force"])
    persistence_ratio = value(jammed["persistence_time"]) / value(best_fit["persistence_time"])

    def with_droplet(stage: str) -> dict[str, Any]:
        return {**sizes[stage], "droplet": sizes["droplet"]}

    return {
        "tracks": {
            **common,
            "sizes": with_droplet("tracks"),
            "jammed": {
                "active_force": round(params.active_force * force_ratio, 3),
                "persistence_time": snap(params.persistence_time * persistence_ratio),
            },
        },
        "phase": {**common, "sizes": with_droplet("phase")},
        "sensitivity": {**common, "sizes": with_droplet("sensitivity")},
        "tension": {**common, "sizes": sizes["tension"]},
        "compression": {
            **common,
            "sizes": with_droplet("compression"),
            "runs": [str(p) for p in compression_runs or []],
            "stamps": [file_stamp(Path(p)) for p in compression_runs or []],
        },
        "fusion": {
            **common,
            "sizes": with_droplet("fusion"),
            "run": None if fusion_run is None else str(fusion_run),
            "stamp": None if fusion_run is None else file_stamp(Path(fusion_run)),
        },
        "readings": {
            **common,
            "sizes": with_droplet("readings"),
            "readings": None if readings in (True, False) else [list(r) for r in readings],
        },
    }


def run_stage(ctx: Context, stage: str, options: dict[str, Any]) -> dict[str, Any]:
    """Run one stage: its record (status, options, result or the reason it failed)."""
    start = time.perf_counter()
    try:
        result = MODULES[stage].run(ctx, options)
        record = {"status": "ok", "options": options, "result": result}
    except Exception as exc:  # one failed stage never loses the others
        logger.warning("stage %s failed: %s", stage, exc)
        record = {
            "status": "failed",
            "options": options,
            "reason": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(limit=6),
        }
    record["wall_time_s"] = time.perf_counter() - start
    return save_result(ctx.out, stage, record)


def run_stages(
    ctx: Context, opts: dict[str, dict[str, Any]], chosen: list[str], force: bool
) -> dict[str, Any]:
    """Each stage's record: run, from its cache, or "not run"."""
    tracker = ctx.tracker
    results: dict[str, Any] = {}
    for stage in STAGES:
        options = opts[stage]
        if stage == "fusion":  # Young's rescaling uses the measured tension
            gamma = measured_gamma(results.get("compression"), results.get("tension"))
            options["gamma_sim"] = gamma
        cached = cached_result(ctx.out, stage, options)
        if stage not in chosen:
            if cached is not None:
                results[stage] = cached
            else:
                why = "not selected (--stages)" if stage != "readings" else "not asked (--readings)"
                results[stage] = {"status": "not run", "reason": why}
            continue
        if cached is not None and not force:
            results[stage] = cached
            tracker.add(work(stage, options["sizes"], options), message=f"{stage}: cached")
            continue
        tracker.stage = stage
        tracker.report(message=f"{stage}: starting")
        results[stage] = run_stage(ctx, stage, options)
    return results


def write_report(summary: dict[str, Any], out: Path) -> None:
    """summary.json with the rows, the figures, report.md and report.html."""
    from activetissue.plots.reproduction import make_figures

    summary["rows"] = report_rows(summary)
    write_json(out / "summary.json", summary)
    figures = make_figures(summary, out)
    summary["figures"] = {k: str(Path(v).relative_to(out)) for k, v in figures.items()}
    write_json(out / "summary.json", summary)
    markdown, html = render_markdown(summary), render_html(summary, out)
    atomic_write(out / "report.md", lambda fh: fh.write(markdown))
    atomic_write(out / "report.html", lambda fh: fh.write(html))


def _refuse_other_settings(out: Path, chosen: list[str], opts: dict[str, Any]) -> None:
    """A stage's earlier result made with other settings is not replaced without ``force``."""
    changed = {stage: settings_changed(out, stage, opts[stage]) for stage in chosen}
    changed = {stage: key for stage, key in changed.items() if key is not None}
    if changed:
        which = ", ".join(f"{stage} (its {key})" for stage, key in changed.items())
        raise UserError(
            f"{out}: holds stages run with other settings: {which}",
            hint="pass force=True to run them again and replace them, or choose another folder",
            cli_hint="give --force to run them again and replace them, or choose another --out",
        )


def reproduce(
    out_dir: str | os.PathLike[str],
    options: ReproduceOptions | None = None,
    *,
    progress: Progress | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    **fields: Any,
) -> dict[str, Any]:
    """Run the reproduction's stages and write summary.json, report.md and report.html.

    Parameters
    ----------
    out_dir : path
        Output folder (created); stage caches, figures and the report go here.
    options : ReproduceOptions, optional
        What to run (:class:`~activetissue.reproduce.options.ReproduceOptions`, whose fields
        are below); ``**fields`` names them as keywords (``mode="full"``).
    mode : {"quick", "full"}
        Reduced sizes (default; about 10 minutes on 2 cores) or the paper's.
    preset : str
        Parameter preset (model values and physical units).
    reading : {"per_cell", "per_pair"}, optional
        The ``active_scope`` to run under (default the preset's).
    stages : sequence of str, optional
        Stages to run (default all but ``readings``); the others are reported from their
        cache when it matches, else as "not run".
    readings : bool or sequence of (scope, xi)
        Add the reading comparison (all six readings when True).
    cells, time_scale
        Replace every droplet size; multiply every run length (toy runs, tests).
    seed : int
        First seed (droplets and dynamics); replicate k uses seed + k.
    compression_runs, fusion_run
        Analyse these existing runs instead of simulating.
    force : bool
        Re-run selected stages even when their cache matches, and replace a stage that
        succeeded under other settings (without it, such a stage is refused before anything
        runs); the phase and sensitivity stages still take their finished points from their
        stores, ``DIR/<stage>/runs-*``.
    progress : callable(t, total, status), optional
        See the package notes.
    scheduler : str, optional
        Where the phase and sensitivity stages run their points: None or ``"serial"`` (in
        this process, one after the other), ``"local"`` (a local dask cluster of ``workers``
        processes), ``"slurm"`` or a dask scheduler address ``"tcp://host:8786"`` (see
        :func:`activetissue.sweep.execute.open_executor`). The results do not depend on it.
    workers : int, optional
        Workers of the local cluster, or SLURM jobs (default one per core).

    Returns
    -------
    dict
        The content of summary.json.
    """
    o = ReproduceOptions.from_keywords(fields, options, caller="reproduce")
    mode, preset, reading, stages, readings = o.mode, o.preset, o.reading, o.stages, o.readings
    cells, time_scale, seed, force = o.cells, o.time_scale, o.seed, o.force
    compression_runs, fusion_run = o.compression_runs, o.fusion_run
    out = Path(out_dir)
    sizes = stage_sizes(mode, cells=cells, time_scale=time_scale)
    base = ModelParameters.from_dict({"preset": preset})
    params = base if reading is None else replace(base, active_scope=reading)
    chosen = list(stages) if stages is not None else list(DEFAULT_STAGES)
    if readings and "readings" not in chosen:
        chosen.append("readings")
    bad = [stage for stage in chosen if stage not in STAGES]
    if bad:
        raise UserError(f"stages: unknown {', '.join(bad)} (choose from {', '.join(STAGES)})")
    # A wrong scheduler is the user's mistake, not a stage's failure: refuse it before any run.
    if scheduler not in (None, "serial", "local", "slurm") and "://" not in str(scheduler):
        raise UserError(
            f"scheduler: {scheduler!r} is not 'serial', 'local', 'slurm' or an address like "
            "tcp://host:8786"
        )
    common = {"parameters": params.to_dict(), "preset": preset, "mode": mode, "seed": seed}
    opts = stage_options(
        params,
        common,
        sizes,
        compression_runs=compression_runs,
        fusion_run=fusion_run,
        readings=readings,
    )
    if not force:
        _refuse_other_settings(out, chosen, opts)
    out.mkdir(parents=True, exist_ok=True)  # once every argument is known to be good
    total = sum(work(stage, opts[stage]["sizes"], opts[stage]) for stage in chosen)
    tracker = Tracker(total, progress)
    ctx = Context(out, params, preset, sizes, tracker, seed, scheduler=scheduler, workers=workers)
    results = run_stages(ctx, opts, chosen, force)
    summary = {
        "mode": mode,
        "preset": preset,
        "preset_record": ctx.preset_record,
        "parameters": params.to_dict(),
        "reading": params.active_scope,
        "seed": seed,
        "sizes": sizes,
        "stages": results,
        "units": ctx.units.to_dict(),
        "unit_errors": ctx.unit_errors,
    }
    write_report(summary, out)
    return summary
