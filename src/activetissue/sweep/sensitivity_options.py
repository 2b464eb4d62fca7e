"""How a sensitivity is measured: one frozen object from ``--set`` (or a call) to the result.

:class:`SensitivityOptions` holds the design of
:func:`~activetissue.sweep.sensitivity.sensitivity`: the seeds per point, the relative step
of the central differences, the parameters moved, the observables and the droplets the
replicates cycle through. Where the runs come from (a sweep file or folder, the run's
overrides) and where they go (the output folder, the scheduler) are arguments of
``sensitivity``, not options.

Light on purpose (no numpy, no pandas): ``activetissue sensitivity --help`` lists these
fields before anything heavy is imported.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import Any

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.options import Options, option


def _step(name: str, value: Any) -> float:
    """0 < h < 1."""
    h = _checks.number(name, value)
    if not 0 < h < 1:
        raise UserError(f"{name}: {value} out of range (a relative step in (0, 1))")
    return h


def _names(name: str, value: Any) -> tuple[str, ...]:
    """Names from a list or a text ``"a,b"``."""
    if isinstance(value, str):
        value = [v for v in value.replace(" ", "").split(",") if v]
    if not isinstance(value, Iterable) or isinstance(value, dict):
        raise UserError(f"{name}: expected names such as a,b, got {value!r}")
    out = tuple(value)
    if not out or not all(isinstance(v, str) and v for v in out):
        raise UserError(f"{name}: expected one name or more, got {value!r}")
    return out


@dataclasses.dataclass(frozen=True)
class SensitivityOptions(Options):
    """The design of a sensitivity measurement: seeds, step, parameters, observables.

    Every field has its default, a description and a validator
    (:meth:`~activetissue.options.Options.help_rows`, ``activetissue sensitivity --help``).
    ``sensitivity.json`` records the fields' values under the same names.
    """

    seeds: int = option(
        4,
        help="Runs per point (replicate k of every point shares its seed and droplet).",
        check=_checks.whole(1),
    )
    step: float = option(
        0.1,
        help="Relative step h of the central differences: x(1 ± h) (0.1: ±10 %).",
        check=_step,
    )
    parameters: tuple[str, ...] | None = option(
        None,
        help="Parameters to differentiate (model keys, each with a numeric value at the "
        "point); unset: adhesion, active_force and persistence_time, those the point has.",
        check=_checks.optional(_names),
    )
    observables: tuple[str, ...] = option(
        ("D", "phi"), help="Observables differentiated.", check=_names
    )
    droplets: int | None = option(
        None,
        help="Number of prepared droplets the replicates cycle through; unset: one per seed.",
        check=_checks.optional(_checks.whole(1)),
    )
