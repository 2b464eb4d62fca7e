"""The ``track`` and ``render`` commands: from microscopy to tracks, and back.

Registered on the main parser by :func:`add_parsers`; errors follow the command line's
convention (a :class:`~activetissue.errors.UserError` prints one line and exits with 2).

``track`` builds one :class:`~activetissue.pipelines.tracking_options.TrackingOptions`
from its flags and ``--set KEY=VALUE`` (:func:`track_options`): a flag is the same field
as the ``--set`` key it names in :data:`TRACK_FLAGS`, and giving both is an error.
"""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

from activetissue.cli._common import (
    HELP_WIDTH,
    Outputs,
    add_outputs,
    options_help,
    read_settings,
    typed_default,
)
from activetissue.errors import UserError
from activetissue.pipelines.render_files import beside_movie
from activetissue.pipelines.render_options import RenderOptions
from activetissue.pipelines.tracking_options import DEFAULT_MEMORY, REFINE_METHODS

if TYPE_CHECKING:
    from activetissue.pipelines.tracking_options import TrackingOptions

IMAGING_UNITS = (
    "Units: lengths in µm (a bare number is µm; '8um', '0.8um' also work), times in "
    "minutes (a bare number is min; '2min', '120s' also work), intensities in counts."
)
TRACK_FLAGS = {
    "diameter": "--diameter",
    "separation": "--separation",
    "minmass": "--minmass",
    "threshold": "--threshold",
    "refine": "--refine",
    "aggregate": "--no-aggregate-filter",
    "edges": "--no-edge-filter",
    "search_range": "--search-range",
    "expected_step": "--expected-step",
    "memory": "--memory",
    "voxel_size": "--voxel-size",
    "frame_interval": "--frame-interval",
    "channel": "--channel",
    "axes": "--axes",
}
"""The ``track`` flag of each tracking option; its ``dest`` is the option's name."""


def track_options(args: argparse.Namespace) -> TrackingOptions:
    """The tracking options of a ``track`` command line: its flags, then ``--set``.

    A flag not given leaves its option at the default (every flag defaults to None).

    Raises
    ------
    UserError
        ``--set`` of a key also given by its flag, an unknown key, or a value out of range.
    """
    from activetissue.pipelines.tracking_options import TrackingOptions

    flags = {k: getattr(args, k) for k in TRACK_FLAGS}
    return read_settings(TrackingOptions, args.set, flags, TRACK_FLAGS)[0]


def _cmd_track(args: argparse.Namespace) -> int:
    from activetissue.pipelines.track import format_track_summary, track_movie

    options = track_options(args)
    out = Path(args.out)
    record = track_movie(
        args.movie, out, options, workers=args.workers, formats=args.format, quiet=args.quiet
    )
    if not args.quiet:
        print(format_track_summary(record))
        print(f"wrote {out / 'tracks.parquet'}, {out / 'track.json'} and figures")
        print(
            f"next: {record['analyze_with'].replace('tracks.parquet', str(out / 'tracks.parquet'))}"
        )
    return 0


RENDER_FLAGS = {
    "voxel_size": "--voxel-size",
    "radius": "--radius-um",
    "frame_interval": "--frame-interval",
    "tau": "--tau",
    "frames": "--frames",
    "shape": "--shape",
    "margin": "--margin",
    "snr": "--snr",
    "nucleus_sigma": "--nucleus-sigma",
    "psf_sigma": "--psf-sigma",
    "background": "--background",
    "read_noise": "--read-noise",
    "brightness_spread": "--brightness-spread",
    "bleaching": "--bleaching",
    "attenuation_length": "--attenuation-length",
}
"""The ``render`` flag of each render option; its ``dest`` is the option's name."""


def render_options(args: argparse.Namespace) -> RenderOptions:
    """The render options of a ``render`` command line: its flags, then ``--set``.

    Raises
    ------
    UserError
        ``--set`` of a key also given by its flag, an unknown key, or a value out of range.
    """
    flags = {key: getattr(args, key) for key in RENDER_FLAGS}
    return read_settings(RenderOptions, args.set, flags, RENDER_FLAGS)[0]


def _render_default(name: str) -> str:
    """The default of a render option as its flag is typed (``0.86,0.86,4``)."""
    default = RenderOptions.__dataclass_fields__[name].default
    if isinstance(default, tuple):
        return ",".join(f"{v:g}" for v in default)
    return f"{default:g}" if isinstance(default, float) else str(default)


def _cmd_render(args: argparse.Namespace) -> int:
    from activetissue.pipelines.render import render_trajectory

    options = render_options(args)
    record = render_trajectory(args.trajectory, args.out, options, seed=args.seed, quiet=args.quiet)
    if not args.quiet:
        t, z, y, x = record["shape_tzyx"]
        out = Path(args.out)
        print(
            f"render: {record['cells']} nuclei, {t} frames of {x} x {y} x {z} voxels "
            f"(voxel {','.join(f'{v:g}' for v in record['voxel_size']['value'])} um, every "
            f"{record['frame_interval']['value']:g} min, SNR {record['settings']['snr']:g}); "
            f"wrote {out}, {out.parent / record['truth']} (true positions, um)"
        )
    return 0


def _render_outputs(args: argparse.Namespace) -> Outputs:
    """The movie and the two files written beside it (MOVIE.truth.parquet, .render.json)."""
    movie = Path(args.out)
    return Outputs(movie.parent, (movie.name, *(p.name for p in beside_movie(movie))))


def _float_or_none(text: str) -> float | None:
    return None if text.lower() in ("none", "off", "") else float(text)


def track_set_keys() -> str:
    """The ``--set`` block of ``track --help``: every option, its default, unit and flag."""
    import dataclasses

    from activetissue.pipelines.tracking_options import TrackingOptions

    rows = []
    for f in dataclasses.fields(TrackingOptions):
        default = typed_default(f.default)
        if f.default is None:
            default = "(unset)"
            try:  # a field whose check refuses None must be given
                f.metadata["check"](f.name, None)
            except UserError:
                default = "(required)"
        flag = TRACK_FLAGS[f.name] + (": false" if f.name in ("aggregate", "edges") else "")
        text = f"{f.metadata['help'].rstrip('.')} ({flag})"
        rows.append((f"{f.name}={default}", f.metadata["unit"], text[:1].lower() + text[1:]))
    key_w = max(len(k) for k, _, _ in rows) + 2
    unit_w = max(len(u) for _, u, _ in rows) + 2
    lines = textwrap.wrap(
        "--set keys (KEY=VALUE, repeatable, e.g. --set memory=1 --set search_range=6um), "
        "with their defaults and units; a key given both by its flag and with --set is an "
        "error:",
        HELP_WIDTH,
    )
    indent = 2 + key_w + unit_w
    for key, unit, text in rows:
        wrapped = textwrap.wrap(text, HELP_WIDTH - indent, break_on_hyphens=False)
        lines.append(f"  {key.ljust(key_w)}{unit.ljust(unit_w)}{wrapped[0]}")
        lines += [" " * indent + more for more in wrapped[1:]]
    lines += textwrap.wrap(
        "(lengths: a bare number is µm, '8um', '0.5mm' also work; frame_interval: a bare "
        "number is min, '120s' also works)",
        HELP_WIDTH,
        initial_indent="  ",
        subsequent_indent="  ",
    )
    return "\n".join(lines)


def add_parsers(sub: Any) -> None:
    """Register ``track`` and ``render`` on the main parser's subcommands."""
    _add_track(sub)
    _add_render(sub)


def _add_track(sub: Any) -> None:
    p = sub.add_parser(
        "track",
        help="locate nuclei in a 3D time-lapse and link them into tracks (trackpy)",
        description="Read a 4D TIFF (ImageJ hyperstack or OME-TIFF; T, Z, Y, X from the "
        "metadata) or a folder / glob of 3D TIFFs (one per time point, natural order), find "
        "the nuclei in 3D (trackpy locate, diameters per axis in µm, sub-voxel refinement, "
        "minmass chosen from the movie), drop those cut by the stack's faces or outside the "
        "aggregate, link them in µm (trackpy link, memory, adaptive search) and write "
        "DIR/tracks.parquet (particle, frame, x, y, z in µm, mass, size, signal), "
        "DIR/track.json (parameters, per-frame counts, linking statistics) and figures. "
        + IMAGING_UNITS,
        epilog_factory=track_set_keys,
    )
    p.add_argument("movie", help="4D TIFF, folder of 3D TIFFs, or a quoted glob like 't*.tif'")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--diameter",
        default=None,
        help="nucleus diameter in µm, one value or x,y,z, e.g. 8um or 8,8,12um; at least 3 "
        "voxels along every axis (with 4 µm z-sections: 12 µm in z); required, here or as "
        "--set diameter=...",
    )
    p.add_argument(
        "--voxel-size",
        default=None,
        help="voxel size x,y,z in µm, e.g. 0.86,0.86,4 (default: from the metadata)",
    )
    p.add_argument(
        "--frame-interval", default=None, help="time between frames, e.g. 2min (default: metadata)"
    )
    p.add_argument("--channel", type=int, default=None, help="channel of a multichannel file")
    p.add_argument(
        "--axes", default=None, help="axes of a TIFF without axis metadata, e.g. TZYX or TZCYX"
    )
    p.add_argument(
        "--separation",
        default=None,
        help="smallest distance between nuclei in µm (default 0.75 × the smallest diameter)",
    )
    p.add_argument(
        "--minmass",
        type=float,
        default=None,
        help="smallest integrated brightness, band-passed counts (default: chosen from the "
        "movie's candidates and reported)",
    )
    p.add_argument(
        "--threshold",
        type=float,
        default=None,
        help="band-pass clip level in counts (default 3 noise standard deviations)",
    )
    p.add_argument(
        "--refine",
        choices=REFINE_METHODS,
        default=None,
        help="sub-voxel refinement: centroid, plus a Gaussian 3-point fit along axes of ≤ 5 "
        "voxels (auto, default), centroid only (com), or the fit along every axis",
    )
    p.add_argument(
        "--no-aggregate-filter",
        dest="aggregate",
        action="store_const",
        const=False,
        default=None,
        help="keep nuclei outside the aggregate",
    )
    p.add_argument(
        "--no-edge-filter",
        dest="edges",
        action="store_const",
        const=False,
        default=None,
        help="keep nuclei cut by the stack's faces",
    )
    p.add_argument(
        "--search-range",
        default=None,
        help="largest displacement between frames in µm (default: the smallest diameter)",
    )
    p.add_argument(
        "--expected-step",
        default=None,
        help="typical displacement between frames in µm; sets the search range to 3 × it, "
        "within [0.5, 1] × the smallest diameter",
    )
    p.add_argument(
        "--memory",
        type=int,
        default=None,
        help=f"frames a nucleus may be missed (default {DEFAULT_MEMORY})",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a tracking option (the keys are listed below); repeatable; a key may not be "
        "given by its flag as well",
    )
    p.add_argument("--workers", type=int, default=1, help="processes for detection (default 1)")
    p.add_argument("--format", default="png", help="figure formats, e.g. png,svg,pdf (default png)")
    add_outputs(p, lambda a: Outputs(Path(a.out), ("track.json", "tracks.parquet")))
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_track)


def _add_render(sub: Any) -> None:
    p = sub.add_parser(
        "render",
        help="render a simulated trajectory as a 3D microscopy movie (truth written beside)",
        description="Turn a GSD trajectory (units R, τ) into a 4D uint16 ImageJ hyperstack of "
        "Gaussian nuclei with an anisotropic PSF, background, Poisson and read noise at a "
        "stated SNR (peak signal over the background noise), optional bleaching and depth "
        "attenuation; writes MOVIE.tif, MOVIE.truth.parquet (particle, frame, x, y, z in µm, "
        "in the movie's coordinates) and MOVIE.render.json. Every option is also a --set key "
        "(listed below, with its default). " + IMAGING_UNITS,
        epilog_factory=lambda: options_help(RenderOptions, model_keys=False),
    )
    p.add_argument("trajectory", help="GSD trajectory (e.g. run1/trajectory.gsd)")
    p.add_argument("--out", required=True, help="the movie, MOVIE.tif")
    p.add_argument(
        "--voxel-size",
        default=None,
        help=f"voxel size x,y,z in µm (default {_render_default('voxel_size')})",
    )
    p.add_argument(
        "--radius-um",
        dest="radius",
        default=None,
        help=f"the length unit R in µm (default {_render_default('radius')})",
    )
    p.add_argument(
        "--frame-interval",
        default=None,
        help=f"time between movie frames (default {_render_default('frame_interval')}min); "
        "without --tau, one trajectory frame per movie frame",
    )
    p.add_argument(
        "--tau",
        default=None,
        help="the time unit τ, e.g. 3.7s (a bare number is s): movie frames are then taken "
        "from the trajectory every frame interval (default: none, one trajectory frame per "
        "movie frame)",
    )
    p.add_argument("--frames", default=None, help="subset of frames, START:STOP:STEP")
    p.add_argument(
        "--shape",
        default=None,
        help="stack size X,Y,Z in voxels, e.g. 512,512,60 (default: the cells plus a margin)",
    )
    p.add_argument("--margin", default=None, help="space around the cells in µm (default 1.5 R)")
    p.add_argument(
        "--snr",
        type=float,
        default=None,
        help=f"peak nucleus signal over the background noise (default {_render_default('snr')})",
    )
    p.add_argument(
        "--nucleus-sigma",
        type=float,
        default=None,
        help="standard deviation of a nucleus's Gaussian profile in µm (default "
        f"{_render_default('nucleus_sigma')})",
    )
    p.add_argument(
        "--psf-sigma",
        default=None,
        help=f"PSF standard deviation x,y,z in µm (default {_render_default('psf_sigma')})",
    )
    p.add_argument(
        "--background",
        type=float,
        default=None,
        help=f"background in photons (default {_render_default('background')})",
    )
    p.add_argument(
        "--read-noise",
        type=float,
        default=None,
        help=f"read noise in photons (default {_render_default('read_noise')})",
    )
    p.add_argument(
        "--brightness-spread",
        type=float,
        default=None,
        help="log-normal spread of nuclear brightness (default "
        f"{_render_default('brightness_spread')})",
    )
    p.add_argument(
        "--bleaching",
        type=float,
        default=None,
        help=f"fraction of signal lost per frame (default {_render_default('bleaching')})",
    )
    p.add_argument(
        "--attenuation-length",
        type=_float_or_none,
        default=None,
        help="depth in µm over which the signal falls by e (default: none)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a render option (the keys are listed below), e.g. gain=2, offset=0; repeatable; a "
        "key may not be given by its flag as well",
    )
    add_outputs(
        p,
        _render_outputs,
        force="write over MOVIE.tif and the files beside it (refused without it)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=_cmd_render)
