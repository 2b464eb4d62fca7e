"""Engine throughput: particle-steps per second at N = 1,000, 8,000 and 64,000 cells.

Workload: a prepared droplet run at the default parameters (the calibrated ``ectoderm``
preset under the default reading, ``per_cell``), on 1 and 2 threads, beside the plain
numpy + cKDTree baseline of ``bench/numpy_baseline.py`` on the same droplet.

    python bench/engine.py [--sizes 1000 8000 64000] [--steps 500]

Droplets are cached in ``bench/.cache`` (prepared once; large ones take minutes).
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from activetissue.io.trajectory import read_frame
from activetissue.model.integrator import Simulation
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.protocols.droplet import (
    minimize_fire,
    prepare_droplet,
    random_cube,
    save_droplet,
)
from numpy_baseline import step as numpy_step

CACHE = Path(__file__).parent / ".cache"
BEST_FIT = ModelParameters()  # the default preset (ectoderm, per_cell)


TILE = 8000


def droplet(n: int) -> Tissue:
    """A prepared droplet of ``n`` cells; above 8,000 cells, touching copies of the 8,000 one.

    Preparing a 64,000-cell droplet (FIRE and rounding) takes far longer than timing it;
    k³ copies of the 8,000-cell droplet, placed so neighbouring copies touch, are the same
    workload per cell (contacts per cell, neighbour-list rebuilds) with a little more surface.
    """
    CACHE.mkdir(exist_ok=True)
    copies = round((n / TILE) ** (1 / 3))
    if n > TILE and copies**3 * TILE == n:
        base = droplet(TILE)
        span = np.ptp(base.positions, axis=0).max() + 1.0
        shifts = [
            np.array([a, b, c]) * span
            for a in range(copies)
            for b in range(copies)
            for c in range(copies)
        ]
        pos = np.concatenate([base.positions + s for s in shifts])
        return Tissue(pos, np.tile(base.radii, copies**3))
    path = CACHE / f"droplet_{n}.gsd"
    if not path.exists():
        t0 = time.perf_counter()
        tissue, report = prepare_droplet(n, seed=1, max_rounding_time=10.0)
        save_droplet(path, tissue, report)
        print(f"  prepared droplet of {n} cells in {time.perf_counter() - t0:.0f} s")
    pos, radii, _ = read_frame(path)
    return Tissue(pos, radii)


def passive_packing(n: int) -> tuple[Tissue, float]:
    """The FIRE-minimised random cube at packing fraction 1 (periodic), ~12 contacts/cell."""
    CACHE.mkdir(exist_ok=True)
    path = CACHE / f"packing_{n}.npz"
    if not path.exists():
        cube, box = random_cube(n, seed=1)
        params = ModelParameters(
            adhesion=0.0,
            active_force=0.0,
            persistence_time=1.0,
            boundary="periodic",
            box_length=box,
        )
        sim = Simulation(cube, params)
        minimize_fire(sim)
        np.savez(path, positions=sim.positions, radii=sim.radii, box=box)
    data = np.load(path)
    return Tissue(data["positions"], data["radii"]), float(data["box"])


def engine_rate(tissue: Tissue, steps: int, threads: int, params=BEST_FIT) -> tuple[float, dict]:
    numba.set_num_threads(threads)
    sim = Simulation(tissue, params, seed=2)
    sim.advance(50)  # compile, settle the list capacity
    rebuilds = [0]
    build = sim._rebuild

    def counted() -> None:
        rebuilds[0] += 1
        build()

    sim._rebuild = counted  # type: ignore[method-assign]
    t0 = time.perf_counter()
    sim.advance(steps)
    wall = time.perf_counter() - t0
    i, _ = sim.contacts()
    info = {
        "contacts_per_cell": 2 * len(i) / sim.n_cells,
        "steps_per_rebuild": steps / max(1, rebuilds[0]),
    }
    return steps * sim.n_cells / wall, info


def numpy_rate(tissue: Tissue, steps: int) -> float:
    pos = tissue.positions.copy()
    numpy_step(pos, tissue.radii, 0)
    t0 = time.perf_counter()
    for s in range(steps):
        numpy_step(pos, tissue.radii, s + 1)
    return steps * len(pos) / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 8000, 64000])
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--numpy-steps", type=int, default=20)
    parser.add_argument("--no-active", action="store_true", help="skip the active rows")
    parser.add_argument(
        "--passive",
        action="store_true",
        help="also time the passive force pass on a FIRE-minimised packing",
    )
    args = parser.parse_args()
    print(
        f"machine: {platform.processor() or platform.machine()}, {numba.config.NUMBA_NUM_THREADS} "
        f"threads available, numba {numba.__version__}, numpy {np.__version__}"
    )
    print(
        f"{'N':>7} {'1 thread':>12} {'2 threads':>12} {'numpy+cKDTree':>14} {'x (1 thr)':>10}"
        f" {'contacts/cell':>14} {'steps/rebuild':>14}"
    )
    for n in [] if args.no_active else args.sizes:
        tissue = droplet(n)
        steps = max(20, args.steps * 1000 // n) if n > 1000 else args.steps
        one, info = engine_rate(tissue, steps, 1)
        two, _ = engine_rate(tissue, steps, min(2, numba.config.NUMBA_NUM_THREADS))
        base = numpy_rate(tissue, max(3, args.numpy_steps * 1000 // n))
        print(
            f"{n:>7} {one:>12.3g} {two:>12.3g} {base:>14.3g} {one / base:>10.1f}"
            f" {info['contacts_per_cell']:>14.1f} {info['steps_per_rebuild']:>14.2f}"
        )
    if args.passive:
        print("passive part alone (σ = 0, Γ = 0), FIRE-minimised periodic packing at φ = 1:")
        for n in args.sizes:
            packing, box = passive_packing(n)
            params = ModelParameters(
                adhesion=0.0,
                active_force=0.0,
                persistence_time=1.0,
                boundary="periodic",
                box_length=box,
            )
            steps = max(50, args.steps * 4000 // n)
            one, info = engine_rate(packing, steps, 1, params)
            two, _ = engine_rate(packing, steps, min(2, numba.config.NUMBA_NUM_THREADS), params)
            print(
                f"{n:>7} {one:>12.3g} {two:>12.3g} {'':>14} {'':>10}"
                f" {info['contacts_per_cell']:>14.1f} {info['steps_per_rebuild']:>14.2f}"
            )


if __name__ == "__main__":
    main()
