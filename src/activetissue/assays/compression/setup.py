"""Set-up of a compression: the droplet centred and turned, the walls, the plates' targets.

See :mod:`activetissue.assays.compression` for the assay. :func:`plate_setup` places the
walls and their targets around a droplet; :func:`place_droplet` does the whole set-up of a
run and returns it as a :class:`CompressionSetup`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from activetissue.analysis.shape import cap_heights, rest_orientation
from activetissue.assays.compression.options import CompressionOptions
from activetissue.model.state import Tissue
from activetissue.model.walls import Walls


def plate_setup(
    tissue: Tissue,
    *,
    strain: float,
    wall_radius: float,
    initial_gap: float,
    bottom_gap: float,
    closing: str = "top",
) -> dict[str, float]:
    """Initial wall heights and both walls' targets (lengths R).

    See :mod:`activetissue.assays.compression` for where the walls start and stop.
    """
    z = tissue.positions[:, 2]
    z_top_s, z_bot_s = cap_heights(tissue.positions, tissue.radii)
    r_z = 0.5 * (z_top_s - z_bot_s)
    z_top = float((z + tissue.radii).max()) + wall_radius + initial_gap
    if closing == "both":
        # Symmetric about the middle of the surfaces; each wall starts as far from the
        # droplet as the top one does.
        z_bottom = float((z - tissue.radii).min()) - wall_radius - initial_gap
        half = (1.0 - 0.5 * strain) * r_z + wall_radius
        middle = 0.5 * (z_top_s + z_bot_s)
        target, bottom_target = middle + half, middle - half
    else:
        z_bottom = float((z - tissue.radii).min()) - wall_radius - bottom_gap
        target = z_bottom + 2.0 * wall_radius + (2.0 - strain) * r_z
        bottom_target = z_bottom
    return {
        "closing": closing,
        "initial_z_radius": r_z,
        "surface_top": z_top_s,
        "surface_bottom": z_bot_s,
        "bottom_clearance": z_bot_s - (z_bottom + wall_radius),
        "z_bottom": z_bottom,
        "z_bottom_target": bottom_target,
        "z_top_initial": z_top,
        "z_top_target": target,
        "compression": strain * r_z,
    }


@dataclasses.dataclass(frozen=True)
class CompressionSetup:
    """A droplet in place between two walls, and the steps of the assay.

    Attributes
    ----------
    tissue : Tissue
        The droplet, centred at the origin and (with ``orient``) turned onto its flattest
        bottom.
    rotation : numpy.ndarray
        The 3 × 3 rotation applied to the centred droplet.
    plates : dict
        The walls' initial heights and targets (R), from :func:`plate_setup`.
    walls : Walls
        The two walls as they start.
    speed : float
        Speed of each moving wall (R/τ).
    n_bottom : int
        Steps while the bottom wall rises (0 when it stays).
    n_approach : int
        Steps until both walls have reached their targets.
    n_hold : int
        Steps of the hold.
    """

    tissue: Tissue
    rotation: np.ndarray
    plates: dict[str, Any]
    walls: Walls
    speed: float
    n_bottom: int
    n_approach: int
    n_hold: int

    @property
    def n_total(self) -> int:
        """Steps of the run, the initial state counted (one row of the force log each)."""
        return self.n_approach + self.n_hold + 1

    def bottom_heights(self, dt: float) -> np.ndarray:
        """Height of the bottom wall (R) at each step: rising at ``speed``, then held."""
        target = self.plates["z_bottom_target"]
        heights = np.full(self.n_total, target)
        heights[: self.n_bottom] = np.minimum(
            self.plates["z_bottom"] + self.speed * dt * np.arange(self.n_bottom), target
        )
        return heights


def place_droplet(tissue: Tissue, options: CompressionOptions, dt: float) -> CompressionSetup:
    """Centre (and turn) the droplet, place the walls and count the assay's steps.

    Parameters
    ----------
    tissue : Tissue
        The droplet as prepared.
    options : CompressionOptions
        The assay's options (strain, walls, gaps, closing, speed, hold).
    dt : float
        Time step (τ).
    """
    o = options
    centred = tissue.positions - tissue.positions.mean(axis=0)
    rotation = rest_orientation(tissue.positions, tissue.radii) if o.orient else np.eye(3)
    tissue = Tissue(centred @ rotation.T, tissue.radii)
    plates = plate_setup(
        tissue,
        strain=o.strain,
        wall_radius=o.wall_radius,
        initial_gap=o.initial_gap,
        bottom_gap=o.bottom_gap,
        closing=o.closing,
    )
    walls = Walls(
        plates["z_bottom"],
        plates["z_top_initial"],
        radius=o.wall_radius,
        spacing=o.wall_spacing,
        stiffness=o.wall_stiffness,
        law=o.wall_law,
    )
    speed = o.wall_speed if o.closing == "top" else 0.5 * o.wall_speed
    travel = plates["z_top_initial"] - plates["z_top_target"]
    travel_bottom = plates["z_bottom_target"] - plates["z_bottom"]
    n_bottom = int(math.ceil(travel_bottom / (speed * dt) - 1e-9)) if travel_bottom > 0 else 0
    n_approach = max(int(math.ceil(travel / (speed * dt) - 1e-9)), n_bottom)
    return CompressionSetup(
        tissue=tissue,
        rotation=rotation,
        plates=plates,
        walls=walls,
        speed=speed,
        n_bottom=n_bottom,
        n_approach=n_approach,
        n_hold=int(round(o.hold_time / dt)),
    )
