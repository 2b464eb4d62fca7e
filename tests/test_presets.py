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
    from activetissue.io.config import load_run_config

    toml = tmp_path / "run.toml"
    toml.write_text(
        'initial = "d.gsd"\nsteps = 10\nseed = 1\n[model]\npreset = "mesendoderm"\n'
        "persistence_time = 0.09\n"
    )
    config = load_run_config(toml, [], None)
    meso = load_preset("mesendoderm").model
    assert config.model.active_force == meso["active_force"]
    assert config.model.persistence_time == 0.09
