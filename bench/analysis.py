"""Benchmark of the analysis: MSD + α₂ for all lags, and g(r), beside freud and trackpy.

Run ``python bench/analysis.py`` (``--quick`` for a smaller run). Each timing is the best of
``--repeat`` runs after one warm-up (numba kernels compiled or loaded from cache). Results
are printed as a Markdown table, the form used in docs/performance.md.

* MSD + α₂: :func:`activetissue.analysis.msd.mean_squared_displacement` (float64, every
  lag, MSD and ⟨Δr⁴⟩ in one pass), without gaps and with 5 % of frames missing at random,
  centre-of-mass drift removal on. freud's ``MSD(mode="window")`` computes the MSD alone,
  without gaps or drift removal, in float32. trackpy's ``emsd`` (MSD alone, float64) is run
  on a subset of tracks because it loops over tracks in Python; the time is scaled up.
* g(r): :func:`activetissue.analysis.structure.pair_correlation` (edge-corrected) of points
  uniform in a ball at unit number density, r_max = 5, 100 bins; freud's ``density.RDF``
  (no edge correction, needs a box) beside it.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
import warnings

import numpy as np

from activetissue.analysis.msd import mean_squared_displacement
from activetissue.analysis.structure import pair_correlation


def best_of(fn, repeat: int) -> float:
    fn()  # warm-up: compile / load numba kernels, fill caches
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def walks(n_tracks: int, n_frames: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(size=(n_tracks, n_frames, 3)), axis=1)


def bench_msd(n_tracks: int, n_frames: int, repeat: int, trackpy_tracks: int) -> dict:
    pos = walks(n_tracks, n_frames)
    gappy = pos.copy()
    gappy[np.random.default_rng(1).random((n_tracks, n_frames)) < 0.05] = np.nan
    row = {"case": f"{n_tracks:,} tracks × {n_frames:,} frames"}
    row["ours"] = best_of(lambda: mean_squared_displacement(pos), repeat)
    row["ours, gaps"] = best_of(lambda: mean_squared_displacement(gappy), repeat)
    try:
        import freud

        frames_first = np.ascontiguousarray(np.transpose(pos, (1, 0, 2)))
        row["freud"] = best_of(lambda: freud.msd.MSD(mode="window").compute(frames_first), repeat)
    except ImportError:
        row["freud"] = float("nan")
    try:
        import pandas as pd
        import trackpy

        sub = pos[:trackpy_tracks]
        table = pd.DataFrame(
            {
                "particle": np.repeat(np.arange(len(sub)), n_frames),
                "frame": np.tile(np.arange(n_frames), len(sub)),
                "x": sub[..., 0].ravel(),
                "y": sub[..., 1].ravel(),
                "z": sub[..., 2].ravel(),
            }
        )

        def run_trackpy():
            trackpy.emsd(table, mpp=1, fps=1, max_lagtime=n_frames - 1, pos_columns=["x", "y", "z"])

        start = time.perf_counter()
        run_trackpy()
        row["trackpy (scaled)"] = (time.perf_counter() - start) * n_tracks / len(sub)
        row["trackpy subset"] = len(sub)
    except ImportError:
        row["trackpy (scaled)"] = float("nan")
    return row


def ball(n: int, seed: int = 2) -> np.ndarray:
    radius = (3 * n / (4 * np.pi)) ** (1 / 3)  # unit number density
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-radius, radius, size=(3 * n, 3))
    return pts[np.sum(pts**2, axis=1) < radius**2][:n]


def bench_gofr(n: int, repeat: int) -> dict:
    pts = ball(n)
    r_max = min(5.0, 0.4 * (3 * n / (4 * np.pi)) ** (1 / 3))
    row = {"case": f"{n:,} points, r_max = {r_max:.2g}"}
    row["ours"] = best_of(lambda: pair_correlation(pts, r_max, dr=r_max / 100), repeat)
    try:
        import freud

        box = freud.box.Box.cube(4 * float(np.abs(pts).max()) + 4 * r_max)
        rdf = freud.density.RDF(bins=100, r_max=r_max)
        row["freud RDF"] = best_of(lambda: rdf.compute((box, pts), reset=True), repeat)
    except ImportError:
        row["freud RDF"] = float("nan")
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    warnings.filterwarnings("ignore")  # trackpy's pandas deprecation warnings
    msd_cases = [(100, 500), (1000, 500)] if args.quick else [(1000, 2000), (10000, 500)]
    gofr_cases = [2000, 20000] if args.quick else [2000, 100000]
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs")
    print("\n| MSD + α₂, all lags | ours | ours, 5 % gaps | freud MSD | trackpy emsd (scaled) |")
    print("|---|---|---|---|---|")
    for n, t in msd_cases:
        r = bench_msd(n, t, args.repeat, trackpy_tracks=min(n, 100))
        print(
            f"| {r['case']} | {r['ours']:.2f} s | {r['ours, gaps']:.2f} s | {r['freud']:.2f} s "
            f"| {r['trackpy (scaled)']:.1f} s ({r.get('trackpy subset', 0)} tracks timed) |"
        )
    print("\n| g(r) | ours (edge-corrected) | freud RDF |")
    print("|---|---|---|")
    for n in gofr_cases:
        r = bench_gofr(n, args.repeat)
        print(f"| {r['case']} | {r['ours']:.3f} s | {r['freud RDF']:.3f} s |")


if __name__ == "__main__":
    main()
