"""The tension assay's files: summary.json, profile.csv, tension.csv and tension.png."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from activetissue.io.jsonio import json_clean, write_json


def write_tension(out: Path, summary: dict, result: Any, times: list, quiet: bool) -> None:
    """summary.json, profile.csv, tension.csv and (unless quiet) tension.png, atomically."""
    import pandas as pd

    from activetissue.assays.common import write_csv_atomic

    out.mkdir(parents=True, exist_ok=True)
    profile = pd.DataFrame(
        {
            "z": result.z,
            "density": result.density,
            "stress_difference": result.stress_difference,
        }
    )
    write_csv_atomic(out / "profile.csv", profile)
    write_csv_atomic(out / "tension.csv", pd.DataFrame({"time": times, "gamma": result.samples}))
    if not quiet:
        from activetissue.plots import save_figure
        from activetissue.plots.tension import plot_tension

        fig = plot_tension(result, gamma=summary["surface_tension"], times=times)
        save_figure(fig, out / "tension.png", dpi=120)
    write_json(out / "summary.json", json_clean(summary))
