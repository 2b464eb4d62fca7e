"""The result store: atomic row files, round trip, consolidation."""

from __future__ import annotations

import json
import math

import pytest

from activetissue.errors import UserError
from activetissue.sweep.store import (
    consolidate,
    finished_keys,
    read_store,
    row_parameters,
    rows_dir,
    write_row,
)


def _rows():
    ok = {
        "key": "a1",
        "point": 1,
        "replicate": 0,
        "seed": 2**62 + 5,
        "status": "ok",
        "stable": True,
        "D": 2.1e-4,
        "phi": 0.97,
        "t_c": 330.0,
        "model.adhesion": 0.04,
        "model.active_scope": "per_pair",
        "model.max_overlap": None,
        "parameters": json.dumps({"model": {"adhesion": 0.04}, "seed": 5}),
        "curve_lag": [1.0, 2.0],
        "curve_msd": [0.1, float("nan")],
    }
    unstable = {
        "key": "b2",
        "point": 0,
        "replicate": 1,
        "seed": 3,
        "status": "unstable",
        "unstable_step": 1234,
        "reason": "a cell moved more than max_step_displacement in one step (cell 4)",
    }
    error = {
        "key": "c3",
        "point": 0,
        "replicate": 0,
        "seed": 4,
        "status": "error",
        "reason": "boom",
    }
    return ok, unstable, error


def test_round_trip(tmp_path):
    for row in _rows():
        write_row(rows_dir(tmp_path), row)
    df = read_store(tmp_path)
    assert list(df["key"]) == ["c3", "b2", "a1"]  # sorted by point, replicate
    a = df[df.key == "a1"].iloc[0]
    assert a["seed"] == 2**62 + 5 and a["D"] == 2.1e-4 and bool(a["stable"])
    assert math.isnan(a["model.max_overlap"]) and a["model.active_scope"] == "per_pair"
    assert list(a["curve_lag"]) == [1.0, 2.0] and math.isnan(a["curve_msd"][1])
    assert math.isnan(a["alpha"])  # not given: missing, not zero
    assert row_parameters(a) == {"model": {"adhesion": 0.04}, "seed": 5}
    b = df[df.key == "b2"].iloc[0]
    assert b["unstable_step"] == 1234 and "cell 4" in b["reason"] and not b["stable"]
    assert a["unstable_step"] == -1
    # No temporary file is left behind.
    assert sorted(p.name for p in rows_dir(tmp_path).iterdir()) == [
        "a1.parquet",
        "b2.parquet",
        "c3.parquet",
    ]


def test_finished_keys_and_rewrite(tmp_path):
    for row in _rows():
        write_row(rows_dir(tmp_path), row)
    assert finished_keys(tmp_path) == {"a1", "b2"}  # an error row is run again on resume
    write_row(rows_dir(tmp_path), {**_rows()[2], "status": "ok", "D": 1.0})
    assert finished_keys(tmp_path) == {"a1", "b2", "c3"}
    assert len(read_store(tmp_path)) == 3


def test_consolidate(tmp_path):
    for row in _rows():
        write_row(rows_dir(tmp_path), row)
    path = consolidate(tmp_path)
    a, b = read_store(tmp_path), read_store(path)
    assert a.drop(columns=["curve_lag", "curve_msd", "curve_alpha2"]).equals(
        b.drop(columns=["curve_lag", "curve_msd", "curve_alpha2"])
    )


def test_bad_input(tmp_path):
    with pytest.raises(ValueError, match="unknown columns"):
        write_row(tmp_path, {"key": "x", "viscosity": 1.0})
    with pytest.raises(UserError, match="no such sweep directory"):
        read_store(tmp_path / "nope")
    with pytest.raises(UserError, match="no finished rows"):
        read_store(tmp_path)
