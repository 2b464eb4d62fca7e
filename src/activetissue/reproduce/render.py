"""The report as Markdown (``report.md``) and self-contained HTML (``report.html``).

Both are generated from ``summary.json``'s content: the header (preset, units, sizes), the
table of :func:`table_lines`, the figures with their captions, the stages' status and the
criteria of the measurements.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def table_lines(rows: list[dict[str, Any]]) -> list[str]:
    """The report's table as Markdown lines."""
    lines = [
        "| claim | paper (simulation) | experiment | activetissue | agrees? |",
        "|---|---|---|---|---|",
    ]
    for row in rows:
        cells = (row["claim"], row["paper"], row["experiment"], row["activetissue"], row["agrees"])
        lines.append("| " + " | ".join(_md_cell(c) for c in cells) + " |")
    return lines


def _header_lines(summary: dict[str, Any]) -> list[str]:
    params = summary["parameters"]
    units = summary["units"]
    sizes = summary["sizes"]
    tracks, phase, sensitivity = sizes["tracks"], sizes["phase"], sizes["sensitivity"]
    compression, fusion = sizes["compression"], sizes["fusion"]
    lines = [
        "# Reproduction report",
        "",
        f"Preset `{summary['preset']}` under the `{summary['reading']}` reading: Γ "
        f"{params['adhesion']:g}, "
        f"σ {params['active_force']:g}, p_t {params['persistence_time']:g}; units R = "
        f"{units['length_um']:g} µm, "
        f"τ = {units['time_s']:g} s, K·R = {units['force_dyn']:.3g} dyn "
        f"({units['surface_tension_dyn_per_cm']:.3g} dyn/cm per K).",
        "",
    ]
    if summary["mode"] == "quick":
        lines.append(
            "**Quick mode: reduced sizes, not the paper's.** "
            f"Tracks {tracks['cells']} cells × {tracks['duration']:g} τ "
            f"({tracks['seeds']} seeds); "
            f"phase slices {phase['cells']} cells × {phase['duration']:g} τ; "
            "sensitivities "
            f"{sensitivity['cells']} cells × {sensitivity['duration']:g} τ "
            f"({sensitivity['seeds']} seeds); "
            f"compression {compression['cells']} cells held "
            f"{compression['hold_time']:g} τ "
            f"({compression['seeds']} seeds); fusion 2 × {fusion['cells']} cells for "
            f"{fusion['duration']:g} τ. The paper: 1,000 cells, 500 τ; compression "
            "1,000 cells; "
            "fusion 2 × 1,000 cells over ~10⁵ τ. Run with `--full` for the paper's sizes."
        )
    else:
        lines.append(
            "Full mode: the paper's sizes (1,000 cells, 500 τ; 2 × 1,000 cells for fusion)."
        )
    existing = []
    compressed = summary["stages"].get("compression", {})
    if compressed.get("status") == "ok" and compressed.get("options", {}).get("runs"):
        runs = compressed["result"]["runs"]
        described = ", ".join(
            f"{r.get('cells')} cells, seed {r.get('seed')}, {r.get('hold_time'):g} τ hold"
            for r in runs
        )
        existing.append(f"compression from {len(runs)} existing runs ({described})")
    fused = summary["stages"].get("fusion", {})
    if fused.get("status") == "ok" and fused.get("options", {}).get("run"):
        result = fused["result"]
        state = "finished" if result.get("finished") else "still running"
        existing.append(
            f"fusion from an existing run of {result['cells'][0]} + {result['cells'][1]} cells, "
            f"{result['time']:g} τ so far ({state})"
        )
    if existing:
        lines += ["", "Analysed: " + "; ".join(existing) + "."]
    lines += [
        "",
        "“Agrees” means within two combined standard errors (or inside the range the paper "
        "states); otherwise the ratio activetissue / reference is given. Errors over seeds are "
        "standard deviations of single runs.",
        "",
    ]
    return lines


def _notes_lines(summary: dict[str, Any]) -> list[str]:
    lines = ["## Stages", "", "| stage | status | wall time | note |", "|---|---|---|---|"]
    for name, record in summary["stages"].items():
        wall_time = record.get("wall_time_s")
        note = record.get("reason", "")
        lines.append(
            f"| {name} | {record.get('status')} | "
            f"{'' if wall_time is None else f'{wall_time:.0f} s'} | {_md_cell(note)} |"
        )
    lines += [
        "",
        "## Criteria",
        "",
        "* Relaxation: F(t) = F_eq + A exp(−t/τ_r) after the stop (the paper's); two "
        "exponentials preferred when ΔAIC > 10 with AIC = n_eff ln(RSS/n) + 2k and n_eff = n/τ_int "
        "(correlated force noise); F_eq and γ from the preferred model.",
        "* Plateau: the preferred fit's remaining decay at the end of the record below 5 % of "
        "F_eq, and the linear drift over the last quarter of the hold within 2 standard errors "
        "of zero (standard error inflated by √τ_int).",
        "* R1, R2 from a circle fitted to the azimuthally averaged profile of the centres "
        "between the contact layers; not fitted when R2 > 3 R1 (no curvature at the equator), "
        "fewer than 4 bins, or R2's block error > R2/2. R3 from the cells touching the upper "
        "plate (√(2⟨ρ²⟩)). The R3 alternative takes R1 = R2 = the largest profile radius.",
        "* Young's modulus: Hertz, F = (4/3) E/(1 − ν²) √R (d/2)^(3/2), ν = 0.5, on the loading "
        "to 10 % strain; the plate moves at 1 R/τ through an overdamped tissue, so the loading "
        "force is partly viscous. The force unit is Y R² with the experiment's Y = 44 Pa, so "
        "E in Pa is E(K/R) × 44 Pa.",
        "* Fusion: AR(t) = AR_∞ + A exp(−t/τ_f) from t = 0; fusion when the hull AR falls by "
        "> 5 % and the centres approach (first against last tenth), inter-diffusion when it does "
        "not but > 2 % more cells cross the mid-plane. Young's relation: τ_exp = τ_f · τ · "
        "(R_exp/R_sim) / (γ_exp/γ_sim), R_exp = 160 µm (the paper's ratio 2 at its 1,000-cell "
        "droplets), γ_sim measured by the compression stage.",
        "",
    ]
    readings = summary["stages"].get("readings", {})
    if readings.get("status") == "ok":
        table = readings["result"]["table"]
        lines += ["## The paper's best fit under every reading", "", table, ""]
    return lines


def render_markdown(summary: dict[str, Any]) -> str:
    """report.md: header, the table, figures (files in figures/), stages and criteria."""
    from activetissue.plots.reproduction import FIGURE_CAPTIONS

    lines = _header_lines(summary) + table_lines(summary["rows"]) + [""]
    figures = summary.get("figures", {})
    if figures:
        lines += ["## Figures", ""]
        for name, relative in figures.items():
            lines += [f"![{name}]({relative})", "", FIGURE_CAPTIONS.get(name, name), ""]
    return "\n".join(lines + _notes_lines(summary)) + "\n"


def _inline(text: str) -> str:
    """Markdown inline → HTML: escape, then **bold** and `code`."""
    import re

    escaped = html.escape(text)
    escaped = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", escaped)
    return re.sub(r"`(.+?)`", r"<code>\1</code>", escaped)


def render_html(summary: dict[str, Any], out: Path) -> str:
    """report.html: the same report, self-contained (figures as base64 PNG)."""
    body: list[str] = []
    in_table = False
    for line in render_markdown(summary).splitlines():
        if line.startswith("|"):
            cells = [c.strip().replace("\\|", "|") for c in line.strip("|").split(" | ")]
            if set(line.replace("|", "").strip()) <= {"-"}:
                continue
            if not in_table:
                body.append("<table>")
                body.append("<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in cells) + "</tr>")
                in_table = True
            else:
                body.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in cells) + "</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        if line.startswith("!["):
            relative = line[line.index("(") + 1 : line.rindex(")")]
            data = base64.b64encode((out / relative).read_bytes()).decode("ascii")
            body.append(f'<img src="data:image/png;base64,{data}" alt="{html.escape(relative)}">')
        elif line.startswith("## "):
            body.append(f"<h2>{_inline(line[3:])}</h2>")
        elif line.startswith("# "):
            body.append(f"<h1>{_inline(line[2:])}</h1>")
        elif line.startswith("* "):
            body.append(f"<p>• {_inline(line[2:])}</p>")
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
    if in_table:
        body.append("</table>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;font-size:0.9em}td,th{border:1px solid #bbb;"
        "padding:3px 6px;vertical-align:top}th{background:#eee}img{max-width:100%}"
    )
    return (
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>activetissue reproduction"
        f"</title><style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )
