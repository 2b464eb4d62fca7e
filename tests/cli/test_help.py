"""What ``--help`` tells a user: where to start, every --set key, the defaults."""

import pytest

from activetissue.cli import main
from activetissue.cli._common import typed_default


def help_text(capsys, argv):
    assert main([*argv, "--help"]) == 0
    return capsys.readouterr().out


def test_command_list_starts_with_demo(capsys):
    text = help_text(capsys, [])
    assert "Start with `activetissue demo" in " ".join(text.split())
    commands = text.split("commands:", 1)[1].split()
    assert commands[1] == "demo" and commands[2] == "start"  # first, and "start here"


@pytest.mark.parametrize("command", ["droplet", "compress", "fuse", "tension"])
def test_every_set_key_is_listed_with_its_default(capsys, command):
    from activetissue.assays.registry import assays
    from activetissue.cli._common import RunKeys

    (assay,) = [a for a in assays() if a.command == command]
    classes = (assay.keys_class() or RunKeys, assay.options_class())
    text = help_text(capsys, [command])
    assert "…" not in text and "..." not in text.split("--set keys")[1]
    listed = {}
    for line in text.split("--set keys", 1)[1].splitlines()[1:]:
        word = line.strip().split(" ")[0]
        if word.startswith("model."):
            break
        if "=" in word:
            key, value = word.split("=", 1)
            listed[key] = value
    keys = {name: default for c in classes for name, default, _, _ in c.help_rows()}
    assert set(listed) == set(keys)
    for key, default in keys.items():
        assert listed[key] == typed_default(default), key
    # each default as the help writes it, typed back after --set, is that default
    from activetissue.cli._common import read_settings

    for key, shown in listed.items():
        if shown != "(unset)":
            built, _ = read_settings(classes, [f"{key}={shown}"], model=True)
            (obj,) = [b for b in built if key in b.field_names()]
            assert getattr(obj, key) == getattr(type(obj)().validate(), key), key
    if command == "droplet":  # its identity: cells and seed, before the options
        assert text.index("cells=1000") < text.index("seed=0") < text.index("radius_width=")
    else:  # the run's keys, before the options
        assert "dt=0.01 τ" in text and "seed=1" in text
    assert "hold_time=500 τ" in text or command != "compress"
    assert "duration=1000 τ" in text or command != "fuse"
    assert "duration=500 τ" in text or command != "tension"
    assert "model.KEY=VALUE" in text and "active_force=" in text


def test_sensitivity_states_its_defaults(capsys):
    from activetissue.sweep.sensitivity import DEFAULT_RUN

    text = " ".join(help_text(capsys, ["sensitivity"]).split())
    assert f"default {DEFAULT_RUN['cells']}" in text
    assert f"default {DEFAULT_RUN['duration']:g}, {DEFAULT_RUN['transient']:g} τ" in text
    assert "seeds per point (default 4)" in text and "(default 0.1)" in text
    assert "default: Γ, σ and p_t of the ectoderm preset" in text
    assert "default: a temporary folder" in text


def test_failed_commands_leave_no_folder(tmp_path, capsys):
    out = tmp_path / "prep"
    assert main(["droplet", "--cells", "-5", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cells" in err[0]
    assert not out.exists()
    file = tmp_path / "a_file"
    file.write_text("")
    assert main(["droplet", "--cells", "10", "--out", str(file)]) == 2
    assert "not a folder" in capsys.readouterr().err
    missing = str(tmp_path / "missing.gsd")
    for argv in (
        ["compress", "--droplet", missing, "--out", str(out)],
        ["fuse", "--droplets", missing, missing, "--out", str(out)],
    ):
        assert main(argv) == 2
        assert "no such GSD file" in capsys.readouterr().err
        assert not out.exists(), argv


def _subcommands():
    import argparse

    from activetissue.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def test_every_default_is_written_one_way():
    """An option with a default says "(default X)", never a bare "(X)"."""
    import argparse

    flags = (argparse._HelpAction, argparse._StoreConstAction, argparse._AppendAction)
    for name, parser in _subcommands().items():
        for action in parser._actions:
            if not action.option_strings or isinstance(action, flags) or action.default is None:
                continue
            shown = f"{action.default:g}" if isinstance(action.default, float) else action.default
            assert "default" in action.help, (name, action.option_strings)
            assert not action.help.endswith(f"({shown})"), (name, action.help)


def test_set_keys_are_not_cut_at_an_abbreviation(capsys):
    text = help_text(capsys, ["analyze"])
    formats = next(line for line in text.splitlines() if line.strip().startswith("formats="))
    assert formats.count("(") == formats.count(")"), formats  # not cut at "(e.g"


def test_measured_curves_state_their_units_and_defaults(capsys):
    curve = " ".join(help_text(capsys, ["analyze-compression"]).split())
    assert "Units:" in curve
    assert "undeformed radius of the aggregate for the Hertz fit, e.g. 160um (default: R1)" in curve
    assert "(default um)" in curve and "(default s)" in curve and "(default dyn)" in curve
    movie = " ".join(help_text(capsys, ["analyze-fusion"]).split())
    assert "Units:" in movie and "(default 2)" in movie and "(default auto" in movie


def test_run_lists_the_configuration_keys(capsys):
    from activetissue.assays.run.options import RunOptions

    text = help_text(capsys, ["run"])
    keys = text.split("Keys of the configuration", 1)[1]
    for name, default, _unit, _text in RunOptions.help_rows():
        if name != "model":
            shown = "(required)" if default == "" else typed_default(default)
            assert f"{name}={shown}" in keys, name
    assert "model.KEY=VALUE" in keys


def test_compress_says_which_walls_move(capsys):
    from activetissue.assays.compression.options import CompressionOptions

    text = " ".join(help_text(capsys, ["compress"]).split())
    assert CompressionOptions().closing == "both"
    assert "by default both walls move" in text and "closing=top" in text


def test_reproduce_states_the_fusion_it_runs(capsys):
    from activetissue.reproduce.sizes import stage_sizes

    full = stage_sizes("full")["fusion"]
    text = " ".join(help_text(capsys, ["reproduce"]).split())
    assert f"2 × {full['cells']:,} cells over {full['duration']:,.0f} τ" in text


@pytest.mark.parametrize(
    ("command", "options"),
    [
        ("analyze-compression", "assays.compression.curve_options.CompressionCurveOptions"),
        ("render", "pipelines.render_options.RenderOptions"),
        ("sensitivity", "sweep.sensitivity_options.SensitivityOptions"),
    ],
)
def test_the_help_lists_every_option_from_its_field(capsys, command, options):
    import importlib

    from .test_analyze import check_set_keys_help

    module, name = f"activetissue.{options}".rsplit(".", 1)
    check_set_keys_help(capsys, command, getattr(importlib.import_module(module), name))


def test_a_flag_states_the_default_of_its_field(capsys):
    from activetissue.pipelines.render_options import RenderOptions
    from activetissue.sweep.calibration_options import CalibrationOptions

    render = " ".join(help_text(capsys, ["render"]).split("--set keys")[0].split())
    assert f"(default {RenderOptions().snr:g})" in render and "(default 0.86,0.86,4)" in render
    calibrate = " ".join(help_text(capsys, ["calibrate"]).split())
    assert f"verification (default {CalibrationOptions().seeds})" in calibrate
