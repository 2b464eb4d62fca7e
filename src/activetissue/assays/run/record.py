"""What a plain run leaves: its files' names and :class:`RunRecord`, which the run
(:mod:`~activetissue.assays.run.run`) makes and the measurement
(:mod:`~activetissue.assays.run.measure`) turns into ``run.json``."""

from __future__ import annotations

import dataclasses
from typing import Any

from activetissue.assays.run.options import RunOptions

TRAJECTORY = "trajectory.gsd"
CHECKPOINT = "checkpoint.npz"
RECORD = "run.json"


@dataclasses.dataclass(frozen=True)
class RunRecord:
    """Where a run stands: finished, running, interrupted or unstable.

    Attributes
    ----------
    config : RunOptions
        What was run.
    status : str
        ``"finished"``, ``"running"``, ``"interrupted"`` or ``"unstable"``.
    cells : int
        Number of cells.
    steps_done : int
        Steps of the run so far, those of the runs it resumes included.
    time : float
        Time reached (τ).
    wall_time_s : float
        Wall time of this part of the run (s).
    steps_run : int
        Steps this part ran.
    extra : dict
        What else the record says (``unstable_step`` and ``reason`` of an unstable run).
    """

    config: RunOptions
    status: str
    cells: int
    steps_done: int
    time: float
    wall_time_s: float
    steps_run: int
    extra: dict[str, Any] = dataclasses.field(default_factory=dict)
