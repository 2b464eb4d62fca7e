"""Tension: γ of a periodic slab by the virial of every pair force (no plates, no fit)."""

from __future__ import annotations

from typing import Any

from activetissue.paper import paper_values
from activetissue.reproduce.claims import Claim, agree_text, agreement, fmt, row, stage_rows
from activetissue.reproduce.context import Context
from activetissue.reproduce.sizes import DT

NAME = "tension"
TENSION_MIN_CELLS = 200
"""A slab of 2 × 2 tiles needs about 180 cells to leave a gap in z (assays.tension)."""


def work(s: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps."""
    return max(s["cells"], TENSION_MIN_CELLS) * (s["equilibrate"] + s["duration"]) / DT


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """γ of a periodic slab by the virial of every pair force (no plates, no fit)."""
    from activetissue.assays.tension import run_tension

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
    keys = ("surface_tension", "cells", "slab_thickness", "cells_outside_slab", "duration")
    return {key: summary[key] for key in (*keys, "samples")}


def claims() -> list[Claim]:
    """The stage's claim: the slab's γ against the plates' and the experiment's."""
    pv = paper_values()
    g_exp = pv["experiment"]["ectoderm"]["surface_tension_dyn_per_cm"]
    cs = pv["simulation"]["compression"]
    return [
        (
            "γ, slab by the virial, no plates (Kirkwood–Buff) (dyn/cm)",
            f"{cs['surface_tension_dyn_per_cm']:g} (plates)",
            fmt(g_exp["value"], g_exp["error"]),
        )
    ]


def rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The stage's rows of the table."""
    return stage_rows(summary, NAME, claims(), _rows)


def _rows(r: dict[str, Any], c: list[Claim], summary: dict[str, Any]) -> list[dict[str, Any]]:
    pv = paper_values()
    g_exp = pv["experiment"]["ectoderm"]["surface_tension_dyn_per_cm"]
    cs = pv["simulation"]["compression"]
    q = r["surface_tension"]
    qp = q.get("physical") or {}
    v, e = qp.get("value"), qp.get("error")
    ag, _ = agree_text(
        [
            ("experiment", agreement(v, e, g_exp["value"], g_exp["error"])),
            ("paper", agreement(v, e, cs["surface_tension_dyn_per_cm"])),
        ]
    )
    text = (
        f"{fmt(q['value'], q['error'])} K = {fmt(v, e)} "
        f"(contacts {q['contact']:.2g}, pulls {q['active']:.2g} K; "
        f"{r['cells']} cells, {r['duration']:g} τ)"
    )
    return [row(NAME, *c[0], text, ag, {"activetissue": q})]
