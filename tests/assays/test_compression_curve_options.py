"""The measured curve's options as one typed object: keywords and object agree, the record."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from activetissue.assays.compression.curve import analyze_compression_curve
from activetissue.assays.compression.curve_options import CompressionCurveOptions
from activetissue.errors import UserError

from .test_compression import _synthetic_curve


def test_keywords_and_the_object_are_the_same_analysis(tmp_path):
    csv = tmp_path / "curve.csv"
    _synthetic_curve(csv, invert=True)
    given = {"R1": "150um", "R2": 120, "force_unit": "uN", "plate_speed": 2.0, "bootstrap": 0}
    by_name = analyze_compression_curve(csv, tmp_path / "a", **given)
    by_object = analyze_compression_curve(csv, tmp_path / "b", CompressionCurveOptions(**given))
    assert by_name == by_object
    saved = [json.loads((tmp_path / d / "summary.json").read_text()) for d in "ab"]
    assert saved[0] == saved[1]
    # the record is the options as run, every field in declaration order, values as given
    opts = CompressionCurveOptions.from_dict(saved[0]["options"])
    assert list(saved[0]["options"]) == list(CompressionCurveOptions.field_names())
    assert opts == CompressionCurveOptions(**given).validate()
    assert saved[0]["options"]["R1"] == "150um" and saved[0]["options"]["R2"] == 120
    with pytest.raises(TypeError, match="analyze_compression_curve\\(\\) got an unexpected"):
        analyze_compression_curve(csv, tmp_path / "c", r1="150um")
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("R1", "-3um", "R1"),
        ("length_unit", "s", "length_unit: 's' is not a unit of length"),
        ("time_unit", "um", "time_unit: 'um' is not a unit of time"),
        ("force_unit", "kg", "force_unit: 'kg' is not one of"),
        ("plate_speed", 0, "plate_speed: 0 must be > 0"),
        ("fit_delay", -1, "fit_delay: -1 must be >= 0"),
        ("poisson_ratio", 0.7, "poisson_ratio: 0.7 out of range"),
        ("hertz_geometry", "sphere", "hertz_geometry: 'sphere' is not one of"),
        ("bootstrap", -1, "bootstrap: -1 out of range"),
        ("force_column", "", "force_column: expected a column name"),
    ],
)
def test_a_bad_value_names_its_field(key, value, message):
    with pytest.raises(UserError, match=message):
        CompressionCurveOptions.from_overrides({key: value})


def test_the_curve_options_import_no_numerics():
    code = (
        "import sys, activetissue.assays.compression.curve_options as o; "
        "o.CompressionCurveOptions(); "
        "print(sorted(m for m in ('numpy', 'pandas', 'scipy', 'numba') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
