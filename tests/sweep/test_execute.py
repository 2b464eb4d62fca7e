"""Executing sweeps: failures recorded, resume, determinism across workers, killed workers."""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from activetissue.errors import UserError
from activetissue.sweep import observables
from activetissue.sweep.execute import execute_spec, run_sweep
from activetissue.sweep.spec import load_spec
from activetissue.sweep.store import read_store, row_files

from .conftest import stores_equal, write_sweep

# Runs of ~0.3 s each: long enough for a kill to land in the middle of a sweep.
SLOW = dict(
    axes="model.active_force = [0.3, 0.5]\nmodel.adhesion = [0.0, 0.08]",
    duration=8.0,
    extra="[execution]\nshared_filesystem = true",
)


def _mtimes(out: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in row_files(out)}


def _wait_for_rows(out: Path, n: int, timeout: float = 120.0) -> None:
    t0 = time.monotonic()
    while len(row_files(out)) < n:
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"no {n} rows in {out} after {timeout} s")
        time.sleep(0.02)


@pytest.fixture(scope="module")
def slow_reference(tmp_path_factory, droplet_file):
    d = tmp_path_factory.mktemp("slow-ref")
    toml = write_sweep(d, droplet_file, **SLOW)
    return toml, read_store(run_sweep(toml, d / "out", scheduler="serial", progress=False))


@pytest.fixture(scope="module")
def cluster():
    """One local cluster of worker processes, scaled by the tests (starting one is slow)."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as c,
        Client(c) as client,
    ):
        yield c, client


def test_failing_points_are_recorded_not_fatal(tmp_path, droplet_file, monkeypatch):
    toml = write_sweep(
        tmp_path,
        droplet_file,
        axes="model.active_force = [0.2, 0.4]\nmodel.max_step_displacement = [1.0, 1e-4]",
    )
    real = observables.measure

    def flaky(frames, times, radii, config, **kw):
        if frames.shape[1] == 48 and flaky.fail:
            flaky.calls += 1
            if flaky.calls % 2 == 1:  # every other successful simulation fails in analysis
                raise RuntimeError("analysis exploded")
        return real(frames, times, radii, config, **kw)

    flaky.fail, flaky.calls = True, 0
    monkeypatch.setattr(observables, "measure", flaky)
    spec = load_spec(toml)
    out = tmp_path / "out"
    s = execute_spec(spec, out, scheduler="serial", progress=False)
    df = read_store(out)
    assert len(df) == 8 == s.executed
    unstable = df[df["model.max_step_displacement"] == 1e-4]
    assert set(unstable["status"]) == {"unstable"} and s.unstable == 4
    assert (unstable["unstable_step"] <= 1).all()  # the first step moves a cell > 1e-4 R
    assert unstable["reason"].str.contains("max_step_displacement").all()
    assert unstable["D"].isna().all()
    stable = df[df["model.max_step_displacement"] == 1.0]
    assert sorted(stable["status"]) == ["error", "error", "ok", "ok"] and s.errors == 2
    assert stable[stable.status == "error"]["reason"].str.contains("analysis exploded").all()
    assert stable[stable.status == "ok"]["D"].notna().all()
    # Resume runs the error rows again, and only them.
    before = _mtimes(out)
    flaky.fail = False
    with pytest.raises(UserError, match="already holds sweep results"):
        execute_spec(spec, out, scheduler="serial", progress=False)
    s2 = execute_spec(spec, out, scheduler="serial", progress=False, resume=True)
    assert (s2.skipped, s2.executed) == (6, 2)
    after = _mtimes(out)
    df2 = read_store(out)
    assert set(df2[df2["model.max_step_displacement"] == 1.0]["status"]) == {"ok"}
    redone = set(df[df.status == "error"]["key"])
    for name, t in before.items():
        if name[: -len(".parquet")] not in redone:
            assert after[name] == t


def test_prepared_droplets_are_cached(tmp_path):
    toml = write_sweep(tmp_path, None, axes="model.active_force = [0.2]", seeds=1, cells=50)
    out = tmp_path / "out"
    run_sweep(toml, out, scheduler="serial", progress=False)
    (cached,) = (out / "droplets").glob("droplet-n50-s0-r*.gsd")  # tagged by its rounding
    assert cached.is_file()
    stamp = cached.stat().st_mtime_ns
    first = read_store(out)
    # Extending the axis and resuming reuses the droplet and keeps the finished row.
    toml.write_text(toml.read_text().replace("[0.2]", "[0.2, 0.3]"))
    run_sweep(toml, out, scheduler="serial", progress=False, resume=True)
    assert cached.stat().st_mtime_ns == stamp
    df = read_store(out)
    assert len(df) == 2
    assert stores_equal(first, df[df.key == first.key[0]]) == []
    assert set(df.status) == {"ok"}
    assert df.cells.tolist() == [50, 50]


def _scale(cluster, n):
    c, client = cluster
    c.scale(n)
    client.wait_for_workers(n, timeout=120)
    while len(client.scheduler_info()["workers"]) != n:
        time.sleep(0.05)


def test_one_and_two_workers_give_identical_stores(
    tmp_path, droplet_file, tiny_store, cluster, caplog
):
    caplog.set_level(logging.INFO, logger="activetissue.sweep")
    toml = write_sweep(tmp_path, droplet_file)
    address = cluster[0].scheduler_address
    _scale(cluster, 1)
    one = read_store(run_sweep(toml, tmp_path / "w1", scheduler=address))
    _scale(cluster, 2)
    two = read_store(run_sweep(toml, tmp_path / "w2", scheduler=address))
    serial = read_store(tiny_store)
    assert len(one) == 8
    assert stores_equal(one, two) == []
    assert stores_equal(one, serial) == []
    assert one.seed.nunique() == 8 and set(one.status) == {"ok"}
    err = caplog.text  # the library reports progress through logging, never print
    assert "8/8 runs (0 unstable, 0 failed)" in err and "ETA" in err
    assert "connected to tcp://127.0.0.1" in err


def test_worker_killed_mid_sweep(tmp_path, droplet_file, cluster, slow_reference):
    c, client = cluster
    _scale(cluster, 2)
    toml = write_sweep(tmp_path, droplet_file, **SLOW)
    out = tmp_path / "out"
    errors = []

    def run():
        try:
            run_sweep(toml, out, scheduler=c.scheduler_address, progress=False)
        except Exception as exc:  # surfaced by the assertion below
            errors.append(exc)

    thread = threading.Thread(target=run)
    thread.start()
    _wait_for_rows(out, 1)
    before = _mtimes(out)
    pids = client.run(os.getpid)
    os.kill(next(iter(pids.values())), signal.SIGKILL)
    thread.join(timeout=300)
    assert not thread.is_alive() and errors == []
    assert 0 < len(before) < 8
    df = read_store(out)
    assert len(df) == 8 and df.key.is_unique and set(df.status) == {"ok"}
    assert stores_equal(df, slow_reference[1]) == []
    after = _mtimes(out)
    assert all(after[k] == v for k, v in before.items())  # finished rows never rewritten


def test_resume_after_the_whole_sweep_is_killed(tmp_path, droplet_file, slow_reference):
    toml = write_sweep(tmp_path, droplet_file, **SLOW)
    out = tmp_path / "out"
    script = tmp_path / "go.py"
    script.write_text(
        "from activetissue.sweep.execute import run_sweep\n"
        "if __name__ == '__main__':\n"
        f"    run_sweep({str(toml)!r}, {str(out)!r}, workers=1, progress=False)\n"
    )
    proc = subprocess.Popen([sys.executable, str(script)], start_new_session=True)
    try:
        _wait_for_rows(out, 1)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # driver, scheduler and workers at once
        proc.wait()
    time.sleep(0.2)
    before = _mtimes(out)
    assert 0 < len(before) < 8, "the sweep finished before it could be killed"
    spec = load_spec(toml)
    s = execute_spec(spec, out, scheduler="serial", progress=False, resume=True)
    assert (s.skipped, s.executed) == (len(before), 8 - len(before))
    after = _mtimes(out)
    assert all(after[k] == v for k, v in before.items())
    df = read_store(out)
    assert stores_equal(df, slow_reference[1]) == []


def test_trajectories_on_request_and_resume_guard(tmp_path, droplet_file):
    from activetissue.io.trajectory import read_trajectory

    toml = write_sweep(
        tmp_path, droplet_file, axes="model.active_force = [0.2]", seeds=1,
        extra="[output]\ntrajectories = true",
    )  # fmt: skip
    out = tmp_path / "out"
    run_sweep(toml, out, scheduler="serial", progress=False)
    [key] = read_store(out).key
    traj = read_trajectory(out / "trajectories" / f"{key}.gsd")
    assert traj.n_frames == 21 and traj.n_cells == 48  # 1 τ transient, 2 τ at 0.1 τ
    assert traj.times[0] == pytest.approx(1.0)
    # Resuming with another run configuration is refused (the store would mix them).
    toml.write_text(toml.read_text().replace("duration = 3.0", "duration = 4.0"))
    with pytest.raises(UserError, match="different run configuration"):
        run_sweep(toml, out, scheduler="serial", progress=False, resume=True)


def test_scheduler_errors():
    from activetissue.sweep.execute import open_executor

    with pytest.raises(UserError, match="scheduler 'nowhere'"), open_executor("nowhere"):
        pass
    with pytest.raises(UserError, match="workers"), open_executor(None, 0):
        pass
    import importlib.util

    if importlib.util.find_spec("dask_jobqueue") is None:  # the optional extra is missing
        with pytest.raises(UserError, match="dask-jobqueue"), open_executor("slurm"):
            pass


def test_a_folder_with_rows_is_refused_in_python_and_on_the_command_line(tmp_path, droplet_file):
    """The library says how in Python, the command line in flags: never both at once."""
    out = tmp_path / "out"
    (out / "rows").mkdir(parents=True)
    (out / "rows" / "k.parquet").write_bytes(b"")
    with pytest.raises(UserError) as caught:
        run_sweep(write_sweep(tmp_path, droplet_file), out, scheduler="serial", progress=False)
    python, cli = str(caught.value), caught.value.cli_message()
    assert "already holds sweep results" in python
    assert "resume=True" in python and "--resume" not in python and "--out" not in python
    assert "--resume" in cli and "--out" in cli and "resume=True" not in cli
