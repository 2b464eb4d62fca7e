"""Actions of the run loop: each fires every ``every`` steps (shifted by ``phase``).

:class:`Recorder` keeps frames in memory, :class:`GSDWriter` appends them to a GSD file,
:class:`Checkpointer` saves the full state, :class:`Every` calls any function. An action
returning True stops the run (a stationarity test, a plateau).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from activetissue.errors import UserError
from activetissue.io.checkpoint import save_checkpoint
from activetissue.io.trajectory import Trajectory, TrajectoryWriter, make_frame
from activetissue.model.integrator import Engine


class Action(Protocol):
    """Something done every ``every`` steps; returning True stops the run."""

    every: int

    def __call__(self, sim: Engine) -> bool | None: ...


def check_period(name: str, every: Any) -> int:
    if isinstance(every, bool) or not isinstance(every, int | np.integer) or every < 1:
        raise UserError(f"{name}.every: expected a whole number of steps >= 1, got {every!r}")
    return int(every)


@dataclass
class Recorder:
    """Keep the cell centres in memory every ``every`` steps (and at the start).

    Attributes
    ----------
    positions : list of ndarray (N, 3)
        Centres in R.
    times : list of float
        Times in τ.
    steps : list of int
    """

    every: int
    positions: list[np.ndarray] = field(default_factory=list)
    times: list[float] = field(default_factory=list)
    steps: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.every = check_period("Recorder", self.every)

    def __call__(self, sim: Engine) -> None:
        self.positions.append(sim.positions.copy())
        self.times.append(sim.time)
        self.steps.append(sim.step)

    def trajectory(self, radii: np.ndarray, parameters: dict[str, Any] | None = None) -> Trajectory:
        """The recorded frames as a :class:`~activetissue.io.trajectory.Trajectory`."""
        n = len(self.positions)
        pos = np.stack(self.positions) if n else np.zeros((0, len(radii), 3))
        return Trajectory(
            positions=pos,
            times=np.asarray(self.times, dtype=np.float64),
            steps=np.asarray(self.steps, dtype=np.int64),
            radii=np.asarray(radii, dtype=np.float64).copy(),
            parameters=dict(parameters or {}),
        )


class GSDWriter:
    """Append a GSD frame (cells, and the run's parameters in the log) every ``every`` steps.

    Parameters
    ----------
    path : path-like
        The trajectory file; ``mode="a"`` appends (a resumed run).
    every : int
        Steps between frames.
    parameters : dict, optional
        Recorded in each frame's log (seed, model, assay).
    mode : {"w", "a"}
    """

    def __init__(
        self,
        path: str | Path,
        every: int,
        parameters: dict[str, Any] | None = None,
        mode: str = "w",
    ) -> None:
        self.every = check_period("GSDWriter", every)
        self.parameters = dict(parameters or {})
        self.writer = TrajectoryWriter(path, mode=mode)

    def __call__(self, sim: Engine) -> None:
        self.writer.append(
            make_frame(
                sim.positions, sim.radii, step=sim.step, time=sim.time, parameters=self.parameters
            )
        )

    def close(self) -> None:
        self.writer.close()


class Checkpointer:
    """Save the full state every ``every`` steps (atomically), with the run's settings."""

    def __init__(self, path: str | Path, every: int, meta: dict[str, Any]) -> None:
        self.every = check_period("Checkpointer", every)
        self.path = Path(path)
        self.meta = dict(meta)

    def __call__(self, sim: Engine) -> None:
        save_checkpoint(self.path, sim.get_state(), self.meta)


class Every:
    """Call ``fn(sim)`` every ``every`` steps (at steps ≡ ``phase`` mod ``every``); ``fn``
    returning True stops the run."""

    def __init__(self, every: int, fn: Callable[[Engine], bool | None], phase: int = 0) -> None:
        self.every = check_period("Every", every)
        self.phase = int(phase)
        self.fn = fn

    def __call__(self, sim: Engine) -> bool | None:
        return self.fn(sim)
