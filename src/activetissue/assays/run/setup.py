"""What a plain run starts from: the last frame of its initial GSD file (or a tissue given),
at its parameters, time step and seed (:func:`start_simulation`)."""

from __future__ import annotations

from activetissue.assays.run.options import RunOptions
from activetissue.io.trajectory import read_frame
from activetissue.model.state import Tissue
from activetissue.simulation import Simulation


def start_simulation(config: RunOptions, tissue: Tissue | None = None) -> Simulation:
    """The simulation of ``config`` at step 0, from ``tissue`` or the last frame of
    ``config.initial``."""
    if tissue is None:
        positions, radii, _ = read_frame(config.initial)
        tissue = Tissue(positions, radii)
    return Simulation(tissue, config.model, dt=config.dt, seed=config.seed)
