"""A plain run's record file, ``run.json`` (:func:`write_record`; the trajectory and the
checkpoints are written by the run's actions), and the line its command prints
(:func:`run_line`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from activetissue.assays.run.record import RECORD, TRAJECTORY
from activetissue.io.jsonio import write_json


def write_record(out: Path, record: dict[str, Any]) -> None:
    """``out/run.json``, atomically."""
    write_json(out / RECORD, record)


def run_line(record: dict[str, Any], out: Path) -> str:
    """What ``activetissue run`` prints of a run written into ``out``: cells, steps, time,
    seed, wall time and throughput, and the trajectory's path."""
    return (
        f"run: {record['cells']} cells, {record['steps_done']} steps ({record['time']:g} τ), "
        f"seed {record['seed']}, {record['wall_time_s']:.1f} s "
        f"({record['particle_steps_per_s'] or 0:.3g} particle-steps/s); "
        f"wrote {out / TRAJECTORY}"
    )
