"""Configuration files: one-line errors, and the old names of a run configuration."""

from __future__ import annotations

import pytest

from activetissue.assays.run.options import RunOptions, load_run_config
from activetissue.errors import UserError
from activetissue.io.config import read_toml


def test_a_missing_or_malformed_file_is_one_line(tmp_path):
    with pytest.raises(UserError, match="no such configuration file"):
        read_toml(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("steps = = 3\n")
    with pytest.raises(UserError, match="malformed TOML"):
        read_toml(bad)


@pytest.mark.parametrize(
    ("old", "new"),
    [("RunConfig", RunOptions), ("RunOptions", RunOptions), ("load_run_config", load_run_config)],
)
def test_the_old_names_warn(old, new):
    import activetissue.io.config as config

    with pytest.warns(DeprecationWarning, match="activetissue.assays.run.options"):
        assert getattr(config, old) is new
