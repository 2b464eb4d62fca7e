"""Commands that prepare and run droplets: demo (listed first: the place to start), droplet, run."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

from activetissue.cli._common import (
    UNITS,
    Outputs,
    ProgressBar,
    add_outputs,
    print_run,
    run_config_help,
)
from activetissue.errors import UserError

# What each command writes in its folder: a folder that holds any of these is refused
# without --force (or --resume).
DEMO_FILES = ("demo.json", "droplet.gsd", "run", "analysis")
RUN_FILES = ("run.json", "trajectory.gsd", "checkpoint.npz")


def _cmd_droplet(args: argparse.Namespace) -> int:
    from activetissue.assays.droplet import prepare_droplet, save_droplet

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a folder")
    parent = next(p for p in (out, *out.absolute().parents) if p.exists())
    if not os.access(parent, os.W_OK):
        raise UserError(f"--out {out}: {parent} is not writable")
    # The folder is made once the droplet is: a rejected argument leaves nothing behind.
    rounding = None
    if args.shape == "ball":  # round already: its surface settles under the preset
        from activetissue.model.parameters import ModelParameters

        rounding = ModelParameters.from_dict({"preset": args.preset})
    elif args.preset is not None:
        raise UserError("--preset: a cube is rounded under the paper's rounding parameters")
    with ProgressBar("rounding", args.quiet) as progress:
        tissue, report = prepare_droplet(
            args.cells,
            args.seed,
            radius_width=args.radius_width,
            radius_width_reading=args.radius_width_reading,
            initial_shape=args.shape,
            rounding=rounding,
            max_rounding_time=args.max_rounding_time,
            progress=progress,
        )
    out.mkdir(parents=True, exist_ok=True)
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


def _cmd_run(args: argparse.Namespace) -> int:
    from activetissue.assays.run import run_simulation
    from activetissue.io.config import load_run_config

    config = load_run_config(args.config, args.set, args.seed)
    with ProgressBar("run", args.quiet) as progress:
        record = run_simulation(config, args.out, resume=args.resume, progress=progress)
    if not args.quiet:
        print_run(record, Path(args.out))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from activetissue.io.jsonio import write_json
    from activetissue.reproduce.demo import format_demo, run_demo

    bars: dict[str, Any] = {}

    def progress(stage: str, k: int, total: int) -> None:
        if stage not in bars:
            for bar in bars.values():
                bar.close()
            bars[stage] = ProgressBar(
                stage, args.quiet, unit="τ" if stage == "rounding" else "step"
            )
        bars[stage](k, total)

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
    print_run(result["record"], Path(args.out) / "run")
    print(format_demo(result))
    print(f"demo: analysis in {Path(args.out) / 'analysis'} (summary.json, msd.csv, figures)")
    return 0


def add_parsers(sub: Any) -> None:
    p = sub.add_parser(
        "demo",
        help="start here: prepare a droplet, run it at the calibrated ectoderm preset and "
        "compare D, α, t_c, τ* and φ with the experiment",
        description="Prepare a droplet, run it at a calibrated preset (default ectoderm) and "
        "print D, α, t_c, τ* and φ in natural and physical units beside the experiment. " + UNITS,
    )
    p.add_argument("--out", default="demo", help="output folder (default ./demo)")
    p.add_argument("--cells", type=int, default=1000, help="number of cells (default 1000)")
    p.add_argument(
        "--time",
        type=float,
        default=420.0,
        help="run length in τ, the 20 τ transient included (default 420)",
    )
    p.add_argument(
        "--preset",
        default="ectoderm",
        help="parameter preset: ectoderm (default), mesendoderm, paper",
    )
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    add_outputs(p, lambda a: Outputs(Path(a.out), DEMO_FILES))
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_demo)

    p = sub.add_parser(
        "droplet",
        help="prepare a rounded droplet (DIR/droplet.gsd)",
        description="The cells nearest the middle of a minimised packing at packing fraction "
        "1 (a ball, round from the start), their surface settled under the preset (the "
        "default); or, with --shape cube, the paper's random cube at packing fraction 1, "
        "FIRE minimisation and rounding with σ = 1, p_t = 0.1, Γ = 0.04 (free boundary), "
        "which leaves it rougher than a ball. " + UNITS,
    )
    p.add_argument(
        "--shape",
        choices=["ball", "cube"],
        default="ball",
        help="start from a ball carved from a packing, round from the start (default), or "
        "from the paper's cube",
    )
    p.add_argument(
        "--preset",
        default=None,
        help="preset (a name or a preset file) a ball settles under (default: the default "
        "preset, ectoderm)",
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
    add_outputs(p, lambda a: Outputs(Path(a.out), ("droplet.gsd",)))
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_droplet)

    p = sub.add_parser(
        "run",
        help="run the model from a TOML configuration",
        description="Run the model (explicit Euler, dt in τ) from the last frame "
        "of the configuration's initial GSD file; writes DIR/trajectory.gsd, "
        "DIR/checkpoint.npz and DIR/run.json. The configuration's keys are listed below. " + UNITS,
        epilog_factory=run_config_help,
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
    add_outputs(
        p,
        lambda a: Outputs(Path(a.out), RUN_FILES, resume_from="checkpoint.npz", record="run.json"),
        force="start the run again in a folder that holds one (without it, or --resume, such "
        "a folder is refused)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_run)
