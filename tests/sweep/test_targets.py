"""CalibrationTargets: values normalised and checked, read back, and the same fit either way."""

from __future__ import annotations

import dataclasses
import json

import pytest

from activetissue.errors import UserError
from activetissue.sweep.calibrate import calibrate
from activetissue.sweep.targets import (
    CalibrationTargets,
    experimental_targets,
    recorded_targets,
)

from .test_calibrate import TRUE, _targets_for, grid_store  # noqa: F401 (a fixture)


def test_quantities_are_normalised_and_round_trip():
    t = CalibrationTargets.from_overrides(
        {
            "radius": "8um",
            "radius_error": "1000nm",
            "t_c": "600s",
            "D": 0.2,
            "time_unit": "4s",
            "alpha_range": [0.8, 1.2],
            "constraints": {"D_min": 1e-5, "tau_star_range": [0.01, 1]},
        }
    )
    assert (t.radius, t.radius_error, t.t_c, t.time_unit) == (8.0, 1.0, 10.0, 4.0)
    assert t.alpha_range == (0.8, 1.2)
    assert t.constraints == {"D_min": 1e-5, "tau_star_range": (0.01, 1.0)}
    back = CalibrationTargets.from_dict(json.loads(json.dumps(t.to_dict())))
    assert back == t
    assert list(t.to_dict()) == list(CalibrationTargets.field_names())


def test_set_texts_are_read_as_toml():
    t = CalibrationTargets.from_overrides(
        [
            "tissue=mesendoderm",
            "t_c=600s",
            "phi=0.9",
            "alpha_range=[0.8, 1.2]",
            "constraints={D_min = 1e-5}",
            "time_unit=86",
        ]
    )
    assert t.tissue == "mesendoderm" and t.t_c == 10.0 and t.phi == 0.9
    assert t.alpha_range == (0.8, 1.2) and t.constraints == {"D_min": 1e-5}
    assert t.time_unit == 86.0
    # The targets they give: the paper's mesendoderm with t_c and φ replaced.
    e = experimental_targets(t)
    assert e["D"] == 0.60 and e["t_c"] == 10.0 and e["phi"] == 0.9


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"radius": "8s", "D": 0.2, "t_c": 20}, "radius: '8s' is not a length"),
        ({"radius": 8, "D": -0.2, "t_c": 20}, "D: -0.2 must be > 0"),
        ({"radius": 8, "D": 0.2, "t_c": "soon"}, "t_c: cannot read 'soon'"),
        ({"tissue": "liver"}, "tissue: 'liver' is not one of ectoderm, mesendoderm"),
        ({"tissue": "ectoderm", "alpha_range": [1.2, 0.8]}, "alpha_range: low 1.2"),
        ({"tissue": "ectoderm", "alpha_range": 1.0}, "alpha_range: expected two numbers"),
        ({"tissue": "ectoderm", "constraints": {"D_max": 1}}, "constraints.D_max: unknown key"),
        ({"tissue": "ectoderm", "phi_error": "x"}, "phi_error: expected a finite number"),
        ({"tissue": "ectoderm", "time_unit": "3um"}, "time_unit: '3um' is not a time"),
        ({"tissue": "ectoderm", "length_unit": "parsec"}, "length_unit: unknown unit"),
        ({"nonsense": 1}, "nonsense: unknown option (one of tracks, "),
    ],
)
def test_a_bad_value_is_one_line_naming_the_field(overrides, message):
    with pytest.raises(UserError) as exc:
        CalibrationTargets.from_overrides(overrides)
    assert str(exc.value).startswith(message), str(exc.value)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"D": 0.2, "t_c": 20}, "radius: the cell radius is required"),
        ({"radius": 8, "t_c": 20}, "D: required"),
        ({"radius": 8, "D": 0.2}, "t_c: required"),
        ({"tissue": "ectoderm", "frame_interval": "2min"}, "frame_interval: says how to read"),
        ({"tissue": "ectoderm", "skip": "20min"}, "skip: says how to read tracks"),
        ({"tracks": "t.csv", "radius": 8, "D_error": 0.1}, "D_error: the error of a given D"),
        ({"tracks": "t.csv", "radius": 8, "t_c_error": 1}, "t_c_error: the error of a given t_c"),
    ],
)
def test_contradictory_or_missing_targets_are_refused(overrides, message):
    with pytest.raises(UserError) as exc:
        CalibrationTargets.from_overrides(overrides)
    assert str(exc.value).startswith(message), str(exc.value)
    assert "\n" not in str(exc.value)


def test_an_unknown_keyword_is_a_type_error():
    with pytest.raises(TypeError, match="calibrate\\(\\) got an unexpected keyword argument 'Dee'"):
        calibrate(Dee=0.2, t_c=20, radius=8, out_dir="unused", sweep_dir="unused")
    with pytest.raises(TypeError, match="experimental_targets\\(\\) got an unexpected"):
        experimental_targets(tissu="ectoderm")


def _saved(out):
    """``calibration.json`` as written, less the paths of its files (NaN compares equal)."""
    result = json.loads((out / "calibration.json").read_text())
    return json.dumps({k: v for k, v in result.items() if k not in ("figure", "json", "preset")})


def test_keyword_call_and_targets_call_give_the_same_calibration(grid_store, tmp_path):  # noqa: F811
    given = {
        **_targets_for(TRUE),
        "D_error": 0.01,
        "radius_error": 0.2,
        "time_unit": 3.7,
        "alpha_range": (0.5, 1.5),
        "constraints": {"D_min": 5e-5},
    }
    run = {"sweep_dir": grid_store, "refine": False, "verify": False, "progress": False}
    old = calibrate(**given, out_dir=tmp_path / "old", **run)
    assert old["calibration_targets"]["radius"] == 8.0
    # An object made directly (not validated: radius as a text) is validated by calibrate.
    targets = CalibrationTargets(**{**given, "radius": "8um"})
    new = calibrate(targets, out_dir=tmp_path / "new", **run)
    assert new["grid"]["best"] == old["grid"]["best"] and new["mismatch"] == old["mismatch"]
    assert _saved(tmp_path / "new") == _saved(tmp_path / "old")
    # Keywords replace the fields of the object they are given with.
    calibrate(dataclasses.replace(targets, D=1.0), D=given["D"], out_dir=tmp_path / "m", **run)
    assert _saved(tmp_path / "m") == _saved(tmp_path / "old")
    # What calibration.json records reads back as the targets used.
    assert recorded_targets(tmp_path / "new") == targets.validate()
    assert recorded_targets(new) == targets.validate()
    saved = json.loads((tmp_path / "new" / "calibration.json").read_text())
    assert saved["calibration_targets"]["alpha_range"] == [0.5, 1.5]
    assert saved["calibration_targets"]["time_unit"] == 3.7


def test_a_calibration_that_cannot_start_writes_nothing(grid_store, tmp_path):  # noqa: F811
    out = tmp_path / "cal"
    with pytest.raises(UserError, match="D: required"):
        calibrate(radius=8, t_c=20, sweep_dir=grid_store, out_dir=out)
    with pytest.raises(UserError, match="the store also varies active_force"):
        calibrate(tissue="ectoderm", fit=["adhesion"], sweep_dir=grid_store, out_dir=out)
    assert not out.exists()
