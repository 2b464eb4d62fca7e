"""Freshness and resume: when a stage, or a run a stage made, need not be done again.

* A stage's record is cached in ``DIR/<stage>/result.json`` with the options it ran under;
  :func:`cached_result` returns it when those options are the ones asked for and the stage
  succeeded.
* A stage that simulates into its own run folder asks whether the run's ``summary.json``
  records the options it wants: :func:`run_matches` for a complete tensiometer run,
  :func:`options_match` for the fusion; :func:`resumable` whether a run stopped before its
  end can go on from its checkpoint.
* A stage that sweeps (phase, sensitivity) keeps its runs in a sweep store,
  ``DIR/<stage>/runs-<digest>/`` (:func:`activetissue.reproduce.measure.store_dir`: one per
  run configuration, base model, droplets and seeds); a later run of the stage, forced or
  after a failure, takes the finished points from it
  (:func:`activetissue.sweep.store.finished_keys`) and runs only the others.
* A run analysed in place (``compression_runs``, ``fusion_run``) enters the options through
  :func:`file_stamp` (sizes and modification times), so a run that grew is analysed again.
* A stage that succeeded under other settings (another mode, preset, seed, size, or other
  runs analysed) is not replaced unless asked (:func:`settings_changed`); the stamps of
  the runs analysed and the γ handed to the fusion change between runs by design, and do
  not count.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from activetissue.io.jsonio import json_clean, write_json


def result_path(out: Path, stage: str) -> Path:
    """Where a stage's record is cached."""
    return out / stage / "result.json"


def cached_result(out: Path, stage: str, options: dict[str, Any]) -> dict[str, Any] | None:
    """The cached record of a stage that succeeded under ``options``, else None."""
    path = result_path(out, stage)
    cached = json.loads(path.read_text()) if path.is_file() else None
    if cached is None or cached.get("options") != json_clean(options):
        return None
    return cached if cached.get("status") == "ok" else None


VOLATILE = ("stamp", "stamps", "gamma_sim")
"""Options that change between runs of the same report (a growing run, a new γ)."""


def settings_changed(out: Path, stage: str, options: dict[str, Any]) -> str | None:
    """The first setting in which the stage's cached success differs from ``options``
    (``"mode"``), or None when there is no such record or it ran with these settings."""
    path = result_path(out, stage)
    cached = json.loads(path.read_text()) if path.is_file() else None
    if cached is None or cached.get("status") != "ok":
        return None
    made, want = cached.get("options") or {}, json_clean(options)
    for key in sorted(set(made) | set(want)):
        if key not in VOLATILE and made.get(key) != want.get(key):
            return key
    return None


def save_result(out: Path, stage: str, record: dict[str, Any]) -> dict[str, Any]:
    """Write a stage's record to its cache; return it as read back (plain JSON values)."""
    (out / stage).mkdir(parents=True, exist_ok=True)
    write_json(result_path(out, stage), record)
    return json.loads(json.dumps(json_clean(record)))


def run_summary(run_dir: Path) -> dict[str, Any] | None:
    """The ``summary.json`` of a run folder, or None when there is none yet."""
    path = run_dir / "summary.json"
    return json.loads(path.read_text()) if path.is_file() else None


def options_match(run_dir: Path, want: dict[str, Any]) -> bool:
    """Whether the run in ``run_dir`` has a summary whose ``options`` hold every value of
    ``want``."""
    summary = run_summary(run_dir)
    if summary is None:
        return False
    made = summary.get("options", {})
    return all(made.get(k) == v for k, v in want.items())


def run_matches(run_dir: Path, want: dict[str, Any]) -> bool:
    """Whether ``run_dir`` holds a complete tensiometer run with the ``seed``, ``hold_time``,
    ``cells`` (of the droplet) and ``closing`` (default ``"both"``) of ``want``."""
    summary = run_summary(run_dir)
    if summary is None:
        return False
    options = summary.get("options", {})
    return (
        summary.get("status") == "complete"
        and summary.get("seed") == want["seed"]
        and options.get("hold_time") == want["hold_time"]
        and summary.get("droplet", {}).get("cells") == want["cells"]
        # A record without ``closing`` closed only the top plate: not the options asked.
        and options.get("closing", "top") == want.get("closing", "both")
    )


def resumable(run_dir: Path) -> bool:
    """Whether a run stopped before its end (a checkpoint, no summary) can go on."""
    return (run_dir / "checkpoint.npz").is_file() and not (run_dir / "summary.json").is_file()


def file_stamp(run_dir: Path) -> dict[str, Any]:
    """Size and modification time of the files a stage reads (a running fusion grows)."""
    out = {}
    for name in ("aspect_ratio.csv", "force.csv", "summary.json"):
        path = run_dir / name
        if path.is_file():
            status = path.stat()
            out[name] = [status.st_size, int(status.st_mtime)]
    return out
