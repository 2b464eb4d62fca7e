"""Which reading of the model reproduces the paper? Runs at the best fit, side by side.

For each reading (``active_scope`` × ``xi_normalization``, optionally ``renewal``), the
same prepared droplet is run at the paper's ectoderm best fit (Γ = 0.04, σ = 0.88,
p_t = 0.07) and analysed like the paper: D and α from the window of lags whose MSD ranks
between the 80 % and 90 % largest, t_c at the peak of α₂, τ* = D t_c / R², φ, plus the
structure (contacts per cell, mean overlap). The table sits beside the paper's numbers
(D = 2.1e-4 R²/τ, τ* ≈ 0.07, φ ≈ 1, fluid: D > 1e-4).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.analysis.contacts import contact_network
from activetissue.assays.run.options import RunOptions
from activetissue.assays.run.run import run_simulation
from activetissue.errors import SimulationUnstable
from activetissue.io.jsonio import atomic_write, write_json
from activetissue.io.trajectory import read_frame
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.paper import paper_values

READINGS: tuple[tuple[str, str], ...] = (
    ("per_pair", "unit_variance"),
    ("per_pair", "chi"),
    ("per_pair", "unit_mean"),
    ("per_cell", "unit_variance"),
    ("per_cell", "chi"),
    ("per_cell", "unit_mean"),
)


def structure(tissue: Tissue) -> dict[str, float]:
    """Contacts per cell and mean overlap δ (R) of a configuration."""
    network = contact_network(tissue.positions, tissue.radii)
    return {"contacts_per_cell": network.contacts_per_cell, "mean_overlap": network.mean_overlap}


def run_readings(
    droplet: Tissue | Callable[[ModelParameters], Tissue],
    out_dir: str | os.PathLike[str],
    *,
    readings: Sequence[tuple[str, str]] = READINGS,
    parameters: ModelParameters | None = None,
    duration: float = 520.0,
    skip: float = 20.0,
    dt: float = 0.01,
    seed: int = 1,
    renewal: str = "deterministic",
    progress: Callable[[str, int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Run and analyse the droplet under each reading; write ``readings.json`` and ``.md``.

    Parameters
    ----------
    droplet : Tissue or callable(ModelParameters) -> Tissue
        The starting droplet, the same for every reading; or a function that prepares one
        for a reading's parameters (so each reading starts from a droplet it rounded).
    readings : sequence of (active_scope, xi_normalization)
    parameters : ModelParameters or None
        Base parameters (default: ectoderm best fit).
    duration, skip : float
        Run length and the transient discarded before analysis (τ).

    Returns
    -------
    list of dict
        One row per reading: the reading, D, α, t_c, τ*, φ, structure, and stability.
    """
    from activetissue.pipelines.analyze import analyze_path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    base = parameters or ModelParameters(adhesion=0.04, active_force=0.88, persistence_time=0.07)
    steps = round(duration / dt)
    rows = []
    for scope, xi in readings:
        name = f"{scope}-{xi}-{renewal}"
        params = replace(base, active_scope=scope, xi_normalization=xi, renewal=renewal)
        config = RunOptions(
            initial="(in memory)",
            steps=steps,
            dt=dt,
            output_every=100,
            checkpoint_every=0,
            seed=seed,
            model=params,
        )
        row: dict[str, Any] = {
            "reading": name,
            "active_scope": scope,
            "xi_normalization": xi,
            "renewal": renewal,
        }
        update = (
            None
            if progress is None
            else (
                lambda t, total, _status, reading=name, dt=config.dt: progress(
                    reading, round(t / dt), round(total / dt)
                )
            )
        )
        start = droplet(params) if callable(droplet) else droplet
        try:
            record = run_simulation(config, out / name, tissue=start, progress=update)
        except SimulationUnstable as exc:
            row.update(stable=False, unstable_step=exc.step, reason=exc.reason)
            rows.append(row)
            continue
        summary = analyze_path(out / name / "trajectory.gsd", out / name / "analysis", skip=skip)
        positions, radii, _ = read_frame(out / name / "trajectory.gsd")
        last = structure(Tissue(positions, radii))
        row.update(stable=True, wall_time_s=record["wall_time_s"], **last)
        for key in ("D", "alpha", "t_c", "tau_star", "phi"):
            measured = summary.get(key) or {}
            row[key] = measured.get("value")
            row[f"{key}_error"] = measured.get("error")
            if measured.get("reason"):  # "not resolved": why, instead of a number
                row[f"{key}_note"] = measured["reason"]
        row["fluid"] = bool(row["D"] is not None and row["D"] > 1e-4)
        rows.append(row)
    write_json(out / "readings.json", {"rows": rows, "paper": _paper_row()})
    _write_markdown(out / "readings.md", rows)
    return rows


def _paper_row() -> dict[str, Any]:
    values = paper_values()
    return {
        "D": values["simulation"]["best_fit"]["ectoderm"]["D"],
        "tau_star": values["experiment"]["ectoderm"]["tau_star"],
        "phi": values["experiment"]["ectoderm"]["packing_fraction"],
    }


def _fmt(value: Any, err: Any = None) -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "—"
    text = f"{value:.3g}"
    if err is not None and isinstance(err, float) and np.isfinite(err):
        text += f" ± {err:.2g}"
    return text


def format_table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of the readings beside the paper's values."""
    paper = _paper_row()
    lines = [
        "| reading | D (R²/τ) | α | t_c (τ) | τ* | φ | contacts/cell | mean overlap (R) |",
        "|---|---|---|---|---|---|---|---|",
        f"| paper (best fit) | {paper['D']:.3g} | ≈ 1 | — | ≈ {paper['tau_star']} | "
        f"≈ {paper['phi']:g} | — | ≈ 0.15 |",
    ]
    for r in rows:
        if not r.get("stable", False):
            lines.append(
                f"| {r['reading']} | unstable at step {r.get('unstable_step')} | | | | | | |"
            )
            continue
        lines.append(
            f"| {r['reading']} | {_fmt(r['D'], r['D_error'])}"
            f" | {_fmt(r['alpha'], r['alpha_error'])} | {_fmt(r['t_c'])}"
            f" | {_fmt(r['tau_star'])} | {_fmt(r['phi'])}"
            f" | {r['contacts_per_cell']:.1f} | {r['mean_overlap']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def _write_markdown(path: Path, rows: list[dict[str, Any]]) -> None:
    text = format_table(rows)
    atomic_write(path, lambda fh: fh.write(text))


def load_rows(out_dir: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a finished :func:`run_readings` (its ``readings.json``), one per reading."""
    return json.loads((Path(out_dir) / "readings.json").read_text())["rows"]
