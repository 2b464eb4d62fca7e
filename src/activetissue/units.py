"""Physical quantities given as text ("2min", "8um") and unit conversions.

Two families of units are known: time (``s``, ``ms``, ``min``, ``h``) and length (``nm``,
``um``, ``mm``, ``m``). Three units cannot be converted to any other: ``tau`` (the
simulation time unit τ = b/K), ``R`` (the simulation length unit, the mean cell radius) and
the data units ``frame`` (a frame interval of unknown duration) and ``px`` (a pixel of
unknown size). Units are written in a canonical short form (``um`` for µm, ``s`` for
seconds) so that summaries are plain ASCII.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import NamedTuple

from activetissue.errors import UserError

# Factors to a base unit of the family (seconds; micrometres).
_TIME = {"ms": 1e-3, "s": 1.0, "min": 60.0, "h": 3600.0}
_LENGTH = {"nm": 1e-3, "um": 1.0, "mm": 1e3, "cm": 1e4, "m": 1e6}
# Units that are their own family: no conversion to or from them.
_TIME_ALONE = ("tau", "frame")
_LENGTH_ALONE = ("R", "px")

_ALIASES = {
    "ms": "ms",
    "msec": "ms",
    "millisecond": "ms",
    "milliseconds": "ms",
    "s": "s",
    "sec": "s",
    "secs": "s",
    "second": "s",
    "seconds": "s",
    "min": "min",
    "mins": "min",
    "minute": "min",
    "minutes": "min",
    "h": "h",
    "hr": "h",
    "hrs": "h",
    "hour": "h",
    "hours": "h",
    "tau": "tau",
    "τ": "tau",
    "frame": "frame",
    "frames": "frame",
    "nm": "nm",
    "nanometer": "nm",
    "nanometre": "nm",
    "um": "um",
    "µm": "um",
    "μm": "um",
    "micron": "um",
    "microns": "um",
    "micrometer": "um",
    "micrometre": "um",
    "micrometers": "um",
    "micrometres": "um",
    "mm": "mm",
    "millimeter": "mm",
    "cm": "cm",
    "m": "m",
    "meter": "m",
    "metre": "m",
    "r": "R",
    "px": "px",
    "pixel": "px",
    "pixels": "px",
}

_NUMBER_UNIT = re.compile(r"^\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(\S*)\s*$")


class Quantity(NamedTuple):
    """A value with its (canonical) unit, e.g. ``Quantity(2.0, "min")``."""

    value: float
    unit: str


def normalize_unit(unit: str) -> str:
    """Canonical short name of a unit (``"micron"`` → ``"um"``, ``"sec"`` → ``"s"``).

    Raises
    ------
    UserError
        If the unit is not known.
    """
    key = str(unit).strip()
    if key.startswith("(") and key.endswith(")"):  # TrackMate writes "(micron)"
        key = key[1:-1].strip()
    canonical = _ALIASES.get(key) or _ALIASES.get(key.lower())
    if canonical is None:
        raise UserError(
            f"unknown unit {unit!r} (known: {', '.join(sorted(set(_ALIASES.values())))})"
        )
    return canonical


def unit_kind(unit: str) -> str:
    """``"time"`` or ``"length"`` for a unit name."""
    u = normalize_unit(unit)
    if u in _TIME or u in _TIME_ALONE:
        return "time"
    return "length"


def parse_quantity(
    text: str | float | int | Quantity,
    default_unit: str,
    *,
    kind: str | None = None,
    what: str = "value",
) -> Quantity:
    """Read a quantity written as text ("2min", "8 um", "0.5") or given as a number.

    Parameters
    ----------
    text : str, float, int or Quantity
        A number, optionally followed by a unit. A bare number takes ``default_unit``.
    default_unit : str
        Unit of a bare number.
    kind : str, optional
        ``"time"`` or ``"length"``: if given, the unit must be of this kind.
    what : str
        Name of the option, used in error messages.

    Returns
    -------
    Quantity
        Value and canonical unit.
    """
    if isinstance(text, Quantity):
        value, unit = float(text.value), normalize_unit(text.unit)
    elif isinstance(text, int | float) and not isinstance(text, bool):
        value, unit = float(text), normalize_unit(default_unit)
    else:
        match = _NUMBER_UNIT.match(str(text))
        if match is None:
            raise UserError(f"{what}: cannot read {text!r} as a number with a unit (e.g. '2min')")
        value = float(match.group(1))
        unit = normalize_unit(match.group(2)) if match.group(2) else normalize_unit(default_unit)
    if not math.isfinite(value):
        raise UserError(f"{what}: {text!r} is not a finite number")
    if kind is not None and unit_kind(unit) != kind:
        raise UserError(f"{what}: {text!r} is not a {kind} (unit {unit})")
    return Quantity(value, unit)


def conversion_factor(from_unit: str, to_unit: str) -> float:
    """Factor f such that ``value_in_to_unit = f * value_in_from_unit``.

    Raises
    ------
    UserError
        If the units are of different kinds or one of them cannot be converted
        (``tau``, ``R``, ``frame``, ``px`` convert only to themselves).
    """
    a, b = normalize_unit(from_unit), normalize_unit(to_unit)
    if a == b:
        return 1.0
    for table in (_TIME, _LENGTH):
        if a in table and b in table:
            return table[a] / table[b]
    raise UserError(f"cannot convert {a} to {b}")


def convert(value: float, from_unit: str, to_unit: str) -> float:
    """Convert ``value`` from ``from_unit`` to ``to_unit`` (see :func:`conversion_factor`)."""
    return float(value) * conversion_factor(from_unit, to_unit)


def to_unit(text: str | float | int | Quantity, unit: str, *, what: str = "value") -> float:
    """Parse ``text`` (a bare number is taken in ``unit``) and return its value in ``unit``."""
    q = parse_quantity(text, unit, kind=unit_kind(unit), what=what)
    try:
        return convert(q.value, q.unit, unit)
    except UserError:
        raise UserError(f"{what}: {text!r} cannot be expressed in {unit}") from None


def diffusion_unit(length_unit: str, time_unit: str) -> str:
    """Unit string of a diffusion constant, e.g. ``"um^2/min"``."""
    return f"{normalize_unit(length_unit)}^2/{normalize_unit(time_unit)}"


def quantity_dict(value: float | None, error: float | None, unit: str, **extra: object) -> dict:
    """A summary field ``{"value": ..., "error": ..., "unit": ...}``; NaN becomes None (JSON)."""

    def clean(x: float | None) -> float | None:
        if x is None:
            return None
        x = float(x)
        return x if math.isfinite(x) else None

    out: dict[str, object] = {"value": clean(value), "error": clean(error), "unit": unit}
    out.update(extra)
    return out


# --------------------------------------------------------------------------- unit errors


def power_relative_error(exponents: Sequence[float], relative_errors: Sequence[float]) -> float:
    """Relative error of a product of units raised to powers, Π u_k^(e_k), to first order.

    The units' errors are independent: (δ/Π)² = Σ (e_k δu_k/u_k)². For a diffusion constant
    in µm²/min (R² / τ) with R ± 12.5 % and τ ± 35 %: √((2 × 0.125)² + 0.35²) = 43 %.

    Parameters
    ----------
    exponents : sequence of float
        The power e_k of each unit.
    relative_errors : sequence of float
        The relative standard error δu_k/u_k of each unit (0: exact).
    """
    return math.sqrt(
        sum((float(e) * float(r)) ** 2 for e, r in zip(exponents, relative_errors, strict=True))
    )


def scaled_with_error(
    value: float | None, error: float | None, factor: float, factor_error: float = 0.0
) -> tuple[float | None, float | None]:
    """``value × factor`` and its standard error, the factor's own error included.

    Parameters
    ----------
    value : float or None
        A measured value, in the units the factor converts from (None: not measured).
    error : float or None
        Its standard error (None counts as 0).
    factor : float
        The conversion factor.
    factor_error : float
        The factor's relative standard error (that of the units it is made of:
        :func:`power_relative_error`).

    Returns
    -------
    (float or None, float or None)
        The converted value and error, with the relative errors of the value and of the
        factor added in quadrature: (δq/q)² = (δv/v)² + (δf/f)². The error is None only
        where the value is.
    """
    if value is None or not math.isfinite(float(value)):
        return None, None
    scaled = float(value) * factor
    own = abs(float(error) * factor) if error is not None and math.isfinite(error) else 0.0
    return scaled, math.hypot(own, abs(scaled) * factor_error)


def sample_scaled(
    value: float,
    error: float,
    units: Sequence[tuple[float, float, float]],
    *,
    samples: int = 100_000,
    seed: int = 0,
    positive: bool = True,
) -> list[float]:
    """Monte-Carlo draws of ``value × Π u_k^(e_k)`` with the value and the units sampled.

    The value is drawn from a normal distribution; each unit from a log-normal one of the
    same median and relative spread when ``positive`` (a unit is a positive scale: a
    normal draw of τ ± 35 % would reach zero and make 1/τ unbounded), else from a normal
    one. Used to check :func:`scaled_with_error` and to give the spread of a conversion
    whose units are too uncertain for first order.

    Parameters
    ----------
    value : float
        The measured value.
    error : float
        Its standard error.
    units : sequence of (value, error, exponent)
        Each unit's value, standard error and power.
    samples : int
        Draws.
    seed : int
        Seed of the draws.
    positive : bool
        Log-normal units (True) or normal ones.

    Returns
    -------
    list of float
        The draws of the converted value.
    """
    import numpy as np

    rng = np.random.default_rng([seed, 0x0417])
    out = rng.normal(float(value), float(error or 0.0), samples)
    for u, du, exponent in units:
        rel = float(du or 0.0) / float(u)
        if positive:
            draw = float(u) * np.exp(rng.normal(0.0, rel, samples))
        else:
            draw = rng.normal(float(u), float(du or 0.0), samples)
        out = out * draw ** float(exponent)
    return out.tolist()
