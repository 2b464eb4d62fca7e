"""From simulations to microscopy.

:func:`render_trajectory` turns a simulated trajectory (GSD, units R and τ) into a
microscopy-like movie (:mod:`activetissue.imaging.render`) and writes beside it the true
positions (``<movie>.truth.parquet``, the columns of :mod:`activetissue.pipelines.track`'s
tracks, in µm) and the rendering parameters (``<movie>.render.json``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_path, json_clean
from activetissue.io.movie import parse_interval, parse_lengths
from activetissue.pipelines.render_files import beside_movie
from activetissue.pipelines.render_options import RENDER_SETTINGS, RenderOptions, voxel_counts
from activetissue.pipelines.track import progress_bar, version_string

if TYPE_CHECKING:
    from activetissue.imaging.render import RenderSettings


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


def render_trajectory(
    trajectory: str | os.PathLike[str],
    out_path: str | os.PathLike[str],
    options: RenderOptions | None = None,
    *,
    seed: int = 0,
    quiet: bool = True,
    progress: Callable[[int, int], None] | None = None,
    **fields: Any,
) -> dict[str, Any]:
    """Render a simulated trajectory as a 4D movie, with the truth written beside it.

    ``render_trajectory(gsd, "m.tif", snr=8.0, frames="0:6:2")`` and
    ``render_trajectory(gsd, "m.tif", RenderOptions(snr=8.0, frames="0:6:2"))`` are the same
    movie.

    Parameters
    ----------
    trajectory : path-like
        GSD trajectory (cell centres in R, times in τ).
    out_path : path-like
        The movie (``.tif``); ``<stem>.truth.parquet`` (particle, frame, x, y, z in µm, in
        the movie's coordinates: voxel (0, 0, 0) centred at the origin) and
        ``<stem>.render.json`` are written beside it.
    options : RenderOptions, optional
        How the movie is made (default: the defaults of every field): its geometry
        (``voxel_size`` and ``margin`` in µm, ``radius`` the length unit R in µm,
        ``frame_interval`` in min, ``tau`` in s, ``frames``, ``shape`` in voxels) and its
        optics and noise (``snr``, ``nucleus_sigma`` and ``psf_sigma`` in µm,
        ``background`` and ``read_noise`` in photons, ``gain``, ``offset``,
        ``brightness_spread``, ``bleaching``, ``attenuation_length`` in µm).
    seed : int
        Seed of the noise and of the brightness spread.
    quiet : bool
        No progress bar.
    progress : callable, optional
        Called as ``progress(done, total)`` after each frame.
    **fields
        Fields of :class:`~activetissue.pipelines.render_options.RenderOptions`
        (``snr=8.0``, ``voxel_size="0.86,0.86,4"``), applied on ``options``.

    Returns
    -------
    dict
        The record written to ``<stem>.render.json``.

    Raises
    ------
    TypeError
        A keyword that is no option (as Python reports an unknown keyword argument).
    UserError
        A value out of range, naming it; a movie that is not a TIFF; frames the trajectory
        does not have.
    """
    o = RenderOptions.from_keywords(fields, options, caller="render_trajectory")
    from activetissue.imaging.render import fit_volume
    from activetissue.io.trajectory import read_trajectory

    out = Path(out_path)
    if out.suffix.lower() not in (".tif", ".tiff"):
        raise UserError(f"{out}: the movie must be a .tif or .tiff file")
    vox = parse_lengths(o.voxel_size, what="voxel_size", counts=(3,))
    r_um = parse_lengths(o.radius, what="radius", counts=(1,))[0]
    rs = _render_settings(vox, o)
    traj = read_trajectory(trajectory)
    src_frames, movie_dt, tau_s = _movie_frames(traj, trajectory, o.frame_interval, o.tau, o.frames)
    positions = traj.positions[src_frames] * r_um
    margin_um = (
        1.5 * r_um if o.margin is None else parse_lengths(o.margin, what="margin", counts=(1,))[0]
    )
    shape_zyx = None if o.shape is None else voxel_counts(o.shape)
    shifted, stack_shape, offset = fit_volume(positions, vox, margin_um, shape_zyx)
    n_vox = int(np.prod(stack_shape)) * len(src_frames)
    if n_vox > 2**34:
        raise UserError(f"the movie would hold {n_vox:.3g} voxels; choose a smaller shape")
    truth_path = beside_movie(out)[0]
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
        "cells": shifted.shape[1],
        "settings": rs.as_dict(),
        "seed": int(seed),
        "activetissue_version": version_string(),
    }
    _write_rendered(
        out, shifted, stack_shape, rs, record, seed=seed, quiet=quiet, progress=progress
    )
    return record


def _render_settings(vox: tuple[float, ...], options: RenderOptions) -> RenderSettings:
    """The :class:`RenderSettings` of the options (the PSF's widths read in µm)."""
    from activetissue.imaging.render import RenderSettings

    given = {name: getattr(options, name) for name in RENDER_SETTINGS}
    given["psf_sigma"] = parse_lengths(given["psf_sigma"], what="psf_sigma", counts=(3,))
    return RenderSettings(voxel_size=vox, **given)  # type: ignore[arg-type]


def _movie_frames(
    traj: Any,
    trajectory: str | os.PathLike[str],
    frame_interval: str | float,
    tau: str | float | None,
    frames: str | None,
) -> tuple[list[int], float, float]:
    """Which trajectory frames the movie shows, its frame interval (min) and τ (s)."""
    from activetissue.units import to_unit

    times = np.asarray(traj.times, dtype=np.float64)
    if len(times) > 1:
        dts = np.diff(times)
        out_dt = float(np.median(dts))
        if out_dt <= 0 or np.any(np.abs(dts - out_dt) > 1e-6 * out_dt + 1e-9):
            raise UserError(f"{trajectory}: frame times are not evenly spaced")
    else:
        out_dt = 1.0
    dt_min = parse_interval(frame_interval)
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
        tau_s = dt_min * 60.0 / out_dt
        base = list(range(traj.n_frames))
    picked = _frame_selection(frames, len(base))
    if not picked:
        raise UserError(f"frames={frames!r}: selects no frame of {len(base)}")
    steps = np.diff(picked)
    if len(steps) and np.any(steps != steps[0]):
        raise UserError(f"frames={frames!r}: the frames must be evenly spaced")
    movie_dt = dt_min * (int(steps[0]) if len(steps) else 1)
    return [base[k] for k in picked], movie_dt, tau_s


def _write_rendered(
    out: Path,
    shifted: np.ndarray,
    stack_shape: tuple[int, int, int],
    rs: RenderSettings,
    record: dict[str, Any],
    *,
    seed: int,
    quiet: bool,
    progress: Callable[[int, int], None] | None,
) -> None:
    """Render and write the movie, its truth (µm, movie coordinates) and its record."""
    from activetissue.imaging.render import iter_render
    from activetissue.io.movie import write_movie

    n_frames, n_cells = shifted.shape[:2]
    truth = pd.DataFrame(
        {
            "particle": np.tile(np.arange(n_cells), n_frames),
            "frame": np.repeat(np.arange(n_frames), n_cells),
            "x": shifted[:, :, 0].ravel(),
            "y": shifted[:, :, 1].ravel(),
            "z": shifted[:, :, 2].ravel(),
        }
    )
    truth_path, json_path = beside_movie(out)
    bar = progress_bar(n_frames, quiet, "rendering", "frame")

    def frames_iter() -> Iterable[np.ndarray]:
        for k, frame in enumerate(iter_render(shifted, stack_shape, rs, seed=seed)):
            yield frame
            bar.update(1)
            if progress is not None:
                progress(k + 1, n_frames)

    # The record says the set is complete: it is renamed into place last (the blocks end
    # inner first), and only once the movie and the truth are.
    with atomic_path(json_path) as tmp_json, atomic_path(truth_path) as tmp_truth:
        truth.to_parquet(tmp_truth, index=False)
        tmp_json.write_text(json.dumps(json_clean(record), indent=2) + "\n", encoding="utf-8")
        json_path.unlink(missing_ok=True)
        with bar:
            write_movie(
                out,
                frames_iter(),
                voxel_size=rs.voxel_size,
                frame_interval=record["frame_interval"]["value"],
                shape=(n_frames, *stack_shape),
            )
