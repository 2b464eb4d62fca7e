"""Measure the readings' evidence runs from their trajectories into small result files.

Each sweep of ``examples/sweeps/readings/`` keeps its runs' GSD trajectories
(``output.trajectories = true``). This script analyses them with both estimators of D and
writes what the page of evidence (docs/reproduction.md) is generated from:

* ``runs.csv``: one row per run: the sweep, key, replicate, seed, model parameters, dt,
  cells and length; the diffusive D (R²/τ; empty where not resolved, with the reason and
  the upper bound), its lags and α; t_c (τ), τ* and φ; the paper's 80–90 % window D and α
  on the whole run and on its first 500, 1,500 and 3,000 τ (the run-length dependence of
  the paper's recipe), and the diffusive D on the same lengths; the ratio of the MSD from
  the second half's time origins to the first's (ageing); the droplet's radius of gyration
  at the start and end; wall time;
* ``curves.csv``: the MSD (R²) and α₂ of every run at about 120 log-spaced lags (τ).

Rows of runs already in ``runs.csv`` are kept (``--force`` measures them again), so the
script can be rerun as sweeps grow. With ``--stores DIR`` each sweep's store is also
written again under ``DIR/<sweep>/``, its rows measured by today's observables (the
diffusive window), for ``activetissue calibrate --sweep``.

    python tools/readings_evidence.py out/readings/paper_point out/readings/grid \\
        --out docs/data/evidence --stores out/readings/measured
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue.analysis.dynamics import gyration_squared
from activetissue.analysis.glassy import GlassyDynamics
from activetissue.io.jsonio import atomic_write
from activetissue.io.tracks import tracks_from_frames
from activetissue.io.trajectory import read_trajectory
from activetissue.sweep.observables import measure
from activetissue.sweep.store import ROW_SCHEMA, read_store, write_row

PAPER_LENGTHS = (500.0, 1500.0, 3000.0)
"""Run lengths (τ, after the transient) at which the paper's recipe is also read."""
MODEL_COLUMNS = ("xi_normalization", "active_force", "persistence_time", "adhesion")


def _frames(path: Path, transient: float) -> tuple[np.ndarray, np.ndarray]:
    traj = read_trajectory(path)
    times = np.asarray(traj.times, dtype=np.float64)
    keep = times >= times[0] + transient - 1e-9
    frames = np.asarray(traj.positions, dtype=np.float64)[keep]
    return frames, times[keep] - times[keep][0]


def _glassy(frames: np.ndarray, times: np.ndarray, **kw: Any) -> GlassyDynamics:
    return GlassyDynamics(radius=1.0, remove_rotation=True, **kw).compute(
        tracks_from_frames(frames, times)
    )


def measure_run(
    path: Path, transient: float, lengths: tuple[float, ...] = PAPER_LENGTHS
) -> tuple[dict[str, Any], pd.DataFrame]:
    """The evidence row and curves of one run's trajectory (the recipes read again on the
    first ``lengths`` τ)."""
    frames, times = _frames(path, transient)
    gd = _glassy(frames, times)
    s = gd.summary
    row: dict[str, Any] = {
        "analysed": float(times[-1]),
        "D": gd.D if gd.resolved.D else math.nan,
        "D_reason": s["D"].get("reason", ""),
        "D_upper_bound": gd.window.upper_bound,
        "D_lag_min": gd.window.lag_min,
        "D_lag_max": gd.window.lag_max,
        "alpha": gd.alpha if gd.resolved.D else math.nan,
        "t_c": gd.t_c,
        "t_c_resolved": gd.resolved.t_c,
        "tau_star": gd.tau_star if gd.resolved.tau_star else math.nan,
        "alpha2_max": gd.alpha2_max,
        "D_paper": gd.D_paper,
        "alpha_paper": gd.alpha_paper,
        "aging_lag": gd.stationarity["lag"],
        "aging_ratio": gd.stationarity["ratio"],
        "rg_start": math.sqrt(gyration_squared(np.transpose(frames[:50], (1, 0, 2)))),
        "rg_end": math.sqrt(gyration_squared(np.transpose(frames[-50:], (1, 0, 2)))),
    }
    for length in lengths:
        n = int(np.searchsorted(times, length, side="right"))
        tag = f"{int(length)}"
        if n < len(times):
            short = _glassy(frames[:n], times[:n], estimator="paper")
            row[f"D_paper_{tag}"] = short.D_paper
            row[f"alpha_paper_{tag}"] = short.alpha_paper
            row[f"D_{tag}"] = _diffusive_d(frames[:n], times[:n])
        else:
            row[f"D_paper_{tag}"] = row[f"alpha_paper_{tag}"] = row[f"D_{tag}"] = math.nan
    res = gd.msd_result
    idx = np.unique(np.round(np.geomspace(1, len(res.lag) - 1, 120)).astype(int))
    curves = pd.DataFrame({"lag": res.lag[idx], "msd": res.msd[idx], "alpha2": res.alpha2[idx]})
    return row, curves


def _diffusive_d(frames: np.ndarray, times: np.ndarray) -> float:
    gd = _glassy(frames, times)
    return gd.D if gd.resolved.D else math.nan


def _remeasure(store: Path, out: Path, old: pd.Series, path: Path) -> None:
    """Write ``old``'s row under ``out/rows/`` with its observables measured again."""
    target = out / "rows" / f"{old['key']}.parquet"
    if target.is_file():
        return
    # Today's observables, with the estimator named: a store without one reads as measured
    # by the paper's window (activetissue.sweep.store.store_observables).
    record = json.loads((store / "sweep.json").read_text())
    config = {"estimator": "diffusive", **record["observables"]}
    if not (out / "sweep.json").is_file():
        out.mkdir(parents=True, exist_ok=True)
        record["observables"] = config
        text = json.dumps(record, indent=2)
        atomic_write(out / "sweep.json", lambda fh, t=text: fh.write(t))
        if (store / "sweep.toml").is_file():
            text = (store / "sweep.toml").read_text()
            atomic_write(out / "sweep.toml", lambda fh, t=text: fh.write(t))
    traj = read_trajectory(path)
    times = np.asarray(traj.times, dtype=np.float64)
    obs = measure(np.asarray(traj.positions, np.float64), times - times[0], traj.radii, config)
    row = {k: old[k] for k in ROW_SCHEMA.names if k in old.index and k not in obs}
    row.update(obs)
    parameters = json.loads(row["parameters"])
    parameters["observables"] = config
    row["parameters"] = json.dumps(parameters)
    for k, v in list(row.items()):
        if isinstance(v, np.ndarray):
            row[k] = v.tolist()
    write_row(out / "rows", row)


def _write(
    runs_path: Path,
    curves_path: Path,
    old: pd.DataFrame | None,
    old_curves: pd.DataFrame | None,
    rows: list[dict[str, Any]],
    curves: list[pd.DataFrame],
) -> pd.DataFrame:
    """Write every row so far (after each run, so that an interrupted pass keeps its work)."""
    new_runs = pd.DataFrame(rows)
    all_runs = pd.concat(
        [x for x in (old, new_runs) if x is not None and len(x)], ignore_index=True
    )
    all_curves = pd.concat(
        [x for x in (old_curves, *curves) if x is not None and len(x)], ignore_index=True
    )
    all_runs = all_runs.sort_values(["sweep", "point", "replicate"], kind="stable")
    runs_text = all_runs.to_csv(index=False, float_format="%.6g")
    curves_text = all_curves.to_csv(index=False, float_format="%.5g")
    atomic_write(runs_path, lambda fh: fh.write(runs_text))
    atomic_write(curves_path, lambda fh: fh.write(curves_text))
    return all_runs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweeps", nargs="+", type=Path, help="sweep out dirs with trajectories/")
    ap.add_argument("--out", type=Path, required=True, help="folder of runs.csv, curves.csv")
    ap.add_argument("--force", action="store_true", help="measure runs already measured")
    ap.add_argument("--stores", type=Path, help="write the stores again, measured, here")
    ap.add_argument(
        "--lengths",
        type=float,
        nargs="*",
        default=list(PAPER_LENGTHS),
        help="run lengths (τ) at which the recipes are read again (none: only the whole run)",
    )
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    runs_path, curves_path = args.out / "runs.csv", args.out / "curves.csv"
    old = pd.read_csv(runs_path) if runs_path.is_file() and not args.force else None
    old_curves = pd.read_csv(curves_path) if old is not None and curves_path.is_file() else None
    done = set(old["key"]) if old is not None else set()
    rows, curves = [], []
    for store in args.sweeps:
        df = read_store(store)
        sweep = json.loads((store / "sweep.json").read_text())
        for _, r in df[df["status"] == "ok"].iterrows():
            path = store / "trajectories" / f"{r['key']}.gsd"
            if not path.is_file():
                print(f"{store.name}/{r['key']}: no trajectory, skipped", file=sys.stderr)
                continue
            if args.stores is not None:
                _remeasure(store, args.stores / sweep["name"], r, path)
            if r["key"] in done:
                continue
            row, curve = measure_run(path, 0.0, tuple(args.lengths))
            row = {
                "sweep": sweep["name"],
                "key": r["key"],
                "point": int(r["point"]),
                "replicate": int(r["replicate"]),
                "seed": int(r["seed"]),
                **{k: r[f"model.{k}"] for k in MODEL_COLUMNS},
                "dt": float(r["dt"]),
                "cells": int(r["cells"]),
                "duration": float(r["duration"] - r["transient"]),
                "phi": float(r["phi"]),
                "clusters": float(r["clusters"]),
                "detached": float(r["detached"]),
                **row,
                "wall_time": float(r["wall_time"]),
                "version": r["version"],
            }
            rows.append(row)
            curve.insert(0, "key", r["key"])
            curves.append(curve)
            _write(runs_path, curves_path, old, old_curves, rows, curves)
            print(
                f"{sweep['name']} {r['key']}: D {row['D']:.3g} ({row['D_reason'] or 'resolved'}) "
                f"paper {row['D_paper']:.3g}",
                file=sys.stderr,
            )
    total = len(old) if old is not None else 0
    print(f"{len(rows)} runs measured, {total + len(rows)} in {runs_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
