"""The result store of a sweep: one Parquet file per finished run, consolidated on read.

Layout of a sweep's out dir::

    sweep.json        the resolved sweep (what was asked), written before any run
    sweep.toml        a copy of the sweep file
    rows/<key>.parquet one row per finished (point, replicate), written atomically
    droplets/         prepared droplets (GSD), reused by later runs and resumes
    trajectories/     GSD trajectories, only when ``output.trajectories = true``
    results.parquet   all rows, consolidated at the end of a sweep (a cache: rows/ is the truth)
    progress.json     counts of the last execution

Why one file per row: a row is written with a temporary file and :func:`os.replace` as soon as
its run finishes, so a sweep killed at any moment keeps every finished row and never leaves a
half-written one; resuming reads the keys of the rows present and runs only the others.

Each row holds the run's key, point index, replicate, seed, status (``ok``, ``unstable``:
the run blew up, with the step and reason; ``error``: an exception, with its message), the
observables (D in R²/τ and α by the sweep's estimator with the lags it read, the paper's
window D and α beside them, t_c in τ, τ* = D t_c / R², φ, the largest and mean overlap in R,
contacts per cell), the wall time (s), the package version, the run configuration, the full
model parameters (one ``model.<key>`` column each, and all of them with the seed and run
configuration as JSON in ``parameters``) and a log-spaced sample of the MSD and α₂ curves.
"""

from __future__ import annotations

import json
import math
from dataclasses import fields
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_path
from activetissue.model.parameters import ModelParameters

STATUSES = ("ok", "unstable", "error")
FINISHED = ("ok", "unstable")
"""Statuses that count as done for ``resume`` (an ``error`` row is run again)."""

_MODEL_FIELDS = [(f.name, f.type) for f in fields(ModelParameters)]


def _model_type(name: str) -> pa.DataType:
    default = getattr(ModelParameters(), name)
    return pa.string() if isinstance(default, str) else pa.float64()


ROW_SCHEMA = pa.schema(
    [
        ("key", pa.string()),
        ("sweep", pa.string()),
        ("point", pa.int64()),
        ("replicate", pa.int64()),
        ("seed", pa.int64()),
        ("status", pa.string()),
        ("stable", pa.bool_()),
        ("unstable_step", pa.int64()),
        ("reason", pa.string()),
        ("D", pa.float64()),
        ("alpha", pa.float64()),
        ("t_c", pa.float64()),
        ("tau_star", pa.float64()),
        ("phi", pa.float64()),
        ("phi_error", pa.float64()),
        ("max_overlap", pa.float64()),
        ("mean_overlap", pa.float64()),
        ("contacts_per_cell", pa.float64()),
        ("alpha2_max", pa.float64()),
        ("D_upper_bound", pa.float64()),
        ("D_lag_min", pa.float64()),
        ("D_lag_max", pa.float64()),
        ("D_paper", pa.float64()),
        ("alpha_paper", pa.float64()),
        ("D_resolved", pa.bool_()),
        ("t_c_resolved", pa.bool_()),
        ("clusters", pa.float64()),
        ("largest_cluster", pa.float64()),
        ("detached", pa.float64()),
        ("wall_time", pa.float64()),
        ("cells", pa.int64()),
        ("dt", pa.float64()),
        ("steps", pa.int64()),
        ("transient", pa.float64()),
        ("duration", pa.float64()),
        ("output_interval", pa.float64()),
        ("droplet", pa.string()),
        ("sweep_seed", pa.int64()),
        ("version", pa.string()),
        ("parameters", pa.string()),
        *[(f"model.{name}", _model_type(name)) for name, _ in _MODEL_FIELDS],
        ("curve_lag", pa.list_(pa.float64())),
        ("curve_msd", pa.list_(pa.float64())),
        ("curve_alpha2", pa.list_(pa.float64())),
    ]
)
"""Columns of a row, in order (times in τ, lengths in R)."""

OBSERVABLE_COLUMNS = (
    "D",
    "alpha",
    "t_c",
    "tau_star",
    "phi",
    "phi_error",
    "max_overlap",
    "mean_overlap",
    "contacts_per_cell",
    "alpha2_max",
    "D_upper_bound",
    "D_lag_min",
    "D_lag_max",
    "D_paper",
    "alpha_paper",
    "clusters",
    "largest_cluster",
    "detached",
)


def empty_row() -> dict[str, Any]:
    """A row with every column at its missing value (NaN, -1, "", [])."""
    row: dict[str, Any] = {}
    for f in ROW_SCHEMA:
        if pa.types.is_floating(f.type):
            row[f.name] = math.nan
        elif pa.types.is_integer(f.type):
            row[f.name] = -1
        elif pa.types.is_boolean(f.type):
            row[f.name] = False
        elif pa.types.is_list(f.type):
            row[f.name] = []
        else:
            row[f.name] = ""
    return row


def _value(v: Any, typ: pa.DataType) -> Any:
    if v is None:
        return math.nan if pa.types.is_floating(typ) else None
    if pa.types.is_list(typ):
        return [float(x) for x in v]
    if pa.types.is_floating(typ):
        return float(v)
    if pa.types.is_integer(typ):
        return int(v)
    if pa.types.is_boolean(typ):
        return bool(v)
    return str(v)


def row_table(rows: list[dict[str, Any]]) -> pa.Table:
    """A table of rows with the store's schema (missing columns filled, extras refused)."""
    for row in rows:
        extra = set(row) - set(ROW_SCHEMA.names)
        if extra:
            raise ValueError(f"row has unknown columns: {sorted(extra)}")
    base = empty_row()
    arrays = {f.name: [_value({**base, **row}[f.name], f.type) for row in rows] for f in ROW_SCHEMA}
    return pa.table(arrays, schema=ROW_SCHEMA)


def rows_dir(out_dir: str | Path) -> Path:
    return Path(out_dir) / "rows"


def write_row(directory: str | Path, row: dict[str, Any]) -> Path:
    """Write one row as ``directory/<key>.parquet``, atomically (temporary file + rename)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    key = str(row["key"])
    target = d / f"{key}.parquet"
    with atomic_path(target) as tmp:
        pq.write_table(row_table([row]), tmp)
    return target


def row_files(out_dir: str | Path) -> list[Path]:
    """The finished row files of a sweep (temporary files of killed writers are ignored)."""
    d = rows_dir(out_dir)
    return sorted(d.glob("*.parquet")) if d.is_dir() else []


def finished_keys(out_dir: str | Path, statuses: tuple[str, ...] = FINISHED) -> set[str]:
    """Keys of the rows present whose status is in ``statuses``."""
    keys = set()
    for f in row_files(out_dir):
        t = pq.read_table(f, columns=["key", "status"])
        for key, status in zip(t["key"].to_pylist(), t["status"].to_pylist(), strict=True):
            if status in statuses:
                keys.add(key)
    return keys


def read_store(path: str | Path) -> pd.DataFrame:
    """All rows of a sweep as a DataFrame, sorted by point and replicate.

    Parameters
    ----------
    path : path-like
        A sweep's out dir (its ``rows/`` are read, the source of truth), a ``rows/`` folder,
        or a consolidated ``results.parquet``.
    """
    p = Path(path)
    if p.is_file():
        try:
            table = pq.read_table(p)
        except Exception as exc:  # pyarrow raises several types for a bad file
            raise UserError(f"{p}: not a readable result store ({exc})") from None
    else:
        files = sorted(p.glob("*.parquet")) if p.name == "rows" else row_files(p)
        if not files:
            if not p.exists():
                raise UserError(f"{p}: no such sweep directory")
            raise UserError(f"{p}: no finished rows (not a sweep out dir, or nothing ran yet)")
        table = pa.concat_tables([pq.read_table(f, schema=ROW_SCHEMA) for f in files])
    df = table.to_pandas()
    return df.sort_values(["point", "replicate", "key"], kind="stable").reset_index(drop=True)


def consolidate(out_dir: str | Path) -> Path:
    """Write every row of ``out_dir/rows`` to ``out_dir/results.parquet`` (atomic)."""
    out = Path(out_dir)
    df = read_store(out)
    target = out / "results.parquet"
    with atomic_path(target) as tmp:
        pq.write_table(pa.Table.from_pandas(df, schema=ROW_SCHEMA, preserve_index=False), tmp)
    return target


def row_parameters(row: pd.Series | dict[str, Any]) -> dict[str, Any]:
    """The full record (model parameters, seed, run configuration) of a stored row."""
    return json.loads(row["parameters"])


def store_observables(df: Any) -> dict[str, Any]:
    """How a store's runs were measured: its ``[observables]`` table, as recorded per row.

    A store written before the diffusive estimator records none: its D is the paper's
    window's (``estimator = "paper"``).
    """
    if len(df) == 0:
        return {"estimator": "paper"}
    obs = json.loads(df["parameters"].iloc[0]).get("observables", {})
    return {"estimator": "paper", **obs}
