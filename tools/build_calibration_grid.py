"""Build the calibration grid that activetissue ships, from a finished sweep store.

    activetissue sweep examples/sweeps/readings/grid.toml --out grid --resume
    python tools/build_calibration_grid.py grid

writes ``src/activetissue/data/calibration-grid.parquet`` (``--out`` for another file): the
store's rows, each MSD and α₂ curve thinned to 48 lags, and a record of the reading, the
estimator of D, the run, the droplets, the seeds and the activetissue version that ran it
(:mod:`activetissue.sweep.calibration_grid`). It then checks the file as the test suite
does, and prints what it holds and what is wrong with it, if anything (exit status 1).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from activetissue.errors import UserError
from activetissue.sweep.calibration_grid import (
    CURVE_POINTS,
    GRID_DATA,
    build_calibration_grid,
    check_calibration_grid,
    load_calibration_grid,
)

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("store", help="a finished sweep's out dir")
    parser.add_argument(
        "--out",
        default=str(ROOT / "src" / "activetissue" / GRID_DATA),
        help=f"grid file to write (default: the package's {GRID_DATA})",
    )
    parser.add_argument(
        "--curve-points", type=int, default=CURVE_POINTS, help="lags kept of each curve"
    )
    args = parser.parse_args(argv)
    try:
        path = build_calibration_grid(args.store, args.out, curve_points=args.curve_points)
        grid = load_calibration_grid(path)
    except UserError as exc:
        print(f"build_calibration_grid: error: {exc}", file=sys.stderr)
        return 2
    r = grid.record
    axes = ", ".join(f"{k} {v[0]:g}-{v[-1]:g} ({len(v)})" for k, v in r["axes"].items())
    print(
        f"wrote {path} ({path.stat().st_size / 1024:.0f} kB): {r['points']} points × "
        f"{r['seeds']} seeds over {axes}; {r['run']['cells']} cells, {r['run']['duration']:g} "
        f"τ; reading {r['reading']}; D by {r['observables']['estimator']}; activetissue "
        f"{r['version']}"
    )
    problems = check_calibration_grid(grid)
    for problem in problems:
        print(f"  problem: {problem}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
