"""The tables of docs/reproduction.md, generated from the committed evidence files.

The evidence lives in ``docs/data/evidence/`` (``runs.csv`` and ``curves.csv`` from
``tools/readings_evidence.py``, ``synthetic.csv`` from ``tools/estimator_evidence.py``,
``calibration.json``, ``tensiometer.csv``, ``tension.csv`` and ``fusion.csv`` from the
assays at the preset). Each table sits between ``<!-- BEGIN name -->`` and
``<!-- END name -->`` markers on the page; ``--update`` rewrites them, ``--check`` fails
when the page differs from what the files give (the documentation tests run it).

    python tools/readings_report.py --update docs/reproduction.md
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue.model.parameters import CHI3_MEAN, xi_scale

ROOT = Path(__file__).resolve().parent.parent
EVIDENCE = ROOT / "docs" / "data" / "evidence"
PAPER = {
    "D": 2.1e-4,
    "tau_star_range": (0.03, 0.08),
    "phi_tolerance": 0.10,
    "jamming_D": 1e-4,
    "sensitivity": {
        "D": {"adhesion": 0.95, "active_force": 6.6, "persistence_time": 2.07},
        "phi": {"adhesion": 0.04, "active_force": 0.36, "persistence_time": -0.17},
    },
}
"""The paper's numbers the tables compare with (as in paper-values.toml)."""
SCALE = {r: xi_scale(r) for r in ("unit_variance", "chi", "unit_mean")}
"""ξ = scale · χ₃ under each normalisation."""
READINGS = ("unit_variance", "chi", "unit_mean")
SYMBOL = {"active_force": "σ", "persistence_time": "p_t", "adhesion": "Γ"}
POINT = {"active_force": 0.88, "persistence_time": 0.07, "adhesion": 0.04}
"""The paper's Table 1 point."""


# -- numbers as text ----------------------------------------------------------------------
def fmt(x: float | None, err: float | None = None, digits: int = 2) -> str:
    """A number (and its error, to the error's first significant digits) for a table; "—"
    when missing. Small and large numbers share one exponent: (4.18 ± 0.03)e-3."""
    if x is None or not np.isfinite(x):
        return "—"
    if err is None or not np.isfinite(err) or err <= 0:
        return f"{x:.{digits}g}"
    k = math.floor(math.log10(abs(x))) if x != 0 else 0
    scale = 10.0**k if not 1e-3 <= abs(x) < 1e4 else 1.0
    m, me = x / scale, err / scale
    lead = math.floor(math.log10(me))
    sig = 2 if f"{me:e}"[0] == "1" else 1
    dec = max(0, min(-lead + sig - 1, 6))
    text = f"{m:.{dec}f} ± {me:.{dec}f}"
    return text if scale == 1.0 else f"({text})e{k}"


def stats(values: pd.Series) -> tuple[float, float, int]:
    """Mean, standard error over seeds (NaN for one) and count of the finite values."""
    v = pd.to_numeric(values, errors="coerce").dropna().to_numpy(dtype=float)
    if len(v) == 0:
        return math.nan, math.nan, 0
    se = float(np.std(v, ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.nan
    return float(np.mean(v)), se, len(v)


def verdict(ok: bool | None, text: str = "") -> str:
    word = {True: "agrees", False: "does not agree", None: "not decided"}[ok]
    return f"**{word}**" + (f" ({text})" if text else "")


def against(value: float, error: float, ref: float, k: float = 2.0) -> str:
    """Within ``k`` errors of ``ref`` (the paper states none), else the ratio."""
    if not np.isfinite(value):
        return verdict(None)
    e = error if np.isfinite(error) else 0.0
    if abs(value - ref) <= k * e:
        return verdict(True)
    return verdict(False, f"{value / ref:.2g}×")


def in_range(value: float, error: float, lo: float, hi: float) -> str:
    if not np.isfinite(value):
        return verdict(None)
    e = 2 * error if np.isfinite(error) else 0.0
    return verdict(value + e >= lo and value - e <= hi)


# -- the evidence -------------------------------------------------------------------------
def runs() -> pd.DataFrame:
    df = pd.read_csv(EVIDENCE / "runs.csv")
    df["D_reason"] = df["D_reason"].fillna("")
    return df


def select(df: pd.DataFrame, sweep: str | None = None, **model: Any) -> pd.DataFrame:
    """The runs of ``sweep`` (any, if None) at the given model values."""
    m = pd.Series(True, index=df.index)
    if sweep is not None:
        m &= df["sweep"] == sweep
    for key, value in model.items():
        if isinstance(value, str):
            m &= df[key] == value
        else:
            m &= np.isclose(df[key].astype(float), float(value), rtol=1e-9, atol=1e-12)
    return df[m]


def point_stats(rows: pd.DataFrame) -> dict[str, Any]:
    """Seed statistics of one point: D (resolved runs), bounds, α, t_c, τ*, φ, paper's D."""
    out: dict[str, Any] = {"n": len(rows)}
    for key in ("D", "alpha", "t_c", "tau_star", "phi", "D_paper", "D_paper_500"):
        out[key] = stats(rows[key]) if key in rows else (math.nan, math.nan, 0)
    unresolved = rows[rows["D"].isna()]
    out["unresolved"] = len(unresolved)
    out["bound"] = float(unresolved["D_upper_bound"].max()) if len(unresolved) else math.nan
    out["reason"] = unresolved["D_reason"].iloc[0] if len(unresolved) else ""
    out["duration"] = float(rows["duration"].max()) if len(rows) else math.nan
    return out


def d_text(p: dict[str, Any]) -> str:
    """D over seeds, or "not resolved" with the largest bound."""
    d, e, n = p["D"]
    if p["unresolved"]:
        text = f"not resolved in {p['unresolved']} of {p['n']} runs (D < {fmt(p['bound'])})"
        return text if n == 0 else f"{fmt(d, e)} ({n} runs); {text}"
    return fmt(d, e)


def arrested(p: dict[str, Any]) -> bool | None:
    """The paper's criterion D < 1e-4 R²/τ, from D or, where D is not resolved, its bound."""
    d, e, _ = p["D"]
    if p["unresolved"] == p["n"] and p["n"]:
        return True if p["bound"] < PAPER["jamming_D"] else None
    if p["unresolved"]:
        return None
    e = e if np.isfinite(e) else 0.0
    if d + 2 * e < PAPER["jamming_D"]:
        return True
    return None if d - 2 * e < PAPER["jamming_D"] else False


# -- tables -------------------------------------------------------------------------------
def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def block_synthetic() -> str:
    df = pd.read_csv(EVIDENCE / "synthetic.csv")
    rows = []
    for (case, length), g in df.groupby(["case", "length"], sort=False):
        dm, de, _ = stats(g["diffusive"])
        pm, pe, _ = stats(g["paper"])
        rows.append(
            [
                case,
                f"{length:,}",
                f"{g['t_c'].mean():.0f}",
                f"{fmt(dm, de, 3)} (lags {g['diffusive_lags'].iloc[0]})",
                f"{fmt(pm, pe, 3)} (lags {g['paper_lags'].iloc[0]})",
                f"{np.std(g['diffusive'], ddof=1):.2g} / {np.std(g['paper'], ddof=1):.2g}",
            ]
        )
    n = df.groupby(["case", "length"]).size().iloc[0]
    return (
        table(
            [
                "caged hopping",
                "run (frames)",
                "t_c (frames)",
                "diffusive window: D / D_true",
                "paper's window: D / D_true",
                "scatter between sets (diffusive / paper's)",
            ],
            rows,
        )
        + f"\n\n{n} independent sets of 300 tracks per row; ± is the standard error over sets."
    )


def block_run_length() -> str:
    df = runs()
    rows = []
    points = (
        df.groupby(["sweep", "xi_normalization", "active_force", "persistence_time", "adhesion"])
        .size()
        .reset_index()
    )
    for _, pt in points.iterrows():
        g = select(
            df,
            pt["sweep"],
            xi_normalization=pt["xi_normalization"],
            active_force=pt["active_force"],
            persistence_time=pt["persistence_time"],
            adhesion=pt["adhesion"],
        )
        if g["duration"].max() < 5000 or pt["sweep"] != "paper_point":
            continue
        cells = [f"`{pt['xi_normalization']}` σ {pt['active_force']:g}, p_t "
                 f"{pt['persistence_time']:g}, Γ {pt['adhesion']:g}"]  # fmt: skip
        for col in ("D_paper_500", "D_paper_1500", "D_paper_3000", "D_paper"):
            cells.append(fmt(*stats(g[col])[:2]))
        for col in ("D_1500", "D_3000", "D"):
            m, e, n = stats(g[col])
            cells.append(
                fmt(m, e)
                if n == len(g)
                else ("not resolved" if n == 0 else fmt(m, e) + f" ({n} of {len(g)})")
            )
        rows.append(cells)
    return table(
        [
            "point",
            "paper's window, 500 τ",
            "1,500 τ",
            "3,000 τ",
            "6,000 τ",
            "diffusive window, 1,500 τ",
            "3,000 τ",
            "6,000 τ",
        ],
        rows,
    ) + (
        "\n\nD in R²/τ, mean ± standard error over 3 runs (3 droplets, 3 seeds); each run's "
        'first 500, 1,500 and 3,000 τ are read as runs of that length. "Not resolved": the '
        "diffusive window is empty (the run is too short for the cells to move a radius "
        "beyond 3 t_c within a third of it)."
    )


def block_scale() -> str:
    rows = []
    for r in READINGS:
        rows.append(
            [
                f"`{r}`",
                f"{SCALE[r]:.4g}",
                f"{0.88 * SCALE[r] * CHI3_MEAN:.3g}",
                f"{0.88 * SCALE[r]:.4g}",
            ]
        )
    return table(
        [
            "ξ normalisation",
            "ξ / χ₃",
            "mean active force σ⟨ξ⟩ at σ 0.88 (K·R)",
            "the same force as `chi` σ",
        ],
        rows,
    )


def _scorecard_point(df: pd.DataFrame, reading: str, sweep: str, model: dict) -> dict:
    return point_stats(select(df, sweep, xi_normalization=reading, **model))


def block_paper_point() -> str:
    df = runs()
    base = {r: _scorecard_point(df, r, "paper_point", POINT) for r in READINGS}
    lo, hi = PAPER["tau_star_range"]
    tol = PAPER["phi_tolerance"]
    header = ["claim of the paper (its Table 1 point)", *[f"`{r}`" for r in READINGS]]
    rows: list[list[str]] = []

    def add(claim: str, cell: Callable[[str, dict], str]) -> None:
        rows.append([claim, *[cell(r, base[r]) for r in READINGS]])

    def d_cell(r: str, p: dict) -> str:
        d, e, n = p["D"]
        if n == 0:
            return f"{d_text(p)}: {verdict(False, 'arrested')}" if arrested(p) else d_text(p)
        return f"{fmt(d, e)}: {against(d, e, PAPER['D'])}"

    add("D = 2.1e-4 R²/τ (diffusive window, 6,000 τ)", d_cell)

    def d500(r: str, p: dict) -> str:
        d, e, _ = p["D_paper_500"]
        return f"{fmt(d, e)}: {against(d, e, PAPER['D'])}"

    add("D = 2.1e-4 R²/τ by the paper's recipe on 500 τ, as the paper ran", d500)

    def alpha_cell(r: str, p: dict) -> str:
        a, e, n = p["alpha"]
        if n == 0:
            return verdict(None, "D not resolved")
        return f"{fmt(a, e)}: {verdict(abs(a - 1) <= 0.1 + 2 * (e if np.isfinite(e) else 0))}"

    add("α ≈ 1 beyond t_c (within 0.1)", alpha_cell)

    def tc_cell(r: str, p: dict) -> str:
        t, e, _ = p["t_c"]
        implied = 0.07 / PAPER["D"]
        return f"{fmt(t, e)} τ (the paper's τ* and D imply {implied:.0f} τ)"

    add("t_c (τ)", tc_cell)

    def ts_cell(r: str, p: dict) -> str:
        t, e, n = p["tau_star"]
        if n == 0:
            return verdict(None, "D not resolved")
        return f"{fmt(t, e)}: {in_range(t, e, lo, hi)}"

    add(f"τ* inside {lo:g}–{hi:g}", ts_cell)

    def phi_cell(r: str, p: dict) -> str:
        f, e, _ = p["phi"]
        return f"{fmt(f, e, 3)}: {in_range(f, e, 1 - tol, 1 + tol)}"

    add(f"φ within {tol:.0%} of 1", phi_cell)
    for x, label in (("active_force", "σ"), ("persistence_time", "p_t")):

        def lower(r: str, p: dict, x: str = x) -> str:
            target = POINT[x] * 0.8
            sweep = "paper_point_pt" if x == "persistence_time" else "paper_point"
            q = _scorecard_point(df, r, sweep, {**POINT, x: round(target, 6)})
            if q["n"] == 0:
                if p["n"] and arrested(p):
                    return f"the point is already arrested: {verdict(None)}"
                return "not run"
            a = arrested(q)
            text = d_text(q)
            return f"D {text}: " + (verdict(a) if a is not None else verdict(None))

        add(f"{label} − 20 % arrests the tissue (D < 1e-4)", lower)
    return table(header, rows) + (
        "\n\nMean ± standard error over 3 runs of 1,000 cells (3 droplets, 3 seeds), 6,000 τ "
        'after a 20 τ transient; "agrees": within two standard errors of the paper\'s value '
        "(which has none), or inside its range."
    )


def sensitivities(df: pd.DataFrame, reading: str, center: dict, sweeps: tuple[str, ...]):
    """S(O, x) = Δ ln O / Δ ln x between the points either side of ``center``, with errors."""
    out = {}
    for x in ("adhesion", "active_force", "persistence_time"):
        sub = df[df["sweep"].isin(sweeps) & (df["xi_normalization"] == reading)]
        others = [k for k in center if k != x]
        for k in others:
            sub = sub[np.isclose(sub[k], center[k])]
        xs = sorted(v for v in sub[x].unique() if not np.isclose(v, center[x]))
        lo = [v for v in xs if v < center[x]]
        hi = [v for v in xs if v > center[x]]
        if not lo or not hi:
            continue
        a, b = max(lo), min(hi)
        for o in ("D", "phi"):
            pa, pb = sub[np.isclose(sub[x], a)][o], sub[np.isclose(sub[x], b)][o]
            ma, ea, na = stats(pa)
            mb, eb, nb = stats(pb)
            if na < len(pa) or nb < len(pb) or not (ma > 0 and mb > 0):
                out[(o, x)] = (math.nan, math.nan, a, b, "not resolved at a step")
                continue
            dl = math.log(b / a)
            s = math.log(mb / ma) / dl
            err = math.hypot(ea / ma, eb / mb) / dl
            out[(o, x)] = (s, err, a, b, "")
    return out


def block_sensitivity() -> str:
    df = runs()
    rows = []
    for r in READINGS:
        sweeps = ("paper_point", "paper_point_fluid")
        sens = sensitivities(df, r, POINT, sweeps)
        for o in ("D", "phi"):
            for x in ("adhesion", "active_force", "persistence_time"):
                ref = PAPER["sensitivity"][o][x]
                if (o, x) not in sens:
                    rows.append(
                        [
                            f"`{r}`",
                            f"S({o if o == 'D' else 'φ'}, {SYMBOL[x]})",
                            "not run",
                            f"{ref:g}",
                            "—",
                        ]
                    )
                    continue
                s, e, a, b, why = sens[(o, x)]
                text = fmt(s, e) + f" ({SYMBOL[x]} {a:g} → {b:g})"
                ag = verdict(None, why) if why else against(s, e, ref)
                rows.append(
                    [
                        f"`{r}`",
                        f"S({o if o == 'D' else 'φ'}, {SYMBOL[x]})",
                        text if not why else why,
                        f"{ref:g}",
                        ag,
                    ]
                )
    return table(
        ["reading", "sensitivity at the paper's point", "activetissue", "paper", "verdict"], rows
    )


def block_grid() -> str:
    """The calibration grid (σ × p_t under `chi`, Γ 0.04): seed statistics per point."""
    df = runs()
    grid = df[df["sweep"] == "grid"]
    rows = []
    for (sigma, pt), g in grid.groupby(["active_force", "persistence_time"]):
        p = point_stats(g)
        t, te, _ = p["t_c"]
        ts, tse, tn = p["tau_star"]
        f, fe, _ = p["phi"]
        a, ae, an = p["alpha"]
        rows.append(
            [
                f"{sigma:g}",
                f"{pt:g}",
                d_text(p),
                fmt(a, ae) if an else "—",
                f"{t:.0f}" + (f" ± {te:.0f}" if np.isfinite(te) else ""),
                fmt(ts, tse) if tn else "—",
                fmt(f, fe, 3),
                str(p["n"]),
            ]
        )
    header = ["σ", "p_t", "D (R²/τ)", "α", "t_c (τ)", "τ*", "φ", "runs"]
    return table(header, rows) + (
        "\n\nMean ± standard error over the runs (1,000 cells, 6,000 τ after a 20 τ "
        "transient, `chi` ξ, Γ 0.04); one run: no error. Not resolved: the cells do not move "
        "one radius within a third of the run, and D is below the bound given."
    )


CALIBRATIONS = (
    ("ectoderm", "ectoderm, τ held at the paper's 4 s (the `ectoderm` preset)"),
    ("ectoderm-free", "ectoderm, τ fitted from D (τ* and φ alone)"),
    ("mesendoderm", "mesendoderm, the ectoderm's τ held, as the paper does"),
    ("ectoderm-shipped", "ectoderm on the shipped grid, τ held at 4 s, grid stage only"),
)
"""The calibrations of docs/data/evidence/calibration-<name>.json, in the table's order."""


def _q(d: dict[str, Any] | None, digits: int = 2) -> str:
    if not d or d.get("value") is None:
        return "—"
    return fmt(d["value"], d.get("error"), digits)


def block_calibration() -> str:
    """Each calibration's fit, its verification runs and its τ, beside the paper's Table 1."""
    import json

    rows = []
    for name, label in CALIBRATIONS:
        path = EVIDENCE / f"calibration-{name}.json"
        if not path.is_file():
            rows.append([label, *["not run"] * 8])
            continue
        c = json.loads(path.read_text(encoding="utf-8"))
        # without verification runs (the grid stage alone): the grid's interpolation there
        prm, ver, tau = c["parameters"], c["verification"] or c["predicted"], c["time_unit_s"]
        t = c["targets"]
        rows.append(
            [
                label,
                _q(prm["active_force"]),
                _q(prm["persistence_time"]),
                f"{fmt(tau['value'])} held ({fmt(tau['fitted'])} from D)"
                if tau.get("fitted") is not None
                else _q(tau),
                f"{_q(ver.get('D'))} ({fmt(t['D'], t['D_error'])} µm²/min)",
                f"{_q(ver.get('tau_star'))} ({fmt(t['tau_star'], t['tau_star_error'])})",
                f"{_q(ver.get('phi'), 3)} ({fmt(t['phi'], t['phi_error'])})",
                _q(ver.get("alpha")),
                "all within 2 errors"
                if not c.get("mismatch")
                else "missed: " + ", ".join(map(str, c["mismatch"])),
            ]
        )
    header = [
        "calibration",
        "σ",
        "p_t",
        "τ (s)",
        "D (R²/τ) at the fit (the tissue's)",
        "τ* (the tissue's)",
        "φ (the tissue's)",
        "α",
        "targets",
    ]
    return table(header, rows) + (
        "\n\nThe paper's Table 1 (ectoderm): σ 0.88, p_t 0.07, τ 4 s, D 2.1e-4 R²/τ. Fits on "
        "the grid above; D, τ*, φ and α at the fit are means ± standard errors of 3 "
        "verification runs there (3 droplets and seeds, the grid's run size), or, for the grid "
        "stage alone, the grid's interpolation at the fit."
    )


PREDICTIONS = (("full", "the paper's sizes (`--full`)"), ("quick", "quick (the default)"))
"""The predictions of docs/data/evidence/prediction-<size>.json (`activetissue predict`)."""


def block_predictions() -> str:
    """`activetissue predict ectoderm` at each size: every prediction beside the experiment."""
    import json

    out = []
    for size, label in PREDICTIONS:
        path = EVIDENCE / f"prediction-{size}.json"
        if not path.is_file():
            out.append(f"**{label}**: not run.")
            continue
        pr = json.loads(path.read_text(encoding="utf-8"))
        rows = []
        for q in pr["predictions"].values():
            nat, phys, exp = q.get("natural") or {}, q.get("physical") or {}, q.get("experiment")
            if nat.get("value") is None:
                why = nat.get("note") or q.get("verdict") or "not measured"
                rows.append([q["label"], "—", "—", _exp(exp), why])
                continue
            rows.append(
                [
                    q["label"],
                    f"{fmt(nat['value'], nat.get('error'))} {nat.get('unit', '')}"
                    + (f" ({nat['note']})" if nat.get("note") else ""),
                    f"{fmt(phys.get('value'), phys.get('error'))} {phys.get('unit', '')}"
                    if phys.get("value") is not None
                    else "—",
                    _exp(exp),
                    q.get("verdict") or "—",
                ]
            )
        sizes = pr.get("sizes", {})
        wall = pr.get("wall_time_s", {})
        total = wall.get("total") if isinstance(wall, dict) else wall
        out.append(
            f"**{label}** ({_sizes(sizes)}; {fmt(total)} s of wall time):\n\n"
            + table(
                ["prediction", "natural units", "physical units", "experiment", "verdict"], rows
            )
        )
    return "\n\n".join(out)


def _exp(exp: dict[str, Any] | None) -> str:
    if not exp:
        return "—"
    return f"{fmt(exp['value'], exp.get('error'))} {exp.get('unit', '')}"


def _sizes(sizes: dict[str, Any]) -> str:
    keys = ("tension_cells", "compression_cells", "seeds", "hold_time", "fusion_cells",
            "fusion_seeds", "fusion_duration")  # fmt: skip
    return ", ".join(f"{k} {sizes[k]:g}" for k in keys if isinstance(sizes.get(k), int | float))


def block_fusion_full() -> str:
    """The paper-size fusion's aspect ratio (``fusion-full-<seed>.csv``, every 100 τ): marks,
    and the times at which the excess AR − 1 falls to 1/2 and 1/e of its start
    (:func:`activetissue.analysis.fusion.excess_fall_times`)."""
    import json

    from activetissue.analysis.fusion import excess_fall_times, fit_fusion_decay

    rows = []
    for path in sorted(EVIDENCE.glob("fusion-full-*.csv")):
        d = pd.read_csv(path)
        t = d["time"].to_numpy()
        ar = d["aspect_ratio"].rolling(10, center=True, min_periods=1).mean().to_numpy()
        marks = ", ".join(
            f"{int(m / 1000)}k: {ar[min(np.searchsorted(t, m), len(t) - 1)]:.2f}"
            for m in (*range(0, int(t[-1]), 10000 if t[-1] <= 50000 else 20000), t[-1])
        )
        falls = excess_fall_times(t, d["aspect_ratio"].to_numpy())

        def when(key: str, falls=falls) -> str:
            return f"{falls[key]:,.0f} τ" if falls[key] is not None else "not reached"

        fit = fit_fusion_decay(t, d["aspect_ratio"].to_numpy(), decay_start="onset", bootstrap=50)
        run = path.with_suffix(".json")  # the run's own summary: its fit, in minutes
        minutes = "—"
        if run.is_file():
            r = json.loads(run.read_text(encoding="utf-8"))
            model, rescaled = r["decay_time"].get("physical") or {}, r["rescaled_decay_time"]
            if model.get("value") is not None:
                young = fmt(rescaled["value"], rescaled["error"])
                minutes = (
                    f"{fmt(model['value'], model['error'])} ({young} by Young, "
                    f"γ_exp/γ_sim = {rescaled['tension_ratio']:.0f})"
                )
        rows.append(
            [
                path.stem.removeprefix("fusion-full-"),
                f"{t[-1]:,.0f} τ",
                marks,
                when("onset"),
                when("half"),
                when("one_over_e"),
                f"{fmt(fit.tau, fit.tau_error)} τ (AR_∞ {fit.plateau:.2f}): "
                + ("τ_f" if fit.converged else f"no τ_f, {_fusion_reason(fit.message)}"),
                minutes,
            ]
        )
    header = [
        "pair",
        "run",
        "hull aspect ratio (smoothed over 1,000 τ)",
        "excess at 90 %",
        "at 1/2",
        "at 1/e",
        "exponential fitted from the onset",
        "the run's τ_f in min (the experiment's 207 ± 23)",
    ]
    return table(header, rows) + (
        "\n\nThe paper's τ_f: 33,500 τ. 2 × 1,000-cell balls at the `ectoderm` preset "
        "(`activetissue predict ectoderm --full`, 50,000 τ, then continued from its checkpoint "
        'with `decay_start="onset"` to its plateau or 100,000 τ), measured every 10 τ; the '
        "times are read "
        "from the record smoothed over 1,000 τ, not fitted. The onset column fits "
        'AR_∞ + A exp(−(t − t₀)/τ_f) from the onset t₀ (`decay_start="onset"`, 50 '
        "bootstrap refits) and gives its verdict; the last is the run's own fit (every 10 τ), "
        "in the model's minutes (τ = 5.8 s) and rescaled to the experiment's aggregates."
    )


def _fusion_reason(message: str) -> str:
    """A fusion verdict's reason, in a few words."""
    if "shorter than" in message:
        return "the record is shorter than 3 τ_f"
    if "below 1" in message:
        return "its plateau is below 1"
    if "not reached" in message:
        return "the plateau is not reached"
    return message.split(";")[0]


BLOCKS: dict[str, Callable[[], str]] = {
    "estimator_synthetic": block_synthetic,
    "run_length": block_run_length,
    "readings_scale": block_scale,
    "paper_point": block_paper_point,
    "readings_sensitivity": block_sensitivity,
    "grid": block_grid,
    "calibration": block_calibration,
    "predictions": block_predictions,
    "fusion_full": block_fusion_full,
}


def render(page: str) -> str:
    """The page with every known block regenerated (unknown blocks are left alone)."""

    def sub(m: re.Match) -> str:
        name = m.group(1)
        if name not in BLOCKS:
            return m.group(0)
        return f"<!-- BEGIN {name} -->\n{BLOCKS[name]()}\n<!-- END {name} -->"

    return re.sub(r"<!-- BEGIN (\S+) -->\n.*?<!-- END \1 -->", sub, page, flags=re.S)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("page", type=Path)
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--update", action="store_true", help="rewrite the page's blocks")
    group.add_argument("--check", action="store_true", help="fail if the page is stale")
    group.add_argument("--print", dest="show", choices=sorted(BLOCKS), help="print one block")
    args = ap.parse_args(argv)
    if args.show:
        print(BLOCKS[args.show]())
        return 0
    text = args.page.read_text(encoding="utf-8")
    new = render(text)
    if args.update:
        if new != text:
            args.page.write_text(new, encoding="utf-8")
        return 0
    if new != text:
        print(f"{args.page}: generated tables differ from {EVIDENCE}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
