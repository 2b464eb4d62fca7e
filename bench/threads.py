"""One thread against two under each threading layer, on the machine as it is (loaded or not).

Runs ``bench/engine.py`` in a fresh process per layer, since numba fixes its layer at the
first parallel call:

- ``omp``, ``OMP_WAIT_POLICY=active`` (OpenMP's idle workers spin: numba's default layer
  when no ``tbb`` is installed, with GNU OpenMP's default spinning);
- ``omp``, ``OMP_WAIT_POLICY=passive`` (idle workers sleep);
- ``workqueue`` (numba's own pool; idle workers wait on a condition variable).

    python bench/threads.py [--sizes 1000 8000] [--steps 300]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

ENGINE = Path(__file__).parent / "engine.py"
CASES = [
    ("omp, OMP_WAIT_POLICY=active", "omp", {"OMP_WAIT_POLICY": "active"}),
    ("omp, OMP_WAIT_POLICY=passive", "omp", {"OMP_WAIT_POLICY": "passive"}),
    ("workqueue", "workqueue", {}),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 8000])
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    print(f"load average at the start: {os.getloadavg()[0]:.1f}")
    for name, layer, env in CASES:
        print(f"== {name}", flush=True)
        cmd = [sys.executable, "-u", str(ENGINE), "--no-passive", "--no-numpy", "--layer", layer]
        cmd += ["--steps", str(args.steps), "--sizes", *map(str, args.sizes)]
        subprocess.run(cmd, env={**os.environ, **env}, check=True)


if __name__ == "__main__":
    main()
