"""Tracks: droplets at the preset, run and measured as the paper does (Fig. 2E–F, g(r)).

``seeds`` droplets, D and α from the diffusive window (lags from the later of 3 t_c and
MSD = R² to a third of the run; "not resolved" where the run is too short for one), the
paper's 80–90 % MSD-rank window beside them for comparison, t_c at the α₂ peak,
τ* = D t_c/R², φ from the hull, the rigid rotation removed; g(r) of the interior at the
preset and at a jammed point (the paper's jammed example, σ 0.57, p_t 0.01, scaled by the
preset's σ/0.88 and p_t/0.07). Physical units from the preset.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from activetissue.paper import paper_values
from activetissue.reproduce.claims import (
    Claim,
    against,
    agree_text,
    agreement,
    fmt,
    row,
    stage_rows,
)
from activetissue.reproduce.context import Context
from activetissue.reproduce.measure import mean_sd, run_and_measure
from activetissue.reproduce.sizes import DT

NAME = "tracks"


def work(s: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps."""
    steps = s.get("duration", 0.0) / DT
    return s["cells"] * (s["seeds"] * steps + s["jammed_duration"] / DT)


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """Run and measure the droplets at the preset and the jammed point."""
    s = opts["sizes"]
    runs = []
    for k in range(s["seeds"]):
        drop = ctx.droplet(s["cells"], ctx.seed + k)
        runs.append(
            run_and_measure(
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
    jam = run_and_measure(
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
    for key in ("D", "alpha", "t_c", "tau_star", "phi", "alpha2_max", "D_paper", "alpha_paper"):
        m, sd, n = mean_sd([r.get(key) for r in runs])
        res[key] = {"value": m, "error": sd, "n": n}
    bounds = [r.get("D_upper_bound") for r in runs if not r.get("D_resolved")]
    res["D"]["not_resolved"] = len(bounds)
    res["D"]["upper_bound"] = max((b for b in bounds if b is not None), default=None)
    res["duration"] = s["duration"] - s["transient"]
    u = ctx.units
    d_phys = u.length_um**2 / u.time_min(1.0)
    for key in ("D", "D_paper"):
        res[f"{key}_physical"] = {
            "value": None if res[key]["value"] is None else res[key]["value"] * d_phys,
            "error": None if res[key]["error"] is None else res[key]["error"] * d_phys,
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


def claims() -> list[Claim]:
    """The stage's claims: D, α, t_c, τ*, φ and g(r)."""
    pv = paper_values()
    exp = pv["experiment"]["ectoderm"]
    bf = pv["simulation"]["best_fit"]["ectoderm"]
    d_paper_phys = bf["D"] * bf["length_unit_um"] ** 2 / (bf["time_unit_s"] / 60)
    d_exp = exp["D_um2_per_min"]
    return [
        (
            "D (µm²/min), diffusive window",
            f"{bf['D']:g} R²/τ = {d_paper_phys:.2g}",
            fmt(d_exp["value"], d_exp["error"]),
        ),
        (
            "D (µm²/min) by the paper's 80–90 % window, same runs",
            f"{bf['D']:g} R²/τ = {d_paper_phys:.2g}",
            fmt(d_exp["value"], d_exp["error"]),
        ),
        ("α above t_c (log–log MSD slope, diffusive window)", "≈ 1", "≈ 1"),
        ("t_c, peak of α₂ (min)", "—", f"~{exp['crossover_time_min']}"),
        ("τ* = D t_c / R²", "0.03–0.08 (constraint)", f"{exp['tau_star']}"),
        ("φ, packing fraction", "within 10 % of 1", f"{exp['packing_fraction']:g}"),
        ("g(r): jammed has a higher first peak and a split second peak", "yes", "—"),
    ]


def rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The stage's rows of the table."""
    return stage_rows(summary, NAME, claims(), _rows)


def _rows(r: dict[str, Any], c: list[Claim], summary: dict[str, Any]) -> list[dict[str, Any]]:
    pv = paper_values()
    exp, sim = pv["experiment"]["ectoderm"], pv["simulation"]
    d_exp = exp["D_um2_per_min"]
    dq = r["D_physical"]
    out = []
    d = r["D"]
    if d["value"] is None or d.get("not_resolved"):
        bound = d.get("upper_bound")
        text = (
            f"not resolved in {d.get('not_resolved', 0)} of {len(r['runs'])} runs of "
            f"{fmt(r.get('duration'))} τ"
            + (f" (D < {fmt(bound)} R²/τ)" if bound is not None else "")
        )
        out.append(row(NAME, *c[0], text, "not decided (runs too short)", {"sim": d}))
    else:
        ag = against("experiment", dq["value"], dq["error"], d_exp["value"], d_exp["error"])
        out.append(
            row(
                NAME,
                *c[0],
                f"{fmt(d['value'], d['error'])} R²/τ = {fmt(dq['value'], dq['error'])}",
                ag + " (τ was calibrated on D)",
                {"activetissue": dq, "sim": d},
            )
        )
    pq = r["D_paper_physical"]
    dp = r["D_paper"]
    ag = against("experiment", pq["value"], pq["error"], d_exp["value"], d_exp["error"])
    out.append(
        row(
            NAME,
            *c[1],
            f"{fmt(dp['value'], dp['error'])} R²/τ = {fmt(pq['value'], pq['error'])} "
            f"(runs of {fmt(r.get('duration'))} τ; α {fmt(r['alpha_paper']['value'])})",
            ag,
            {"activetissue": pq, "sim": dp},
        )
    )
    a = r["alpha"]
    if a["value"] is None:
        out.append(row(NAME, *c[2], "not resolved (no diffusive window)", "not decided", {}))
    else:
        ag = against("paper", a["value"], a["error"], 1.0)
        out.append(row(NAME, *c[2], fmt(a["value"], a["error"]), ag, {"activetissue": a}))
    tc = r["t_c_physical"]
    ag = against("experiment", tc["value"], tc["error"], float(exp["crossover_time_min"]))
    out.append(
        row(
            NAME,
            *c[3],
            f"{fmt(r['t_c']['value'], r['t_c']['error'])} τ = {fmt(tc['value'], tc['error'])}"
            f" (seeds: {', '.join(fmt(x.get('t_c')) for x in r['runs'])} τ)",
            ag,
            {"activetissue": tc, "sim": r["t_c"]},
        )
    )
    ts = r["tau_star"]
    lo, hi = sim["constraints"]["tau_star_range"]
    ag, _ = agree_text(
        [
            ("paper", agreement(ts["value"], ts["error"], None, ref_range=(lo, hi))),
            ("experiment", agreement(ts["value"], ts["error"], exp["tau_star"])),
        ]
    )
    seeds = ", ".join(fmt(x.get("tau_star"), None, 2) for x in r["runs"])
    text = fmt(ts["value"], ts["error"]) + f" (seeds: {seeds})"
    if ts["value"] is None:
        text, ag = "not resolved (D not resolved)", "not decided"
    out.append(row(NAME, *c[4], text, ag, {"activetissue": ts}))
    ph = r["phi"]
    tol = sim["constraints"]["packing_fraction_tolerance"]
    ag = against("paper", ph["value"], ph["error"], None, ref_range=(1 - tol, 1 + tol))
    out.append(row(NAME, *c[5], fmt(ph["value"], ph["error"]), ag, {"activetissue": ph}))
    out.append(_gofr_row(r, c[6]))
    return out


def _gofr_row(r: dict[str, Any], claim: Claim) -> dict[str, Any]:
    g = r.get("gofr") or {}
    gl, gj = (g.get("best_fit") or {}), (g.get("jammed") or {})
    if not (gl.get("first_peak") and gj.get("first_peak")):
        return row(NAME, *claim, "g(r) not determined (droplet too small)", "—", {})
    p1, p2 = gl["first_peak"]["g"], gj["first_peak"]["g"]
    ok = p2 > p1 and gj.get("split_second_peak", False)
    text = (
        f"first peak {p1:.2g} (fit) vs {p2:.2g} (jammed, σ "
        f"{r['jammed']['active_force']:g}, "
        f"p_t {r['jammed']['persistence_time']:g}); second peak split: "
        f"{'yes' if gl['split_second_peak'] else 'no'} / "
        f"{'yes' if gj['split_second_peak'] else 'no'}"
    )
    return row(
        NAME,
        *claim,
        text,
        "yes" if ok else ("partly (higher first peak only)" if p2 > p1 else "no"),
        {"first_peak_fit": p1, "first_peak_jammed": p2},
    )
