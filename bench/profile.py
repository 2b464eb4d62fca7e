"""Where a step's time goes: the engine's passes timed one by one, per reading.

    python bench/profile.py [--cells 8000] [--steps 400] [--threads 1]

On a prepared droplet at the default preset (and at each ring-point reading), after a
warm-up run: the engine's real rate over ``--steps`` steps (rebuilds included) and the
number of steps per list rebuild; then each pass on its own at fixed positions, in
ns per particle-step:

* ``cell pass, renewal``: the per_cell pass when every cell renews (choice of partner,
  χ₃ and ring draws), minus the pass without renewals: the renewal's cost per renewal;
* ``cell pass``: the per_cell pass without renewals (the pulls, and the per_step angle);
* ``pair pass``: contacts and pulls over the half neighbour list;
* ``gather``: summing the accumulators and the Euler move (dt = 0 here);
* ``rebuild``: one list rebuild (spatial sort, half list, pair-state carry-over), per cell,
  and divided by the steps per rebuild, its share of a step.

The passes run on one block (the calling thread) with ``--threads 1``. Times are the best
of 3 stretches. Print the load average beside the figures: on a loaded machine they are
upper bounds.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numba

sys.path.insert(0, str(Path(__file__).parent))

from activetissue.model import kernels as K
from activetissue.model.integrator import Simulation, quiet_threads
from activetissue.model.parameters import ModelParameters
from engine import count_rebuilds, droplet


def best(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def profile(params: ModelParameters, cells: int, steps: int) -> dict[str, float]:
    sim = Simulation(droplet(cells), params, seed=2)
    sim.advance(200)  # compile and settle the list capacity
    build = sim._rebuild
    rebuilds = count_rebuilds(sim)
    n = sim.n_cells
    t_run = best(lambda: sim.advance(steps))
    per_rebuild = 3 * steps / max(1, rebuilds[0])
    sim._rebuild = build  # type: ignore[method-assign]
    sim._pull_public()
    sim._rebuild()
    st = sim._cell_order_arrays()
    pos, ref, radii, inv_r, ids, force, disp2, status, wall_fz, pull = st
    offsets, neighbors, t_off, t_src, blocks, acc_base, acc_top, cover, acc, bstats = sim._nlist
    ip, fp = sim._ip, sim._fp
    step0 = sim.step
    reps = 50

    def cell(renew: bool):
        def run() -> None:
            for k in range(reps):
                if renew:
                    sim._cstate[:, 2] = 0  # every cell renews at this call
                K._cell_block(0, pos, radii, inv_r, ids, blocks, offsets, neighbors, t_off,
                              t_src, sim._cstate, sim._cfstate, pull, status, step0 + k,
                              ip, fp)  # fmt: skip

        return run

    def pair() -> None:
        for k in range(reps):
            K._pair_block(0, pos, radii, inv_r, ids, blocks, acc_base, acc, offsets, neighbors,
                          sim._pstate, sim._pfstate, sim._cstate, pull, status, step0 + k,
                          ip, fp)  # fmt: skip

    def gather() -> None:
        for _ in range(reps):
            K._gather_block(0, pos, ref, radii, blocks, acc_base, acc_top, cover, acc, force,
                            disp2, status, wall_fz, bstats, ip, fp, 0.0)  # fmt: skip

    scope = ip[K.IP_SCOPE]
    out = {"run": t_run / (steps * n) * 1e9, "steps_per_rebuild": per_rebuild}
    if scope == 2:
        t_cell = best(cell(False)) / (reps * n) * 1e9
        t_renew = best(cell(True)) / (reps * n) * 1e9
        out["cell pass"] = t_cell
        out["cell pass, renewal"] = t_renew - t_cell
    out["pair pass"] = best(pair) / (reps * n) * 1e9
    out["gather"] = best(gather) / (reps * n) * 1e9
    t_build = best(sim._rebuild) / n * 1e9
    out["rebuild (per rebuild)"] = t_build
    out["rebuild (per step)"] = t_build / per_rebuild
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", type=int, default=8000)
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    quiet_threads()
    numba.set_num_threads(args.threads)
    print(f"load average {os.getloadavg()[0]:.2f}; {args.cells} cells; {args.threads} thread(s)")
    base = ModelParameters()
    cases = {
        "default (per_cell, per_step)": base,
        "per_cell, persistent": replace(base, ring_point="persistent"),
        "per_cell, lab_frame": replace(base, ring_point="lab_frame"),
        "passive (σ = 0)": replace(base, active_force=0.0),
    }
    rows = {name: profile(p, args.cells, args.steps) for name, p in cases.items()}
    keys = [
        "run",
        "steps_per_rebuild",
        "cell pass",
        "cell pass, renewal",
        "pair pass",
        "gather",
        "rebuild (per rebuild)",
        "rebuild (per step)",
    ]
    print("| ns per particle-step | " + " | ".join(rows) + " |")
    print("|---|" + "---|" * len(rows))
    for k in keys:
        cells = [f"{r[k]:.0f}" if k in r else "—" for r in rows.values()]
        print(f"| {k} | " + " | ".join(cells) + " |")
    print("(run: the engine's real step, rebuilds included; M particle-steps/s = 1000/run)")


if __name__ == "__main__":
    main()
