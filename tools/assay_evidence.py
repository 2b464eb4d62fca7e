"""The assays of the readings' scorecard at one model point: tensiometer, slab, fusion.

    python tools/assay_evidence.py run chi-paper --xi chi --sigma 0.88 --pt 0.07 \\
        --seeds 1 2 3 --out out/readings/assays
    python tools/assay_evidence.py collect out/readings/assays --out docs/data/evidence

``run`` makes, for each seed, a 1,000-cell ball droplet settled at the point (100 τ) and
compresses it by the paper's 10 % with both plates closing, once held the paper's 500 τ and
once 3,000 τ; a slab of 500 cells (500 τ sampled after 100 τ) for the surface tension by the
virial; and a fusion of two 300-cell balls over 4,000 τ. ``--fusion-cells 1000
--fusion-time 50000`` runs the paper's fusion instead (checkpointed, stopped at the plateau
or at the time given; rerun the same command to resume). A finished run is skipped, so the
command can be rerun after an interruption. ``collect`` gathers the summaries into
``tensiometer.csv``, ``tension.csv`` and ``fusion.csv``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import pandas as pd

POINT_FILE = "point.json"


def _params(point: dict[str, Any]) -> Any:
    from activetissue.model.parameters import ModelParameters

    return ModelParameters(
        xi_normalization=point["xi"],
        active_force=point["sigma"],
        persistence_time=point["pt"],
        adhesion=point["adhesion"],
    )


def _done(folder: Path) -> bool:
    path = folder / "summary.json"
    if not path.is_file():
        return False
    status = json.loads(path.read_text()).get("status", "finished")
    return status not in ("running", "interrupted")


def _droplet(folder: Path, cells: int, seed: int, params: Any) -> Path:
    from activetissue.assays.droplet.run import prepare_droplet
    from activetissue.assays.droplet.write import save_droplet

    path = folder / f"droplet-{cells}-s{seed}.gsd"
    if not path.is_file():
        tissue, report = prepare_droplet(cells, seed, rounding=params, initial_shape="ball")
        save_droplet(path, tissue, report)
    return path


def run(args: argparse.Namespace) -> None:
    from activetissue.assays.compression.run import run_compression
    from activetissue.assays.fusion.run import run_fusion
    from activetissue.assays.tension import run_tension

    point = {"xi": args.xi, "sigma": args.sigma, "pt": args.pt, "adhesion": args.gamma}
    root = args.out / args.label
    root.mkdir(parents=True, exist_ok=True)
    (root / POINT_FILE).write_text(json.dumps(point))
    params = _params(point)
    for seed in args.seeds:
        if "compress" in args.what:
            drop = _droplet(root, 1000, seed, params)
            for hold in (500.0, 3000.0):
                folder = root / f"compress-h{int(hold)}-s{seed}"
                if not _done(folder):
                    print(f"{args.label}: compress hold {hold:g} seed {seed}", file=sys.stderr)
                    run_compression(
                        drop, folder, parameters=params, seed=seed, hold_time=hold, quiet=True
                    )
        if "tension" in args.what:
            folder = root / f"tension-s{seed}"
            if not _done(folder):
                print(f"{args.label}: tension seed {seed}", file=sys.stderr)
                run_tension(folder, parameters=params, seed=seed, cells=500, quiet=True)
        if "fusion" in args.what:
            cells, time = args.fusion_cells, args.fusion_time
            folder = root / f"fusion-n{cells}-t{int(time)}-s{seed}"
            if not _done(folder):
                print(f"{args.label}: fusion {cells} cells seed {seed}", file=sys.stderr)
                run_fusion(
                    None,
                    None,
                    folder,
                    parameters=params,
                    seed=seed,
                    resume=(folder / "checkpoint.npz").is_file(),
                    cells=cells,
                    duration=time,
                    droplet_seeds=(2 * seed - 1, 2 * seed),
                    measure_every=20.0 if time > 10_000 else 10.0,
                    checkpoint_every=500.0,
                    plateau_stop=time > 10_000,
                    quiet=True,
                )


def _q(d: dict[str, Any] | None, key: str = "value") -> float:
    if not isinstance(d, dict) or d.get(key) is None:
        return math.nan
    return float(d[key])


def collect(args: argparse.Namespace) -> None:
    from activetissue.io.jsonio import atomic_write

    tens, slab, fus = [], [], []
    for root in sorted(p for p in args.root.iterdir() if (p / POINT_FILE).is_file()):
        point = json.loads((root / POINT_FILE).read_text())
        base = {"label": root.name, **point}
        for folder in sorted(root.iterdir()):
            path = folder / "summary.json"
            if not path.is_file():
                continue
            s = json.loads(path.read_text())
            seed = int(s.get("seed", -1))
            if folder.name.startswith("compress"):
                fit = s.get("fit", {})
                tens.append(
                    {
                        **base,
                        "seed": seed,
                        "hold": float(s["options"]["hold_time"]),
                        "tau_r": _q(s.get("relaxation_time")),
                        "tau_r_error": _q(s.get("relaxation_time"), "error"),
                        "F_eq": _q(s.get("F_eq")),
                        "F_eq_error": _q(s.get("F_eq"), "error"),
                        "converged": bool(fit.get("converged")),
                        "plateau_reached": bool((s.get("plateau") or {}).get("reached")),
                        "R1": _q(s.get("R1")),
                        "R2": _q(s.get("R2")),
                        "R3": _q(s.get("R3")),
                        "R3_cap": _q(s.get("R3_cap")),
                        "gamma_plates": _q(s.get("surface_tension")),
                        "gamma_plates_error": _q(s.get("surface_tension"), "error"),
                        "gamma_plates_cap": _q(s.get("surface_tension_cap")),
                        "balanced": bool((s.get("force_balance") or {}).get("balanced")),
                        "status": s.get("status"),
                    }
                )
            elif folder.name.startswith("tension"):
                g = s.get("surface_tension", {})
                slab.append(
                    {
                        **base,
                        "seed": seed,
                        "gamma_slab": _q(g),
                        "gamma_slab_error": _q(g, "error"),
                        "gamma_contact": g.get("contact"),
                        "gamma_active": g.get("active"),
                    }
                )
            elif folder.name.startswith("fusion"):
                fit, ar = s.get("fit", {}), s.get("aspect_ratio", {})
                geo = s.get("geometry", {})
                dist = geo.get("centre_distance") or [math.nan]
                fus.append(
                    {
                        **base,
                        "seed": seed,
                        "cells": int(folder.name.split("-n")[1].split("-")[0]),
                        "time": float(s.get("time", math.nan)),
                        "stopped": s.get("stopped"),
                        "tau_f": _q(s.get("decay_time")),
                        "tau_f_error": _q(s.get("decay_time"), "error"),
                        "AR_inf": _q(s.get("AR_inf")),
                        "converged": bool(fit.get("converged")),
                        "reason": fit.get("message", ""),
                        "ar_start": ar.get("initial"),
                        "ar_end": ar.get("final"),
                        "centres_start": dist[0],
                        "centres_end": dist[-1],
                        "verdict": (s.get("classification") or {}).get("verdict"),
                        "status": s.get("status"),
                    }
                )
    for name, rows in (("tensiometer", tens), ("tension", slab), ("fusion", fus)):
        text = pd.DataFrame(rows).to_csv(index=False, float_format="%.6g")
        atomic_write(args.out / f"{name}.csv", lambda fh, t=text: fh.write(t))
        print(f"{name}.csv: {len(rows)} runs", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("label")
    r.add_argument("--xi", default="chi")
    r.add_argument("--sigma", type=float, required=True)
    r.add_argument("--pt", type=float, required=True)
    r.add_argument("--gamma", type=float, default=0.04)
    r.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    r.add_argument("--what", default="compress,tension,fusion")
    r.add_argument("--fusion-cells", type=int, default=300)
    r.add_argument("--fusion-time", type=float, default=4000.0)
    r.add_argument("--out", type=Path, required=True)
    c = sub.add_parser("collect")
    c.add_argument("root", type=Path)
    c.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    if args.command == "run":
        args.what = set(args.what.split(","))
        run(args)
    else:
        collect(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
