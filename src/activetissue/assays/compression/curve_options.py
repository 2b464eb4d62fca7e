"""How a measured tensiometer curve is read and fitted: one frozen object, call to record.

:class:`CompressionCurveOptions` holds the settings of
:func:`~activetissue.assays.compression.curve.analyze_compression_curve`: the radii for
Laplace's law, the units and columns of the CSV, the stop, the relaxation fit and the Hertz
fit. ``summary.json`` records it (:meth:`~activetissue.options.Options.to_dict`) under
``options``; ``activetissue analyze-compression --help`` lists it.

Light on purpose (no numpy): the command line builds the object before anything heavy is
imported. The sets of allowed words that live with the analysis (the force units, the Hertz
geometries) are imported only when a value is checked.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.options import Options, option, quantity_text, unit_name


def _length(name: str, value: Any) -> Any:
    """A length > 0: a number (in ``length_unit``) or a text with its unit, kept as given."""
    return quantity_text("length")(name, value)


def _text(name: str, value: Any) -> str:
    """A column's name."""
    if not isinstance(value, str) or not value:
        raise UserError(f"{name}: expected a column name, got {value!r}")
    return value


def _force_unit(name: str, value: Any) -> str:
    from activetissue.analysis.tensiometry import force_to_dyn  # costs numpy: at use only

    force_to_dyn(1.0, value)  # refuses an unknown unit, naming force_unit
    return value


def _poisson_ratio(name: str, value: Any) -> float:
    """-1 < ν <= 0.5."""
    return _checks.number(name, value, minimum=-1.0, strict=True, maximum=0.5)


def _hertz_geometry(name: str, value: Any) -> str:
    from activetissue.analysis.tensiometry import HERTZ_GEOMETRIES

    return _checks.choice(name, value, HERTZ_GEOMETRIES)


@dataclasses.dataclass(frozen=True)
class CompressionCurveOptions(Options):
    """How an experimental tensiometer curve is read, and how it is fitted.

    Lengths are numbers in ``length_unit`` or texts with a unit (``"180um"``); they are
    kept as given. Times are in ``time_unit``. The file and the output folder are not
    options: they are arguments of
    :func:`~activetissue.assays.compression.curve.analyze_compression_curve`.
    """

    R1: str | float | None = option(
        None,
        help="Equatorial radius, e.g. 180um (a bare number is in length_unit); unset: no "
        "surface tension.",
        check=_checks.optional(_length),
    )
    R2: str | float | None = option(
        None,
        help="Radius of curvature at the equator, e.g. 170um (a bare number is in "
        "length_unit); with R1, γ = F_eq / (π R1² (1/R2 − 1/R1)); unset: no surface tension.",
        check=_checks.optional(_length),
    )
    length_unit: str = option(
        "um",
        help="Unit of bare lengths and of the displacement column.",
        check=unit_name("length"),
    )
    time_unit: str = option("s", help="Unit of the time column.", check=unit_name("time"))
    force_unit: str = option(
        "dyn",
        help="Unit of the force column: dyn, N, mN, uN, nN or mg of balance reading.",
        check=_force_unit,
    )
    time_column: str | None = option(
        None,
        help="Name of the time column; unset: found by name (time, t) or the first column.",
        check=_checks.optional(_text),
    )
    force_column: str | None = option(
        None,
        help="Name of the force column; unset: found by name (force, f) or the second column.",
        check=_checks.optional(_text),
    )
    displacement_column: str | None = option(
        None,
        help="Name of the plate-displacement column; unset: found by name (displacement, d), "
        "or none.",
        check=_checks.optional(_text),
    )
    plate_speed: float | None = option(
        None,
        help="Plate speed, in length_unit per time_unit, from which the displacement is built "
        "(from the start of the record) when there is no displacement column; unset: none.",
        check=_checks.optional(_checks.positive),
    )
    stop_time: float | None = option(
        None,
        help="When the plate stopped, in time_unit; unset: the time of the force peak.",
        check=_checks.optional(_checks.number),
    )
    fit_delay: float = option(
        0.0,
        help="Start the relaxation fit this long after the stop, in time_unit.",
        check=_checks.non_negative,
    )
    aggregate_radius: str | float | None = option(
        None,
        help="Undeformed radius of the aggregate for the Hertz fit, e.g. 160um (a bare number "
        "is in length_unit); unset: R1.",
        check=_checks.optional(_length),
    )
    poisson_ratio: float = option(
        0.5,
        help="The Poisson ratio ν of the Hertz fit, dimensionless: F = (4/3) E* √R δ^(3/2), "
        "E = E* (1 − ν²).",
        check=_poisson_ratio,
    )
    hertz_geometry: str = option(
        "two_plates",
        help='δ = d/2 between two plates (``"two_plates"``), δ = d for a sphere on a plate '
        '(``"sphere_on_plate"``), d the plate travel.',
        check=_hertz_geometry,
    )
    bootstrap: int = option(
        200,
        help="Block-bootstrap refits of the relaxation fit (0: covariance errors only).",
        check=_checks.whole(0),
    )
    seed: int = option(0, help="Seed of the bootstrap.", check=_checks.whole(0))
