"""How a calibration is made: the grid it is matched on and its stages, as one typed object.

:class:`CalibrationOptions` holds the *how* of
:func:`~activetissue.sweep.calibrate.calibrate`: the grid (a sweep folder or a grid file),
the fitted and held parameters, and the refinement and verification stages with their
seeds. The *what* (tracks or measured D, t_c and φ) is a
:class:`~activetissue.sweep.targets.CalibrationTargets`; where the runs go (the output
folder, the scheduler and its workers) are arguments of ``calibrate``.

Light on purpose (no numpy, no pandas): ``activetissue calibrate --help`` lists these
fields before anything heavy is imported.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from typing import Any

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.options import Options, option, path_text


def _axes(name: str, value: Any) -> tuple[str, ...]:
    """Model keys from a list or a text ``"a,b"``."""
    if isinstance(value, str):
        value = [v for v in value.replace(" ", "").split(",") if v]
    if not isinstance(value, Iterable) or isinstance(value, Mapping):
        raise UserError(f"{name}: expected model keys such as active_force,adhesion, got {value!r}")
    out = tuple(value)
    if not all(isinstance(v, str) and v for v in out):
        raise UserError(f"{name}: expected model keys, got {value!r}")
    return out


def _held(name: str, value: Any) -> dict[str, Any]:
    """A table of model keys and the values they are held at."""
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise UserError(f"{name}: expected a table of model keys, e.g. {{adhesion = 0.04}}")
    return dict(value)


@dataclasses.dataclass(frozen=True)
class CalibrationOptions(Options):
    """How a calibration is made: on which grid, fitting what, with which stages.

    Every field has its default, a description and a validator
    (:meth:`~activetissue.options.Options.help_rows`, ``activetissue calibrate --help``).
    The field names are distinct from those of
    :class:`~activetissue.sweep.targets.CalibrationTargets`, so that ``calibrate`` takes
    both as keywords.
    """

    sweep_dir: str | None = option(
        None,
        help="Folder of a finished sweep over the fitted parameters (its rows, configuration "
        "and droplets); unset: the calibration grid shipped with activetissue, or grid.",
        check=_checks.optional(path_text),
    )
    grid: str | None = option(
        None,
        help="A calibration grid file (tools/build_calibration_grid.py) in place of the "
        "shipped one; not with sweep_dir.",
        check=_checks.optional(path_text),
    )
    fit: tuple[str, ...] | None = option(
        None,
        help="Parameters to fit (model keys); unset: the sweep's varying parameters not in "
        "fixed. The others stay at fixed or the sweep's values.",
        check=_checks.optional(_axes),
    )
    fixed: Mapping[str, Any] | None = option(
        None,
        help="Values of other varying parameters of the sweep to hold (model keys), selecting "
        "the sweep's rows at those values; unset: none.",
        check=_checks.optional(_held),
    )
    refine: bool | None = option(
        None,
        help="Run the response-surface refinement near the grid optimum (simulations at the "
        "grid's run size); unset: with a sweep, yes; with a grid, no (the grid stage takes "
        "seconds, a refinement of the shipped grid hours).",
        check=_checks.optional(_checks.flag),
    )
    seeds: int = option(
        3,
        help="Seeds per refinement design point and for the verification.",
        check=_checks.whole(1),
    )
    max_rounds: int = option(
        2,
        help="Refinement rounds at most (a round whose optimum is on the box edge re-centres).",
        check=_checks.whole(1),
    )
    verify: bool | None = option(
        None,
        help="Run seeds simulations at the optimum and report their observables; unset: with "
        "a sweep, yes; with a grid, when refining.",
        check=_checks.optional(_checks.flag),
    )
