"""Phase: slices through the preset (Fig. 3A–B) and the jamming line D = 1e-4 R²/τ.

σ × p_t at the preset's Γ, σ × Γ at its p_t; D and φ at each point (one run each, on one
droplet and seed). A point that blows up is a result of the slice (its D and φ missing).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from activetissue.paper import paper_values
from activetissue.reproduce.claims import Claim, fmt, row, stage_rows
from activetissue.reproduce.context import Context
from activetissue.reproduce.measure import run_and_measure
from activetissue.reproduce.sizes import DT, snap

NAME = "phase"


def work(s: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps."""
    steps = s.get("duration", 0.0) / DT
    n = len(s["active_force"]) * (len(s["persistence_time"]) + len(s["adhesion"]) - 1)
    return n * s["cells"] * steps


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """D and φ over both slices (each point run once), the best fit and the arrested points."""
    s = opts["sizes"]
    drop = ctx.droplet(s["cells"], ctx.seed)
    base = ctx.params
    span = (s["duration"], s["transient"])
    done: dict[tuple[float, float, float], dict[str, Any]] = {}

    def point(gamma: float, sigma: float, p_t: float) -> dict[str, Any]:
        key = (gamma, sigma, snap(p_t))
        if key not in done:
            params = replace(base, adhesion=gamma, active_force=sigma, persistence_time=key[2])
            try:
                label = f"phase Γ {gamma:g} σ {sigma:g} p_t {key[2]:g}"
                r = run_and_measure(ctx, drop, params, *span, ctx.seed, status=label)
                done[key] = {"D": r["D"], "phi": r["phi"], "alpha": r["alpha"], "status": "ok"}
            except Exception as exc:  # an unstable point is a result of the slice
                done[key] = {"D": None, "phi": None, "status": f"{type(exc).__name__}: {exc}"}
        return done[key]

    sig, pts, gams = s["active_force"], [snap(p) for p in s["persistence_time"]], s["adhesion"]
    slices = {}
    for name, ys, ykey, fixed in (
        ("sigma_pt", pts, "persistence_time", {"adhesion": base.adhesion}),
        ("sigma_gamma", gams, "adhesion", {"persistence_time": snap(base.persistence_time)}),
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


def claims() -> list[Claim]:
    """The stage's claims: the best fit is fluid, the jamming line lies below it."""
    bf = paper_values()["simulation"]["best_fit"]["ectoderm"]
    return [
        ("best fit in the fluid phase (D > 1e-4 R²/τ)", f"D = {bf['D']:g}", "—"),
        ("jamming line (D = 1e-4) at lower σ or p_t than the best fit", "yes (Fig. 3B)", "—"),
    ]


def rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The stage's rows of the table."""
    return stage_rows(summary, NAME, claims(), _rows)


def _rows(r: dict[str, Any], c: list[Claim], summary: dict[str, Any]) -> list[dict[str, Any]]:
    d0 = r["best_fit"].get("D")
    jam = r["jamming_D"]
    fluid = "—" if d0 is None else ("yes" if d0 > jam else "no")
    out = [row(NAME, *c[0], fmt(d0), fluid, {"activetissue": d0})]
    arr = r["arrested"]
    p = summary["parameters"]
    below = [
        a
        for a in arr
        if a["active_force"] < p["active_force"] or a["persistence_time"] < p["persistence_time"]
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
    ok = "yes" if below and (d0 or 0) > jam else "no"
    out.append(row(NAME, *c[1], text, ok, {"arrested": arr}))
    return out
