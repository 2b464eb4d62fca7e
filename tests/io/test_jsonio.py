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
