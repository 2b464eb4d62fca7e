"""The paper's argument end to end: tracks → phase slice → sensitivities → compression → fusion.

:func:`reproduce` runs the stages in order at a preset (default ``ectoderm``) and writes

- ``DIR/summary.json``: every stage's options, status, wall time and results, and the rows
  of the report's table (numbers and their formatted text);
- ``DIR/report.md`` and ``DIR/report.html`` (self-contained: figures embedded as base64
  PNG) with one table ``| claim | paper (simulation) | experiment | activetissue | agrees? |``
  generated from those rows;
- ``DIR/figures/*.png``: Fig. 2E–F (MSD, α₂), Fig. 3A–B (phase slices with the jamming line
  and the best fit), Fig. 4F (force curve and fits), Fig. 5F (aspect ratio and fit), g(r)
  liquid against jammed, fusion snapshots.

Stages
------
``tracks``
    Droplets at the preset (``seeds`` of them), run, and measured as the paper does (D and α
    from the 80–90 % MSD-rank window, t_c at the α₂ peak, τ* = D t_c/R², φ from the hull),
    the rigid rotation removed; g(r) of the interior at the preset and at a jammed point
    (the paper's jammed example, σ 0.57, p_t 0.01, scaled by the preset's σ/0.88 and
    p_t/0.07). Physical units from the preset.
``phase``
    Slices through the preset: σ × p_t at the preset's Γ, σ × Γ at its p_t; D and φ at
    each point (one run each); the jamming line D = 1e-4 R²/τ.
``sensitivity``
    (∂O/∂x)(x/O) of D and φ by central differences at ±``step`` (paired seeds,
    :func:`activetissue.sweep.sensitivity.sensitivity_from_rows`); the −20 % points answer
    the paper's "σ or p_t 20 % lower arrests the tissue".
``compression``
    The tensiometer on ``seeds`` droplets (:func:`~activetissue.protocols.compression.
    run_compression`), or existing runs (``compression_runs``); mean ± standard deviation
    over seeds (:func:`~activetissue.protocols.compression.combine_seeds`).
``fusion``
    Two droplets (:func:`~activetissue.protocols.fusion.run_fusion`), or an existing run
    (``fusion_run``, finished or not), analysed by
    :func:`~activetissue.protocols.fusion.analyze_fusion_run` with the compression stage's
    surface tension for Young's rescaling.
``readings`` (only when asked)
    The paper's best fit under every reading (:func:`~activetissue.protocols.reproduction.
    run_readings`), a section of the report.

Each stage's result is cached in ``DIR/<stage>/result.json`` with its options; a stage whose
cache matches its options is not run again (resumable). A stage that fails keeps the others:
its rows say "not run" with the reason. ``progress(t, total, status)`` is called as work is
done: ``t`` and ``total`` in cell-steps (the estimated cost), ``status`` with the ``stage``,
``elapsed_s`` and ``eta_s`` (from the rate so far).

"Agrees" in the table means within two combined standard errors (the quoted errors of the
two values in quadrature); where the reference is a range the paper states (φ within 10 % of
1, τ* in 0.03–0.08) it means inside the range; otherwise the ratio is given.
"""

from __future__ import annotations

import base64
import html
import json
import logging
import math
import os
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.errors import UserError
from activetissue.io.jsonio import json_clean, write_json
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.paper import paper_values, value

logger = logging.getLogger(__name__)

Progress = Callable[[float, float, dict[str, Any]], None]
STAGES = ("tracks", "phase", "sensitivity", "tension", "compression", "fusion", "readings")
DEFAULT_STAGES = STAGES[:-1]
MODES = ("quick", "full")
DT = 0.01
SENSITIVITY_PARAMETERS = ("adhesion", "active_force", "persistence_time")

# Sizes of each mode. "full" is the paper's: 1,000 cells, 500 τ after a 20 τ transient,
# compression held until a plateau (3,000 τ), 2 × 1,000 cells fused until the AR plateau.
SIZES: dict[str, dict[str, dict[str, Any]]] = {
    "quick": {
        "droplet": {"min_rounding_time": 30.0, "max_rounding_time": 60.0},
        "tracks": {
            "cells": 300,
            "duration": 220.0,
            "transient": 20.0,
            "seeds": 2,
            "jammed_duration": 80.0,
        },
        "phase": {
            "cells": 200,
            "duration": 120.0,
            "transient": 20.0,
            "active_force": [0.3, 0.45, 0.6, 0.735, 0.9],
            "persistence_time": [0.02, 0.04, 0.07],
            "adhesion": [0.02, 0.04, 0.1],
        },
        "sensitivity": {
            "cells": 200,
            "duration": 120.0,
            "transient": 20.0,
            "seeds": 2,
            "step": 0.2,
        },
        "tension": {"cells": 250, "equilibrate": 50.0, "duration": 150.0},
        "compression": {"cells": 200, "hold_time": 200.0, "seeds": 3, "output_every": 5.0},
        "fusion": {"cells": 150, "duration": 1000.0, "measure_every": 10.0},
        "readings": {"cells": 200, "duration": 120.0},
    },
    "full": {
        "droplet": {"min_rounding_time": 100.0, "max_rounding_time": 300.0},
        "tracks": {
            "cells": 1000,
            "duration": 520.0,
            "transient": 20.0,
            "seeds": 3,
            "jammed_duration": 300.0,
        },
        "phase": {
            "cells": 1000,
            "duration": 520.0,
            "transient": 20.0,
            "active_force": [0.3, 0.4, 0.5, 0.6, 0.735, 0.9, 1.0],
            "persistence_time": [0.02, 0.04, 0.07, 0.1],
            "adhesion": [0.02, 0.04, 0.1, 0.2],
        },
        "sensitivity": {
            "cells": 1000,
            "duration": 520.0,
            "transient": 20.0,
            "seeds": 4,
            "step": 0.2,
        },
        "tension": {"cells": 1000, "equilibrate": 100.0, "duration": 1000.0},
        "compression": {"cells": 1000, "hold_time": 3000.0, "seeds": 3, "output_every": 5.0},
        "fusion": {
            "cells": 1000,
            "duration": 50000.0,
            "measure_every": 10.0,
            "plateau_stop": True,
            "checkpoint_every": 250.0,
        },
        "readings": {"cells": 1000, "duration": 520.0},
    },
}


# -- sizes and context --------------------------------------------------------------------
def stage_sizes(
    mode: str = "quick",
    *,
    cells: int | dict[str, int] | None = None,
    time_scale: float | None = None,
) -> dict[str, dict[str, Any]]:
    """The sizes of each stage in ``mode``, with ``cells`` and ``time_scale`` applied.

    ``cells`` replaces every droplet size (per droplet in fusion), or, as a dict, those of
    the stages named (``{"tracks": 1000, "phase": 300}``); ``time_scale`` multiplies every
    run length (durations, hold, rounding), with the transient kept at most half of a run.
    """
    if mode not in MODES:
        raise UserError(f"mode: {mode!r} is not one of {', '.join(MODES)}")
    sizes = json.loads(json.dumps(SIZES[mode]))
    if cells is not None:
        per = cells if isinstance(cells, dict) else {k: cells for k in sizes if k != "droplet"}
        for stage, n in per.items():
            if stage not in sizes or stage == "droplet":
                raise UserError(f"cells: unknown stage {stage!r}")
            if isinstance(n, bool) or not isinstance(n, int) or n < 20:
                raise UserError(f"cells: {n!r} must be an integer >= 20")
            sizes[stage]["cells"] = n
    if time_scale is not None:
        if not (
            isinstance(time_scale, int | float) and 0 < time_scale and math.isfinite(time_scale)
        ):
            raise UserError(f"time_scale: {time_scale!r} must be a number > 0")
        for s in sizes.values():
            for key in (
                "duration",
                "hold_time",
                "jammed_duration",
                "min_rounding_time",
                "max_rounding_time",
            ):
                if key in s:
                    s[key] = round(float(s[key]) * time_scale, 6)
            if "transient" in s:
                s["transient"] = min(float(s["transient"]), 0.5 * float(s["duration"]))
    return sizes


class _Tracker:
    """Work done in cell-steps, and the ETA from the rate so far."""

    def __init__(self, total: float, callback: Progress | None) -> None:
        self.total, self.done, self.callback = max(total, 1.0), 0.0, callback
        self.start = time.perf_counter()
        self.stage = ""

    def add(self, work: float, **status: Any) -> None:
        self.done = min(self.done + work, self.total)
        self.report(**status)

    def report(self, **status: Any) -> None:
        if self.callback is None:
            return
        elapsed = time.perf_counter() - self.start
        eta = elapsed / self.done * (self.total - self.done) if self.done > 0 else math.nan
        self.callback(
            self.done,
            self.total,
            {"stage": self.stage, "elapsed_s": elapsed, "eta_s": eta, **status},
        )


class _Context:
    def __init__(self, out: Path, params: ModelParameters, preset: str, sizes, tracker, seed):
        from activetissue.analysis.tensiometry import SimulationUnits
        from activetissue.presets import load_preset

        self.out, self.params, self.preset, self.sizes = out, params, preset, sizes
        self.tracker, self.seed = tracker, seed
        p = load_preset(preset)
        self.preset_record = p.to_dict()
        self.units = SimulationUnits(p.length_unit_um, p.time_unit_s, p.force_unit_dyn)
        self.unit_errors = {k: float(v.get("error", 0.0)) for k, v in p.units.items()}

    def droplet(self, cells: int, seed: int, shape: str = "cube") -> Tissue:
        """A rounded droplet (cached in DIR/droplets/): the paper's rounded cube, or a ball
        carved from a packing and settled under the preset (``shape="ball"``)."""
        from activetissue.io.trajectory import read_frame
        from activetissue.protocols.droplet import prepare_droplet, save_droplet

        d = self.sizes["droplet"]
        tag = "" if shape == "cube" else f"-{shape}"
        name = f"n{cells}-s{seed}-r{d['max_rounding_time']:g}{tag}.gsd"
        path = self.out / "droplets" / name
        if path.is_file():
            pos, radii, _ = read_frame(path)
            return Tissue(pos, radii)
        path.parent.mkdir(parents=True, exist_ok=True)
        tissue, report = prepare_droplet(
            cells,
            seed,
            initial_shape=shape,
            rounding=self.params if shape == "ball" else None,
            min_rounding_time=d["min_rounding_time"],
            max_rounding_time=d["max_rounding_time"],
        )
        save_droplet(path, tissue, report)
        return tissue


def _snap(p_t: float) -> float:
    """A persistence time as the engine runs it (a whole number of steps)."""
    return round(max(1, round(p_t / DT)) * DT, 6)


def measure_frames(frames: np.ndarray, times: np.ndarray, radii: np.ndarray) -> dict[str, Any]:
    """D, α, t_c, τ*, α₂ max, φ and clusters of recorded frames, as the paper measures them.

    The sweeps' observable (:func:`activetissue.sweep.observables.measure`): MSD and α₂ by
    :class:`~activetissue.analysis.glassy.GlassyDynamics` (rigid rotation removed, R = 1),
    φ from the hull averaged over 20 frames, clusters of the last frame's contact network;
    ``curve_*`` are 64 log-spaced lags of the MSD and α₂.
    """
    from activetissue.sweep.observables import measure

    config = {
        "measure": ["D", "alpha", "t_c", "tau_star", "phi", "clusters"],
        "remove_rotation": True,
        "t_c_min_lag": 0.0,
        "phi_frames": 20,
        "phi_method": "hull",
    }
    out = measure(frames, times, radii, config, curve_points=64)
    out["D_resolved"] = bool(out["D_resolved"])
    out["t_c_resolved"] = bool(out["t_c_resolved"])
    out.pop("phi_error", None)
    out.pop("largest_cluster", None)
    out.pop("D_fit", None)
    return out


def _run_and_measure(
    ctx: _Context,
    tissue: Tissue,
    params: ModelParameters,
    duration: float,
    transient: float,
    seed: int,
    *,
    gofr_frames: int = 0,
    status: str = "",
) -> dict[str, Any]:
    """Run a droplet, record a frame every 1 τ after the transient, measure like the paper."""
    from activetissue.model.integrator import Simulation
    from activetissue.protocols.runner import Every, run_loop

    sim = Simulation(tissue, params, dt=DT, seed=seed)
    n_cells = tissue.n_cells
    steps_t = int(round(transient / DT))
    run_loop(sim, steps_t)
    ctx.tracker.add(n_cells * steps_t, message=status)
    n_frames = int(round((duration - transient) / 1.0)) + 1
    frames = np.empty((n_frames, n_cells, 3))
    frames[0] = sim.positions
    every = int(round(1.0 / DT))
    k_frame = [1]

    def record(s: Simulation) -> None:
        k = k_frame[0]
        frames[k] = s.positions
        k_frame[0] += 1
        if k % 20 == 0 or k == n_frames - 1:
            ctx.tracker.add(n_cells * every * (k - (k - 1) // 20 * 20), message=status)

    run_loop(sim, (n_frames - 1) * every, [Every(every, record, phase=steps_t)])
    out = measure_frames(frames, np.arange(n_frames) * 1.0, sim.radii)
    if gofr_frames:
        out["gofr"] = _gofr(frames[-gofr_frames:])
    return out


def _gofr(frames: np.ndarray) -> dict[str, Any]:
    from activetissue.analysis.structure import outer_radius, pair_correlation

    radius = outer_radius(frames[-1], np.ones(frames.shape[1]), method="hull")
    r_max = float(min(4.6, max(1.5, 0.45 * radius)))
    gs, r = [], None
    for pos in frames[:: max(1, len(frames) // 10)]:
        try:
            g = pair_correlation(pos, r_max, dr=0.05)
        except UserError:
            continue
        gs.append(g.g)
        r = g.r
    if r is None:
        return {"r": [], "g": [], "r_max": r_max}
    g = np.nanmean(np.array(gs), axis=0)
    return {"r": r.tolist(), "g": g.tolist(), "r_max": r_max, **gofr_peaks(r, g)}


def gofr_peaks(r: np.ndarray, g: np.ndarray) -> dict[str, Any]:
    """First peak of g(r), and the maxima of its second shell ([1.55, 2.2] × the first's r).

    g is smoothed over 5 bins; a split second peak is two maxima above 1 at least 0.15 × the
    first peak's r apart (a jammed packing's √3·d and 2·d are 0.27·d apart).
    """
    r, g = np.asarray(r, float), np.nan_to_num(np.asarray(g, float))
    if len(r) == 0:
        return {"first_peak": None, "second_shell_maxima": [], "split_second_peak": False}
    first = int(np.argmax(np.where(r < 2.6, g, -np.inf)))
    d1 = float(r[first])
    smooth = np.convolve(g, np.ones(5) / 5, mode="same")
    idx = np.flatnonzero((r > 1.55 * d1) & (r < 2.2 * d1))
    maxima = [
        float(r[k])
        for k in idx[1:-1]
        if smooth[k] > smooth[k - 1] and smooth[k] >= smooth[k + 1] and smooth[k] > 1.0
    ]
    split = len(maxima) >= 2 and (max(maxima) - min(maxima)) >= 0.15 * d1
    return {
        "first_peak": {"r": d1, "g": float(g[first])},
        "second_shell_maxima": maxima,
        "split_second_peak": bool(split),
    }


def _mean_sd(values: Sequence[float | None]) -> tuple[float | None, float | None, int]:
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    if not v:
        return None, None, 0
    return float(np.mean(v)), (float(np.std(v, ddof=1)) if len(v) > 1 else None), len(v)


# -- stages -------------------------------------------------------------------------------
def _stage_tracks(ctx: _Context, opts: dict[str, Any]) -> dict[str, Any]:
    s = opts["sizes"]
    runs = []
    for k in range(s["seeds"]):
        drop = ctx.droplet(s["cells"], ctx.seed + k)
        runs.append(
            _run_and_measure(
                ctx,
                drop,
                ctx.params,
                s["duration"],
                s["transient"],
                ctx.seed + k,
                gofr_frames=20 if k == 0 else 0,
                status=f"tracks seed {ctx.seed + k}",
            )
        )
    jp = opts["jammed"]
    jammed = replace(
        ctx.params, active_force=jp["active_force"], persistence_time=jp["persistence_time"]
    )
    jam = _run_and_measure(
        ctx,
        ctx.droplet(s["cells"], ctx.seed),
        jammed,
        s["jammed_duration"],
        min(s["transient"], 0.5 * s["jammed_duration"]),
        ctx.seed,
        gofr_frames=20,
        status="tracks jammed g(r)",
    )
    res: dict[str, Any] = {"runs": [{k: v for k, v in r.items() if k != "gofr"} for r in runs]}
    for key in ("D", "alpha", "t_c", "tau_star", "phi", "alpha2_max"):
        m, sd, n = _mean_sd([r.get(key) for r in runs])
        res[key] = {"value": m, "error": sd, "n": n}
    u = ctx.units
    d_phys = u.length_um**2 / u.time_min(1.0)
    res["D_physical"] = {
        "value": None if res["D"]["value"] is None else res["D"]["value"] * d_phys,
        "error": None if res["D"]["error"] is None else res["D"]["error"] * d_phys,
        "unit": "um^2/min",
    }
    res["t_c_physical"] = {
        "value": None if res["t_c"]["value"] is None else u.time_min(res["t_c"]["value"]),
        "error": None if res["t_c"]["error"] is None else u.time_min(res["t_c"]["error"]),
        "unit": "min",
    }
    res["gofr"] = {"best_fit": runs[0].get("gofr"), "jammed": jam.get("gofr")}
    res["jammed"] = {**jp, "D": jam.get("D"), "phi": jam.get("phi")}
    res["clusters"] = [r.get("clusters") for r in runs]
    return res


def _stage_phase(ctx: _Context, opts: dict[str, Any]) -> dict[str, Any]:
    s = opts["sizes"]
    drop = ctx.droplet(s["cells"], ctx.seed)
    base = ctx.params
    done: dict[tuple[float, float, float], dict[str, Any]] = {}

    def point(gamma: float, sigma: float, p_t: float) -> dict[str, Any]:
        key = (gamma, sigma, _snap(p_t))
        if key not in done:
            params = replace(base, adhesion=gamma, active_force=sigma, persistence_time=key[2])
            try:
                r = _run_and_measure(
                    ctx,
                    drop,
                    params,
                    s["duration"],
                    s["transient"],
                    ctx.seed,
                    status=f"phase Γ {gamma:g} σ {sigma:g} p_t {key[2]:g}",
                )
                done[key] = {"D": r["D"], "phi": r["phi"], "alpha": r["alpha"], "status": "ok"}
            except Exception as exc:  # an unstable point is a result of the slice
                done[key] = {"D": None, "phi": None, "status": f"{type(exc).__name__}: {exc}"}
        return done[key]

    sig, pts, gams = s["active_force"], [_snap(p) for p in s["persistence_time"]], s["adhesion"]
    slices = {}
    for name, ys, ykey, fixed in (
        ("sigma_pt", pts, "persistence_time", {"adhesion": base.adhesion}),
        ("sigma_gamma", gams, "adhesion", {"persistence_time": _snap(base.persistence_time)}),
    ):
        grid_d = np.full((len(ys), len(sig)), np.nan)
        grid_phi = np.full((len(ys), len(sig)), np.nan)
        for i, yv in enumerate(ys):
            for j, xv in enumerate(sig):
                kw = {**fixed, ykey: yv}
                r = point(kw["adhesion"], xv, kw["persistence_time"])
                grid_d[i, j] = r["D"] if r["D"] is not None else np.nan
                grid_phi[i, j] = r["phi"] if r["phi"] is not None else np.nan
        slices[name] = {
            "x": list(sig),
            "y": list(ys),
            "x_key": "active_force",
            "y_key": ykey,
            "fixed": fixed,
            "D": grid_d.tolist(),
            "phi": grid_phi.tolist(),
        }
    best = point(base.adhesion, base.active_force, base.persistence_time)
    jam = paper_values()["simulation"]["constraints"]["jamming_D"]
    sp = slices["sigma_pt"]
    arrested = [
        {"active_force": sig[j], "persistence_time": pts[i], "D": sp["D"][i][j]}
        for i in range(len(pts))
        for j in range(len(sig))
        if sp["D"][i][j] is not None and math.isfinite(sp["D"][i][j]) and sp["D"][i][j] < jam
    ]
    return {
        "slices": slices,
        "best_fit": best,
        "jamming_D": jam,
        "arrested": arrested,
        "points": len(done),
    }


def _stage_sensitivity(ctx: _Context, opts: dict[str, Any]) -> dict[str, Any]:
    s = opts["sizes"]
    p = ctx.params
    at = {x: float(getattr(p, x)) for x in SENSITIVITY_PARAMETERS}
    points = [{"role": "center", **at}]
    for x in SENSITIVITY_PARAMETERS:
        for sign, role in ((1, "+"), (-1, "-")):
            q = {"role": f"{x}{role}", **at}
            q[x] = at[x] * (1 + sign * s["step"])
            points.append(q)
    for q in points:
        q["persistence_time"] = _snap(q["persistence_time"])
    vals: dict[str, dict[str, list[float]]] = {"D": {}, "phi": {}}
    rows = []
    for k in range(s["seeds"]):
        drop = ctx.droplet(s["cells"], ctx.seed + k)
        for i, q in enumerate(points):
            params = replace(p, **{x: q[x] for x in SENSITIVITY_PARAMETERS})
            status = "ok"
            try:
                r = _run_and_measure(
                    ctx,
                    drop,
                    params,
                    s["duration"],
                    s["transient"],
                    ctx.seed + k,
                    status=f"sensitivity {q['role']} seed {k}",
                )
                d, phi = r["D"], r["phi"]
            except Exception:  # an unstable point: a missing replicate
                d = phi = math.nan
                status = "unstable"
            d = d if d is not None else math.nan
            vals["D"].setdefault(q["role"], []).append(d)
            vals["phi"].setdefault(q["role"], []).append(phi)
            rows.append({"point": i, "replicate": k, "status": status, "D": d, "phi": phi})
    # The sweeps' estimator (paired differences over replicates sharing seed and droplet).
    import pandas as pd

    from activetissue.sweep.sensitivity import sensitivity_from_rows

    sens, _center, per_point = sensitivity_from_rows(
        pd.DataFrame(rows), points, SENSITIVITY_PARAMETERS
    )
    return {
        "sensitivity": sens,
        "points": per_point,
        "step": s["step"],
        "seeds": s["seeds"],
        "values": vals,
    }


def _stage_compression(ctx: _Context, opts: dict[str, Any]) -> dict[str, Any]:
    from activetissue.protocols.compression import (
        analyze_compression_run,
        combine_seeds,
        run_compression,
    )

    s = opts["sizes"]
    dirs = [Path(d) for d in opts.get("runs") or []]
    if not dirs:
        for k in range(s["seeds"]):
            seed = ctx.seed + k
            d = ctx.out / "compression" / f"seed{seed}"
            want = {"hold_time": s["hold_time"], "seed": seed, "cells": s["cells"]}
            if not _run_matches(d, want):
                drop = ctx.droplet(s["cells"], seed, shape="ball")  # round from the start
                last = {"t": 0.0}

                def prog(t: float, _n: float, _s: dict[str, Any], last=last, seed=seed) -> None:
                    ctx.tracker.add(
                        s["cells"] * (t - last["t"]) / DT, message=f"compression seed {seed}"
                    )
                    last["t"] = t

                run_compression(
                    drop,
                    d,
                    parameters=ctx.params,
                    seed=seed,
                    hold_time=s["hold_time"],
                    output_every=s["output_every"],
                    bootstrap=0,
                    progress=prog,
                    quiet=True,
                )
            else:
                ctx.tracker.add(s["cells"] * (s["hold_time"] + 5) / DT)
            dirs.append(d)
    runs = []
    for d in dirs:
        r = analyze_compression_run(d, units=ctx.units, bootstrap=30)
        fit = r.pop("_fit")
        r["curve"] = _force_curve(d, r["stop_time"])
        r["single_fit"] = {
            "t0": fit.t0,
            "plateau": fit.plateau,
            "amplitude": fit.amplitude,
            "tau": fit.tau,
            "converged": fit.converged,
        }
        geo = r.pop("geometry", None) or {}
        r["contacts"] = {
            "top_mean": geo.get("contacts_top_mean"),
            "lost": geo.get("contact_layer_fallback", []),
            "profile_z": geo.get("profile_z"),
            "profile_r": geo.get("profile_r"),
            "bottom_mean": geo.get("contacts_bottom_mean"),
        }
        runs.append(r)
    combined = combine_seeds(runs)
    combined["contacts_top_mean"] = [r["contacts"]["top_mean"] for r in runs]
    combined["contacts_bottom_mean"] = [r["contacts"]["bottom_mean"] for r in runs]
    combined["force_balance"] = [r["force_balance"] for r in runs]
    combined["closing"] = sorted({r["closing"] for r in runs})
    combined["contact_lost"] = [r["contacts"]["lost"] for r in runs]
    return {"runs": runs, "combined": combined, "sources": [str(d) for d in dirs]}


TENSION_MIN_CELLS = 200
"""A slab of 2 × 2 tiles needs about 180 cells to leave a gap in z (protocols.tension)."""


def _stage_tension(ctx: _Context, opts: dict[str, Any]) -> dict[str, Any]:
    """γ of a periodic slab by the virial of every pair force (no plates, no fit)."""
    from activetissue.protocols.tension import run_tension

    s = opts["sizes"]
    cells = max(int(s["cells"]), TENSION_MIN_CELLS)
    summary = run_tension(
        ctx.out / "tension" / "run",
        parameters=ctx.params,
        cells=cells,
        seed=ctx.seed,
        equilibrate=s["equilibrate"],
        duration=s["duration"],
        quiet=True,
    )
    ctx.tracker.add(cells * (s["equilibrate"] + s["duration"]) / DT, message="tension slab")
    return {
        key: summary[key]
        for key in (
            "surface_tension",
            "cells",
            "slab_thickness",
            "cells_outside_slab",
            "duration",
            "samples",
        )
    }


def _run_matches(d: Path, want: dict[str, Any]) -> bool:
    p = d / "summary.json"
    if not p.is_file():
        return False
    s = json.loads(p.read_text())
    return (
        s.get("status") == "complete"
        and s.get("seed") == want["seed"]
        and s.get("options", {}).get("hold_time") == want["hold_time"]
        and s.get("droplet", {}).get("cells") == want["cells"]
        # A run made before both plates closed is not the protocol measured now.
        and s.get("options", {}).get("closing", "top") == want.get("closing", "both")
    )


def _force_curve(d: Path, t_stop: float, points: int = 600) -> dict[str, list[float]]:
    """The force curve for the figure: means over log-spaced bins of the time since the stop."""
    import pandas as pd

    tab = pd.read_csv(d / "force.csv")
    t, f = tab["time"].to_numpy(float), tab["force_top"].to_numpy(float)
    x = t - t_stop
    keep = x > 0
    x, f = x[keep], f[keep]
    if len(x) == 0:
        return {"time": [], "force": [], "stop_time": t_stop}
    edges = np.unique(np.geomspace(x.min(), x.max() * (1 + 1e-9), points))
    idx = np.digitize(x, edges)
    counts = np.bincount(idx, minlength=len(edges) + 1)
    sums_t = np.bincount(idx, weights=x, minlength=len(edges) + 1)
    sums_f = np.bincount(idx, weights=f, minlength=len(edges) + 1)
    ok = counts > 0
    return {
        "time": (sums_t[ok] / counts[ok] + t_stop).tolist(),
        "force": (sums_f[ok] / counts[ok]).tolist(),
        "stop_time": t_stop,
    }


def _stage_fusion(ctx: _Context, opts: dict[str, Any]) -> dict[str, Any]:
    from activetissue.protocols.fusion import analyze_fusion_run, run_fusion

    s = opts["sizes"]
    d = Path(opts["run"]) if opts.get("run") else ctx.out / "fusion" / "run"
    if not opts.get("run"):
        done = d / "summary.json"
        want = {"duration": s["duration"], "cells": s["cells"], "droplet_shape": "ball"}
        made = json.loads(done.read_text()).get("options", {}) if done.is_file() else None
        fresh = made is None or any(made.get(k) != v for k, v in want.items())
        if fresh:
            last = {"t": 0.0}

            def prog(t: float, _total: float, status: dict[str, Any]) -> None:
                ctx.tracker.add(
                    2 * s["cells"] * (t - last["t"]) / DT,
                    message="fusion",
                    aspect_ratio=status.get("aspect_ratio"),
                )
                last["t"] = t

            extra = {k: s[k] for k in ("plateau_stop", "checkpoint_every") if k in s}
            resume = (d / "checkpoint.npz").is_file() and not done.is_file()
            # Balls carved from a packing, settled under the preset: round droplets
            # (protocols.fusion, ``droplet_shape``).
            run_fusion(
                None,
                None,
                d,
                parameters=ctx.params,
                cells=s["cells"],
                droplet_seeds=(ctx.seed, ctx.seed + 1),
                droplet_shape="ball",
                seed=ctx.seed,
                duration=s["duration"],
                measure_every=s["measure_every"],
                bootstrap=0,
                figures=False,
                resume=resume,
                progress=prog,
                quiet=True,
                **extra,
            )
    gamma = opts.get("gamma_sim") or {}
    res = analyze_fusion_run(
        d,
        gamma_sim=gamma.get("value"),
        gamma_sim_error=gamma.get("error"),
        units=ctx.units,
        time_unit_error_s=ctx.unit_errors.get("time_unit_s", 0.0),
        bootstrap=30,
    )
    fits = res.pop("_fits")
    import pandas as pd

    tab = pd.read_csv(d / "aspect_ratio.csv")
    step = max(1, len(tab) // 1500)
    res["series"] = {
        k: tab[k].to_numpy(float)[::step].tolist()
        for k in ("time", "aspect_ratio", "aspect_ratio_2d")
    }
    res["fit_params"] = {
        k: {
            "t0": f.t0,
            "plateau": f.plateau,
            "amplitude": f.amplitude,
            "tau": f.tau,
            "converged": f.converged,
        }
        for k, f in fits.items()
    }
    res["gamma_sim"] = gamma
    _fusion_snapshots(d, ctx.out / "fusion" / "snapshots.npz", res["setup"].get("cells_a"))
    res["snapshots"] = "fusion/snapshots.npz"
    return res


def _fusion_snapshots(run: Path, dest: Path, cells_a: int | None) -> None:
    """Positions at the first, middle and last trajectory frames (for the figure)."""
    import shutil
    import tempfile

    import gsd.hoomd

    from activetissue.io.trajectory import read_trajectory

    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "t.gsd"
        shutil.copyfile(run / "trajectory.gsd", copy)
        with gsd.hoomd.open(str(copy), mode="r") as f:
            n = len(f)
        frames = {}
        for name, i in (("start", 0), ("middle", n // 2), ("end", n - 1)):
            traj = read_trajectory(copy, start=i, stop=i + 1)
            frames[f"{name}_positions"] = traj.positions[0]
            frames[f"{name}_time"] = np.array(float(traj.times[0]))
    n_a = cells_a or len(frames["start_positions"]) // 2
    dest.parent.mkdir(parents=True, exist_ok=True)
    np.savez(dest, labels=(np.arange(len(frames["start_positions"])) >= n_a).astype(int), **frames)


def _stage_readings(ctx: _Context, opts: dict[str, Any]) -> dict[str, Any]:
    from activetissue.protocols.reproduction import READINGS, format_table, run_readings

    s = opts["sizes"]
    readings = [tuple(r) for r in opts.get("readings") or READINGS]
    drop = ctx.droplet(s["cells"], ctx.seed)
    steps = round(s["duration"] / DT)

    def prog(name: str, done: int, total: int, last={"n": None, "d": 0}) -> None:  # noqa: B006
        if name != last["n"]:
            last["n"], last["d"] = name, 0
        ctx.tracker.add(s["cells"] * (done - last["d"]), message=f"reading {name}")
        last["d"] = done

    rows = run_readings(
        drop,
        ctx.out / "readings",
        readings=readings,
        duration=s["duration"],
        skip=min(20.0, 0.2 * s["duration"]),
        seed=ctx.seed,
        progress=prog,
    )
    _ = steps
    return {"rows": rows, "table": format_table(rows)}


_STAGE_FUNCS = {
    "tracks": _stage_tracks,
    "phase": _stage_phase,
    "sensitivity": _stage_sensitivity,
    "tension": _stage_tension,
    "compression": _stage_compression,
    "fusion": _stage_fusion,
    "readings": _stage_readings,
}


def _work(stage: str, s: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost of a stage in cell-steps (for the progress and its ETA)."""
    steps = s.get("duration", 0.0) / DT
    if stage == "tracks":
        return s["cells"] * (s["seeds"] * steps + s["jammed_duration"] / DT)
    if stage == "phase":
        n = len(s["active_force"]) * (len(s["persistence_time"]) + len(s["adhesion"]) - 1)
        return n * s["cells"] * steps
    if stage == "sensitivity":
        return 7 * s["seeds"] * s["cells"] * steps
    if stage == "tension":
        return max(s["cells"], TENSION_MIN_CELLS) * (s["equilibrate"] + s["duration"]) / DT
    if stage == "compression":
        return 0.0 if opts.get("runs") else s["seeds"] * s["cells"] * (s["hold_time"] + 5) / DT
    if stage == "fusion":
        return 0.0 if opts.get("run") else 2 * s["cells"] * steps
    if stage == "readings":
        return len(opts.get("readings") or range(6)) * s["cells"] * steps
    return 0.0


def _file_stamp(path: Path) -> dict[str, Any]:
    """Size and modification time of the files a stage analyses (a running fusion grows)."""
    out = {}
    for name in ("aspect_ratio.csv", "force.csv", "summary.json"):
        f = path / name
        if f.is_file():
            st = f.stat()
            out[name] = [st.st_size, int(st.st_mtime)]
    return out


# -- the driver ---------------------------------------------------------------------------
def reproduce(
    out_dir: str | os.PathLike[str],
    *,
    mode: str = "quick",
    preset: str = "ectoderm",
    reading: str | None = None,
    stages: Sequence[str] | None = None,
    readings: bool | Sequence[tuple[str, str]] = False,
    cells: int | dict[str, int] | None = None,
    time_scale: float | None = None,
    seed: int = 1,
    compression_runs: Sequence[str | os.PathLike[str]] | None = None,
    fusion_run: str | os.PathLike[str] | None = None,
    force: bool = False,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Run the reproduction's stages and write summary.json, report.md and report.html.

    Parameters
    ----------
    out_dir : path
        Output folder (created); stage caches, figures and the report go here.
    mode : {"quick", "full"}
        Reduced sizes (default; about 10 minutes on 2 cores) or the paper's.
    preset : str
        Parameter preset (model values and physical units).
    reading : {"per_cell", "per_pair"}, optional
        The ``active_scope`` to run under (default the preset's).
    stages : sequence of str, optional
        Stages to run (default all but ``readings``); the others are reported from their
        cache when it matches, else as "not run".
    readings : bool or sequence of (scope, xi)
        Add the reading comparison (all six readings when True).
    cells, time_scale
        Replace every droplet size; multiply every run length (toy runs, tests).
    seed : int
        First seed (droplets and dynamics); replicate k uses seed + k.
    compression_runs, fusion_run
        Analyse these existing runs instead of simulating.
    force : bool
        Re-run selected stages even when their cache matches.
    progress : callable(t, total, status), optional
        See the module notes.

    Returns
    -------
    dict
        The content of summary.json.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sizes = stage_sizes(mode, cells=cells, time_scale=time_scale)
    base = ModelParameters.from_dict({"preset": preset})
    params = base if reading is None else replace(base, active_scope=reading)
    chosen = list(stages) if stages is not None else list(DEFAULT_STAGES)
    if readings and "readings" not in chosen:
        chosen.append("readings")
    bad = [s for s in chosen if s not in STAGES]
    if bad:
        raise UserError(f"stages: unknown {', '.join(bad)} (choose from {', '.join(STAGES)})")
    pv = paper_values()["simulation"]
    ratio_s = value(pv["jammed_example"]["active_force"]) / value(
        pv["best_fit"]["ectoderm"]["active_force"]
    )
    ratio_p = value(pv["jammed_example"]["persistence_time"]) / value(
        pv["best_fit"]["ectoderm"]["persistence_time"]
    )
    common = {"parameters": params.to_dict(), "preset": preset, "mode": mode, "seed": seed}
    opts: dict[str, dict[str, Any]] = {
        "tracks": {
            **common,
            "sizes": {**sizes["tracks"], "droplet": sizes["droplet"]},
            "jammed": {
                "active_force": round(params.active_force * ratio_s, 3),
                "persistence_time": _snap(params.persistence_time * ratio_p),
            },
        },
        "phase": {**common, "sizes": {**sizes["phase"], "droplet": sizes["droplet"]}},
        "sensitivity": {**common, "sizes": {**sizes["sensitivity"], "droplet": sizes["droplet"]}},
        "tension": {**common, "sizes": sizes["tension"]},
        "compression": {
            **common,
            "sizes": {**sizes["compression"], "droplet": sizes["droplet"]},
            "runs": [str(p) for p in compression_runs or []],
            "stamps": [_file_stamp(Path(p)) for p in compression_runs or []],
        },
        "fusion": {
            **common,
            "sizes": {**sizes["fusion"], "droplet": sizes["droplet"]},
            "run": None if fusion_run is None else str(fusion_run),
            "stamp": None if fusion_run is None else _file_stamp(Path(fusion_run)),
        },
        "readings": {
            **common,
            "sizes": {**sizes["readings"], "droplet": sizes["droplet"]},
            "readings": None if readings in (True, False) else [list(r) for r in readings],
        },
    }
    total = sum(_work(s, opts[s]["sizes"], opts[s]) for s in chosen)
    tracker = _Tracker(total, progress)
    ctx = _Context(out, params, preset, sizes, tracker, seed)
    results: dict[str, Any] = {}
    for stage in STAGES:
        o = opts[stage]
        if stage == "fusion":  # Young's rescaling uses the measured tension
            o["gamma_sim"] = _measured_gamma(results.get("compression"), results.get("tension"))
        cache = out / stage / "result.json"
        cached = json.loads(cache.read_text()) if cache.is_file() else None
        same = cached is not None and cached.get("options") == json_clean(o)
        if stage not in chosen:
            if same and cached.get("status") == "ok":
                results[stage] = cached
            else:
                why = "not selected (--stages)" if stage != "readings" else "not asked (--readings)"
                results[stage] = {"status": "not run", "reason": why}
            continue
        if same and cached.get("status") == "ok" and not force:
            results[stage] = cached
            tracker.add(_work(stage, o["sizes"], o), message=f"{stage}: cached")
            continue
        tracker.stage = stage
        tracker.report(message=f"{stage}: starting")
        t0 = time.perf_counter()
        try:
            res = _STAGE_FUNCS[stage](ctx, o)
            record = {"status": "ok", "options": o, "result": res}
        except Exception as exc:  # one failed stage never loses the others
            logger.warning("stage %s failed: %s", stage, exc)
            record = {
                "status": "failed",
                "options": o,
                "reason": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(limit=6),
            }
        record["wall_time_s"] = time.perf_counter() - t0
        (out / stage).mkdir(parents=True, exist_ok=True)
        write_json(cache, record)
        results[stage] = json.loads(json.dumps(json_clean(record)))
    summary = {
        "mode": mode,
        "preset": preset,
        "preset_record": ctx.preset_record,
        "parameters": params.to_dict(),
        "reading": params.active_scope,
        "seed": seed,
        "sizes": sizes,
        "stages": results,
        "units": ctx.units.to_dict(),
        "unit_errors": ctx.unit_errors,
    }
    summary["rows"] = report_rows(summary)
    write_json(out / "summary.json", summary)
    figures = make_figures(summary, out)
    summary["figures"] = {k: str(Path(v).relative_to(out)) for k, v in figures.items()}
    write_json(out / "summary.json", summary)
    (out / "report.md").write_text(render_markdown(summary), encoding="utf-8")
    (out / "report.html").write_text(render_html(summary, out), encoding="utf-8")
    return summary


def _measured_gamma(
    comp: dict[str, Any] | None, tension: dict[str, Any] | None = None
) -> dict[str, Any] | None:
    """The measured γ (K) for Young's rescaling: the slab's (no plates, no fit) when the
    tension stage ran, else the compression stage's contact form, else its R3 alternative."""
    if tension and tension.get("status") == "ok":
        q = tension["result"]["surface_tension"]
        if q.get("value") is not None and q["value"] > 0:
            return {"value": q["value"], "error": q.get("error"), "law": "slab", "n": 1}
    if not comp or comp.get("status") != "ok":
        return None
    c = comp["result"]["combined"]
    for key in ("surface_tension", "surface_tension_R3"):
        q = c.get(key) or {}
        if q.get("value") is not None and q["value"] > 0:
            err = q.get("error")
            if err is None and q.get("values"):
                err = abs(q["value"])  # one seed: no spread, take 100 %
            return {"value": q["value"], "error": err, "law": key, "n": q.get("n")}
    return None


# -- rows of the table ------------------------------------------------------------------------
def fmt(x: float | None, err: float | None = None, digits: int = 3) -> str:
    """A number (and error) for the table; "—" for a missing value."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    s = f"{x:.{digits}g}"
    if err is not None and math.isfinite(err) and err > 0:
        s += f" ± {err:.2g}"
    return s


def agreement(
    ours: float | None,
    ours_err: float | None,
    ref: float | None,
    ref_err: float | None = None,
    *,
    k: float = 2.0,
    ref_range: tuple[float, float] | None = None,
) -> tuple[bool | None, str]:
    """Within ``k`` combined standard errors (or inside ``ref_range``), else the ratio.

    A value whose own error is as large as itself decides nothing: it reads
    "not decided" (e.g. t_c = 128 ± 160 min against ~20 would agree only through its error).
    """
    if ours is None or (ref is None and ref_range is None):
        return None, "—"
    if ours_err is not None and math.isfinite(ours_err) and ours_err >= abs(ours) > 0:
        return None, f"not decided (error {ours_err:.2g} as large as the value {ours:.2g})"
    e = math.hypot(ours_err or 0.0, ref_err or 0.0)
    if ref_range is not None:
        lo, hi = ref_range
        ok = ours + k * (ours_err or 0.0) >= lo and ours - k * (ours_err or 0.0) <= hi
        if ok:
            return True, "yes"
        mid = 0.5 * (lo + hi)
        return False, f"no ({ours / mid:.2g}× the range's middle)"
    if abs(ours - ref) <= k * e:
        return True, "yes"
    if ref == 0:
        return False, "no"
    return False, f"no ({ours / ref:.2g}×)"


def _row(section, claim, paper, experiment, ours, agrees, values, stage_status=None) -> dict:
    return {
        "section": section,
        "claim": claim,
        "paper": paper,
        "experiment": experiment,
        "activetissue": ours,
        "agrees": agrees,
        "values": values,
        "status": stage_status or "ok",
    }


def _agree_text(parts: list[tuple[str, tuple[bool | None, str]]]) -> tuple[str, list]:
    shown = [(name, r) for name, r in parts if r[0] is not None]
    if not shown:
        return "—", []
    text = "; ".join(f"{name}: {r[1]}" for name, r in shown) if len(shown) > 1 else shown[0][1][1]
    if len(shown) == 1:
        text = f"{text} (vs {shown[0][0]})"
    return text, [{"against": n, "agrees": r[0], "text": r[1]} for n, r in shown]


def _plate_rows(c: dict[str, Any], te: dict[str, Any]) -> list[dict[str, Any]]:
    """Rows of the plates' force balance and of γ from the plates against the slab's."""
    rows = []
    balances = [b for b in c.get("force_balance") or [] if b.get("balanced") is not None]
    n = len(balances)
    closing = ", ".join(c.get("closing") or ["top"])
    claim = ("the plates' forces balance on the plateau (K·R)", "— (not reported)", "—")
    if n:
        ok = sum(bool(b["balanced"]) for b in balances)
        top = np.mean([b["top"]["value"] for b in balances])
        bottom = np.mean([b["bottom"]["value"] for b in balances])
        bots = [x for x in c.get("contacts_bottom_mean") or [] if x is not None]
        cells = f"; {np.mean(bots):.2g} cells touch the lower plate" if bots else ""
        text = (
            f"{ok}/{n} runs within 3 SE; top {top:.3g}, bottom {bottom:.3g} "
            f"(closing: {closing}){cells}"
        )
        rows.append(_row("compression", *claim, text, "yes" if ok == n else "no", {}))
    else:
        rows.append(_row("compression", *claim, "not measured", "—", {}))
    claim = ("γ from the plates = γ of the slab (K)", "—", "—")
    q = c.get("surface_tension") or {}
    slab = (te.get("result") or {}).get("surface_tension") if te.get("status") == "ok" else None
    if q.get("value") is not None and slab and slab.get("value") is not None:
        ag = agreement(q["value"], q.get("error"), slab["value"], slab.get("error"))
        plates, slab_text = fmt(q["value"], q.get("error")), fmt(slab["value"], slab.get("error"))
        text = f"plates {plates}, slab {slab_text}: ratio {q['value'] / slab['value']:.2g}"
        rows.append(_row("compression", *claim, text, ag[1], {"plates": q, "slab": slab}))
    else:
        rows.append(
            _row("compression", *claim, "needs both the tension and compression stages", "—", {})
        )
    return rows


def report_rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The table's rows from the stage results (numbers in ``values``, text formatted)."""
    pv = paper_values()
    exp = pv["experiment"]["ectoderm"]
    sim = pv["simulation"]
    st = summary["stages"]
    rows: list[dict[str, Any]] = []

    def not_run(stage: str, claims: list[tuple[str, str, str]]) -> None:
        rec = st.get(stage, {})
        why = rec.get("reason") or rec.get("status") or "not run"
        for claim, paper, experiment in claims:
            rows.append(
                _row(
                    stage,
                    claim,
                    paper,
                    experiment,
                    f"not run: {why}",
                    "—",
                    {},
                    stage_status=rec.get("status", "not run"),
                )
            )

    # tracks
    bf = sim["best_fit"]["ectoderm"]
    d_paper_phys = bf["D"] * bf["length_unit_um"] ** 2 / (bf["time_unit_s"] / 60)
    d_exp = exp["D_um2_per_min"]
    tracks_claims = [
        (
            "D (µm²/min)",
            f"{bf['D']:g} R²/τ = {d_paper_phys:.2g}",
            fmt(d_exp["value"], d_exp["error"]),
        ),
        ("α (MSD slope in the 80–90 % window)", "≈ 1", "≈ 1"),
        ("t_c, peak of α₂ (min)", "—", f"~{exp['crossover_time_min']}"),
        ("τ* = D t_c / R²", "0.03–0.08 (constraint)", f"{exp['tau_star']}"),
        ("φ, packing fraction", "within 10 % of 1", f"{exp['packing_fraction']:g}"),
        ("g(r): jammed has a higher first peak and a split second peak", "yes", "—"),
    ]
    t = st.get("tracks", {})
    if t.get("status") == "ok":
        r = t["result"]
        dq = r["D_physical"]
        ag, _ = _agree_text(
            [("experiment", agreement(dq["value"], dq["error"], d_exp["value"], d_exp["error"]))]
        )
        rows.append(
            _row(
                "tracks",
                *tracks_claims[0][:1],
                tracks_claims[0][1],
                tracks_claims[0][2],
                f"{fmt(r['D']['value'], r['D']['error'])} R²/τ = {fmt(dq['value'], dq['error'])}",
                ag + " (τ was calibrated on D)",
                {"activetissue": dq, "sim": r["D"]},
            )
        )
        a = r["alpha"]
        ag, _ = _agree_text([("paper", agreement(a["value"], a["error"], 1.0))])
        rows.append(
            _row(
                "tracks",
                tracks_claims[1][0],
                "≈ 1",
                "≈ 1",
                fmt(a["value"], a["error"]),
                ag,
                {"activetissue": a},
            )
        )
        tc = r["t_c_physical"]
        ag, _ = _agree_text(
            [("experiment", agreement(tc["value"], tc["error"], float(exp["crossover_time_min"])))]
        )
        rows.append(
            _row(
                "tracks",
                tracks_claims[2][0],
                "—",
                tracks_claims[2][2],
                f"{fmt(r['t_c']['value'], r['t_c']['error'])} τ = {fmt(tc['value'], tc['error'])}"
                f" (seeds: {', '.join(fmt(x.get('t_c')) for x in r['runs'])} τ)",
                ag,
                {"activetissue": tc, "sim": r["t_c"]},
            )
        )
        ts = r["tau_star"]
        lo, hi = sim["constraints"]["tau_star_range"]
        ag, _ = _agree_text(
            [
                ("paper", agreement(ts["value"], ts["error"], None, ref_range=(lo, hi))),
                ("experiment", agreement(ts["value"], ts["error"], exp["tau_star"])),
            ]
        )
        rows.append(
            _row(
                "tracks",
                tracks_claims[3][0],
                tracks_claims[3][1],
                tracks_claims[3][2],
                fmt(ts["value"], ts["error"])
                + f" (seeds: {', '.join(fmt(x.get('tau_star'), None, 2) for x in r['runs'])})",
                ag,
                {"activetissue": ts},
            )
        )
        ph = r["phi"]
        tol = sim["constraints"]["packing_fraction_tolerance"]
        ag, _ = _agree_text(
            [("paper", agreement(ph["value"], ph["error"], None, ref_range=(1 - tol, 1 + tol)))]
        )
        rows.append(
            _row(
                "tracks",
                tracks_claims[4][0],
                tracks_claims[4][1],
                tracks_claims[4][2],
                fmt(ph["value"], ph["error"]),
                ag,
                {"activetissue": ph},
            )
        )
        g = r.get("gofr") or {}
        gl, gj = (g.get("best_fit") or {}), (g.get("jammed") or {})
        if gl.get("first_peak") and gj.get("first_peak"):
            p1, p2 = gl["first_peak"]["g"], gj["first_peak"]["g"]
            ok = p2 > p1 and gj.get("split_second_peak", False)
            text = (
                f"first peak {p1:.2g} (fit) vs {p2:.2g} (jammed, σ "
                f"{r['jammed']['active_force']:g}, "
                f"p_t {r['jammed']['persistence_time']:g}); second peak split: "
                f"{'yes' if gl['split_second_peak'] else 'no'} / "
                f"{'yes' if gj['split_second_peak'] else 'no'}"
            )
            rows.append(
                _row(
                    "tracks",
                    tracks_claims[5][0],
                    "yes",
                    "—",
                    text,
                    "yes" if ok else ("partly (higher first peak only)" if p2 > p1 else "no"),
                    {"first_peak_fit": p1, "first_peak_jammed": p2},
                )
            )
        else:
            rows.append(
                _row(
                    "tracks",
                    tracks_claims[5][0],
                    "yes",
                    "—",
                    "g(r) not determined (droplet too small)",
                    "—",
                    {},
                )
            )
    else:
        not_run("tracks", [c for c in tracks_claims])

    # phase
    phase_claims = [
        ("best fit in the fluid phase (D > 1e-4 R²/τ)", f"D = {bf['D']:g}", "—"),
        ("jamming line (D = 1e-4) at lower σ or p_t than the best fit", "yes (Fig. 3B)", "—"),
    ]
    ph = st.get("phase", {})
    if ph.get("status") == "ok":
        r = ph["result"]
        d0 = r["best_fit"].get("D")
        jam = r["jamming_D"]
        rows.append(
            _row(
                "phase",
                *phase_claims[0],
                fmt(d0),
                "—" if d0 is None else ("yes" if d0 > jam else "no"),
                {"activetissue": d0},
            )
        )
        arr = r["arrested"]
        p = summary["parameters"]
        below = [
            a
            for a in arr
            if a["active_force"] < p["active_force"]
            or a["persistence_time"] < p["persistence_time"]
        ]
        if arr:
            text = "arrested at " + ", ".join(
                f"(σ {a['active_force']:g}, p_t {a['persistence_time']:g})" for a in arr[:4]
            )
            text += " …" if len(arr) > 4 else ""
        else:
            sl = r["slices"]["sigma_pt"]
            text = (
                f"no point of the slice arrested (σ {min(sl['x']):g}–{max(sl['x']):g}, "
                f"p_t {min(sl['y']):g}–{max(sl['y']):g})"
            )
        rows.append(
            _row(
                "phase",
                *phase_claims[1],
                text,
                "yes" if below and (d0 or 0) > jam else "no",
                {"arrested": arr},
            )
        )
    else:
        not_run("phase", phase_claims)

    # sensitivity
    names = {"adhesion": "Γ", "active_force": "σ", "persistence_time": "p_t"}
    se = st.get("sensitivity", {})
    claims = [
        (f"S({'D' if o == 'D' else 'φ'}, {names[x]})", o, x)
        for o in ("D", "packing_fraction")
        for x in SENSITIVITY_PARAMETERS
    ]
    if se.get("status") == "ok":
        r = se["result"]
        for claim, o, x in claims:
            key = "D" if o == "D" else "phi"
            q = r["sensitivity"][key][x]
            ref = sim["sensitivity"][o][x]
            ag, _ = _agree_text([("paper", agreement(q.get("value"), q.get("error"), ref))])
            rows.append(
                _row(
                    "sensitivity",
                    claim,
                    f"{ref:g}",
                    "—",
                    fmt(q.get("value"), q.get("error"), 2),
                    ag,
                    {"activetissue": q, "paper": ref},
                )
            )
        jam = sim["constraints"]["jamming_D"]
        step = r["step"]
        for x in ("active_force", "persistence_time"):
            pt = next((p for p in r["points"] if p["role"] == f"{x}-"), None)
            claim = f"{names[x]} − {step:.0%} arrests the tissue (D < 1e-4)"
            if pt is None or pt.get("D") is None or not math.isfinite(pt["D"]):
                rows.append(
                    _row("sensitivity", claim, "yes (−20 %)", "—", "not determined", "—", {})
                )
                continue
            rows.append(
                _row(
                    "sensitivity",
                    claim,
                    "yes (−20 %)",
                    "—",
                    f"D = {fmt(pt['D'], pt.get('D_sem'), 2)}",
                    "yes" if pt["D"] < jam else f"no ({pt['D'] / jam:.2g}× the line)",
                    {"activetissue": pt["D"]},
                )
            )
    else:
        not_run("sensitivity", [(c, f"{sim['sensitivity'][o][x]:g}", "—") for c, o, x in claims])

    # compression
    cs = sim["compression"]
    tr = cs["relaxation_time"]
    tmin_paper = (tr["value"] * bf["time_unit_s"] / 60, tr["error"] * bf["time_unit_s"] / 60)
    e_tst = exp["tst_relaxation_min"]
    g_exp = exp["surface_tension_dyn_per_cm"]
    y_exp = exp["young_modulus_Pa"]
    comp_claims = [
        (
            "τ_r, exp + const (min)",
            f"{tr['value']:g} ± {tr['error']:g} τ = {tmin_paper[0]:.2g} ± {tmin_paper[1]:.2g}",
            fmt(e_tst["value"], e_tst["error"]),
        ),
        (
            "two exponentials (if ΔAIC > 10): τ_fast, τ_slow (τ)",
            "single exponential",
            "single exponential",
        ),
        ("force plateau reached (criterion in notes)", f"yes ({cs['hold_time']:g} τ hold)", "yes"),
        ("F_eq (K·R)", f"{cs['F_eq']:g}", "—"),
        ("R1, R2, R3 (R)", f"{cs['R1']:g}, {cs['R2']:g}, {cs['R3']:g}", "—"),
        (
            "γ, simulation form F/(πR3²) = γ(1/R1+1/R2) (dyn/cm)",
            f"{cs['surface_tension_dyn_per_cm']:g}",
            fmt(g_exp["value"], g_exp["error"]),
        ),
        (
            "γ, experimental form F/(πR1²) = γ(1/R2−1/R1) (dyn/cm)",
            "— (R2 > R1: undefined)",
            fmt(g_exp["value"], g_exp["error"]),
        ),
        ("γ, R3 alternative R1 = R2 = R_max (dyn/cm)", "—", fmt(g_exp["value"], g_exp["error"])),
        ("Young's modulus, Hertz at 10 % strain (Pa)", "—", fmt(y_exp["value"], y_exp["error"])),
    ]
    tension_claim = (
        "γ, slab by the virial, no plates (Kirkwood–Buff) (dyn/cm)",
        f"{cs['surface_tension_dyn_per_cm']:g} (plates)",
        fmt(g_exp["value"], g_exp["error"]),
    )
    te = st.get("tension", {})
    if te.get("status") == "ok":
        q = te["result"]["surface_tension"]
        qp = q.get("physical") or {}
        ag, _ = _agree_text(
            [
                (
                    "experiment",
                    agreement(qp.get("value"), qp.get("error"), g_exp["value"], g_exp["error"]),
                ),
                (
                    "paper",
                    agreement(qp.get("value"), qp.get("error"), cs["surface_tension_dyn_per_cm"]),
                ),
            ]
        )
        rows.append(
            _row(
                "tension",
                *tension_claim,
                f"{fmt(q['value'], q['error'])} K = {fmt(qp.get('value'), qp.get('error'))} "
                f"(contacts {q['contact']:.2g}, pulls {q['active']:.2g} K; "
                f"{te['result']['cells']} cells, {te['result']['duration']:g} τ)",
                ag,
                {"activetissue": q},
            )
        )
    else:
        not_run("tension", [tension_claim])
    co = st.get("compression", {})
    if co.get("status") == "ok":
        c = co["result"]["combined"]
        n = c["runs"]
        q = c["relaxation_time"]
        qp = q.get("physical") or {}
        ag, _ = _agree_text(
            [
                (
                    "experiment",
                    agreement(qp.get("value"), qp.get("error"), e_tst["value"], e_tst["error"]),
                ),
                ("paper", agreement(qp.get("value"), qp.get("error"), *tmin_paper)),
            ]
        )
        rows.append(
            _row(
                "compression",
                comp_claims[0][0],
                comp_claims[0][1],
                comp_claims[0][2],
                f"{fmt(q['value'], q['error'])} τ = "
                f"{fmt(qp.get('value'), qp.get('error'))} (n = {q['n']})",
                ag,
                {"activetissue": qp, "sim": q},
            )
        )
        pref = c["preferred_model"]
        nd = sum(p == "double" for p in pref)
        qf, qs = c["relaxation_time_fast"], c["relaxation_time_slow"]
        rows.append(
            _row(
                "compression",
                *comp_claims[1],
                f"double preferred in {nd}/{n}: τ_fast {fmt(qf['value'], qf['error'])}, "
                f"τ_slow {fmt(qs['value'], qs['error'])}",
                "yes" if nd == 0 else f"no ({nd}/{n} double)",
                {"fast": qf, "slow": qs, "preferred": pref},
            )
        )
        rows.append(
            _row(
                "compression",
                *comp_claims[2],
                f"{c['plateau_reached']}/{n} runs",
                "yes" if c["plateau_reached"] == n else f"no ({c['plateau_reached']}/{n})",
                {"reached": c["plateau_reached"], "runs": n},
            )
        )
        q = c["F_eq"]
        ag, _ = _agree_text([("paper", agreement(q["value"], q["error"], cs["F_eq"]))])
        tops = [x for x in c["contacts_top_mean"] if x is not None]
        lost = sum(bool(x) for x in c["contact_lost"])
        contact = f"; {np.mean(tops):.2g} cells touch the upper plate on average" if tops else ""
        if lost:
            contact += f", a plate untouched in the hold's second half in {lost}/{n} runs"
        rows.append(
            _row(
                "compression",
                *comp_claims[3],
                fmt(q["value"], q["error"]) + contact,
                ag,
                {"activetissue": q, "contacts_top_mean": tops, "contact_lost": lost},
            )
        )
        r1, r2, r3 = c["R1"], c["R2"], c["R3"]
        fitted = c["r1_r2_fitted"]
        text = (
            f"{fmt(r1['value'], r1['error'])}, {fmt(r2['value'], r2['error'])}, "
            f"{fmt(r3['value'], r3['error'])}"
        )
        if fitted < n:
            text += f" (R1, R2 fitted in {fitted}/{n})"
        ag, _ = _agree_text([("paper R3", agreement(r3["value"], r3["error"], cs["R3"]))])
        rows.append(_row("compression", *comp_claims[4], text, ag, {"R1": r1, "R2": r2, "R3": r3}))
        for (claim, paper, experiment), key in zip(
            comp_claims[5:8],
            ("surface_tension", "surface_tension_equatorial", "surface_tension_R3"),
            strict=True,
        ):
            q = c[key]
            qp = q.get("physical") or {}
            parts = [
                (
                    "experiment",
                    agreement(qp.get("value"), qp.get("error"), g_exp["value"], g_exp["error"]),
                )
            ]
            if key == "surface_tension":
                parts.append(
                    (
                        "paper",
                        agreement(
                            qp.get("value"), qp.get("error"), cs["surface_tension_dyn_per_cm"]
                        ),
                    )
                )
            ag, _ = _agree_text(parts)
            if q["value"] is None:
                notes = [x.removeprefix("not computed: ") for x in q.get("notes") or []]
                note = f"in {n}/{n} runs; " + "; ".join(notes) if notes else "in every run"
                rows.append(
                    _row(
                        "compression",
                        claim,
                        paper,
                        experiment,
                        f"not computed: {note}",
                        "—",
                        {"activetissue": q},
                    )
                )
            else:
                rows.append(
                    _row(
                        "compression",
                        claim,
                        paper,
                        experiment,
                        f"{fmt(q['value'], q['error'])} K = "
                        f"{fmt(qp.get('value'), qp.get('error'))} (n = {q['n']})",
                        ag,
                        {"activetissue": qp, "sim": q},
                    )
                )
        rows.extend(_plate_rows(c, te))
        q = c["young_modulus"]
        qp = q.get("physical") or {}
        ag, _ = _agree_text(
            [
                (
                    "experiment",
                    agreement(qp.get("value"), qp.get("error"), y_exp["value"], y_exp["error"]),
                )
            ]
        )
        rows.append(
            _row(
                "compression",
                *comp_claims[8],
                f"{fmt(q['value'], q['error'])} K/R = {fmt(qp.get('value'), qp.get('error'))}"
                if q["value"] is not None
                else "not computed",
                ag,
                {"activetissue": qp, "sim": q},
            )
        )
    else:
        not_run("compression", comp_claims)

    # fusion
    fu = sim["fusion"]
    f_exp = exp["fusion_time_min"]
    fus_claims = [
        (
            "two droplets fuse (the union rounds up, AR falls)",
            "yes (AR ≈ 2.3 → plateau)",
            "yes (AR ≈ 2 → 1)",
        ),
        ("τ_f, 3D hull AR, exp + const (τ)", f"{fu['decay_time']:g}", "—"),
        ("τ_f, 2D projection (τ)", "—", "—"),
        (
            "τ_f rescaled by Young's relation (min)",
            f"{fu['rescaled_decay_time_min']:g}",
            fmt(f_exp["value"], f_exp["error"]),
        ),
        ("centres of mass approach, neck grows", "—", "—"),
    ]
    fz = st.get("fusion", {})
    if fz.get("status") == "ok":
        r = fz["result"]
        cl = r.get("classification") or {}
        ar = r["aspect_ratio"]
        status = "finished" if r.get("finished") else "still running"
        rows.append(
            _row(
                "fusion",
                *fus_claims[0],
                f"{cl.get('verdict', '—')} after {r['time']:g} τ ({status}): "
                f"{cl.get('reason', '')}",
                "yes" if cl.get("verdict") == "fusion" else "no",
                {"classification": cl, "aspect_ratio": ar},
            )
        )
        for claim_i, key in ((1, "hull"), (2, "projected")):
            q = r[key]["decay_time"]
            ag = "—"
            if claim_i == 1:
                ag, _ = _agree_text(
                    [("paper", agreement(q["value"], q["error"], float(fu["decay_time"])))]
                )
            text = (
                f"{fmt(q['value'], q['error'])} τ"
                if q["value"] is not None
                else f"not fitted: {q.get('note', '')}"
            )
            rows.append(_row("fusion", *fus_claims[claim_i], text, ag, {"activetissue": q}))
        q = r["rescaled_decay_time"]
        ag, _ = _agree_text(
            [
                ("experiment", agreement(q["value"], q["error"], f_exp["value"], f_exp["error"])),
                ("paper", agreement(q["value"], q["error"], float(fu["rescaled_decay_time_min"]))),
            ]
        )
        text = (
            fmt(q["value"], q["error"])
            if q["value"] is not None
            else f"not computed: {q.get('note', '')}"
        )
        if q.get("tension_ratio"):
            text += (
                f" (γ_exp/γ_sim = {q['tension_ratio']:.3g}, R_exp/R_sim = {q['radius_ratio']:.2g})"
            )
        rows.append(_row("fusion", *fus_claims[3], text, ag, {"activetissue": q}))
        g = r["geometry"]
        if g["time"]:
            text = (
                f"centres {g['centre_distance'][0]:.3g} → {g['centre_distance'][-1]:.3g} R, neck "
                f"{g['neck_radius'][0]:.3g} → {g['neck_radius'][-1]:.3g} R, "
                f"{100 * g['crossed_fraction'][-1]:.0f} % of cells across the mid-plane"
            )
        else:
            text = "no trajectory frames"
        rows.append(_row("fusion", *fus_claims[4], text, "—", {}))
    else:
        not_run("fusion", fus_claims)
    return rows


# -- figures and the report -------------------------------------------------------------------
def make_figures(summary: dict[str, Any], out: Path) -> dict[str, Path]:
    """Draw the report's figures from the stage results into DIR/figures/."""
    from activetissue.plots import report as rp

    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    st = summary["stages"]
    u = summary["units"]
    tmin = u["time_s"] / 60
    figs: dict[str, Path] = {}

    def save(name: str, draw: Callable[[], Any]) -> None:
        try:
            figs[name] = rp.save_png(draw(), figdir / f"{name}.png")
        except Exception as exc:  # a figure that cannot be drawn is left out, not fatal
            logger.warning("figure %s not drawn: %s", name, exc)

    pv = paper_values()
    exp = pv["experiment"]["ectoderm"]
    if st.get("tracks", {}).get("status") == "ok":
        r = st["tracks"]["result"]
        curves = [
            {
                "lag": np.asarray(x["curve_lag"]) * tmin,
                "msd": np.asarray(x["curve_msd"]) * u["length_um"] ** 2,
                "alpha2": x["curve_alpha2"],
                "label": f"seed {k + 1}",
                "t_c": None if x.get("t_c") is None else x["t_c"] * tmin,
            }
            for k, x in enumerate(r["runs"])
            if x.get("curve_lag")
        ]
        save(
            "fig2ef_msd_alpha2",
            lambda: rp.plot_msd_alpha2(
                curves,
                experiment_D=value(exp["D_um2_per_min"]),
                experiment_t_c=float(exp["crossover_time_min"]),
            ),
        )
        g = r.get("gofr") or {}
        if (g.get("best_fit") or {}).get("r") and (g.get("jammed") or {}).get("r"):
            gl, gj = g["best_fit"], g["jammed"]
            n = min(len(gl["r"]), len(gj["r"]))
            save(
                "gofr_liquid_jammed",
                lambda: rp.plot_gofr_compare(
                    gl["r"][:n],
                    gl["g"][:n],
                    gj["g"][:n],
                    labels=(
                        "best fit (liquid)",
                        f"jammed (σ {r['jammed']['active_force']:g}, "
                        f"p_t {r['jammed']['persistence_time']:g})",
                    ),
                ),
            )
    if st.get("phase", {}).get("status") == "ok":
        r = st["phase"]["result"]
        p = summary["parameters"]
        bfp = pv["simulation"]["best_fit"]["ectoderm"]

        def phase():
            from matplotlib.figure import Figure

            fig = Figure(figsize=(10, 4), layout="constrained")
            axs = fig.subplots(1, 2)
            for ax, (key, ylab, ybest, ypaper, title) in zip(
                axs,
                (
                    (
                        "sigma_gamma",
                        "Γ",
                        p["adhesion"],
                        bfp["adhesion"],
                        f"σ × Γ at p_t = {_snap(p['persistence_time']):g} (Fig. 3A)",
                    ),
                    (
                        "sigma_pt",
                        "p_t",
                        p["persistence_time"],
                        bfp["persistence_time"],
                        f"σ × p_t at Γ = {p['adhesion']:g} (Fig. 3B)",
                    ),
                ),
                strict=True,
            ):
                s = r["slices"][key]
                d = np.asarray(s["D"], float)
                with np.errstate(divide="ignore", invalid="ignore"):
                    logd = np.where(d > 0, np.log10(d), np.nan)
                rp.plot_phase_slice(
                    s["x"],
                    s["y"],
                    logd,
                    np.asarray(s["phi"], float),
                    ylabel=ylab,
                    best=(p["active_force"], ybest),
                    paper=(bfp["active_force"], ypaper),
                    title=title,
                    ax=ax,
                )
            return fig

        save("fig3ab_phase", phase)
    if st.get("compression", {}).get("status") == "ok":
        runs = st["compression"]["result"]["runs"]
        if runs:
            from activetissue.analysis.relaxation import TwoExponentialFit

            run = runs[0]
            c = run["curve"]

            class _Single:  # the cached single fit, drawable
                def __init__(self, d):
                    self.__dict__.update(d)

                def predict(self, t):
                    return self.plateau + self.amplitude * np.exp(
                        -(np.asarray(t) - self.t0) / self.tau
                    )

            dd = run["relaxation"]["double"]
            double = None
            if dd.get("converged"):
                double = TwoExponentialFit(
                    dd["plateau"],
                    dd["amplitude_fast"],
                    dd["tau_fast"],
                    dd["amplitude_slow"],
                    dd["tau_slow"],
                    (0,) * 5,
                    dd["t0"],
                    dd["window"],
                    dd["n_points"],
                    dd["rss"] or 0.0,
                    True,
                )
            save(
                "fig4f_force",
                lambda: rp.plot_force_fits(
                    c["time"],
                    c["force"],
                    t_stop=c["stop_time"],
                    single=_Single(run["single_fit"]),
                    double=double,
                    title=f"tensiometer, {run.get('cells')} cells, seed {run.get('seed')}",
                ),
            )
    if st.get("fusion", {}).get("status") == "ok":
        r = st["fusion"]["result"]
        s = r["series"]
        fp = r["fit_params"]

        class _Fit:
            def __init__(self, d):
                self.__dict__.update(d)

            def predict(self, t):
                return self.plateau + self.amplitude * np.exp(-(np.asarray(t) - self.t0) / self.tau)

        save(
            "fig5f_fusion",
            lambda: rp.plot_fusion_fit(
                s["time"],
                s["aspect_ratio"],
                aspect_ratio_2d=s["aspect_ratio_2d"],
                fit=_Fit(fp["3d"]),
                fit_2d=_Fit(fp["2d"]),
                geometry=r["geometry"],
            ),
        )
        snap = out / r["snapshots"]
        if snap.is_file():
            with np.load(snap) as z:
                shots = [
                    (z[f"{k}_positions"], z["labels"], float(z[f"{k}_time"]))
                    for k in ("start", "middle", "end")
                ]
            save("fusion_snapshots", lambda: rp.plot_fusion_snapshots(shots))
    return figs


FIGURE_CAPTIONS = {
    "fig2ef_msd_alpha2": "Fig. 2E–F: MSD and non-Gaussian parameter at the preset "
    "(physical units), "
    "with the experiment's D (6Dt) and t_c.",
    "fig3ab_phase": "Fig. 3A–B: log10 D over the slices through the preset, the jamming line "
    "D = 1e-4 R²/τ, points with φ within 10 % of 1, the preset (star) and the paper's best fit.",
    "fig4f_force": "Fig. 4F: force on the upper plate, with the single and (if preferred) double "
    "exponential fits after the stop.",
    "fig5f_fusion": "Fig. 5F: aspect ratio of the fusing pair (3D hull and 2D projection) with the "
    "exp + const fits; centre distance, neck radius and cells across the mid-plane.",
    "gofr_liquid_jammed": "g(r) of the droplet interior at the preset against a jammed point.",
    "fusion_snapshots": "Fusion at its start, middle and end (centres projected on x–y).",
}


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def table_lines(rows: list[dict[str, Any]]) -> list[str]:
    """The report's table as Markdown lines."""
    lines = [
        "| claim | paper (simulation) | experiment | activetissue | agrees? |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        cells = (r["claim"], r["paper"], r["experiment"], r["activetissue"], r["agrees"])
        lines.append("| " + " | ".join(_md_cell(c) for c in cells) + " |")
    return lines


def _header_lines(summary: dict[str, Any]) -> list[str]:
    p = summary["parameters"]
    u = summary["units"]
    s = summary["sizes"]
    lines = [
        "# Reproduction report",
        "",
        f"Preset `{summary['preset']}` under the `{summary['reading']}` reading: Γ "
        f"{p['adhesion']:g}, "
        f"σ {p['active_force']:g}, p_t {p['persistence_time']:g}; units R = {u['length_um']:g} µm, "
        f"τ = {u['time_s']:g} s, K·R = {u['force_dyn']:.3g} dyn "
        f"({u['surface_tension_dyn_per_cm']:.3g} dyn/cm per K).",
        "",
    ]
    if summary["mode"] == "quick":
        lines.append(
            "**Quick mode: reduced sizes, not the paper's.** "
            f"Tracks {s['tracks']['cells']} cells × {s['tracks']['duration']:g} τ "
            f"({s['tracks']['seeds']} seeds); "
            f"phase slices {s['phase']['cells']} cells × {s['phase']['duration']:g} τ; "
            "sensitivities "
            f"{s['sensitivity']['cells']} cells × {s['sensitivity']['duration']:g} τ "
            f"({s['sensitivity']['seeds']} seeds); "
            f"compression {s['compression']['cells']} cells held "
            f"{s['compression']['hold_time']:g} τ "
            f"({s['compression']['seeds']} seeds); fusion 2 × {s['fusion']['cells']} cells for "
            f"{s['fusion']['duration']:g} τ. The paper: 1,000 cells, 500 τ; compression "
            "1,000 cells; "
            "fusion 2 × 1,000 cells over ~10⁵ τ. Run with `--full` for the paper's sizes."
        )
    else:
        lines.append(
            "Full mode: the paper's sizes (1,000 cells, 500 τ; 2 × 1,000 cells for fusion)."
        )
    ext = []
    comp = summary["stages"].get("compression", {})
    if comp.get("status") == "ok" and comp.get("options", {}).get("runs"):
        runs = comp["result"]["runs"]
        desc = ", ".join(
            f"{r.get('cells')} cells, seed {r.get('seed')}, {r.get('hold_time'):g} τ hold"
            for r in runs
        )
        ext.append(f"compression from {len(runs)} existing runs ({desc})")
    fu = summary["stages"].get("fusion", {})
    if fu.get("status") == "ok" and fu.get("options", {}).get("run"):
        r = fu["result"]
        state = "finished" if r.get("finished") else "still running"
        ext.append(
            f"fusion from an existing run of {r['cells'][0]} + {r['cells'][1]} cells, "
            f"{r['time']:g} τ so far ({state})"
        )
    if ext:
        lines += ["", "Analysed: " + "; ".join(ext) + "."]
    lines += [
        "",
        "“Agrees” means within two combined standard errors (or inside the range the paper "
        "states); otherwise the ratio activetissue / reference is given. Errors over seeds are "
        "standard deviations of single runs.",
        "",
    ]
    return lines


def _notes_lines(summary: dict[str, Any]) -> list[str]:
    lines = ["## Stages", "", "| stage | status | wall time | note |", "|---|---|---|---|"]
    for name, rec in summary["stages"].items():
        wt = rec.get("wall_time_s")
        note = rec.get("reason", "")
        lines.append(
            f"| {name} | {rec.get('status')} | {'' if wt is None else f'{wt:.0f} s'} | "
            f"{_md_cell(note)} |"
        )
    lines += [
        "",
        "## Criteria",
        "",
        "* Relaxation: F(t) = F_eq + A exp(−t/τ_r) after the stop (the paper's); two "
        "exponentials preferred when ΔAIC > 10 with AIC = n_eff ln(RSS/n) + 2k and n_eff = n/τ_int "
        "(correlated force noise); F_eq and γ from the preferred model.",
        "* Plateau: the preferred fit's remaining decay at the end of the record below 5 % of "
        "F_eq, and the linear drift over the last quarter of the hold within 2 standard errors "
        "of zero (standard error inflated by √τ_int).",
        "* R1, R2 from a circle fitted to the azimuthally averaged profile of the centres "
        "between the contact layers; not fitted when R2 > 3 R1 (no curvature at the equator), "
        "fewer than 4 bins, or R2's block error > R2/2. R3 from the cells touching the upper "
        "plate (√(2⟨ρ²⟩)). The R3 alternative takes R1 = R2 = the largest profile radius.",
        "* Young's modulus: Hertz, F = (4/3) E/(1 − ν²) √R (d/2)^(3/2), ν = 0.5, on the loading "
        "to 10 % strain; the plate moves at 1 R/τ through an overdamped tissue, so the loading "
        "force is partly viscous. The force unit is Y R² with the experiment's Y = 44 Pa, so "
        "E in Pa is E(K/R) × 44 Pa.",
        "* Fusion: AR(t) = AR_∞ + A exp(−t/τ_f) from t = 0; fusion when the hull AR falls by "
        "> 5 % and the centres approach (first against last tenth), inter-diffusion when it does "
        "not but > 2 % more cells cross the mid-plane. Young's relation: τ_exp = τ_f · τ · "
        "(R_exp/R_sim) / (γ_exp/γ_sim), R_exp = 160 µm (the paper's ratio 2 at its 1,000-cell "
        "droplets), γ_sim measured by the compression stage.",
        "",
    ]
    rd = summary["stages"].get("readings", {})
    if rd.get("status") == "ok":
        lines += ["## The paper's best fit under every reading", "", rd["result"]["table"], ""]
    return lines


def render_markdown(summary: dict[str, Any]) -> str:
    """report.md: header, the table, figures (files in figures/), stages and criteria."""
    lines = _header_lines(summary) + table_lines(summary["rows"]) + [""]
    figs = summary.get("figures", {})
    if figs:
        lines += ["## Figures", ""]
        for name, rel in figs.items():
            lines += [f"![{name}]({rel})", "", FIGURE_CAPTIONS.get(name, name), ""]
    return "\n".join(lines + _notes_lines(summary)) + "\n"


def _inline(text: str) -> str:
    """Markdown inline → HTML: escape, then **bold** and `code`."""
    import re

    t = html.escape(text)
    t = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", t)
    return re.sub(r"`(.+?)`", r"<code>\1</code>", t)


def render_html(summary: dict[str, Any], out: Path) -> str:
    """report.html: the same report, self-contained (figures as base64 PNG)."""
    body: list[str] = []
    in_table = False
    md = render_markdown(summary).splitlines()
    for line in md:
        if line.startswith("|"):
            cells = [c.strip().replace("\\|", "|") for c in line.strip("|").split(" | ")]
            if set(line.replace("|", "").strip()) <= {"-"}:
                continue
            if not in_table:
                body.append("<table>")
                body.append("<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in cells) + "</tr>")
                in_table = True
            else:
                body.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in cells) + "</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        if line.startswith("!["):
            rel = line[line.index("(") + 1 : line.rindex(")")]
            data = base64.b64encode((out / rel).read_bytes()).decode("ascii")
            body.append(f'<img src="data:image/png;base64,{data}" alt="{html.escape(rel)}">')
        elif line.startswith("## "):
            body.append(f"<h2>{_inline(line[3:])}</h2>")
        elif line.startswith("# "):
            body.append(f"<h1>{_inline(line[2:])}</h1>")
        elif line.startswith("* "):
            body.append(f"<p>• {_inline(line[2:])}</p>")
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
    if in_table:
        body.append("</table>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;font-size:0.9em}td,th{border:1px solid #bbb;"
        "padding:3px 6px;vertical-align:top}th{background:#eee}img{max-width:100%}"
    )
    return (
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>activetissue reproduction"
        f"</title><style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )
