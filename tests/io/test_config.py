"""A run configuration: one Options object, read from TOML with --set overrides."""

from __future__ import annotations

import pytest

from activetissue.errors import UserError
from activetissue.io.config import RunOptions, load_run_config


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


def test_the_old_name_warns():
    import activetissue.io.config as config

    with pytest.warns(DeprecationWarning, match="RunOptions"):
        assert config.RunConfig is RunOptions
