"""Tensiometer commands: compress a simulated droplet, fit a measured curve."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

from activetissue.assays.compression.options import CompressionOptions
from activetissue.cli._common import (
    UNITS,
    Outputs,
    ProgressBar,
    RunKeys,
    add_outputs,
    assay_run,
    options_help,
    print_summary,
)

COMPRESS_FILES = ("summary.json", "force.csv", "trajectory.gsd", "force.png")
CURVE_FILES = ("summary.json",)


@dataclasses.dataclass(frozen=True)
class CompressKeys(CompressionOptions, RunKeys):
    """Every ``--set`` key of ``compress``: ``dt`` and ``seed``, then the assay's options."""


def _cmd_compress(args: argparse.Namespace) -> int:
    from activetissue.assays.compression import run_compression

    options, parameters, dt, seed = assay_run(CompressKeys, CompressionOptions, args)
    with ProgressBar("compress", args.quiet) as progress:
        summary = run_compression(
            args.droplet,
            args.out,
            options,
            parameters=parameters,
            dt=dt,
            seed=seed,
            progress=progress,
            quiet=args.quiet,
        )
    if not args.quiet:
        print(f"compression: wrote {Path(args.out) / 'summary.json'}, force.csv, force.png")
        print_summary(summary, ("relaxation_time", "F_eq", "R1", "R2", "R3", "surface_tension"))
    return 0


def _cmd_analyze_compression(args: argparse.Namespace) -> int:
    from activetissue.assays.compression import analyze_compression_curve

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
    print_summary(summary, ("relaxation_time", "F_eq", "surface_tension", "young_modulus"))
    return 0


def add_parsers(sub: Any) -> None:
    set_help = "override a key: model.KEY=VALUE or a protocol option KEY=VALUE (repeatable)"
    p = sub.add_parser(
        "compress",
        help="tissue surface tensiometer: compress a droplet between plates, fit the relaxation",
        description="Two lattice walls close on the droplet, the gap between them shrinking at "
        "wall_speed (R/τ): by default both walls move, each at half that speed, towards the "
        "droplet's middle (closing=both; closing=top is the paper's protocol, the top wall "
        "alone moving down onto a fixed bottom wall), until the droplet's z-extent is reduced "
        "by strain × its z-radius; they then hold for hold_time (τ). Writes force.csv (force "
        "in K·R), trajectory.gsd, summary.json (τ_r, F_eq, R1, R2, R3, surface tension, also "
        "in min, µm and dyn/cm) and force.png. Every --set key is listed below with its "
        "default. " + UNITS,
        epilog_factory=lambda: options_help(CompressKeys),
    )
    p.add_argument("--droplet", required=True, help="droplet GSD file")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=set_help)
    add_outputs(p, lambda a: Outputs(Path(a.out), COMPRESS_FILES))
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_compress)

    p = sub.add_parser(
        "analyze-compression",
        help="fit a measured tensiometer curve (CSV of time and force)",
        description="Relaxation fit F(t) = F_eq + A exp(−t/τ_r) after the plate stops, "
        "surface tension by the modified Laplace law F_eq/(π R1²) = (1/R2 − 1/R1) γ, and "
        "Young's modulus from the initial compression (Hertz). Writes summary.json (τ_r in "
        "the time column's unit and in min, F_eq in dyn, γ in dyn/cm, E in Pa) and force.png. "
        "Units: a length is a number with its unit (150um, 0.15mm; a bare number is in "
        "--length-unit); the CSV's columns are in --time-unit and --force-unit.",
    )
    p.add_argument("csv", help="CSV with time and force columns (and plate displacement)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--R1",
        default=None,
        help="equatorial radius, e.g. 150um (default: none, and no surface tension)",
    )
    p.add_argument(
        "--R2",
        default=None,
        help="radius of curvature at the equator, e.g. 170um (default: none, and no surface "
        "tension)",
    )
    p.add_argument(
        "--length-unit",
        default="um",
        help="unit of bare lengths and of the displacement column (default um)",
    )
    p.add_argument("--time-unit", default="s", help="unit of the time column (default s)")
    p.add_argument(
        "--force-unit",
        default="dyn",
        help="unit of the force column: dyn, N, mN, uN, nN or mg (default dyn)",
    )
    p.add_argument(
        "--aggregate-radius",
        default=None,
        help="undeformed radius of the aggregate for the Hertz fit, e.g. 160um (default: R1)",
    )
    p.add_argument(
        "--poisson-ratio",
        type=float,
        default=0.5,
        help="Poisson ratio ν of the Hertz fit, dimensionless (default 0.5)",
    )
    add_outputs(p, lambda a: Outputs(Path(a.out), CURVE_FILES))
    p.set_defaults(func=_cmd_analyze_compression)
