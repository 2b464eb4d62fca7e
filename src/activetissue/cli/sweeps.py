"""Sweep commands: sweep, phase, calibrate, sensitivity (dask; local cluster by default)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from activetissue.cli._common import (
    UNITS,
    Outputs,
    add_cluster_options,
    add_outputs,
    options_help,
    read_settings,
)
from activetissue.errors import UserError
from activetissue.sweep.calibration_options import CalibrationOptions
from activetissue.sweep.sensitivity_options import SensitivityOptions

# The defaults of sweep.sensitivity.DEFAULT_RUN, stated in --help without importing it (it
# costs pandas); tests/cli/test_help.py checks that they agree.
SENSITIVITY_CELLS = 1000
SENSITIVITY_DURATION = 520.0
SWEEP_FILES = ("rows",)
CALIBRATION_FILES = ("calibration.json", "calibration.txt", "calibration.png", "preset.toml")
SENSITIVITY_FILES = ("sensitivity.json", "sensitivity.txt")
REUSED = (
    "; the runs already in the folder are kept and reused, as an interrupted run's are (other "
    "targets or another point belong in another folder)"
)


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


def _sweep_rows(folder: Path) -> list[str]:
    """["rows"] when the folder holds a run's row: the rule the sweep itself refuses by."""
    from activetissue.sweep.store import row_files

    return ["rows"] if row_files(folder) else []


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


CALIBRATE_FLAGS = {
    "sweep_dir": "--sweep",
    "grid": "--grid",
    "refine": "--refine",
    "seeds": "--seeds",
}
"""The ``calibrate`` flag of each calibration option (the targets' flags are their names)."""


def _default(options: type, name: str) -> Any:
    """The default of an option, as ``--help`` states it."""
    return options.__dataclass_fields__[name].default


def _calibrate_epilog() -> str:
    """Every ``--set`` key of ``calibrate``: the targets, then how they are matched."""
    from activetissue.sweep.targets import CalibrationTargets  # reads the paper's values

    return options_help(CalibrationTargets, CalibrationOptions, model_keys=False)


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from activetissue.sweep.calibrate import calibrate
    from activetissue.sweep.targets import CalibrationTargets

    flags = {
        "tracks": args.tracks,
        "frame_interval": args.frame_interval,
        "length_unit": args.length_unit,
        "radius": args.radius,
        "D": args.D,
        "D_error": args.D_error,
        "t_c": args.t_c,
        "phi": args.phi,
        "t_c_min_lag": args.min_lag,
        "skip": args.skip,
        "tissue": args.tissue,
        "time_unit": args.time_unit,
        **{key: getattr(args, key) for key in CALIBRATE_FLAGS},
    }
    keys = (CalibrationTargets, CalibrationOptions)
    (targets, options), _ = read_settings(keys, args.set, flags, CALIBRATE_FLAGS)
    try:
        result = calibrate(
            targets,
            options,
            out_dir=args.out,
            scheduler=args.scheduler,
            workers=args.workers,
            progress=not args.quiet,
        )
    except UserError as exc:
        if exc.cli_hint is None:
            raise
        # A repair that `analyze` offers as a flag (--drop-nan, ...): calibrate has none.
        raise UserError(
            exc.message,
            cli_hint="calibrate reads a track table as it is: repair it, or analyse it with "
            "`activetissue analyze` (which can) and give its D and t_c as --D and --t-c",
        ) from None
    from activetissue.sweep.report import format_calibration

    print(format_calibration(result))  # the table is the result; --quiet silences progress
    out = Path(args.out)
    print(f"calibration: wrote {out / 'calibration.json'}, .txt and .png")
    if result["preset"] is not None:
        print(
            f"preset: wrote {result['preset']}; use it as --set model.preset={result['preset']} "
            f"or `activetissue predict {result['preset']} --out predictions`"
        )
    return 0


SENSITIVITY_FLAGS = {"seeds": "--seeds", "step": "--step"}
"""The ``sensitivity`` flag of each sensitivity option."""


def _cmd_sensitivity(args: argparse.Namespace) -> int:
    from activetissue.options import parse_override
    from activetissue.sweep.sensitivity import sensitivity

    at: dict[str, float | str] = {}
    if args.preset is not None:  # the preset's point and reading; --at overrides them
        from activetissue.presets import load_preset

        at.update(load_preset(args.preset).model)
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
    flags = {key: getattr(args, key) for key in SENSITIVITY_FLAGS}
    options, _ = read_settings(SensitivityOptions, args.set, flags, SENSITIVITY_FLAGS)
    result = sensitivity(
        at or None,
        options,
        out_dir=args.out,
        run=run or None,
        scheduler=args.scheduler,
        workers=args.workers,
        progress=not args.quiet,
    )
    from activetissue.sweep.report import format_sensitivity

    print(format_sensitivity(result))  # the table is the result; --quiet silences progress
    return 0


def add_parsers(sub: Any) -> None:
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
    # No --force: a sweep store is only ever extended (--resume); a new sweep needs a new folder.
    add_outputs(
        p,
        lambda a: Outputs(Path(a.out), SWEEP_FILES, resume_from="rows", holds=_sweep_rows),
        force=None,
    )
    add_cluster_options(p)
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
    p.add_argument("--format", default="png", help="figure formats, e.g. png,pdf (default png)")
    p.set_defaults(func=_cmd_phase_diagram)

    p = sub.add_parser(
        "calibrate",
        help="fit (Γ, σ, p_t) and the time unit τ to a tissue's tracks or measured D, t_c, φ",
        description="Measure D (µm²/min), t_c (min) and φ of a tissue from its tracks (or take "
        "them as given, or --tissue ectoderm/mesendoderm for the paper's), match τ* = D t_c/R² "
        "and φ on the calibration grid shipped with activetissue (seconds; or on a sweep "
        "of your own, --sweep), optionally refine with simulations near the optimum "
        "(--refine), and report the parameters with τ in seconds beside the paper's Table 1. "
        "Writes calibration.json, .txt, .png and preset.toml, a preset file every command "
        "takes (--set model.preset=DIR/preset.toml; activetissue predict DIR/preset.toml). "
        "Every target, and every setting of how it is matched, is also a --set key (listed "
        "below, with its unit).",
        epilog_factory=_calibrate_epilog,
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
        help="τ if known, e.g. 3.7s (a bare number is in s): D_sim = D τ / R² becomes a "
        "third target, as the paper calibrates mesendoderm with the ectoderm's τ (default: "
        "τ is fitted)",
    )
    p.add_argument(
        "--sweep",
        dest="sweep_dir",
        default=None,
        help="finished sweep folder to calibrate on (default: the calibration grid shipped "
        "with activetissue)",
    )
    p.add_argument(
        "--grid",
        default=None,
        help="a calibration grid file (tools/build_calibration_grid.py) in place of the "
        "shipped one",
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--refine",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="refine with simulations near the grid's optimum and verify it at the grid's "
        "run size (default: with --sweep, yes; on a grid, no: the shipped grid's runs take "
        "hours)",
    )
    p.add_argument(
        "--seeds",
        type=int,
        default=None,
        help="seeds per refinement point and of the verification (default "
        f"{_default(CalibrationOptions, 'seeds')})",
    )
    add_outputs(
        p,
        lambda a: Outputs(Path(a.out), CALIBRATION_FILES),
        force="calibrate again into a folder that holds a calibration (refused without it): "
        "calibration.json, .txt and .png are replaced" + REUSED,
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any key below, e.g. D_error=0.05, alpha_range=[0.8,1.2], "
        'constraints={D_min=1e-5}, fit=["active_force"], max_rounds=3 (repeatable); a key '
        "may not be given by its flag as well",
    )
    add_cluster_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_calibrate)

    p = sub.add_parser(
        "sensitivity",
        help="(∂O/∂x)(x/O) of D and φ at a point, beside the paper's SI table",
        description="Central differences of D and φ in Γ, σ and p_t at a point, over several "
        "seeds, with error bars from the seed scatter; by default at the ectoderm preset, "
        "4 seeds, steps of ±10 %, runs of 1000 cells for 520 τ (20 τ transient included), "
        "the paper's. Every setting of the design is also a --set key (listed below). " + UNITS,
        epilog_factory=lambda: options_help(SensitivityOptions, model_keys=False),
    )
    p.add_argument(
        "--at",
        default=None,
        help="model.adhesion=0.04,model.active_force=0.7,model.persistence_time=0.04"
        "[,model.active_scope=per_pair] (default: Γ, σ and p_t of the ectoderm preset, under "
        "the default reading)",
    )
    p.add_argument(
        "--preset",
        default=None,
        help="a preset (a name or a preset file) whose point and reading --at starts from",
    )
    p.add_argument(
        "--seeds",
        type=int,
        default=None,
        help=f"seeds per point (default {_default(SensitivityOptions, 'seeds')})",
    )
    p.add_argument(
        "--step",
        type=float,
        default=None,
        help=f"relative step h: x(1 ± h) (default {_default(SensitivityOptions, 'step'):g})",
    )
    p.add_argument(
        "--cells",
        type=int,
        default=None,
        help=f"droplet size of the runs (default {SENSITIVITY_CELLS}, the paper's)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        help=f"run length, τ (default {SENSITIVITY_DURATION:g}, 20 τ transient included)",
    )
    p.add_argument(
        "--out",
        default=None,
        help="output folder for the runs, sensitivity.json and .txt (default: a temporary "
        "folder, deleted afterwards; the table is printed either way)",
    )
    add_outputs(
        p,
        lambda a: Outputs(Path(a.out or "."), SENSITIVITY_FILES if a.out else ()),
        force="write into an --out that holds sensitivities (refused without it): "
        "sensitivity.json and .txt are replaced" + REUSED,
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help='any key below, e.g. parameters=["active_force"], droplets=2 (repeatable); a key '
        "may not be given by its flag as well",
    )
    add_cluster_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sensitivity)
