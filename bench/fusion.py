"""Benchmark: wall time of a full-size fusion run (2 × 1,000 cells), per 1,000 τ.

Runs a short stretch of :func:`activetissue.assays.fusion.run_fusion` (aspect ratio every
``--measure-every`` τ, a trajectory frame every 10 measurements, a checkpoint at the end,
no figures) after a warm-up that compiles the kernels, and extrapolates to 1,000 τ and to
the paper's fusion run (τ_f = 33,500 τ; about 3 τ_f ≈ 100,000 τ to see the plateau).

Usage::

    python bench/fusion.py                 # 2 x 1000 cells, 20 τ stretch
    python bench/fusion.py --cells 300 --stretch 10 --threads 1

Prints a JSON record (also written with ``--out``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=1000, help="cells per droplet")
    ap.add_argument("--stretch", type=float, default=20.0, help="simulated time (τ) timed")
    ap.add_argument("--measure-every", type=float, default=10.0, help="τ between AR measurements")
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None, help="also write the JSON record here")
    args = ap.parse_args(argv)

    import numba

    from activetissue.assays.droplet import prepare_droplet
    from activetissue.assays.fusion import place_droplets, run_fusion
    from activetissue.model.integrator import Engine
    from activetissue.model.parameters import ModelParameters

    if args.threads is not None:
        numba.set_num_threads(args.threads)
    params = ModelParameters()
    t0 = time.perf_counter()
    a, _ = prepare_droplet(args.cells, args.seed)
    b, _ = prepare_droplet(args.cells, args.seed + 1)
    t_prepare = time.perf_counter() - t0

    # Warm-up: compile the kernels outside the timed stretch.
    tissue, _, _ = place_droplets(a, b, 0.5)
    Engine(tissue, params, dt=0.01, seed=args.seed).advance(200)

    with tempfile.TemporaryDirectory() as tmp:
        # The engine alone.
        sim = Engine(tissue, params, dt=0.01, seed=args.seed)
        n_steps = int(round(args.stretch / 0.01))
        t0 = time.perf_counter()
        sim.advance(n_steps)
        t_engine = time.perf_counter() - t0
        # The protocol: engine + aspect ratio + trajectory + checkpoint.
        t0 = time.perf_counter()
        run_fusion(a, b, Path(tmp) / "run", parameters=params, seed=args.seed,
                   duration=args.stretch, measure_every=args.measure_every,
                   checkpoint_every=args.stretch, bootstrap=0, figures=False,
                   quiet=True)  # fmt: skip
        t_protocol = time.perf_counter() - t0

    per_1000 = t_protocol / args.stretch * 1000.0
    n_total = 2 * args.cells
    record = {
        "benchmark": "fusion",
        "cells_total": n_total,
        "stretch_tau": args.stretch,
        "steps": n_steps,
        "threads": numba.get_num_threads(),
        "cpu_count": os.cpu_count(),
        "machine": platform.machine(),
        "prepare_two_droplets_s": round(t_prepare, 2),
        "engine_s": round(t_engine, 3),
        "protocol_s": round(t_protocol, 3),
        "particle_steps_per_s_engine": round(n_total * n_steps / t_engine),
        "particle_steps_per_s_protocol": round(n_total * n_steps / t_protocol),
        "wall_s_per_1000_tau": round(per_1000, 1),
        "hours_per_100000_tau": round(per_1000 * 100 / 3600, 2),
        "days_for_3_tau_f_paper": round(per_1000 * 100.5 / 86400, 3),
    }
    text = json.dumps(record, indent=2)
    print(text)
    if args.out is not None:
        args.out.write_text(text + "\n")
    return record


if __name__ == "__main__":
    main()
