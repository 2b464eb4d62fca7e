"""GSD trajectories (HOOMD schema), readable by OVITO, freud and HOOMD-blue.

Each frame stores particle positions, diameters (2 R_i) and type ids; the time of the
frame in τ is logged as ``log/activetissue/time`` and the run's full parameter set and
seed, as JSON, as ``log/activetissue/parameters`` in every frame (so any frame a user
cuts out still says where it came from). Frames are flushed as they are written, so a
killed run leaves a readable file up to its last frame.

Positions in GSD are float32 (the HOOMD schema); checkpoints keep float64.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gsd.hoomd
import numpy as np

from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_path, create_file
from activetissue.io.tracks import Tracks, tracks_from_frames

TIME_KEY = "activetissue/time"
PARAMETERS_KEY = "activetissue/parameters"
CELL_TYPE = "cell"


@dataclass(frozen=True)
class Trajectory:
    """A trajectory of cell centres read from a GSD file.

    Attributes
    ----------
    positions : ndarray, shape (frames, N, 3), float64
        Cell centres in units of R (only particles of type ``cell``).
    times : ndarray, shape (frames,)
        Time of each frame in τ.
    steps : ndarray, shape (frames,)
        Integration step of each frame.
    radii : ndarray, shape (N,)
        Cell radii in units of R (from the first frame's diameters).
    parameters : dict
        The run's parameters and seed as recorded in the file (empty if none).
    """

    positions: np.ndarray
    times: np.ndarray
    steps: np.ndarray
    radii: np.ndarray
    parameters: dict[str, Any] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_cells(self) -> int:
        return int(self.positions.shape[1])

    def to_tracks(self, source: str = "") -> Tracks:
        """The cell centres as :class:`~activetissue.io.tracks.Tracks` (units R and τ)."""
        return tracks_from_frames(self.positions, self.times, source=source)


def _open_read(path: str | os.PathLike[str]) -> gsd.hoomd.HOOMDTrajectory:
    p = Path(path)
    if not p.is_file():
        raise UserError(f"{p}: no such GSD file")
    try:
        return gsd.hoomd.open(str(p), mode="r")
    except Exception as exc:  # gsd raises several types for a corrupt file
        raise UserError(f"{p}: not a readable GSD file ({exc})") from None


def _cell_mask(frame: gsd.hoomd.Frame) -> np.ndarray:
    n = frame.particles.N
    types = list(frame.particles.types or [])
    typeid = frame.particles.typeid
    if typeid is None or CELL_TYPE not in types:
        return np.ones(n, dtype=bool)
    return np.asarray(typeid) == types.index(CELL_TYPE)


def _frame_parameters(frame: gsd.hoomd.Frame) -> dict[str, Any]:
    raw = frame.log.get(PARAMETERS_KEY)
    if raw is None:
        return {}
    if isinstance(raw, np.ndarray):
        raw = raw.item() if raw.dtype.kind in "OTUS" else bytes(raw.astype(np.uint8)).decode()
    try:
        return json.loads(str(raw))
    except json.JSONDecodeError:
        return {}


def _frame_time(frame: gsd.hoomd.Frame, dt: float | None) -> float:
    t = frame.log.get(TIME_KEY)
    if t is not None:
        return float(np.asarray(t).ravel()[0])
    step = frame.configuration.step or 0
    return float(step) * (dt if dt is not None else 1.0)


def read_frame(
    path: str | os.PathLike[str], index: int = -1
) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Read one frame's cell centres and radii.

    Parameters
    ----------
    path : path-like
        A GSD file (HOOMD schema). Particles of type ``cell`` are taken when the file
        names types, else all particles.
    index : int
        Frame index; -1 (default) is the last frame.

    Returns
    -------
    positions : ndarray (N, 3) float64, radii : ndarray (N,) float64, parameters : dict
        Radii are half the stored diameters; a file without diameters gives radius 1.
    """
    with _open_read(path) as traj:
        if len(traj) == 0:
            raise UserError(f"{path}: GSD file has no frames")
        try:
            frame = traj[index]
        except IndexError:
            raise UserError(f"{path}: no frame {index} (file has {len(traj)})") from None
        mask = _cell_mask(frame)
        pos = np.asarray(frame.particles.position, dtype=np.float64)[mask]
        diam = frame.particles.diameter
        radii = np.ones(len(pos)) if diam is None else 0.5 * np.asarray(diam, np.float64)[mask]
        if len(pos) == 0:
            raise UserError(f"{path}: frame {index} has no cells")
        return pos, radii, _frame_parameters(frame)


def read_trajectory(
    path: str | os.PathLike[str], start: int = 0, stop: int | None = None, stride: int = 1
) -> Trajectory:
    """Read cell centres of every frame (or a slice of frames) of a GSD file.

    Parameters
    ----------
    path : path-like
        GSD file written by ``activetissue run`` or any HOOMD-schema file.
    start : int
        First frame read.
    stop : int, optional
        Frame at which to stop (not read); default: read to the end.
    stride : int
        Read every ``stride``-th frame.

    Returns
    -------
    Trajectory
        Positions in R, times in τ. The number of cells must be the same in every frame.
    """
    with _open_read(path) as traj:
        n = len(traj)
        if n == 0:
            raise UserError(f"{path}: GSD file has no frames")
        idx = range(n)[start:stop:stride]
        first = traj[idx[0]]
        params = _frame_parameters(first)
        dt = params.get("dt")
        mask = _cell_mask(first)
        n_cells = int(mask.sum())
        positions = np.empty((len(idx), n_cells, 3))
        times = np.empty(len(idx))
        steps = np.empty(len(idx), dtype=np.int64)
        for k, i in enumerate(idx):
            frame = traj[i]
            m = _cell_mask(frame)
            if int(m.sum()) != n_cells:
                raise UserError(f"{path}: frame {i} has {int(m.sum())} cells, frame 0 {n_cells}")
            positions[k] = np.asarray(frame.particles.position, dtype=np.float64)[m]
            times[k] = _frame_time(frame, dt)
            steps[k] = int(frame.configuration.step or 0)
        diam = first.particles.diameter
        radii = np.ones(n_cells) if diam is None else 0.5 * np.asarray(diam, np.float64)[mask]
        return Trajectory(positions, times, steps, radii, params)


def make_frame(
    positions: np.ndarray,
    radii: np.ndarray,
    *,
    step: int,
    time: float,
    parameters: dict[str, Any] | None = None,
    extra_positions: np.ndarray | None = None,
    extra_radii: np.ndarray | None = None,
    extra_type: str = "wall",
    box: Sequence[float] | None = None,
) -> gsd.hoomd.Frame:
    """Build a GSD frame of cells (type ``cell``) and optional extra particles.

    Without ``box``, the box is a cube centred at the origin that holds every particle
    with a margin of a few radii (a free droplet has no box; OVITO needs one to draw).
    """
    pos = np.asarray(positions, np.float64)
    rad = np.asarray(radii, np.float64)
    types = [CELL_TYPE]
    typeid = np.zeros(len(pos), dtype=np.uint32)
    if extra_positions is not None and len(extra_positions) > 0:
        assert extra_radii is not None
        pos = np.concatenate([pos, np.asarray(extra_positions, np.float64)])
        rad = np.concatenate([rad, np.asarray(extra_radii, np.float64)])
        types.append(extra_type)
        typeid = np.concatenate([typeid, np.ones(len(extra_positions), dtype=np.uint32)])
    frame = gsd.hoomd.Frame()
    frame.configuration.step = int(step)
    if box is None:
        # GSD boxes are centred at the origin; positions are stored as they are (never
        # shifted, so displacements between frames stay exact) in a cube that holds them.
        length = float(2.0 * np.abs(pos).max() + 4.0 * rad.max() + 2.0)
        box = [length, length, length, 0.0, 0.0, 0.0]
    frame.configuration.box = list(box)
    frame.particles.N = len(pos)
    frame.particles.types = types
    frame.particles.typeid = typeid
    frame.particles.position = pos.astype(np.float32)
    frame.particles.diameter = (2.0 * rad).astype(np.float32)
    frame.log[TIME_KEY] = np.array([time], dtype=np.float64)
    if parameters is not None:
        frame.log[PARAMETERS_KEY] = json.dumps(parameters, sort_keys=True)
    return frame


class TrajectoryWriter:
    """Append frames to a GSD file, flushing each one so a killed run stays readable."""

    def __init__(self, path: str | os.PathLike[str], mode: str = "w") -> None:
        self.path = Path(path)
        if mode == "w":
            # gsd creates its files 0660 less the umask; made here first, the file gets what
            # open() gives (the umask, a default ACL), and gsd, truncating it, keeps that,
            # as it keeps the mode of a file it writes over.
            create_file(self.path)
        self._file = gsd.hoomd.open(str(self.path), mode=mode)

    def append(self, frame: gsd.hoomd.Frame) -> None:
        self._file.append(frame)
        self._file.flush()

    def __len__(self) -> int:
        return len(self._file)

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> TrajectoryWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def truncate_after_step(path: str | os.PathLike[str], last_step: int) -> int:
    """Keep only the frames of ``path`` with step <= ``last_step`` (atomic rewrite).

    Used when resuming from a checkpoint so frames written after it are not duplicated.
    Returns the number of frames kept. A file with no frame after ``last_step`` (a run's
    frames come in order of step) is left as it is.
    """
    p = Path(path)
    if not p.exists():
        return 0
    with gsd.hoomd.open(str(p), mode="r") as src:
        n = len(src)
        if n == 0 or int(src[n - 1].configuration.step or 0) <= last_step:
            return n
    kept = 0
    with atomic_path(p) as tmp:
        with gsd.hoomd.open(str(p), mode="r") as src, gsd.hoomd.open(str(tmp), mode="w") as dst:
            for frame in src:
                if int(frame.configuration.step or 0) <= last_step:
                    dst.append(frame)
                    kept += 1
    return kept


def last_frame_step(path: str | os.PathLike[str]) -> int | None:
    """The step of the last frame of ``path``; None when there is no such file or no frame."""
    p = Path(path)
    if not p.is_file():
        return None
    with _open_read(p) as traj:
        n = len(traj)
        return int(traj[n - 1].configuration.step or 0) if n else None
