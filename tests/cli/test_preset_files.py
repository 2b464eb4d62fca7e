"""A preset file goes wherever a preset's name does: every command runs at its point, takes
its units and records it."""

from __future__ import annotations

import json
import tomllib

import pytest

from activetissue.cli import main
from tests.test_presets import PRESET_FILE as PRESET  # τ 5 ± 1 s, R 9 ± 0.5 µm, γ 0.02 K


@pytest.fixture
def here(tmp_path, monkeypatch):
    import numba

    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.toml").write_text(PRESET)
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    yield tmp_path
    numba.set_num_threads(old)


def run(*argv: str) -> None:
    assert main([*argv, "--quiet"]) == 0, argv


def summary(path) -> dict:
    return json.loads(path.read_text())


def test_a_preset_file_round_trips_through_every_command(here):
    mine = {"active_force": 0.8, "persistence_time": 0.06, "xi_normalization": "chi"}  # PRESET

    def at_mine(parameters: dict) -> None:
        assert {k: parameters[k] for k in mine} == mine

    # droplet: a ball settled at the preset's point
    run("droplet", "--cells", "60", "--preset", "p.toml", "--max-rounding-time", "5",
        "--out", "prep")  # fmt: skip
    from activetissue.io.trajectory import read_frame

    at_mine(read_frame(here / "prep" / "droplet.gsd")[2]["rounding"])
    # run: the configuration names the file beside it
    (here / "cfg").mkdir()
    (here / "cfg" / "p.toml").write_text(PRESET)
    (here / "cfg" / "run.toml").write_text(
        'initial = "../prep/droplet.gsd"\nsteps = 200\ncheckpoint_every = 0\n'
        '[model]\npreset = "p.toml"\n'
    )
    run("run", "cfg/run.toml", "--out", "run1")
    record = summary(here / "run1" / "run.json")
    at_mine(record["parameters"]["model"])
    assert record["preset"] == "cfg/p.toml"  # the file beside the configuration
    # compress, fuse, tension: --set model.preset=FILE; each records it and its units
    units = {"length_um": 9.0, "time_s": 5.0, "force_dyn": 3.0e-4}
    run("compress", "--droplet", "prep/droplet.gsd", "--out", "tst", "--set",
        "model.preset=p.toml", "--set", "hold_time=10", "--set", "bootstrap=0")  # fmt: skip
    run("fuse", "--out", "fus", "--set", "model.preset=p.toml", "--set", "cells=40",
        "--set", "duration=4", "--set", "measure_every=1", "--set", "bootstrap=0",
        "--set", "figures=false")  # fmt: skip
    run("tension", "--cells", "200", "--out", "slab", "--set", "model.preset=p.toml",
        "--set", "equilibrate=2", "--set", "duration=20")  # fmt: skip
    for folder in ("tst", "fus", "slab"):
        s = summary(here / folder / "summary.json")
        assert s["preset"] == "p.toml", folder
        at_mine(s["parameters"])
        assert {k: s["units"][k] for k in units} == units, folder
        assert s["units"]["time_error_s"] == 1.0, folder
    # the slab's γ in dyn/cm carries the units' errors: K·R/R, so √((0.5/9)² + (0.6/3)²)
    gamma = summary(here / "slab" / "summary.json")["surface_tension"]["physical"]
    assert gamma["units_relative_error"] == pytest.approx(((0.5 / 9) ** 2 + 0.2**2) ** 0.5)
    fus = summary(here / "fus" / "summary.json")
    assert fus["rescaled_decay_time"]["tension_source"] == "preset p.toml: a slab"
    # demo: --preset FILE, its units in the physical column
    run("demo", "--preset", "p.toml", "--cells", "60", "--time", "30", "--out", "demo")
    demo = summary(here / "demo" / "demo.json")
    assert demo["preset"]["name"] == "p.toml" and demo["preset"]["sha256"]
    at_mine(demo["record"]["parameters"]["model"])
    d = next(r for r in demo["comparison"] if r["quantity"] == "t_c")
    if d["natural"].get("value") is not None:
        assert d["physical"]["value"] == pytest.approx(d["natural"]["value"] * 5.0 / 60)
    # sweep: [model] preset = FILE beside the sweep file
    (here / "cfg" / "s.toml").write_text(
        'name = "s"\nseeds = 1\n[run]\ncells = 60\nduration = 3.0\ntransient = 1.0\n'
        'output_interval = 0.5\n[model]\npreset = "p.toml"\n[axes]\n'
        "model.persistence_time = [0.06, 0.08]\n[droplet]\nseed = 1\nmax_rounding_time = 2.0\n"
        '[observables]\nestimator = "paper"\n'
    )
    run("sweep", "cfg/s.toml", "--out", "sw", "--scheduler", "serial")
    from activetissue.sweep.store import read_store

    rows = read_store(here / "sw")
    assert set(rows["model.active_force"]) == {0.8} and set(rows["model.xi_normalization"]) == {
        "chi"
    }
    # sensitivity: --preset FILE is the point and the reading it differentiates at
    run("sensitivity", "--preset", "p.toml", "--cells", "80", "--duration", "26",
        "--seeds", "1", "--out", "sens", "--scheduler", "serial")  # fmt: skip
    sens = summary(here / "sens" / "sensitivity.json")
    assert sens["at"]["active_force"] == 0.8 and sens["model_reading"]["xi_normalization"] == "chi"
    # predict: the file is its first argument
    run("predict", "p.toml", "--out", "pred", "--set", "tension=preset",
        "--set", "compression_cells=60", "--set", "hold_time=10", "--set", "seeds=1",
        "--set", "fusion_cells=40", "--set", "fusion_duration=20",
        "--set", "bootstrap=0")  # fmt: skip
    pred = summary(here / "pred" / "prediction.json")
    assert pred["preset"]["name"] == "p.toml" and pred["parameters_preset"] == "p.toml"
    assert pred["units"]["time_s"] == 5.0
    assert pred["predictions"]["fusion_time"]["tension"].startswith("the preset's recorded γ")


def test_calibrate_writes_the_preset_that_predict_takes(here, capsys):
    # the shipped grid stands in for a sweep when there is one; a tiny grid file otherwise
    from activetissue.sweep.calibration_grid import build_calibration_grid
    from activetissue.sweep.execute import run_sweep

    (here / "g.toml").write_text(
        'name = "g"\nseed = 7\nseeds = 2\n[run]\ncells = 80\nduration = 4.0\ntransient = 1.0\n'
        "output_interval = 0.1\n[model]\nadhesion = 0.04\n[axes]\n"
        "model.active_force = [0.2, 0.4]\nmodel.persistence_time = [0.05, 0.1]\n"
        '[droplet]\nseed = 0\n[observables]\nestimator = "paper"\n'
    )
    run_sweep(here / "g.toml", here / "store", scheduler="serial", progress=False)
    build_calibration_grid(here / "store", here / "grid.parquet")
    assert main(["calibrate", "--tissue", "ectoderm", "--grid", "grid.parquet", "--out", "cal",
                 "--set", "constraints={D_min=-1.0}"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "preset: wrote cal/preset.toml" in out
    (table,) = tomllib.loads((here / "cal" / "preset.toml").read_text()).values()
    assert table["calibration"]["grid"]["grid"] == "grid.parquet"
    # a second calibration into the folder is refused without --force (preset.toml is a result)
    assert main(["calibrate", "--tissue", "ectoderm", "--grid", "grid.parquet", "--out",
                 "cal"]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert "holds" in err and "preset.toml" in err and "--force" in err
    run("predict", "cal/preset.toml", "--out", "pred", "--set", "tension_cells=200",
        "--set", "tension_equilibrate=2", "--set", "tension_duration=20",
        "--set", "compression_cells=60", "--set", "hold_time=10", "--set", "seeds=1",
        "--set", "fusion_cells=40", "--set", "fusion_duration=20",
        "--set", "bootstrap=0")  # fmt: skip
    pred = summary(here / "pred" / "prediction.json")
    assert pred["parameters"]["active_force"] == table["model"]["active_force"]
    assert pred["units"]["time_s"] == table["units"]["time_unit_s"]["value"]
    assert pred["units"]["time_error_s"] == table["units"]["time_unit_s"]["error"]


def test_predict_refuses_bad_input_in_one_line_and_writes_nothing(here, capsys):
    for argv, message in (
        (["predict", "nowhere.toml", "--out", "x"], "no such preset file"),
        (["predict", "ectoderm", "--out", "x", "--set", "model.preset=p.toml"],
         "the preset is predict's first argument"),
        (["predict", "ectoderm", "--out", "x", "--set", "hold_tme=1"], "--set hold_tme"),
        (["predict", "ectoderm", "--out", "x", "--full", "--set", "size=quick"], "give it once"),
        (["predict", "ectoderm", "--out", "x", "--experiment", "e.csv"], "no such file"),
    ):  # fmt: skip
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], (argv, err)
        assert not (here / "x").exists()
