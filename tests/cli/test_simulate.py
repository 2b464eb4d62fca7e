"""Command line: one-line errors for user mistakes, and a working run."""

import json
import os
import subprocess
import sys

import pytest

from activetissue.cli import main

CONFIG = """
initial = "{initial}"
steps = 100
output_every = 50
seed = 2
[model]
adhesion = 0.04
active_force = 0.88
persistence_time = 0.07
"""


@pytest.fixture
def config_file(tmp_path, small_droplet_file):
    path = tmp_path / "run.toml"
    path.write_text(CONFIG.format(initial=small_droplet_file))
    return path


def one_line_error(capsys, argv, code=2):
    assert main(argv) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_run_and_override(tmp_path, config_file, capsys):
    out = tmp_path / "out"
    assert (
        main(
            [
                "run",
                str(config_file),
                "--out",
                str(out),
                "--quiet",
                "--set",
                "model.active_force=0.5",
                "--seed",
                "9",
            ]
        )
        == 0
    )
    rec = json.loads((out / "run.json").read_text())
    assert rec["parameters"]["model"]["active_force"] == 0.5 and rec["seed"] == 9


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--set", "model.bogus=1"], "model.bogus"),
        (["--set", "model.active_force=-1"], "model.active_force"),
        (["--set", "model.active_force='big'"], "model.active_force"),
        (["--set", "steps=1.5"], "steps"),
        (["--set", "dt=0"], "dt"),
        (["--set", "model.persistence_time=0.001"], "persistence_time"),
        (["--set", "nonsense"], "key=value"),
        (["--set", "model.active_scope='everyone'"], "active_scope"),
    ],
)
def test_bad_values_give_one_line(tmp_path, config_file, capsys, extra, needle):
    line = one_line_error(capsys, ["run", str(config_file), "--out", str(tmp_path / "o"), *extra])
    assert needle in line and line.startswith("activetissue: error:")


def test_missing_and_malformed_files(tmp_path, capsys):
    line = one_line_error(capsys, ["run", str(tmp_path / "none.toml"), "--out", str(tmp_path)])
    assert "none.toml" in line
    bad = tmp_path / "bad.toml"
    bad.write_text("steps = = 3\n")
    assert "malformed TOML" in one_line_error(capsys, ["run", str(bad), "--out", str(tmp_path)])
    nogsd = tmp_path / "nogsd.toml"
    nogsd.write_text(CONFIG.format(initial=tmp_path / "missing.gsd"))
    assert "missing.gsd" in one_line_error(capsys, ["run", str(nogsd), "--out", str(tmp_path)])
    junk = tmp_path / "junk.gsd"
    junk.write_bytes(b"not a gsd file")
    cfg = tmp_path / "junk.toml"
    cfg.write_text(CONFIG.format(initial=junk))
    assert "junk.gsd" in one_line_error(capsys, ["run", str(cfg), "--out", str(tmp_path)])


def test_bad_droplet_arguments(tmp_path, capsys):
    assert "cells" in one_line_error(capsys, ["droplet", "--cells", "1", "--out", str(tmp_path)])
    line = one_line_error(
        capsys, ["droplet", "--cells", "5", "--radius-width", "1.5", "--out", str(tmp_path)]
    )
    assert "radius_width" in line
    assert "invalid int" in one_line_error(capsys, ["droplet", "--cells", "many", "--out", "x"])


def test_resume_without_checkpoint(tmp_path, config_file, capsys):
    line = one_line_error(
        capsys, ["run", str(config_file), "--out", str(tmp_path / "n"), "--resume"]
    )
    assert "checkpoint" in line


def test_console_script_exits_nonzero_without_traceback(tmp_path):
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    proc = subprocess.run(
        [sys.executable, "-m", "activetissue.cli", "run", str(tmp_path / "x.toml"), "--out", "o"],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_analyze_tracks_and_bad_table(tmp_path, capsys):
    import numpy as np
    import pandas as pd

    rng = np.random.default_rng(0)
    steps = rng.normal(scale=0.5, size=(20, 40, 3))
    pos = np.cumsum(steps, axis=1)
    rows = [
        {"particle": p, "frame": f, "x": pos[p, f, 0], "y": pos[p, f, 1], "z": pos[p, f, 2]}
        for p in range(20)
        for f in range(40)
    ]
    csv = tmp_path / "tracks.csv"
    pd.DataFrame(rows).to_csv(csv, index=False)
    out = tmp_path / "an"
    argv = [
        "analyze",
        str(csv),
        "--out",
        str(out),
        "--frame-interval",
        "2min",
        "--length-unit",
        "um",
        "--radius",
        "8um",
        "--skip",
        "0",
        "--quiet",
    ]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    # 80 min of 8 µm cells moving 0.9 µm a frame: within a radius, D is "not resolved" with
    # a bound from the diffusive window's end; the paper's window gives a number beside it.
    d = summary["D"]
    assert d["unit"] == "um^2/min" and (d["value"] or d["upper_bound"]) > 0
    assert summary["D_paper"]["value"] > 0 and summary["window"]["estimator"] == "diffusive"
    bad = tmp_path / "bad.csv"
    pd.DataFrame(rows).drop(columns="frame").to_csv(bad, index=False)
    line = one_line_error(
        capsys,
        [
            "analyze",
            str(bad),
            "--out",
            str(tmp_path / "b"),
            "--frame-interval",
            "2min",
            "--length-unit",
            "um",
        ],
    )
    assert "frame" in line


def test_droplet_from_a_ball(tmp_path, capsys):
    out = tmp_path / "ball"
    argv = ["droplet", "--cells", "150", "--shape", "ball", "--max-rounding-time", "5"]
    assert main([*argv, "--seed", "2", "--out", str(out), "--quiet"]) == 0
    from activetissue.assays.droplet.measure import roundness
    from activetissue.io.trajectory import read_frame

    pos, _, log = read_frame(out / "droplet.gsd", 0)
    assert len(pos) == 150 and log["initial_shape"] == "ball"
    assert roundness(pos)["round"]
    assert "invalid choice" in one_line_error(capsys, ["droplet", "--shape", "disc", "--out", "x"])


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["demo", "--cells", "40", "--time", "-10"], "time: -10"),
        (["demo", "--cells", "40", "--time", "15"], "time: 15"),  # shorter than the transient
        (["demo", "--cells", "1"], "cells"),
        (["demo", "--cells", "40", "--seed", "-1"], "seed"),
        (["droplet", "--cells", "40", "--max-rounding-time", "-5"], "max_rounding_time"),
    ],
)
def test_options_are_checked_before_any_work(tmp_path, capsys, monkeypatch, argv, needle):
    import activetissue.assays.droplet.setup as droplet

    def no_work(*args, **kwargs):
        raise AssertionError("a droplet was prepared before the options were checked")

    monkeypatch.setattr(droplet, "minimize_fire", no_work)
    out = tmp_path / "out"
    line = one_line_error(capsys, [*argv, "--out", str(out)])
    assert needle in line
    assert not out.exists()


def test_the_file_is_what_flags_and_set_change(tmp_path, config_file, capsys):
    out = tmp_path / "o"
    argv = ["run", str(config_file), "--out", str(out), "--quiet"]
    # the file's seed and model keys, changed once each: no key given twice
    assert main([*argv, "--set", "seed=4", "--set", "model.adhesion=0.05"]) == 0
    rec = json.loads((out / "run.json").read_text())
    model = rec["parameters"]["model"]
    assert rec["seed"] == 4 and (model["adhesion"], model["active_force"]) == (0.05, 0.88)
    for extra, needle in (
        (["--seed", "3", "--set", "seed=4"], "--set seed: also given as --seed"),
        (["--set", "dt=0.1", "--set", "dt=0.2"], "--set dt: given twice"),
        (["--set", "bogus=1"], "--set bogus: unknown key (model.KEY or one of initial"),
    ):
        line = one_line_error(capsys, [*argv, "--force", *extra])
        assert needle in line, line


def test_the_droplet_takes_model_keys_for_a_ball_only(tmp_path, capsys):
    from activetissue.io.trajectory import read_frame

    out = tmp_path / "d"
    argv = ["droplet", "--cells", "60", "--max-rounding-time", "2", "--quiet"]
    assert main([*argv, "--out", str(out), "--set", "model.adhesion=0.05", "--seed", "4"]) == 0
    log = read_frame(out / "droplet.gsd")[2]
    assert log["rounding"]["adhesion"] == 0.05 and log["seed"] == 4
    line = one_line_error(
        capsys, [*argv, "--out", str(tmp_path / "c"), "--shape", "cube", "--preset", "paper"]
    )
    assert "a cube is rounded under the paper's rounding parameters" in line
    twice = ["--preset", "paper", "--set", "model.preset=x"]
    line = one_line_error(capsys, [*argv, "--out", str(tmp_path / "p"), *twice])
    assert "--set model.preset: also given as --preset" in line
    assert not (tmp_path / "c").exists() and not (tmp_path / "p").exists()
