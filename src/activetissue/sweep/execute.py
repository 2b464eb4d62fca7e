"""Executing a sweep on dask.distributed: clusters, resume, progress.

Schedulers
----------
* ``None`` (default): a :class:`distributed.LocalCluster` of ``workers`` processes (default
  one per core), one thread each, scheduler and dashboard bound to 127.0.0.1 only;
* ``"tcp://host:8786"``: an existing cluster (the workers must be able to import
  activetissue; set ``execution.shared_filesystem = true`` if they see the out dir, so
  they write their rows themselves);
* ``"slurm"``: dask-jobqueue's SLURMCluster (optional extra ``activetissue[slurm]``), its
  keyword arguments from the sweep's ``[execution.slurm]`` table (``jobs`` = how many);
* ``"serial"``: in this process, one run after the other (debugging, tiny sweeps), on
  ``execution.threads`` threads (default 1).

Every run's seed is fixed by the sweep (:mod:`activetissue.sweep.spec`), never by the worker,
so the store does not depend on the number of workers or on the order runs finish in. A row is
written (atomically) as soon as its run finishes — by the worker when it shares the out dir's
filesystem, and by the driver when the result arrives — so a sweep killed at any point keeps
every finished row; ``resume=True`` then runs only the rows that are missing (or that ended in
``error``). A worker killed mid-run is replaced by the cluster and its run is started again.
"""

from __future__ import annotations

import contextlib
import importlib.util
import json
import logging
import os
import shutil
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_path, write_json
from activetissue.sweep.observables import base_row, prepare_droplet_arrays, run_task
from activetissue.sweep.spec import DropletSource, SweepSpec, Task, derive_seed, load_spec
from activetissue.sweep.store import (
    consolidate,
    finished_keys,
    row_files,
    rows_dir,
    write_row,
)

log = logging.getLogger(__name__)


@dataclass
class SweepSummary:
    """What an execution did.

    Attributes
    ----------
    out_dir : Path
        The sweep's out dir (the store).
    total : int
        Runs in the sweep (points × replicates).
    skipped : int
        Runs already finished in the store (``resume``).
    executed : int
        Runs finished in this execution.
    ok : int
        Runs of this execution that finished with status ``ok``.
    unstable : int
        Runs of this execution that finished with status ``unstable``.
    errors : int
        Runs of this execution that finished with status ``error``.
    wall_time : float
        Wall-clock duration of this execution (s, not τ).
    workers : int
        Workers of the cluster (1 for ``serial``).
    """

    out_dir: Path
    total: int
    skipped: int = 0
    executed: int = 0
    ok: int = 0
    unstable: int = 0
    errors: int = 0
    wall_time: float = 0.0
    workers: int = 0

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["out_dir"] = str(self.out_dir)
        return d


def _fmt_time(seconds: float) -> str:
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    return f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s"


class _Progress:
    """Runs done / total, failures and ETA, one ``logging`` line (INFO) per finished run."""

    def __init__(self, name: str, total: int, skipped: int, enabled: bool) -> None:
        self.name, self.total, self.skipped, self.enabled = name, total, skipped, enabled
        self.start = time.perf_counter()
        self.done = 0
        self.counts = {"ok": 0, "unstable": 0, "error": 0}

    def update(self, status: str) -> None:
        self.done += 1
        self.counts[status] = self.counts.get(status, 0) + 1
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        todo = self.total - self.skipped - self.done
        eta = elapsed / self.done * todo
        log.info(
            "[sweep %s] %d/%d runs (%d unstable, %d failed) elapsed %s, ETA %s",
            self.name,
            self.skipped + self.done,
            self.total,
            self.counts["unstable"],
            self.counts["error"],
            _fmt_time(elapsed),
            _fmt_time(eta),
        )

    def note(self, text: str) -> None:
        if self.enabled:
            log.info("[sweep %s] %s", self.name, text)


# --------------------------------------------------------------------------- executors


class _SerialFuture:
    def __init__(self, fn: Callable[..., Any], args: tuple[Any, ...]) -> None:
        self.fn, self.args = fn, args

    def compute(self) -> Any:
        args = [a.compute() if isinstance(a, _SerialFuture) else a for a in self.args]
        if not hasattr(self, "_value"):
            try:
                self._value, self._error = self.fn(*args), None
            except Exception as exc:  # reported like a dask future's exception
                self._value, self._error = None, exc
        if self._error is not None:
            raise self._error
        return self._value


class _SerialExecutor:
    """Runs everything in this process, in submission order.

    ``threads`` bounds numba's threads during each run (restored after it); the default, 1,
    is a worker's; None leaves the process's own setting.
    """

    workers = 1
    shared_filesystem = True

    def __init__(self, threads: int | None = 1) -> None:
        self.threads = threads

    def submit(self, fn: Callable[..., Any], *args: Any, key: str) -> _SerialFuture:
        return _SerialFuture(fn, args)

    def put(self, value: Any) -> Any:
        return value

    def as_completed(self, futures: list[Any]) -> Iterator[tuple[Any, Any, Exception | None]]:
        for f in futures:
            try:
                yield f, f.compute(), None
            except Exception as exc:
                yield f, None, exc

    def cancel(self, futures: list[Any]) -> None:
        pass


class _DaskExecutor:
    def __init__(self, client: Any, workers: int, shared_filesystem: bool) -> None:
        self.client = client
        self.workers = workers
        self.shared_filesystem = shared_filesystem
        self.threads = 1

    def submit(self, fn: Callable[..., Any], *args: Any, key: str) -> Any:
        return self.client.submit(fn, *args, key=key, pure=False)

    def put(self, value: Any) -> Any:
        [future] = self.client.scatter([value], hash=False)
        return future

    def as_completed(self, futures: list[Any]) -> Iterator[tuple[Any, Any, Exception | None]]:
        from distributed import as_completed

        for f in as_completed(futures):
            try:
                yield f, f.result(), None
            except Exception as exc:  # KilledWorker, or an error outside run_task
                yield f, None, exc

    def cancel(self, futures: list[Any]) -> None:
        with contextlib.suppress(Exception):
            self.client.cancel(futures)


def default_workers() -> int:
    """One worker per core available to this process."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def open_executor(
    scheduler: str | None = None,
    workers: int | None = None,
    *,
    execution: dict[str, Any] | None = None,
    progress: _Progress | None = None,
) -> Iterator[Any]:
    """A context manager yielding an executor for ``scheduler`` (see the module notes).

    ``execution`` is a sweep's ``[execution]`` table; its ``threads`` (numba and FFT threads
    of each run, default 1; 0 leaves the process's setting) applies to ``"serial"`` only, as
    every dask worker runs one thread.
    """
    execution = dict(execution or {})
    scheduler = scheduler if scheduler is not None else execution.get("scheduler")
    workers = workers if workers is not None else execution.get("workers")
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise UserError(f"workers: expected an integer >= 1, got {workers!r}")
    if scheduler == "serial":
        threads = execution.get("threads", 1)
        if isinstance(threads, bool) or not isinstance(threads, int) or threads < 0:
            raise UserError(f"execution.threads: expected an integer >= 0, got {threads!r}")
        yield _SerialExecutor(threads or None)
        return
    from distributed import Client

    if scheduler is None or scheduler == "local":
        from distributed import LocalCluster

        n = int(workers or default_workers())
        dashboard = "127.0.0.1:0" if importlib.util.find_spec("bokeh") else None
        with (
            LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=dashboard,
                silence_logs=logging.ERROR,
                env={"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"},
            ) as cluster,
            Client(cluster) as client,
        ):
            if progress is not None and dashboard is not None:
                progress.note(f"dashboard at {client.dashboard_link}")
            yield _DaskExecutor(client, n, bool(execution.get("shared_filesystem", True)))
        return
    if scheduler == "slurm":
        try:
            from dask_jobqueue import SLURMCluster
        except ImportError:
            raise UserError(
                "scheduler 'slurm': needs dask-jobqueue (pip install 'activetissue[slurm]')"
            ) from None
        kwargs = dict(execution.get("slurm", {}))
        jobs = int(kwargs.pop("jobs", workers or 1))
        with SLURMCluster(**kwargs) as cluster, Client(cluster) as client:
            cluster.scale(jobs=jobs)
            if progress is not None:
                progress.note(f"SLURM cluster, {jobs} jobs; dashboard at {client.dashboard_link}")
            yield _DaskExecutor(client, jobs, bool(execution.get("shared_filesystem", True)))
        return
    if isinstance(scheduler, str) and "://" in scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except OSError as exc:
            raise UserError(f"scheduler {scheduler}: cannot connect ({exc})") from None
        with client:
            n = len(client.scheduler_info().get("workers", {})) or 1
            if progress is not None:
                progress.note(f"connected to {scheduler} ({n} workers)")
            yield _DaskExecutor(client, n, bool(execution.get("shared_filesystem", False)))
        return
    raise UserError(
        f"scheduler {scheduler!r}: expected none (local cluster), 'serial', 'slurm' or an "
        "address like tcp://host:8786"
    )


# --------------------------------------------------------------------------- execution


def _check_out_dir(spec: SweepSpec, out: Path, resume: bool) -> None:
    record = out / "sweep.json"
    has_rows = bool(row_files(out))
    if has_rows and not resume:
        raise UserError(
            f"{out}: already holds sweep results",
            hint="pass resume=True to go on with them, or choose another out_dir",
            cli_hint="give --resume to go on with them, or choose another --out",
        )
    if record.is_file() and resume:
        try:
            old = json.loads(record.read_text()).get("fingerprint", {})
        except ValueError:
            old = {}
        new = spec.fingerprint()
        for key in new:
            if key in old and old[key] != _roundtrip(new[key]):
                raise UserError(
                    f"{record}: the stored sweep has a different {key} configuration; resume "
                    "needs the same run, model base, droplets and observables",
                    hint="choose another out_dir",
                    cli_hint="choose another --out",
                )


def _roundtrip(value: Any) -> Any:
    from activetissue.io.jsonio import json_clean

    return json.loads(json.dumps(json_clean(value)))


def _droplet_cached(path: Path) -> dict[str, Any] | None:
    if not path.is_file():
        return None
    from activetissue.io.trajectory import read_frame

    positions, radii, info = read_frame(path)
    return {"positions": positions, "radii": radii, "info": info}


def _save_droplet(path: Path, droplet: dict[str, Any]) -> None:
    from activetissue.io.trajectory import TrajectoryWriter, make_frame

    with atomic_path(path) as tmp, TrajectoryWriter(tmp) as w:
        w.append(
            make_frame(
                droplet["positions"], droplet["radii"], step=0, time=0.0, parameters=droplet["info"]
            )
        )


def execute_spec(
    spec: SweepSpec,
    out_dir: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = True,
    droplet_cache: str | Path | None = None,
    executor: Any = None,
    on_row: Callable[[Task, dict[str, Any]], None] | None = None,
) -> SweepSummary:
    """Run every missing row of ``spec`` into the store at ``out_dir``.

    Parameters
    ----------
    spec : SweepSpec
    out_dir : path-like
        The sweep's out dir (created).
    scheduler : str, optional
        ``"serial"``, ``"slurm"``, ``"local"`` or a scheduler address
        ``"tcp://host:8786"`` (see the module notes); None takes the sweep's
        ``[execution]`` table, else a local cluster.
    workers : int, optional
        Workers of the local cluster or SLURM jobs; None takes the sweep's
        ``[execution]`` table, else one worker per core.
    resume : bool
        Keep the rows already in ``out_dir`` and run only the missing ones (and the ones
        that ended in ``error``). Without it, an out dir with rows is refused.
    progress : bool
        Print runs done / total, failures and ETA on stderr.
    droplet_cache : path-like, optional
        Directory of prepared droplets (default ``out_dir/droplets``).
    executor : optional
        An executor from :func:`open_executor` to reuse (else one is opened and closed).
    on_row : callable(task, row), optional
        Called in this process as each run's row arrives (progress of a caller).

    Returns
    -------
    SweepSummary
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    _check_out_dir(spec, out, resume)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "sweep.json", {**spec.to_dict(), "fingerprint": spec.fingerprint()})
    tasks = spec.tasks()
    done = finished_keys(out) if resume else set()
    pending = [t for t in tasks if t.key not in done]
    summary = SweepSummary(out, total=len(tasks), skipped=len(tasks) - len(pending))
    report = _Progress(spec.name, len(tasks), summary.skipped, progress)
    if summary.skipped:
        report.note(f"resuming: {summary.skipped} of {len(tasks)} runs already in the store")
    if not pending:
        consolidate(out)
        summary.wall_time = time.perf_counter() - t0
        write_json(out / "progress.json", summary.to_dict())
        return summary
    cache = Path(droplet_cache) if droplet_cache is not None else out / "droplets"
    with contextlib.ExitStack() as stack:
        if executor is None:
            executor = stack.enter_context(
                open_executor(scheduler, workers, execution=spec.execution, progress=report)
            )
        summary.workers = executor.workers
        _run(executor, pending, out, cache, report, summary, spec, on_row)
    consolidate(out)
    summary.wall_time = time.perf_counter() - t0
    write_json(out / "progress.json", summary.to_dict())
    report.note(
        f"done: {summary.executed} runs in {_fmt_time(summary.wall_time)} "
        f"({summary.unstable} unstable, {summary.errors} failed); store {out}"
    )
    return summary


def _run(
    executor: Any,
    pending: list[Any],
    out: Path,
    cache: Path,
    report: _Progress,
    summary: SweepSummary,
    spec: SweepSpec,
    on_row: Callable[[Task, dict[str, Any]], None] | None = None,
) -> None:
    rows = rows_dir(out)
    rows.mkdir(parents=True, exist_ok=True)
    worker_rows = str(rows.resolve()) if executor.shared_filesystem else None
    traj_dir = str((out / "trajectories").resolve()) if spec.output.get("trajectories") else None
    droplet_futures: dict[str, Any] = {}
    to_cache: dict[Any, Path] = {}
    # Task keys are global on a shared scheduler: tag them with the out dir.
    token = f"{derive_seed(str(out.resolve())):016x}"[:8]
    for t in pending:
        src: DropletSource = t.droplet
        ident = json.dumps(src.identity(), sort_keys=True)
        if ident in droplet_futures:
            continue
        if src.path is not None:
            from activetissue.io.trajectory import read_frame

            positions, radii, _ = read_frame(src.path)
            droplet_futures[ident] = executor.put({"positions": positions, "radii": radii})
            continue
        cached = _droplet_cached(cache / src.name)
        if cached is not None:
            droplet_futures[ident] = executor.put(cached)
        else:
            fut = executor.submit(
                prepare_droplet_arrays,
                src.to_dict(),
                5,
                executor.threads,
                key=f"droplet-{src.name}-{token}",
            )
            droplet_futures[ident] = fut
            to_cache[fut] = cache / src.name
    row_futures: dict[Any, Any] = {}
    for t in pending:
        fut = executor.submit(
            run_task,
            t.to_dict(),
            droplet_futures[json.dumps(t.droplet.identity(), sort_keys=True)],
            worker_rows,
            executor.threads,
            traj_dir,
            key=f"run-{t.key}-{token}",
        )
        row_futures[fut] = t
    if to_cache:
        report.note(f"preparing {len(to_cache)} droplet(s), cached in {cache}")
    everything = [*to_cache, *row_futures]
    try:
        for fut, value, error in executor.as_completed(everything):
            if fut in to_cache:
                if error is None:
                    _save_droplet(to_cache[fut], value)
                else:
                    report.note(f"droplet {to_cache[fut].name} failed: {error}")
                continue
            task = row_futures[fut]
            if error is not None:
                row = base_row(task.to_dict())
                row.update(
                    status="error", stable=False, reason=f"{type(error).__name__}: {error}"[:500]
                )
                write_row(rows, row)
            else:
                row = value
                # The worker may not share this filesystem; writing again is harmless.
                if worker_rows is None or not (rows / f"{task.key}.parquet").is_file():
                    write_row(rows, row)
            status = row["status"]
            summary.executed += 1
            summary.ok += status == "ok"
            summary.unstable += status == "unstable"
            summary.errors += status == "error"
            report.update(status)
            if on_row is not None:
                on_row(task, row)
    except KeyboardInterrupt:
        executor.cancel(everything)
        report.note(f"interrupted: {summary.executed} new rows kept; resume with resume=True")
        raise


def run_sweep(
    sweep_toml: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = True,
    resolution: str | None = None,
) -> Path:
    """Run a sweep file into a result store.

    Parameters
    ----------
    sweep_toml : path-like
        The sweep (see :mod:`activetissue.sweep.spec` for the format).
    out_dir : path-like
        Out dir of the store (created): ``rows/``, ``results.parquet``, ``droplets/``, …
    scheduler : str, optional
        None: local cluster (one process per core, 127.0.0.1 only); ``"serial"``;
        ``"slurm"``; or a scheduler address ``"tcp://host:8786"``.
    workers : int, optional
        Workers of the local cluster (default one per core) or SLURM jobs.
    resume : bool
        Continue a killed or extended sweep: finished rows are kept and not run again.
    progress : bool
        Print progress (runs done / total, failures, ETA) on stderr.
    resolution : str, optional
        ``"coarse"`` or ``"full"``: overrides the file's ``resolution`` switch; None keeps
        the file's (``"coarse"`` if it has none).

    Returns
    -------
    Path
        The store: ``out_dir`` (read it with :func:`activetissue.sweep.store.read_store`).
    """
    spec = load_spec(sweep_toml, resolution=resolution)
    out = Path(out_dir)
    execute_spec(spec, out, scheduler=scheduler, workers=workers, resume=resume, progress=progress)
    with contextlib.suppress(OSError), atomic_path(out / "sweep.toml") as tmp:
        shutil.copyfile(sweep_toml, tmp)
    return out
