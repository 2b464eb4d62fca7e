"""Presets shipped as data: they load, the defaults are the ectoderm preset, overrides win."""

import dataclasses

import pytest

from activetissue.errors import UserError
from activetissue.model.parameters import ModelParameters
from activetissue.presets import DEFAULT_PRESET, load_preset, preset_names


def test_presets_load_with_units_and_uncertainties():
    assert {"ectoderm", "mesendoderm", "paper"} <= set(preset_names())
    for name in ("ectoderm", "mesendoderm"):
        p = load_preset(name)
        for key in ("adhesion", "active_force", "persistence_time"):
            assert key in p.model and key in p.error and p.error[key] >= 0
        for unit in ("time_unit_s", "length_unit_um", "force_unit_dyn"):
            assert p.units[unit]["value"] > 0 and p.units[unit]["error"] > 0
        ModelParameters.from_dict({"preset": name}).validate(0.01)
    paper = load_preset("paper")
    assert (paper.model["active_force"], paper.model["persistence_time"]) == (0.88, 0.07)
    assert paper.time_unit_s == 4.0 and paper.force_unit_dyn == 3e-4


def test_defaults_are_the_ectoderm_preset():
    assert DEFAULT_PRESET == "ectoderm"
    default = ModelParameters()
    for key, value in load_preset("ectoderm").model.items():
        assert getattr(default, key) == value
    assert default.preset() == "ectoderm"
    assert default.describe()["reading"].startswith("per_cell")


def test_preset_key_and_overrides():
    meso = ModelParameters.from_dict({"preset": "mesendoderm"})
    assert meso.preset() == "mesendoderm"
    tuned = ModelParameters.from_dict({"preset": "paper", "active_force": 0.5})
    assert tuned.active_force == 0.5 and tuned.persistence_time == 0.07
    assert tuned.preset() is None  # an overridden preset is a custom set
    assert dataclasses.replace(meso, skin=0.5).preset() is None


def test_unknown_preset_is_a_one_line_error():
    with pytest.raises(UserError, match=r"model.preset: 'liver' is not one of ectoderm"):
        ModelParameters.from_dict({"preset": "liver"})


def test_run_config_takes_a_preset(tmp_path):
    from activetissue.assays.run.options import load_run_config

    toml = tmp_path / "run.toml"
    toml.write_text(
        'initial = "d.gsd"\nsteps = 10\nseed = 1\n[model]\npreset = "mesendoderm"\n'
        "persistence_time = 0.09\n"
    )
    config = load_run_config(toml, [], None)
    meso = load_preset("mesendoderm").model
    assert config.model.active_force == meso["active_force"]
    assert config.model.persistence_time == 0.09


# --------------------------------------------------------------------------- preset files

PRESET_FILE = """
[mine]
description = "a test preset"
source = "written by hand"
[mine.model]
adhesion = 0.05
active_force = 0.8
persistence_time = 0.06
xi_normalization = "chi"
[mine.error]
active_force = 0.05
[mine.units]
time_unit_s = { value = 5.0, error = 1.0 }
length_unit_um = { value = 9.0, error = 0.5 }
force_unit_dyn = { value = 3.0e-4, error = 0.6e-4 }
[mine.surface_tension]
value = 0.02
error = 0.004
source = "a slab"
"""


def test_a_preset_file_is_a_preset_everywhere_a_name_is(tmp_path, monkeypatch):
    from activetissue.analysis.tensiometry import preset_units

    path = tmp_path / "mine.toml"
    path.write_text(PRESET_FILE)
    monkeypatch.chdir(tmp_path)
    p = load_preset("mine.toml")
    assert (p.model["active_force"], p.time_unit_s, p.unit_error("time_unit_s")) == (0.8, 5.0, 1.0)
    assert p.surface_tension["value"] == 0.02 and p.sha256 and p.path == "mine.toml"
    params = ModelParameters.from_dict({"preset": "mine.toml"})
    assert params.xi_normalization == "chi" and params.adhesion == 0.05
    # Outputs record the file, and the assays take its units (with their errors).
    assert params.preset() == "mine.toml" and params.describe()["preset"] == "mine.toml"
    # the same values rebuilt (a record read back, a sweep's point) are the file's too
    assert ModelParameters(**params.to_dict()).preset() == "mine.toml"
    units = preset_units(params)
    assert (units.time_s, units.time_error_s, units.length_um) == (5.0, 1.0, 9.0)
    assert ModelParameters.from_dict({"preset": "mine.toml", "active_force": 0.9}).preset() is None


def test_preset_text_round_trips(tmp_path):
    from activetissue.presets import preset_text

    source = tmp_path / "a.toml"
    source.write_text(PRESET_FILE)
    p = load_preset(source)
    copy = tmp_path / "b.toml"
    copy.write_text(preset_text(p, table="again", comment="a copy\nof a preset"))
    q = load_preset(copy)
    for field in ("description", "source", "model", "error", "units", "surface_tension"):
        assert getattr(q, field) == getattr(p, field), field
    assert copy.read_text().startswith("# a copy\n# of a preset\n[again]\n")


def test_a_config_takes_a_preset_file_beside_it(tmp_path, monkeypatch):
    from activetissue.assays.run.options import load_run_config

    (tmp_path / "cfg").mkdir()
    (tmp_path / "cfg" / "mine.toml").write_text(PRESET_FILE)
    toml = tmp_path / "cfg" / "run.toml"
    toml.write_text('initial = "d.gsd"\nsteps = 10\n[model]\npreset = "mine.toml"\n')
    monkeypatch.chdir(tmp_path)  # not the config's folder: the preset is found beside it
    assert load_run_config(toml).model.active_force == 0.8
    # --set model.preset= is read from the working directory
    (tmp_path / "other.toml").write_text(PRESET_FILE.replace("0.8", "0.7"))
    config = load_run_config(toml, ["model.preset=other.toml"])
    assert config.model.active_force == 0.7


@pytest.mark.parametrize(
    "text, message",
    [
        ("[a]\n[a.units]\n", "units.time_unit_s: missing"),
        ("[a]\nmodle = 1\n", "modle: unknown key"),
        (PRESET_FILE.replace("active_force = 0.8", "sigma = 0.8"), "model.sigma: unknown key"),
        ("[a]\n[a.units]\ntime_unit_s = { value = -1 }\n", "time_unit_s.value: -1.0 must be > 0"),
        ("[a\n", "not a TOML preset file"),
        ("[a]\n[b]\n", "expected one preset table"),
    ],
)
def test_a_bad_preset_file_is_a_one_line_error(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(UserError, match=message) as err:
        ModelParameters.from_dict({"preset": str(path)})
    assert "\n" not in str(err.value)


def test_a_missing_preset_file_names_it():
    with pytest.raises(UserError, match=r"model\.preset: nowhere/p\.toml: no such preset file"):
        load_preset("nowhere/p.toml")


def test_the_preset_named_is_recorded_when_two_hold_the_same_values(tmp_path):
    # `predict` writes the preset it ran at with the slab's γ added: the same model values
    # as the shipped one. Parameters built from the file record the file (and take its γ);
    # the defaults stay the shipped preset, whatever files were read before.
    from activetissue.presets import preset_text

    copy = tmp_path / "with-gamma.toml"
    shipped = load_preset("ectoderm")
    copy.write_text(
        preset_text(dataclasses.replace(shipped, surface_tension={"value": 0.02, "error": 0.0}))
    )
    from_file = ModelParameters.from_dict({"preset": str(copy)})
    assert from_file == ModelParameters() and from_file.preset() == str(copy)
    assert ModelParameters().preset() == "ectoderm"
    assert ModelParameters.from_dict({"preset": "ectoderm"}).preset() == "ectoderm"
    # a replaced value is a custom set, whichever preset it came from
    assert dataclasses.replace(from_file, skin=0.5).preset() is None
