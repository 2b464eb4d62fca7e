"""What ``activetissue reproduce`` runs: one frozen object from the command line (or a call)
to the stages. Light on purpose (no numerical library)."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from typing import Any

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.options import Options, option

MODES = ("quick", "full")
"""Reduced sizes (about 10 minutes on 2 cores) or the paper's."""
READINGS = ("per_cell", "per_pair")
"""The active scopes a reproduction may run under."""


def _names(name: str, value: Any) -> tuple[str, ...] | None:
    """None, or a sequence of names (stages), as a tuple."""
    if value is None:
        return None
    if isinstance(value, str) or not hasattr(value, "__iter__"):
        raise UserError(f"{name}: expected a list of names, got {value!r}")
    return tuple(str(v) for v in value)


def _paths(name: str, value: Any) -> tuple[str, ...] | None:
    """None, or a sequence of paths, as a tuple of their texts."""
    if value is None:
        return None
    if isinstance(value, str | os.PathLike) or not hasattr(value, "__iter__"):
        raise UserError(f"{name}: expected a list of paths, got {value!r}")
    return tuple(os.fspath(v) for v in value)


def _path(name: str, value: Any) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str | os.PathLike):
        raise UserError(f"{name}: expected a path, got {value!r}")
    return os.fspath(value)


def _readings(name: str, value: Any) -> bool | tuple[tuple[str, str], ...]:
    """True or False (all six readings, or none), or (scope, ξ) pairs."""
    if isinstance(value, bool):
        return value
    if isinstance(value, str) or not hasattr(value, "__iter__"):
        raise UserError(f"{name}: expected true, false or a list of (scope, xi) pairs")
    pairs = tuple(tuple(str(v) for v in pair) for pair in value)
    if any(len(pair) != 2 for pair in pairs):
        raise UserError(f"{name}: each reading is a (scope, xi) pair, got {value!r}")
    return pairs  # type: ignore[return-value]


def _cells(name: str, value: Any) -> int | Mapping[str, int] | None:
    """None, one droplet size for every stage, or a size per stage."""
    if value is None or isinstance(value, Mapping):
        return value
    return _checks.integer(name, value, minimum=1)


@dataclasses.dataclass(frozen=True)
class ReproduceOptions(Options):
    """The stages of the reproduction, their sizes and what they start from.

    Where the stages run (``scheduler``, ``workers``) and the progress callback are not
    options: they are arguments of :func:`~activetissue.reproduce.reproduce`.
    """

    mode: str = option(
        "quick",
        help='``"quick"`` (reduced sizes, about 10 minutes on 2 cores) or ``"full"`` (the '
        "paper's).",
        check=_checks.one_of(MODES),
    )
    preset: str = option(
        "ectoderm",
        help="Parameter preset (model values and physical units): a name or a preset file.",
        check=_path,
    )
    reading: str | None = option(
        None,
        help="The active_scope to run under (per_cell or per_pair); unset: the preset's.",
        check=_checks.optional(_checks.one_of(READINGS)),
    )
    stages: tuple[str, ...] | None = option(
        None,
        help="Stages to run; unset: all but readings (the others are reported from their "
        "cache when it matches, else as not run).",
        check=_names,
    )
    readings: bool | tuple[tuple[str, str], ...] = option(
        False, help="Add the reading comparison (all six readings when true).", check=_readings
    )
    cells: int | Mapping[str, int] | None = option(
        None, help="Replace every droplet size (toy runs, tests).", check=_cells
    )
    time_scale: float | None = option(
        None,
        help="Multiply every run length (toy runs, tests).",
        check=_checks.optional(_checks.positive),
    )
    seed: int = option(
        1,
        help="First seed (droplets and dynamics); replicate k uses seed + k.",
        check=_checks.whole(0),
    )
    compression_runs: tuple[str, ...] | None = option(
        None, help="Analyse these existing compression runs instead of simulating.", check=_paths
    )
    fusion_run: str | None = option(
        None, help="Analyse this existing fusion run instead of simulating.", check=_path
    )
    force: bool = option(
        False,
        help="Re-run selected stages even when their cache matches, and replace a stage that "
        "succeeded under other settings.",
        check=_checks.flag,
    )
