"""Sweeps that fix their own seeds, the serial executor's threads, and the per-row callback."""

from __future__ import annotations

import pytest

from activetissue.errors import UserError
from activetissue.sweep.execute import execute_spec, open_executor
from activetissue.sweep.spec import spec_from_dict
from activetissue.sweep.store import read_store

from .conftest import stores_equal


def _data(droplet, **kw):
    return {
        "seed": 3,
        "seeds": 2,
        "run": {"dt": 0.01, "duration": 1.5, "transient": 1.0, "output_interval": 0.1},
        "model": {"persistence_time": 0.1},
        "points": [{"active_force": 0.2}, {"active_force": 0.4}],
        "droplet": {"path": str(droplet)},
        **kw,
    }


def test_replicate_seeds_are_used_as_given(droplet_file):
    spec = spec_from_dict(_data(droplet_file, replicate_seeds=[11, 12]))
    assert [(t.point, t.replicate, t.seed) for t in spec.tasks()] == [
        (0, 0, 11), (0, 1, 12), (1, 0, 11), (1, 1, 12),
    ]  # fmt: skip
    derived = spec_from_dict(_data(droplet_file))
    assert {t.seed for t in derived.tasks()}.isdisjoint({11, 12})
    assert spec.fingerprint()["replicate_seeds"] == [11, 12]
    assert derived.fingerprint()["replicate_seeds"] is None
    with pytest.raises(UserError, match="replicate_seeds: expected a list of 2"):
        spec_from_dict(_data(droplet_file, replicate_seeds=[11]))


def test_serial_threads():
    for execution, threads in (({}, 1), ({"threads": 2}, 2), ({"threads": 0}, None)):
        with open_executor("serial", execution=execution) as ex:
            assert ex.threads == threads
    with (
        pytest.raises(UserError, match=r"execution\.threads"),
        open_executor("serial", execution={"threads": -1}),
    ):
        pass


def test_rows_reported_as_they_arrive_and_threads_change_nothing(tmp_path, droplet_file):
    one = spec_from_dict(_data(droplet_file, execution={"threads": 1}))
    every = spec_from_dict(_data(droplet_file, execution={"threads": 0}))
    seen = []
    execute_spec(
        one, tmp_path / "one", scheduler="serial", progress=False,
        on_row=lambda task, row: seen.append((task.key, row["key"], row["status"])),
    )  # fmt: skip
    assert seen == [(t.key, t.key, "ok") for t in one.tasks()]
    execute_spec(every, tmp_path / "every", scheduler="serial", progress=False)
    assert stores_equal(read_store(tmp_path / "one"), read_store(tmp_path / "every")) == []
    again = []
    execute_spec(
        one, tmp_path / "one", scheduler="serial", progress=False, resume=True,
        on_row=lambda task, row: again.append(task.key),
    )  # fmt: skip
    assert again == []  # nothing left to run, nothing reported
