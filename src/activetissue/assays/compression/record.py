"""What a compression's run loop leaves: :class:`CompressionRecord`, which the run
(:mod:`~activetissue.assays.compression.run`) returns and the measurement
(:mod:`~activetissue.assays.compression.measure`) and the files
(:mod:`~activetissue.assays.compression.write`) take."""

from __future__ import annotations

import dataclasses

import numpy as np

from activetissue.analysis.shape import CompressionGeometry
from activetissue.errors import SimulationUnstable


@dataclasses.dataclass(frozen=True)
class CompressionRecord:
    """What the run loop of a compression leaves: its force log, frames, geometry, failure.

    Attributes
    ----------
    log : numpy.ndarray
        One row per step done, the initial state first: the top wall's height (R), the
        net z-force of the cells on the top wall (K·R, >= 0) and on the bottom wall
        (K·R, <= 0).
    bottom_z : numpy.ndarray
        The bottom wall's height (R) at each of those steps.
    dt : float
        Time step (τ).
    frames : int
        Frames written to the trajectory.
    geometry : CompressionGeometry
        The profile and contact samples of the hold's last ``geometry_window``.
    failure : SimulationUnstable or None
        Why the run stopped early, if it did.
    """

    log: np.ndarray
    bottom_z: np.ndarray
    dt: float
    frames: int
    geometry: CompressionGeometry
    failure: SimulationUnstable | None = None

    @property
    def steps(self) -> int:
        """Steps done, the initial state counted."""
        return len(self.log)

    @property
    def time(self) -> np.ndarray:
        """Time (τ) of each row of the log."""
        return np.arange(self.steps) * self.dt

    @property
    def status(self) -> str:
        """``"complete"``, or ``"unstable: ..."`` with the failure."""
        return "complete" if self.failure is None else f"unstable: {self.failure}"
