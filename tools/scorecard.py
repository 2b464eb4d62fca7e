"""The macroscopic rows of the scorecard of a reading: rounding, g(r), compression, fusion.

The track-statistics rows (D, α, t_c, τ*, φ, clusters, cells that leave) come from the
evidence sweeps (``examples/sweeps/evidence/*.toml``) and the sensitivities from
``activetissue sensitivity``; this script measures, at one parameter point of one reading:

* rounding: a cube of N cells rounded under the reading's rounding parameters, its hull
  asphericity before and after, beside that of N points in a ball;
* g(r) of the droplet's interior at the point and at a jammed point (first peak height,
  number of maxima of the second shell: a split second peak has two);
* compression: the tensiometer protocol (10 % strain, held ``--hold`` τ) on the droplet
  after ``--equilibrate`` τ at the point; the force plateau is the mean over the second
  half of the hold with a block standard error, and γ > 0 needs it above 2 SE;
* fusion: two droplets placed as the paper does (outer radii overlapping by 0.5 R) run for
  ``--fusion-time`` τ: hull aspect ratio, distance of the two centres of mass, neck radius
  and the fraction of cells on the other droplet's side, every 20 τ;
* release: the droplet squeezed affinely to a gyration axis ratio of ~1.7 (z × 0.7, x and y
  × 1/√0.7, volume kept) and run ``--release-time`` τ at the point: does it round back?
* the dynamics with the Hertz contact law at the same point (``--hertz``).

``--ring`` selects the ring-point reading (default: the default reading's).

The centres, neck radius and crossed fraction are
:func:`activetissue.analysis.shape.fusion_geometry`; the g(r) peaks
:func:`activetissue.analysis.structure.gofr_peaks`. ``activetissue reproduce`` runs the
same claims end to end and tabulates them.

    python tools/scorecard.py --reading per_cell --sigma 0.7 --pt 0.04 --out out/score-pc

Writes ``OUT/scorecard.json`` (every number, the seed and the parameters) and figures; the
numbers are tabulated in docs/reproduction.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from activetissue.analysis.contacts import contact_network
from activetissue.analysis.shape import fusion_geometry, hull_aspect_ratio
from activetissue.analysis.structure import asphericity, gofr_peaks, pair_correlation
from activetissue.analysis.tension import block_error
from activetissue.assays.compression import run_compression
from activetissue.assays.droplet.measure import hull_shape
from activetissue.assays.droplet.run import prepare_droplet
from activetissue.assays.droplet.setup import rounding_parameters
from activetissue.assays.fusion import place_droplets
from activetissue.io.jsonio import json_clean, write_json
from activetissue.model.parameters import RING_POINTS, ModelParameters
from activetissue.model.state import Tissue
from activetissue.simulation import Simulation
from activetissue.sweep.observables import measure, simulate
from activetissue.sweep.spec import PointRun

JAMMED = {"per_cell": (0.3, 0.02), "per_pair": (0.06, 0.07)}


def equilibrate(tissue: Tissue, params: ModelParameters, t: float, seed: int) -> Tissue:
    sim = Simulation(tissue, params, dt=0.01, seed=seed)
    sim.advance(round(t / 0.01))
    pos = sim.positions - sim.positions.mean(axis=0)
    return Tissue(pos, sim.radii.copy())


def gofr_summary(tissue: Tissue, params: ModelParameters, seed: int) -> dict:
    """g(r) of the interior averaged over 10 frames of 100 τ; peaks and second-shell maxima."""
    sim = Simulation(tissue, params, dt=0.01, seed=seed)
    sim.advance(2000)
    gs = []
    for _ in range(10):
        sim.advance(1000)
        g = pair_correlation(sim.positions, 4.6, dr=0.05)
        gs.append(g.g)
    g = np.nanmean(gs, axis=0)
    r = pair_correlation(sim.positions, 4.6, dr=0.05).r
    return {"r": r.tolist(), "g": g.tolist(), **gofr_peaks(r, g)}


def gyration_ratio(positions: np.ndarray) -> float:
    """√(λ_max/λ_min) of the gyration tensor: 1 for a ball."""
    lam = asphericity(positions).eigenvalues
    return float(np.sqrt(lam[0] / lam[-1]))


def release(tissue: Tissue, params: ModelParameters, t_total: float, seed: int) -> dict:
    """Squeeze affinely (z × 0.7, x, y × 1/√0.7) and run: the gyration axis ratio every 20 τ."""
    scale = np.array([0.7**-0.5, 0.7**-0.5, 0.7])
    sim = Simulation(Tissue(tissue.positions * scale, tissue.radii), params, dt=0.01, seed=seed)
    rows = []
    for k in range(round(t_total / 20.0) + 1):
        if k:
            sim.advance(2000)
        rows.append({"time": sim.time, "gyration_ratio": gyration_ratio(sim.positions)})
    return {"squeeze": scale.tolist(), "rows": rows}


def fusion(a: Tissue, b: Tissue, params: ModelParameters, t_total: float, seed: int) -> dict:
    tissue, labels, placement = place_droplets(a, b, 0.5)
    sim = Simulation(tissue, params, dt=0.01, seed=seed)
    rows = []
    every = 20.0
    n = round(t_total / every)
    for k in range(n + 1):
        if k:
            sim.advance(round(every / 0.01))
        pos = sim.positions
        geo = fusion_geometry(pos, labels)
        rows.append(
            {
                "time": sim.time,
                "aspect_ratio": hull_aspect_ratio(pos).aspect_ratio,
                "gyration_ratio": gyration_ratio(pos),
                **geo.to_dict(),
                "clusters": contact_network(pos, sim.radii).clusters,
            }
        )
    return {"placement": placement, "rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reading", choices=["per_cell", "per_pair"], required=True)
    ap.add_argument("--sigma", type=float, required=True, help="active force σ")
    ap.add_argument("--pt", type=float, required=True, help="persistence time p_t (τ)")
    ap.add_argument("--gamma", type=float, default=0.04, help="adhesion Γ")
    ap.add_argument("--cells", type=int, default=500)
    ap.add_argument("--equilibrate", type=float, default=200.0, help="τ before compression")
    ap.add_argument("--hold", type=float, default=1000.0, help="compression hold (τ)")
    ap.add_argument("--fusion-time", type=float, default=3000.0, help="fusion run (τ)")
    ap.add_argument("--release-time", type=float, default=600.0, help="release run (τ)")
    ap.add_argument("--ring", choices=RING_POINTS, default=None, help="ring-point reading")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--hertz", action="store_true", help="also the Hertz-law dynamics")
    ap.add_argument("--skip", default="", help="comma list of stages to skip")
    ap.add_argument(
        "--rounding-at-fit",
        action="store_true",
        help="round at the paper's ratios (σ/0.88, p_t·0.1/0.07) of this point, not the "
        "reading's default rounding parameters",
    )
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    skip = set(filter(None, args.skip.split(",")))
    params = ModelParameters(
        adhesion=args.gamma,
        active_force=args.sigma,
        persistence_time=args.pt,
        active_scope=args.reading,
        **({"ring_point": args.ring} if args.ring else {}),
    )
    path = out / "scorecard.json"
    card = json.loads(path.read_text()) if path.exists() else {}
    card.update(
        reading=params.reading, parameters=params.to_dict(), seed=args.seed, cells=args.cells
    )
    walls = card.setdefault("wall_time_s", {})

    def save() -> None:
        write_json(path, json_clean(card))

    t0 = time.perf_counter()
    rounding = rounding_parameters(args.reading, params.ring_point)
    if args.rounding_at_fit:
        rounding = dataclasses.replace(
            params,
            active_force=round(args.sigma / 0.88, 3),
            persistence_time=round(args.pt * 0.1 / 0.07, 3),
        )
    cube, report = prepare_droplet(args.cells, args.seed, rounding=rounding, initial_shape="cube")
    card["rounding"] = {
        k: getattr(report, k)
        for k in (
            "rounding_time",
            "stationary",
            "rounded",
            "asphericity_initial",
            "asphericity_final",
            "asphericity_ball",
        )
    }
    card["rounding"]["parameters"] = report.rounding
    card["rounding"]["gyration_ratio"] = gyration_ratio(cube.positions)
    drop = equilibrate(cube, params, args.equilibrate, args.seed)
    card["rounding"]["asphericity_after_equilibration"] = 1.0 - hull_shape(drop.positions)[1]
    card["equilibrated"] = contact_network(drop.positions, drop.radii).to_dict()
    walls["droplet"] = time.perf_counter() - t0
    save()

    if "gofr" not in skip:
        t0 = time.perf_counter()
        card["gofr"] = {"best_fit": gofr_summary(drop, params, args.seed)}
        js, jp = JAMMED[args.reading]
        jammed = ModelParameters(
            adhesion=args.gamma,
            active_force=js,
            persistence_time=jp,
            active_scope=args.reading,
            ring_point=params.ring_point,
        )
        card["gofr"]["jammed"] = {"sigma": js, "p_t": jp, **gofr_summary(drop, jammed, args.seed)}
        walls["gofr"] = time.perf_counter() - t0
        save()

    if "compression" not in skip:
        t0 = time.perf_counter()
        summ = run_compression(
            drop, out / "compression", parameters=params, hold_time=args.hold, quiet=True,
            seed=args.seed, bootstrap=50,
        )  # fmt: skip
        import pandas as pd

        f = pd.read_csv(out / "compression" / "force.csv")
        t_stop = summ["setup"]["stop_time"]
        hold = f[f.time > t_stop + 0.5 * args.hold]
        top = block_error(hold.force_top.to_numpy())
        bottom = block_error(hold.force_bottom.to_numpy())
        card["compression"] = {
            "plateau_force_top": {"value": top[0], "error": top[1], "unit": "K*R"},
            "plateau_force_bottom": {"value": bottom[0], "error": bottom[1], "unit": "K*R"},
            "positive_plateau": bool(top[0] > 2 * top[1]),
            "summary": {
                k: summ.get(k)
                for k in ("relaxation_time", "F_eq", "R1", "R2", "R3", "surface_tension")
            },
        }
        walls["compression"] = time.perf_counter() - t0
        save()

    if "release" not in skip:
        t0 = time.perf_counter()
        card["release"] = release(drop, params, args.release_time, args.seed)
        walls["release"] = time.perf_counter() - t0
        save()

    if "fusion" not in skip:
        t0 = time.perf_counter()
        cube_b, _ = prepare_droplet(
            args.cells, args.seed + 1, rounding=rounding, initial_shape="cube"
        )
        drop_b = equilibrate(cube_b, params, args.equilibrate, args.seed + 1)
        card["fusion"] = fusion(drop, drop_b, params, args.fusion_time, args.seed)
        walls["fusion"] = time.perf_counter() - t0
        save()

    if args.hertz and "hertz" not in skip:
        t0 = time.perf_counter()
        run = PointRun(dt=0.01, steps=52_000, transient_steps=2_000, output_every=100)
        config = {
            "measure": ["D", "alpha", "t_c", "tau_star", "phi"],
            "remove_rotation": True,
            "phi_method": "hull",
        }
        rows = {}
        for law in ("harmonic", "hertz"):
            model = {**params.to_dict(), "contact_law": law}
            vals = []
            for s in (0, 1):
                rec = simulate(cube.positions, cube.radii, model, run, seed=100 + s)
                obs = measure(rec["frames"], rec["times"], rec["radii"], config)
                vals.append({k: obs[k] for k in ("D", "alpha", "t_c", "tau_star", "phi")})
            rows[law] = {
                k: {
                    "value": float(np.mean([v[k] for v in vals])),
                    "error": float(np.std([v[k] for v in vals], ddof=1) / np.sqrt(len(vals))),
                }
                for k in vals[0]
            }
        card["contact_law"] = rows
        walls["hertz"] = time.perf_counter() - t0
        save()
    print(json.dumps({k: v for k, v in card.items() if k not in ("gofr", "fusion")}, indent=1))


if __name__ == "__main__":
    main()
