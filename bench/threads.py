"""One thread against two under each threading layer, on the machine as it is (loaded or not).

Runs ``bench.engine`` in a fresh process per layer, since numba fixes its layer at the
first parallel call (the engine's choice between its threads and the calling thread is on,
as in a run; ``bench/peer_numba.py`` times the threads alone too):

- ``omp``, ``OMP_WAIT_POLICY=active`` (OpenMP's idle workers spin: numba's default layer
  when no ``tbb`` is installed, with GNU OpenMP's default spinning);
- ``omp``, ``OMP_WAIT_POLICY=passive`` (idle workers sleep: what ``quiet_threads()`` sets);
- ``workqueue`` (numba's own pool; idle workers wait on a condition variable).

    python -m bench.threads [--sizes 1000 8000] [--steps 300]
    python -m bench.threads --launch     # the cost of one parallel launch, per layer

(from the repository's root).

A step launches two parallel regions when its blocks run on the threads, so a launch's
cost (waking the workers and waiting for them) is a fixed cost per step.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]  # where ``python -m bench.engine`` runs
CASES = [
    ("omp, OMP_WAIT_POLICY=active", "omp", {"OMP_WAIT_POLICY": "active"}),
    ("omp, OMP_WAIT_POLICY=passive", "omp", {"OMP_WAIT_POLICY": "passive"}),
    ("workqueue", "workqueue", {}),
]


LAUNCH = """
import os, sys, time
import numba as nb
import numpy as np
from activetissue.model.integrator import quiet_threads
quiet_threads(sys.argv[1])
nb.set_num_threads(2)


@nb.njit(parallel=True)
def empty(a):
    for b in nb.prange(a.shape[0]):
        a[b] += 1.0


@nb.njit
def many(a, k):
    for _ in range(k):
        empty(a)


a = np.zeros(8)
many(a, 10)
wall, cpu = [], []
for _ in range(3):
    t0, c0 = time.perf_counter(), time.process_time()
    many(a, 2000)
    wall.append((time.perf_counter() - t0) / 2000)
    cpu.append((time.process_time() - c0) / 2000)
c0 = time.process_time()
time.sleep(1.0)
idle = time.process_time() - c0
print(f"{min(wall) * 1e6:.1f} {min(cpu) * 1e6:.1f} {idle:.2f} {nb.threading_layer()}")
"""


def launch() -> None:
    """The wall and CPU time of one empty parallel launch on two threads, and the CPU the
    process burns in the second after it (workers that spin), for each layer."""
    print(f"load average {os.getloadavg()[0]:.1f}")
    print("| layer | µs per launch | CPU µs per launch | CPU s in 1 s idle after |")
    print("|---|---|---|---|")
    for name, layer, env in CASES:
        cmd = [sys.executable, "-c", LAUNCH, layer]
        out = subprocess.run(cmd, env={**os.environ, **env}, capture_output=True, text=True)
        wall, cpu, idle, _ = out.stdout.split()
        print(f"| {name} | {wall} | {cpu} | {idle} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 8000])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--launch", action="store_true", help="the cost of a parallel launch")
    args = parser.parse_args()
    if args.launch:
        launch()
        return
    print(f"load average at the start: {os.getloadavg()[0]:.1f}")
    for name, layer, env in CASES:
        print(f"== {name}", flush=True)
        cmd = [sys.executable, "-u", "-m", "bench.engine", "--no-passive", "--no-numpy"]
        cmd += ["--layer", layer, "--steps", str(args.steps), "--sizes", *map(str, args.sizes)]
        subprocess.run(cmd, env={**os.environ, **env}, cwd=ROOT, check=True)


if __name__ == "__main__":
    main()
