"""Fusion commands: fuse two simulated droplets, measure a fusion movie."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

from activetissue.assays.fusion.options import FusionOptions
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
from activetissue.errors import UserError

FUSE_FILES = ("summary.json", "aspect_ratio.csv", "trajectory.gsd", "checkpoint.npz")
MOVIE_FILES = ("summary.json", "aspect_ratio.csv")


@dataclasses.dataclass(frozen=True)
class FuseKeys(FusionOptions, RunKeys):
    """Every ``--set`` key of ``fuse``: ``dt`` and ``seed``, then the assay's options."""


def _cmd_fuse(args: argparse.Namespace) -> int:
    from activetissue.assays.fusion import run_fusion

    options, parameters, dt, seed = assay_run(FuseKeys, FusionOptions, args)
    droplets = list(args.droplets or [])
    if len(droplets) not in (0, 2):
        raise UserError(f"--droplets: give two GSD files (or none), got {len(droplets)}")
    a, b = droplets if droplets else (None, None)
    with ProgressBar("fuse", args.quiet) as progress:
        summary = run_fusion(
            a,
            b,
            args.out,
            options,
            parameters=parameters,
            dt=dt,
            seed=seed,
            resume=args.resume,
            progress=progress,
            quiet=args.quiet,
        )
    if not args.quiet:
        print(f"fusion: wrote {Path(args.out) / 'summary.json'}, aspect_ratio.csv and figures")
        print_summary(summary, ("decay_time", "rescaled_decay_time"))
        for key in ("decay_time", "rescaled_decay_time"):
            if summary[key].get("note"):
                print(f"  {key}: {summary[key]['note']}")
        source = summary["rescaled_decay_time"].get("tension_source")
        if source:
            print(f"  rescaled with the tension of {source}")
    return 0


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
    set_help = "override a key: model.KEY=VALUE or a protocol option KEY=VALUE (repeatable)"
    p = sub.add_parser(
        "fuse",
        help="fusion of two droplets: aspect ratio over time and its decay time",
        description="Place two droplets so their outer radii overlap by `overlap` (R), run, "
        "and measure the aspect ratio of the 3D convex hull of the centres (and its 2D "
        "projection) every measure_every τ; fit AR(t) = AR_∞ + A exp(−t/τ_f) and rescale τ_f "
        "to minutes by Young's relation. Long runs checkpoint; --resume continues. Every "
        "--set key is listed below with its default. " + UNITS,
        epilog_factory=lambda: options_help(FuseKeys),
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
    add_outputs(
        p,
        lambda a: Outputs(Path(a.out), FUSE_FILES, resume_from="checkpoint.npz"),
        force="start the fusion again in a folder that holds one (without it, or --resume, "
        "such a folder is refused)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_fuse)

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
