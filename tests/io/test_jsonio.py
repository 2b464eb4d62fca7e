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

    from activetissue.io.jsonio import atomic_path, default_file_mode
    from activetissue.io.trajectory import TrajectoryWriter, make_frame

    old = os.umask(umask)
    try:
        assert default_file_mode() == mode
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
