"""Markdown tables of the evidence sweeps (seed means), for docs/reproduction.md.

    python tools/evidence_tables.py out/evidence/per_cell_sigma_pt [more stores ...]

One row per point: the swept parameters, then D (R²/τ), α, t_c (τ), τ*, φ, contacts per
cell, mean overlap (R), clusters and cells that left (no contact for 10 τ or more), each the
mean over seeds; D and t_c are marked † where a seed's value was not resolved (an MSD
plateau, or α₂ still rising at the end of the run).
"""

from __future__ import annotations

import sys

import numpy as np

from activetissue.sweep.store import read_store

COLUMNS = [
    ("D", "D", "{:.2g}"),
    ("alpha", "α", "{:.2f}"),
    ("t_c", "t_c", "{:.0f}"),
    ("tau_star", "τ*", "{:.3f}"),
    ("phi", "φ", "{:.2f}"),
    ("contacts_per_cell", "contacts", "{:.1f}"),
    ("mean_overlap", "overlap", "{:.2f}"),
    ("clusters", "clusters", "{:.0f}"),
    ("detached", "left", "{:.0f}"),
]


def table(store: str) -> str:
    df = read_store(store)
    df = df[df.status == "ok"]
    axes = [c for c in df.columns if c.startswith("model.") and df[c].nunique() > 1]
    head = [a.split(".", 1)[1] for a in axes] + [c[1] for c in COLUMNS] + ["seeds"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for key, g in df.groupby(axes):
        key = key if isinstance(key, tuple) else (key,)
        cells = [v if isinstance(v, str) else f"{v:g}" for v in key]
        for col, _, fmt in COLUMNS:
            v = float(np.nanmean(g[col])) if col in g and g[col].notna().any() else float("nan")
            text = fmt.format(v) if np.isfinite(v) else "—"
            if col == "D" and "D_resolved" in g and not g["D_resolved"].all():
                text += "†"
            if col == "t_c" and "t_c_resolved" in g and not g["t_c_resolved"].all():
                text += "†"
            cells.append(text)
        cells.append(str(len(g)))
        lines.append("| " + " | ".join(cells) + " |")
    wall = df["wall_time"].sum()
    lines.append("")
    lines.append(f"{len(df)} runs, {wall / 60:.0f} CPU-minutes in all.")
    return "\n".join(lines)


if __name__ == "__main__":
    for path in sys.argv[1:]:
        print(f"### {path.rstrip('/').rsplit('/', 1)[-1]}\n")
        print(table(path))
        print()
