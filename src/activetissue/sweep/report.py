"""Printed tables and figures of calibrations and sensitivity analyses."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from activetissue import paper

PAPER_SENSITIVITY = paper.sensitivity_table()
"""The paper's SI table: (∂O/∂x)(x/O) at the ectoderm best fit."""
SYMBOLS = {"adhesion": "Gamma", "active_force": "sigma", "persistence_time": "p_t"}
GREEK = {"adhesion": "Γ", "active_force": "σ", "persistence_time": "p_t"}


def _num(v: Any, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{digits}g}"


def _pm(q: dict[str, Any] | None, digits: int = 3) -> str:
    if not q or q.get("value") is None:
        return "-"
    e = q.get("error")
    return _num(q["value"], digits) + (f" ± {_num(e, 2)}" if e is not None else "")


def format_calibration(result: dict[str, Any]) -> str:
    """Table 1 of the calibrated tissue beside the paper's, with targets and mismatches."""
    paper = result["paper"]
    lines = [
        f"Calibration ({result['tissue']}); model reading: "
        + ", ".join(f"{k}={v}" for k, v in result["model_reading"].items()),
        "",
        f"{'parameter':<22}{'this fit':>24}{'paper (' + paper['tissue'] + ')':>24}",
    ]
    for k in ("adhesion", "active_force", "persistence_time"):
        p = result["parameters"][k]
        mark = "" if p["fitted"] else " (fixed)"
        lines.append(f"{SYMBOLS[k]:<22}{_pm(p) + mark:>24}{_num(paper[k]):>24}")
    lines.append(f"{'tau (s)':<22}{_pm(result['time_unit_s']):>24}{_num(paper['time_unit_s']):>24}")
    lines.append(
        f"{'R (um)':<22}{_pm(result['length_unit_um']):>24}{_num(paper['length_unit_um']):>24}"
    )
    if result.get("force_unit_dyn"):
        force = _pm(result["force_unit_dyn"])
        lines.append(f"{'K*R (dyn) = Y R^2':<22}{force:>24}{_num(paper['force_unit_dyn']):>24}")
    g = result.get("grid_source") or {}
    if g.get("grid"):
        size = (
            f" ({g['cells']} cells, {_num(g['duration'])} tau, {g['seeds']} seeds per point, D by "
            f"{g['estimator']})"
            if g.get("cells")
            else ""
        )
        stage = result.get("stage", "grid")
        lines += ["", f"{stage} stage on {g['grid']}{size}"]
    t = result["targets"]
    lines += [
        "",
        f"targets: D = {_num(t['D'])} ± {_num(t['D_error'], 2)} um^2/min, "
        f"t_c = {_num(t['t_c'])} min, R = {_num(t['radius'])} um -> "
        f"tau* = {_num(t['tau_star'])} ± {_num(t['tau_star_error'], 2)}; "
        f"phi = {_num(t['phi'])} ± {_num(t['phi_error'], 2)}",
    ]
    obs = result["verification"] or result["predicted"]
    where = "verification runs" if result["verification"] else "predicted (no verification runs)"
    lines.append(
        f"at the best fit ({where}): D = {_pm(obs.get('D'))} R^2/tau, "
        f"tau* = {_pm(obs.get('tau_star'))}, "
        f"phi = {_pm(obs.get('phi'))}, alpha = {_pm(obs.get('alpha'))}"
    )
    if result["mismatch"]:
        lines.append("MISMATCH:")
        lines += [f"  - {m}" for m in result["mismatch"]]
    else:
        lines.append("all targets matched within 2 standard errors")
    return "\n".join(lines)


def _mean_curves(rows: pd.DataFrame | None) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    if rows is None or rows.empty:
        return None
    ok = rows[(rows["status"] == "ok") & rows["curve_lag"].map(len).gt(0)]
    if ok.empty:
        return None
    n = min(len(x) for x in ok["curve_lag"])
    lag = np.asarray(ok["curve_lag"].iloc[0][:n], float)
    msd = np.nanmean(np.stack([np.asarray(x[:n], float) for x in ok["curve_msd"]]), axis=0)
    a2 = np.nanmean(np.stack([np.asarray(x[:n], float) for x in ok["curve_alpha2"]]), axis=0)
    return lag, msd, a2


def calibration_figure(
    rows: pd.DataFrame | None, targets: dict[str, Any], result: dict[str, Any]
) -> Any:
    """MSD and α₂ of the experiment and of the best-fit simulation, in µm and minutes."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 3.8), layout="constrained")
    ax_m, ax_a = fig.subplots(1, 2)
    tau_s = result["time_unit_s"]["value"]
    shown_tau = tau_s
    note = ""
    if not tau_s:
        # No τ from this fit (no positive D): draw with the paper's τ so both curves share
        # physical units, and say so.
        shown_tau = float(result["paper"]["time_unit_s"])
        note = f" (τ not determined: simulation drawn with the paper's τ = {shown_tau:g} s)"
    r = targets["radius"]
    exp = targets.get("curves")
    if exp is not None:
        e = exp[(exp["lag"] > 0) & np.isfinite(exp["msd"])]
        ax_m.loglog(e["lag"], e["msd"], "o", ms=3, color="black", label="experiment")
        ax_a.semilogx(e["lag"], e["alpha2"], "o", ms=3, color="black", label="experiment")
    sim = _mean_curves(rows)
    t_lo, t_hi = 1.0, 100.0
    if sim is not None:
        lag, msd, a2 = sim
        lag_min, msd_um = lag * shown_tau / 60.0, msd * r**2
        good = np.isfinite(msd_um) & (msd_um > 0)
        ax_m.loglog(lag_min[good], msd_um[good], "-", color="tab:red", label="best-fit simulation")
        ax_a.semilogx(lag_min, a2, "-", color="tab:red", label="best-fit simulation")
        t_lo, t_hi = float(lag_min[0]), float(lag_min[-1])
    unit_t, unit_l = "min", "µm²"
    if exp is None:
        t = np.geomspace(max(t_lo, 1e-3), max(t_hi, 2 * t_lo), 50)
        ax_m.loglog(
            t,
            6 * targets["D"] * t,
            "--",
            color="black",
            label=f"6 D t, D = {targets['D']:g} µm²/min",
        )
    ax_a.axvline(
        targets["t_c"], color="black", ls=":", label=f"t_c experiment = {targets['t_c']:g} min"
    )
    ax_m.set_xlabel(f"lag ({unit_t})")
    ax_m.set_ylabel(f"MSD ({unit_l})")
    ax_a.set_xlabel(f"lag ({unit_t})")
    ax_a.set_ylabel("α₂")
    best = result.get("best", {})
    fig.suptitle(
        "best fit "
        + ", ".join(f"{GREEK.get(k, k)} = {v:.3g}" for k, v in best.items())
        + (f", τ = {tau_s:.2g} s" if tau_s else "")
        + note,
        fontsize=9,
    )
    for ax in (ax_m, ax_a):
        ax.legend(fontsize=7)
    return fig


def format_sensitivity(result: dict[str, Any]) -> str:
    """The sensitivity table (∂O/∂x)(x/O) beside the paper's SI table."""
    at = ", ".join(f"{SYMBOLS.get(k, k)} = {v:g}" for k, v in result["at"].items() if k in SYMBOLS)
    lines = [
        f"Sensitivity (dO/dx)(x/O) at {at}; central differences, step ±{result['step']:.0%}, "
        f"{result['seeds']} seeds; model reading: "
        + ", ".join(f"{k}={v}" for k, v in result["model_reading"].items()),
        f"{'':<10}{'D':>18}{'paper D':>10}{'phi':>18}{'paper phi':>11}",
    ]
    for x in result["parameters"]:
        row = f"{SYMBOLS.get(x, x):<10}"
        for o in ("D", "phi"):
            s = result["sensitivity"].get(o, {}).get(x)
            row += f"{_pm(s, 3):>18}" if s else f"{'-':>18}"
            row += f"{_num(PAPER_SENSITIVITY[o].get(x)):>{10 if o == 'D' else 11}}"
        lines.append(row)
    c = result["center"]
    lines.append(f"at the point: D = {_pm(c.get('D'))} R^2/tau, phi = {_pm(c.get('phi'))}")
    return "\n".join(lines)
