"""The analyze command: glassy dynamics of a trajectory or track table."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from activetissue.cli._common import UNITS, Outputs, add_outputs, options_help, read_settings
from activetissue.errors import UserError

ANALYZE_FILES = ("summary.json", "msd.csv")


def _out(args: argparse.Namespace) -> Path:
    """The output folder: --out, or PATH's folder/analysis."""
    return Path(args.out) if args.out else Path(args.path).with_suffix("").parent / "analysis"


def _analysis_epilog() -> str:
    from activetissue.pipelines.analysis_options import AnalysisOptions

    return options_help(AnalysisOptions, model_keys=False)


def _cmd_analyze(args: argparse.Namespace) -> int:
    from activetissue.analysis.glassy import format_summary
    from activetissue.pipelines.analysis_options import AnalysisOptions
    from activetissue.pipelines.analyze import UnitsNotGiven, analyze_path

    flags = {
        "frame_interval": args.frame_interval,
        "length_unit": args.length_unit,
        "radius": args.radius,
        "skip": args.skip,
        "min_track_length": args.min_track_length,
        "min_lag": args.min_lag,
        "formats": args.format,
        "remove_rotation": args.remove_rotation or None,
        "remove_drift": False if args.keep_drift else None,
        "duplicates": args.duplicates,
        "drop_nan": args.drop_nan or None,
        "seed": args.seed,
        "assume_pixels": args.assume_pixels or None,
    }
    options, _ = read_settings(AnalysisOptions, args.set, flags)
    out = _out(args)
    try:
        summary = analyze_path(args.path, out, options)
    except UnitsNotGiven as exc:
        raise UserError(exc.cli_message()) from None
    if not args.quiet:
        print(format_summary(summary))
        print(f"wrote {out / 'summary.json'}, {out / 'msd.csv'} and figures")
    return 0


def add_parsers(sub: Any) -> None:
    p = sub.add_parser(
        "analyze",
        help="glassy dynamics and structure of a trajectory or of cell tracks",
        description="MSD, α, D, non-Gaussian parameter α₂, crossover time t_c, "
        "τ* = D t_c / R², caging events and, for simulations, g(r) and packing "
        "fraction φ. PATH is a GSD trajectory (units R and τ) or a track table "
        "(CSV/Parquet with trackpy columns particle, frame, x, y[, z]; TrackMate "
        "CSV or XML), whose units are given with --frame-interval and "
        "--length-unit or read from the file; a table without them is refused unless "
        "--assume-pixels. Every setting is also a --set key (listed below). " + UNITS,
        epilog_factory=_analysis_epilog,
    )
    p.add_argument("path", help="trajectory.gsd, tracks.csv, tracks.parquet or TrackMate .xml")
    p.add_argument("--out", default=None, help="output folder (default: PATH's folder/analysis)")
    p.add_argument(
        "--frame-interval", default=None, help="time between frames of tracks, e.g. 2min"
    )
    p.add_argument("--length-unit", default=None, help="unit of track positions, e.g. um")
    p.add_argument(
        "--assume-pixels",
        action="store_true",
        help="analyse a track table that carries no units (and none are given) in px and "
        "frames; summary.json records it under input.units_assumed",
    )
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
        default=None,
        help="shortest track kept, in frames (default 10; the number dropped is reported)",
    )
    p.add_argument(
        "--min-lag",
        default=None,
        help="smallest lag for the peak of α₂, to skip short-lag artefacts (time unit)",
    )
    p.add_argument("--format", default=None, help="figure formats, e.g. png,svg,pdf (default png)")
    p.add_argument(
        "--remove-rotation",
        action="store_true",
        help="remove rigid rotation of the explant (Kabsch fit per frame)",
    )
    p.add_argument("--keep-drift", action="store_true", help="do not subtract centre-of-mass drift")
    p.add_argument(
        "--duplicates",
        choices=["error", "first", "mean"],
        default=None,
        help="duplicate (particle, frame) rows: error (default), keep the first, or average",
    )
    p.add_argument("--drop-nan", action="store_true", help="drop rows with NaN positions")
    p.add_argument("--seed", type=int, default=None, help="seed of the bootstrap (default 0)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any setting below, e.g. n_bootstrap=50, max_lag=60, g_r_max=3 (repeatable)",
    )
    add_outputs(p, lambda a: Outputs(_out(a), ANALYZE_FILES))
    p.add_argument("--quiet", action="store_true", help="no summary")
    p.set_defaults(func=_cmd_analyze)
