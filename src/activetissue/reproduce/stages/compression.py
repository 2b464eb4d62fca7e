"""Compression: the tensiometer on ``seeds`` droplets (Fig. 4F), or existing runs.

:func:`~activetissue.assays.compression.run_compression` on balls carved from a packing
(round from the start) under :func:`stage_options`, or the runs in ``compression_runs``; a
run already made under the same protocol is kept (:func:`reusable`). Each is analysed by
:func:`~activetissue.assays.compression.analyze_compression_run`, then mean ± standard
deviation over seeds (:func:`~activetissue.assays.compression.combine_seeds`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from activetissue.assays.compression.options import CompressionOptions
from activetissue.paper import paper_values
from activetissue.reproduce import cache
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
from activetissue.reproduce.sizes import DT

NAME = "compression"


def work(s: dict[str, Any], opts: dict[str, Any]) -> float:
    """Estimated cost in cell-steps (none for existing runs)."""
    return 0.0 if opts.get("runs") else s["seeds"] * s["cells"] * (s["hold_time"] + 5) / DT


def stage_options(s: dict[str, Any]) -> CompressionOptions:
    """The stage's protocol from its sizes: the hold, the output interval, no bootstrap."""
    return CompressionOptions.from_overrides(
        {"hold_time": s["hold_time"], "output_every": s["output_every"], "bootstrap": 0}
    )


def reusable(d: Path, options: CompressionOptions, seed: int, cells: int) -> bool:
    """Whether ``d`` holds a complete run of this protocol, seed and droplet size (also one
    an older version wrote: :func:`~activetissue.reproduce.cache.run_matches`)."""
    want = {"hold_time": options.hold_time, "closing": options.closing}
    return cache.run_matches(d, {**want, "seed": seed, "cells": cells})


def _simulate(ctx: Context, s: dict[str, Any]) -> list[Path]:
    """One tensiometer run per seed in DIR/compression/seed<k>/ (kept when it matches)."""
    from activetissue.assays.compression import run_compression

    options = stage_options(s)
    dirs = []
    for k in range(s["seeds"]):
        seed = ctx.seed + k
        d = ctx.out / "compression" / f"seed{seed}"
        if not reusable(d, options, seed, s["cells"]):
            drop = ctx.droplet(s["cells"], seed, shape="ball")  # round from the start
            last = {"t": 0.0}

            def prog(t: float, _n: float, _s: dict[str, Any], last=last, seed=seed) -> None:
                ctx.tracker.add(
                    s["cells"] * (t - last["t"]) / DT, message=f"compression seed {seed}"
                )
                last["t"] = t

            run_compression(
                drop, d, options, parameters=ctx.params, seed=seed, progress=prog, quiet=True
            )
        else:
            ctx.tracker.add(s["cells"] * (s["hold_time"] + 5) / DT)
        dirs.append(d)
    return dirs


def run(ctx: Context, opts: dict[str, Any]) -> dict[str, Any]:
    """Each run analysed (with its force curve for the figure), and the seeds combined."""
    from activetissue.assays.compression import analyze_compression_run, combine_seeds

    dirs = [Path(d) for d in opts.get("runs") or []]
    if not dirs:
        dirs = _simulate(ctx, opts["sizes"])
    runs = []
    for d in dirs:
        r = analyze_compression_run(d, units=ctx.units, bootstrap=30)
        fit = r.pop("_fit")
        r["curve"] = force_curve(d, r["stop_time"])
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


def force_curve(d: Path, t_stop: float, points: int = 600) -> dict[str, list[float]]:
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


# -- rows ---------------------------------------------------------------------------------
def _paper() -> dict[str, Any]:
    pv = paper_values()
    exp = pv["experiment"]["ectoderm"]
    cs = pv["simulation"]["compression"]
    bf = pv["simulation"]["best_fit"]["ectoderm"]
    tr = cs["relaxation_time"]
    return {
        "cs": cs,
        "tmin": (tr["value"] * bf["time_unit_s"] / 60, tr["error"] * bf["time_unit_s"] / 60),
        "tst": exp["tst_relaxation_min"],
        "gamma": exp["surface_tension_dyn_per_cm"],
        "young": exp["young_modulus_Pa"],
    }


def claims() -> list[Claim]:
    """The stage's claims: τ_r, one or two exponentials, plateau, F_eq, R1–R3, γ, E."""
    p = _paper()
    cs, tr, tmin = p["cs"], p["cs"]["relaxation_time"], p["tmin"]
    g = fmt(p["gamma"]["value"], p["gamma"]["error"])
    return [
        (
            "τ_r, exp + const (min)",
            f"{tr['value']:g} ± {tr['error']:g} τ = {tmin[0]:.2g} ± {tmin[1]:.2g}",
            fmt(p["tst"]["value"], p["tst"]["error"]),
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
            g,
        ),
        (
            "γ, experimental form F/(πR1²) = γ(1/R2−1/R1) (dyn/cm)",
            "— (R2 > R1: undefined)",
            g,
        ),
        ("γ, R3 alternative R1 = R2 = R_max (dyn/cm)", "—", g),
        (
            "Young's modulus, Hertz at 10 % strain (Pa)",
            "—",
            fmt(p["young"]["value"], p["young"]["error"]),
        ),
    ]


def rows(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The stage's rows of the table (the plates' rows need the tension stage too)."""
    return stage_rows(summary, NAME, claims(), _rows)


def _rows(res: dict[str, Any], cl: list[Claim], summary: dict[str, Any]) -> list[dict[str, Any]]:
    p = _paper()
    c = res["combined"]
    out = _relaxation_rows(c, cl, p)
    out += _gamma_rows(c, cl[5:8], p)
    out += plate_rows(c, summary["stages"].get("tension", {}))
    q = c["young_modulus"]
    qp = q.get("physical") or {}
    ag = against("experiment", qp.get("value"), qp.get("error"), *_ve(p["young"]))
    text = (
        f"{fmt(q['value'], q['error'])} K/R = {fmt(qp.get('value'), qp.get('error'))}"
        if q["value"] is not None
        else "not computed"
    )
    out.append(row(NAME, *cl[8], text, ag, {"activetissue": qp, "sim": q}))
    return out


def _ve(q: dict[str, Any]) -> tuple[Any, Any]:
    return q["value"], q["error"]


def _relaxation_rows(c: dict[str, Any], cl: list[Claim], p: dict[str, Any]) -> list[dict]:
    """τ_r, one or two exponentials, the plateau, F_eq and R1–R3."""
    cs = p["cs"]
    n = c["runs"]
    q = c["relaxation_time"]
    qp = q.get("physical") or {}
    ag, _ = agree_text(
        [
            ("experiment", agreement(qp.get("value"), qp.get("error"), *_ve(p["tst"]))),
            ("paper", agreement(qp.get("value"), qp.get("error"), *p["tmin"])),
        ]
    )
    text = f"{fmt(q['value'], q['error'])} τ = {fmt(qp.get('value'), qp.get('error'))} "
    out = [row(NAME, *cl[0], text + f"(n = {q['n']})", ag, {"activetissue": qp, "sim": q})]
    pref = c["preferred_model"]
    nd = sum(m == "double" for m in pref)
    qf, qs = c["relaxation_time_fast"], c["relaxation_time_slow"]
    text = (
        f"double preferred in {nd}/{n}: τ_fast {fmt(qf['value'], qf['error'])}, "
        f"τ_slow {fmt(qs['value'], qs['error'])}"
    )
    ag = "yes" if nd == 0 else f"no ({nd}/{n} double)"
    out.append(row(NAME, *cl[1], text, ag, {"fast": qf, "slow": qs, "preferred": pref}))
    reached = c["plateau_reached"]
    ag = "yes" if reached == n else f"no ({reached}/{n})"
    out.append(row(NAME, *cl[2], f"{reached}/{n} runs", ag, {"reached": reached, "runs": n}))
    q = c["F_eq"]
    ag = against("paper", q["value"], q["error"], cs["F_eq"])
    tops = [x for x in c["contacts_top_mean"] if x is not None]
    lost = sum(bool(x) for x in c["contact_lost"])
    contact = f"; {np.mean(tops):.2g} cells touch the upper plate on average" if tops else ""
    if lost:
        contact += f", a plate untouched in the hold's second half in {lost}/{n} runs"
    values = {"activetissue": q, "contacts_top_mean": tops, "contact_lost": lost}
    out.append(row(NAME, *cl[3], fmt(q["value"], q["error"]) + contact, ag, values))
    r1, r2, r3 = c["R1"], c["R2"], c["R3"]
    fitted = c["r1_r2_fitted"]
    text = (
        f"{fmt(r1['value'], r1['error'])}, {fmt(r2['value'], r2['error'])}, "
        f"{fmt(r3['value'], r3['error'])}"
    )
    if fitted < n:
        text += f" (R1, R2 fitted in {fitted}/{n})"
    ag = against("paper R3", r3["value"], r3["error"], cs["R3"])
    out.append(row(NAME, *cl[4], text, ag, {"R1": r1, "R2": r2, "R3": r3}))
    return out


def _gamma_rows(c: dict[str, Any], cl: list[Claim], p: dict[str, Any]) -> list[dict]:
    """γ in the simulation's form, the experiment's and the R3 alternative."""
    n = c["runs"]
    out = []
    keys = ("surface_tension", "surface_tension_equatorial", "surface_tension_R3")
    for (claim, paper, experiment), key in zip(cl, keys, strict=True):
        q = c[key]
        qp = q.get("physical") or {}
        parts = [("experiment", agreement(qp.get("value"), qp.get("error"), *_ve(p["gamma"])))]
        if key == "surface_tension":
            ref = p["cs"]["surface_tension_dyn_per_cm"]
            parts.append(("paper", agreement(qp.get("value"), qp.get("error"), ref)))
        ag, _ = agree_text(parts)
        if q["value"] is None:
            notes = [x.removeprefix("not computed: ") for x in q.get("notes") or []]
            note = f"in {n}/{n} runs; " + "; ".join(notes) if notes else "in every run"
            text = f"not computed: {note}"
            out.append(row(NAME, claim, paper, experiment, text, "—", {"activetissue": q}))
        else:
            text = (
                f"{fmt(q['value'], q['error'])} K = "
                f"{fmt(qp.get('value'), qp.get('error'))} (n = {q['n']})"
            )
            values = {"activetissue": qp, "sim": q}
            out.append(row(NAME, claim, paper, experiment, text, ag, values))
    return out


def plate_rows(c: dict[str, Any], te: dict[str, Any]) -> list[dict[str, Any]]:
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
        rows.append(row(NAME, *claim, text, "yes" if ok == n else "no", {}))
    else:
        rows.append(row(NAME, *claim, "not measured", "—", {}))
    claim = ("γ from the plates = γ of the slab (K)", "—", "—")
    q = c.get("surface_tension") or {}
    slab = (te.get("result") or {}).get("surface_tension") if te.get("status") == "ok" else None
    if q.get("value") is not None and slab and slab.get("value") is not None:
        ag = agreement(q["value"], q.get("error"), slab["value"], slab.get("error"))
        plates, slab_text = fmt(q["value"], q.get("error")), fmt(slab["value"], slab.get("error"))
        text = f"plates {plates}, slab {slab_text}: ratio {q['value'] / slab['value']:.2g}"
        rows.append(row(NAME, *claim, text, ag[1], {"plates": q, "slab": slab}))
    else:
        text = "needs both the tension and compression stages"
        rows.append(row(NAME, *claim, text, "—", {}))
    claim = ("γ from the plates, R3 from the squeeze's cap, = γ of the slab (K)", "—", "—")
    q = c.get("surface_tension_cap") or {}
    if q.get("value") is not None and slab and slab.get("value") is not None:
        ag = agreement(q["value"], q.get("error"), slab["value"], slab.get("error"))
        plates, slab_text = fmt(q["value"], q.get("error")), fmt(slab["value"], slab.get("error"))
        text = f"plates {plates}, slab {slab_text}: ratio {q['value'] / slab['value']:.2g}"
        rows.append(row(NAME, *claim, text, ag[1], {"plates": q, "slab": slab}))
    elif "surface_tension_cap" not in c:
        rows.append(row(NAME, *claim, "not in this run's record (made before it)", "—", {}))
    else:
        text = "needs both the tension and compression stages, and a fitted R1"
        rows.append(row(NAME, *claim, text, "—", {}))
    return rows
