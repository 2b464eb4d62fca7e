"""What a fusion run leaves: :class:`FusionRecord`, which the run
(:mod:`~activetissue.assays.fusion.run`) returns and the measurement
(:mod:`~activetissue.assays.fusion.measure`) and the files
(:mod:`~activetissue.assays.fusion.write`) take."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


@dataclass
class FusionRecord:
    """What a fusion run leaves to be measured and written.

    Attributes
    ----------
    rows : list of rows
        ``aspect_ratio.csv`` so far (:data:`~activetissue.analysis.fusion.COLUMNS`).
    labels : (N,) int array
        0 for a cell of droplet A, 1 for one of B.
    setup : dict
        The summary's ``setup`` (:class:`~activetissue.assays.fusion.setup.FusionSetup`).
    positions : (N, 3) array
        The centres at the end (R).
    time : float
        Time reached (τ).
    steps : int
        Steps done.
    stopped : {"duration", "plateau"}
        Why the run ended.
    seed : int
        Seed of the dynamics.
    dt : float
        Time step (τ).
    trajectory : Path
        The run's trajectory.gsd.
    """

    rows: list[list[float]]
    labels: np.ndarray
    setup: dict[str, Any]
    positions: np.ndarray
    time: float
    steps: int
    stopped: str
    seed: int
    dt: float
    trajectory: Path

    @property
    def data(self) -> np.ndarray:
        """The rows as an (n, 7) float array."""
        return np.asarray(self.rows, dtype=float)
