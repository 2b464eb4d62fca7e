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
from activetissue.reproduce.claims import Claim, against, fmt, row, stage_rows
from activetissue.reproduce.context import Context
from activetissue.reproduce.measure import run_points, stage_spec
from activetissue.reproduce.sizes import DT, snap

if TYPE_CHECKING:
    from activetissue.sweep.spec import Task

NAME = "sensitivity"
SENSITIVITY_PARAMETERS = ("adhesion", "active_force", "persistence_time")
SYMBOLS = {"adhesion": "Γ", "active_force": "σ", "persistence_time": "p_t"}


def work(s: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps."""
    steps = s.get("duration", 0.0) / DT
    return 7 * s["seeds"] * s["cells"] * steps


def points(at: dict[str, float], step: float) -> list[dict[str, Any]]:
    """The centre, then x₀(1 + step) and x₀(1 − step) of each parameter, p_t snapped."""
    out = [{"role": "center", **at}]
    for x in SENSITIVITY_PARAMETERS:
        for sign, role in ((1, "+"), (-1, "-")):
            q = {"role": f"{x}{role}", **at}
            q[x] = at[x] * (1 + sign * step)
            out.append(q)
    for q in out:
        q["persistence_time"] = snap(q["persistence_time"])
    return out


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """Every point on every seed's droplet, and the sensitivities over the paired seeds."""
    import pandas as pd

    from activetissue.sweep.sensitivity import sensitivity_from_rows

    s = opts["sizes"]
    p = ctx.params
    pts = points({x: float(getattr(p, x)) for x in SENSITIVITY_PARAMETERS}, s["step"])
    design = [{x: q[x] for x in SENSITIVITY_PARAMETERS} for q in pts]
    spec = stage_spec(ctx, NAME, design, s, [ctx.seed + k for k in range(s["seeds"])])

    def label(task: Task) -> str:
        return f"sensitivity {pts[task.point]['role']} seed {task.replicate}"

    vals: dict[str, dict[str, list[float]]] = {"D": {}, "phi": {}, "D_upper_bound": {}}
    rows = []
    for r in run_points(ctx, spec, label):  # point by point, replicates in order
        role = pts[r["point"]]["role"]
        # A run that did not finish is a missing replicate.
        ok = r["status"] == "ok"
        d, phi = (r["D"], r["phi"]) if ok else (math.nan, math.nan)
        vals["D"].setdefault(role, []).append(d)
        vals["phi"].setdefault(role, []).append(phi)
        bound = r.get("D_upper_bound", math.nan) if ok else math.nan
        vals["D_upper_bound"].setdefault(role, []).append(bound)
        rows.append(
            {
                "point": r["point"],
                "replicate": r["replicate"],
                "status": "ok" if ok else "unstable",
                "D": d,
                "phi": phi,
            }
        )
    sens, _center, per_point = sensitivity_from_rows(
        pd.DataFrame(rows), pts, SENSITIVITY_PARAMETERS
    )
    return {
        "sensitivity": sens,
        "points": per_point,
        "step": s["step"],
        "seeds": s["seeds"],
        "values": vals,
    }


def _claims() -> list[tuple[str, str, str]]:
    """(claim, observable, parameter) of the six sensitivities."""
    return [
        (f"S({'D' if o == 'D' else 'φ'}, {SYMBOLS[x]})", o, x)
        for o in ("D", "packing_fraction")
        for x in SENSITIVITY_PARAMETERS
    ]


def claims() -> list[Claim]:
    """The stage's claims: the six sensitivities against the paper's SI table."""
    sim = paper_values()["simulation"]
    return [(c, f"{sim['sensitivity'][o][x]:g}", "—") for c, o, x in _claims()]


def rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The stage's rows of the table."""
    return stage_rows(summary, NAME, claims(), _rows)


def _rows(r: dict[str, Any], _c: list[Claim], summary: dict[str, Any]) -> list[dict[str, Any]]:
    sim = paper_values()["simulation"]
    out = []
    for claim, o, x in _claims():
        key = "D" if o == "D" else "phi"
        q = r["sensitivity"][key][x]
        ref = sim["sensitivity"][o][x]
        ag = against("paper", q.get("value"), q.get("error"), ref)
        text = fmt(q.get("value"), q.get("error"), 2)
        if q.get("value") is None:
            text, ag = "not resolved (D or φ missing at a design point)", "not decided"
        out.append(row(NAME, claim, f"{ref:g}", "—", text, ag, {"activetissue": q, "paper": ref}))
    jam = sim["constraints"]["jamming_D"]
    step = r["step"]
    for x in ("active_force", "persistence_time"):
        pt = next((p for p in r["points"] if p["role"] == f"{x}-"), None)
        claim = f"{SYMBOLS[x]} − {step:.0%} arrests the tissue (D < 1e-4)"
        if pt is None or pt.get("D") is None or not math.isfinite(pt["D"]):
            bounds = [
                b
                for b in r["values"].get("D_upper_bound", {}).get(f"{x}-", [])
                if b is not None and math.isfinite(b)
            ]
            if bounds and max(bounds) < jam:  # caged for the whole run: arrested
                text = f"D not resolved, < {fmt(max(bounds), None, 2)} in every run"
                out.append(row(NAME, claim, "yes (−20 %)", "—", text, "yes", {}))
            else:
                text = "not determined (D not resolved)"
                out.append(row(NAME, claim, "yes (−20 %)", "—", text, "not decided", {}))
            continue
        out.append(
            row(
                NAME,
                claim,
                "yes (−20 %)",
                "—",
                f"D = {fmt(pt['D'], pt.get('D_sem'), 2)}",
                "yes" if pt["D"] < jam else f"no ({pt['D'] / jam:.2g}× the line)",
                {"activetissue": pt["D"]},
            )
        )
    return out
