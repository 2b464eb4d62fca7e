"""Figures of nuclei tracking: detections on a max projection, track lengths, counts per frame.

Every function draws on ``ax`` (or on a new figure when ``ax`` is None) and returns the
figure; it writes nothing (:func:`activetissue.plots.save_figure` does). Figures use the
object-oriented matplotlib API, so nothing touches pyplot's global state or needs a display.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from activetissue.plots.figures import supplied_axes


def _axes(ax: Any, what: str, size: tuple[float, float] = (5.0, 3.8)) -> tuple[Figure, Any]:
    if ax is not None:
        fig, (ax,) = supplied_axes(ax, 1, what)
        return fig, ax
    fig = Figure(figsize=size, layout="constrained", dpi=110)
    return fig, fig.add_subplot()


def plot_detections(
    projection: np.ndarray,
    voxel_size: Sequence[float],
    detections: pd.DataFrame | None = None,
    tracks: pd.DataFrame | None = None,
    *,
    n_tracks: int = 12,
    frame: int | None = None,
    ax: Any = None,
) -> Figure:
    """A maximum projection along z with the frame's detections and a few tracks (x, y in µm).

    Parameters
    ----------
    projection : ndarray (Y, X)
        The maximum projection of one frame.
    voxel_size : (float, float, float)
        Voxel size (x, y, z), µm: sets the axes' extent.
    detections : DataFrame, optional
        Columns x, y (µm) of the frame's detections, drawn as circles.
    tracks : DataFrame, optional
        Columns particle, frame, x, y (µm); the ``n_tracks`` longest are drawn as lines.
    n_tracks : int
        How many tracks to draw.
    frame : int, optional
        Frame number, for the title.
    ax : matplotlib Axes, optional
    """
    fig, ax = _axes(ax, "plot_detections", (5.0, 5.0))
    ny, nx = projection.shape
    vx, vy = float(voxel_size[0]), float(voxel_size[1])
    extent = (-0.5 * vx, (nx - 0.5) * vx, (ny - 0.5) * vy, -0.5 * vy)
    lo, hi = np.percentile(projection, [1, 99.7])
    ax.imshow(projection, cmap="gray", extent=extent, vmin=lo, vmax=max(hi, lo + 1))
    if detections is not None and len(detections):
        ax.scatter(
            detections["x"],
            detections["y"],
            s=30,
            facecolors="none",
            edgecolors="C1",
            linewidths=0.8,
            label=f"{len(detections)} detections",
        )
    if tracks is not None and len(tracks) and n_tracks > 0:
        lengths = tracks.groupby("particle").size().sort_values(ascending=False)
        for k, pid in enumerate(lengths.index[:n_tracks]):
            t = tracks[tracks["particle"] == pid].sort_values("frame")
            ax.plot(t["x"], t["y"], lw=1.0, color=f"C{k % 10}", alpha=0.9)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("y (µm)")
    title = "max projection along z"
    if frame is not None:
        title += f", frame {frame}"
    if tracks is not None and len(tracks) and n_tracks > 0:
        title += f"; {min(n_tracks, tracks['particle'].nunique())} longest tracks"
    ax.set_title(title, fontsize=9)
    if detections is not None and len(detections):
        ax.legend(frameon=False, loc="upper right", fontsize=8, labelcolor="w")
    return fig


def plot_track_lengths(
    lengths: np.ndarray, *, n_frames: int | None = None, ax: Any = None
) -> Figure:
    """Histogram of track lengths (detections per track).

    Parameters
    ----------
    lengths : ndarray of int
        Detections in each track.
    n_frames : int, optional
        Frames in the movie (the longest possible track), marked with a line.
    ax : matplotlib Axes, optional
    """
    fig, ax = _axes(ax, "plot_track_lengths")
    lengths = np.asarray(lengths, dtype=int)
    top = int(max(lengths.max(initial=1), n_frames or 1))
    bins = np.arange(0.5, top + 1.5, max(1, top // 50))
    ax.hist(lengths, bins=bins, color="C0", alpha=0.85)
    if n_frames is not None:
        ax.axvline(n_frames, color="k", ls="--", lw=1.0, label=f"movie length ({n_frames})")
        ax.legend(frameon=False, loc="upper left")
    ax.set_xlabel("track length (detections)")
    ax.set_ylabel("tracks")
    ax.set_title(
        f"{len(lengths)} tracks, mean length {lengths.mean():.1f}" if len(lengths) else "no tracks",
        fontsize=9,
    )
    ax.grid(True, alpha=0.3)
    return fig


def plot_detections_per_frame(
    frames: np.ndarray,
    kept: np.ndarray,
    *,
    candidates: np.ndarray | None = None,
    frame_interval: float | None = None,
    ax: Any = None,
) -> Figure:
    """Nuclei detected in each frame (and the candidates before the filters).

    Parameters
    ----------
    frames : ndarray of int
        Frame numbers.
    kept : ndarray of int
        Detections kept in each frame.
    candidates : ndarray of int, optional
        Candidates found by trackpy before the edge, aggregate and minmass filters.
    frame_interval : float, optional
        Minutes between frames: the x axis is then time in minutes.
    ax : matplotlib Axes, optional
    """
    fig, ax = _axes(ax, "plot_detections_per_frame")
    x = np.asarray(frames, dtype=float)
    label = "frame"
    if frame_interval is not None:
        x = x * frame_interval
        label = "time (min)"
    if candidates is not None:
        ax.plot(x, candidates, color="0.6", lw=1.0, label="candidates")
    ax.plot(x, kept, color="C0", lw=1.6, label="detections kept")
    ax.set_xlabel(label)
    ax.set_ylabel("nuclei per frame")
    top = max(
        np.max(kept, initial=0), np.max(candidates, initial=0) if candidates is not None else 0
    )
    ax.set_ylim(0, 1.15 * top + 1)
    ax.legend(frameon=False, loc="lower left")
    ax.grid(True, alpha=0.3)
    return fig
