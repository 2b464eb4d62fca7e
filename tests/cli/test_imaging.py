"""`activetissue render` and `activetissue track` end to end, and their one-line errors."""

import json

import pandas as pd
import pytest
import tifffile

from activetissue.cli import main
from activetissue.io.movie import write_movie
from tests.pipelines.test_track import jiggled_trajectory

VOXEL = "0.86,0.86,4"


@pytest.fixture(scope="module")
def movie(tmp_path_factory, small_droplet):
    """A 6-frame rendered movie of the shared droplet, jiggled a little between frames."""
    d = tmp_path_factory.mktemp("cli_movie")
    gsd = jiggled_trajectory(d / "t.gsd", small_droplet, 6)
    path = d / "movie.tif"
    assert main(["render", str(gsd), "--out", str(path), "--seed", "1", "--quiet"]) == 0
    return path


def test_render_then_track(movie, tmp_path, capsys):
    assert movie.with_name("movie.truth.parquet").exists()
    out = tmp_path / "tracks"
    assert main(["track", str(movie), "--diameter", "8,8,12um", "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert "linked" in stdout and "activetissue analyze" in stdout
    record = json.loads((out / "track.json").read_text())
    assert record["linking"]["statistics"]["n_tracks"] > 100
    assert (out / "tracks.parquet").exists() and (out / "projection.png").exists()
    # the tracks go straight into analyze
    code = main(
        [
            "analyze",
            str(out / "tracks.parquet"),
            "--frame-interval",
            "2min",
            "--length-unit",
            "um",
            "--skip",
            "0",
            "--min-track-length",
            "3",
            "--out",
            str(tmp_path / "analysis"),
            "--quiet",
        ]
    )
    assert code == 0 and (tmp_path / "analysis" / "summary.json").exists()


def test_track_options_from_the_command_line(movie, tmp_path):
    out = tmp_path / "t"
    argv = [
        "track",
        str(movie),
        "--out",
        str(out),
        "--diameter",
        "8,8,12",
        "--voxel-size",
        VOXEL,
        "--frame-interval",
        "120s",
        "--search-range",
        "5um",
        "--memory",
        "1",
        "--minmass",
        "200",
        "--format",
        "png,svg",
        "--quiet",
    ]
    assert main(argv) == 0
    record = json.loads((out / "track.json").read_text())
    assert record["linking"]["search_range"]["value"] == 5.0
    assert record["linking"]["memory"]["value"] == 1
    assert record["detection"]["minmass"] == pytest.approx(
        {
            "value": 200.0,
            "method": "given",
            "n_candidates": record["detection"]["minmass"]["n_candidates"],
            "separability": None,
        }
    )
    assert (out / "projection.svg").exists()


def test_set_keys_are_the_flags_options(movie, tmp_path):
    """--set KEY=VALUE builds the same options as the flags: the same record and tracks."""
    common = ["track", str(movie), "--quiet", "--format", "png"]
    by_set = [
        *("--set diameter=8,8,12um --set memory=1 --set search_range=5um").split(),
        *("--set minmass=200 --set aggregate=false --set frame_interval=120s").split(),
    ]
    by_flag = [
        *("--diameter 8,8,12um --memory 1 --search-range 5um --minmass 200").split(),
        *("--no-aggregate-filter --frame-interval 120s").split(),
    ]
    assert main([*common, "--out", str(tmp_path / "set"), *by_set]) == 0
    assert main([*common, "--out", str(tmp_path / "flag"), *by_flag]) == 0
    a, b = (json.loads((tmp_path / d / "track.json").read_text()) for d in ("set", "flag"))
    assert a == b
    assert a["options"]["memory"] == 1 and a["options"]["aggregate"] is False
    assert a["options"]["frame_interval"] == pytest.approx(2.0)
    assert a["linking"]["search_range"]["value"] == 5.0
    assert a["detection"]["aggregate_filter"] is False
    pd.testing.assert_frame_equal(
        pd.read_parquet(tmp_path / "set" / "tracks.parquet"),
        pd.read_parquet(tmp_path / "flag" / "tracks.parquet"),
    )


def test_track_help_lists_every_set_key_with_its_default(capsys):
    from activetissue.pipelines.tracking_options import TrackingOptions

    assert main(["track", "--help"]) == 0
    text = capsys.readouterr().out
    block = text.split("--set keys", 1)[1]
    assert "given both by its flag and with --set is an error" in " ".join(block.split())
    listed = {}
    for line in block.splitlines():
        words = line.split()
        if line.startswith("  ") and not line.startswith("   ") and "=" in words[0]:
            key, default = words[0].split("=", 1)
            listed[key] = (default, words[1])
    assert set(listed) == set(TrackingOptions.field_names())
    assert listed["diameter"] == ("(required)", "µm")
    assert listed["memory"] == ("2", "frames")
    assert listed["refine"][0] == "auto" and listed["aggregate"][0] == "true"
    assert listed["search_range"] == ("(unset)", "µm")
    assert listed["frame_interval"] == ("(unset)", "min")


def _bad_inputs(tmp, movie):
    """(name, argv tail, what the message must name) for each kind of bad input."""
    with tifffile.TiffFile(movie) as tif:
        data = tif.asarray()
    tifffile.imwrite(tmp / "one_stack.tif", data[0], imagej=True, metadata={"axes": "ZYX"})
    tifffile.imwrite(tmp / "flat.tif", data[:, 0], imagej=True, metadata={"axes": "TYX"})
    tifffile.imwrite(tmp / "plain.tif", data, photometric="minisblack")
    empty = data.copy()
    empty[2] = 0
    write_movie(tmp / "empty.tif", empty, voxel_size=(0.86, 0.86, 4), frame_interval=2)
    constant = data.copy()
    constant[1] = 117
    write_movie(tmp / "constant.tif", constant, voxel_size=(0.86, 0.86, 4), frame_interval=2)
    d = ["--diameter", "8,8,12um"]
    return [
        ("3D file", [str(tmp / "one_stack.tif"), *d], "single 3D stack"),
        ("2D file", [str(tmp / "flat.tif"), *d], "2D movie"),
        ("no voxel size", [str(tmp / "plain.tif"), "--axes", "TZYX", *d], "voxel_size"),
        ("empty frame", [str(tmp / "empty.tif"), *d], "frame 2: empty"),
        ("constant frame", [str(tmp / "constant.tif"), *d], "frame 1: constant"),
        ("small diameter", [str(movie), "--diameter", "8um"], "diameter"),
        ("bad voxel size", [str(movie), "--voxel-size", "1,2", *d], "voxel_size"),
        ("no diameter", [str(movie)], "diameter: required"),
        ("set and flag", [str(movie), *d, "--memory", "1", "--set", "memory=2"], "--memory"),
        ("set diameter too", [str(movie), *d, "--set", "diameter=9um"], "--set diameter"),
        ("unknown key", [str(movie), *d, "--set", "memroy=1"], "--set memroy: unknown key"),
        ("bad set value", [str(movie), *d, "--set", "memory=-1"], "memory: -1"),
        ("set without =", [str(movie), *d, "--set", "memory"], "expected key=value"),
    ]


@pytest.mark.parametrize("quiet", [True, False])
def test_bad_input_one_line_exit_2_no_output(movie, tmp_path, capsys, quiet):
    for name, tail, needle in _bad_inputs(tmp_path, movie):
        out = tmp_path / f"out_{name.replace(' ', '_')}"
        argv = ["track", *tail, "--out", str(out)] + (["--quiet"] if quiet else [])
        code = main(argv)
        captured = capsys.readouterr()
        # progress bars redraw with carriage returns; what stays on screen is the last part
        lines = [ln.split("\r")[-1] for ln in captured.err.splitlines()]
        lines = [ln for ln in lines if ln.strip()]
        assert code == 2, name
        assert len(lines) == 1, (name, captured.err)
        assert lines[0].startswith("activetissue: error: ") and needle in lines[0], name
        assert "Traceback" not in captured.err
        assert not (out / "track.json").exists() and not (out / "tracks.parquet").exists(), name
        if out.exists():
            assert list(out.iterdir()) == [], name


def test_render_errors(movie, tmp_path, capsys):
    gsd = movie.with_name("t.gsd")
    code = main(["render", str(gsd), "--out", str(tmp_path / "m.tif"), "--snr", "0"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "snr" in err
    assert not (tmp_path / "m.tif").exists()
    code = main(["render", str(tmp_path / "none.gsd"), "--out", str(tmp_path / "m.tif")])
    assert code == 2 and "no such" in capsys.readouterr().err


def test_help_states_units(capsys):
    for cmd in ("track", "render"):
        assert main([cmd, "--help"]) == 0
        text = capsys.readouterr().out
        assert "µm" in text and "min" in text
