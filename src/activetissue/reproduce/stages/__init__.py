"""The stages of the reproduction, in the order they run and their rows appear.

Each stage is a module with

* ``NAME``, the stage's name (its folder in the output, its section in the table);
* ``work(sizes, options) -> float``, the estimated cost in cell-steps (for the ETA);
* ``run(ctx, options) -> dict``, the stage's result (cached in ``DIR/<stage>/result.json``);
* ``claims() -> list[(claim, paper, experiment)]``, the claims it answers (a stage without
  rows, ``readings``, has none);
* ``rows(summary) -> list[dict]``, its rows of the table, from ``summary["stages"]`` (the
  claims with "not run: <reason>" when the stage did not succeed).

To add a claim, add it to the stage's ``claims()`` and its row to ``rows()``.
"""

from __future__ import annotations

from types import ModuleType

from activetissue.reproduce.stages import (
    compression,
    fusion,
    phase,
    readings,
    sensitivity,
    tension,
    tracks,
)

MODULES: dict[str, ModuleType] = {
    m.NAME: m for m in (tracks, phase, sensitivity, tension, compression, fusion, readings)
}
STAGES = tuple(MODULES)
DEFAULT_STAGES = STAGES[:-1]
