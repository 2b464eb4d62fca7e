"""Strict JSON and atomic writes."""

import json
from pathlib import Path

import numpy as np
import pytest

from activetissue.io.jsonio import atomic_write, json_clean, write_json


def test_json_clean_makes_strict_json():
    data = {"a": np.float64(1.5), "b": float("nan"), "c": np.arange(3), 4: [np.inf, Path("x")]}
    assert json_clean(data) == {"a": 1.5, "b": None, "c": [0, 1, 2], "4": [None, "x"]}


def test_write_json_is_atomic_and_strict(tmp_path):
    path = write_json(tmp_path / "sub" / "s.json", {"x": float("nan"), "y": np.int64(3)})
    assert json.loads(path.read_text()) == {"x": None, "y": 3}
    assert [p.name for p in path.parent.iterdir()] == ["s.json"]


def test_failed_write_keeps_the_old_file(tmp_path):
    path = write_json(tmp_path / "s.json", {"ok": True})

    def broken(fh):
        fh.write("{partial")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(path, broken)
    assert json.loads(path.read_text()) == {"ok": True}
    assert [p.name for p in tmp_path.iterdir()] == ["s.json"]


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_written_files_get_the_mode_open_would_give(tmp_path, umask, mode):
    """0666 less the umask, whatever mode the writer made its temporary file with."""
    import os
    import stat

    from activetissue.io.jsonio import atomic_path
    from activetissue.io.trajectory import TrajectoryWriter, make_frame

    old = os.umask(umask)
    try:
        paths = [write_json(tmp_path / "a.json", {"x": 1})]
        paths.append(atomic_write(tmp_path / "b.csv", lambda fh: fh.write("x\n1\n")))
        with atomic_path(tmp_path / "c.bin") as tmp:
            tmp.write_bytes(b"1")
            tmp.chmod(0o600)  # as tempfile.mkstemp makes it
        paths.append(tmp_path / "c.bin")
        with TrajectoryWriter(tmp_path / "d.gsd") as w:  # gsd makes its files 0660 less umask
            w.append(make_frame(np.zeros((2, 3)), np.ones(2), step=0, time=0.0))
        paths.append(tmp_path / "d.gsd")
        assert {p.name: stat.S_IMODE(p.stat().st_mode) for p in paths} == {
            p.name: mode for p in paths
        }
    finally:
        os.umask(old)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.csv", "c.bin", "d.gsd"]


@pytest.mark.parametrize("kept", [0o664, 0o600, 0o640])
def test_a_file_written_over_keeps_its_mode(tmp_path, kept):
    """A shared 0664 file stays group-writable, a private 0600 one private, under any umask."""
    import os
    import stat

    from activetissue.io.checkpoint import save_checkpoint
    from activetissue.io.jsonio import atomic_path
    from activetissue.io.trajectory import TrajectoryWriter, make_frame, truncate_after_step

    names = ["a.json", "b.csv", "c.bin", "d.gsd", "e.npz", "f.gsd"]
    for name in names:
        (tmp_path / name).write_bytes(b"")
        (tmp_path / name).chmod(kept)
    old = os.umask(0o022)
    try:
        write_json(tmp_path / "a.json", {"x": 1})
        atomic_write(tmp_path / "b.csv", lambda fh: fh.write("x\n1\n"))
        with atomic_path(tmp_path / "c.bin") as tmp:
            tmp.write_bytes(b"1")
            tmp.chmod(0o644)  # a writer that sets its own mode
        with TrajectoryWriter(tmp_path / "d.gsd") as w:
            w.append(make_frame(np.zeros((2, 3)), np.ones(2), step=0, time=0.0))
        save_checkpoint(tmp_path / "e.npz", {"step": np.int64(3)}, {"seed": 1})
        with TrajectoryWriter(tmp_path / "f.gsd") as w:
            for step in (0, 10):
                w.append(make_frame(np.zeros((2, 3)), np.ones(2), step=step, time=0.0))
        assert truncate_after_step(tmp_path / "f.gsd", 5) == 1  # rewritten, atomically
    finally:
        os.umask(old)
    assert {n: stat.S_IMODE((tmp_path / n).stat().st_mode) for n in names} == {
        n: kept for n in names
    }
    assert sorted(p.name for p in tmp_path.iterdir()) == names


def test_the_temporary_file_has_one_name_per_target_and_process(tmp_path):
    import os

    from activetissue.io.jsonio import atomic_path

    with atomic_path(tmp_path / "a.json") as tmp:
        assert tmp.name == f".a.json.{os.getpid()}.tmp" and tmp.exists()
    assert not tmp.exists()


def _dead_pid() -> int:
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    return int(proc.stdout)


def test_a_write_clears_what_killed_writers_left(tmp_path):
    """SIGKILL mid-write leaves the temporary file; the next write of the target removes it,
    and those of earlier versions' random names, not a running writer's or another target's."""
    import os
    import signal
    import subprocess
    import sys

    target = tmp_path / "checkpoint.npz"
    write_json(target, {"ok": True})
    child = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time\n"
            "from activetissue.io.jsonio import atomic_path\n"
            "with atomic_path(sys.argv[1]) as tmp:\n"
            "    tmp.write_bytes(b'half a checkpoint')\n"
            "    print('writing', flush=True)\n"
            "    time.sleep(60)\n",
            str(target),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout.readline().strip() == "writing"
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    killed = tmp_path / f".checkpoint.npz.{child.pid}.tmp"
    assert killed.exists()  # what SIGKILL leaves
    old_style = tmp_path / ".checkpoint.npz.1a2b3c4d.tmp"
    dead_thread = tmp_path / f".checkpoint.npz.{_dead_pid()}-77.tmp"
    running = tmp_path / f".checkpoint.npz.{os.getppid()}.tmp"  # a live process's write
    other = tmp_path / f".checkpoint.npz.bak.{child.pid}.tmp"  # checkpoint.npz.bak's
    for path in (old_style, dead_thread, running, other):
        path.write_bytes(b"x")
    write_json(target, {"ok": True, "again": 1})
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted(["checkpoint.npz", running.name, other.name])


def record_atomic_writes(monkeypatch) -> list[str]:
    """The names of the files written through the atomic helper from now on."""
    from activetissue.io import jsonio

    names: list[str] = []
    original = jsonio.atomic_path

    def recording(path, **kwargs):
        names.append(Path(path).name)
        return original(path, **kwargs)

    monkeypatch.setattr(jsonio, "atomic_path", recording)
    return names
