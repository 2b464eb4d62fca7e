"""Sweep wall time on 1 and 2 workers, and the extrapolated time of the coarse examples.

Workload: a reduced version of ``examples/sweeps/fig3b.toml`` (coarse: 250-cell droplets,
σ × p_t at Γ = 0.04) — ``--points`` of its 20 points spread over the grid, each run for
``--duration`` τ (20 τ transient included) instead of 270 τ. The droplet is prepared once
(timed separately) and shared, so the sweep timings are simulation + analysis + dask. Each
configuration runs on a fresh LocalCluster (processes, 1 thread per worker); the time
includes starting the cluster.

    python bench/sweep.py [--points 4] [--duration 70] [--workers 1 2]

The coarse examples' wall time is extrapolated from the 2-worker timing by the ratio of
particle-steps (cells × steps × runs): a run's cost per step depends on its parameters, which
is why the subset is spread over the grid. Results are printed as Markdown.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

from activetissue.io.trajectory import TrajectoryWriter, make_frame
from activetissue.sweep.execute import run_sweep
from activetissue.sweep.observables import prepare_droplet_arrays
from activetissue.sweep.spec import load_spec
from activetissue.sweep.store import read_store

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "sweeps"


def save_droplet_arrays(path: Path, droplet: dict) -> None:
    """Write a prepared droplet (positions, radii, info) as the one-frame GSD file a sweep reads."""
    with TrajectoryWriter(path) as writer:
        info = droplet["info"]
        writer.append(
            make_frame(droplet["positions"], droplet["radii"], step=0, time=0.0, parameters=info)
        )


def reduced_toml(source: Path, points: int, duration: float, droplet: Path, out: Path) -> Path:
    """The example with ``points`` of its grid points (spread) and a shorter run."""
    spec = load_spec(source)
    values = spec.point_values()
    pick = np.unique(np.linspace(0, len(values) - 1, points).round().astype(int))
    lines = [
        'name = "bench"',
        f"seed = {spec.seed}",
        "seeds = 1",
        "[run]",
        f"dt = {spec.run.dt}",
        f"duration = {duration}",
        f"transient = {spec.run.transient}",
        f"output_interval = {spec.run.output_interval}",
        "[model]",
        *[f"{k} = {v!r}".replace("'", '"') for k, v in spec.model.items()],
    ]
    for i in pick:
        lines.append("[[points]]")
        lines += [f"model.{k} = {v!r}" for k, v in values[i].items()]
    lines += ["[droplet]", f'path = "{droplet}"']
    path = out / "bench.toml"
    path.write_text("\n".join(lines) + "\n")
    tomllib.loads(path.read_text())  # fail early on a formatting slip
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=4)
    ap.add_argument("--duration", type=float, default=70.0, help="τ per run, transient included")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--example", default="fig3b")
    args = ap.parse_args()
    source = EXAMPLES / f"{args.example}.toml"
    coarse = load_spec(source)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        drop = prepare_droplet_arrays(coarse.droplets[0].to_dict(), threads=1)
        prep = time.perf_counter() - t0
        droplet = tmp / "droplet.gsd"
        save_droplet_arrays(droplet, drop)
        toml = reduced_toml(source, args.points, args.duration, droplet, tmp)
        spec = load_spec(toml)
        cells = len(drop["radii"])
        work = len(spec.tasks()) * cells * spec.run.steps
        print(f"machine: {platform.processor() or platform.machine()}, {platform.python_version()}")
        print(f"droplet preparation ({cells} cells, 1 thread): {prep:.1f} s")
        print(f"reduced sweep: {len(spec.tasks())} runs × {cells} cells × {spec.run.steps} steps")
        print()
        print("| workers | wall time (s) | particle-steps/s | speed-up | unstable |")
        print("|---|---|---|---|---|")
        times = {}
        for w in args.workers:
            t0 = time.perf_counter()
            store = run_sweep(toml, tmp / f"w{w}", workers=w, progress=False)
            times[w] = time.perf_counter() - t0
            df = read_store(store)
            runs = df.wall_time.sum()
            print(
                f"| {w} | {times[w]:.1f} | {work / times[w]:.3g} | "
                f"{times[min(times)] / times[w]:.2f} | {int((df.status == 'unstable').sum())} |"
            )
        print(f"\n(sum of per-run wall times on the last configuration: {runs:.1f} s)")
        best = max(times)
        rate = work / times[best]
        print(f"\nExtrapolated coarse examples at {rate:.3g} particle-steps/s ({best} workers):")
        print("| sweep | runs | particle-steps | wall time |")
        print("|---|---|---|---|")
        for name in ("fig3a", "fig3b"):
            s = load_spec(EXAMPLES / f"{name}.toml")
            w = len(s.tasks()) * s.run.cells * s.run.steps
            print(f"| {name} coarse | {len(s.tasks())} | {w:.3g} | {w / rate / 60:.1f} min |")
            f = load_spec(EXAMPLES / f"{name}.toml", resolution="full")
            wf = len(f.tasks()) * f.run.cells * f.run.steps
            print(f"| {name} full | {len(f.tasks())} | {wf:.3g} | {wf / rate / 3600:.1f} h |")


if __name__ == "__main__":
    main()
