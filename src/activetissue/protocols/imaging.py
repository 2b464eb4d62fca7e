"""From microscopy to tracks, and from simulations to microscopy.

:func:`track_movie` reads a 3D time-lapse of nuclei (:mod:`activetissue.io.movie`), finds
the nuclei in every frame and links them into tracks
(:mod:`activetissue.analysis.nuclei`), and writes to ``out_dir``:

* ``tracks.parquet`` — columns particle, frame, x, y, z (µm), mass, size (µm), signal:
  the trackpy layout that ``activetissue analyze`` reads (``--length-unit um
  --frame-interval …``);
* ``track.json`` — the movie, every parameter used (with the minmass chosen and how),
  per-frame counts (candidates, cut by the edges, outside the aggregate, below minmass,
  kept), the linking statistics and any notes;
* figures ``projection``, ``track_lengths`` and ``detections`` in the formats asked for.

Everything is first written to a hidden folder inside ``out_dir`` and moved into place at
the end, ``track.json`` last: a ``track.json`` says its outputs are complete, and an
interrupted or failed run leaves no new file behind (and removes the old ``track.json``
only when replacing the set).

:func:`render_trajectory` turns a simulated trajectory (GSD, units R and τ) into a
microscopy-like movie (:mod:`activetissue.analysis.render`) and writes beside it the true
positions (``<movie>.truth.parquet``, the same columns in µm) and the rendering parameters
(``<movie>.render.json``).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue.analysis.nuclei import (
    FeatureGeometry,
    MinmassChoice,
    aggregate_mask,
    check_frame,
    choose_minmass,
    edge_filter,
    feature_geometry,
    inside_mask,
    link_nuclei,
    locate_frame,
)
from activetissue.errors import UserError
from activetissue.io.jsonio import json_clean
from activetissue.io.movie import Movie, parse_interval, parse_lengths, read_movie
from activetissue.protocols.common import parse_formats

TRACK_COLUMNS = ("particle", "frame", "x", "y", "z", "mass", "size", "signal")
DEFAULT_MEMORY = 2


def _version() -> str:
    try:
        from activetissue import __version__
    except ImportError:  # pragma: no cover
        return "unknown"
    return __version__


def _lengths_or_none(value: Any, what: str, counts: tuple[int, ...]) -> tuple[float, ...] | None:
    if value is None:
        return None
    return parse_lengths(value, what=what, counts=counts)


def _progress_bar(total: int, quiet: bool, desc: str, unit: str) -> Any:
    from tqdm import tqdm

    # delay: nothing is drawn for runs shorter than a second
    return tqdm(
        total=total,
        desc=desc,
        unit=unit,
        disable=quiet,
        leave=False,
        dynamic_ncols=True,
        delay=1.0,
    )


# --------------------------------------------------------------------------- detection


def _detect_frame(
    movie: Movie,
    t: int,
    geometry: FeatureGeometry,
    minmass: float,
    threshold: float | None,
    refine: str,
    use_mask: bool,
    use_edges: bool,
    projection: bool,
) -> tuple[pd.DataFrame, dict[str, int], np.ndarray | None]:
    """Candidates of frame t with their filter flags, the counts, and its max projection."""
    frame = movie.frame(t)
    check_frame(frame, t)
    found = locate_frame(frame, geometry, minmass=minmass, threshold=threshold, refine=refine)
    found["frame"] = t
    edge_ok = edge_filter(found, frame.shape, geometry) if use_edges else np.ones(len(found), bool)
    if use_mask:
        inside = inside_mask(found, aggregate_mask(frame, geometry))
    else:
        inside = np.ones(len(found), bool)
    found["cut"] = ~edge_ok
    found["outside"] = edge_ok & ~inside
    counts = {
        "frame": t,
        "candidates": len(found),
        "cut_by_edges": int((~edge_ok).sum()),
        "outside_aggregate": int((edge_ok & ~inside).sum()),
    }
    return found, counts, frame.max(axis=0) if projection else None


def _detect_star(args: tuple) -> tuple[pd.DataFrame, dict[str, int], np.ndarray | None]:
    return _detect_frame(*args)


def detect_movie(
    movie: Movie,
    geometry: FeatureGeometry,
    *,
    minmass: float | None = None,
    threshold: float | None = None,
    refine: str = "auto",
    aggregate: bool = True,
    edges: bool = True,
    workers: int = 1,
    quiet: bool = True,
    projection_frame: int = 0,
) -> tuple[pd.DataFrame, pd.DataFrame, MinmassChoice, np.ndarray]:
    """Find the nuclei of every frame and apply the filters.

    Parameters
    ----------
    movie : Movie
        With its voxel size set.
    geometry : FeatureGeometry
    minmass : float, optional
        Smallest integrated brightness; default chosen from the movie's candidates
        (:func:`~activetissue.analysis.nuclei.choose_minmass`).
    threshold, refine
        See :func:`~activetissue.analysis.nuclei.locate_frame`.
    aggregate, edges : bool
        Drop features outside the aggregate / cut by the stack's faces.
    workers : int
        Processes reading and detecting frames in parallel.
    quiet : bool
        No progress bar.
    projection_frame : int
        The frame whose maximum projection is returned (for the figure).

    Returns
    -------
    detections : DataFrame
        Kept features: frame, x, y, z (µm), mass, size (µm), signal.
    counts : DataFrame
        Per frame: candidates, cut_by_edges, outside_aggregate, below_minmass, kept.
    minmass : MinmassChoice
    projection : ndarray (Y, X)
        Maximum projection of ``projection_frame``.
    """
    n = movie.n_frames
    given = minmass is not None
    pick = min(max(projection_frame, 0), n - 1)
    mm = float(minmass) if given else 0.0  # type: ignore[arg-type]
    args = [
        (movie, t, geometry, mm, threshold, refine, aggregate, edges, t == pick) for t in range(n)
    ]
    results: list[tuple[pd.DataFrame, dict[str, int], np.ndarray | None]] = []
    bar = _progress_bar(n, quiet, "detecting nuclei", "frame")
    with bar:
        if workers > 1 and n > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            ctx = multiprocessing.get_context("spawn")  # no forked numba or tqdm state
            pool = ProcessPoolExecutor(max_workers=int(workers), mp_context=ctx)
            try:
                for res in pool.map(_detect_star, args):
                    results.append(res)
                    bar.update(1)
            except BaseException:
                # A bad frame ends the run now, not after every other frame is done.
                pool.shutdown(wait=False, cancel_futures=True)
                raise
            pool.shutdown()
        else:
            for a in args:
                results.append(_detect_frame(*a))
                bar.update(1)
    frames = [r[0] for r in results]
    table = pd.concat(frames, ignore_index=True)
    counts = pd.DataFrame([r[1] for r in results])
    projection = results[pick][2]
    assert projection is not None
    ok = ~(table["cut"] | table["outside"])
    if given:
        choice = MinmassChoice(float(minmass), "given", int(ok.sum()), None)  # type: ignore[arg-type]
    else:
        choice = choose_minmass(table.loc[ok, "mass"].to_numpy())
    below = ok & (table["mass"] <= choice.value)
    keep = ok & ~below
    counts["below_minmass"] = (
        table.loc[below].groupby("frame").size().reindex(counts["frame"], fill_value=0).to_numpy()
    )
    counts["kept"] = (
        table.loc[keep].groupby("frame").size().reindex(counts["frame"], fill_value=0).to_numpy()
    )
    detections = table.loc[keep, ["frame", "x", "y", "z", "mass", "size", "signal"]]
    return detections.reset_index(drop=True), counts, choice, projection


# --------------------------------------------------------------------------- output


class _Staging:
    """A hidden folder in ``out_dir`` whose files are moved into place on commit."""

    def __init__(self, out_dir: Path, marker: str) -> None:
        self.out = out_dir
        self.marker = marker
        out_dir.mkdir(parents=True, exist_ok=True)
        self.dir = Path(tempfile.mkdtemp(dir=out_dir, prefix=".staging-"))

    def path(self, name: str) -> Path:
        return self.dir / name

    def commit(self) -> list[Path]:
        names = sorted(p.name for p in self.dir.iterdir())
        # The old marker goes first: outputs are complete only once the new one is in place.
        (self.out / self.marker).unlink(missing_ok=True)
        moved = []
        for name in [n for n in names if n != self.marker] + [self.marker]:
            src = self.dir / name
            if src.exists():
                os.replace(src, self.out / name)
                moved.append(self.out / name)
        self.dir.rmdir()
        return moved

    def discard(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)


def _save_figure(fig: Any, directory: Path, stem: str, formats: Sequence[str]) -> list[str]:
    from activetissue.plots.dynamics import save_figure

    return [p.name for p in save_figure(fig, directory, stem, formats)]


# --------------------------------------------------------------------------- track


def track_movie(
    movie: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    diameter: str | float | Sequence[float],
    voxel_size: str | Sequence[float] | None = None,
    frame_interval: str | float | None = None,
    channel: int | None = None,
    axes: str | None = None,
    separation: str | float | Sequence[float] | None = None,
    minmass: float | None = None,
    threshold: float | None = None,
    refine: str = "auto",
    aggregate: bool = True,
    edges: bool = True,
    search_range: str | float | None = None,
    expected_step: str | float | None = None,
    memory: int = DEFAULT_MEMORY,
    workers: int = 1,
    formats: str | Iterable[str] = ("png",),
    quiet: bool = True,
) -> dict[str, Any]:
    """Track the nuclei of a 3D time-lapse and write tracks, a record and figures.

    Parameters
    ----------
    movie : path-like or str
        A 4D TIFF (ImageJ hyperstack, OME-TIFF), a folder of 3D TIFFs or a glob of them
        (:func:`~activetissue.io.movie.read_movie`).
    out_dir : path-like
        Output folder (created if needed).
    diameter : str, float or (float, float, float)
        Feature diameter, µm: ``"8um"`` or per axis ``"8,8,12um"`` (x, y, z). At least 3
        voxels along every axis.
    voxel_size : str or (float, float, float), optional
        Voxel size (x, y, z), µm, e.g. ``"0.86,0.86,4"``; required where the file's
        metadata lacks it, and overrides it otherwise.
    frame_interval : str or float, optional
        Time between frames, e.g. ``"2min"`` (a bare number is minutes); required where the
        metadata lacks it, and overrides it otherwise.
    channel : int, optional
        Channel of a multichannel file.
    axes : str, optional
        Axes of a file without axis metadata, e.g. ``"TZYX"``.
    separation : str, float or (float, float, float), optional
        Smallest distance between nuclei, µm (default 0.75 × the smallest diameter).
    minmass : float, optional
        Smallest integrated brightness (band-passed counts); default chosen from the movie.
    threshold : float, optional
        Band-pass clip level (counts); default 3 noise standard deviations.
    refine : {"auto", "com", "gaussian"}
        Sub-voxel refinement (:func:`~activetissue.analysis.nuclei.locate_frame`).
    aggregate, edges : bool
        Keep only nuclei inside the aggregate / not cut by the stack's faces.
    search_range : str or float, optional
        Largest displacement between frames, µm. Default: 3 × ``expected_step`` within
        [0.5, 1] × the smallest diameter, or the smallest diameter (a nucleus moves less
        than its own size between frames).
    expected_step : str or float, optional
        Typical (root-mean-square) displacement of a nucleus between frames, µm.
    memory : int
        Frames a nucleus may go undetected and keep its track.
    workers : int
        Processes for detection.
    formats : str or iterable of str
        Figure formats among png, svg, pdf.
    quiet : bool
        No progress bar.

    Returns
    -------
    dict
        The record written to ``track.json``.
    """
    out = Path(out_dir)
    fmts = parse_formats(formats)
    vox_given = _lengths_or_none(voxel_size, "voxel_size", (3,))
    dt_given = None if frame_interval is None else parse_interval(frame_interval)
    diam = parse_lengths(diameter, what="diameter", counts=(1, 3))
    sep = _lengths_or_none(separation, "separation", (1, 3))
    if int(memory) < 0:
        raise UserError(f"memory={memory!r}: must be >= 0 frames")
    if refine not in ("auto", "com", "gaussian"):
        raise UserError(f"refine={refine!r}: expected 'auto', 'com' or 'gaussian'")
    if int(workers) < 1:
        raise UserError(f"workers={workers!r}: must be >= 1")
    if minmass is not None and not (math.isfinite(float(minmass)) and float(minmass) >= 0):
        raise UserError(f"minmass={minmass!r}: must be a non-negative number")
    mov = read_movie(
        movie, channel=channel, axes=axes, voxel_size=vox_given, frame_interval=dt_given
    )
    if mov.voxel_size is None:
        raise UserError(
            f"{mov.source}: voxel_size is not in the file's metadata; give it, e.g. "
            "--voxel-size 0.86,0.86,4 (x,y,z in um)"
        )
    if mov.frame_interval is None:
        raise UserError(
            f"{mov.source}: frame_interval is not in the file's metadata; give it, e.g. "
            "--frame-interval 2min"
        )
    geometry = feature_geometry(diam, mov.voxel_size, separation=sep)
    d_min = min(geometry.diameter)
    if search_range is not None:
        srange = parse_lengths(search_range, what="search_range", counts=(1,))[0]
        srange_rule = "given"
    elif expected_step is not None:
        step = parse_lengths(expected_step, what="expected_step", counts=(1,))[0]
        srange = min(max(3.0 * step, 0.5 * d_min), d_min)
        srange_rule = f"3 x expected step {step:g} um, within [0.5, 1] x smallest diameter"
    else:
        srange = d_min
        srange_rule = "the smallest diameter"

    detections, counts, choice, projection = detect_movie(
        mov,
        geometry,
        minmass=minmass,
        threshold=threshold,
        refine=refine,
        aggregate=aggregate,
        edges=edges,
        workers=int(workers),
        quiet=quiet,
    )
    mov.close()
    if len(detections) == 0:
        raise UserError(
            f"{mov.source}: no nuclei kept in any frame (minmass {choice.value:.4g}); check "
            "the diameter, channel, minmass and the filters"
        )
    tracks, stats = link_nuclei(detections, search_range=srange, memory=int(memory))
    tracks = tracks[list(TRACK_COLUMNS)]
    record = _track_record(
        mov,
        geometry,
        choice,
        counts,
        stats,
        srange,
        srange_rule,
        options=dict(
            threshold=threshold,
            refine=refine,
            aggregate=aggregate,
            edges=edges,
            memory=int(memory),
            channel=channel,
            axes=axes,
            workers=int(workers),
        ),
    )
    staging = _Staging(out, "track.json")
    try:
        tracks.to_parquet(staging.path("tracks.parquet"), index=False)
        outputs: dict[str, Any] = {
            "tracks.parquet": {
                "particle": "1",
                "frame": "frame",
                "x": "um",
                "y": "um",
                "z": "um",
                "mass": "band-passed counts",
                "size": "um",
                "signal": "band-passed counts",
            }
        }
        outputs.update(
            _tracking_figures(staging.dir, fmts, projection, detections, tracks, counts, mov, stats)
        )
        record["outputs"] = outputs
        text = json.dumps(json_clean(record), indent=2, allow_nan=False) + "\n"
        staging.path("track.json").write_text(text, encoding="utf-8")
        staging.commit()
    except BaseException:
        staging.discard()
        raise
    return record


def _track_record(
    mov: Movie,
    geometry: FeatureGeometry,
    choice: MinmassChoice,
    counts: pd.DataFrame,
    stats: Any,
    srange: float,
    srange_rule: str,
    options: dict[str, Any],
) -> dict[str, Any]:
    vox = mov.voxel_size
    assert vox is not None and mov.frame_interval is not None
    return {
        "movie": {
            "source": mov.source,
            "shape_tzyx": list(mov.shape),
            "axes": mov.axes,
            "channel": mov.channel,
            "dtype": str(mov.dtype),
            "voxel_size": {"value": list(vox), "unit": "um", "axes": "x,y,z"},
            "frame_interval": {"value": mov.frame_interval, "unit": "min"},
        },
        "detection": {
            "engine": "trackpy.locate (3D, Crocker-Grier)",
            "geometry": geometry.as_dict(),
            "minmass": choice.as_dict(),
            "threshold": options["threshold"] if options["threshold"] is not None else "auto",
            "refine": options["refine"],
            "aggregate_filter": bool(options["aggregate"]),
            "edge_filter": bool(options["edges"]),
            "workers": options["workers"],
            "totals": {
                k: int(counts[k].sum())
                for k in (
                    "candidates",
                    "cut_by_edges",
                    "outside_aggregate",
                    "below_minmass",
                    "kept",
                )
            },
        },
        "linking": {
            "engine": "trackpy.link (positions in um)",
            "search_range": {"value": srange, "unit": "um", "rule": srange_rule},
            "memory": {"value": options["memory"], "unit": "frames"},
            "statistics": stats.as_dict(),
        },
        "per_frame": counts.to_dict(orient="list"),
        "analyze_with": (
            f"activetissue analyze tracks.parquet --length-unit um --frame-interval "
            f"{mov.frame_interval:g}min --radius <cell radius, e.g. 8um>"
        ),
        "notes": list(mov.notes),
        "activetissue_version": _version(),
    }


def _tracking_figures(
    directory: Path,
    formats: Sequence[str],
    projection: np.ndarray,
    detections: pd.DataFrame,
    tracks: pd.DataFrame,
    counts: pd.DataFrame,
    mov: Movie,
    stats: Any,
) -> dict[str, list[str]]:
    from activetissue.plots.tracking import (
        plot_detections,
        plot_detections_per_frame,
        plot_track_lengths,
    )

    assert mov.voxel_size is not None
    first = detections[detections["frame"] == 0]
    fig, _ = plot_detections(projection, mov.voxel_size, first, tracks, frame=0)
    out = {"projection": _save_figure(fig, directory, "projection", formats)}
    lengths = tracks.groupby("particle").size().to_numpy()
    fig, _ = plot_track_lengths(lengths, n_frames=mov.n_frames)
    out["track_lengths"] = _save_figure(fig, directory, "track_lengths", formats)
    fig, _ = plot_detections_per_frame(
        counts["frame"].to_numpy(),
        counts["kept"].to_numpy(),
        candidates=counts["candidates"].to_numpy(),
        frame_interval=mov.frame_interval,
    )
    out["detections"] = _save_figure(fig, directory, "detections", formats)
    return out


def format_track_summary(record: dict[str, Any]) -> str:
    """A few lines for the terminal: detections, minmass, linking statistics."""
    det, link = record["detection"], record["linking"]
    tot, st, mm = det["totals"], link["statistics"], det["minmass"]
    t, z, y, x = record["movie"]["shape_tzyx"]
    return "\n".join(
        [
            f"{record['movie']['source']}: {t} frames of {x} x {y} x {z} voxels",
            f"detected {tot['kept']} nuclei ({tot['kept'] / max(t, 1):.1f} per frame) of "
            f"{tot['candidates']} candidates: {tot['cut_by_edges']} cut by the edges, "
            f"{tot['outside_aggregate']} outside the aggregate, {tot['below_minmass']} below "
            f"minmass {mm['value']:.4g} ({mm['method']})",
            f"linked {st['n_tracks']} tracks, mean length {st['mean_length']:.1f} frames; "
            f"{st['gaps_filled']} gaps filled, {st['links_dropped']} links dropped "
            f"(search range {link['search_range']['value']:.3g} um, memory "
            f"{link['memory']['value']})",
        ]
    )


# --------------------------------------------------------------------------- render


def _frame_selection(text: str | None, n: int) -> list[int]:
    """Frames picked by a slice ``"start:stop:step"`` (Python's rules) or all."""
    if text is None or str(text).strip() in ("", ":"):
        return list(range(n))
    parts = str(text).split(":")
    if len(parts) > 3:
        raise UserError(f"frames={text!r}: expected START:STOP:STEP")
    try:
        vals = [int(p) if p.strip() else None for p in parts]
    except ValueError:
        raise UserError(f"frames={text!r}: expected integers as START:STOP:STEP") from None
    if len(vals) == 1:
        return [range(n)[vals[0]]] if vals[0] is not None and -n <= vals[0] < n else []
    step = vals[2] if len(vals) == 3 else None
    if step is not None and step <= 0:
        raise UserError(f"frames={text!r}: the step must be positive")
    return list(range(n))[slice(vals[0], vals[1], step)]


def _voxel_counts(shape: Sequence[int] | str) -> tuple[int, int, int]:
    """A stack size given as (X, Y, Z) voxels (``"512,512,60"``), returned as (Z, Y, X)."""
    items = str(shape).split(",") if isinstance(shape, str) else list(shape)
    try:
        xyz = [int(str(s).strip()) for s in items]
    except ValueError:
        raise UserError(f"shape={shape!r}: expected three whole numbers of voxels X,Y,Z") from None
    if len(xyz) != 3 or min(xyz) < 1:
        raise UserError(f"shape={shape!r}: expected three positive numbers of voxels X,Y,Z")
    return xyz[2], xyz[1], xyz[0]


def render_trajectory(
    trajectory: str | os.PathLike[str],
    out_path: str | os.PathLike[str],
    *,
    voxel_size: str | Sequence[float] = (0.86, 0.86, 4.0),
    radius: str | float = 8.0,
    frame_interval: str | float | None = None,
    tau: str | float | None = None,
    frames: str | None = None,
    shape: Sequence[int] | str | None = None,
    margin: str | float | None = None,
    seed: int = 0,
    quiet: bool = True,
    progress: Callable[[int, int], None] | None = None,
    **settings: Any,
) -> dict[str, Any]:
    """Render a simulated trajectory as a 4D movie, with the truth written beside it.

    Parameters
    ----------
    trajectory : path-like
        GSD trajectory (cell centres in R, times in τ).
    out_path : path-like
        The movie (``.tif``); ``<stem>.truth.parquet`` (particle, frame, x, y, z in µm, in
        the movie's coordinates: voxel (0, 0, 0) centred at the origin) and
        ``<stem>.render.json`` are written beside it.
    voxel_size : str or (float, float, float)
        Voxel size (x, y, z), µm.
    radius : str or float
        The length unit R in µm (the mean cell radius), e.g. ``"8um"``.
    frame_interval : str or float, optional
        Time between the movie's frames, e.g. ``"2min"``. Without ``tau``, one trajectory
        frame is one movie frame and this fixes τ; with ``tau``, frames are taken from the
        trajectory every ``frame_interval`` (a multiple of its output interval).
        Default: 2 min.
    tau : str or float, optional
        The time unit τ, e.g. ``"78s"`` (a bare number is seconds).
    frames : str, optional
        A subset of the (resulting) frames, ``"START:STOP:STEP"``.
    shape : (int, int, int) or str, optional
        Stack size (X, Y, Z) in voxels, e.g. ``"512,512,60"``; default: the cells' extent
        plus ``margin``, the droplet centred.
    margin : str or float, optional
        Space around the cells, µm (default: 1.5 × the cell radius).
    seed : int
        Seed of the noise and of the brightness spread.
    quiet : bool
        No progress bar.
    progress : callable, optional
        Called as ``progress(done, total)`` after each frame.
    **settings
        :class:`~activetissue.analysis.render.RenderSettings` fields: ``snr``,
        ``nucleus_sigma``, ``psf_sigma``, ``background``, ``read_noise``, ``gain``,
        ``offset``, ``brightness_spread``, ``bleaching``, ``attenuation_length``.

    Returns
    -------
    dict
        The record written to ``<stem>.render.json``.
    """
    from activetissue.analysis.render import RenderSettings, fit_volume, iter_render
    from activetissue.io.movie import write_movie
    from activetissue.io.trajectory import read_trajectory
    from activetissue.units import to_unit

    out = Path(out_path)
    if out.suffix.lower() not in (".tif", ".tiff"):
        raise UserError(f"{out}: the movie must be a .tif or .tiff file")
    vox = parse_lengths(voxel_size, what="voxel_size", counts=(3,))
    r_um = parse_lengths(radius, what="radius", counts=(1,))[0]
    known = set(RenderSettings.__dataclass_fields__) - {"voxel_size"}
    unknown = set(settings) - known
    if unknown:
        raise UserError(
            f"unknown render setting {sorted(unknown)[0]!r} (known: {', '.join(sorted(known))})"
        )
    if "psf_sigma" in settings and settings["psf_sigma"] is not None:
        settings["psf_sigma"] = parse_lengths(settings["psf_sigma"], what="psf_sigma", counts=(3,))
    rs = RenderSettings(voxel_size=vox, **{k: v for k, v in settings.items() if v is not None})
    traj = read_trajectory(trajectory)
    times = np.asarray(traj.times, dtype=np.float64)
    if len(times) > 1:
        dts = np.diff(times)
        out_dt = float(np.median(dts))
        if out_dt <= 0 or np.any(np.abs(dts - out_dt) > 1e-6 * out_dt + 1e-9):
            raise UserError(f"{trajectory}: frame times are not evenly spaced")
    else:
        out_dt = 1.0
    dt_min = 2.0 if frame_interval is None else parse_interval(frame_interval)
    if tau is not None:
        tau_s = to_unit(tau, "s", what="tau")
        if not tau_s > 0:
            raise UserError(f"tau={tau!r}: must be positive")
        every = dt_min * 60.0 / tau_s / out_dt
        stride = int(round(every))
        if stride < 1 or abs(every - stride) > 1e-3 * every:
            raise UserError(
                f"frame_interval: {dt_min:g} min is {every:.4g} trajectory frames (every "
                f"{out_dt:g} tau, tau = {tau_s:g} s); choose a whole multiple, e.g. "
                f"{max(1, round(every)) * out_dt * tau_s / 60:g}min"
            )
        base = list(range(0, traj.n_frames, stride))
    else:
        stride = 1
        tau_s = dt_min * 60.0 / out_dt
        base = list(range(traj.n_frames))
    picked = _frame_selection(frames, len(base))
    if not picked:
        raise UserError(f"frames={frames!r}: selects no frame of {len(base)}")
    steps = np.diff(picked)
    if len(steps) and np.any(steps != steps[0]):
        raise UserError(f"frames={frames!r}: the frames must be evenly spaced")
    movie_dt = dt_min * (int(steps[0]) if len(steps) else 1)
    src_frames = [base[k] for k in picked]
    positions = traj.positions[src_frames] * r_um
    margin_um = (
        1.5 * r_um if margin is None else parse_lengths(margin, what="margin", counts=(1,))[0]
    )
    shape_zyx = None if shape is None else _voxel_counts(shape)
    shifted, stack_shape, offset = fit_volume(positions, vox, margin_um, shape_zyx)
    n_vox = int(np.prod(stack_shape)) * len(src_frames)
    if n_vox > 2**34:
        raise UserError(f"the movie would hold {n_vox:.3g} voxels; choose a smaller shape")
    n_cells = shifted.shape[1]
    truth = pd.DataFrame(
        {
            "particle": np.tile(np.arange(n_cells), len(src_frames)),
            "frame": np.repeat(np.arange(len(src_frames)), n_cells),
            "x": shifted[:, :, 0].ravel(),
            "y": shifted[:, :, 1].ravel(),
            "z": shifted[:, :, 2].ravel(),
        }
    )
    stem = out.name[: -len(out.suffix)]
    truth_path = out.with_name(stem + ".truth.parquet")
    json_path = out.with_name(stem + ".render.json")
    record = {
        "trajectory": str(trajectory),
        "movie": out.name,
        "truth": truth_path.name,
        "shape_tzyx": [len(src_frames), *stack_shape],
        "voxel_size": {"value": list(vox), "unit": "um", "axes": "x,y,z"},
        "frame_interval": {"value": movie_dt, "unit": "min"},
        "radius": {"value": r_um, "unit": "um", "meaning": "1 R"},
        "tau": {"value": tau_s, "unit": "s"},
        "trajectory_frames": src_frames,
        "offset": {
            "value": list(map(float, offset)),
            "unit": "um",
            "meaning": "x_movie = x_R * radius + offset",
        },
        "cells": n_cells,
        "settings": rs.as_dict(),
        "seed": int(seed),
        "activetissue_version": _version(),
    }
    bar = _progress_bar(len(src_frames), quiet, "rendering", "frame")

    def frames_iter() -> Iterable[np.ndarray]:
        for k, frame in enumerate(iter_render(shifted, stack_shape, rs, seed=seed)):
            yield frame
            bar.update(1)
            if progress is not None:
                progress(k + 1, len(src_frames))

    out.parent.mkdir(parents=True, exist_ok=True)
    tmp_truth = truth_path.with_name(f".{truth_path.name}.tmp")
    tmp_json = json_path.with_name(f".{json_path.name}.tmp")
    try:
        truth.to_parquet(tmp_truth, index=False)
        tmp_json.write_text(json.dumps(json_clean(record), indent=2) + "\n", encoding="utf-8")
        json_path.unlink(missing_ok=True)  # the record says the set is complete: it goes last
        with bar:
            write_movie(
                out,
                frames_iter(),
                voxel_size=vox,
                frame_interval=movie_dt,
                shape=(len(src_frames), *stack_shape),
            )
        os.replace(tmp_truth, truth_path)
        os.replace(tmp_json, json_path)
    finally:
        tmp_truth.unlink(missing_ok=True)
        tmp_json.unlink(missing_ok=True)
    return record
