"""The stages of the reproduction, in the order they run and their rows appear.

Each stage is a module with

* ``NAME``, the stage's name (its folder in the output, its section in the table);
* ``work(sizes, options) -> float``, the estimated cost in cell-steps (for the ETA);
* ``run(ctx, options) -> dict``, the stage's result (cached in ``DIR/<stage>/result.json``);
* ``claims() -> list[Claim]``, the claims it answers, each declared once with a stable id
  ``"<stage>.<name>"`` (:class:`~activetissue.reproduce.claims.Claim`; ``readings``, a
  section of its own, has none);
* ``answers(result, summary) -> dict[str, Answer]``, what it measured for each claim, by id.

:func:`rows` makes a stage's rows of the table from the two: one per claim, in the
order of ``claims()``, each "not run: <reason>" when the stage did not succeed. To add a
claim, add it to the stage's ``claims()`` and its answer to ``answers()``.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

from activetissue.reproduce.claims import stage_rows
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
    module.NAME: module
    for module in (tracks, phase, sensitivity, tension, compression, fusion, readings)
}
STAGES = tuple(MODULES)
DEFAULT_STAGES = STAGES[:-1]


def rows(name: str, summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The rows of stage ``name`` from ``summary["stages"]``: one per claim it declares
    (:func:`~activetissue.reproduce.claims.stage_rows`)."""
    module = MODULES[name]
    return stage_rows(summary, name, module.claims(), module.answers)
