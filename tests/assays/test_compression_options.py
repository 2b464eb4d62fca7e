"""The tensiometer's options as one typed object: round trip, overrides, errors, old names."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import warnings

import pytest

from activetissue.assays.compression.options import CompressionOptions
from activetissue.errors import UserError

# `dir(activetissue.assays.compression)` before the module became a package, less the
# standard library's and third parties' names it imported (math, np, pd, Path, Any, ...).
OLD_NAMES = (
    "CLOSINGS CompressionGeometry Every ModelParameters PAPER_COMPRESSION Progress SEED_KEYS "
    "Simulation SimulationUnits SimulationUnstable Tissue TrajectoryWriter UserError "
    "WALL_LAWS Walls analyze_compression_curve analyze_compression_run analyze_relaxation "
    "cap_heights cap_radius cell_wall_forces combine_seeds "
    "compression_geometry_from_trajectory compression_measurements compression_values "
    "fit_hertz fit_relaxation force_balance hertz_from_loading load_droplet make_frame "
    "plate_setup positive_number preset_units propagate_error quantity_dict "
    "quantity_with_physical r1_r2_fitted read_trajectory rest_orientation roundness "
    "run_compression surface_tension_contact surface_tension_equatorial write_csv_atomic "
    "write_json"
).split()


def test_every_old_name_is_still_importable():
    import importlib

    package = importlib.import_module("activetissue.assays.compression")
    # its own names import quietly; those defined elsewhere still import, each with a
    # DeprecationWarning that names its home
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        missing = [name for name in OLD_NAMES if not hasattr(package, name)]
    assert missing == []
    warned = {str(w.message).split(" is ")[0].rsplit(".", 1)[1] for w in caught}
    assert all(w.category is DeprecationWarning for w in caught)
    assert warned == set(OLD_NAMES) - set(package.__all__)
    assert set(package.__all__) <= set(dir(package))
    for name in package.__all__:
        exec(f"from activetissue.assays.compression import {name}", {})
    with pytest.raises(AttributeError, match="no_such_name"):
        package.no_such_name  # noqa: B018


def test_the_options_module_imports_no_numerics():
    code = (
        "import sys, activetissue.assays.compression.options as o; o.CompressionOptions(); "
        "print(sorted(m for m in ('numpy', 'pandas', 'scipy', 'numba') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_round_trip_through_a_record():
    opts = CompressionOptions.from_overrides(
        {"hold_time": 300, "strain": 0.2, "closing": "top", "wall_spacing": 0.9, "sectors": 4}
    )
    record = opts.to_dict()
    assert list(record) == list(CompressionOptions.field_names())
    assert record["hold_time"] == 300.0 and isinstance(record["hold_time"], float)
    assert CompressionOptions.from_dict(record) == opts
    assert CompressionOptions.from_dict(CompressionOptions().to_dict()) == CompressionOptions()


def test_overrides_as_toml_text():
    opts = CompressionOptions.from_overrides(
        ["hold_time=300", "closing='top'", "closing=top", "orient=false", "wall_spacing=0.9"]
    )
    assert opts.hold_time == 300.0 and opts.closing == "top" and opts.orient is False
    assert opts.wall_spacing == 0.9
    # on top of a base: the rest of the base is kept
    more = CompressionOptions.from_overrides(["strain=0.2"], base=opts)
    assert more == dataclasses.replace(opts, strain=0.2)


def test_an_unknown_key_is_a_one_line_error_naming_it():
    with pytest.raises(UserError) as err:
        CompressionOptions.from_overrides(["hold_tme=300"])
    message = str(err.value)
    assert message.startswith("--set hold_tme: unknown key") and "\n" not in message
    assert "hold_time" in message  # the known keys are listed
    with pytest.raises(UserError, match="hold_tme"):
        CompressionOptions.from_dict({"hold_tme": 300})
    # a record written by a later version: the unknown key is ignored
    assert CompressionOptions.from_dict({"quiet": True}, strict=False) == CompressionOptions()


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("strain", 1.5, "strain: 1.5 must be between 0 and 1"),
        ("strain", 0, "strain: 0 must be > 0"),
        ("hold_time", -1, "hold_time: -1 must be > 0"),
        ("wall_speed", True, "wall_speed: expected a finite number, got True"),
        ("geometry_window", 1.5, r"geometry_window: 1.5 must be in \(0, 1\]"),
        ("record_every", 0, "record_every: 0 out of range"),
        ("record_every", 2.0, "record_every: expected an integer, got 2.0"),
        ("wall_law", "soft", "wall_law: 'soft' is not one of inverse_cube, harmonic"),
        ("closing", "bottom", "closing: 'bottom' is not one of both, top"),
        ("profile_mode", "hull", "profile_mode: 'hull' is not one of"),
        ("fit_delay", -0.5, "fit_delay: -0.5 must be >= 0"),
        ("orient", "no", "orient: expected true or false"),
        ("sectors", 0, "sectors: 0 out of range"),
        ("bootstrap", 1.5, "bootstrap: expected an integer"),
        ("wall_radius", 0, "wall_radius: 0 must be > 0"),
        ("length_unit_um", -8, "length_unit_um: -8 must be > 0"),
    ],
)
def test_a_bad_value_names_its_field(key, value, message):
    with pytest.raises(UserError, match=message):
        CompressionOptions.from_overrides({key: value})


def test_the_hold_must_hold_a_frame_to_measure():
    with pytest.raises(UserError, match=r"output_every: 300 leaves no frame .*\(must be <= 250\)"):
        CompressionOptions.from_overrides({"output_every": 300})
    assert CompressionOptions.from_overrides({"output_every": 250}).output_every == 250.0


def test_help_rows_carry_units_and_defaults():
    rows = {name: (default, unit) for name, default, unit, _ in CompressionOptions.help_rows()}
    assert rows["hold_time"] == (500.0, "τ") and rows["wall_speed"] == (1.0, "R/τ")
    assert rows["wall_stiffness"] == (1.0, "K·R") and rows["closing"] == ("both", "")
    assert all(text for *_, text in CompressionOptions.help_rows())


def test_an_older_record_with_a_value_now_refused_still_reads():
    from activetissue.assays.compression.reanalyze import recorded_options

    # `--set orient=no` was recorded as the word (and ran as true); `closing` predates both
    opts = recorded_options({"options": {"orient": "no", "hold_time": 30, "quiet": True}})
    assert (opts.orient, opts.hold_time, opts.closing) == (True, 30.0, "top")
