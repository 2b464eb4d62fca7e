"""The droplet's file, ``droplet.gsd`` (:func:`save_droplet`), and the line its command
prints (:func:`droplet_line`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from activetissue.assays.droplet.record import DropletReport
    from activetissue.model.state import Tissue


def save_droplet(path: str | Path, tissue: Tissue, report: DropletReport) -> None:
    """Write a droplet as a one-frame GSD file (atomic), its preparation in the log."""
    from activetissue.io.jsonio import atomic_path
    from activetissue.io.trajectory import TrajectoryWriter, make_frame

    info = report.summary()
    with atomic_path(path) as tmp, TrajectoryWriter(tmp) as writer:
        writer.append(make_frame(tissue.positions, tissue.radii, step=0, time=0.0, parameters=info))


def droplet_line(summary: dict[str, Any], out: Path) -> str:
    """What ``activetissue droplet`` prints of a droplet written into ``out``: its cells, seed,
    rounding time and state, and its hull asphericity before and after beside a ball's."""
    if summary["rounded"]:
        state = "rounded"
    elif summary["stationary"]:
        state = "stationary but not round: stuck"
    else:
        state = "not stationary yet"
    return (
        f"droplet: {summary['cells']} cells, seed {summary['seed']}, rounded for "
        f"{summary['rounding_time']:g} τ ({state}); hull asphericity "
        f"{summary['asphericity_initial']:.3f} -> {summary['asphericity_final']:.3f} (a ball "
        f"of as many points: {summary['asphericity_ball']:.3f}); wrote {out / 'droplet.gsd'}"
    )
