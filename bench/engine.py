"""Engine throughput: particle-steps per second from 1,000 to 1,000,000 cells.

Workload: a prepared droplet run at the default parameters (the calibrated ``ectoderm``
preset under the default reading, ``per_cell``), on 1 and 2 threads, beside the plain
numpy + cKDTree baseline of the same model (``bench/numpy_baseline.py``) on the same
droplet, and the passive part alone on a FIRE-minimised packing.

    python -m bench.engine [--sizes 1000 8000 64000] [--steps 500] [--no-passive]
    python -m bench.engine --scaling [--sizes 1000 8000 64000 216000 1000000]
    python -m bench.engine --memory 1000000      # peak memory of a run, per cell

(from the repository's root). ``--layer omp|workqueue`` picks numba's threading layer;
the default is ``omp`` with ``OMP_WAIT_POLICY=passive`` (idle workers sleep, and a launch
costs a fifth of ``workqueue``'s), as :func:`activetissue.model.integrator.quiet_threads`
sets it.
Droplets are cached in ``bench/.cache`` (prepared once; large ones take minutes). Above
8,000 cells a droplet is k³ touching copies of the 8,000-cell one.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import sys
import time

import numba
import numpy as np

from activetissue.assays.droplet import minimize_fire, random_cube
from activetissue.model.integrator import Engine, quiet_threads
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from bench._common import BEST_FIT, CACHE, droplet, engine_rate
from bench.numpy_baseline import step as numpy_step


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
        t0 = time.perf_counter()
        sim = Engine(cube, params)
        fire = minimize_fire(sim)
        print(
            f"  FIRE on the random cube of {n} cells: {fire.iterations} iterations in"
            f" {time.perf_counter() - t0:.0f} s"
        )
        np.savez(path, positions=sim.positions, radii=sim.radii, box=box)
    data = np.load(path)
    return Tissue(data["positions"], data["radii"]), float(data["box"])


def numpy_rate(tissue: Tissue, steps: int, repeats: int = 2) -> float:
    pos = tissue.positions.copy()
    numpy_step(pos, tissue.radii, 0)
    best = 0.0
    for r in range(repeats):
        t0 = time.perf_counter()
        for s in range(steps):
            numpy_step(pos, tissue.radii, 1 + r * steps + s)
        best = max(best, steps * len(pos) / (time.perf_counter() - t0))
    return best


def memory_probe(n: int, steps: int) -> None:
    """Run ``n`` cells for ``steps`` steps; print the peak memory the run added, per cell."""
    tissue = droplet(n)
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    Engine(droplet(1000), BEST_FIT).advance(2)  # compile before the baseline
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    rss_now = int(open("/proc/self/statm").read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    t0 = time.perf_counter()
    sim = Engine(tissue, BEST_FIT, seed=2)
    sim.advance(steps)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    base = max(before, rss_now) if peak > before else rss_now
    print(
        f"memory: {n} cells, {steps} steps in {wall:.1f} s ({steps * n / wall:.3g} particle-steps/s"
        f" incl. the first build): peak {peak / 2**20:.0f} MiB, run added"
        f" {(peak - base) / 2**20:.0f} MiB = {(peak - base) / n:.0f} B/cell"
        f" (the input droplet arrays included)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 8000, 64000])
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--numpy-steps", type=int, default=20)
    parser.add_argument("--no-active", action="store_true", help="skip the active rows")
    parser.add_argument("--no-passive", action="store_true", help="skip the passive rows")
    parser.add_argument("--no-numpy", action="store_true", help="skip the numpy baseline")
    parser.add_argument("--scaling", action="store_true", help="engine only, every size")
    parser.add_argument("--memory", type=int, default=0, help="peak memory of one run of N")
    parser.add_argument("--layer", default="omp", choices=["omp", "workqueue", "tbb"])
    args = parser.parse_args()
    layer = quiet_threads(args.layer)
    if args.memory:
        memory_probe(args.memory, max(20, args.steps * 1000 // args.memory))
        return
    load = os.getloadavg()
    print(
        f"machine: {platform.processor() or platform.machine()}, {numba.config.NUMBA_NUM_THREADS} "
        f"threads available, numba {numba.__version__} ({layer} layer), numpy {np.__version__};"
        f" load average {load[0]:.1f}"
    )
    print(
        f"{'N':>8} {'1 thread':>10} {'2 threads':>10} {'numpy':>9} {'x numpy':>8}"
        f" {'contacts':>9} {'steps/rebuild':>13}   (best of {args.repeats}; worst in brackets)"
    )
    two_threads = min(2, numba.config.NUMBA_NUM_THREADS)
    for n in [] if args.no_active else args.sizes:
        tissue = droplet(n)
        steps = max(10, args.steps * 1000 // n) if n > 1000 else args.steps
        one, info = engine_rate(tissue, steps, 1, repeats=args.repeats)
        two, info2 = engine_rate(tissue, steps, two_threads, repeats=args.repeats)
        if args.no_numpy or args.scaling or n > 64000:
            base_txt, ratio_txt = "", ""
        else:
            base = numpy_rate(tissue, max(3, args.numpy_steps * 1000 // n))
            base_txt, ratio_txt = f"{base:.3g}", f"{one / base:.1f}"
        print(
            f"{n:>8} {one:>10.3g} {two:>10.3g} {base_txt:>9} {ratio_txt:>8}"
            f" {info['contacts_per_cell']:>9.1f} {info['steps_per_rebuild']:>13.2f}"
            f"   ({info['worst']:.3g}, {info2['worst']:.3g})",
            flush=True,
        )
    if not args.no_passive and not args.scaling:
        print("passive part alone (σ = 0, Γ = 0), FIRE-minimised periodic packing at φ = 1:")
        for n in [m for m in args.sizes if m <= 8000]:
            packing, box = passive_packing(n)
            params = ModelParameters(
                adhesion=0.0,
                active_force=0.0,
                persistence_time=1.0,
                boundary="periodic",
                box_length=box,
            )
            steps = max(50, args.steps * 4000 // n)
            one, info = engine_rate(packing, steps, 1, params, repeats=args.repeats)
            two, info2 = engine_rate(packing, steps, two_threads, params, repeats=args.repeats)
            print(
                f"{n:>8} {one:>10.3g} {two:>10.3g} {'':>9} {'':>8}"
                f" {info['contacts_per_cell']:>9.1f} {info['steps_per_rebuild']:>13.2f}"
                f"   ({info['worst']:.3g}, {info2['worst']:.3g})",
                flush=True,
            )
    if load[0] > 1.5:
        print(f"note: the machine was loaded (load average {load[0]:.1f} at the start)")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
