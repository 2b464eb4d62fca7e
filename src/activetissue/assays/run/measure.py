"""A plain run's measurement: its record as ``run.json`` holds it, with the throughput
(particle-steps per second) derived."""

from __future__ import annotations

import platform
from typing import Any

import numba

from activetissue import __version__
from activetissue.assays.run.record import RunRecord


def measure_run(record: RunRecord) -> dict[str, Any]:
    """The run record (``run.json``): package and version, status, seed, the model's reading
    and preset, the configuration, cells, steps, time, wall time, particle-steps per second
    (None before any wall time), threads and the versions of Python and numba."""
    config, wall = record.config, record.wall_time_s
    rec = {
        "package": "activetissue",
        "version": __version__,
        "status": record.status,
        "seed": config.seed,
        **config.model.describe(),
        "parameters": config.to_dict(),
        "cells": record.cells,
        "steps_done": record.steps_done,
        "time": record.time,
        "wall_time_s": wall,
        "particle_steps_per_s": (record.steps_run * record.cells / wall) if wall > 0 else None,
        "threads": numba.get_num_threads(),
        "python": platform.python_version(),
        "numba": numba.__version__,
    }
    rec.update(record.extra)
    return rec
