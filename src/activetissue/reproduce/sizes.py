"""The sizes of each mode, shipped as ``data/reproduce-sizes.toml`` beside the paper's values.

``quick`` is a reduced run (about 10 minutes on 2 cores); ``full`` is the paper's: 1,000
cells, 500 τ after a 20 τ transient, compression held until a plateau (3,000 τ), 2 × 1,000
cells fused until the aspect ratio's plateau.
"""

from __future__ import annotations

import copy
import functools
import json
import math
import tomllib
from importlib import resources
from typing import Any

from activetissue.errors import UserError

MODES = ("quick", "full")
DT = 0.01
RUN_LENGTHS = ("duration", "hold_time", "jammed_duration", "min_rounding_time", "max_rounding_time")
"""The keys :func:`stage_sizes` scales by ``time_scale``."""


@functools.cache
def _sizes_file() -> dict[str, dict[str, dict[str, Any]]]:
    path = resources.files("activetissue").joinpath("data/reproduce-sizes.toml")
    return tomllib.loads(path.read_text("utf-8"))


def load_sizes() -> dict[str, dict[str, dict[str, Any]]]:
    """Every mode's sizes per stage, as in the TOML file (a copy: callers may change it)."""
    return copy.deepcopy(_sizes_file())


SIZES = load_sizes()


def snap(p_t: float) -> float:
    """A persistence time as the engine runs it (a whole number of steps)."""
    return round(max(1, round(p_t / DT)) * DT, 6)


def stage_sizes(
    mode: str = "quick",
    *,
    cells: int | dict[str, int] | None = None,
    time_scale: float | None = None,
) -> dict[str, dict[str, Any]]:
    """The sizes of each stage in ``mode``, with ``cells`` and ``time_scale`` applied.

    ``cells`` replaces every droplet size (per droplet in fusion), or, as a dict, those of
    the stages named (``{"tracks": 1000, "phase": 300}``); ``time_scale`` multiplies every
    run length (durations, hold, rounding), with the transient kept at most half of a run.
    """
    if mode not in MODES:
        raise UserError(f"mode: {mode!r} is not one of {', '.join(MODES)}")
    sizes = json.loads(json.dumps(_sizes_file()[mode]))
    if cells is not None:
        every_stage = {k: cells for k in sizes if k != "droplet"}
        per_stage = cells if isinstance(cells, dict) else every_stage
        for stage, n in per_stage.items():
            if stage not in sizes or stage == "droplet":
                raise UserError(f"cells: unknown stage {stage!r}")
            if isinstance(n, bool) or not isinstance(n, int) or n < 20:
                raise UserError(f"cells: {n!r} must be an integer >= 20")
            sizes[stage]["cells"] = n
    if time_scale is not None:
        if not (
            isinstance(time_scale, int | float) and 0 < time_scale and math.isfinite(time_scale)
        ):
            raise UserError(f"time_scale: {time_scale!r} must be a number > 0")
        for values in sizes.values():
            for key in RUN_LENGTHS:
                if key in values:
                    values[key] = round(float(values[key]) * time_scale, 6)
            if "transient" in values:
                transient = min(float(values["transient"]), 0.5 * float(values["duration"]))
                values["transient"] = transient
    return sizes
