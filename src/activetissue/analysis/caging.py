"""Cage-breaking events in single-cell trajectories.

The paper (SI Fig. S5) describes caged trajectories as "long periods where cell displacements
are small compared to the cell radii punctuated by a period of directed travel that traverses
roughly a cell diameter". This module turns that description into a criterion.

Criterion
---------
1. **Segments.** Each track is cut greedily, in time order, into segments: a segment grows as
   long as the next detected position lies within ``cage_radius`` of the mean of the
   segment's positions so far; the first position outside starts a new segment.
2. **Cages.** A segment is a cage when it lasts at least ``min_stay`` (time from its first to
   its last frame).
3. **Events.** Two consecutive cages of a track make a cage-breaking event when
   (a) the distance between their mean positions is at least ``min_jump``,
   (b) the travel between them is fast: the mean of the last three positions of the first cage
   and the mean of the first three of the second are also at least ``min_jump`` apart (a
   walker that diffuses slowly from one cage into the next fails this), and
   (c) the time between the end of the first and the start of the second (the transit, spent
   in short segments) is at most ``max_transit``.
   Two jumps within one transit make one event, with the total jump length.

Defaults, in units of the cell radius R: ``cage_radius`` = 0.5 R, ``min_jump`` = 1 R (the
paper's jumps are about a diameter, 2 R; half of that keeps jumps of neighbours that shift
by one position); ``min_stay`` = 10 frames and ``max_transit`` = ``min_stay``. Give the
lengths in the positions' unit (e.g. 4 µm for R = 8 µm) and the times in the frame times'
unit.
"""

from __future__ import annotations

import itertools

import numba
import numpy as np
import pandas as pd

EVENT_COLUMNS = (
    "track",
    "start_time",
    "end_time",
    "jump_length",
    "stay_before",
    "stay_after",
)


@numba.njit(cache=True)
def _segments(pos, cage_radius):  # pragma: no cover - compiled
    """Greedy segmentation of one track: (first frame, last frame, centroid) per segment."""
    n_frames, d = pos.shape
    starts = np.empty(n_frames, np.int64)
    ends = np.empty(n_frames, np.int64)
    cents = np.empty((n_frames, d))
    n_seg = 0
    total = np.zeros(d)
    count = 0
    start = -1
    last = -1
    r2 = cage_radius * cage_radius
    for t in range(n_frames):
        if not np.isfinite(pos[t, 0]):
            continue
        inside = count > 0
        if inside:
            dist2 = 0.0
            for a in range(d):
                diff = pos[t, a] - total[a] / count
                dist2 += diff * diff
            inside = dist2 <= r2
        if not inside:
            if count > 0:
                starts[n_seg] = start
                ends[n_seg] = last
                for a in range(d):
                    cents[n_seg, a] = total[a] / count
                n_seg += 1
            total[:] = 0.0
            count = 0
            start = t
        for a in range(d):
            total[a] += pos[t, a]
        count += 1
        last = t
    if count > 0:
        starts[n_seg] = start
        ends[n_seg] = last
        for a in range(d):
            cents[n_seg, a] = total[a] / count
        n_seg += 1
    return starts[:n_seg], ends[:n_seg], cents[:n_seg]


def _edge_distance(track: np.ndarray, s_a: int, e_a: int, s_b: int, e_b: int) -> float:
    """Distance between the last three positions of cage a and the first three of cage b."""
    a = track[s_a : e_a + 1]
    a = a[np.isfinite(a[:, 0])][-3:]
    b = track[s_b : e_b + 1]
    b = b[np.isfinite(b[:, 0])][:3]
    return float(np.linalg.norm(b.mean(axis=0) - a.mean(axis=0)))


def cage_breaking_events(
    positions: np.ndarray,
    times: np.ndarray,
    *,
    cage_radius: float = 0.5,
    min_jump: float = 1.0,
    min_stay: float | None = None,
    max_transit: float | None = None,
    track_ids: np.ndarray | None = None,
) -> pd.DataFrame:
    """Find cage-breaking events (long stay, jump, long stay) in every track.

    Parameters
    ----------
    positions : ndarray (n_tracks, n_frames, dim)
        Positions in a length unit L, NaN where a track has no detection.
    times : ndarray (n_frames,)
        Frame times in a time unit T.
    cage_radius : float
        Largest distance (L) from the running mean of a cage (default 0.5, i.e. R/2 in
        simulation units).
    min_jump : float
        Smallest distance (L) between the centres of two cages (default 1, i.e. R).
    min_stay : float, optional
        Shortest cage duration (T); default 10 frame intervals.
    max_transit : float, optional
        Longest time (T) between two cages; default ``min_stay``.
    track_ids : ndarray, optional
        Labels for the ``track`` column (default: track index).

    Returns
    -------
    DataFrame
        One row per event, columns ``track``, ``start_time`` (end of the first cage, T),
        ``end_time`` (start of the second cage, T), ``jump_length`` (L), ``stay_before`` and
        ``stay_after`` (durations of the two cages, T).
    """
    pos = np.asarray(positions, dtype=np.float64)
    times = np.asarray(times, dtype=np.float64)
    if pos.ndim == 2:
        pos = pos[..., None]
    interval = float(np.median(np.diff(times))) if len(times) > 1 else 1.0
    stay = 10.0 * interval if min_stay is None else float(min_stay)
    transit = stay if max_transit is None else float(max_transit)
    ids = np.arange(len(pos)) if track_ids is None else np.asarray(track_ids)
    rows: list[tuple] = []
    for i in range(len(pos)):
        starts, ends, cents = _segments(np.ascontiguousarray(pos[i]), float(cage_radius))
        duration = times[ends] - times[starts]
        cage = np.flatnonzero(duration >= stay - 1e-9 * interval)
        for a, b in itertools.pairwise(cage):
            jump = float(np.linalg.norm(cents[b] - cents[a]))
            gap = times[starts[b]] - times[ends[a]]
            if jump < min_jump or gap > transit + 1e-9 * interval:
                continue
            if _edge_distance(pos[i], starts[a], ends[a], starts[b], ends[b]) >= min_jump:
                rows.append(
                    (
                        ids[i],
                        float(times[ends[a]]),
                        float(times[starts[b]]),
                        jump,
                        float(duration[a]),
                        float(duration[b]),
                    )
                )
    return pd.DataFrame(rows, columns=list(EVENT_COLUMNS))
