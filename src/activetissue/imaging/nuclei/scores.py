"""Detections and tracks scored against the true positions of a rendered movie."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from activetissue.imaging.nuclei.detection import POS


@dataclass(frozen=True)
class DetectionScore:
    """Detections against the true positions.

    Attributes
    ----------
    n_true : int
        True nuclei.
    n_detected : int
        Detections.
    n_matched : int
        One-to-one pairs of a detection and a true nucleus closer than ``max_distance``.
    recall : float
        n_matched / n_true: the share of nuclei found.
    precision : float
        n_matched / n_detected.
    rms_error : (float, float, float)
        Root-mean-square error of the matched positions (x, y, z), µm.
    max_distance : float
        µm.
    """

    n_true: int
    n_detected: int
    n_matched: int
    recall: float
    precision: float
    rms_error: tuple[float, float, float]
    max_distance: float

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def _match(true_pos: np.ndarray, found: np.ndarray, max_distance: float) -> np.ndarray:
    """Index of the detection matched to each true position (−1: none), one to one."""
    from scipy.optimize import linear_sum_assignment
    from scipy.spatial import cKDTree

    out = np.full(len(true_pos), -1, dtype=np.int64)
    if len(true_pos) == 0 or len(found) == 0:
        return out
    k = min(8, len(found))
    dist, idx = cKDTree(found).query(true_pos, k=k, distance_upper_bound=max_distance)
    dist, idx = dist.reshape(len(true_pos), k), idx.reshape(len(true_pos), k)
    ok = np.isfinite(dist)
    if not ok.any():
        return out
    big = 1e6 * (max_distance + 1.0)
    cost = np.full((len(true_pos), len(found)), big)
    rows_i = np.repeat(np.arange(len(true_pos)), k).reshape(len(true_pos), k)
    cost[rows_i[ok], idx[ok]] = dist[ok]
    rows, cols = linear_sum_assignment(cost)
    ok = cost[rows, cols] <= max_distance
    out[rows[ok]] = cols[ok]
    return out


def match_detections(
    truth: pd.DataFrame, detections: pd.DataFrame, max_distance: float = 2.0
) -> tuple[DetectionScore, pd.DataFrame]:
    """Match detections to true positions frame by frame (one to one, closest first).

    Parameters
    ----------
    truth : DataFrame
        Columns particle, frame, x, y, z (µm).
    detections : DataFrame
        Columns frame, x, y, z (µm), optionally particle (the track).
    max_distance : float
        Largest distance of a match, µm.

    Returns
    -------
    score : DetectionScore
    matches : DataFrame
        One row per true position: particle, frame, ``detection`` (row label in
        ``detections``, −1 if unmatched) and ``track`` (the detection's particle, −1).
    """
    rows = []
    errs = []
    n_det = len(detections)
    by_frame = dict(tuple(detections.groupby("frame")))
    for f, tf in truth.groupby("frame"):
        df = by_frame.get(f)
        tp_ = tf[list(POS)].to_numpy()
        if df is None:
            idx = np.full(len(tf), -1)
            labels = np.zeros(0, dtype=np.int64)
        else:
            idx = _match(tp_, df[list(POS)].to_numpy(), max_distance)
            labels = df.index.to_numpy()
            ok = idx >= 0
            errs.append(df[list(POS)].to_numpy()[idx[ok]] - tp_[ok])
        det = np.where(idx >= 0, labels[np.maximum(idx, 0)] if len(labels) else -1, -1)
        if df is not None and "particle" in df:
            parts = df["particle"].to_numpy()
            track = np.where(idx >= 0, parts[np.maximum(idx, 0)], -1)
        else:
            track = np.full(len(tf), -1)
        rows.append(
            pd.DataFrame(
                {
                    "particle": tf["particle"].to_numpy(),
                    "frame": f,
                    "detection": det,
                    "track": track,
                }
            )
        )
    matches = pd.concat(rows, ignore_index=True)
    n_true = len(matches)
    n_matched = int((matches["detection"] >= 0).sum())
    e = np.concatenate(errs) if errs else np.zeros((0, 3))
    rms = tuple(float(v) for v in np.sqrt(np.mean(e**2, axis=0))) if len(e) else (np.nan,) * 3
    score = DetectionScore(
        n_true=n_true,
        n_detected=n_det,
        n_matched=n_matched,
        recall=n_matched / n_true if n_true else float("nan"),
        precision=n_matched / n_det if n_det else float("nan"),
        rms_error=rms,  # type: ignore[arg-type]
        max_distance=float(max_distance),
    )
    return score, matches


def link_recovery(matches: pd.DataFrame) -> float:
    """Share of the true frame-to-frame links kept in the tracks.

    A true link (a nucleus in frames f and f + 1) is kept when both of its detections are
    matched and belong to the same track. ``matches`` is the table of
    :func:`match_detections` computed with linked detections (a ``particle`` column).
    """
    m = matches.sort_values(["particle", "frame"])
    same_cell = (m["particle"].to_numpy()[1:] == m["particle"].to_numpy()[:-1]) & (
        np.diff(m["frame"].to_numpy()) == 1
    )
    track = m["track"].to_numpy()
    kept = same_cell & (track[1:] >= 0) & (track[1:] == track[:-1])
    n = int(same_cell.sum())
    return float(kept.sum() / n) if n else float("nan")
