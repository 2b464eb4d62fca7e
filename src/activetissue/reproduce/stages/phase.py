"""Phase: slices through the preset (Fig. 3A–B) and the jamming line D = 1e-4 R²/τ.

σ × p_t at the preset's Γ, σ × Γ at its p_t; D and φ at each point (one run each, on one
droplet and seed). A point that blows up is a result of the slice (its D and φ missing).

The points run on the sweep executor (:func:`activetissue.reproduce.measure.run_points`:
in this process by default, on a dask cluster when the reproduction is given a scheduler)
into ``DIR/phase/runs-*/``, so a run stopped midway resumes from its finished points. Each
point runs as it always did: the stage's seed, the stored droplet of that seed and the
slices' own values (p_t snapped to whole steps), not the sweeps' derived seeds.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from activetissue.paper import paper_values
from activetissue.reproduce.claims import Claim, fmt, row, stage_rows
from activetissue.reproduce.context import Context
from activetissue.reproduce.measure import run_points, stage_spec
from activetissue.reproduce.sizes import DT, snap

if TYPE_CHECKING:
    from activetissue.sweep.spec import Task

NAME = "phase"
Point = tuple[float, float, float]
"""(Γ, σ, p_t) of a point, p_t snapped."""


def work(s: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps."""
    steps = s.get("duration", 0.0) / DT
    n = len(s["active_force"]) * (len(s["persistence_time"]) + len(s["adhesion"]) - 1)
    return n * s["cells"] * steps


def slices(ctx: Context, s: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Each slice's σ values (x), its other axis (y, ``y_key``) and the value held fixed."""
    base = ctx.params
    pts = [snap(p) for p in s["persistence_time"]]
    return {
        "sigma_pt": {
            "x": list(s["active_force"]),
            "y": pts,
            "x_key": "active_force",
            "y_key": "persistence_time",
            "fixed": {"adhesion": base.adhesion},
        },
        "sigma_gamma": {
            "x": list(s["active_force"]),
            "y": list(s["adhesion"]),
            "x_key": "active_force",
            "y_key": "adhesion",
            "fixed": {"persistence_time": snap(base.persistence_time)},
        },
    }


def slice_point(sl: dict[str, Any], x: float, y: float) -> Point:
    """The (Γ, σ, p_t) of the slice ``sl`` at σ = ``x`` and its other axis at ``y``."""
    kw = {**sl["fixed"], sl["y_key"]: y}
    return (kw["adhesion"], x, snap(kw["persistence_time"]))


def design(ctx: Context, s: dict[str, Any]) -> list[Point]:
    """Every distinct point of both slices (row by row), then the preset's."""
    base = ctx.params
    out = [
        slice_point(sl, x, y) for sl in slices(ctx, s).values() for y in sl["y"] for x in sl["x"]
    ]
    out.append((base.adhesion, base.active_force, snap(base.persistence_time)))
    return list(dict.fromkeys(out))


def _result(r: dict[str, Any]) -> dict[str, Any]:
    """A point's D, φ and α (None when missing), or why it has none."""
    if r["status"] != "ok":  # an unstable point is a result of the slice
        return {"D": None, "phi": None, "status": f"{r['status']}: {r['reason']}"}

    def num(key: str) -> float | None:
        v = r.get(key)
        return None if v is None or not math.isfinite(v) else float(v)

    return {
        "D": num("D"),
        "D_upper_bound": num("D_upper_bound"),
        "phi": num("phi"),
        "alpha": num("alpha"),
        "status": "ok",
    }


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """D and φ over both slices (each point run once), the best fit and the arrested points."""
    s = opts["sizes"]
    base = ctx.params
    keys = design(ctx, s)
    names = ("adhesion", "active_force", "persistence_time")
    spec = stage_spec(ctx, NAME, [dict(zip(names, k, strict=True)) for k in keys], s, [ctx.seed])

    def label(task: Task) -> str:
        g, x, p = keys[task.point]
        return f"phase Γ {g:g} σ {x:g} p_t {p:g}"

    done = {k: _result(r) for k, r in zip(keys, run_points(ctx, spec, label), strict=True)}
    out = slices(ctx, s)
    for sl in out.values():
        grid = {o: np.full((len(sl["y"]), len(sl["x"])), np.nan) for o in ("D", "phi")}
        for i, y in enumerate(sl["y"]):
            for j, x in enumerate(sl["x"]):
                r = done[slice_point(sl, x, y)]
                for o, g in grid.items():
                    g[i, j] = r[o] if r[o] is not None else np.nan
        sl.update(D=grid["D"].tolist(), phi=grid["phi"].tolist())
    best = done[(base.adhesion, base.active_force, snap(base.persistence_time))]
    jam = paper_values()["simulation"]["constraints"]["jamming_D"]
    sp = out["sigma_pt"]
    arrested = []
    for y in sp["y"]:
        for x in sp["x"]:
            r = done[slice_point(sp, x, y)]
            # D below the line, or not resolved with a bound below it (the cells stayed in
            # their cages): arrested either way.
            d, bound = r.get("D"), r.get("D_upper_bound")
            if (d is not None and d < jam) or (d is None and bound is not None and bound < jam):
                arrested.append(
                    {"active_force": x, "persistence_time": y, "D": d, "D_bound": bound}
                )
    return {
        "slices": out,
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
    if d0 is not None:
        text, fluid = fmt(d0), "yes" if d0 > jam else "no"
    else:
        bound = r["best_fit"].get("D_upper_bound")
        text = "not resolved" + (f" (D < {fmt(bound)})" if bound is not None else "")
        fluid = "no (arrested)" if bound is not None and bound < jam else "not decided"
    out = [row(NAME, *c[0], text, fluid, {"activetissue": d0})]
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
