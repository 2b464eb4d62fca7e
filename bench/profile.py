"""Where a step's time goes: the engine's passes timed one by one, per reading.

    python -m bench.profile [--cells 8000] [--steps 400] [--threads 1]
    python -m bench.profile --skin 0.3 0.5 0.8 1.2     # cost per step against the skin
    python -m bench.profile --parts                    # a rebuild and a renewal in pieces
    python -m bench.profile --cold                     # compile time from an empty cache

(from the repository's root).

On a prepared droplet at the default preset (and at each ring-point reading), after a
warm-up run: the engine's real rate over ``--steps`` steps (rebuilds included) and the
number of steps per list rebuild; then each pass on its own at fixed positions, in
ns per particle-step:

* ``cell pass, renewal``: the pair pass when every cell renews (choice of partner among
  its contacts, χ₃ and ring draws, made in the cell's row of the pair pass) minus the pass
  when none does: the renewal's cost per renewal;
* ``cell pass``: the per_cell pulls (the pull's geometry, and the per_step angle);
* ``pair pass``: the contacts over the half neighbour list (``per_pair``: and the pulls);
* ``gather``: summing the accumulators and the Euler move (dt = 0 here);
* ``rebuild``: one list rebuild (spatial sort, half list, pair-state carry-over), per cell,
  and divided by the steps per rebuild, its share of a step.

The passes run on one block (the calling thread) with ``--threads 1``. Times are the best
of 3 stretches. ``--skin`` profiles the default preset at each Verlet skin given instead
of the ring-point readings (the skin changes no result, only the cost: a longer list
against fewer rebuilds). Print the load average beside the figures: on a loaded machine they are
upper bounds.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace

import numba
import numpy as np

from activetissue.model import kernels as K
from activetissue.model import neighbors as N
from activetissue.model.integrator import Engine, quiet_threads
from activetissue.model.parameters import ModelParameters
from activetissue.model.random import chi3
from bench._common import droplet

ZERO = np.int64(0)  # the block index as the engine passes it (one compiled version)


def best(fn, repeats: int = 3, clock=time.thread_time) -> float:
    """Least time of ``repeats`` calls, by ``clock``: by default the calling thread's CPU
    time, which other jobs on a loaded machine disturb far less than the wall clock (the
    passes timed here run on the calling thread)."""
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return min(times)


def profile(params: ModelParameters, cells: int, steps: int) -> dict[str, float]:
    sim = Engine(droplet(cells), params, seed=2)
    sim.advance(200)  # compile and settle the list capacity
    rebuilds = sim.rebuilds
    n = sim.n_cells
    t_run = best(lambda: sim.advance(steps), clock=time.perf_counter)
    t_cpu = best(lambda: sim.advance(steps))
    per_rebuild = 6 * steps / max(1, sim.rebuilds - rebuilds)  # two timings of 3 stretches each
    sim._pull_public()
    sim._rebuild()
    cells = sim._cell_order_arrays()
    nlist = sim._nlist
    renewal = sim._renewal_arrays()
    neighbors = nlist[1]
    prm = sim._prm
    wall = sim._wall
    step0 = sim.step
    reps = 50
    scope = prm.scope
    next_renewal = sim._cstate[:, 2].copy()

    choices = K.compiled_choices(prm)
    rows_kernel = K._pair_block if scope == K.SCOPE_PER_PAIR else K._rows_block
    rows = K.compiled_copy(rows_kernel, (ZERO, cells, nlist, renewal, step0, prm), choices)
    pulls = K.compiled_copy(K._cell_block, (ZERO, cells, nlist, renewal, step0, prm), choices[1:])

    def pairs(renew: bool):
        def run() -> None:
            for k in range(reps):
                # every cell renews at this call, or none does
                sim._cstate[:, 2] = 0 if renew else 2**62
                rows(ZERO, cells, nlist, renewal, step0 + k, prm, *choices)

        return run

    def reset() -> None:
        for _ in range(reps):
            sim._cstate[:, 2] = 0

    def cell() -> None:
        for k in range(reps):
            pulls(ZERO, cells, nlist, renewal, step0 + k, prm, choices[1])

    saved = [np.array(a, copy=True) for a in cells]

    def gather() -> None:
        # the move pass (reactions from other blocks, walls, the move); positions are put
        # back afterwards, so the other timings see the same configuration
        for _ in range(reps):
            K._move_block(ZERO, cells, nlist, prm, wall, 0.0)

    out = {
        "run": t_run / (steps * n) * 1e9,
        "run, on-CPU": t_cpu / (steps * n) * 1e9,
        "steps_per_rebuild": per_rebuild,
        "list slots per cell": neighbors.shape[0] / n,
    }
    t_pairs = best(pairs(False)) / (reps * n) * 1e9
    if scope == K.SCOPE_PER_CELL:
        t_renew = best(pairs(True)) / (reps * n) * 1e9
        t_reset = best(reset) / (reps * n) * 1e9
        out["cell pass, renewal"] = t_renew - t_pairs
        sim._cstate[:, 2] = next_renewal
        out["cell pass"] = best(cell) / (reps * n) * 1e9
        t_pairs -= t_reset
    out["pair pass"] = t_pairs
    out["gather and move"] = best(gather) / (reps * n) * 1e9
    for a, b in zip(cells, saved, strict=True):
        a[...] = b
    t_build = best(sim._rebuild) / n * 1e9
    out["rebuild (per rebuild)"] = t_build
    out["rebuild (per step)"] = t_build / per_rebuild
    return out


@numba.njit
def _renewal_pieces(pos, radii, ids, offsets, neighbors, seed_h, epoch, what):
    """One piece of a renewal for every cell, as the engine's renewal does it: 0 the cell
    key, 1 the key and the contact scan of the cell's row, 2 those and the choice hashes
    of the contacts, 3 the key and the χ₃ draw."""
    acc = 0.0
    near = np.empty(neighbors.shape[0] + 1, dtype=np.int64)
    for i in range(ids.shape[0]):
        key = K.cell_key(seed_h, ids[i], epoch)
        if what == 0:
            acc += float(key >> np.uint64(60))
        elif what == 3:
            acc += chi3(key)
        else:
            c = 0
            for k in range(offsets[i], offsets[i + 1]):
                j = np.int64(neighbors[k])
                dx = pos[0, j] - pos[0, i]
                dy = pos[1, j] - pos[1, i]
                dz = pos[2, j] - pos[2, i]
                rs = radii[i] + radii[j]
                near[c] = j
                c += np.int64(dx * dx + dy * dy + dz * dz < rs * rs)
            best_h = K._NONE
            if what == 2:
                base = K.mix64(key ^ K._CHOICE)
                for m in range(c):
                    h = K._choice_hash(base, ids[near[m]])
                    best_h = h if h < best_h else best_h
            acc += float(best_h >> np.uint64(60)) + c
    return acc


def parts(cells: int) -> None:
    """A rebuild piece by piece and a renewal piece by piece, on the default preset."""
    sim = Engine(droplet(cells), ModelParameters(), seed=2)
    sim.advance(200)
    sim._pull_public()
    sim._rebuild()
    n = sim.n_cells
    p = sim.parameters
    cutoff = 2.0 * float(sim._rad.max()) + p.skin

    def us(fn, reps: int = 50) -> float:
        def many() -> None:
            for _ in range(reps):  # results dropped at once: memory is reused, as in a run
                fn()

        return best(many, 5) / reps * 1e6

    order, grid = N.spatial_order(sim._pos, cutoff, False, 0.0)
    inv = np.empty(n, dtype=np.int64)
    inv[order] = np.arange(n)
    offsets, neighbors = sim._nlist[:2]
    rows = {
        "whole rebuild": us(sim._rebuild),
        "domain check": us(lambda: N.check_extent(sim._pos, cutoff, False, 0.0)),
        "bin keys and counting sort": us(lambda: N.spatial_order(sim._pos, cutoff, False, 0.0)),
        "permutation of the cells": us(
            lambda: K.permute_cells(
                order, inv, sim._pos, sim._rad, sim._ids, sim._cstate, sim._cfstate, sim._force
            )
        ),
        "full list (half scan, mirror)": us(
            lambda: N.build_full_list(sim._pos, sim._rad, p.skin, False, 0.0, grid, capacity=48)
        ),
        "cell keys": us(lambda: K.cell_keys(sim.seed, sim._ids)),
        "advance(0): the public arrays in and out": us(lambda: sim.advance(0)),
    }
    print(f"one rebuild of {n} cells, in pieces (µs; the cells are already in bin order):")
    for k, v in rows.items():
        print(f"  {k:<44} {v:9.1f}")
    seed_h = K.mix64(np.uint64(sim.seed) + K._GOLDEN)
    args = (sim._pos, sim._rad, sim._ids, offsets, neighbors, seed_h)
    names = ["cell key", "contact scan of the row", "choice hashes", "χ₃"]
    print(
        f"a renewal in pieces (ns per cell; {neighbors.size / n:.1f} list neighbours and "
        f"{2 * len(sim.contacts()[0]) / n:.1f} contacts per cell):"
    )
    raw = []
    for what in range(len(names)):
        _renewal_pieces(*args, 1, what)
        raw.append(us(lambda w=what: _renewal_pieces(*args, 2, w), 20) * 1e3 / n)
    pieces = {
        f"{names[0]} (and the call)": raw[0],
        names[1]: raw[1] - raw[0],
        names[2]: raw[2] - raw[1],
        names[3]: raw[3] - raw[0],
    }
    for name, t in pieces.items():
        print(f"  {name:<44} {t:9.1f}")


_COLD = """
import sys, time
import numba
import numpy as np
from activetissue.model import integrator
from activetissue.model import kernels as K
from activetissue.model.integrator import Engine, ThreadChoice
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue


class Alternate(ThreadChoice):
    calls = 0

    def pick(self):
        self.calls += 1
        return self.calls % 2 == 0


scope, threads = sys.argv[1], int(sys.argv[2])
numba.set_num_threads(threads)
integrator.SERIAL_BELOW = 0
rng = np.random.default_rng(0)
tissue = Tissue(rng.uniform(0, 6, (200, 3)), np.ones(200))
t0, c0 = time.perf_counter(), time.process_time()
sim = Engine(tissue, ModelParameters(active_scope=scope), seed=1)
if threads > 1:
    sim._threads = Alternate()  # both ways of running the blocks, as a threaded run does
sim.advance(100)
wall, cpu = time.perf_counter() - t0, time.process_time() - c0
kernels = (K._force_block, K._pair_block, K._rows_block, K._cell_block, K._move_block)
print(wall, cpu, max(len(k.signatures) for k in kernels))
"""


def cold() -> None:
    """Compile time of the engine from an empty numba cache, by kind of run (fresh process)."""
    print(f"load average {os.getloadavg()[0]:.2f}; the first run after an install or upgrade")
    print("| run | wall (s) | CPU (s) | versions of a block kernel |")
    print("|---|---|---|---|")
    for scope in ("per_cell", "per_pair"):
        for threads in (1, 2):
            with tempfile.TemporaryDirectory() as cache:
                env = {**os.environ, "NUMBA_CACHE_DIR": cache}
                cmd = [sys.executable, "-c", _COLD, scope, str(threads)]
                out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
            wall, cpu, versions = out.stdout.split()
            kind = "one block" if threads == 1 else "blocks, threads and calling thread"
            print(f"| {scope}, {kind} | {float(wall):.1f} | {float(cpu):.1f} | {versions} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", type=int, default=8000)
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--skin", type=float, nargs="+", help="profile the default at these skins")
    ap.add_argument("--parts", action="store_true", help="a rebuild and a renewal in pieces")
    ap.add_argument("--cold", action="store_true", help="compile time from an empty cache")
    args = ap.parse_args()
    if args.cold:
        cold()
        return
    quiet_threads()
    numba.set_num_threads(args.threads)
    if args.parts:
        print(f"load average {os.getloadavg()[0]:.2f}")
        parts(args.cells)
        return
    print(f"load average {os.getloadavg()[0]:.2f}; {args.cells} cells; {args.threads} thread(s)")
    base = ModelParameters()
    if args.skin:
        cases = {f"skin {x:g}": replace(base, skin=x) for x in args.skin}
    else:
        cases = {
            "default (per_cell, per_step)": base,
            "per_cell, persistent": replace(base, ring_point="persistent"),
            "per_cell, lab_frame": replace(base, ring_point="lab_frame"),
            "passive (σ = 0)": replace(base, active_force=0.0),
        }
    rows = {name: profile(p, args.cells, args.steps) for name, p in cases.items()}
    keys = [
        "run",
        "run, on-CPU",
        "steps_per_rebuild",
        "list slots per cell",
        "cell pass",
        "cell pass, renewal",
        "pair pass",
        "gather and move",
        "rebuild (per rebuild)",
        "rebuild (per step)",
    ]
    print("| ns per particle-step | " + " | ".join(rows) + " |")
    print("|---|" + "---|" * len(rows))
    for k in keys:
        cells = [f"{r[k]:.3g}" if k in r else "—" for r in rows.values()]
        print(f"| {k} | " + " | ".join(cells) + " |")
    print("(run: the engine's real step, rebuilds included; M particle-steps/s = 1000/run)")


if __name__ == "__main__":
    main()
