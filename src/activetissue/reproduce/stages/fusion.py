"""Fusion: two droplets fuse (Fig. 5F), or an existing run (finished or not) is analysed.

:func:`~activetissue.assays.fusion.run_fusion` on two balls carved from a packing and
settled under the preset, or the run in ``fusion_run``; analysed by
:func:`~activetissue.assays.fusion.analyze_fusion_run` with the measured surface tension
(the slab's, else the plates') for Young's rescaling.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from activetissue.assays.fusion.options import FusionOptions
from activetissue.paper import paper_values
from activetissue.reproduce import cache
from activetissue.reproduce.claims import Claim, agree_text, agreement, fmt, row, stage_rows
from activetissue.reproduce.context import Context
from activetissue.reproduce.sizes import DT

NAME = "fusion"
CACHE_KEYS = ("duration", "cells", "droplet_shape")
"""The options a run in the stage's folder must share to be reused."""


def work(s: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps (none for an existing run)."""
    steps = s.get("duration", 0.0) / DT
    return 0.0 if opts.get("run") else 2 * s["cells"] * steps


def fusion_options(ctx: Context, s: dict[str, Any]) -> FusionOptions:
    """The stage's fusion: two balls of ``s["cells"]`` cells carved from a packing and
    settled under the preset (round droplets), run for ``s["duration"]`` τ."""
    return FusionOptions.from_overrides(
        {
            "cells": s["cells"],
            "droplet_seeds": (ctx.seed, ctx.seed + 1),
            "droplet_shape": "ball",
            "duration": s["duration"],
            "measure_every": s["measure_every"],
            "bootstrap": 0,
            "figures": False,
            **{k: s[k] for k in ("plateau_stop", "checkpoint_every") if k in s},
        }
    )


def reusable(d: Path, options: FusionOptions) -> bool:
    """Whether the run in ``d`` has a summary with the ``options``' length, droplet size and
    droplet shape (:data:`CACHE_KEYS`): then it is the stage's run, not made again."""
    return cache.options_match(d, {k: getattr(options, k) for k in CACHE_KEYS})


def _simulate(ctx: Context, s: dict[str, Any], d: Path) -> None:
    """Run (or go on with) the fusion in ``d`` unless a run with these options is there."""
    from activetissue.assays.fusion import run_fusion

    options = fusion_options(ctx, s)
    if reusable(d, options):
        return
    last = {"t": 0.0}

    def prog(t: float, _total: float, status: dict[str, Any]) -> None:
        ctx.tracker.add(
            2 * s["cells"] * (t - last["t"]) / DT,
            message="fusion",
            aspect_ratio=status.get("aspect_ratio"),
        )
        last["t"] = t

    run_fusion(
        None,
        None,
        d,
        options,
        parameters=ctx.params,
        seed=ctx.seed,
        resume=cache.resumable(d),
        progress=prog,
        quiet=True,
    )


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """The fusion analysed, its series and fits for the figure, and its snapshots."""
    from activetissue.assays.fusion import analyze_fusion_run

    d = Path(opts["run"]) if opts.get("run") else ctx.out / "fusion" / "run"
    if not opts.get("run"):
        _simulate(ctx, opts["sizes"], d)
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
    snapshots(d, ctx.out / "fusion" / "snapshots.npz", res["setup"].get("cells_a"))
    res["snapshots"] = "fusion/snapshots.npz"
    return res


def snapshots(run: Path, dest: Path, cells_a: int | None) -> None:
    """Positions at the first, middle and last trajectory frames (for the figure)."""
    import shutil
    import tempfile

    import gsd.hoomd

    from activetissue.io.jsonio import atomic_path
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
    labels = (np.arange(len(frames["start_positions"])) >= n_a).astype(int)
    # An open file: given a name, np.savez would add ".npz" to the temporary one.
    with atomic_path(dest) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, labels=labels, **frames)


def claims() -> list[Claim]:
    """The stage's claims: the droplets fuse, τ_f (3D, 2D, rescaled), centres and neck."""
    pv = paper_values()
    fu = pv["simulation"]["fusion"]
    f_exp = pv["experiment"]["ectoderm"]["fusion_time_min"]
    return [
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


def rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The stage's rows of the table."""
    return stage_rows(summary, NAME, claims(), _rows)


def _rows(r: dict[str, Any], cl: list[Claim], summary: dict[str, Any]) -> list[dict[str, Any]]:
    pv = paper_values()
    fu = pv["simulation"]["fusion"]
    f_exp = pv["experiment"]["ectoderm"]["fusion_time_min"]
    c = r.get("classification") or {}
    status = "finished" if r.get("finished") else "still running"
    text = f"{c.get('verdict', '—')} after {r['time']:g} τ ({status}): {c.get('reason', '')}"
    ok = "yes" if c.get("verdict") == "fusion" else "no"
    out = [row(NAME, *cl[0], text, ok, {"classification": c, "aspect_ratio": r["aspect_ratio"]})]
    for claim_i, key in ((1, "hull"), (2, "projected")):
        q = r[key]["decay_time"]
        ag = "—"
        if claim_i == 1:
            ag, _ = agree_text(
                [("paper", agreement(q["value"], q["error"], float(fu["decay_time"])))]
            )
        text = (
            f"{fmt(q['value'], q['error'])} τ"
            if q["value"] is not None
            else f"not fitted: {q.get('note', '')}"
        )
        out.append(row(NAME, *cl[claim_i], text, ag, {"activetissue": q}))
    q = r["rescaled_decay_time"]
    ag, _ = agree_text(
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
        text += f" (γ_exp/γ_sim = {q['tension_ratio']:.3g}, R_exp/R_sim = {q['radius_ratio']:.2g})"
    out.append(row(NAME, *cl[3], text, ag, {"activetissue": q}))
    g = r["geometry"]
    if g["time"]:
        text = (
            f"centres {g['centre_distance'][0]:.3g} → {g['centre_distance'][-1]:.3g} R, neck "
            f"{g['neck_radius'][0]:.3g} → {g['neck_radius'][-1]:.3g} R, "
            f"{100 * g['crossed_fraction'][-1]:.0f} % of cells across the mid-plane"
        )
    else:
        text = "no trajectory frames"
    out.append(row(NAME, *cl[4], text, "—", {}))
    return out
