"""The calibration grid shipped with activetissue: a sweep's rows, compact, with its record.

``activetissue calibrate`` without ``--sweep`` matches a tissue on this grid, so that a
calibration takes seconds on a fresh install. It is an ordinary sweep store, consolidated
into one Parquet file (``data/calibration-grid.parquet``) with each row's MSD and α₂ curves
thinned to :data:`CURVE_POINTS` lags (for the calibration's figure), and a record in the
file's metadata (:func:`grid_record`): the model reading, the estimator of D and its
window, the run (cells, dt, length, transient, frames), the droplets (prepared from seeds,
so that ``--refine`` prepares them again), the sweep as it was resolved, the seeds per
point and the activetissue version that ran it.

Rebuilding it is one sweep and one command::

    activetissue sweep examples/sweeps/readings/grid.toml --out grid --resume
    python tools/build_calibration_grid.py grid        # writes the package's data file

:func:`check_calibration_grid` says what is wrong with a grid (its rows against its record,
its record against the package's default reading and estimator); the test suite runs it
on the shipped file.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_path
from activetissue.sweep.store import ROW_SCHEMA, read_store, store_observables

GRID_DATA = "data/calibration-grid.parquet"
"""Where the shipped grid lives in the package."""
METADATA_KEY = b"activetissue.calibration_grid"
"""The Parquet metadata key of the grid's record."""
FORMAT = 1
"""The version of the grid's record (a later version may add keys)."""
CURVE_POINTS = 48
"""Lags kept of each row's MSD and α₂ curves."""
READING_KEYS = ("active_scope", "ring_point", "xi_normalization", "renewal", "contact_law")
"""The model keys that make the reading a grid is run under."""
BUILD_COMMAND = "python tools/build_calibration_grid.py STORE"
REBUILD = (
    "activetissue sweep examples/sweeps/readings/grid.toml --out STORE --resume, then "
    + BUILD_COMMAND
)
"""How the shipped grid is made again (its record and the messages say it)."""


@dataclass(frozen=True)
class CalibrationGrid:
    """A compact calibration grid: its rows (a sweep store's) and its record.

    Attributes
    ----------
    rows : DataFrame
        One row per (point, seed), the columns of
        :data:`activetissue.sweep.store.ROW_SCHEMA` (curves thinned).
    record : dict
        :func:`grid_record`: reading, estimator, run, droplets, sweep, seeds, versions.
    path : str
        Where it was read from (``"shipped"`` for the package's own).
    sha256 : str
        The file's SHA-256 digest.
    """

    rows: pd.DataFrame
    record: dict[str, Any]
    path: str
    sha256: str

    @property
    def reading(self) -> dict[str, Any]:
        """The model reading its runs were made under."""
        return dict(self.record["reading"])

    def describe(self) -> dict[str, Any]:
        """What a calibration records of the grid it used (no machine paths)."""
        r = self.record
        return {
            "grid": "shipped" if self.path == "shipped" else Path(self.path).name,
            "sha256": self.sha256,
            "source": r.get("source"),
            "reading": r["reading"],
            "estimator": r["observables"].get("estimator"),
            "cells": r["run"].get("cells"),
            "duration": r["run"].get("duration"),
            "seeds": r.get("seeds"),
            "points": r.get("points"),
            "axes": r.get("axes"),
            "version": r.get("version"),
        }


def _thin(values: Any, keep: np.ndarray) -> list[float]:
    v = np.asarray(values, dtype=float)
    return v[keep[keep < len(v)]].tolist()


def thin_curves(rows: pd.DataFrame, points: int = CURVE_POINTS) -> pd.DataFrame:
    """The rows with each curve cut to at most ``points`` lags, spread in log lag."""
    out = rows.copy()
    lags, msds, a2s = [], [], []
    for lag, msd, a2 in zip(out["curve_lag"], out["curve_msd"], out["curve_alpha2"], strict=True):
        n = len(lag)
        if n <= points:
            keep = np.arange(n)
        else:
            keep = np.unique(np.round(np.geomspace(1, n, points)).astype(int) - 1)
        lags.append(_thin(lag, keep))
        msds.append(_thin(msd, keep))
        a2s.append(_thin(a2, keep))
    out["curve_lag"], out["curve_msd"], out["curve_alpha2"] = lags, msds, a2s
    return out


def _one(rows: pd.DataFrame, column: str, what: str) -> Any:
    values = rows[column].unique()
    if len(values) != 1:
        raise UserError(f"{what}: the store's rows differ in {column} ({sorted(map(str, values))})")
    v = values[0]
    return v.item() if hasattr(v, "item") else v


def grid_record(rows: pd.DataFrame, sweep: dict[str, Any], source: str) -> dict[str, Any]:
    """The record of a grid built from a store's ``rows`` and its ``sweep.json``.

    Raises
    ------
    UserError
        Rows of several readings, estimators or run configurations, or droplets that are
        files (a grid's droplets are prepared from seeds, so ``--refine`` can prepare them
        again wherever it runs).
    """
    from activetissue import __version__
    from activetissue.sweep.phase import varying_parameters

    what = f"{source}"
    drops = sweep.get("droplets") or []
    if not drops or any(d.get("path") for d in drops):
        raise UserError(
            f"{what}: the sweep's droplets are files; a calibration grid's must be prepared "
            "from seeds ([droplet] seeds = [...]) so that --refine can prepare them again"
        )
    reading = {k: _one(rows, f"model.{k}", what) for k in READING_KEYS}
    measured = {
        json.dumps(json.loads(t).get("observables", {}), sort_keys=True) for t in rows["parameters"]
    }
    if len(measured) != 1:
        raise UserError(f"{what}: the store's rows were measured in different ways")
    observables = store_observables(rows)
    run = {
        "cells": int(_one(rows, "cells", what)),
        "dt": float(_one(rows, "dt", what)),
        "steps": int(_one(rows, "steps", what)),
        "duration": float(_one(rows, "duration", what)),
        "transient": float(_one(rows, "transient", what)),
        "output_interval": float(_one(rows, "output_interval", what)),
    }
    axes = varying_parameters(rows)
    fixed = {
        c[len("model.") :]: _one(rows, c, what)
        for c in rows.columns
        if c.startswith("model.") and c[len("model.") :] not in axes
    }
    per_point = rows.groupby("point").size()
    versions = sorted({str(v) for v in rows["version"]})
    return {
        "format": FORMAT,
        "source": source,
        "reading": reading,
        "observables": observables,
        "run": run,
        "axes": {a: sorted(float(v) for v in rows[f"model.{a}"].unique()) for a in axes},
        "fixed": fixed,
        "points": int(rows["point"].nunique()),
        "rows": len(rows),
        "seeds": int(per_point.min()),
        "statuses": {str(k): int(v) for k, v in rows["status"].value_counts().items()},
        "version": versions[0] if len(versions) == 1 else versions,
        "built_by": __version__,
        "curve_points": CURVE_POINTS,
        "sweep": sweep,
        "rebuild": REBUILD,
    }


def build_calibration_grid(
    store: str | Path, out: str | Path, *, curve_points: int = CURVE_POINTS
) -> Path:
    """Consolidate a finished sweep store into a compact calibration grid file.

    Parameters
    ----------
    store : path-like
        A sweep's out dir (its ``rows/`` and ``sweep.json``). Rows that ended in ``error``
        are left out (a run to make again, not a result).
    out : path-like
        The grid file to write (Parquet; written to a temporary file and renamed).
    curve_points : int
        Lags kept of each MSD and α₂ curve.

    Returns
    -------
    Path
        ``out``.
    """
    d = Path(store)
    record_path = d / "sweep.json"
    if not record_path.is_file():
        raise UserError(f"{d}: no sweep.json (not a sweep out dir)")
    sweep = json.loads(record_path.read_text())
    rows = read_store(d)
    rows = rows[rows["status"] != "error"].reset_index(drop=True)
    if rows.empty:
        raise UserError(f"{d}: no finished rows")
    rows = thin_curves(rows, curve_points)
    record = grid_record(rows, sweep, source=str(sweep.get("name") or d.name))
    record["curve_points"] = curve_points
    table = pa.Table.from_pandas(rows, schema=ROW_SCHEMA, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[METADATA_KEY] = json.dumps(record, sort_keys=True, default=str).encode()
    table = table.replace_schema_metadata(meta)
    target = Path(out)
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as tmp:
        pq.write_table(table, tmp, compression="zstd")
    return target


def shipped_grid() -> Path | None:
    """The package's grid file, or None when this installation has none."""
    ref = resources.files("activetissue").joinpath(GRID_DATA)
    path = Path(str(ref))
    return path if path.is_file() else None


def load_calibration_grid(path: str | Path | None = None) -> CalibrationGrid:
    """Read a calibration grid: the shipped one (``path=None``) or a file built by
    :func:`build_calibration_grid`.

    Raises
    ------
    UserError
        No grid shipped (with how to build one or what to give instead), a missing file, a
        file that is not a calibration grid.
    """
    if path is None:
        found = shipped_grid()
        if found is None:
            raise UserError(
                f"no calibration grid is installed with activetissue ({GRID_DATA}): give "
                f"--sweep DIR (a finished sweep) or --grid FILE, or build the grid ({REBUILD})"
            )
        where, name = found, "shipped"
    else:
        where, name = Path(path), str(path)
        if not where.is_file():
            raise UserError(f"--grid {path}: no such file")
    raw = where.read_bytes()
    try:
        table = pq.read_table(where)
    except Exception as exc:  # pyarrow raises several types for a bad file
        raise UserError(f"{name}: not a calibration grid ({exc})") from None
    meta = (table.schema.metadata or {}).get(METADATA_KEY)
    if meta is None:
        raise UserError(
            f"{name}: not a calibration grid (no record; build it with {BUILD_COMMAND})"
        )
    record = json.loads(meta)
    if int(record.get("format", 0)) > FORMAT:
        raise UserError(f"{name}: written by a later activetissue (format {record['format']})")
    rows = table.to_pandas()
    rows = rows.sort_values(["point", "replicate", "key"], kind="stable").reset_index(drop=True)
    return CalibrationGrid(rows, record, name, hashlib.sha256(raw).hexdigest())


def default_reading() -> dict[str, Any]:
    """The package's default reading (:class:`~activetissue.model.parameters.ModelParameters`)."""
    from activetissue.model.parameters import ModelParameters

    m = ModelParameters()
    return {k: getattr(m, k) for k in READING_KEYS}


def default_estimator() -> str:
    """The estimator of D that a sweep uses unless told otherwise."""
    from activetissue.sweep.spec import spec_from_dict

    spec = spec_from_dict({"run": {"cells": 2, "duration": 100.0}, "points": [{}]})
    return str(spec.observables["estimator"])


def check_calibration_grid(grid: CalibrationGrid) -> list[str]:
    """What is wrong with a grid, in words (empty: nothing).

    * every row was run under the recorded reading, measured with the recorded estimator
      and run configuration, by the recorded activetissue version;
    * the recorded reading is the package's default, the estimator its default, and the
      version the package's (a grid run by another version is run again on this one);
    * it has points on the fluid side of the jamming line (D above the paper's
      1e-4 R²/τ), and at least two seeds per point (the seeds' scatter is part of the
      fit's error).
    """
    from activetissue import __version__
    from activetissue.sweep.phase import DEFAULT_CONSTRAINTS

    r, rows = grid.record, grid.rows
    problems = []
    for key, want in r["reading"].items():
        got = set(map(str, rows[f"model.{key}"].unique()))
        if got != {str(want)}:
            problems.append(f"rows run under {key} = {sorted(got)}, recorded {want!r}")
    if store_observables(rows) != r["observables"]:
        problems.append("the rows' observables differ from the recorded ones")
    for key, want in r["run"].items():
        got = set(rows[key].unique().tolist())
        if len(got) != 1 or not math.isclose(float(next(iter(got))), float(want)):
            problems.append(f"rows with run {key} = {sorted(got)}, recorded {want!r}")
    versions = sorted({str(v) for v in rows["version"]})
    recorded = r.get("version")
    if versions != (recorded if isinstance(recorded, list) else [recorded]):
        problems.append(f"rows run by activetissue {versions}, recorded {recorded!r}")
    if recorded != __version__:
        problems.append(f"run by activetissue {recorded!r}, this is {__version__}: rebuild it")
    default = default_reading()
    for key, want in default.items():
        if r["reading"].get(key) != want:
            problems.append(
                f"reading {key} = {r['reading'].get(key)!r}, but the package's default is {want!r}"
            )
    estimator = default_estimator()
    if r["observables"].get("estimator") != estimator:
        problems.append(
            f"D read by {r['observables'].get('estimator')!r}, the package's default is "
            f"{estimator!r}"
        )
    ok = rows[rows["status"] == "ok"]
    d = ok.groupby("point")["D"].mean()
    d_min = DEFAULT_CONSTRAINTS["D_min"]
    if not (d > d_min).any():
        problems.append(f"no point on the fluid side of the jamming line (D > {d_min:g})")
    if r.get("seeds", 0) < 2:
        problems.append(f"{r.get('seeds')} seed per point (need 2 or more for the seeds' error)")
    return problems
