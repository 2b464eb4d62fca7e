"""What a command leaves: no results written over without --force (or --resume), files that
collaborators may read, and a run stopped by Ctrl-C or SIGTERM that says what was kept."""

import argparse
import json
import os
import signal
import stat

import pytest

from activetissue.cli import build_parser, main
from activetissue.cli._common import ProgressBar

CONFIG = """
initial = "{initial}"
steps = {steps}
output_every = 50
checkpoint_every = {checkpoint_every}
seed = 2
"""

# Each command that writes a folder, with the fewest arguments it parses; DIR is the folder.
COMMANDS = {
    "demo": ["demo", "--out", "DIR"],
    "droplet": ["droplet", "--out", "DIR"],
    "run": ["run", "run.toml", "--out", "DIR"],
    "compress": ["compress", "--droplet", "d.gsd", "--out", "DIR"],
    "analyze-compression": ["analyze-compression", "f.csv", "--out", "DIR"],
    "fuse": ["fuse", "--out", "DIR"],
    "analyze-fusion": [
        "analyze-fusion", "m.tif", "--out", "DIR", "--pixel-size", "1um", "--frame-interval", "2min"
    ],
    "tension": ["tension", "--out", "DIR"],
    "analyze": ["analyze", "t.gsd", "--out", "DIR"],
    "sweep": ["sweep", "s.toml", "--out", "DIR"],
    "calibrate": ["calibrate", "--tissue", "ectoderm", "--sweep", "s", "--out", "DIR"],
    "predict": ["predict", "ectoderm", "--out", "DIR"],
    "sensitivity": ["sensitivity", "--out", "DIR"],
    "track": ["track", "m.tif", "--out", "DIR"],
    "render": ["render", "t.gsd", "--out", "DIR/movie.tif"],
}  # fmt: skip
DERIVED = {"phase-diagram"}
"""Commands that only redraw figures from a sweep's store, which they never change."""


def subcommands() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def argv_in(folder, command):
    return [a.replace("DIR", str(folder)) for a in COMMANDS[command]]


def test_every_command_that_writes_declares_its_outputs():
    for name, parser in subcommands().items():
        flags = {s for a in parser._actions for s in a.option_strings}
        if "--out" not in flags or name in DERIVED:
            continue
        assert parser.get_default("outputs") is not None, name
        assert name in COMMANDS or name == "reproduce", name
        assert "--force" in flags or "--resume" in flags, name


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_results_are_not_written_over(tmp_path, capsys, command):
    folder = tmp_path / "out"
    argv = argv_in(folder, command)
    args = build_parser().parse_args(argv)
    where = args.outputs(args)
    where.folder.mkdir(parents=True)
    marker = where.folder / where.names[0]
    if command == "sweep":  # a sweep's results are the rows in rows/
        marker.mkdir()
        marker = marker / "k.parquet"
    marker.write_text("an earlier run's\n")
    before = sorted(p.name for p in where.folder.iterdir())
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert str(folder) in err[0] and where.names[0] in err[0]
    assert ("--force" in err[0]) == hasattr(args, "force")
    assert ("--resume" in err[0]) == hasattr(args, "resume")
    assert sorted(p.name for p in where.folder.iterdir()) == before
    assert marker.read_text() == "an earlier run's\n"


def test_sweep_and_run_name_the_flags_they_have(tmp_path, capsys):
    (tmp_path / "out" / "rows").mkdir(parents=True)
    (tmp_path / "out" / "rows" / "k.parquet").write_bytes(b"")
    assert main(argv_in(tmp_path / "out", "sweep")) == 2
    err = capsys.readouterr().err
    assert "--resume" in err and "--force" not in err
    (tmp_path / "out" / "run.json").write_text("{}")
    assert main(argv_in(tmp_path / "out", "run")) == 2
    err = capsys.readouterr().err
    assert "--resume to continue it or --force to write over it" in err
    assert main([*argv_in(tmp_path / "out", "run"), "--resume", "--force"]) == 2
    assert "give one" in capsys.readouterr().err


@pytest.fixture
def config(tmp_path, small_droplet_file):
    def write(steps=100, checkpoint_every=1000):
        path = tmp_path / "run.toml"
        path.write_text(
            CONFIG.format(
                initial=small_droplet_file, steps=steps, checkpoint_every=checkpoint_every
            )
        )
        return path

    return write


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def _mode(path):
    return stat.S_IMODE(path.stat().st_mode)


def test_a_finished_run_is_kept_and_its_files_are_readable(tmp_path, config, capsys, umask_022):
    out = tmp_path / "run1"
    argv = ["run", str(config(steps=600)), "--out", str(out), "--quiet"]
    assert main(argv) == 0
    record = (out / "run.json").read_bytes()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"--out {out}: holds a finished run (run.json" in err
    assert "--force to write over it" in err and "--resume" not in err
    assert (out / "run.json").read_bytes() == record
    assert main([*argv, "--force"]) == 0
    assert main(["analyze", str(out / "trajectory.gsd"), "--skip", "0", "--quiet"]) == 0
    files = [p for p in tmp_path.rglob("*") if p.is_file()]
    kinds = {p.suffix for p in files}
    assert {".json", ".gsd", ".npz", ".csv", ".png"} <= kinds
    # What open() gives under this umask: collaborators in the group and others may read.
    assert {p.name: _mode(p) for p in files} == {p.name: 0o644 for p in files}


def _stop_at_first_progress(monkeypatch, how):
    def call(self, done, total, status=None):
        how()

    monkeypatch.setattr(ProgressBar, "__call__", call)


def test_sigterm_is_handled_as_an_interrupt(tmp_path, config, capsys, monkeypatch):
    out = tmp_path / "run1"
    before = signal.getsignal(signal.SIGTERM)
    _stop_at_first_progress(monkeypatch, lambda: os.kill(os.getpid(), signal.SIGTERM))
    assert main(["run", str(config(steps=400)), "--out", str(out)]) == 143
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"
    err = capsys.readouterr().err
    assert "terminated" in err and "--resume" in err
    assert signal.getsignal(signal.SIGTERM) is before  # the handler is the caller's again


def test_an_interrupt_before_the_first_checkpoint_can_be_resumed(tmp_path, config, monkeypatch):
    import numpy as np

    from activetissue.io.trajectory import read_trajectory

    whole, cut = tmp_path / "whole", tmp_path / "cut"
    cfg = config(steps=400, checkpoint_every=1000)  # the first period is past the end
    assert main(["run", str(cfg), "--out", str(whole), "--quiet"]) == 0

    def interrupt():
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        _stop_at_first_progress(m, interrupt)
        assert main(["run", str(cfg), "--out", str(cut)]) == 130
    assert main(["run", str(cfg), "--out", str(cut), "--resume", "--quiet"]) == 0
    a, b = read_trajectory(whole / "trajectory.gsd"), read_trajectory(cut / "trajectory.gsd")
    np.testing.assert_array_equal(a.steps, b.steps)
    np.testing.assert_array_equal(a.positions, b.positions)


def test_the_interrupt_message_says_what_can_go_on(tmp_path):
    from activetissue.cli._common import interrupted_message

    parse = build_parser().parse_args
    run = parse(["run", "c.toml", "--out", str(tmp_path)])
    assert "nothing to resume" in interrupted_message(run, False)
    (tmp_path / "checkpoint.npz").write_bytes(b"")
    assert "--resume continues it" in interrupted_message(run, False)
    tension = parse(["tension", "--out", str(tmp_path / "t")])
    assert interrupted_message(tension, True) == "terminated: run the command again"
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "summary.json").write_text("{}")
    assert interrupted_message(tension, False).endswith("with --force")
    assert "cached" in interrupted_message(parse(["reproduce", "--out", "r"]), False)


def test_reproduce_keeps_a_stage_run_with_other_settings(tmp_path, capsys):
    stage = tmp_path / "report" / "tracks"
    stage.mkdir(parents=True)
    cached = {"status": "ok", "options": {"mode": "full"}, "result": {}}
    (stage / "result.json").write_text(json.dumps(cached))
    argv = ["reproduce", "--out", str(tmp_path / "report"), "--stages", "tracks", "--quiet"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "tracks (its " in err[0] and "--force" in err[0]
    assert json.loads((stage / "result.json").read_text()) == cached
    assert sorted(p.name for p in (tmp_path / "report").iterdir()) == ["tracks"]


def _steps(path):
    from activetissue.io.trajectory import read_trajectory

    return [int(k) for k in read_trajectory(path).steps]


def test_resuming_a_finished_run_leaves_it_as_it_is(tmp_path, config):
    out = tmp_path / "run1"
    argv = ["run", str(config(steps=130, checkpoint_every=1000)), "--out", str(out), "--quiet"]
    assert main(argv) == 0
    files = {p.name: p.read_bytes() for p in out.iterdir()}
    assert _steps(out / "trajectory.gsd") == [0, 50, 100, 130]
    assert main([*argv, "--resume"]) == 0
    assert {p.name: p.read_bytes() for p in out.iterdir()} == files  # untouched
    # Stopped after its last checkpoint, before its record said so: the last frame is
    # there already, and is not written twice.
    record = json.loads(files["run.json"])
    (out / "run.json").write_text(json.dumps({**record, "status": "interrupted"}))
    assert main([*argv, "--resume"]) == 0
    assert json.loads((out / "run.json").read_text())["status"] == "finished"
    assert _steps(out / "trajectory.gsd") == [0, 50, 100, 130]


def _interrupt_at_progress(monkeypatch, count):
    calls = []

    def call(self, done, total, status=None):
        calls.append(done)
        if len(calls) == count:
            raise KeyboardInterrupt

    monkeypatch.setattr(ProgressBar, "__call__", call)


def test_force_does_not_leave_the_earlier_runs_checkpoint_to_resume(
    tmp_path, config, capsys, monkeypatch
):
    out = tmp_path / "run1"
    argv = ["run", str(config(steps=200, checkpoint_every=0)), "--out", str(out)]
    assert main([*argv, "--quiet"]) == 0  # its checkpoint: step 200, at the end only
    with monkeypatch.context() as m:
        _interrupt_at_progress(m, 3)
        assert main([*argv, "--force"]) == 130  # after step 150, no checkpoint of its own
    assert not (out / "checkpoint.npz").exists()
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"
    capsys.readouterr()
    assert main([*argv, "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no checkpoint to resume from" in err[0]
    assert _steps(out / "trajectory.gsd") == [0, 50, 100, 150]


def test_a_checkpoint_past_the_trajectory_is_not_resumed(tmp_path, config, capsys):
    import shutil

    a, b = tmp_path / "a", tmp_path / "b"
    for out, steps in ((a, 200), (b, 100)):
        cfg = config(steps=steps, checkpoint_every=0)
        assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 0
    shutil.copyfile(a / "checkpoint.npz", b / "checkpoint.npz")  # another run's, at step 200
    trajectory = (b / "trajectory.gsd").read_bytes()
    argv = ["run", str(config(steps=200, checkpoint_every=0)), "--out", str(b), "--resume"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "step 200" in err[0] and "--force" in err[0], err
    assert (b / "trajectory.gsd").read_bytes() == trajectory


def test_a_stop_at_the_first_frame_under_force_leaves_no_finished_record(
    tmp_path, config, monkeypatch
):
    from activetissue.simulation import GSDWriter

    out = tmp_path / "run1"
    argv = ["run", str(config(steps=100)), "--out", str(out), "--quiet"]
    assert main(argv) == 0

    def stop(self, sim):
        raise KeyboardInterrupt

    monkeypatch.setattr(GSDWriter, "__call__", stop)
    assert main([*argv, "--force"]) == 130
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"


def test_a_second_sigterm_does_not_cut_short_the_record_of_the_first(
    tmp_path, config, capsys, monkeypatch
):
    import activetissue.assays.run.run as run_module

    out = tmp_path / "run1"
    before = signal.getsignal(signal.SIGTERM)
    _stop_at_first_progress(monkeypatch, lambda: os.kill(os.getpid(), signal.SIGTERM))
    record = run_module._record

    def again(config, sim, status, *args, **kwargs):
        if status == "interrupted":  # while the stop is being recorded
            os.kill(os.getpid(), signal.SIGTERM)
        return record(config, sim, status, *args, **kwargs)

    monkeypatch.setattr(run_module, "_record", again)
    assert main(["run", str(config(steps=400)), "--out", str(out)]) == 143
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("activetissue: terminated"), err
    assert signal.getsignal(signal.SIGTERM) is before


FUSE = [
    "--quiet", "--set", "duration=3", "--set", "measure_every=0.25", "--set", "output_every=0.5",
    "--set", "checkpoint_every=1", "--set", "figures=false", "--set", "bootstrap=0",
]  # fmt: skip


def test_sigterm_during_the_kernel_leaves_a_fusion_that_resumes_bit_for_bit(tmp_path, monkeypatch):
    """The signal lands inside the engine's advance, after the cells moved and before the
    step is counted: the checkpoint the fusion saves on it is still one state."""
    import numpy as np
    import pandas as pd

    from activetissue.assays.droplet.record import DropletReport
    from activetissue.assays.droplet.write import save_droplet
    from activetissue.io.checkpoint import load_checkpoint
    from activetissue.io.trajectory import read_trajectory
    from tests.assays.helpers import ball_droplet
    from tests.simulation.test_signals import signal_after_kernel_call

    drops = []
    for seed in (3, 4):
        path = tmp_path / f"d{seed}.gsd"
        save_droplet(path, ball_droplet(60, seed), DropletReport(60, seed, 0.0))
        drops.append(str(path))
    straight, cut = tmp_path / "straight", tmp_path / "cut"
    assert main(["fuse", "--droplets", *drops, "--out", str(straight), *FUSE]) == 0
    with monkeypatch.context() as m:
        signal_after_kernel_call(m, 6, signal.SIGTERM)
        assert main(["fuse", "--droplets", *drops, "--out", str(cut), *FUSE]) == 143
    state, _ = load_checkpoint(cut / "checkpoint.npz")
    assert 0 < int(state["step"]) < 300
    assert main(["fuse", "--out", str(cut), "--resume", *FUSE]) == 0
    s1, _ = load_checkpoint(straight / "checkpoint.npz")
    s2, _ = load_checkpoint(cut / "checkpoint.npz")
    assert int(s1["step"]) == int(s2["step"]) == 300
    np.testing.assert_array_equal(s1["positions"], s2["positions"])
    np.testing.assert_array_equal(s1["ar_rows"], s2["ar_rows"])
    pd.testing.assert_frame_equal(
        pd.read_csv(straight / "aspect_ratio.csv"), pd.read_csv(cut / "aspect_ratio.csv")
    )
    r1 = read_trajectory(straight / "trajectory.gsd")
    r2 = read_trajectory(cut / "trajectory.gsd")
    np.testing.assert_array_equal(r1.steps, r2.steps)
    np.testing.assert_array_equal(r1.positions, r2.positions)


def test_a_sweep_folder_is_refused_by_the_one_rule_of_the_sweep(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "rows").mkdir(parents=True)  # a sweep stopped before its first row: no results
    assert main(["sweep", str(tmp_path / "s.toml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "holds" not in err and "s.toml" in err
    (out / "rows" / "k.parquet").write_bytes(b"")
    assert main(["sweep", str(tmp_path / "s.toml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "(rows)" in err[0] and "--resume" in err[0], err


def test_render_refuses_the_files_it_writes_beside_the_movie(tmp_path):
    from activetissue.pipelines.render_files import beside_movie

    args = build_parser().parse_args(argv_in(tmp_path, "render"))
    movie = tmp_path / "movie.tif"
    assert args.outputs(args).names == (movie.name, *(p.name for p in beside_movie(movie)))
    assert [p.name for p in beside_movie(movie)] == ["movie.truth.parquet", "movie.render.json"]
