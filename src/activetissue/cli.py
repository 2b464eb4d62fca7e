"""The ``activetissue`` command line: a thin layer over the package.

Every command states its units in ``--help``. A user mistake prints one line
(``activetissue: error: ...``) and exits with status 2; a run that becomes numerically
unstable exits with status 3 after keeping what it wrote.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from activetissue.errors import SimulationUnstable, UserError

UNITS = (
    "Units: length R (mean cell radius), time τ = b/K, force K·R; "
    "adhesion Γ, active_force σ and persistence_time p_t are dimensionless."
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def _progress_bar(total: int, quiet: bool, desc: str, unit: str = "step") -> Any:
    from tqdm import tqdm

    # delay: nothing is drawn for runs shorter than a couple of seconds
    return tqdm(
        total=total,
        desc=desc,
        unit=unit,
        disable=quiet,
        delay=2.0,
        dynamic_ncols=True,
        unit_scale=True,
        leave=False,
    )


def _progress(total: int, quiet: bool, desc: str) -> tuple[Callable[[int, int], None], Any]:
    bar = _progress_bar(total, quiet, desc)
    state = {"done": 0}

    def update(done: int, _total: int) -> None:
        bar.update(done - state["done"])
        state["done"] = done

    return update, bar


# -- droplet --------------------------------------------------------------------------
def _cmd_droplet(args: argparse.Namespace) -> int:
    from activetissue.protocols.droplet import prepare_droplet, save_droplet

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    bar = _progress_bar(int(args.max_rounding_time), args.quiet, "rounding", unit="τ")
    last = {"t": 0.0}

    def progress(t: float, _t_max: float) -> None:
        bar.update(int(t) - int(last["t"]))
        last["t"] = t

    with bar:
        tissue, report = prepare_droplet(
            args.cells,
            args.seed,
            radius_width=args.radius_width,
            radius_width_reading=args.radius_width_reading,
            max_rounding_time=args.max_rounding_time,
            progress=progress,
        )
    path = out / "droplet.gsd"
    save_droplet(path, tissue, report)
    if not args.quiet:
        state = (
            "rounded"
            if report.rounded
            else "stationary but not round: stuck"
            if report.stationary
            else "not stationary yet"
        )
        print(
            f"droplet: {args.cells} cells, seed {args.seed}, rounded for "
            f"{report.rounding_time:g} τ ({state}); hull asphericity "
            f"{report.asphericity_initial:.3f} -> {report.asphericity_final:.3f} (a ball of as "
            f"many points: {report.asphericity_ball:.3f}); wrote {path}"
        )
    return 0


# -- run ------------------------------------------------------------------------------
def _cmd_run(args: argparse.Namespace) -> int:
    from activetissue.io.config import load_run_config
    from activetissue.protocols.run import run_simulation

    config = load_run_config(args.config, args.set, args.seed)
    update, bar = _progress(config.steps, args.quiet, "run")
    with bar:
        record = run_simulation(config, args.out, resume=args.resume, progress=update)
    if not args.quiet:
        _print_run(record, Path(args.out))
    return 0


def _print_run(record: dict[str, Any], out: Path) -> None:
    print(
        f"run: {record['cells']} cells, {record['steps_done']} steps ({record['time']:g} τ), "
        f"seed {record['seed']}, {record['wall_time_s']:.1f} s "
        f"({record['particle_steps_per_s'] or 0:.3g} particle-steps/s); "
        f"wrote {out / 'trajectory.gsd'}"
    )


# -- analyze --------------------------------------------------------------------------
def _cmd_analyze(args: argparse.Namespace) -> int:
    from activetissue.analysis.glassy import format_summary
    from activetissue.protocols.analyze import analyze_path

    out = Path(args.out) if args.out else Path(args.path).with_suffix("").parent / "analysis"
    summary = analyze_path(
        args.path,
        out,
        frame_interval=args.frame_interval,
        length_unit=args.length_unit,
        radius=args.radius,
        skip=args.skip,
        min_track_length=args.min_track_length,
        min_lag=args.min_lag,
        formats=args.format,
        remove_rotation=args.remove_rotation,
        remove_drift=not args.keep_drift,
        duplicates=args.duplicates,
        drop_nan=args.drop_nan,
        seed=args.seed,
    )
    if not args.quiet:
        print(format_summary(summary))
        print(f"wrote {out / 'summary.json'}, {out / 'msd.csv'} and figures")
    return 0


# -- reproduce ------------------------------------------------------------------------
def _cmd_reproduce(args: argparse.Namespace) -> int:
    from activetissue.io.trajectory import read_frame
    from activetissue.model.state import Tissue
    from activetissue.protocols.droplet import prepare_droplet, save_droplet
    from activetissue.protocols.reproduction import READINGS, format_table, run_readings

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.droplet:
        pos, radii, _ = read_frame(args.droplet)
        droplet: Any = Tissue(pos, radii)
    else:
        # each reading rounds its own droplet (σ = 1, p_t = 0.1, Γ = 0.04, same reading)
        def droplet(params: Any) -> Tissue:
            from dataclasses import replace

            rounding = replace(params, adhesion=0.04, active_force=1.0, persistence_time=0.1)
            tissue, report = prepare_droplet(args.cells, args.seed, rounding=rounding)
            name = f"droplet-{params.active_scope}-{params.xi_normalization}.gsd"
            save_droplet(out / name, tissue, report)
            return tissue

    readings = READINGS
    if args.readings:
        readings = tuple(tuple(r.split(":", 1)) for r in args.readings.split(","))  # type: ignore[misc]
        for r in readings:
            if len(r) != 2:
                raise UserError(f"--readings: {':'.join(r)!r} is not SCOPE:XI")
    steps = round(args.time / 0.01)
    bar = _progress_bar(steps * len(readings), args.quiet, "readings")
    done = {"base": 0, "last": 0, "name": None}

    def progress(name: str, step: int, _total: int) -> None:
        if name != done["name"]:
            done["name"], done["base"] = name, done["base"] + done["last"]
        done["last"] = step
        bar.n = done["base"] + step
        bar.refresh()

    with bar:
        rows = run_readings(
            droplet,
            out,
            readings=readings,
            duration=args.time,
            skip=args.skip,
            seed=args.seed,
            renewal=args.renewal,
            progress=progress,
        )
    print(format_table(rows), end="")
    print(f"wrote {out / 'readings.md'} and {out / 'readings.json'}")
    return 0


# -- compression and fusion ------------------------------------------------------------
def _protocol_kwargs(func: Callable[..., Any], sets: list[str]) -> dict[str, Any]:
    """``--set`` overrides: ``model.KEY=...`` for the model, ``KEY=...`` for ``func``'s options."""
    import inspect

    from activetissue.io.config import parse_override
    from activetissue.model.parameters import ModelParameters

    allowed = {
        name
        for name, prm in inspect.signature(func).parameters.items()
        if prm.kind is inspect.Parameter.KEYWORD_ONLY
        and name not in ("progress", "parameters", "quiet", "resume")
    }
    model: dict[str, Any] = {}
    kwargs: dict[str, Any] = {}
    for text in sets:
        key, value = parse_override(text)
        if key.startswith("model."):
            model[key[len("model.") :]] = value
        elif key in allowed:
            kwargs[key] = value
        else:
            raise UserError(
                f"--set {key}: unknown key (model.* or one of {', '.join(sorted(allowed))})"
            )
    kwargs["parameters"] = ModelParameters.from_dict(model)
    return kwargs


def _status_bar(total: float, quiet: bool, desc: str, key: str, label: str) -> tuple[Any, Any]:
    bar = _progress_bar(round(total), quiet, desc, unit="τ")

    def progress(t: float, _total: float, status: dict[str, Any]) -> None:
        bar.n = round(t)
        value = status.get(key)
        if value is not None:
            bar.set_postfix_str(f"{label} {value:.3g}", refresh=False)
        bar.refresh()

    return progress, bar


def _print_summary(summary: dict[str, Any], keys: Sequence[str]) -> None:
    for key in keys:
        q = summary.get(key)
        if isinstance(q, dict) and "value" in q:
            err = q.get("error")
            err_s = f" ± {err:.2g}" if isinstance(err, int | float) else ""
            val = q["value"]
            val_s = f"{val:.4g}" if isinstance(val, int | float) else str(val)
            print(f"  {key}: {val_s}{err_s} {q.get('unit', '')}".rstrip())


def _cmd_compress(args: argparse.Namespace) -> int:
    from activetissue.protocols.compression import run_compression

    kwargs = _protocol_kwargs(run_compression, args.set)
    kwargs.setdefault("seed", args.seed)
    hold = float(kwargs.get("hold_time", 500.0))
    progress, bar = _status_bar(hold + 20.0, args.quiet, "compress", "force", "F")
    with bar:
        summary = run_compression(
            args.droplet, args.out, progress=progress, quiet=args.quiet, **kwargs
        )
    if not args.quiet:
        print(f"compression: wrote {Path(args.out) / 'summary.json'}, force.csv, force.png")
        _print_summary(summary, ("relaxation_time", "F_eq", "R1", "R2", "R3", "surface_tension"))
    return 0


def _cmd_fuse(args: argparse.Namespace) -> int:
    from activetissue.protocols.fusion import run_fusion

    kwargs = _protocol_kwargs(run_fusion, args.set)
    kwargs.setdefault("seed", args.seed)
    droplets = list(args.droplets or [])
    if len(droplets) not in (0, 2):
        raise UserError(f"--droplets: give two GSD files (or none), got {len(droplets)}")
    a, b = droplets if droplets else (None, None)
    duration = float(kwargs.get("duration", 1000.0))
    progress, bar = _status_bar(duration, args.quiet, "fuse", "aspect_ratio", "AR")
    with bar:
        summary = run_fusion(
            a, b, args.out, resume=args.resume, progress=progress, quiet=args.quiet, **kwargs
        )
    if not args.quiet:
        print(f"fusion: wrote {Path(args.out) / 'summary.json'}, aspect_ratio.csv and figures")
        _print_summary(summary, ("decay_time", "aspect_ratio_final", "rescaled_decay_time"))
    return 0


def _cmd_analyze_compression(args: argparse.Namespace) -> int:
    from activetissue.protocols.compression import analyze_compression_curve

    summary = analyze_compression_curve(
        args.csv,
        args.out,
        R1=args.R1,
        R2=args.R2,
        length_unit=args.length_unit,
        time_unit=args.time_unit,
        force_unit=args.force_unit,
        aggregate_radius=args.aggregate_radius,
        poisson_ratio=args.poisson_ratio,
    )
    print(f"tensiometer curve: wrote {Path(args.out) / 'summary.json'}")
    _print_summary(summary, ("relaxation_time", "F_eq", "surface_tension", "young_modulus"))
    return 0


def _cmd_analyze_fusion(args: argparse.Namespace) -> int:
    from activetissue.protocols.fusion import analyze_fusion_movie

    summary = analyze_fusion_movie(
        args.movie,
        args.out,
        pixel_size=args.pixel_size,
        frame_interval=args.frame_interval,
        sigma=args.sigma,
        polarity=args.polarity,
    )
    print(f"fusion movie: wrote {Path(args.out) / 'summary.json'}, aspect_ratio.csv, figures")
    _print_summary(summary, ("decay_time", "aspect_ratio_final"))
    return 0


# -- sweeps ---------------------------------------------------------------------------
def _cmd_sweep(args: argparse.Namespace) -> int:
    from activetissue.sweep.execute import run_sweep

    store = run_sweep(
        args.sweep,
        args.out,
        scheduler=args.scheduler,
        workers=args.workers,
        resume=args.resume,
        progress=not args.quiet,
        resolution=args.resolution,
    )
    if not args.quiet:
        print(f"sweep: results in {store}")
    return 0


def _cmd_phase_diagram(args: argparse.Namespace) -> int:
    from activetissue.sweep.phase import phase_diagram

    paths = phase_diagram(
        args.dir,
        x=args.x,
        y=args.y,
        color=args.color,
        out=args.out,
        formats=tuple(args.format.split(",")),
    )
    for path in paths:
        print(f"wrote {path}")
    return 0


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from activetissue.sweep.calibrate import calibrate
    from activetissue.units import to_unit

    result = calibrate(
        tracks=args.tracks,
        frame_interval=args.frame_interval,
        length_unit=args.length_unit,
        radius=args.radius,
        D=args.D,
        D_error=args.D_error,
        t_c=args.t_c,
        phi=args.phi,
        t_c_min_lag=args.min_lag,
        skip=args.skip,
        tissue=args.tissue,
        time_unit=None if args.time_unit is None else to_unit(args.time_unit, "s", what="time"),
        sweep_dir=args.sweep,
        out_dir=args.out,
        refine=not args.no_refine,
        seeds=args.seeds,
        scheduler=args.scheduler,
        workers=args.workers,
        progress=not args.quiet,
    )
    if args.quiet:  # the table is the result; --quiet only silences progress
        from activetissue.sweep.report import format_calibration

        print(format_calibration(result))
    print(f"calibration: wrote {Path(args.out) / 'calibration.json'}, .txt and .png")
    return 0


def _cmd_sensitivity(args: argparse.Namespace) -> int:
    from activetissue.io.config import parse_override
    from activetissue.sweep.sensitivity import sensitivity

    at: dict[str, float | str] = {}
    for item in filter(None, (args.at or "").split(",")):
        key, value = parse_override(item)
        key = key.removeprefix("model.")  # the keys are model keys, with or without the prefix
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            raise UserError(f"--at {key}: expected a number or a reading, got {value!r}")
        at[key] = value if isinstance(value, str) else float(value)
    run = {}
    if args.cells:
        run["cells"] = args.cells
    if args.duration:
        run["duration"] = args.duration
    result = sensitivity(
        at or None,
        seeds=args.seeds,
        step=args.step,
        out_dir=args.out,
        run=run or None,
        scheduler=args.scheduler,
        workers=args.workers,
        progress=not args.quiet,
    )
    if args.quiet:  # the table is the result; --quiet only silences progress
        from activetissue.sweep.report import format_sensitivity

        print(format_sensitivity(result))
    return 0


# -- demo -----------------------------------------------------------------------------
def _cmd_demo(args: argparse.Namespace) -> int:
    from activetissue.io.jsonio import write_json
    from activetissue.protocols.demo import format_demo, run_demo

    bars: dict[str, Any] = {}
    done: dict[str, int] = {}

    def progress(stage: str, k: int, total: int) -> None:
        if stage not in bars:
            for bar in bars.values():
                bar.close()
            unit = "τ" if stage == "rounding" else "step"
            bars[stage] = _progress_bar(total, args.quiet, stage, unit=unit)
            done[stage] = 0
        bars[stage].update(k - done[stage])
        done[stage] = k

    if not args.quiet:
        print(
            f"demo: a droplet of {args.cells} cells (seed {args.seed}) at the "
            f"{args.preset} preset for {args.time:g} τ"
        )
    try:
        result = run_demo(
            args.out,
            cells=args.cells,
            time=args.time,
            seed=args.seed,
            preset=args.preset,
            progress=progress,
        )
    finally:
        for bar in bars.values():
            bar.close()
    write_json(Path(args.out) / "demo.json", result)
    _print_run(result["record"], Path(args.out) / "run")
    print(format_demo(result))
    print(f"demo: analysis in {Path(args.out) / 'analysis'} (summary.json, msd.csv, figures)")
    return 0


# -- parser ---------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="activetissue",
        description="Active adhesive sphere model of 3D embryonic tissue. " + UNITS,
    )
    from activetissue import __version__

    parser.add_argument("--version", action="version", version=f"activetissue {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser(
        "droplet",
        help="prepare a rounded droplet (DIR/droplet.gsd)",
        description="Random cube at packing fraction 1, FIRE minimisation, "
        "rounding with σ = 1, p_t = 0.1, Γ = 0.04 (free boundary). " + UNITS,
    )
    p.add_argument("--cells", type=int, default=1000, help="number of cells N (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--radius-width",
        type=float,
        default=0.1,
        help="width of the triangular radius distribution, in R (default 0.1)",
    )
    p.add_argument(
        "--radius-width-reading",
        choices=["full", "half"],
        default="full",
        help="width as full width (support 1±0.05, default) or half-width",
    )
    p.add_argument(
        "--max-rounding-time",
        type=float,
        default=300.0,
        help="longest rounding stage, in τ (default 300; it stops once stationary, after 100)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_droplet)

    p = sub.add_parser(
        "run",
        help="run the model from a TOML configuration",
        description="Run the model (explicit Euler, dt in τ) from the last frame "
        "of the configuration's initial GSD file; writes DIR/trajectory.gsd, "
        "DIR/checkpoint.npz and DIR/run.json. " + UNITS,
    )
    p.add_argument("config", help="run configuration (TOML)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=int, default=None, help="override the configuration's seed")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a key, e.g. model.active_force=0.5 (repeatable)",
    )
    p.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser(
        "demo",
        help="prepare a droplet and run it at the calibrated ectoderm preset",
        description="Prepare a droplet, run it at a calibrated preset (default ectoderm) and "
        "print D, α, t_c, τ* and φ in natural and physical units beside the experiment. " + UNITS,
    )
    p.add_argument("--out", default="demo", help="output folder (default ./demo)")
    p.add_argument("--cells", type=int, default=1000, help="number of cells (default 1000)")
    p.add_argument(
        "--time", type=float, default=420.0, help="run length in τ, 20 τ transient included (420)"
    )
    p.add_argument(
        "--preset", default="ectoderm", help="parameter preset: ectoderm, mesendoderm, paper"
    )
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_demo)

    _add_analyze(sub)
    _add_reproduce(sub)
    _add_assays(sub)
    _add_sweeps(sub)
    from activetissue.cli_imaging import add_parsers as _add_imaging

    _add_imaging(sub)
    return parser


def _add_cluster_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scheduler",
        default=None,
        help="dask scheduler: tcp://host:8786, 'slurm', 'serial' (default: a local "
        "cluster on 127.0.0.1, one worker per core)",
    )
    p.add_argument("--workers", type=int, default=None, help="local workers (default: cores)")


def _add_sweeps(sub: Any) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a parameter sweep (TOML) on dask into a resumable result store",
        description="Expand the sweep file's axes (lists or {start, stop, num} ranges of any "
        "model key) × seeds, run each point from its droplet and store D, α, t_c, τ*, φ, max "
        "overlap, stability and wall time per (point, seed) as each run finishes. " + UNITS,
    )
    p.add_argument("sweep", help="sweep file (TOML), e.g. examples/sweeps/fig3b.toml")
    p.add_argument("--out", required=True, help="result folder")
    p.add_argument("--resume", action="store_true", help="skip points already finished")
    p.add_argument("--resolution", default=None, help="'full' applies the file's [full] table")
    _add_cluster_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser(
        "phase-diagram",
        help="colour maps of log10 D and φ over two sweep axes with the paper's constraints",
        description="Colour map of an observable (D on a log scale, phi, tau_star, alpha) over "
        "two axes of a finished sweep, with the experimental constraint regions hatched, the "
        "jamming line D = 1e-4 R²/τ, unstable points marked and the paper's best fits.",
    )
    p.add_argument("dir", help="sweep result folder")
    p.add_argument("--x", required=True, help="x axis, e.g. model.active_force or sigma")
    p.add_argument("--y", required=True, help="y axis, e.g. model.persistence_time or p_t")
    p.add_argument("--color", default="D", help="D, phi, or 'D,phi' (default D)")
    p.add_argument("--out", default=None, help="output folder (default: the sweep folder)")
    p.add_argument("--format", default="png", help="figure formats, e.g. png,pdf")
    p.set_defaults(func=_cmd_phase_diagram)

    p = sub.add_parser(
        "calibrate",
        help="fit (Γ, σ, p_t) and the time unit τ to a tissue's tracks or measured D, t_c, φ",
        description="Measure D (µm²/min), t_c (min) and φ of a tissue from its tracks (or take "
        "them as given, or --tissue ectoderm/mesendoderm for the paper's), match τ* = D t_c/R² "
        "and φ on a sweep's grid, refine with simulations near the optimum, and report the "
        "parameters with τ in seconds beside the paper's Table 1.",
    )
    p.add_argument("--tracks", default=None, help="track table (CSV/Parquet/TrackMate)")
    p.add_argument("--frame-interval", default=None, help="e.g. 2min")
    p.add_argument("--length-unit", default=None, help="e.g. um")
    p.add_argument("--radius", default=None, help="mean cell radius R, e.g. 8um")
    p.add_argument("--D", type=float, default=None, help="measured D in µm²/min")
    p.add_argument("--D-error", type=float, default=None, help="error of D in µm²/min")
    p.add_argument("--t-c", dest="t_c", default=None, help="measured crossover time, e.g. 20min")
    p.add_argument("--phi", type=float, default=None, help="measured packing fraction")
    p.add_argument("--min-lag", default=None, help="smallest lag for the α₂ peak, e.g. 5min")
    p.add_argument("--skip", default=None, help="initial time of the tracks discarded")
    p.add_argument(
        "--tissue",
        choices=["ectoderm", "mesendoderm"],
        default=None,
        help="use the paper's measured values for this tissue",
    )
    p.add_argument(
        "--time-unit",
        default=None,
        help="τ if known, e.g. 78s (a bare number is in s): D_sim = D τ / R² becomes a third "
        "target, as the paper calibrates mesendoderm with the ectoderm's τ",
    )
    p.add_argument("--sweep", required=True, help="finished sweep folder to calibrate on")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--no-refine", action="store_true", help="grid stage only")
    p.add_argument("--seeds", type=int, default=3, help="seeds per refinement point (3)")
    _add_cluster_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_calibrate)

    p = sub.add_parser(
        "sensitivity",
        help="(∂O/∂x)(x/O) of D and φ at a point, beside the paper's SI table",
        description="Central differences of D and φ in each parameter over several seeds, "
        "with error bars from the seed scatter.",
    )
    p.add_argument(
        "--at",
        default=None,
        help="model.adhesion=0.04,model.active_force=0.7,model.persistence_time=0.04"
        "[,model.active_scope=per_pair] (default: the ectoderm preset)",
    )
    p.add_argument("--seeds", type=int, default=4, help="seeds per point (4)")
    p.add_argument("--step", type=float, default=0.1, help="relative step (0.1)")
    p.add_argument("--cells", type=int, default=None, help="droplet size of the runs")
    p.add_argument("--duration", type=float, default=None, help="run length of the runs, τ")
    p.add_argument("--out", default=None, help="output folder")
    _add_cluster_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sensitivity)


def _add_assays(sub: Any) -> None:
    set_help = "override a key: model.KEY=VALUE or a protocol option KEY=VALUE (repeatable)"
    p = sub.add_parser(
        "compress",
        help="tissue surface tensiometer: compress a droplet between plates, fit the relaxation",
        description="Two lattice walls; the top one moves down at wall_speed (R/τ) until the "
        "droplet's z-extent is reduced by strain × its z-radius, then holds for hold_time "
        "(τ). Writes force.csv (force in K·R), trajectory.gsd, summary.json (τ_r, F_eq, R1, "
        "R2, R3, surface tension, also in min, µm and dyn/cm) and force.png. Options: "
        "--set strain=0.1, --set hold_time=500, --set wall_law=harmonic, ... " + UNITS,
    )
    p.add_argument("--droplet", required=True, help="droplet GSD file")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=set_help)
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_compress)

    p = sub.add_parser(
        "fuse",
        help="fusion of two droplets: aspect ratio over time and its decay time",
        description="Place two droplets so their outer radii overlap by `overlap` (R), run, "
        "and measure the aspect ratio of the 3D convex hull of the centres (and its 2D "
        "projection) every measure_every τ; fit AR(t) = AR_∞ + A exp(−t/τ_f) and rescale τ_f "
        "to minutes by Young's relation. Long runs checkpoint; --resume continues. "
        "Options: --set duration=5000, --set plateau_stop=true, ... " + UNITS,
    )
    p.add_argument(
        "--droplets",
        nargs="*",
        default=None,
        metavar="GSD",
        help="two droplet files (default: prepared on the fly)",
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=set_help)
    p.add_argument("--resume", action="store_true", help="continue from the checkpoint in --out")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_fuse)

    p = sub.add_parser(
        "analyze-compression",
        help="fit a measured tensiometer curve (CSV of time and force)",
        description="Relaxation fit F(t) = F_eq + A exp(−t/τ_r) after the plate stops, "
        "surface tension by the modified Laplace law F_eq/(π R1²) = (1/R2 − 1/R1) γ, and "
        "Young's modulus from the initial compression (Hertz).",
    )
    p.add_argument("csv", help="CSV with time and force columns (and plate displacement)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--R1", default=None, help="equatorial radius, e.g. 150um")
    p.add_argument("--R2", default=None, help="radius of curvature at the equator, e.g. 170um")
    p.add_argument("--length-unit", default="um", help="unit of lengths in the CSV (um)")
    p.add_argument("--time-unit", default="s", help="unit of the time column (s)")
    p.add_argument("--force-unit", default="dyn", help="unit of the force column (dyn)")
    p.add_argument("--aggregate-radius", default=None, help="aggregate radius for Hertz")
    p.add_argument("--poisson-ratio", type=float, default=0.5, help="Poisson ratio (0.5)")
    p.set_defaults(func=_cmd_analyze_compression)

    p = sub.add_parser(
        "analyze-fusion",
        help="aspect ratio of fusing aggregates in a 2D TIFF movie",
        description="Segment the aggregate in each frame (Gaussian smoothing, Otsu threshold, "
        "largest component, holes filled), take its convex hull, measure the aspect ratio "
        "and fit AR(t) = AR_∞ + A exp(−t/τ_f).",
    )
    p.add_argument("movie", help="TIFF stack (frames × height × width)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--pixel-size", required=True, help="pixel size, e.g. 0.86um")
    p.add_argument("--frame-interval", required=True, help="time between frames, e.g. 2min")
    p.add_argument("--sigma", type=float, default=2.0, help="Gaussian smoothing, pixels (2)")
    p.add_argument(
        "--polarity",
        choices=["auto", "bright", "dark"],
        default="auto",
        help="aggregate brighter or darker than the background (auto)",
    )
    p.set_defaults(func=_cmd_analyze_fusion)


def _add_analyze(sub: Any) -> None:
    p = sub.add_parser(
        "analyze",
        help="glassy dynamics and structure of a trajectory or of cell tracks",
        description="MSD, α, D, non-Gaussian parameter α₂, crossover time t_c, "
        "τ* = D t_c / R², caging events and, for simulations, g(r) and packing "
        "fraction φ. PATH is a GSD trajectory (units R and τ) or a track table "
        "(CSV/Parquet with trackpy columns particle, frame, x, y[, z]; TrackMate "
        "CSV or XML), whose units are given with --frame-interval and "
        "--length-unit or read from the file. " + UNITS,
    )
    p.add_argument("path", help="trajectory.gsd, tracks.csv, tracks.parquet or TrackMate .xml")
    p.add_argument("--out", default=None, help="output folder (default: PATH's folder/analysis)")
    p.add_argument(
        "--frame-interval", default=None, help="time between frames of tracks, e.g. 2min"
    )
    p.add_argument("--length-unit", default=None, help="unit of track positions, e.g. um")
    p.add_argument(
        "--radius", default=None, help="mean cell radius R for τ*, e.g. 8um (simulations: 1)"
    )
    p.add_argument(
        "--skip",
        default=None,
        help="initial time discarded, e.g. 20 or 10min: τ for simulations, else the tracks' "
        "time unit (default: the 20 τ transient for simulations, 0 for track tables)",
    )
    p.add_argument(
        "--min-track-length",
        default="10",
        help="shortest track kept, in frames (default 10; the number dropped is reported)",
    )
    p.add_argument(
        "--min-lag",
        default=None,
        help="smallest lag for the peak of α₂, to skip short-lag artefacts (time unit)",
    )
    p.add_argument("--format", default="png", help="figure formats, e.g. png,svg,pdf")
    p.add_argument(
        "--remove-rotation",
        action="store_true",
        help="remove rigid rotation of the explant (Kabsch fit per frame)",
    )
    p.add_argument("--keep-drift", action="store_true", help="do not subtract centre-of-mass drift")
    p.add_argument(
        "--duplicates",
        choices=["error", "first", "mean"],
        default="error",
        help="duplicate (particle, frame) rows: error (default), keep the first, or average",
    )
    p.add_argument("--drop-nan", action="store_true", help="drop rows with NaN positions")
    p.add_argument("--seed", type=int, default=0, help="seed of the bootstrap (default 0)")
    p.add_argument("--quiet", action="store_true", help="no summary")
    p.set_defaults(func=_cmd_analyze)


def _add_reproduce(sub: Any) -> None:
    p = sub.add_parser(
        "reproduce",
        help="run the best fit under every reading of the model, beside the paper",
        description="Run the paper's ectoderm best fit (Γ 0.04, σ 0.88, p_t 0.07) "
        "under each reading (active_scope × xi_normalization) from one droplet, "
        "analyse each like the paper and tabulate D, α, t_c, τ*, φ and the "
        "structure beside the paper's values. " + UNITS,
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--droplet", default=None, help="start from this GSD file (default: prepare)")
    p.add_argument(
        "--cells", type=int, default=1000, help="droplet size; each reading rounds its own (1000)"
    )
    p.add_argument("--time", type=float, default=520.0, help="run length in τ (default 520)")
    p.add_argument("--skip", type=float, default=20.0, help="transient discarded, in τ (20)")
    p.add_argument(
        "--readings",
        default=None,
        help="comma-separated SCOPE:XI pairs, e.g. per_pair:chi,per_cell:chi (default: all six)",
    )
    p.add_argument("--renewal", choices=["deterministic", "poisson"], default="deterministic")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_reproduce)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help, --version or a one-line usage error
        return int(exc.code or 0)
    try:
        return int(args.func(args))
    except UserError as exc:
        print(f"activetissue: error: {exc}", file=sys.stderr)
        return 2
    except SimulationUnstable as exc:
        print(f"activetissue: {exc} (frames written so far are kept)", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("activetissue: interrupted (a run continues with --resume)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
