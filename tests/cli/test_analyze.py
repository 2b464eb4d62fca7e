"""``activetissue analyze`` on track tables: units are read, given, or refused; verdicts."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from activetissue.cli import main


@pytest.fixture
def trackpy_csv(tmp_path):
    """Random walkers as trackpy writes them: no units anywhere in the file."""
    rng = np.random.default_rng(0)
    pos = np.cumsum(rng.normal(scale=0.5, size=(20, 40, 3)), axis=1)
    df = pd.DataFrame(
        {
            "particle": np.repeat(np.arange(20), 40),
            "frame": np.tile(np.arange(40), 20),
            "x": pos[..., 0].ravel(),
            "y": pos[..., 1].ravel(),
            "z": pos[..., 2].ravel(),
        }
    )
    path = tmp_path / "tracks.csv"
    df.to_csv(path, index=False)
    return path


def trackmate_csv(path):
    """A TrackMate spot table with its units rows (µm and s): the file carries its units."""
    rng = np.random.default_rng(4)
    lines = [
        "LABEL,ID,TRACK_ID,QUALITY,POSITION_X,POSITION_Y,POSITION_Z,POSITION_T,FRAME,RADIUS",
        "Label,Spot ID,Track ID,Quality,X,Y,Z,T,Frame,Radius",
        "Label,Spot ID,Track ID,Quality,X,Y,Z,T,Frame,R",
        ",,,(quality),(micron),(micron),(micron),(sec),,",
    ]
    spot = 0
    for track in range(12):
        xyz = 10.0 * track + np.cumsum(rng.normal(size=(30, 3)), axis=0)
        for frame in range(30):
            x, y, z = xyz[frame]
            lines.append(f"ID{spot},{spot},{track},1.0,{x},{y},{z},{120.0 * frame},{frame},4.0")
            spot += 1
    path.write_text("\n".join(lines) + "\n")
    return path


def one_line(capsys, argv):
    code = main(argv)
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    return code, err


def test_table_without_units_is_refused(tmp_path, trackpy_csv, capsys):
    out = tmp_path / "an"
    code, err = one_line(capsys, ["analyze", str(trackpy_csv), "--out", str(out)])
    assert code == 2
    assert len(err) == 1, err
    assert err[0].startswith("activetissue: error: ")
    assert "--frame-interval" in err[0] and "--length-unit" in err[0]
    assert "--assume-pixels" in err[0]
    assert not out.exists()  # nothing written
    # Only the missing unit is asked for.
    code, err = one_line(
        capsys, ["analyze", str(trackpy_csv), "--out", str(out), "--length-unit", "um"]
    )
    assert code == 2 and len(err) == 1
    assert "--frame-interval" in err[0] and "--length-unit" not in err[0]


def test_console_script_refuses_without_traceback(tmp_path, trackpy_csv):
    proc = subprocess.run(
        [sys.executable, "-m", "activetissue.cli", "analyze", str(trackpy_csv)],
        capture_output=True,
        text=True,
        check=False,
        cwd=tmp_path,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "--frame-interval" in proc.stderr and "--length-unit" in proc.stderr


def test_assume_pixels_is_recorded(tmp_path, trackpy_csv, capsys):
    out = tmp_path / "an"
    argv = ["analyze", str(trackpy_csv), "--out", str(out), "--assume-pixels"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "units assumed" in text and "positions in px" in text and "time in frames" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["input"]["units_assumed"] == ["positions in px", "time in frames"]
    assert summary["D"]["unit"] == "px^2/frame"
    assert any("assume_pixels" in note for note in summary["notes"])


def test_given_units_are_not_assumed(tmp_path, trackpy_csv, capsys):
    out = tmp_path / "an"
    argv = ["analyze", str(trackpy_csv), "--out", str(out)]
    assert main([*argv, "--frame-interval", "2min", "--length-unit", "um", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert "units_assumed" not in summary["input"]
    assert summary["D"]["unit"] == "um^2/min"


def test_trackmate_file_carries_its_units(tmp_path, capsys):
    path = trackmate_csv(tmp_path / "spots.csv")
    out = tmp_path / "an"
    assert main(["analyze", str(path), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["input"]["time_unit"] == "s" and summary["input"]["length_unit"] == "um"
    assert "units_assumed" not in summary["input"]


def set_keys(text):
    """``{key: default}`` of the ``--set keys`` block of a command's help."""
    listed = {}
    for line in text.split("--set keys", 1)[1].splitlines()[1:]:
        word = line.strip().split(" ")[0]
        if line.startswith("  ") and not line.startswith("   ") and "=" in word:
            key, value = word.split("=", 1)
            listed[key] = value
    return listed


def check_set_keys_help(capsys, command, options):
    """``command --help`` lists every field of ``options`` with its default, and no model
    keys (the command runs no model); returns the help text."""
    from activetissue.cli._common import typed_default

    assert main([command, "--help"]) == 0
    text = capsys.readouterr().out
    listed = set_keys(text)
    assert list(listed) == list(options.field_names())
    for name, default, _, _ in options.help_rows():
        assert listed[name] == typed_default(default), name
    assert "model.KEY" not in text
    return text


def test_help_lists_every_option_with_its_default(capsys):
    from activetissue.pipelines.analysis_options import AnalysisOptions

    check_set_keys_help(capsys, "analyze", AnalysisOptions)


def test_set_reaches_the_analysis(tmp_path, trackpy_csv, capsys):
    out = tmp_path / "an"
    argv = ["analyze", str(trackpy_csv), "--out", str(out), "--quiet"]
    units = ["--frame-interval", "2min", "--length-unit", "um", "--keep-drift"]
    sets = ["--set", "n_bootstrap=0", "--set", "max_lag=20", "--set", "formats=png,svg"]
    assert main([*argv, *units, *sets]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["options"]["n_bootstrap"] == 0 and summary["D"]["error"] is None
    assert summary["input"]["max_lag_frames"] == 20
    assert summary["options"]["remove_drift"] is False  # --keep-drift
    assert (out / "msd.svg").is_file()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--set", "n_bootstrap=-1"], "n_bootstrap: -1 out of range"),
        (["--set", "bootstrap=5"], "--set bootstrap: unknown key (one of frame_interval, "),
        (["--set", "seed"], "--set 'seed': expected key=value"),
        (["--seed", "1", "--set", "seed=2"], "--set seed: also given by its own option"),
        (["--min-track-length", "ten"], "min_track_length: expected an integer, got 'ten'"),
    ],
)
def test_a_bad_setting_is_one_line(tmp_path, trackpy_csv, capsys, extra, message):
    out = tmp_path / "an"
    argv = ["analyze", str(trackpy_csv), "--out", str(out), "--assume-pixels", *extra]
    code, err = one_line(capsys, argv)
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith(f"activetissue: error: {message}"), err[0]
    assert not out.exists()


def test_a_bad_table_names_the_flag_that_repairs_it(trackpy_csv, tmp_path, capsys):
    from activetissue.errors import UserError
    from activetissue.io.tracks import read_tracks

    df = pd.read_csv(trackpy_csv)
    nan, dup = df.copy(), pd.concat([df, df.iloc[[3]]])
    nan.loc[5, "x"] = np.nan
    units = ["--frame-interval", "2min", "--length-unit", "um", "--quiet"]
    for table, flag, keyword in (
        (nan, "--drop-nan", "drop_nan=True"),
        (dup, "--duplicates first", "duplicates='first'"),
    ):
        path = tmp_path / "bad.csv"
        table.to_csv(path, index=False)
        assert main(["analyze", str(path), "--out", str(tmp_path / "a"), *units]) == 2
        err = capsys.readouterr().err.strip()
        assert f"give {flag}" in err and "=" not in err.split(";")[-1], err
        with pytest.raises(UserError, match=keyword):  # in Python, the argument
            read_tracks(path, frame_interval="2min")
        repair = flag.split()
        out = str(tmp_path / f"b{len(repair)}")
        assert main(["analyze", str(path), "--out", out, *units, *repair]) == 0


def test_force_leaves_no_file_of_the_earlier_analysis(tmp_path, trackpy_csv):
    """What this analysis does not write (events without a radius, a format not asked for)
    is not left beside what it does, to be read as its own."""
    out = tmp_path / "an"
    argv = ["analyze", str(trackpy_csv), "--out", str(out), "--quiet", "--frame-interval",
            "2min", "--length-unit", "um", "--set", "n_bootstrap=0"]  # fmt: skip
    assert main([*argv, "--set", "radius=1um", "--set", "formats=png,svg"]) == 0
    assert {"events.csv", "msd.svg", "alpha2.svg"} <= {p.name for p in out.iterdir()}
    assert main([*argv, "--force"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    listed = {"summary.json"}
    for name, entry in summary["outputs"].items():
        listed.update(entry if isinstance(entry, list) else [name])
    assert {p.name for p in out.iterdir()} == listed
    assert "events.csv" not in listed and "msd.png" in listed
