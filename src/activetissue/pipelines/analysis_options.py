"""The settings of ``activetissue analyze`` as one typed object, and validators of options.

:class:`AnalysisOptions` is what :func:`activetissue.pipelines.analyze.analyze_path` takes,
what ``activetissue analyze --set KEY=VALUE`` builds, what its ``--help`` lists and what
``summary.json`` records under ``options`` (read back with
:meth:`~activetissue.options.Options.from_dict`). This module imports no array library, so
``--help`` stays fast.

The validators (:func:`optional`, :func:`flag`, :func:`whole`, :func:`quantity`,
:func:`quantity_text`, :func:`unit_name`) follow :data:`activetissue.options.Check`:
``check(name, value)`` returns the value, normalised, or raises a one-line
:class:`~activetissue.errors.UserError` naming the field. The calibration targets
(:mod:`activetissue.sweep.targets`) use them too.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from typing import Any, TypeVar

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.options import Check, Options, option
from activetissue.units import normalize_unit, parse_quantity, to_unit, unit_kind

OptionsT = TypeVar("OptionsT", bound=Options)

MIN_TRACK_LENGTH = 10
"""Default shortest track kept, in frames: ``activetissue.io.tracks.DEFAULT_MIN_TRACK_LENGTH``,
stated here without importing pandas (a test checks that they agree)."""
DUPLICATES = ("error", "first", "mean")
"""What to do with two rows for the same track and frame (as ``read_tracks`` takes it)."""


def optional(check: Check) -> Check:
    """``check``, letting None (unset) pass."""

    def run(name: str, value: Any) -> Any:
        return None if value is None else check(name, value)

    return run


def flag(name: str, value: Any) -> bool:
    """A bool (``true``/``false`` on the command line)."""
    if not isinstance(value, bool):
        raise UserError(f"{name}: expected true or false, got {value!r}")
    return value


def whole(minimum: int) -> Check:
    """An integer at least ``minimum``; a text of digits (``"10"``, from a flag) is read."""

    def run(name: str, value: Any) -> int:
        if isinstance(value, str) and value.strip().lstrip("+-").isdigit():
            value = int(value)
        return _checks.integer(name, value, minimum=minimum)

    return run


def quantity(unit: str, *, allow_zero: bool = False) -> Check:
    """A quantity > 0 (>= 0 with ``allow_zero``), as a float in ``unit``.

    A bare number is taken in ``unit``; a text may carry another unit of the same kind
    (``"600s"`` for ``unit="min"`` gives 10.0).
    """

    def run(name: str, value: Any) -> float:
        return _checks.positive(name, to_unit(value, unit, what=name), allow_zero=allow_zero)

    return run


def quantity_text(kind: str, *, allow_zero: bool = False) -> Check:
    """A number or a text with a unit of ``kind`` (``"time"``, ``"length"``), kept as given.

    For a value whose bare number is in a unit known only later (the file's).
    """

    def run(name: str, value: Any) -> Any:
        q = parse_quantity(value, "frame" if kind == "time" else "px", kind=kind, what=name)
        _checks.positive(name, q.value, allow_zero=allow_zero)
        return value

    return run


def unit_name(kind: str) -> Check:
    """The name of a unit of ``kind`` (``"um"``, ``"micron"``), kept as given."""

    def run(name: str, value: Any) -> str:
        try:
            unit = normalize_unit(value)
        except UserError as exc:
            raise UserError(f"{name}: {exc}") from None
        if unit_kind(unit) != kind:
            raise UserError(f"{name}: {value!r} is not a unit of {kind}")
        return str(value)

    return run


def path_text(name: str, value: Any) -> str:
    """A file path, as text (JSON writes it)."""
    if not isinstance(value, str | os.PathLike):
        raise UserError(f"{name}: expected a file path, got {value!r}")
    return os.fspath(value)


def _formats(name: str, value: Any) -> tuple[str, ...]:
    from activetissue.assays.common import parse_formats  # imports matplotlib: at use only

    if isinstance(value, str):  # "png,svg", or "[png,svg]" as --help writes the default
        value = value.strip("[]").replace('"', "").replace("'", "")
    return parse_formats(value)


def with_keywords(
    cls: type[OptionsT],
    options: OptionsT | None,
    keywords: Mapping[str, Any],
    *,
    caller: str,
) -> OptionsT:
    """``options`` (default: the defaults) with some fields given as keywords, validated.

    What a function taking ``options=None, **keywords`` does first, so that a call naming
    the fields (``analyze_path(p, out, radius="8um")``) and one passing the object agree.

    Raises
    ------
    TypeError
        A keyword that is no field, as Python's own message for ``caller``.
    UserError
        A value out of range (naming the field).
    """
    names = cls.field_names()
    for key in keywords:
        if key not in names:
            raise TypeError(f"{caller}() got an unexpected keyword argument {key!r}")
    return cls.from_overrides(keywords, base=options)


@dataclasses.dataclass(frozen=True)
class AnalysisOptions(Options):
    """How a trajectory or a track table is read and analysed (``activetissue analyze``).

    Each field is declared with its unit, default and description (``--help`` lists them).
    Values given with a unit (``skip="10min"``) are kept as given: a bare number is in the
    file's unit, known only once the file is read.
    """

    frame_interval: str | float | None = option(
        None,
        help="Time between frames of a track table, e.g. 2min (a bare number is in the "
        "file's time unit); a GSD trajectory carries its times (if given, it must agree); "
        "unset: the file's, else frames.",
        check=optional(quantity_text("time")),
    )
    length_unit: str | None = option(
        None,
        help="Unit of the track positions, e.g. um; unset: the file's, else px "
        "(a simulation is in R).",
        check=optional(unit_name("length")),
    )
    radius: str | float | None = option(
        None,
        help="Mean cell radius R, e.g. 8um (a bare number is in the positions' unit), "
        "needed for tau* and the caging events; unset: 1 R for simulations, none for tracks.",
        check=optional(quantity_text("length")),
    )
    skip: str | float | None = option(
        None,
        help="Time discarded at the start, e.g. 20 or 10min (τ for simulations, else the "
        "tracks' time unit); unset: the paper's 20 τ transient for simulations, 0 for tracks.",
        check=optional(quantity_text("time", allow_zero=True)),
    )
    min_track_length: int = option(
        MIN_TRACK_LENGTH,
        help="Shortest track kept, in detected frames after skipping (the number dropped "
        "is reported).",
        check=whole(0),
    )
    min_lag: str | float | None = option(
        None,
        help="Smallest lag for the peak of α₂ (t_c), e.g. 6min, to skip short-lag "
        "artefacts (the tracks' time unit); unset: 0.",
        check=optional(quantity_text("time", allow_zero=True)),
    )
    max_lag: int | None = option(
        None,
        help="Largest lag of the MSD, in frames; unset: all.",
        check=optional(whole(1)),
    )
    formats: tuple[str, ...] = option(
        ("png",),
        help="Figure formats among png, svg, pdf (e.g. png,svg).",
        check=_formats,
    )
    remove_rotation: bool = option(
        False,
        help="Remove the rigid rotation (and the drift) of the droplet or explant before the MSD.",
        check=flag,
    )
    remove_drift: bool = option(
        True, help="Remove the centre-of-mass drift before the MSD.", check=flag
    )
    n_bootstrap: int = option(
        200, help="Bootstrap replicates over cells for the errors (0: no errors).", check=whole(0)
    )
    seed: int = option(0, help="Seed of the bootstrap.", check=whole(0))
    duplicates: str = option(
        "error",
        help="Two rows for the same track and frame: error, keep the first, or mean.",
        check=lambda name, value: _checks.choice(name, value, DUPLICATES),
    )
    drop_nan: bool = option(
        False, help="Drop rows of a track table with a missing position.", check=flag
    )
    g_r_max: float | None = option(
        None,
        unit="R",
        help="Largest distance of g(r), R (simulations); unset: 4 R.",
        check=optional(quantity("R")),
    )
    assume_pixels: bool = option(
        False,
        help="Analyse a track table that carries no units, and is given none, in px and "
        "frames (summary.json records it under input.units_assumed).",
        check=flag,
    )
