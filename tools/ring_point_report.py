"""The tables of docs/reproduction.md, generated from the evidence's files.

    python tools/ring_point_report.py out/ring                       # print the tables
    python tools/ring_point_report.py out/ring --update docs/reproduction.md

``--update`` replaces each block between ``<!-- BEGIN name -->`` and ``<!-- END name -->``
in the page with the table of that name (``isotropy``, ``scorecard``, ``sweep:<folder>``,
``calibrations``, ``sensitivity``, ``two_ways``, ``plates``, ``fusion``, ``headline``),
so the page's numbers are regenerated from the files.

Reads, under the folder given (each part is optional; a missing one reads "not run"):

* ``isotropy.json`` (``tools/isotropy_evidence.py``);
* the sweeps ``per_cell_per_step``, ``per_cell_persistent``, ``per_pair``
  (``examples/sweeps/ring_point/*.toml``), tabulated by ``tools/evidence_tables.py``;
* ``calib-<reading>/calibration.json`` (``activetissue calibrate``);
* ``score-<reading>/scorecard.json`` (``tools/scorecard.py``);
* ``tension-<reading>/summary.json`` (``activetissue tension``);
* ``plates/<run>/summary.json`` (``activetissue compress`` of a 1,000-cell ball droplet);
* ``fusion-paper/summary.json`` (``activetissue fuse`` of 2 × 1,000 cells, up to 50,000 τ);
* ``sens-<reading>/`` (the runs of ``activetissue sensitivity --step 0.2``).

Every number on the page comes from these files, so prose and tables cannot disagree.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

READINGS = {
    "per_cell-per_step": "`per_cell`, `per_step` (default)",
    "per_cell-persistent": "`per_cell`, `persistent`",
    "per_pair-per_step": "`per_pair`, `per_step`",
    "per_pair-persistent": "`per_pair`, `persistent`",
}
PAPER_D = 2.1e-4
BALL_FACTOR = 1.5


def load(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.is_file() else None


def fmt(x: float | None, err: float | None = None, digits: int = 2) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "—"
    s = f"{x:.{digits}g}"
    return s if err is None else f"{s} ± {err:.{max(digits - 1, 1)}g}"


def isotropy_table(root: Path) -> str:
    data = load(root / "isotropy.json")
    if data is None:
        return "isotropy: not run\n"
    lines = [
        "| scope | ring point | run (τ) | mean axis ratio | t(shape xx) | t(shape zz) "
        "| t(MSD xx) | ⟨(long axis · x)²⟩ |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in data["rows"]:
        lines.append(
            f"| `{r['active_scope']}` | `{r['ring_point']}` | {r['time']:g} | "
            f"{r['axis_ratio']:.2f} | {r['shape_t']['xx']:.1f} | {r['shape_t']['zz']:.1f} | "
            f"{r['msd_t']['xx']:.1f} | {r['long_axis_x2']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def calibration_row(c: dict[str, Any] | None) -> dict[str, str]:
    if c is None:
        return {}
    p, v, tau = c["parameters"], c["verification"], c.get("time_unit_s") or {}
    d = v["D"]["value"]
    return {
        "point": f"σ {p['active_force']['value']:g}, p_t {p['persistence_time']['value']:g}",
        "tau": fmt(tau.get("value"), tau.get("error")),
        "tau_ok": "yes" if tau.get("value") and 1.0 <= tau["value"] <= 10.0 else "no",
        "D": fmt(d, v["D"]["error"]),
        "D_ok": "yes" if PAPER_D / 2 <= d <= 2 * PAPER_D else f"no ({d / PAPER_D:.2g}×)",
        "tau_star": fmt(v["tau_star"]["value"], v["tau_star"]["error"]),
        "phi": fmt(v["phi"]["value"], v["phi"]["error"], 3),
        "alpha": fmt(v["alpha"]["value"], v["alpha"]["error"]),
        "t_c": fmt(v["t_c"]["value"], v["t_c"]["error"], 3),
    }


SWEEPS = {
    "per_cell-per_step": ("per_cell_per_step", None),
    "per_cell-persistent": ("per_cell-persistent-low", None),
    "per_pair-per_step": ("per_pair", "per_step"),
    "per_pair-persistent": ("per_pair", "persistent"),
}
D_EXP_UM2_MIN, R_UM = 0.22, 8.0


def grid_row(root: Path, reading: str) -> dict[str, str]:
    """For a reading without a calibration: the grid point whose D is nearest the paper's
    2.1e-4 among those that are tissues (D > 1e-4, φ within 10 % of 1), τ from D_exp."""
    from activetissue.errors import UserError
    from activetissue.sweep.store import read_store

    name, ring = SWEEPS[reading]
    try:
        df = read_store(str(root / name))
    except UserError:
        return {}
    df = df[df.status == "ok"]
    if ring is not None:
        df = df[df["model.ring_point"] == ring]
    ok = df[(df.D > 1e-4) & ((df.phi - 1.0).abs() <= 0.1)]
    if ok.empty:
        d_max = df.D.max()
        return {"point": f"none: no grid point is a fluid tissue (largest D {d_max:.2g} R²/τ)"}
    r = ok.iloc[int(np.argmin(np.abs(np.log(ok.D / PAPER_D))))]
    tau_s = r.D * R_UM**2 / D_EXP_UM2_MIN * 60.0
    return {
        "point": f"σ {r['model.active_force']:g}, p_t {r['model.persistence_time']:g} "
        "(grid point nearest the paper's D; not calibrated)",
        "tau": fmt(tau_s),
        "tau_ok": "yes" if 1.0 <= tau_s <= 10.0 else "no",
        "D": fmt(r.D),
        "D_ok": "yes" if PAPER_D / 2 <= r.D <= 2 * PAPER_D else f"no ({r.D / PAPER_D:.2g}×)",
        "tau_star": fmt(r.tau_star),
        "phi": fmt(r.phi, None, 3),
        "alpha": fmt(r.alpha),
        "t_c": fmt(r.t_c, None, 3),
    }


def score_rows(s: dict[str, Any] | None) -> dict[str, str]:
    if s is None:
        return {}
    out: dict[str, str] = {}
    r = s.get("rounding")
    if r:
        ratio = r["asphericity_final"] / r["asphericity_ball"]
        out["rounding"] = (
            f"{'yes' if ratio <= BALL_FACTOR else 'no'}: asphericity "
            f"{r['asphericity_initial']:.3f} → {r['asphericity_final']:.3f} in "
            f"{r['rounding_time']:.0f} τ ({ratio:.2g}× a ball's {r['asphericity_ball']:.3f}); "
            f"gyration axis ratio {r.get('gyration_ratio', float('nan')):.3f}"
        )
    rel = s.get("release")
    if rel:
        g = [row["gyration_ratio"] for row in rel["rows"]]
        k = max(1, len(g) // 10)
        end = float(np.mean(g[-k:]))
        back = (g[0] - end) / (g[0] - 1.0)
        out["release"] = (
            f"{'yes' if back > 0.5 else 'partly' if back > 0.2 else 'no'}: gyration axis "
            f"ratio {g[0]:.2f} → {end:.2f} in {rel['rows'][-1]['time']:.0f} τ "
            f"({100 * back:.0f} % of the way back to 1)"
        )
    c = s.get("compression")
    if c:
        top, bot = c["plateau_force_top"], c["plateau_force_bottom"]
        summ = c.get("summary") or {}
        gam = summ.get("surface_tension") or {}
        tr = summ.get("relaxation_time") or {}
        phys = tr.get("physical") or {}
        out["compression"] = (
            f"top {fmt(top['value'], top['error'])}, bottom {fmt(-bot['value'], bot['error'])} "
            f"K·R; γ (Laplace) {fmt(gam.get('value'), gam.get('error'))} K; τ_r "
            f"{fmt(tr.get('value'), tr.get('error'))} τ = "
            f"{fmt(phys.get('value'), phys.get('error'))} min"
        )
    f = s.get("fusion")
    if f:
        rows = f["rows"]
        k = max(1, len(rows) // 10)
        g0 = np.mean([x["gyration_ratio"] for x in rows[:k]])
        g1 = np.mean([x["gyration_ratio"] for x in rows[-k:]])
        h0 = np.mean([x["aspect_ratio"] for x in rows[:k]])
        h1 = np.mean([x["aspect_ratio"] for x in rows[-k:]])
        d0, d1 = rows[0]["centre_distance"], rows[-1]["centre_distance"]
        crossed = rows[-1].get("crossed_fraction", float("nan"))
        back = (g0 - g1) / (g0 - 1.0)
        verdict = "yes" if back > 0.5 else "begins" if back > 0.03 else "no"
        out["fusion"] = (
            f"{verdict} in {rows[-1]['time']:.0f} τ ({100 * back:.0f} % of the way to 1): "
            "gyration AR "
            f"{g0:.2f} → {g1:.2f}, hull AR {h0:.2f} → {h1:.2f}; centres {d0:.1f} → {d1:.1f} R; "
            f"{100 * crossed:.0f} % of cells across the mid-plane"
        )
    return out


def tension_row(t: dict[str, Any] | None) -> str:
    if t is None:
        return "not run"
    g = t["surface_tension"]
    p = g["physical"]
    sign = "yes" if g["value"] > 2 * g["error"] else "no"
    return (
        f"{sign}: γ = {fmt(g['value'], g['error'])} K = {fmt(p['value'], p['error'])} dyn/cm "
        f"(contacts {g['contact']:.3g}, pulls {g['active']:.3g}; {t['cells']} cells, "
        f"{t['duration']:g} τ)"
    )


def sensitivity_rows(root: Path, reading: str) -> dict[str, str]:
    """D at −20 % of σ and of p_t from the finished runs of ``sens-<reading>``
    (``activetissue sensitivity --step 0.2``), each the mean over its seeds."""
    from activetissue.errors import UserError
    from activetissue.sweep.store import read_store

    try:
        df = read_store(str(root / f"sens-{reading}"))
    except UserError:
        return {}
    df = df[df.status == "ok"]
    keys = ["model.adhesion", "model.active_force", "model.persistence_time"]
    first = load(root / f"sens-{reading}" / "sweep.json")["points"][0]  # the point itself
    centre = {k: float(first[k.split(".", 1)[1]]) for k in keys}
    out = {}
    for name in ("active_force", "persistence_time"):
        col = f"model.{name}"
        others = [k for k in keys if k != col]
        low = df[
            (df[col] < 0.9 * centre[col])
            & np.all([np.isclose(df[k], centre[k]) for k in others], axis=0)
        ]
        mid = df[np.all([np.isclose(df[k], centre[k]) for k in keys], axis=0)]
        if low.empty:
            out[name] = "not run"
            continue
        d, d0 = float(low.D.mean()), float(mid.D.mean()) if not mid.empty else float("nan")
        out[name] = (
            f"{'yes' if d < 1e-4 else 'no'}: D = {fmt(d)} at {low[col].iloc[0]:g} "
            f"({len(low)} seed{'s' if len(low) > 1 else ''}; {fmt(d0)} at the point)"
        )
    return out


def scorecard(root: Path) -> str:
    cols = list(READINGS)
    cal = {
        r: calibration_row(load(root / f"calib-{r}" / "calibration.json")) or grid_row(root, r)
        for r in cols
    }
    score = {r: score_rows(load(root / f"score-{r}" / "scorecard.json")) for r in cols}
    tens = {r: tension_row(load(root / f"tension-{r}" / "summary.json")) for r in cols}
    sens = {r: sensitivity_rows(root, r) for r in cols}
    claims = [
        ("calibrated point (Γ 0.04)", lambda r: cal[r].get("point", "none")),
        ("τ inside the paper's 1–10 s", lambda r: _j(cal[r], "tau_ok", "tau")),
        ("D within 2× of 2.1e-4 R²/τ", lambda r: _j(cal[r], "D_ok", "D")),
        ("τ* inside 0.03–0.08 (tissue 0.069)", lambda r: cal[r].get("tau_star", "—")),
        ("φ within 10 % of 1", lambda r: cal[r].get("phi", "—")),
        ("α ≈ 1 above t_c", lambda r: cal[r].get("alpha", "—")),
        ("σ − 20 % arrests (D < 1e-4)", lambda r: sens[r].get("active_force", "not run")),
        ("p_t − 20 % arrests (D < 1e-4)", lambda r: sens[r].get("persistence_time", "not run")),
        (
            "a cube rounds at σ 1, p_t 0.1 (≤ 1.5× a ball)",
            lambda r: score[r].get("rounding", "not run"),
        ),
        ("a squeezed droplet rounds back", lambda r: score[r].get("release", "not run")),
        ("plates balance; γ from the plates", lambda r: score[r].get("compression", "not run")),
        ("positive surface tension (slab)", lambda r: tens[r]),
        ("two droplets fuse (AR falls)", lambda r: score[r].get("fusion", "not run")),
    ]
    lines = ["| claim of the paper | " + " | ".join(READINGS[r] for r in cols) + " |"]
    lines.append("|---|" + "---|" * len(cols))
    for claim, get in claims:
        lines.append(f"| {claim} | " + " | ".join(get(r) for r in cols) + " |")
    return "\n".join(lines) + "\n"


def _j(row: dict[str, str], verdict: str, value: str) -> str:
    return f"{row[verdict]}: {row[value]}" if verdict in row else "—"


def calibrations(root: Path) -> str:
    lines = [
        "| calibration | σ | p_t | τ (s) | D (R²/τ) | t_c (τ) | τ* | φ | α |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for folder in sorted(root.glob("calib-*")):
        c = load(folder / "calibration.json")
        if c is None:
            continue
        r = calibration_row(c)
        sig, pt = c["parameters"]["active_force"], c["parameters"]["persistence_time"]
        # With --time-unit the fit holds τ (as the presets record it); the τ its D implies
        # is beside it, not in its place.
        held = (c.get("calibration_targets") or {}).get("time_unit")
        tau = r["tau"] if held in (None, "") else f"{held} held (its D gives {r['tau']})"
        lines.append(
            f"| `{folder.name}` ({c['tissue']}) | {fmt(sig['value'], sig['error'])} "
            f"| {fmt(pt['value'], pt['error'])} | {tau} "
            f"| {r['D']} | {r['t_c']} | {r['tau_star']} | {r['phi']} | {r['alpha']} |"
        )
    return "\n".join(lines) + "\n"


def sensitivity_table(root: Path) -> str:
    """(∂O/∂x)(x/O) at each reading's point beside the paper's: "agrees" when the sign is the
    same and the size within 2× (allowing 2 standard errors); "not decided" when the error
    is as large as the value."""
    lines = [
        "| reading | observable | x | activetissue | paper | agrees? |",
        "|---|---|---|---|---|---|",
    ]
    for r, label in READINGS.items():
        s = load(root / f"sens-{r}" / "sensitivity.json")
        if s is None:
            continue
        for obs, per in s["sensitivity"].items():
            for x, q in per.items():
                ref = s["paper"][obs][x]
                v, e = q["value"], q["error"]
                if e >= abs(v):
                    verdict = "not decided"
                else:
                    lo, hi = abs(v) - 2 * e, abs(v) + 2 * e
                    same = np.sign(v) == np.sign(ref)
                    verdict = "yes" if same and hi >= abs(ref) / 2 and lo <= 2 * abs(ref) else "no"
                lines.append(f"| {label} | {obs} | {x} | {fmt(v, e)} | {ref:g} | {verdict} |")
    return "\n".join(lines) + "\n"


TWO_WAYS = [
    ("`per_cell`, `per_step`, Γ 0.04 (preset), straight from rounding", "compress-default",
     "tension-per_cell-per_step"),
    ("`per_cell`, `per_step`, Γ 0.04 (preset), after 200 τ at the point",
     "score-per_cell-per_step/compression", "tension-per_cell-per_step"),
    ("`per_cell`, `per_step`, Γ 0.1, after 200 τ at the point", "score-gamma0.1/compression",
     "tension-gamma0.1"),
    ("`per_cell`, `persistent` (σ 0.6, p_t 0.02)", "score-per_cell-persistent/compression",
     "tension-per_cell-persistent"),
    ("`per_pair`, `persistent` (σ 0.12, p_t 0.3)", "score-per_pair-persistent/compression",
     "tension-per_pair-persistent"),
]  # fmt: skip


def two_ways(root: Path) -> str:
    """γ from the slab beside γ from the plates (Laplace, simulation form), with the plates'
    balance and contacts where the compression recorded them."""
    lines = [
        "| tissue | γ slab (K) | γ plates (K) | difference (σ) | plates: top / bottom force (K·R) "
        "| cells on top / bottom | R3 (R; paper 5.3) |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, comp, slab in TWO_WAYS:
        c = load(root / comp / "summary.json")
        t = load(root / slab / "summary.json")
        if c is None or t is None:
            lines.append(f"| {label} | not run | | | | | |")
            continue
        gs, gp = t["surface_tension"], c.get("surface_tension") or {}
        if gp.get("value") is not None:
            z = (gp["value"] - gs["value"]) / np.hypot(gp["error"], gs["error"])
            diff = f"{z:+.1f}"
        else:
            diff = "—"
        fb = c.get("force_balance")
        if fb and fb.get("balanced") is not None:
            bal = (
                f"{fmt(fb['top']['value'], fb['top']['error'])} / "
                f"{fmt(fb['bottom']['value'], fb['bottom']['error'])} "
                f"({'balanced' if fb['balanced'] else 'not balanced'})"
            )
        else:
            bal = "not recorded"
        pl = c.get("plates") or {}
        cells = (
            f"{pl['cells_touching_top']:.1f} / {pl['cells_touching_bottom']:.1f}"
            if pl.get("cells_touching_top") is not None
            else "not recorded"
        )
        r3 = (c.get("R3") or {}).get("value")
        lines.append(
            f"| {label} | {fmt(gs['value'], gs['error'])} | "
            f"{fmt(gp.get('value'), gp.get('error'))} | {diff} | {bal} | {cells} | {fmt(r3)} |"
        )
    return "\n".join(lines) + "\n"


SLABS = {0.04: "tension-per_cell-per_step", 0.1: "tension-gamma0.1"}
"""The slab measured at each adhesion of the default reading (500 cells)."""


def _plate_summaries(root: Path) -> list[dict[str, Any]]:
    """The summaries of the compressions under ``plates/`` that recorded a force balance."""
    runs = [load(p) for p in sorted((root / "plates").glob("*/summary.json"))]
    return [c for c in runs if c is not None and "force_balance" in c]


def _cap_gamma(c: dict[str, Any]) -> float | None:
    """γ by the contact form with R3 the cap of the squeeze (the summary's
    ``surface_tension_cap``; computed from its fields for runs made before it existed)."""
    from activetissue.analysis.tensiometry import cap_radius, surface_tension_contact

    q = c.get("surface_tension_cap")
    if q is not None:
        return q.get("value")
    f, r1, r2 = (c.get(k, {}).get("value") for k in ("F_eq", "R1", "R2"))
    if f is None or r1 is None or r2 is None or not c["R1"].get("fitted", True):
        return None
    return surface_tension_contact(f, r1, r2, cap_radius(r1, 0.5 * c["setup"]["compression"]))


def plates(root: Path) -> str:
    """The tensiometer runs under ``plates/`` (1,000-cell ball droplets at the default
    reading), one row each, beside the slab's γ at the same adhesion."""
    lines = [
        "| Γ | strain | hold (τ) | closing | seed | top / bottom force (K·R) | cells on top / "
        "bottom | R3 (R) | τ_r (τ) | F_eq (K·R) | γ plates (K) | γ plates, cap R3 (K) "
        "| γ slab (K) | difference (σ) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    groups: dict[tuple, list[float]] = {}
    caps: dict[tuple, list[float]] = {}
    for c in _plate_summaries(root):
        o, adhesion = c["options"], c["parameters"]["adhesion"]
        fb, pl = c["force_balance"], c["plates"]
        bal = (
            f"{fmt(fb['top']['value'], fb['top']['error'])} / "
            f"{fmt(fb['bottom']['value'], fb['bottom']['error'])} "
            f"({'balanced' if fb['balanced'] else 'not balanced'})"
        )
        gp = c.get("surface_tension") or {}
        slab = load(root / SLABS.get(round(adhesion, 3), "none") / "summary.json")
        gs = slab["surface_tension"] if slab else {}
        diff = "—"
        if gp.get("value") is not None and gs.get("value") is not None:
            diff = f"{(gp['value'] - gs['value']) / np.hypot(gp['error'], gs['error']):+.1f}"
        tau = c.get("relaxation_time") or {}
        f_eq = c.get("F_eq") or {}
        key = (adhesion, o["strain"], o["hold_time"], o.get("closing", "top"))
        if gp.get("value") is not None:
            groups.setdefault(key, []).append(gp["value"])
        cap = _cap_gamma(c)
        if cap is not None:
            caps.setdefault(key, []).append(cap)
        lines.append(
            f"| {adhesion:g} | {o['strain']:g} | {o['hold_time']:g} | {o.get('closing', 'top')} "
            f"| {c['seed']} | {bal} | {pl['cells_touching_top']:.1f} / "
            f"{pl['cells_touching_bottom']:.1f} | {fmt((c.get('R3') or {}).get('value'))} | "
            f"{fmt(tau.get('value'), tau.get('error'))} | "
            f"{fmt(f_eq.get('value'), f_eq.get('error'))} | "
            f"{fmt(gp.get('value'), gp.get('error'))} | {fmt(cap)} | "
            f"{fmt(gs.get('value'), gs.get('error'))} | {diff} |"
        )
    if len(lines) == 2:
        lines.append("| not run | | | | | | | | | | | | | |")
    for (adhesion, strain, hold, closing), values in sorted(groups.items()):
        if len(values) < 2:
            continue
        slab = load(root / SLABS.get(round(adhesion, 3), "none") / "summary.json")
        gs = slab["surface_tension"] if slab else {}
        mean = float(np.mean(values))
        se = float(np.std(values, ddof=1) / np.sqrt(len(values)))
        cap = caps.get((adhesion, strain, hold, closing), [])
        cap_text = "—"
        if len(cap) >= 2:
            cap_mean, cap_se = float(np.mean(cap)), float(np.std(cap, ddof=1) / np.sqrt(len(cap)))
            cap_text = f"**{fmt(cap_mean, cap_se)}**"
            if gs.get("value") is not None:
                z = (cap_mean - gs["value"]) / np.hypot(cap_se, gs["error"])
                cap_text += f" ({z:+.1f} σ)"
        diff = "—"
        if gs.get("value") is not None:
            diff = f"{(mean - gs['value']) / np.hypot(se, gs['error']):+.1f}"
        lines.append(
            f"| **{adhesion:g}** | **{strain:g}** | **{hold:g}** | **{closing}** | "
            f"**mean of {len(values)}** | | | | | | **{fmt(mean, se)}** (SE over seeds) | "
            f"{cap_text} | {fmt(gs.get('value'), gs.get('error'))} | **{diff}** |"
        )
    return "\n".join(lines) + "\n"


GAMMA_EXP = 0.8
"""The experiment's surface tension (dyn/cm), for Young's rescaling."""


def fusion_table(root: Path) -> str:
    """The paper-length fusion (``fusion-paper/``): its fit, geometry and rescaled τ_f."""
    f = load(root / "fusion-paper" / "summary.json")
    if f is None:
        return "Not run yet (`fusion-paper/summary.json` is missing).\n"
    setup, ar, geo = f["setup"], f["aspect_ratio"], f["geometry"]
    rnd = setup.get("roundness") or {}
    shape = ", ".join(
        f"{v['ratio']:.2g}× a ball's" for k, v in sorted(rnd.items()) if isinstance(v, dict)
    )
    tau, ar_inf = f["decay_time"], f["AR_inf"]
    fit = f["fit"]
    lines = [
        "| quantity | activetissue | paper | experiment |",
        "|---|---|---|---|",
        f"| droplets | {setup['cells_a']} + {setup['cells_b']} cells, "
        f"{setup['droplet_a'].split('initial_shape=')[-1].rstrip(')')}; hull asphericity "
        f"{shape} | 2 × 1,000 rounded cubes | — |",
        f"| run | {f['time']:g} τ ({f['stopped']}) | ~50,000 τ | — |",
        f"| 3D hull aspect ratio | {ar['initial']:.3g} → {ar['final']:.3g} | ≈ 2.3 → plateau "
        "| ≈ 2 → 1 |",
    ]
    if fit.get("converged"):
        lines.append(
            f"| τ_f, AR_∞ + A exp(−t/τ_f) | {fmt(tau['value'], tau['error'])} τ, AR_∞ "
            f"{fmt(ar_inf['value'], ar_inf['error'], 3)} | 33,500 τ | — |"
        )
    else:
        lines.append(f"| τ_f | not fitted: {fit.get('message', '')} | 33,500 τ | — |")
    proj = f["projected"]
    fit2 = proj["fit"]
    tau2 = proj["decay_time"]
    fitted2 = (
        f"τ_f {fmt(tau2['value'], tau2['error'])} τ"
        if fit2.get("converged")
        else f"τ_f not fitted: {fit2.get('message', '')}"
    )
    lines.append(
        f"| 2D projected aspect ratio (along z) | {ar['initial_2d']:.3g} → {ar['final_2d']:.3g};"
        f" {fitted2} | — | ≈ 2 → 1 |"
    )
    series = root / "fusion-paper" / "aspect_ratio.csv"
    if series.is_file():
        import pandas as pd

        tab = pd.read_csv(series)
        marks = np.arange(0.0, float(tab["time"].iloc[-1]) + 1.0, 10_000.0)
        means = [
            tab["aspect_ratio"][(tab["time"] >= m) & (tab["time"] < m + 2_500.0)].mean()
            for m in marks
        ]
        path = ", ".join(f"{m / 1000:g}k: {v:.3g}" for m, v in zip(marks, means, strict=True))
        lines.append(f"| hull AR, mean over 2,500 τ from each mark | {path} | — | — |")
    if geo.get("time"):
        ga = geo["gyration_aspect_ratio"]
        lines.append(f"| gyration aspect ratio | {ga[0]:.3g} → {ga[-1]:.3g} | — | — |")
        lines.append(
            f"| centres of mass, neck radius | {geo['centre_distance'][0]:.3g} → "
            f"{geo['centre_distance'][-1]:.3g} R; {geo['neck_radius'][0]:.3g} → "
            f"{geo['neck_radius'][-1]:.3g} R | — | — |"
        )
        lines.append(
            f"| mixing: cells across the mid-plane | {100 * geo['crossed_fraction'][-1]:.0f} % "
            "| — | — |"
        )
    slab = load(root / "tension-per_cell-per_step" / "summary.json")
    if not fit.get("converged") and geo.get("time") and slab:
        # No plateau to fit: an estimate from how far the centres have come towards those of
        # two halves of one ball (3/8 of its radius from its middle each), exponential
        # through the first and last points.
        d0, d1, t1 = geo["centre_distance"][0], geo["centre_distance"][-1], geo["time"][-1]
        r_a = 0.5 * (d0 + f["options"]["overlap"])
        d_inf = 0.75 * 2 ** (1 / 3) * r_a
        done = (d0 - d1) / (d0 - d_inf)
        if 0 < done < 1:
            est = t1 / np.log((d0 - d_inf) / (d1 - d_inf))
            g = slab["surface_tension"]["physical"]
            ratio = GAMMA_EXP / g["value"]
            minutes = est * f["units"]["time_s"] / 60
            radius = f["rescaled_decay_time"]["radius_ratio"]
            lines.append(
                f"| estimate from the centres (not a fit): {100 * done:.0f} % of the way from "
                f"{d0:.3g} R to {d_inf:.3g} R (two halves of one ball), exponential through the "
                f"ends | τ ≈ {est:.2g} τ; rescaled with the slab's γ (γ_exp/γ_sim = "
                f"{ratio:.3g}) ≈ {minutes * radius / ratio:.2g} min, with the paper's 23 ≈ "
                f"{minutes * radius / 23:.2g} min | 33,500 τ; 195 min | 207 ± 23 min |"
            )
    if fit.get("converged") and slab:
        g = slab["surface_tension"]["physical"]
        ratio = GAMMA_EXP / g["value"]
        ratio_err = ratio * g["error"] / g["value"]
        minutes = tau["value"] * f["units"]["time_s"] / 60
        radius = f["rescaled_decay_time"]["radius_ratio"]
        scaled = minutes * radius / ratio
        err = scaled * float(np.hypot(tau["error"] / tau["value"], ratio_err / ratio))
        lines.append(
            f"| τ_f rescaled, measured γ (slab {fmt(g['value'], g['error'])} dyn/cm, "
            f"γ_exp/γ_sim = {ratio:.3g}, R_exp/R_sim = {radius:g}) | {fmt(scaled, err)} min "
            "| 195 min | 207 ± 23 min |"
        )
        paper_scaled = f["rescaled_decay_time"]
        lines.append(
            f"| τ_f rescaled as the paper did (γ_exp/γ_sim = {paper_scaled['tension_ratio']:g}) "
            f"| {fmt(paper_scaled['value'], paper_scaled['error'])} min | 195 min "
            "| 207 ± 23 min |"
        )
    return "\n".join(lines) + "\n"


def _tensiometer_clause(root: Path, slab: dict[str, Any]) -> str:
    """The tensiometer in a sentence, from the runs under ``plates/`` (both plates closing)."""
    by_hold: dict[float, list[dict[str, Any]]] = {}
    for c in _plate_summaries(root):
        o = c["options"]
        if (
            c["parameters"]["adhesion"] == 0.04
            and o["strain"] == 0.1
            and o.get("closing") == "both"
            and (c.get("surface_tension") or {}).get("value") is not None
        ):
            by_hold.setdefault(o["hold_time"], []).append(c)
    parts = []
    for hold, runs in sorted(by_hold.items()):
        if len(runs) < 2:
            continue
        g = [r["surface_tension"]["value"] for r in runs]
        taus = [r["relaxation_time"]["value"] for r in runs if r["relaxation_time"]["value"]]
        se = float(np.std(g, ddof=1) / np.sqrt(len(g)))
        parts.append(
            f"{fmt(float(np.mean(g)), se)} K after {hold:g} τ (τ_r {min(taus):.2g}–"
            f"{max(taus):.2g} τ, {len(runs)} seeds)"
        )
    plates = "; ".join(parts) if parts else "not run"
    return (
        "With both plates closing, a 1,000-cell droplet's force is still falling after the "
        "paper's 500 τ hold (the paper's model relaxes in 98 τ, the experiment in "
        f"4.5 ± 0.8 min); Laplace's γ from the plates is {plates}, against "
        f"{fmt(slab['value'], slab['error'])} K from the slab (the paper's model 0.077 K, the "
        "experiment 0.8 dyn/cm)"
    )


def _paper_fusion(root: Path) -> str:
    """The paper-length fusion in a clause, or nothing when it has not run."""
    f = load(root / "fusion-paper" / "summary.json")
    if f is None or not f["geometry"].get("time"):
        return ""
    g, ar = f["geometry"], f["aspect_ratio"]
    tau = f["decay_time"]
    fitted = (
        f"τ_f = {fmt(tau['value'], tau['error'])} τ"
        if f["fit"].get("converged")
        else "τ_f not determined"
    )
    return (
        f"; 2 × {f['setup']['cells_a']:,} cells over {f['time']:,.0f} τ fuse slowly "
        f"(centres {g['centre_distance'][0]:.3g} → {g['centre_distance'][-1]:.3g} R, hull AR "
        f"{ar['initial']:.3g} → {ar['final']:.3g}), {fitted} (section 7)"
    )


def headline(root: Path) -> str:
    """The page's summary bullets, their numbers read from the same files as the tables."""
    from activetissue.sweep.store import read_store

    cal = load(root / "calib-per_cell-per_step" / "calibration.json")
    per = load(root / "calib-per_cell-persistent" / "calibration.json")
    p, v, tau = cal["parameters"], cal["verification"], cal["time_unit_s"]
    grid = read_store(str(root / "per_cell_per_step"))
    paper = grid[np.isclose(grid["model.active_force"], 0.88)
                 & np.isclose(grid["model.persistence_time"], 0.07)]  # fmt: skip
    d_paper = float(paper.D.mean())
    pp = read_store(str(root / "per_pair"))
    pp_step = pp[pp["model.ring_point"] == "per_step"]
    collapse = pp_step[pp_step.phi >= 1.1]
    sens = sensitivity_rows(root, "per_cell-per_step")
    score = load(root / "score-per_cell-per_step" / "scorecard.json")
    slab = load(root / "tension-per_cell-per_step" / "summary.json")["surface_tension"]
    rows = score_rows(score)
    sigma, pt = p["active_force"], p["persistence_time"]
    lines = [
        "* It is the one reading that has a fluid phase and a jamming line in the range of the "
        "paper's parameters and calibrates to the ectoderm's tracks with the paper's chain of "
        "units: with τ held at the paper's 4 s (so that D_sim = D_exp τ/R² is a target, as the "
        f"paper's D_sim = {PAPER_D:g} R²/τ is), the fit is "
        f"σ = {fmt(sigma['value'], sigma['error'])}, "
        f"p_t = {pt['value']:g}, τ = {fmt(tau['value'], tau['error'])} s, with "
        f"D = {fmt(v['D']['value'], v['D']['error'])} R²/τ, "
        f"τ* = {fmt(v['tau_star']['value'], v['tau_star']['error'])} and "
        f"φ = {v['phi']['value']:.2f} (section 4).",
        "* `per_cell` with the `persistent` point is far more mobile: at the paper's σ 0.88, "
        "p_t 0.07 the cells' MSDs reach the droplet's size within the run, and it calibrates "
        f"only at σ = {per['parameters']['active_force']['value']:g}, "
        f"p_t = {per['parameters']['persistence_time']['value']:g} "
        f"(τ = {per['time_unit_s']['value']:.2g} s), the edge of its grid. `per_pair` with "
        f"`per_step` is arrested (largest D {pp_step.D.max():.2g} R²/τ) everywhere below its "
        f"collapse (φ ≥ {collapse.phi.min():.2f} from σ = "
        f"{collapse['model.active_force'].min():g}): it has no fluid tissue to calibrate "
        "(section 3).",
        "",
        "**What the default does not reproduce, with the numbers** (scorecard, section 5):",
        "",
        f"* The paper's own point (σ 0.88, p_t 0.07) is {d_paper / PAPER_D:.0f}× more mobile "
        f"than the paper reports (D = {d_paper:.2g} against {PAPER_D:g} R²/τ).",
        f'* "20 % less σ or p_t arrests the tissue": σ − 20 %: {sens["active_force"]}; '
        f"p_t − 20 %: {sens['persistence_time']}.",
        f"* {_tensiometer_clause(root, slab)}; a squeezed droplet rounds back "
        f"{rows['release'].split(': ', 1)[0]} ({rows['release'].split('(')[-1].rstrip(')')}); "
        f"two droplets at the preset fuse: {rows['fusion'].split(':')[0]}{_paper_fusion(root)}.",
    ]
    return "\n".join(lines) + "\n"


def block(root: Path, name: str) -> str:
    if name == "isotropy":
        return isotropy_table(root)
    if name == "scorecard":
        return scorecard(root)
    if name == "calibrations":
        return calibrations(root)
    if name == "sensitivity":
        return sensitivity_table(root)
    if name == "two_ways":
        return two_ways(root)
    if name == "plates":
        return plates(root)
    if name == "fusion":
        return fusion_table(root)
    if name == "headline":
        return headline(root)
    if name.startswith("sweep:"):
        from evidence_tables import table

        # The whole table, its header and separator rows included (without them Markdown
        # shows the rows as text), then the line of run counts.
        return table(str(root / name.split(":", 1)[1])) + "\n"
    raise SystemExit(f"unknown block {name!r}")


def update(page: Path, root: Path) -> None:
    import re

    from activetissue.io.jsonio import atomic_write

    text = page.read_text()
    pattern = re.compile(r"(<!-- BEGIN (\S+) -->\n).*?(<!-- END \2 -->)", re.S)
    new = pattern.sub(lambda m: m.group(1) + block(root, m.group(2)) + m.group(3), text)
    atomic_write(page, lambda fh: fh.write(new))


def main() -> None:
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "out/ring")
    if len(sys.argv) > 3 and sys.argv[2] == "--update":
        update(Path(sys.argv[3]), root)
        return
    for name in ("isotropy", "calibrations", "scorecard"):
        print(f"## {name}\n")
        print(block(root, name))


if __name__ == "__main__":
    main()
