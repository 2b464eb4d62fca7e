"""Experimental cell tracks: trackpy tables (CSV, Parquet) and TrackMate exports (CSV, XML).

Every reader returns a :class:`Tracks`: a dense array ``positions[n_tracks, n_frames, dim]``
(float64, NaN where a track has no detection in a frame) on a regular grid of frame times.
Simulation trajectories convert to the same representation with
:meth:`activetissue.io.trajectory.Trajectory.to_tracks`, so every analysis takes one kind of
input.

Accepted tables
---------------
* trackpy (CSV or Parquet): columns ``particle``, ``frame``, ``x``, ``y`` and optionally
  ``z`` (2D data has no ``z``). Positions in the unit the user names (``length_unit``), frames
  are integers, the frame interval is the user's (``frame_interval="2min"``). The file
  carries no units: without them positions are taken as px and time is measured in frames,
  and ``Tracks.units_assumed`` says so (``activetissue analyze`` refuses such tracks unless
  told ``--assume-pixels``).
* TrackMate spot table (CSV): columns ``TRACK_ID``, ``FRAME``, ``POSITION_X/Y/Z`` and
  ``POSITION_T``. Recent TrackMate versions write three more header rows under the column
  names (long names, short names, units); they are recognised and the units row is read.
  Spots without a ``TRACK_ID`` (not linked into a track) are ignored and counted.
* TrackMate XML: spots, tracks (as edges between spots), units (``<Model spatialunits
  timeunits>``) and the frame interval (``<Settings><ImageData timeinterval>``). A track
  that splits or merges is cut into its unbranched segments, each a track.

Checks and repairs (never a silent wrong answer)
------------------------------------------------
* a missing column, a non-numeric or non-finite value, a non-integer frame: UserError naming
  the column and line (row, for Parquet);
* a missing position (NaN): UserError, or with ``drop_nan=True`` the row is dropped (reported);
* two rows for the same track and frame: UserError, or with ``duplicates="first"`` /
  ``"mean"`` the first row / the mean position is kept (reported);
* rows not sorted by track and frame: sorted (reported);
* a ``z`` column with one value throughout (TrackMate writes z = 0 for 2D images): the data
  are treated as 2D (reported), because the non-Gaussian parameter depends on the dimension;
* tracks with fewer than ``min_track_length`` detections (default
  :data:`DEFAULT_MIN_TRACK_LENGTH` = 10) are dropped and counted; missing frames inside a
  track (gaps) are kept as NaN. A track's length is its number of detected frames.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.io.trackmate import parse_trackmate_xml
from activetissue.units import conversion_factor, normalize_unit, parse_quantity

DEFAULT_MIN_TRACK_LENGTH = 10
"""Default minimum number of detected frames for a track to be kept."""

TRACKPY_COLUMNS = ("particle", "frame", "x", "y", "z")
TRACKMATE_COLUMNS = ("TRACK_ID", "FRAME", "POSITION_X", "POSITION_Y", "POSITION_Z", "POSITION_T")
DUPLICATE_POLICIES = ("error", "first", "mean")


@dataclass(frozen=True)
class Tracks:
    """Cell tracks on a regular grid of frames.

    Attributes
    ----------
    positions : ndarray, shape (n_tracks, n_frames, dim), float64
        Positions in ``length_unit``; NaN where the track has no detection.
    times : ndarray, shape (n_frames,)
        Time of each frame in ``time_unit`` (frame number × frame interval).
    frames : ndarray, shape (n_frames,), int
        Frame numbers as in the source.
    track_ids : ndarray, shape (n_tracks,)
        Track labels as in the source.
    frame_interval : float
        Time between frames in ``time_unit``.
    time_unit : str
        Canonical name of the time unit (see :mod:`activetissue.units`); ``"frame"`` when
        the time between frames is not known.
    length_unit : str
        Canonical name of the length unit; ``"px"`` when the positions are in pixels.
    notes : tuple of str
        Repairs and removals applied while reading, one line each.
    n_dropped : int
        Tracks removed (too short, or empty after skipping frames).
    source : str
        Where the tracks came from.
    units_assumed : tuple of str
        ``"length"`` and/or ``"time"`` when neither the file nor the caller gave that
        unit, so that positions are taken as px or time is measured in frames. An analysis
        refuses such tracks unless told to assume them
        (:func:`activetissue.pipelines.analyze.analyze_path`).
    """

    positions: np.ndarray
    times: np.ndarray
    frames: np.ndarray
    track_ids: np.ndarray
    frame_interval: float
    time_unit: str
    length_unit: str
    notes: tuple[str, ...] = ()
    n_dropped: int = 0
    source: str = ""
    units_assumed: tuple[str, ...] = ()

    @property
    def n_tracks(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[1])

    @property
    def dim(self) -> int:
        return int(self.positions.shape[2])

    @property
    def present(self) -> np.ndarray:
        """Boolean (n_tracks, n_frames): the track has a detection in the frame."""
        return np.isfinite(self.positions[..., 0])

    def track_lengths(self) -> np.ndarray:
        """Number of detected frames of each track."""
        return self.present.sum(axis=1)

    @classmethod
    def from_dataframe(
        cls,
        df: pd.DataFrame,
        *,
        frame_interval: str | float | None = None,
        length_unit: str | None = None,
        track: str | None = None,
        min_track_length: int = 1,
        duplicates: str = "error",
        drop_nan: bool = False,
        source: str = "DataFrame",
    ) -> Tracks:
        """Tracks from a table with one row per detection (a trackpy or TrackMate frame).

        Parameters
        ----------
        df : DataFrame
            Columns: the track label (``particle``, as trackpy writes it, or ``track``, or
            ``TRACK_ID`` — or name it with ``track``), ``frame`` (integer), ``x``, ``y``
            and optionally ``z``, in ``length_unit``. TrackMate spot tables (``TRACK_ID``,
            ``FRAME``, ``POSITION_X/Y/Z``) are recognised as such.
        frame_interval : str or float, optional
            Time between frames, e.g. ``"2min"``; without it time is measured in frames,
            reported in ``units_assumed`` (a table from :meth:`to_dataframe` carries its
            interval and units in ``attrs``).
        length_unit : str, optional
            Unit of the positions, e.g. ``"um"``; without it, pixels (``px``), reported in
            ``units_assumed``.
        track : str, optional
            Name of the track-label column if it is none of the above.
        min_track_length : int
            Tracks with fewer detected frames are dropped (default here: keep every track).
        duplicates : {"error", "first", "mean"}
            What to do with two rows for the same track and frame, as for
            :func:`read_tracks`.
        drop_nan : bool
            Drop rows with a missing position instead of raising.
        source : str
            How messages name the table.

        Returns
        -------
        Tracks
        """
        if not isinstance(df, pd.DataFrame):
            raise UserError(f"{source}: expected a pandas DataFrame, got {type(df).__name__}")
        table = df.reset_index(drop=True)
        # A table written by to_dataframe carries its units in .attrs.
        attrs = getattr(df, "attrs", {}) or {}
        if length_unit is None and attrs.get("length_unit"):
            length_unit = str(attrs["length_unit"])
        if isinstance(frame_interval, int | float) and attrs.get("time_unit"):
            frame_interval = f"{float(frame_interval)!r}{attrs['time_unit']}"
        elif frame_interval is None and attrs.get("frame_interval") and attrs.get("time_unit"):
            frame_interval = f"{float(attrs['frame_interval'])!r}{attrs['time_unit']}"
        cols = set(map(str, table.columns))
        if not {"TRACK_ID", "POSITION_X"} <= cols:
            label = track or next((c for c in ("particle", "track") if c in cols), None)
            if label is None:
                raise UserError(
                    f"{source}: no track column (expected 'particle' or 'track', or name it "
                    f"with track=...); found: {', '.join(map(str, table.columns[:12]))}"
                )
            if label not in cols:
                raise UserError(f"{source}: track={label!r} is not a column")
            if label != "particle":
                table = table.drop(columns=["particle"], errors="ignore")
                table = table.rename(columns={label: "particle"})
        opts: dict[str, Any] = dict(
            frame_interval=frame_interval,
            length_unit=length_unit,
            min_track_length=_checks.integer("min_track_length", min_track_length, minimum=1),
            duplicates=_checks.choice("duplicates", duplicates, DUPLICATE_POLICIES),
            drop_nan=bool(drop_nan),
        )
        return _from_table(table, Path(source), row_label="row", first_row=0, **opts)

    def to_dataframe(self) -> pd.DataFrame:
        """One row per detection: ``particle``, ``frame``, ``t`` (``time_unit``), ``x``,
        ``y`` [, ``z``] (``length_unit``) — the layout trackpy writes and
        :meth:`from_dataframe` reads back."""
        track_idx, frame_idx = np.nonzero(self.present)
        data: dict[str, Any] = {
            "particle": self.track_ids[track_idx],
            "frame": self.frames[frame_idx],
            "t": self.times[frame_idx],
        }
        for k, name in enumerate("xyz"[: self.dim]):
            data[name] = self.positions[track_idx, frame_idx, k]
        out = pd.DataFrame(data)
        out.attrs.update(
            time_unit=self.time_unit,
            length_unit=self.length_unit,
            frame_interval=self.frame_interval,
        )
        return out

    def with_note(self, note: str) -> Tracks:
        return replace(self, notes=(*self.notes, note))

    def skip(self, duration: float) -> Tracks:
        """Discard the frames before ``times[0] + duration`` (``duration`` in ``time_unit``).

        Tracks left without any detection are removed and counted in ``n_dropped``.
        """
        if duration <= 0:
            return self
        keep = self.times >= self.times[0] + duration - 1e-9 * max(self.frame_interval, 1.0)
        if not keep.any():
            raise UserError(
                f"{self.source}: skipping {duration:g} {self.time_unit} leaves no frames "
                f"(the data span {self.times[-1] - self.times[0]:g} {self.time_unit})"
            )
        out = replace(
            self,
            positions=self.positions[:, keep],
            times=self.times[keep],
            frames=self.frames[keep],
        )
        return out.drop_short(1, reason="empty after skipping the first frames")

    def drop_short(self, min_length: int, reason: str | None = None) -> Tracks:
        """Remove tracks with fewer than ``min_length`` detected frames (noted and counted)."""
        lengths = self.track_lengths()
        keep = lengths >= min_length
        n_drop = int((~keep).sum())
        if n_drop == 0:
            return self
        if not keep.any():
            raise UserError(
                f"{self.source}: no track has at least {min_length} detected frames "
                f"(longest: {int(lengths.max(initial=0))})"
            )
        why = reason or f"shorter than {min_length} frames"
        positions = self.positions[keep]
        # Frames at either end with no detection left are cut off.
        seen = np.flatnonzero(np.isfinite(positions[..., 0]).any(axis=0))
        span = slice(int(seen[0]), int(seen[-1]) + 1)
        return replace(
            self,
            positions=positions[:, span],
            times=self.times[span],
            frames=self.frames[span],
            track_ids=self.track_ids[keep],
            n_dropped=self.n_dropped + n_drop,
            notes=(*self.notes, f"dropped {n_drop} of {len(keep)} tracks ({why})"),
        )


# --------------------------------------------------------------------------- simulations


def tracks_from_frames(positions: np.ndarray, times: np.ndarray, source: str = "") -> Tracks:
    """Cell centres over time, ``positions[frame, cell, xyz]`` (R) at ``times`` (τ), as Tracks.

    The axis order of a trajectory (frames first) becomes that of Tracks (tracks first).

    Raises
    ------
    UserError
        If the frame times are not evenly spaced.
    """
    times = np.asarray(times, dtype=np.float64)
    n = len(times)
    interval = float((times[-1] - times[0]) / (n - 1)) if n > 1 else 1.0
    if n > 1:
        if interval <= 0:
            raise UserError(f"{source}: frame times do not increase")
        dev = np.abs(np.diff(times) - interval)
        bad = np.flatnonzero(dev > 1e-6 * interval + 1e-9)
        if bad.size:
            raise UserError(
                f"{source}: frame times are not evenly spaced (frame {int(bad[0]) + 1} at "
                f"t = {times[bad[0] + 1]:g}, expected every {interval:g} tau)"
            )
    pos = np.ascontiguousarray(np.transpose(np.asarray(positions), (1, 0, 2)), np.float64)
    return Tracks(
        positions=pos,
        times=times,
        frames=np.arange(n),
        track_ids=np.arange(pos.shape[0]),
        frame_interval=interval,
        time_unit="tau",
        length_unit="R",
        source=source,
    )


def __getattr__(name: str) -> Any:
    # ``tracks_from_trajectory(traj)`` is ``traj.to_tracks()``: the old name still works, with
    # a warning, without this module knowing the trajectory's type.
    if name == "tracks_from_trajectory":
        import warnings

        warnings.warn(
            "activetissue.io.tracks.tracks_from_trajectory(traj, source) is "
            "traj.to_tracks(source); the old name goes in the next minor version",
            DeprecationWarning,
            stacklevel=2,
        )
        return lambda trajectory, source="": trajectory.to_tracks(source)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# --------------------------------------------------------------------------- entry point


def read_tracks(
    path: str | os.PathLike[str],
    *,
    frame_interval: str | float | None = None,
    length_unit: str | None = None,
    min_track_length: int = DEFAULT_MIN_TRACK_LENGTH,
    duplicates: str = "error",
    drop_nan: bool = False,
) -> Tracks:
    """Read a track table (``.csv``, ``.parquet``, ``.xml``) into :class:`Tracks`.

    Parameters
    ----------
    path : path-like
        trackpy CSV/Parquet, TrackMate spot CSV or TrackMate XML (see the module notes).
    frame_interval : str or float, optional
        Time between frames, e.g. ``"2min"``. TrackMate files carry it: it is read from
        the file and, if also given, must agree with it (a bare number is then taken in
        the file's time unit). Where neither gives it (trackpy tables), time is measured
        in frames, which is reported in ``notes`` and ``units_assumed``.
    length_unit : str, optional
        Unit of the positions (e.g. ``"um"``). TrackMate files carry it: it is read from
        the file and, if also given, the positions are converted to it. Where neither
        gives it (trackpy tables), positions are taken as px, reported in ``notes`` and
        ``units_assumed``.
    min_track_length : int
        Tracks with fewer detected frames are dropped (reported).
    duplicates : {"error", "first", "mean"}
        What to do with two rows for the same track and frame.
    drop_nan : bool
        Drop rows with a missing position instead of raising.

    Returns
    -------
    Tracks
    """
    p = Path(path)
    if not p.is_file():
        raise UserError(f"{p}: no such file")
    if duplicates not in DUPLICATE_POLICIES:
        raise UserError(f"duplicates={duplicates!r}: expected one of {DUPLICATE_POLICIES}")
    if int(min_track_length) < 1:
        raise UserError(f"min_track_length={min_track_length}: must be at least 1")
    suffix = p.suffix.lower()
    opts: dict[str, Any] = dict(
        frame_interval=frame_interval,
        length_unit=length_unit,
        min_track_length=int(min_track_length),
        duplicates=duplicates,
        drop_nan=drop_nan,
    )
    if suffix == ".xml":
        return _from_trackmate_xml(p, **opts)
    if suffix == ".parquet":
        try:
            table = pd.read_parquet(p)
        except Exception as exc:  # pyarrow raises several types for a bad file
            raise UserError(f"{p}: not a readable Parquet file ({exc})") from None
        return _from_table(table, p, row_label="row", first_row=1, **opts)
    if suffix == ".csv":
        try:
            table = pd.read_csv(p, low_memory=False)
        except Exception as exc:  # pandas raises several types for a bad file
            raise UserError(f"{p}: not a readable CSV file ({exc})") from None
        # Line numbers: line 1 is the header, data rows start on line 2.
        return _from_table(table, p, row_label="line", first_row=2, **opts)
    raise UserError(f"{p}: unknown track file type {suffix!r} (expected .csv, .parquet or .xml)")


# --------------------------------------------------------------------------- tables


def _from_trackmate_xml(path: Path, **opts: Any) -> Tracks:
    xml = parse_trackmate_xml(path)
    notes = list(xml.notes)
    interval = xml.time_interval
    if interval is None:
        interval = _interval_from_times(xml.table["FRAME"].to_numpy(), xml.spot_times)
    time_unit, interval = _user_interval(
        opts["frame_interval"], interval, _try_unit(xml.time_units), path
    )
    file_length = _try_unit(xml.spatial_units)
    unit, factor = _user_length(opts["length_unit"], file_length, path)
    assumed = []
    if opts["length_unit"] is None and file_length is None:
        notes.append("length unit not in the file and not given: positions taken as px")
        assumed.append("length")
    if opts["frame_interval"] is None and interval == 1.0 and time_unit == "frame":
        notes.append("frame interval not in the file and not given: time measured in frames")
        assumed.append("time")
    cols = ["POSITION_X", "POSITION_Y", "POSITION_Z"]
    spec = _Spec(path, "TRACK_ID", "FRAME", cols, interval, time_unit, unit, "spot", xml.spot_ids)
    spec = replace(spec, factor=factor, assumed=tuple(assumed))
    return _build(xml.table, spec, notes, **opts)


def _from_table(
    table: pd.DataFrame, path: Path, *, row_label: str, first_row: int, **opts: Any
) -> Tracks:
    cols = set(map(str, table.columns))
    if {"TRACK_ID", "POSITION_X"} <= cols:
        return _trackmate_table(table, path, row_label=row_label, first_row=first_row, **opts)
    missing = [c for c in ("particle", "frame", "x", "y") if c not in cols]
    if missing:
        raise UserError(
            f"{path}: missing column {missing[0]!r} (a trackpy table needs particle, frame, x, "
            f"y[, z]; a TrackMate table TRACK_ID, FRAME, POSITION_X/Y/Z); found: "
            f"{', '.join(map(str, table.columns[:12]))}"
        )
    pos_cols = ["x", "y", "z"] if "z" in cols else ["x", "y"]
    notes: list[str] = []
    assumed = []
    time_unit, interval = _user_interval(opts["frame_interval"], None, None, path)
    if length_unit := opts["length_unit"]:
        unit = normalize_unit(length_unit)
    else:
        unit = "px"
        notes.append("length unit not given: positions taken as px")
        assumed.append("length")
    if opts["frame_interval"] is None:
        notes.append("frame interval not given: time measured in frames")
        assumed.append("time")
    lines = np.arange(len(table)) + first_row
    spec = _Spec(path, "particle", "frame", pos_cols, interval, time_unit, unit, row_label, lines)
    return _build(table, replace(spec, assumed=tuple(assumed)), notes, **opts)


def _trackmate_table(
    table: pd.DataFrame, path: Path, *, row_label: str, first_row: int, **opts: Any
) -> Tracks:
    for col in ("TRACK_ID", "FRAME", "POSITION_X", "POSITION_Y"):
        if col not in table.columns:
            raise UserError(f"{path}: missing column {col!r} (TrackMate spot table)")
    # Recent TrackMate versions write three rows under the header: long names, short names
    # and units ("(micron)", "(sec)"). They are the rows whose FRAME is not a number.
    n_header = 0
    units_row: pd.Series | None = None
    for i in range(min(3, len(table))):
        value = table["FRAME"].iloc[i]
        if _is_number(value):
            break
        n_header = i + 1
        row = table.iloc[i]
        if any(str(v).strip().startswith("(") for v in row.to_numpy()):
            units_row = row
    if n_header:
        table = table.iloc[n_header:].reset_index(drop=True)
        first_row += n_header
    notes: list[str] = []
    file_length = file_time = None
    if units_row is not None:
        file_length = _try_unit(units_row.get("POSITION_X"))
        file_time = _try_unit(units_row.get("POSITION_T"))

    # Spots with no TRACK_ID were detected but never linked: not part of any track.
    track_raw = table["TRACK_ID"]
    blank = track_raw.isna() | track_raw.astype(str).str.strip().isin(["", "None", "nan"])
    if blank.any():
        notes.append(f"ignored {int(blank.sum())} spots that belong to no track")
        keep_index = np.flatnonzero(~blank.to_numpy())
        table = table.iloc[keep_index]
        lines = keep_index + first_row
    else:
        lines = np.arange(len(table)) + first_row

    pos_cols = [c for c in ("POSITION_X", "POSITION_Y", "POSITION_Z") if c in table.columns]
    interval_from_file = None
    if "POSITION_T" in table.columns and len(table) > 1:
        t = _numeric(table["POSITION_T"], "POSITION_T", path, row_label, lines)
        f = _numeric(table["FRAME"], "FRAME", path, row_label, lines)
        interval_from_file = _interval_from_times(f, t)
    time_unit, interval = _user_interval(
        opts["frame_interval"], interval_from_file, file_time, path
    )
    unit, factor = _user_length(opts["length_unit"], file_length, path)
    assumed = []
    if unit == "px" and file_length is None and opts["length_unit"] is None:
        notes.append("length unit not in the file and not given: positions taken as px")
        assumed.append("length")
    if opts["frame_interval"] is None and time_unit == "frame":
        notes.append("frame interval not in the file and not given: time measured in frames")
        assumed.append("time")
    spec = _Spec(path, "TRACK_ID", "FRAME", pos_cols, interval, time_unit, unit, row_label, lines)
    return _build(table, replace(spec, factor=factor, assumed=tuple(assumed)), notes, **opts)


@dataclass(frozen=True)
class _Spec:
    """How to read one table: columns, units, and the file line (or row, spot) of each row."""

    path: Path
    track_col: str
    frame_col: str
    pos_cols: list[str]
    frame_interval: float
    time_unit: str
    length_unit: str
    row_label: str
    lines: np.ndarray
    factor: float = 1.0  # from the file's length unit to ``length_unit``
    assumed: tuple[str, ...] = ()  # units neither in the file nor given (Tracks.units_assumed)


def _build(
    table: pd.DataFrame,
    spec: _Spec,
    notes: list[str],
    *,
    min_track_length: int,
    duplicates: str,
    drop_nan: bool,
    **_: Any,
) -> Tracks:
    """Validate a table and scatter it into the dense representation."""
    path, track_col, frame_col, pos_cols = spec.path, spec.track_col, spec.frame_col, spec.pos_cols
    row_label, lines = spec.row_label, spec.lines
    if len(table) == 0:
        raise UserError(f"{path}: the table has no rows")
    track_raw = table[track_col]
    frame = _numeric(table[frame_col], frame_col, path, row_label, lines, allow_nan=False)
    bad = np.flatnonzero(frame != np.round(frame))
    if bad.size:
        raise UserError(
            f"{path}: {row_label} {lines[bad[0]]}: column {frame_col!r}: frame "
            f"{frame[bad[0]]:g} is not an integer"
        )
    xyz = np.column_stack(
        [_numeric(table[c], c, path, row_label, lines, allow_nan=True) for c in pos_cols]
    )
    if track_raw.isna().any():
        i = int(np.flatnonzero(track_raw.isna().to_numpy())[0])
        raise UserError(f"{path}: {row_label} {lines[i]}: column {track_col!r}: missing track id")
    nan_rows = np.isnan(xyz).any(axis=1)
    if nan_rows.any():
        i = int(np.flatnonzero(nan_rows)[0])
        col = pos_cols[int(np.flatnonzero(np.isnan(xyz[i]))[0])]
        if not drop_nan:
            raise UserError(
                f"{path}: {row_label} {lines[i]}: column {col!r}: missing position (NaN)",
                hint="pass drop_nan=True to drop such rows",
                cli_hint="give --drop-nan to drop such rows",
            )
        notes.append(f"dropped {int(nan_rows.sum())} rows with a missing position (drop_nan)")
        keep = ~nan_rows
        xyz, frame, lines = xyz[keep], frame[keep], lines[keep]
        track_raw = track_raw[keep]
    frame = frame.astype(np.int64)
    ids = _track_ids(track_raw)
    codes, uniques = pd.factorize(ids, sort=True)
    codes = np.asarray(codes, np.int64)
    uniques = np.asarray(uniques)

    # Sorted by (track, frame), or by (frame, track) as trackpy writes: both fine as they are;
    # anything else is sorted (the dense array does not depend on row order anyway).
    key = codes * (frame.max() - frame.min() + 1) + (frame - frame.min())
    if len(key) > 1 and not _is_sorted(key) and not _is_sorted(frame):
        notes.append("rows were not sorted by track and frame: sorted")
    order = np.argsort(key, kind="stable")
    key, codes, frame, xyz, lines = key[order], codes[order], frame[order], xyz[order], lines[order]
    dup = np.flatnonzero(key[1:] == key[:-1])
    if dup.size:
        i = int(dup[0])
        if duplicates == "error":
            raise UserError(
                f"{path}: {row_label}s {lines[i]} and {lines[i + 1]}: two rows for track "
                f"{uniques[codes[i]]} in frame {frame[i]}",
                hint="pass duplicates='first' or 'mean'",
                cli_hint="give --duplicates first or --duplicates mean",
            )
        uk, start = np.unique(key, return_index=True)
        if duplicates == "mean":
            counts = np.diff(np.append(start, len(key)))
            xyz = np.add.reduceat(xyz, start, axis=0) / counts[:, None]
        else:
            xyz = xyz[start]
        codes, frame = codes[start], frame[start]
        notes.append(
            f"{len(key) - len(uk)} duplicate track/frame rows merged (duplicates={duplicates!r})"
        )

    if xyz.shape[1] == 3 and np.ptp(xyz[:, 2]) == 0:
        xyz = xyz[:, :2]
        notes.append(f"column {pos_cols[2]!r} is constant: data treated as 2D")
    xyz = xyz * spec.factor

    f0, f1 = int(frame.min()), int(frame.max())
    positions = np.full((len(uniques), f1 - f0 + 1, xyz.shape[1]), np.nan)
    positions[codes, frame - f0] = xyz
    frames = np.arange(f0, f1 + 1)
    tracks = Tracks(
        positions=positions,
        times=frames * spec.frame_interval,
        frames=frames,
        track_ids=uniques,
        frame_interval=spec.frame_interval,
        time_unit=spec.time_unit,
        length_unit=spec.length_unit,
        notes=tuple(notes),
        source=str(path),
        units_assumed=spec.assumed,
    )
    return tracks.drop_short(min_track_length)


def _numeric(
    series: pd.Series,
    column: str,
    path: Path,
    row_label: str,
    lines: np.ndarray,
    allow_nan: bool = True,
) -> np.ndarray:
    """A column as float64; UserError naming the first non-numeric or non-finite value."""
    if pd.api.types.is_numeric_dtype(series.dtype) and not pd.api.types.is_bool_dtype(series.dtype):
        values = series.to_numpy(dtype=np.float64, na_value=np.nan)
    else:
        coerced = pd.to_numeric(series, errors="coerce")
        bad = coerced.isna().to_numpy() & series.notna().to_numpy()
        bad &= series.astype(str).str.strip().str.lower().ne("nan").to_numpy()
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise UserError(
                f"{path}: {row_label} {lines[i]}: column {column!r}: non-numeric value "
                f"{series.iloc[i]!r}"
            )
        values = coerced.to_numpy(dtype=np.float64, na_value=np.nan)
    inf = np.isinf(values)
    if inf.any():
        i = int(np.flatnonzero(inf)[0])
        raise UserError(f"{path}: {row_label} {lines[i]}: column {column!r}: infinite value")
    if not allow_nan and np.isnan(values).any():
        i = int(np.flatnonzero(np.isnan(values))[0])
        raise UserError(f"{path}: {row_label} {lines[i]}: column {column!r}: missing value")
    return values


def _track_ids(series: pd.Series) -> np.ndarray:
    """Track ids as int64 when they are whole numbers, else as strings."""
    numeric = pd.to_numeric(series, errors="coerce")
    if numeric.notna().all():
        values = numeric.to_numpy(dtype=np.float64)
        if np.all(values == np.round(values)):
            return values.astype(np.int64)
    return series.astype(str).str.strip().to_numpy(dtype=str)


def _is_sorted(a: np.ndarray) -> bool:
    return bool(np.all(a[1:] >= a[:-1]))


def _is_number(value: object) -> bool:
    try:
        return math.isfinite(float(value))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False


def _try_unit(text: object) -> str | None:
    if text is None or (isinstance(text, float) and math.isnan(text)):
        return None
    try:
        return normalize_unit(str(text))
    except UserError:
        return None


def _interval_from_times(frames: np.ndarray, times: np.ndarray) -> float | None:
    """Frame interval implied by spot times and frame numbers (None if it cannot be told)."""
    ok = np.isfinite(frames) & np.isfinite(times)
    f, t = frames[ok], times[ok]
    if len(np.unique(f)) < 2:
        return None
    lo, hi = np.argmin(f), np.argmax(f)
    interval = float((t[hi] - t[lo]) / (f[hi] - f[lo]))
    if not np.isfinite(interval) or interval <= 0:
        return None
    return interval


def _user_interval(
    given: str | float | None, from_file: float | None, file_unit: str | None, path: Path
) -> tuple[str, float]:
    """The (time unit, frame interval) to use, checking the user's value against the file's."""
    if file_unit is None:
        from_file = None  # a time without a unit can be neither used nor checked
    if given is None:
        if from_file is None or file_unit is None:
            return "frame", 1.0
        return file_unit, from_file
    if file_unit is None and not _has_unit(given):
        raise UserError(
            f"{path}: frame_interval={given!r} has no unit and the file gives none; "
            "write it with a unit, e.g. '2min'"
        )
    q = parse_quantity(given, file_unit or "frame", kind="time", what="frame_interval")
    if q.value <= 0:
        raise UserError(f"frame_interval={given!r}: must be positive")
    if from_file is not None and file_unit is not None:
        in_user_unit = from_file * conversion_factor(file_unit, q.unit)
        if abs(in_user_unit - q.value) > 1e-3 * q.value:
            raise UserError(
                f"{path}: frame_interval={given!r} disagrees with the file "
                f"({from_file:g} {file_unit})"
            )
    return q.unit, q.value


def _has_unit(text: object) -> bool:
    return isinstance(text, str) and re.search(r"[A-Za-zµμτ]", text.replace("e", "")) is not None


def _user_length(given: str | None, file_unit: str | None, path: Path) -> tuple[str, float]:
    """The length unit to use and the factor from the file's positions to it."""
    if given is None:
        return (file_unit or "px"), 1.0
    unit = normalize_unit(given)
    if file_unit is None or file_unit == unit:
        return unit, 1.0
    try:
        return unit, conversion_factor(file_unit, unit)
    except UserError:
        raise UserError(
            f"{path}: the file gives positions in {file_unit}; length_unit={given!r} does not "
            "match it"
        ) from None


# --------------------------------------------------------------------------- TrackMate XML
