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


# --------------------------------------------------------------------------- unit errors


@pytest.mark.parametrize(
    "sim_unit, physical_unit, powers",
    [
        ("R^2/tau", "um^2/min", (2, -1, 0)),  # D
        ("tau", "min", (0, 1, 0)),  # τ_r, τ_f
        ("K*R", "dyn", (0, 0, 1)),  # F_eq
        ("K", "dyn/cm", (-1, 0, 1)),  # γ
        ("K/R", "Pa", (-2, 0, 1)),  # Young's modulus
    ],
)
def test_propagated_unit_error_matches_monte_carlo(sim_unit, physical_unit, powers):
    # Small errors (4-6 %), where first order is exact enough: the Monte-Carlo standard
    # deviation of value × R^a τ^b (K·R)^c, with the value and each unit drawn normally,
    # must equal the propagated error to 2 % (400,000 draws: its own scatter is 0.1 %).
    import numpy as np

    from activetissue.analysis.tensiometry import SimulationUnits
    from activetissue.units import sample_scaled

    units = SimulationUnits(8.0, 4.0, 3e-4, 0.4, 0.24, 0.15e-4)
    value, error = 2.5e-3, 1.0e-4
    q = units.quantity(value, error, sim_unit, physical_unit)["physical"]
    factor, _ = units.conversion(sim_unit, physical_unit)
    base = 8.0 ** powers[0] * 4.0 ** powers[1] * 3e-4 ** powers[2]
    draws = np.asarray(
        sample_scaled(
            value * factor / base,
            error * factor / base,
            [(8.0, 0.4, powers[0]), (4.0, 0.24, powers[1]), (3e-4, 0.15e-4, powers[2])],
            samples=400_000,
            seed=3,
            positive=False,
        )
    )
    # the mean of a negative power is biased at second order (E[1/R²] = (1 + 3 ε²)/R²)
    assert q["value"] == pytest.approx(draws.mean(), rel=0.01)
    assert q["error"] == pytest.approx(draws.std(), rel=0.02)
    # the units' part is there: without it the error is the measurement's alone
    assert q["error"] > 1.2 * q["statistical_error"]


def test_the_demo_diffusion_constant_carries_the_units_errors():
    # D = 3.9e-4 ± 0.3e-4 R²/τ at the ectoderm preset (R 8 ± 1 µm, τ 3.7 ± 1.3 s): the
    # measurement alone gives ± 0.031 µm²/min, with the units ± 0.18 (√(0.077² + 0.25² +
    # 0.35²) = 43 % of 0.41).
    from activetissue.analysis.tensiometry import SimulationUnits

    d = SimulationUnits(8.0, 3.7, 2.8e-4, 1.0, 1.3, 0.9e-4).quantity(
        3.9e-4, 0.3e-4, "R^2/tau", "um^2/min"
    )["physical"]
    assert d["value"] == pytest.approx(0.405, abs=0.001)
    assert d["statistical_error"] == pytest.approx(0.031, abs=0.001)
    assert d["error"] == pytest.approx(0.177, abs=0.002)


def test_log_normal_units_stay_positive():
    import numpy as np

    from activetissue.units import sample_scaled

    # τ ± 35 % drawn normally would reach zero, and 1/τ would be unbounded
    draws = np.asarray(sample_scaled(1.0, 0.0, [(3.7, 1.3, -1)], samples=100_000))
    assert draws.min() > 0 and np.median(draws) == pytest.approx(1 / 3.7, rel=0.01)
