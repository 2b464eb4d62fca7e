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
from activetissue.reproduce import cache
from activetissue.reproduce.context import Context, Progress, Tracker
from activetissue.reproduce.render import render_html, render_markdown
from activetissue.reproduce.sizes import snap, stage_sizes
from activetissue.reproduce.stages import DEFAULT_STAGES, MODULES, STAGES

logger = logging.getLogger(__name__)


def report_rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The table's rows from the stage results (numbers in ``values``, text formatted)."""
    return [r for name in STAGES for r in MODULES[name].rows(summary)]


def work(stage: str, s: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost of a stage in cell-steps (for the progress and its ETA)."""
    return MODULES[stage].work(s, opts) if stage in MODULES else 0.0


def measured_gamma(
    comp: dict[str, Any] | None, tension: dict[str, Any] | None = None
) -> dict[str, Any] | None:
    """The measured γ (K) for Young's rescaling: the slab's (no plates, no fit) when the
    tension stage ran, else the compression stage's contact form, else its R3 alternative."""
    if tension and tension.get("status") == "ok":
        q = tension["result"]["surface_tension"]
        if q.get("value") is not None and q["value"] > 0:
            return {"value": q["value"], "error": q.get("error"), "law": "slab", "n": 1}
    if not comp or comp.get("status") != "ok":
        return None
    c = comp["result"]["combined"]
    for key in ("surface_tension", "surface_tension_R3"):
        q = c.get(key) or {}
        if q.get("value") is not None and q["value"] > 0:
            err = q.get("error")
            if err is None and q.get("values"):
                err = abs(q["value"])  # one seed: no spread, take 100 %
            return {"value": q["value"], "error": err, "law": key, "n": q.get("n")}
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
    pv = paper_values()["simulation"]
    ratio_s = value(pv["jammed_example"]["active_force"]) / value(
        pv["best_fit"]["ectoderm"]["active_force"]
    )
    ratio_p = value(pv["jammed_example"]["persistence_time"]) / value(
        pv["best_fit"]["ectoderm"]["persistence_time"]
    )

    def with_droplet(stage: str) -> dict[str, Any]:
        return {**sizes[stage], "droplet": sizes["droplet"]}

    return {
        "tracks": {
            **common,
            "sizes": with_droplet("tracks"),
            "jammed": {
                "active_force": round(params.active_force * ratio_s, 3),
                "persistence_time": snap(params.persistence_time * ratio_p),
            },
        },
        "phase": {**common, "sizes": with_droplet("phase")},
        "sensitivity": {**common, "sizes": with_droplet("sensitivity")},
        "tension": {**common, "sizes": sizes["tension"]},
        "compression": {
            **common,
            "sizes": with_droplet("compression"),
            "runs": [str(p) for p in compression_runs or []],
            "stamps": [cache.file_stamp(Path(p)) for p in compression_runs or []],
        },
        "fusion": {
            **common,
            "sizes": with_droplet("fusion"),
            "run": None if fusion_run is None else str(fusion_run),
            "stamp": None if fusion_run is None else cache.file_stamp(Path(fusion_run)),
        },
        "readings": {
            **common,
            "sizes": with_droplet("readings"),
            "readings": None if readings in (True, False) else [list(r) for r in readings],
        },
    }


def run_stage(ctx: Context, stage: str, o: dict[str, Any]) -> dict[str, Any]:
    """Run one stage: its record (status, options, result or the reason it failed)."""
    t0 = time.perf_counter()
    try:
        res = MODULES[stage].run(ctx, o)
        record = {"status": "ok", "options": o, "result": res}
    except Exception as exc:  # one failed stage never loses the others
        logger.warning("stage %s failed: %s", stage, exc)
        record = {
            "status": "failed",
            "options": o,
            "reason": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(limit=6),
        }
    record["wall_time_s"] = time.perf_counter() - t0
    return cache.save_result(ctx.out, stage, record)


def run_stages(
    ctx: Context, opts: dict[str, dict[str, Any]], chosen: list[str], force: bool
) -> dict[str, Any]:
    """Each stage's record: run, from its cache, or "not run"."""
    tracker = ctx.tracker
    results: dict[str, Any] = {}
    for stage in STAGES:
        o = opts[stage]
        if stage == "fusion":  # Young's rescaling uses the measured tension
            o["gamma_sim"] = measured_gamma(results.get("compression"), results.get("tension"))
        cached = cache.cached_result(ctx.out, stage, o)
        if stage not in chosen:
            if cached is not None:
                results[stage] = cached
            else:
                why = "not selected (--stages)" if stage != "readings" else "not asked (--readings)"
                results[stage] = {"status": "not run", "reason": why}
            continue
        if cached is not None and not force:
            results[stage] = cached
            tracker.add(work(stage, o["sizes"], o), message=f"{stage}: cached")
            continue
        tracker.stage = stage
        tracker.report(message=f"{stage}: starting")
        results[stage] = run_stage(ctx, stage, o)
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
    changed = {s: cache.settings_changed(out, s, opts[s]) for s in chosen}
    changed = {s: key for s, key in changed.items() if key is not None}
    if changed:
        which = ", ".join(f"{s} (its {key})" for s, key in changed.items())
        raise UserError(
            f"{out}: holds stages run with other settings: {which}",
            hint="pass force=True to run them again and replace them, or choose another folder",
            cli_hint="give --force to run them again and replace them, or choose another --out",
        )


def reproduce(
    out_dir: str | os.PathLike[str],
    *,
    mode: str = "quick",
    preset: str = "ectoderm",
    reading: str | None = None,
    stages: Sequence[str] | None = None,
    readings: bool | Sequence[tuple[str, str]] = False,
    cells: int | dict[str, int] | None = None,
    time_scale: float | None = None,
    seed: int = 1,
    compression_runs: Sequence[str | os.PathLike[str]] | None = None,
    fusion_run: str | os.PathLike[str] | None = None,
    force: bool = False,
    progress: Progress | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
) -> dict[str, Any]:
    """Run the reproduction's stages and write summary.json, report.md and report.html.

    Parameters
    ----------
    out_dir : path
        Output folder (created); stage caches, figures and the report go here.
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
    out = Path(out_dir)
    sizes = stage_sizes(mode, cells=cells, time_scale=time_scale)
    base = ModelParameters.from_dict({"preset": preset})
    params = base if reading is None else replace(base, active_scope=reading)
    chosen = list(stages) if stages is not None else list(DEFAULT_STAGES)
    if readings and "readings" not in chosen:
        chosen.append("readings")
    bad = [s for s in chosen if s not in STAGES]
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
    total = sum(work(s, opts[s]["sizes"], opts[s]) for s in chosen)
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
