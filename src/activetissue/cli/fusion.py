"""A fusion movie: ``analyze-fusion`` (the simulated assay is ``fuse``,
:mod:`activetissue.cli.assays`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from activetissue.cli._common import (
    Outputs,
    add_outputs,
    print_summary,
)

MOVIE_FILES = ("summary.json", "aspect_ratio.csv")


def _cmd_analyze_fusion(args: argparse.Namespace) -> int:
    from activetissue.assays.fusion import analyze_fusion_movie

    summary = analyze_fusion_movie(
        args.movie,
        args.out,
        pixel_size=args.pixel_size,
        frame_interval=args.frame_interval,
        sigma=args.sigma,
        polarity=args.polarity,
    )
    print(f"fusion movie: wrote {Path(args.out) / 'summary.json'}, aspect_ratio.csv, figures")
    print_summary(summary, ("decay_time", "aspect_ratio_final"))
    return 0


def add_parsers(sub: Any) -> None:
    p = sub.add_parser(
        "analyze-fusion",
        help="aspect ratio of fusing aggregates in a 2D TIFF movie",
        description="Segment the aggregate in each frame (Gaussian smoothing, Otsu threshold, "
        "largest component, holes filled), take its convex hull, measure the aspect ratio "
        "and fit AR(t) = AR_∞ + A exp(−t/τ_f). Writes summary.json (τ_f in min), "
        "aspect_ratio.csv, aspect_ratio.png and overlay.png. Units: lengths in µm (a bare "
        "number is µm; '0.86um' also works), times in minutes (a bare number is min; '2min', "
        "'120s' also work).",
    )
    p.add_argument("movie", help="TIFF stack (frames × height × width)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--pixel-size", required=True, help="pixel size, e.g. 0.86um (required)")
    p.add_argument(
        "--frame-interval", required=True, help="time between frames, e.g. 2min (required)"
    )
    p.add_argument(
        "--sigma",
        type=float,
        default=2.0,
        help="width of the Gaussian smoothing, in pixels (default 2)",
    )
    p.add_argument(
        "--polarity",
        choices=["auto", "bright", "dark"],
        default="auto",
        help="aggregate brighter or darker than the background (default auto: found from the "
        "image)",
    )
    add_outputs(p, lambda a: Outputs(Path(a.out), MOVIE_FILES))
    p.set_defaults(func=_cmd_analyze_fusion)
