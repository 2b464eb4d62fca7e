"""Sensitivity: (∂O/∂x)(x/O) of D and φ by central differences at ±``step``.

Paired seeds (every point of a replicate runs on the same droplet and seed), the sweeps'
estimator :func:`activetissue.sweep.sensitivity.sensitivity_from_rows`; the −20 % points
answer the paper's "σ or p_t 20 % lower arrests the tissue".

The runs go to the sweep executor (:func:`activetissue.reproduce.measure.run_points`: in
this process by default, on a dask cluster when the reproduction is given a scheduler) into
``DIR/sensitivity/runs-*/``, which a later run resumes. Their design is the stage's own, not
the sweeps' rules: the points x₀(1 ± step) with p_t snapped to whole steps
(:func:`points`), and replicate k on seed ``seed + k`` from the stored droplet of that seed.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from activetissue.paper import paper_values
from activetissue.reproduce.claims import Answer, Claim, against, fmt
from activetissue.reproduce.context import Context
from activetissue.reproduce.measure import run_points, stage_spec
from activetissue.reproduce.sizes import DT, snap

if TYPE_CHECKING:
    from activetissue.sweep.spec import Task

NAME = "sensitivity"
SENSITIVITY_PARAMETERS = ("adhesion", "active_force", "persistence_time")
SYMBOLS = {"adhesion": "Γ", "active_force": "σ", "persistence_time": "p_t"}
OBSERVABLES = {"D": "D", "packing_fraction": "phi"}
"""The paper's name of each observable (its SI table's) and the stage's."""
ARREST_STEP = 0.2
"""The paper's "σ or p_t 20 % lower arrests the tissue": the step of the arrest claims."""
ARRESTING = ("active_force", "persistence_time")
"""The parameters whose lowering the paper says arrests the tissue."""


def work(sizes: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps."""
    steps = sizes.get("duration", 0.0) / DT
    return 7 * sizes["seeds"] * sizes["cells"] * steps


def points(at: dict[str, float], step: float) -> list[dict[str, Any]]:
    """The centre, then x₀(1 + step) and x₀(1 − step) of each parameter, p_t snapped."""
    out = [{"role": "center", **at}]
    for parameter in SENSITIVITY_PARAMETERS:
        for sign, role in ((1, "+"), (-1, "-")):
            point = {"role": f"{parameter}{role}", **at}
            point[parameter] = at[parameter] * (1 + sign * step)
            out.append(point)
    for point in out:
        point["persistence_time"] = snap(point["persistence_time"])
    return out


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """Every point on every seed's droplet, and the sensitivities over the paired seeds."""
    import pandas as pd

    from activetissue.sweep.sensitivity import sensitivity_from_rows

    sizes = opts["sizes"]
    centre = {x: float(getattr(ctx.params, x)) for x in SENSITIVITY_PARAMETERS}
    design_points = points(centre, sizes["step"])
    design = [{x: point[x] for x in SENSITIVITY_PARAMETERS} for point in design_points]
    seeds = [ctx.seed + k for k in range(sizes["seeds"])]
    spec = stage_spec(ctx, NAME, design, sizes, seeds)

    def label(task: Task) -> str:
        return f"sensitivity {design_points[task.point]['role']} seed {task.replicate}"

    values: dict[str, dict[str, list[float]]] = {"D": {}, "phi": {}, "D_upper_bound": {}}
    rows = []
    for row in run_points(ctx, spec, label):  # point by point, replicates in order
        role = design_points[row["point"]]["role"]
        # A run that did not finish is a missing replicate.
        ok = row["status"] == "ok"
        d, phi = (row["D"], row["phi"]) if ok else (math.nan, math.nan)
        values["D"].setdefault(role, []).append(d)
        values["phi"].setdefault(role, []).append(phi)
        bound = row.get("D_upper_bound", math.nan) if ok else math.nan
        values["D_upper_bound"].setdefault(role, []).append(bound)
        rows.append(
            {
                "point": row["point"],
                "replicate": row["replicate"],
                "status": "ok" if ok else "unstable",
                "D": d,
                "phi": phi,
            }
        )
    sensitivities, _center, per_point = sensitivity_from_rows(
        pd.DataFrame(rows), design_points, SENSITIVITY_PARAMETERS
    )
    return {
        "sensitivity": sensitivities,
        "points": per_point,
        "step": sizes["step"],
        "seeds": sizes["seeds"],
        "values": values,
    }


def _sensitivity_id(observable: str, parameter: str) -> str:
    return f"sensitivity.S_{OBSERVABLES[observable]}_{parameter}"


def claims() -> list[Claim]:
    """The stage's claims: the six sensitivities against the paper's SI table, and the
    paper's "σ or p_t 20 % lower arrests the tissue"."""
    table = paper_values()["simulation"]["sensitivity"]
    out = [
        Claim(
            _sensitivity_id(observable, parameter),
            f"S({'D' if observable == 'D' else 'φ'}, {SYMBOLS[parameter]})",
            f"{table[observable][parameter]:g}",
            "—",
        )
        for observable in OBSERVABLES
        for parameter in SENSITIVITY_PARAMETERS
    ]
    out += [
        Claim(
            f"sensitivity.arrest_{parameter}",
            f"{SYMBOLS[parameter]} − {ARREST_STEP:.0%} arrests the tissue (D < 1e-4)",
            "yes (−20 %)",
            "—",
        )
        for parameter in ARRESTING
    ]
    return out


def answers(result: dict[str, Any], summary: dict[str, Any]) -> dict[str, Answer]:
    """The six sensitivities, and D at the −step points of σ and p_t against the line."""
    simulation = paper_values()["simulation"]
    out = {}
    for observable, key in OBSERVABLES.items():
        for parameter in SENSITIVITY_PARAMETERS:
            measured = result["sensitivity"][key][parameter]
            reference = simulation["sensitivity"][observable][parameter]
            agrees = against("paper", measured.get("value"), measured.get("error"), reference)
            text = fmt(measured.get("value"), measured.get("error"), 2)
            if measured.get("value") is None:
                text = "not resolved (D or φ missing at a design point)"
                agrees = "not decided"
            values = {"activetissue": measured, "paper": reference}
            out[_sensitivity_id(observable, parameter)] = Answer(text, agrees, values)
    jamming_d = simulation["constraints"]["jamming_D"]
    step = result["step"]
    # At another step than the paper's, the answer says which points it measured.
    at_step = "" if step == ARREST_STEP else f" (at −{step:.0%})"
    for parameter in ARRESTING:
        claim_id = f"sensitivity.arrest_{parameter}"
        point = next((p for p in result["points"] if p["role"] == f"{parameter}-"), None)
        if point is None or point.get("D") is None or not math.isfinite(point["D"]):
            bounds = [
                b
                for b in result["values"].get("D_upper_bound", {}).get(f"{parameter}-", [])
                if b is not None and math.isfinite(b)
            ]
            if bounds and max(bounds) < jamming_d:  # caged for the whole run: arrested
                text = f"D not resolved, < {fmt(max(bounds), None, 2)} in every run"
                out[claim_id] = Answer(text + at_step, "yes", {})
            else:
                text = "not determined (D not resolved)"
                out[claim_id] = Answer(text + at_step, "not decided", {})
            continue
        d = point["D"]
        out[claim_id] = Answer(
            f"D = {fmt(d, point.get('D_sem'), 2)}" + at_step,
            "yes" if d < jamming_d else f"no ({d / jamming_d:.2g}× the line)",
            {"activetissue": d},
        )
    return out
