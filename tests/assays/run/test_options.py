"""A run configuration: one Options object, read from TOML with --set overrides."""

from __future__ import annotations

import pytest

from activetissue.assays.run.options import ASSAY, RunOptions, load_run_config, read_config
from activetissue.errors import UserError


def test_a_configuration_file_is_the_run_options(tmp_path):
    toml = tmp_path / "run.toml"
    toml.write_text('initial = "d.gsd"\nsteps = 200\n[model]\nactive_force = 0.5\n')
    config = load_run_config(toml, ["dt=0.005", "model.adhesion=0.05"], seed=7)
    assert isinstance(config, RunOptions)
    assert config.initial == str(tmp_path / "d.gsd")  # beside the file
    assert (config.steps, config.dt, config.seed) == (200, 0.005, 7)
    assert (config.model.active_force, config.model.adhesion) == (0.5, 0.05)
    assert list(config.to_dict())[-1] == "model" and config.to_dict()["model"]["adhesion"] == 0.05


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('initial = "d.gsd"\nstep = 5\n', "step: unknown option (one of initial, steps"),
        ('initial = "d.gsd"\nsteps = 0\n', "steps: 0 out of range"),
        ('initial = "d.gsd"\nsteps = 1.5\n', "steps: expected an integer"),
        ("steps = 5\n", "initial: no initial GSD file given"),
        ('initial = "d.gsd"\nmodel = 3\n', "model: expected a table"),
    ],
)
def test_a_bad_key_is_one_line_naming_it(tmp_path, text, message):
    toml = tmp_path / "run.toml"
    toml.write_text(text)
    with pytest.raises(UserError, match=message.replace("(", r"\(")):
        load_run_config(toml)


def test_the_file_s_relative_paths_are_taken_from_its_folder(tmp_path):
    (tmp_path / "cfg").mkdir()
    toml = tmp_path / "cfg" / "run.toml"
    toml.write_text('initial = "d.gsd"\n[model]\npreset = "ectoderm"\n')
    data = read_config(toml)
    assert data["initial"] == str(tmp_path / "cfg" / "d.gsd")
    assert data["model"] == {"preset": "ectoderm"}  # a shipped preset's name is a name
    assert read_config(tmp_path / "cfg" / "run.toml") == data


def test_the_command_reads_the_file_into_the_options():
    (config,) = ASSAY.inputs
    assert config.settings and config.slots == 0 and not config.flag.startswith("-")
    assert ASSAY.options_class() is RunOptions and ASSAY.files[0] == "run.json"
    assert ASSAY.keys_class().field_names() == ()  # its seed and dt are the file's
