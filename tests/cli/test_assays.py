"""The assay and sweep commands run end to end on tiny inputs (wiring, outputs, errors)."""

import json

import pytest

from activetissue.cli import main
from tests.sweep.conftest import droplet_file, write_sweep  # noqa: F401  (fixture)


def test_compress_command(tmp_path, small_droplet_file, capsys):
    out = tmp_path / "tst"
    argv = [
        "compress",
        "--droplet",
        str(small_droplet_file),
        "--out",
        str(out),
        "--quiet",
        "--set",
        "hold_time=6",
        "--set",
        "output_every=1",
        "--set",
        "bootstrap=20",
    ]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert "relaxation_time" in summary and (out / "force.csv").exists()
    assert (
        main(
            [
                "compress",
                "--droplet",
                str(small_droplet_file),
                "--out",
                str(out),
                "--force",
                "--set",
                "strain=2",
            ]
        )
        == 2
    )
    assert "strain" in capsys.readouterr().err


def test_fuse_command(tmp_path, small_droplet_file, capsys):
    out = tmp_path / "fusion"
    drops = [str(small_droplet_file), str(small_droplet_file)]
    argv = [
        "fuse",
        "--droplets",
        *drops,
        "--out",
        str(out),
        "--quiet",
        "--set",
        "duration=10",
        "--set",
        "measure_every=2",
        "--set",
        "checkpoint_every=5",
        "--set",
        "figures=false",
        "--set",
        "bootstrap=20",
    ]
    assert main(argv) == 0
    assert (out / "aspect_ratio.csv").exists() and (out / "summary.json").exists()
    assert main(["fuse", "--droplets", drops[0], "--out", str(out), "--force"]) == 2
    assert "--droplets: give 2 GSD files or none, got 1" in capsys.readouterr().err


def test_sweep_phase_diagram_and_calibrate_commands(tmp_path, droplet_file):  # noqa: F811
    sweep = write_sweep(tmp_path, droplet_file, seeds=1)
    store = tmp_path / "store"
    assert main(["sweep", str(sweep), "--out", str(store), "--scheduler", "serial", "--quiet"]) == 0
    assert (
        main(
            [
                "phase-diagram",
                str(store),
                "--x",
                "model.active_force",
                "--y",
                "model.adhesion",
                "--color",
                "D,phi",
            ]
        )
        == 0
    )
    assert list(store.glob("*.png"))
    calib = tmp_path / "calib"
    code = main(
        [
            "calibrate",
            "--tissue",
            "ectoderm",
            "--sweep",
            str(store),
            "--out",
            str(calib),
            "--no-refine",
            "--scheduler",
            "serial",
            "--quiet",
        ]
    )
    assert code == 0 and (calib / "calibration.json").exists()


def test_sweep_command_bad_file(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[axes]\nmodel.nonsense = [1, 2]\n")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o"), "--scheduler", "serial"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("activetissue: error:")


HELP_UNITS = {
    # each command's --help names the units of what it takes and writes
    "compress": ("length R", "τ", "dyn/cm", "µm"),
    "fuse": ("length R", "τ", "min"),
    "sweep": ("length R", "τ"),
    "calibrate": ("µm", "min", "τ"),
    "sensitivity": ("τ",),
    "analyze": ("τ", "length R", "min", "um"),
}


@pytest.mark.parametrize("command", sorted(HELP_UNITS))
def test_help_states_units(command, capsys):
    assert main([command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())  # argparse wraps lines
    missing = [unit for unit in HELP_UNITS[command] if unit not in text]
    assert missing == [], f"{command} --help does not state {missing}"


def test_sensitivity_at_takes_model_prefixed_keys_and_a_reading(tmp_path, capsys):
    # Prefixed keys are model keys; a non-numeric value is allowed for the reading only.
    out = str(tmp_path / "s")
    argv = ["sensitivity", "--out", out, "--scheduler", "serial", "--quiet", "--at"]
    assert main([*argv, "model.adhesion=0.04,model.active_force=x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "active_force" in err[0] and "numeric" in err[0]
    assert main([*argv, "model.nonsense=1"]) == 2
    assert "nonsense" in capsys.readouterr().err


def test_analyze_compression_takes_every_option_as_a_set_key(tmp_path, capsys):
    from tests.assays.test_compression import _synthetic_curve

    csv = tmp_path / "curve.csv"
    _synthetic_curve(csv)
    out = tmp_path / "a"
    argv = ["analyze-compression", str(csv), "--out", str(out), "--force-unit", "uN"]
    sets = ["--set", "bootstrap=0", "--set", "fit_delay=2", "--set", "plate_speed=2"]
    assert main([*argv, *sets, "--R1", "150um"]) == 0
    options = json.loads((out / "summary.json").read_text())["options"]
    assert (options["bootstrap"], options["fit_delay"], options["plate_speed"]) == (0, 2.0, 2.0)
    assert (options["force_unit"], options["R1"], options["poisson_ratio"]) == ("uN", "150um", 0.5)
    capsys.readouterr()
    assert main([*argv, "--set", "force_unit=N", "--out", str(tmp_path / "b")]) == 2
    assert "--set force_unit: also given as --force-unit" in capsys.readouterr().err
    assert main([*argv, "--set", "bootstrapp=0", "--out", str(tmp_path / "c")]) == 2
    assert "--set bootstrapp: unknown key" in capsys.readouterr().err


def test_sensitivity_takes_its_design_from_flags_and_set(tmp_path, monkeypatch, capsys):
    import activetissue.sweep.report as report_module
    import activetissue.sweep.sensitivity as sensitivity_module

    calls = []

    def fake(at=None, options=None, **kwargs):
        calls.append((options, kwargs))
        return {}

    monkeypatch.setattr(sensitivity_module, "sensitivity", fake)
    monkeypatch.setattr(report_module, "format_sensitivity", lambda result: "table")
    argv = ["sensitivity", "--seeds", "2", "--set", 'parameters=["active_force"]', "--quiet"]
    assert main(argv) == 0
    options, kwargs = calls[-1]
    assert (options.seeds, options.step, options.parameters) == (2, 0.1, ("active_force",))
    assert kwargs["run"] is None and kwargs["progress"] is False
    assert main(["sensitivity", "--step", "0.2", "--set", "step=0.3"]) == 2
    assert "--set step: also given as --step" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["droplet", "run", "compress", "fuse", "tension"])
def test_every_assay_command_is_made_from_its_description(command, capsys):
    import argparse

    from activetissue.assays.registry import assays
    from activetissue.cli import build_parser

    described = {assay.command: assay for assay in assays()}
    assert command in described, f"{command}: no assay describes it"
    assay = described[command]
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    parser = sub.choices[command]
    # the command runs the descriptor (one path for every assay), and says what it says
    assert parser.get_default("func").args == (assay,)
    assert main([command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert " ".join(assay.description.split()) in text
    flags = {s for action in parser._actions for s in action.option_strings}
    assert {"--out", "--seed", "--set", "--force", "--quiet"} <= flags
    assert {flag.flag for flag in assay.flags} <= flags
    assert ("--resume" in flags) == assay.resume
