"""Linking detections into tracks (trackpy's ``link`` on positions in µm) and its statistics."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from activetissue.errors import UserError
from activetissue.imaging.nuclei.detection import POS, trackpy_quiet


@dataclass(frozen=True)
class LinkingStats:
    """What linking made of the detections.

    Attributes
    ----------
    n_tracks : int
        Tracks (including single detections).
    mean_length : float
        Mean number of detections per track.
    median_length : float
        Median number of detections per track.
    n_single : int
        Detections linked to nothing.
    n_links : int
        Links between consecutive detections of a track (across a gap counts once).
    gaps_filled : int
        Links that bridge missed frames (memory).
    frames_bridged : int
        Missed frames inside tracks.
    links_dropped : int
        Track ends followed, within ``memory + 1`` frames, by a track start within the
        search range: links the linker left unmade (ambiguous, or cut by the adaptive
        search where crowded).
    search_range : float
        Largest distance a nucleus moves between frames, µm.
    adaptive_stop : float
        Smallest search range of the adaptive search where crowded, µm.
    memory : int
        Frames a nucleus may be missed.
    """

    n_tracks: int
    mean_length: float
    median_length: float
    n_single: int
    n_links: int
    gaps_filled: int
    frames_bridged: int
    links_dropped: int
    search_range: float
    adaptive_stop: float | None
    memory: int

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def link_nuclei(
    features: pd.DataFrame,
    *,
    search_range: float,
    memory: int = 2,
    adaptive_stop: float | None = None,
    adaptive_step: float = 0.95,
) -> tuple[pd.DataFrame, LinkingStats]:
    """Link detections (columns frame, x, y, z in µm) into tracks with trackpy.

    Parameters
    ----------
    features : DataFrame
        One row per detection; positions in µm.
    search_range : float
        Largest displacement between frames, µm.
    memory : int
        Frames a nucleus may go undetected and keep its track.
    adaptive_stop : float, optional
        Where a subnetwork is too large to solve, the search range is reduced step by step
        (× ``adaptive_step``) down to this value (µm); default 0.2 × ``search_range``.
    adaptive_step : float
        Factor of each reduction.

    Returns
    -------
    tracks : DataFrame
        ``features`` with a ``particle`` column (0, 1, … in order of first appearance),
        sorted by particle and frame.
    stats : LinkingStats
    """
    import trackpy as tp
    from trackpy.linking import SubnetOversizeException

    if search_range <= 0:
        raise UserError(f"search_range={search_range!r}: must be > 0 um")
    if memory < 0:
        raise UserError(f"memory={memory!r}: must be >= 0 frames")
    stop = 0.2 * search_range if adaptive_stop is None else float(adaptive_stop)
    if len(features) == 0:
        raise UserError("no nuclei detected: nothing to link")
    with trackpy_quiet():
        try:
            linked = tp.link(
                features.reset_index(drop=True),
                search_range,
                pos_columns=list(POS),
                memory=int(memory),
                adaptive_stop=stop,
                adaptive_step=adaptive_step,
            )
        except SubnetOversizeException:
            raise UserError(
                f"linking: too many candidate links even at a search range of {stop:g} um; "
                "give a smaller search_range"
            ) from None
    first = linked.groupby("particle")["frame"].transform("min")
    order = np.lexsort((linked["frame"].to_numpy(), linked["particle"].to_numpy(), first))
    linked = linked.iloc[order].reset_index(drop=True)
    codes, _ = pd.factorize(linked["particle"], sort=False)
    linked["particle"] = codes.astype(np.int64)
    return linked, linking_statistics(
        linked, search_range=search_range, memory=memory, adaptive_stop=stop
    )


def linking_statistics(
    tracks: pd.DataFrame,
    *,
    search_range: float,
    memory: int,
    adaptive_stop: float | None = None,
) -> LinkingStats:
    """Count tracks, lengths, gaps and unmade links of a linked table (see LinkingStats)."""
    from scipy.spatial import cKDTree

    frame = tracks["frame"].to_numpy()
    particle = tracks["particle"].to_numpy()
    lengths = np.bincount(particle)
    lengths = lengths[lengths > 0]
    same = particle[1:] == particle[:-1]
    steps = np.diff(frame)[same]
    gaps = steps[steps > 1]
    # Track ends and starts, for links left unmade.
    g = tracks.groupby("particle", sort=False)
    ends = g.tail(1)
    starts = g.head(1)
    last_frame = int(frame.max())
    first_frame = int(frame.min())
    dropped = 0
    ends = ends[ends["frame"] < last_frame]
    starts = starts[starts["frame"] > first_frame]
    if len(ends) and len(starts):
        start_pos = starts[list(POS)].to_numpy()
        start_frame = starts["frame"].to_numpy()
        tree = cKDTree(start_pos)
        for fe, pe in zip(ends["frame"].to_numpy(), ends[list(POS)].to_numpy(), strict=True):
            near = tree.query_ball_point(pe, search_range)
            if any(fe < start_frame[j] <= fe + memory + 1 for j in near):
                dropped += 1
    return LinkingStats(
        n_tracks=int(len(lengths)),
        mean_length=float(lengths.mean()) if len(lengths) else 0.0,
        median_length=float(np.median(lengths)) if len(lengths) else 0.0,
        n_single=int((lengths == 1).sum()),
        n_links=int(same.sum()),
        gaps_filled=int(len(gaps)),
        frames_bridged=int((gaps - 1).sum()),
        links_dropped=int(dropped),
        search_range=float(search_range),
        adaptive_stop=None if adaptive_stop is None else float(adaptive_stop),
        memory=int(memory),
    )
