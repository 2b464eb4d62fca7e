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
        state = "rounded" if report.rounded else "not stationary yet"
        print(
            f"droplet: {args.cells} cells, seed {args.seed}, rounded for "
            f"{report.rounding_time:g} τ ({state}); hull asphericity "
            f"{report.asphericity_initial:.3f} -> {report.asphericity_final:.3f}; wrote {path}"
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
    from activetissue.analysis.pipeline import analyze_path, format_summary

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
        droplet = Tissue(pos, radii)
    else:
        droplet, report = prepare_droplet(args.cells, args.seed)
        save_droplet(out / "droplet.gsd", droplet, report)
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


# -- demo -----------------------------------------------------------------------------
def _cmd_demo(args: argparse.Namespace) -> int:
    from activetissue.io.config import RunConfig
    from activetissue.model.parameters import ModelParameters
    from activetissue.protocols.droplet import prepare_droplet, save_droplet
    from activetissue.protocols.run import run_simulation

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if not args.quiet:
        print(f"demo: preparing a droplet of {args.cells} cells (seed {args.seed})")
    tissue, report = prepare_droplet(args.cells, args.seed)
    save_droplet(out / "droplet.gsd", tissue, report)
    steps = round(args.time / 0.01)
    config = RunConfig(
        initial=str(out / "droplet.gsd"),
        steps=steps,
        dt=0.01,
        output_every=100,
        checkpoint_every=steps,
        seed=args.seed,
        model=ModelParameters(adhesion=0.04, active_force=0.88, persistence_time=0.07),
    )
    if not args.quiet:
        print(f"demo: running {args.time:g} τ at the ectoderm best fit (Γ 0.04, σ 0.88, p_t 0.07)")
    update, bar = _progress(config.steps, args.quiet, "run")
    with bar:
        record = run_simulation(config, out / "run", tissue=tissue, progress=update)
    _print_run(record, out / "run")
    from activetissue.analysis.pipeline import analyze_path, format_summary

    summary = analyze_path(out / "run" / "trajectory.gsd", out / "analysis", skip=20.0)
    print(format_summary(summary))
    print(f"demo: analysis in {out / 'analysis'} (summary.json, msd.csv, figures)")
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
        default=50.0,
        help="longest rounding stage, in τ (default 50)",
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
        help="prepare a small droplet and run it at the best fit",
        description="Prepare a droplet and run it at the paper's ectoderm best "
        "fit (Γ = 0.04, σ = 0.88, p_t = 0.07), then summarise. " + UNITS,
    )
    p.add_argument("--out", default="demo", help="output folder (default ./demo)")
    p.add_argument("--cells", type=int, default=400, help="number of cells (default 400)")
    p.add_argument("--time", type=float, default=200.0, help="run length in τ (default 200)")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_demo)

    _add_analyze(sub)
    _add_reproduce(sub)
    return parser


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
        default="20",
        help="initial time discarded: τ for simulations, else the tracks' time unit (20)",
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
    p.add_argument("--cells", type=int, default=1000, help="droplet size if prepared (1000)")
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
