"""Phase: slices through the preset (Fig. 3A–B) and the jamming line D = 1e-4 R²/τ.

σ × p_t at the preset's Γ, σ × Γ at its p_t; D and φ at each point (one run each, on one
droplet and seed). A point that blows up is a result of the slice (its D and φ missing).

The points run on the sweep executor (:func:`activetissue.reproduce.measure.run_points`:
in this process by default, on a dask cluster when the reproduction is given a scheduler)
into ``DIR/phase/runs-*/``, so a run stopped midway resumes from its finished points. Each
point runs on the stage's seed, from the stored droplet of that seed, at the slices' own
values (p_t snapped to whole steps), not on the sweeps' derived seeds.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from activetissue.paper import paper_values
from activetissue.reproduce.claims import Answer, Claim, fmt
from activetissue.reproduce.context import Context
from activetissue.reproduce.measure import run_points, stage_spec
from activetissue.reproduce.sizes import DT, snap

if TYPE_CHECKING:
    from activetissue.sweep.spec import Task

NAME = "phase"
Point = tuple[float, float, float]
"""(Γ, σ, p_t) of a point, p_t snapped."""


def work(sizes: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps."""
    steps = sizes.get("duration", 0.0) / DT
    points = len(sizes["active_force"]) * (
        len(sizes["persistence_time"]) + len(sizes["adhesion"]) - 1
    )
    return points * sizes["cells"] * steps


def slices(ctx: Context, sizes: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Each slice's σ values (x), its other axis (y, ``y_key``) and the value held fixed."""
    base = ctx.params
    persistence_times = [snap(p_t) for p_t in sizes["persistence_time"]]
    return {
        "sigma_pt": {
            "x": list(sizes["active_force"]),
            "y": persistence_times,
            "x_key": "active_force",
            "y_key": "persistence_time",
            "fixed": {"adhesion": base.adhesion},
        },
        "sigma_gamma": {
            "x": list(sizes["active_force"]),
            "y": list(sizes["adhesion"]),
            "x_key": "active_force",
            "y_key": "adhesion",
            "fixed": {"persistence_time": snap(base.persistence_time)},
        },
    }


def slice_point(plane: dict[str, Any], x: float, y: float) -> Point:
    """The (Γ, σ, p_t) of the slice ``plane`` at σ = ``x`` and its other axis at ``y``."""
    values = {**plane["fixed"], plane["y_key"]: y}
    return (values["adhesion"], x, snap(values["persistence_time"]))


def design(ctx: Context, sizes: dict[str, Any]) -> list[Point]:
    """Every distinct point of both slices (row by row), then the preset's."""
    base = ctx.params
    out = [
        slice_point(plane, x, y)
        for plane in slices(ctx, sizes).values()
        for y in plane["y"]
        for x in plane["x"]
    ]
    out.append((base.adhesion, base.active_force, snap(base.persistence_time)))
    return list(dict.fromkeys(out))


def _result(row: dict[str, Any]) -> dict[str, Any]:
    """A point's D, φ and α (None when missing), or why it has none."""
    if row["status"] != "ok":  # an unstable point is a result of the slice
        return {"D": None, "phi": None, "status": f"{row['status']}: {row['reason']}"}

    def number(key: str) -> float | None:
        value = row.get(key)
        return None if value is None or not math.isfinite(value) else float(value)

    return {
        "D": number("D"),
        "D_upper_bound": number("D_upper_bound"),
        "phi": number("phi"),
        "alpha": number("alpha"),
        "status": "ok",
    }


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """D and φ over both slices (each point run once), the best fit and the arrested points."""
    sizes = opts["sizes"]
    base = ctx.params
    keys = design(ctx, sizes)
    names = ("adhesion", "active_force", "persistence_time")
    points = [dict(zip(names, key, strict=True)) for key in keys]
    spec = stage_spec(ctx, NAME, points, sizes, [ctx.seed])

    def label(task: Task) -> str:
        adhesion, active_force, persistence_time = keys[task.point]
        return f"phase Γ {adhesion:g} σ {active_force:g} p_t {persistence_time:g}"

    done = {key: _result(row) for key, row in zip(keys, run_points(ctx, spec, label), strict=True)}
    out = slices(ctx, sizes)
    for plane in out.values():
        grids = {o: np.full((len(plane["y"]), len(plane["x"])), np.nan) for o in ("D", "phi")}
        for i, y in enumerate(plane["y"]):
            for j, x in enumerate(plane["x"]):
                point = done[slice_point(plane, x, y)]
                for observable, grid in grids.items():
                    value = point[observable]
                    grid[i, j] = value if value is not None else np.nan
        plane.update(D=grids["D"].tolist(), phi=grids["phi"].tolist())
    best = done[(base.adhesion, base.active_force, snap(base.persistence_time))]
    jamming_d = paper_values()["simulation"]["constraints"]["jamming_D"]
    sigma_pt = out["sigma_pt"]
    arrested = []
    for y in sigma_pt["y"]:
        for x in sigma_pt["x"]:
            point = done[slice_point(sigma_pt, x, y)]
            # D below the line, or not resolved with a bound below it (the cells stayed in
            # their cages): arrested either way.
            d, bound = point.get("D"), point.get("D_upper_bound")
            below = d is not None and d < jamming_d
            caged = d is None and bound is not None and bound < jamming_d
            if below or caged:
                arrested.append(
                    {"active_force": x, "persistence_time": y, "D": d, "D_bound": bound}
                )
    return {
        "slices": out,
        "best_fit": best,
        "jamming_D": jamming_d,
        "arrested": arrested,
        "points": len(done),
    }


def claims() -> list[Claim]:
    """The stage's claims: the best fit is fluid, the jamming line lies below it."""
    best_fit = paper_values()["simulation"]["best_fit"]["ectoderm"]
    return [
        Claim(
            "phase.best_fit_fluid",
            "best fit in the fluid phase (D > 1e-4 R²/τ)",
            f"D = {best_fit['D']:g}",
            "—",
        ),
        Claim(
            "phase.jamming_line",
            "jamming line (D = 1e-4) at lower σ or p_t than the best fit",
            "yes (Fig. 3B)",
            "—",
        ),
    ]


def answers(result: dict[str, Any], summary: dict[str, Any]) -> dict[str, Answer]:
    """The best fit's D against the jamming line, and the arrested points of the slice."""
    d_best = result["best_fit"].get("D")
    jamming_d = result["jamming_D"]
    if d_best is not None:
        text, fluid = fmt(d_best), "yes" if d_best > jamming_d else "no"
    else:
        bound = result["best_fit"].get("D_upper_bound")
        text = "not resolved" + (f" (D < {fmt(bound)})" if bound is not None else "")
        fluid = "no (arrested)" if bound is not None and bound < jamming_d else "not decided"
    out = {"phase.best_fit_fluid": Answer(text, fluid, {"activetissue": d_best})}
    arrested = result["arrested"]
    preset = summary["parameters"]
    below = [
        point
        for point in arrested
        if point["active_force"] < preset["active_force"]
        or point["persistence_time"] < preset["persistence_time"]
    ]
    if arrested:
        text = "arrested at " + ", ".join(
            f"(σ {point['active_force']:g}, p_t {point['persistence_time']:g})"
            for point in arrested[:4]
        )
        text += " …" if len(arrested) > 4 else ""
    else:
        plane = result["slices"]["sigma_pt"]
        text = (
            f"no point of the slice arrested (σ {min(plane['x']):g}–{max(plane['x']):g}, "
            f"p_t {min(plane['y']):g}–{max(plane['y']):g})"
        )
    ok = "yes" if below and (d_best or 0) > jamming_d else "no"
    out["phase.jamming_line"] = Answer(text, ok, {"arrested": arrested})
    return out
