"""Tension: γ of a periodic slab by the virial of every pair force (no plates, no fit).

:func:`~activetissue.assays.tension.run_tension` measures the slab and returns its summary
(what it writes to ``summary.json``); the stage keeps that measurement's values.
"""

from __future__ import annotations

from typing import Any

from activetissue.paper import paper_values
from activetissue.reproduce.claims import Answer, Claim, agree_text, agreement, fmt
from activetissue.reproduce.context import Context
from activetissue.reproduce.sizes import DT

NAME = "tension"
TENSION_MIN_CELLS = 200
"""A slab of 2 × 2 tiles needs about 180 cells to leave a gap in z (assays.tension)."""


def work(sizes: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps."""
    cells = max(sizes["cells"], TENSION_MIN_CELLS)
    return cells * (sizes["equilibrate"] + sizes["duration"]) / DT


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """γ of a periodic slab by the virial of every pair force (no plates, no fit)."""
    from activetissue.assays.tension import run_tension

    sizes = opts["sizes"]
    cells = max(int(sizes["cells"]), TENSION_MIN_CELLS)
    summary = run_tension(
        ctx.out / "tension" / "run",
        parameters=ctx.params,
        cells=cells,
        seed=ctx.seed,
        equilibrate=sizes["equilibrate"],
        duration=sizes["duration"],
        quiet=True,
    )
    ctx.tracker.add(cells * (sizes["equilibrate"] + sizes["duration"]) / DT, message="tension slab")
    keys = ("surface_tension", "cells", "slab_thickness", "cells_outside_slab", "duration")
    return {key: summary[key] for key in (*keys, "samples")}


def claims() -> list[Claim]:
    """The stage's claim: the slab's γ against the plates' and the experiment's."""
    values = paper_values()
    gamma_experiment = values["experiment"]["ectoderm"]["surface_tension_dyn_per_cm"]
    compression = values["simulation"]["compression"]
    return [
        Claim(
            "tension.gamma_slab",
            "γ, slab by the virial, no plates (Kirkwood–Buff) (dyn/cm)",
            f"{compression['surface_tension_dyn_per_cm']:g} (plates)",
            fmt(gamma_experiment["value"], gamma_experiment["error"]),
        )
    ]


def answers(result: dict[str, Any], summary: dict[str, Any]) -> dict[str, Answer]:
    """The slab's γ against the experiment's and the paper's (from its plates)."""
    values = paper_values()
    gamma_experiment = values["experiment"]["ectoderm"]["surface_tension_dyn_per_cm"]
    compression = values["simulation"]["compression"]
    gamma = result["surface_tension"]
    physical = gamma.get("physical") or {}
    value, error = physical.get("value"), physical.get("error")
    agrees, _ = agree_text(
        [
            (
                "experiment",
                agreement(value, error, gamma_experiment["value"], gamma_experiment["error"]),
            ),
            ("paper", agreement(value, error, compression["surface_tension_dyn_per_cm"])),
        ]
    )
    text = (
        f"{fmt(gamma['value'], gamma['error'])} K = {fmt(value, error)} "
        f"(contacts {gamma['contact']:.2g}, pulls {gamma['active']:.2g} K; "
        f"{result['cells']} cells, {result['duration']:g} τ)"
    )
    return {"tension.gamma_slab": Answer(text, agrees, {"activetissue": gamma})}
