"""What several benchmarks share: the cached droplets and the engine's timed rate."""

from __future__ import annotations

import time
from pathlib import Path

import numba
import numpy as np

from activetissue.assays.droplet import prepare_droplet, save_droplet
from activetissue.io.trajectory import read_frame
from activetissue.model import integrator
from activetissue.model.integrator import Engine
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue

CACHE = Path(__file__).parent / ".cache"  # prepared droplets and packings (git-ignored)
BEST_FIT = ModelParameters()  # the default preset (ectoderm, per_cell)
TILE = 8000  # above this, a droplet is k³ touching copies of the TILE-cell one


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


def engine_rate(
    tissue: Tissue,
    steps: int,
    threads: int,
    params=BEST_FIT,
    repeats: int = 3,
    adaptive: bool = True,
) -> tuple[float, dict]:
    """Best of ``repeats`` timed stretches of ``steps`` steps (and the spread).

    ``adaptive=False`` keeps several blocks on numba's threads throughout (the engine
    otherwise runs them on the calling thread when that has been faster). ``info["cpu"]``
    is the best rate by the process's CPU time (all threads), which the other jobs of a
    loaded machine disturb much less than the wall-clock rate.
    """
    numba.set_num_threads(threads)
    before = integrator.ADAPTIVE_THREADS
    integrator.ADAPTIVE_THREADS = adaptive
    try:
        sim = Engine(tissue, params, seed=2)
        sim.advance(20)  # compile, settle the list capacity
        if sim.blocks > 1 and adaptive:
            sim.advance(40 * 20)  # time both ways of running the blocks, and choose
        rebuilds = sim.rebuilds
        rates, cpu = [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            c0 = time.process_time()
            sim.advance(steps)
            rates.append(steps * sim.n_cells / (time.perf_counter() - t0))
            cpu.append(steps * sim.n_cells / (time.process_time() - c0))
    finally:
        integrator.ADAPTIVE_THREADS = before
    i, _ = sim.contacts()
    info = {
        "contacts_per_cell": 2 * len(i) / sim.n_cells,
        "steps_per_rebuild": repeats * steps / max(1, sim.rebuilds - rebuilds),
        "worst": min(rates),
        "cpu": max(cpu),
        "threaded": sim.blocks > 1 and (not adaptive or sim.threaded),
    }
    return max(rates), info
