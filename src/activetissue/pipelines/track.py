"""From microscopy to tracks.

:func:`track_movie` reads a 3D time-lapse of nuclei (:mod:`activetissue.io.movie`), finds
the nuclei in every frame and links them into tracks
(:mod:`activetissue.imaging.nuclei`), and writes to ``out_dir``:

* ``tracks.parquet`` — columns particle, frame, x, y, z (µm), mass, size (µm), signal:
  the trackpy layout that ``activetissue analyze`` reads (``--length-unit um
  --frame-interval …``);
* ``track.json`` — the movie, every parameter used (with the minmass chosen and how),
  per-frame counts (candidates, cut by the edges, outside the aggregate, below minmass,
  kept), the linking statistics, any notes, and under ``"options"`` the
  :class:`~activetissue.pipelines.tracking_options.TrackingOptions` of the run
  (``TrackingOptions.from_dict(record["options"])`` reads them back);
* figures ``projection``, ``track_lengths`` and ``detections`` in the formats asked for.

The steps: the options (:class:`TrackingOptions`, from an object and/or keywords), the
movie read and the feature geometry in its voxels, detection (:func:`detect_movie`),
linking (:func:`~activetissue.imaging.nuclei.link_nuclei`), the record and the outputs.

Everything is first written to a hidden folder inside ``out_dir`` and moved into place at
the end, ``track.json`` last: a ``track.json`` says its outputs are complete, and an
interrupted or failed run leaves no new file behind (and removes the old ``track.json``
only when replacing the set).

The reverse, a simulated trajectory rendered as a movie, is
:mod:`activetissue.pipelines.render`.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue.assays.common import parse_formats
from activetissue.errors import UserError
from activetissue.imaging.nuclei import (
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
from activetissue.io.jsonio import json_clean
from activetissue.io.movie import Movie, read_movie
from activetissue.pipelines.tracking_options import DEFAULT_MEMORY as DEFAULT_MEMORY
from activetissue.pipelines.tracking_options import TrackingOptions

TRACK_COLUMNS = ("particle", "frame", "x", "y", "z", "mass", "size", "signal")
COUNT_COLUMNS = ("candidates", "cut_by_edges", "outside_aggregate", "below_minmass", "kept")
"""The per-frame counts of ``track.json``, in the order a nucleus is filtered."""


def version_string() -> str:
    """The package's version, recorded in every output."""
    try:
        from activetissue import __version__
    except ImportError:  # pragma: no cover
        return "unknown"
    return __version__


def progress_bar(total: int, quiet: bool, desc: str, unit: str) -> Any:
    """A tqdm bar (nothing drawn when ``quiet``, or for runs under a second)."""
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
        (:func:`~activetissue.imaging.nuclei.choose_minmass`).
    threshold : float, optional
        See :func:`~activetissue.imaging.nuclei.locate_frame`.
    refine : str
        See :func:`~activetissue.imaging.nuclei.locate_frame`.
    aggregate : bool
        Drop features outside the aggregate.
    edges : bool
        Drop features cut by the stack's faces.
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
    bar = progress_bar(n, quiet, "detecting nuclei", "frame")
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
    from activetissue.plots import save_figure

    return [p.name for p in save_figure(fig, directory, stem, formats)]


# --------------------------------------------------------------------------- track


def track_movie(
    movie: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    options: TrackingOptions | None = None,
    *,
    workers: int = 1,
    formats: str | Iterable[str] = ("png",),
    quiet: bool = True,
    **overrides: Any,
) -> dict[str, Any]:
    """Track the nuclei of a 3D time-lapse and write tracks, a record and figures.

    Parameters
    ----------
    movie : path-like or str
        A 4D TIFF (ImageJ hyperstack, OME-TIFF), a folder of 3D TIFFs or a glob of them
        (:func:`~activetissue.io.movie.read_movie`).
    out_dir : path-like
        Output folder (created if needed).
    options : TrackingOptions, optional
        How the movie is read, its nuclei detected and linked
        (:class:`~activetissue.pipelines.tracking_options.TrackingOptions`; its
        ``diameter`` is required, in µm).
    workers : int
        Processes for detection (the results do not depend on it).
    formats : str or iterable of str
        Figure formats among png, svg, pdf.
    quiet : bool
        No progress bar.
    **overrides
        :class:`~activetissue.pipelines.tracking_options.TrackingOptions` fields, applied
        over ``options``: ``diameter`` (``"8um"``, ``"8,8,12um"``), ``voxel_size``,
        ``frame_interval``, ``channel``, ``axes``, ``separation``, ``minmass``,
        ``threshold``, ``refine``, ``aggregate``, ``edges``, ``search_range``,
        ``expected_step``, ``memory``; lengths in µm unless they carry a unit.

    Returns
    -------
    dict
        The record written to ``track.json``; its ``"options"`` entry is
        ``options.to_dict()`` (lengths in µm, the frame interval in min).

    Raises
    ------
    UserError
        A setting out of range, a movie that cannot be read or lacks its voxel size or
        frame interval, or no nucleus kept; nothing is written then.
    """
    opts = _options(options, overrides)
    if int(workers) < 1:
        raise UserError(f"workers={workers!r}: must be >= 1")
    fmts = parse_formats(formats)
    mov, geometry = _open_movie(movie, opts)
    detections, counts, choice, projection = _detect(mov, geometry, opts, int(workers), quiet)
    srange, srange_rule = opts.search_range_um()
    tracks, stats = link_nuclei(detections, search_range=srange, memory=opts.memory)
    tracks = tracks[list(TRACK_COLUMNS)]
    record = _track_record(
        mov, geometry, choice, counts, stats, (srange, srange_rule), opts, int(workers)
    )
    figures = (projection, detections, counts, stats)
    _write_outputs(Path(out_dir), record, tracks, mov, figures, fmts)
    return record


def _options(
    options: TrackingOptions | None = None, overrides: Mapping[str, Any] | None = None
) -> TrackingOptions:
    """``options`` (default: the defaults) with ``overrides`` applied, validated.

    Raises
    ------
    TypeError
        An override that is not a field (as for an unknown keyword argument).
    UserError
        A value out of range, naming the field.
    """
    return TrackingOptions.from_keywords(overrides or {}, options, caller="track_movie")


def _open_movie(
    movie: str | os.PathLike[str], options: TrackingOptions
) -> tuple[Movie, FeatureGeometry]:
    """The movie, read as ``options`` say, and the feature geometry in its voxels.

    Raises
    ------
    UserError
        The movie lacks its voxel size or frame interval (and ``options`` do not give
        them), or the diameter spans fewer than 3 voxels along an axis.
    """
    mov = read_movie(
        movie,
        channel=options.channel,
        axes=options.axes,
        voxel_size=options.voxel_size,  # type: ignore[arg-type]
        frame_interval=options.frame_interval,  # type: ignore[arg-type]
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
    geometry = feature_geometry(
        options.diameter,  # type: ignore[arg-type]
        mov.voxel_size,
        separation=options.separation,  # type: ignore[arg-type]
    )
    return mov, geometry


def _detect(
    mov: Movie, geometry: FeatureGeometry, opts: TrackingOptions, workers: int, quiet: bool
) -> tuple[pd.DataFrame, pd.DataFrame, MinmassChoice, np.ndarray]:
    """:func:`detect_movie` with the options' settings; the movie is closed after."""
    try:
        detections, counts, choice, projection = detect_movie(
            mov,
            geometry,
            minmass=opts.minmass,
            threshold=opts.threshold,
            refine=opts.refine,
            aggregate=opts.aggregate,
            edges=opts.edges,
            workers=workers,
            quiet=quiet,
        )
    finally:
        mov.close()
    if len(detections) == 0:
        raise UserError(
            f"{mov.source}: no nuclei kept in any frame (minmass {choice.value:.4g}); check "
            "the diameter, channel, minmass and the filters"
        )
    return detections, counts, choice, projection


TRACK_UNITS = {
    "particle": "1",
    "frame": "frame",
    "x": "um",
    "y": "um",
    "z": "um",
    "mass": "band-passed counts",
    "size": "um",
    "signal": "band-passed counts",
}
"""The unit of each column of ``tracks.parquet``, as ``track.json`` records them."""


def _write_outputs(
    out: Path,
    record: dict[str, Any],
    tracks: pd.DataFrame,
    mov: Movie,
    figures: tuple[np.ndarray, pd.DataFrame, pd.DataFrame, Any],
    formats: Sequence[str],
) -> None:
    """Tracks, figures and ``track.json`` (last) into ``out``, all or nothing."""
    projection, detections, counts, stats = figures
    staging = _Staging(out, "track.json")
    try:
        tracks.to_parquet(staging.path("tracks.parquet"), index=False)
        outputs: dict[str, Any] = {"tracks.parquet": dict(TRACK_UNITS)}
        outputs.update(
            _tracking_figures(
                staging.dir, formats, projection, detections, tracks, counts, mov, stats
            )
        )
        record["outputs"] = outputs
        text = json.dumps(json_clean(record), indent=2, allow_nan=False) + "\n"
        staging.path("track.json").write_text(text, encoding="utf-8")
        staging.commit()
    except BaseException:
        staging.discard()
        raise


def _track_record(
    mov: Movie,
    geometry: FeatureGeometry,
    choice: MinmassChoice,
    counts: pd.DataFrame,
    stats: Any,
    search_range: tuple[float, str],
    options: TrackingOptions,
    workers: int,
) -> dict[str, Any]:
    vox = mov.voxel_size
    assert vox is not None and mov.frame_interval is not None
    srange, srange_rule = search_range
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
            "threshold": options.threshold if options.threshold is not None else "auto",
            "refine": options.refine,
            "aggregate_filter": options.aggregate,
            "edge_filter": options.edges,
            "workers": workers,
            "totals": {k: int(counts[k].sum()) for k in COUNT_COLUMNS},
        },
        "linking": {
            "engine": "trackpy.link (positions in um)",
            "search_range": {"value": srange, "unit": "um", "rule": srange_rule},
            "memory": {"value": options.memory, "unit": "frames"},
            "statistics": stats.as_dict(),
        },
        "options": options.to_dict(),
        "per_frame": counts.to_dict(orient="list"),
        "analyze_with": (
            f"activetissue analyze tracks.parquet --length-unit um --frame-interval "
            f"{mov.frame_interval:g}min --radius <cell radius, e.g. 8um>"
        ),
        "notes": list(mov.notes),
        "activetissue_version": version_string(),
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
    fig = plot_detections(projection, mov.voxel_size, first, tracks, frame=0)
    out = {"projection": _save_figure(fig, directory, "projection", formats)}
    lengths = tracks.groupby("particle").size().to_numpy()
    fig = plot_track_lengths(lengths, n_frames=mov.n_frames)
    out["track_lengths"] = _save_figure(fig, directory, "track_lengths", formats)
    fig = plot_detections_per_frame(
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
