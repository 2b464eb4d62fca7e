"""One set of validators for parameters, configs, sweep specs and assay options.

Each raises :class:`~activetissue.errors.UserError` with a one-line message that names the
field (``model.active_force``, ``strain``, ``sweep.seeds``...), so the command line can show
it without a traceback.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable
from typing import Any

from activetissue.errors import UserError


def number(
    name: str,
    value: Any,
    *,
    minimum: float | None = None,
    strict: bool = False,
    maximum: float | None = None,
) -> float:
    """A finite real number (not a bool), optionally bounded; returned as float.

    ``minimum`` is inclusive unless ``strict``; ``maximum`` is inclusive.
    """
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise UserError(f"{name}: expected a finite number, got {value!r}")
    if minimum is not None and (value < minimum or (strict and value == minimum)):
        op = ">" if strict else ">="
        raise UserError(f"{name}: {value} out of range (must be {op} {minimum})")
    if maximum is not None and value > maximum:
        raise UserError(f"{name}: {value} out of range (must be <= {maximum})")
    return float(value)


def positive(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """A finite number > 0 (>= 0 with ``allow_zero``)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise UserError(f"{name}: expected a finite number, got {value!r}")
    if value < 0 or (value == 0 and not allow_zero):
        raise UserError(f"{name}: {value} must be {'>=' if allow_zero else '>'} 0")
    return float(value)


def non_negative(name: str, value: Any) -> float:
    """A finite number >= 0."""
    return positive(name, value, allow_zero=True)


def integer(name: str, value: Any, *, minimum: int | None = None) -> int:
    """An integer (not a bool, not a float; numpy's integers count), optionally bounded below."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise UserError(f"{name}: expected an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise UserError(f"{name}: {value} out of range (must be >= {minimum})")
    return int(value)


def choice(name: str, value: Any, allowed: Iterable[str]) -> str:
    """One of ``allowed``."""
    allowed = tuple(allowed)
    if value not in allowed:
        raise UserError(f"{name}: {value!r} is not one of {', '.join(allowed)}")
    return str(value)


# Field validators of the options objects (activetissue.options): ``check(name, value)``
# returns the value, normalised, or raises UserError naming ``name``.


def flag(name: str, value: Any) -> bool:
    """true or false (also 1 or 0): ``--set figures=no``, a bare word, must not read as true."""
    if isinstance(value, bool):
        return value
    if isinstance(value, numbers.Integral) and value in (0, 1):
        return bool(value)
    raise UserError(f"{name}: expected true or false, got {value!r}")


def optional(check: Callable[[str, Any], Any]) -> Callable[[str, Any], Any]:
    """``check``, letting None (unset) pass."""

    def run(name: str, value: Any) -> Any:
        return None if value is None else check(name, value)

    return run


def whole(minimum: int) -> Callable[[str, Any], int]:
    """An integer at least ``minimum``; a text of digits (``"10"``, from a flag) is read."""

    def run(name: str, value: Any) -> int:
        if isinstance(value, str) and value.strip().lstrip("+-").isdigit():
            value = int(value)
        return integer(name, value, minimum=minimum)

    return run


def one_of(allowed: Iterable[str]) -> Callable[[str, Any], str]:
    """One of ``allowed`` (:func:`choice` as a field check)."""
    allowed = tuple(allowed)
    return lambda name, value: choice(name, value, allowed)


FIGURE_FORMATS = ("png", "svg", "pdf")
"""The figure formats every figure writer takes (matplotlib's, without a browser)."""


def figure_formats(name: str, value: Any) -> tuple[str, ...]:
    """Figure formats from ``"png,svg"`` or a list (case and a leading dot ignored)."""
    if isinstance(value, str):
        value = [f for f in value.replace(" ", "").split(",") if f]
    if not isinstance(value, Iterable):
        raise UserError(f"{name}: expected formats such as png,svg, got {value!r}")
    out = tuple(str(f).lower().lstrip(".") for f in value)
    for f in out:
        if f not in FIGURE_FORMATS:
            raise UserError(f"{name}: {f!r} is not one of {', '.join(FIGURE_FORMATS)}")
    return out
