"""Quantities written as text and unit conversions."""

import math

import pytest

from activetissue.errors import UserError
from activetissue.units import (
    Quantity,
    conversion_factor,
    convert,
    diffusion_unit,
    normalize_unit,
    parse_quantity,
    quantity_dict,
    to_unit,
    unit_kind,
)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("2min", Quantity(2.0, "min")),
        ("2 min", Quantity(2.0, "min")),
        ("8um", Quantity(8.0, "um")),
        ("8 µm", Quantity(8.0, "um")),
        ("8micron", Quantity(8.0, "um")),
        ("1.5e2s", Quantity(150.0, "s")),
        (".5h", Quantity(0.5, "h")),
        ("20tau", Quantity(20.0, "tau")),
        ("3", Quantity(3.0, "frame")),
        (4, Quantity(4.0, "frame")),
    ],
)
def test_parse_quantity(text, expected):
    assert parse_quantity(text, "frame") == expected


def test_conversions():
    assert to_unit("120s", "min") == pytest.approx(2.0)
    assert to_unit(3.0, "min") == 3.0
    assert convert(8.0, "um", "mm") == pytest.approx(0.008)
    assert conversion_factor("h", "s") == 3600.0
    assert normalize_unit("(micron)") == "um"
    assert normalize_unit("R") == normalize_unit("r") == "R"
    assert unit_kind("pixel") == "length" and unit_kind("frames") == "time"
    assert diffusion_unit("micron", "minutes") == "um^2/min"


def test_errors():
    with pytest.raises(UserError, match="unknown unit"):
        parse_quantity("2 parsecs", "s")
    with pytest.raises(UserError, match="not a time"):
        parse_quantity("8um", "s", kind="time", what="frame_interval")
    with pytest.raises(UserError, match="cannot read"):
        parse_quantity("two minutes", "s")
    with pytest.raises(UserError):
        parse_quantity("nan", "s")
    with pytest.raises(UserError, match="cannot convert"):
        convert(1.0, "tau", "s")
    with pytest.raises(UserError, match="cannot be expressed"):
        to_unit("8px", "um", what="radius")


def test_quantity_dict_is_json_friendly():
    q = quantity_dict(math.nan, 0.1, "um^2/min", estimator="x")
    assert q == {"value": None, "error": 0.1, "unit": "um^2/min", "estimator": "x"}
