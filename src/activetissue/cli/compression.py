"""A measured tensiometer curve: ``analyze-compression`` (the simulated assay is
``compress``, :mod:`activetissue.cli.assays`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from activetissue.assays.compression.curve_options import CompressionCurveOptions
from activetissue.cli._common import (
    Outputs,
    add_outputs,
    options_help,
    print_summary,
    read_settings,
)

CURVE_FILES = ("summary.json",)
CURVE_FLAGS = {
    "R1": "--R1",
    "R2": "--R2",
    "length_unit": "--length-unit",
    "time_unit": "--time-unit",
    "force_unit": "--force-unit",
    "aggregate_radius": "--aggregate-radius",
    "poisson_ratio": "--poisson-ratio",
}
"""The options of the curve's fit that have a flag of their own (key -> flag)."""


def _curve_default(name: str) -> Any:
    """The default of one of :class:`CompressionCurveOptions`' fields (for the help)."""
    return getattr(CompressionCurveOptions(), name)


def _cmd_analyze_compression(args: argparse.Namespace) -> int:
    from activetissue.assays.compression.curve import analyze_compression_curve

    flags = {key: getattr(args, key) for key in CURVE_FLAGS}
    options, _ = read_settings(CompressionCurveOptions, args.set, flags, CURVE_FLAGS)
    summary = analyze_compression_curve(args.csv, args.out, options)
    print(f"tensiometer curve: wrote {Path(args.out) / 'summary.json'}")
    print_summary(summary, ("relaxation_time", "F_eq", "surface_tension", "young_modulus"))
    return 0


def add_parsers(sub: Any) -> None:
    p = sub.add_parser(
        "analyze-compression",
        help="fit a measured tensiometer curve (CSV of time and force)",
        description="Relaxation fit F(t) = F_eq + A exp(−t/τ_r) after the plate stops, "
        "surface tension by the modified Laplace law F_eq/(π R1²) = (1/R2 − 1/R1) γ, and "
        "Young's modulus from the initial compression (Hertz). Writes summary.json (τ_r in "
        "the time column's unit and in min, F_eq in dyn, γ in dyn/cm, E in Pa) and force.png. "
        "Units: a length is a number with its unit (150um, 0.15mm; a bare number is in "
        "--length-unit); the CSV's columns are in --time-unit and --force-unit. Every option "
        "is also a --set key (listed below, with its default).",
        epilog_factory=lambda: options_help(CompressionCurveOptions, model_keys=False),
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
        default=None,
        help="unit of bare lengths and of the displacement column (default "
        f"{_curve_default('length_unit')})",
    )
    p.add_argument(
        "--time-unit",
        default=None,
        help=f"unit of the time column (default {_curve_default('time_unit')})",
    )
    p.add_argument(
        "--force-unit",
        default=None,
        help="unit of the force column: dyn, N, mN, uN, nN or mg (default "
        f"{_curve_default('force_unit')})",
    )
    p.add_argument(
        "--aggregate-radius",
        default=None,
        help="undeformed radius of the aggregate for the Hertz fit, e.g. 160um (default: R1)",
    )
    p.add_argument(
        "--poisson-ratio",
        type=float,
        default=None,
        help="Poisson ratio ν of the Hertz fit, dimensionless (default "
        f"{_curve_default('poisson_ratio'):g})",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any option below, e.g. fit_delay=5, plate_speed=2, force_column=F (repeatable); "
        "a key may not be given by its flag as well",
    )
    add_outputs(p, lambda a: Outputs(Path(a.out), CURVE_FILES))
    p.set_defaults(func=_cmd_analyze_compression)
