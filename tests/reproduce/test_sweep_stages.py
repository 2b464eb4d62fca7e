"""The phase and sensitivity stages on the sweep executor: same runs, any scheduler, resume."""

from __future__ import annotations

import json
import logging
import shutil
from dataclasses import replace
from pathlib import Path

import pytest

from activetissue.io.jsonio import json_clean
from activetissue.model.parameters import ModelParameters
from activetissue.reproduce.context import Context, Tracker
from activetissue.reproduce.measure import run_and_measure
from activetissue.reproduce.sizes import stage_sizes
from activetissue.reproduce.stages import phase, sensitivity
from activetissue.sweep.store import read_store, row_files

SEED = 3
SIZES = stage_sizes("quick", cells=60, time_scale=0.1)  # 60 cells, 6 τ after a 6 τ transient


def _context(out: Path, **kw) -> Context:
    # A fixed point (the ectoderm preset of an earlier calibration), so that the points the
    # stages build do not move when the preset is calibrated again.
    params = ModelParameters.from_dict(
        {"preset": "ectoderm", "active_force": 0.69, "persistence_time": 0.04}
    )
    return Context(out, params, "ectoderm", SIZES, Tracker(1.0, None), SEED, **kw)


def _opts(stage: str) -> dict:
    s = {**SIZES[stage], "droplet": SIZES["droplet"]}
    if stage == "phase":  # two σ on one p_t and one Γ: three points with the preset's
        s.update(active_force=[0.45, 0.9], persistence_time=[0.04], adhesion=[0.04])
    return {"sizes": s}


def _run(module, ctx: Context) -> dict:
    """A stage's result as its cache holds it (plain JSON values)."""
    return json.loads(json.dumps(json_clean(module.run(ctx, _opts(module.NAME)))))


def _store(ctx: Context, stage: str) -> Path:
    [store] = sorted((ctx.out / stage).glob("runs-*"))
    return store


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    ctx = _context(tmp_path_factory.mktemp("serial"))
    return ctx, {m.NAME: _run(m, ctx) for m in (phase, sensitivity)}


def _direct(ctx: Context, seed: int, **values) -> dict:
    """One point as the stages ran it before the executor: run_and_measure, stored droplet."""
    s = SIZES["phase"]
    drop = ctx.droplet(s["cells"], seed)  # read back from DIR/droplets/
    params = replace(ctx.params, **values)
    out = run_and_measure(ctx, drop, params, s["duration"], s["transient"], seed)
    return json.loads(json.dumps(json_clean(out)))  # as a cache holds it: NaN is null


def test_phase_points_run_as_run_and_measure(serial):
    ctx, res = serial
    r = res["phase"]
    assert r["points"] == 3 and r["best_fit"]["status"] == "ok"
    best = _direct(ctx, SEED)
    assert [r["best_fit"][k] for k in ("D", "phi", "alpha")] == [
        best["D"],
        best["phi"],
        best["alpha"],
    ]
    sl = r["slices"]["sigma_pt"]
    assert sl["x"] == [0.45, 0.9] and sl["y"] == [0.04]
    hi = _direct(ctx, SEED, active_force=0.9)
    assert sl["D"][0][1] == hi["D"] and sl["phi"][0][1] == hi["phi"]
    assert r["slices"]["sigma_gamma"]["D"] == sl["D"]  # the same points, run once


def test_sensitivity_keeps_its_seeds_and_design_points(serial):
    ctx, res = serial
    r = res["sensitivity"]
    rows = read_store(_store(ctx, "sensitivity"))
    assert len(rows) == 7 * 2
    assert (rows["seed"] == SEED + rows["replicate"]).all()  # replicate k: seed + k
    assert set(rows["droplet"]) == {f"n60-s{SEED}-r6.gsd", f"n60-s{SEED + 1}-r6.gsd"}
    want = sensitivity.points(
        {"adhesion": 0.04, "active_force": 0.69, "persistence_time": 0.04}, 0.2
    )
    assert [p["active_force"] for p in r["points"]] == [q["active_force"] for q in want]
    assert r["points"][4]["active_force"] == 0.69 * (1 - 0.2)
    assert r["points"][6]["persistence_time"] == 0.03  # 0.04 (1 − 0.2) snapped to whole steps
    # the second replicate of σ − 20 % is the run on seed + 1 from that seed's droplet
    low = _direct(ctx, SEED + 1, active_force=0.69 * (1 - 0.2))
    assert r["values"]["D"]["active_force-"][1] == low["D"]
    assert r["values"]["phi"]["active_force-"][1] == low["phi"]


@pytest.fixture(scope="module")
def in_process_cluster(tmp_path_factory):
    """Two dask workers in this process (one, if numba's threading layer is not thread safe),
    their scratch space in the test's temporary folder."""
    import dask
    import numba
    from distributed import Client, LocalCluster

    try:
        layer = numba.threading_layer()
    except ValueError:  # no parallel kernel ran yet: assume the unsafe one
        layer = "workqueue"
    scratch = {"temporary-directory": str(tmp_path_factory.mktemp("dask"))}
    with (
        dask.config.set(scratch),  # the scheduler's and the workers' scratch space
        LocalCluster(
            n_workers=2 if layer in ("omp", "tbb") else 1,
            threads_per_worker=1,
            processes=False,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster),
    ):
        yield cluster


def test_a_dask_cluster_gives_the_serial_results(tmp_path, serial, in_process_cluster):
    ctx0, res = serial
    shutil.copytree(ctx0.out / "droplets", tmp_path / "droplets")
    ctx = _context(tmp_path, scheduler=in_process_cluster.scheduler_address)
    for m in (phase, sensitivity):
        assert _run(m, ctx) == res[m.NAME], m.NAME
    assert len(row_files(_store(ctx, "sensitivity"))) == 14


def test_resume_runs_only_the_missing_points(tmp_path, serial, monkeypatch):
    ctx0, res = serial
    shutil.copytree(ctx0.out / "sensitivity", tmp_path / "sensitivity")
    shutil.copytree(ctx0.out / "droplets", tmp_path / "droplets")
    store = _store(ctx0, "sensitivity")
    gone = row_files(tmp_path / "sensitivity" / store.name)[5]
    gone.unlink()
    import activetissue.sweep.execute as ex

    calls = []
    real = ex.run_task
    monkeypatch.setattr(
        ex, "run_task", lambda task, *a: calls.append(task["key"]) or real(task, *a)
    )
    ctx = _context(tmp_path)
    assert _run(sensitivity, ctx) == res["sensitivity"]
    assert calls == [gone.stem]
    assert _run(sensitivity, ctx) == res["sensitivity"] and len(calls) == 1


def test_reproduce_takes_a_scheduler(tmp_path, monkeypatch):
    from activetissue.cli import main
    from activetissue.errors import UserError
    from activetissue.reproduce import reproduce

    with pytest.raises(UserError, match="scheduler"):
        reproduce(tmp_path, stages=["phase"], scheduler="nowhere")
    seen = {}
    monkeypatch.setattr("activetissue.reproduce.reproduce", lambda out, **kw: seen.update(kw) or {})
    argv = ["reproduce", "--out", str(tmp_path), "--scheduler", "tcp://h:8786", "--workers", "3"]
    assert main([*argv, "--quiet"]) == 0
    assert (seen["scheduler"], seen["workers"]) == ("tcp://h:8786", 3)


def test_a_droplet_is_the_same_prepared_or_cached(tmp_path):
    import numpy as np

    ctx = _context(tmp_path)
    fresh = ctx.droplet(60, 7)  # prepared now
    cached = ctx.droplet(60, 7)  # read from DIR/droplets/
    assert fresh.positions.dtype == cached.positions.dtype
    assert np.array_equal(fresh.positions, cached.positions)
    assert np.array_equal(fresh.radii, cached.radii)
