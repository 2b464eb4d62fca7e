"""The slab of the tension assay: a minimised periodic packing cut along z and tiled in x and
y (:func:`prepare_slab`), and z measured from the slab's middle (:func:`slab_coordinates`)."""

from __future__ import annotations

import math

import numpy as np

from activetissue import _checks
from activetissue.assays.droplet.setup import minimize_fire
from activetissue.errors import UserError
from activetissue.model.parameters import ModelParameters, sample_radii
from activetissue.model.state import Tissue
from activetissue.simulation import Simulation

GAP_MIN = 4.0
"""Smallest empty gap (R) between the slab and its periodic image in z: two contact
diameters, so no cell reaches across it."""


def prepare_slab(
    n_cells: int,
    seed: int,
    *,
    tiles: int = 2,
    radius_width: float = 0.1,
) -> tuple[Tissue, float, float]:
    """A slab of about ``n_cells`` cells; returns (tissue, box side L, thickness h).

    A periodic cube of side h holding n_cells / tiles² cells at packing fraction 1 is
    minimised (FIRE, Γ = 0, no activity) and tiled tiles × tiles times in x and y: a bulk
    packing cut along z, in a cube of side L = tiles · h that leaves an empty gap of
    (tiles − 1) h in z. The cut faces become the two free surfaces once the run starts.

    Parameters
    ----------
    n_cells : int
        Number of cells wanted; the slab has tiles² · (n_cells // tiles²).
    seed : int
        Seed of the random positions and radii.
    tiles : int
        Copies of the minimised cube along x and along y (>= 2): L / h.
    radius_width : float
        Full width of the triangular radius distribution (R).
    """
    _checks.integer("tiles", tiles, minimum=2)
    per_tile = n_cells // (tiles * tiles)
    rng = np.random.default_rng([seed, 0x51AB])
    radii = sample_radii(max(per_tile, 2), rng, radius_width)
    h = float((4.0 / 3.0 * np.pi * np.sum(radii**3)) ** (1.0 / 3.0))
    passive = ModelParameters(
        adhesion=0.0, active_force=0.0, persistence_time=1.0, boundary="periodic", box_length=h
    )
    reach = 2.0 * (2.0 * radii.max() + passive.skin)
    if h < max(reach, GAP_MIN):
        need = math.ceil(tiles * tiles * per_tile * (max(reach, GAP_MIN) / h) ** 3)
        raise UserError(
            f"cells: {n_cells} cells make a slab {h:.2g} R thick with {tiles}×{tiles} tiles; "
            f"need at least {need} cells"
        )
    cube = Tissue(rng.uniform(0.0, h, size=(per_tile, 3)), radii)
    sim = Simulation(cube, passive, seed=seed)
    minimize_fire(sim)
    base = np.mod(sim.positions, h)
    side = tiles * h
    shifts = [
        np.array([a * h, b * h, 0.5 * (side - h)]) for a in range(tiles) for b in range(tiles)
    ]
    pos = np.concatenate([base + shift for shift in shifts])
    return Tissue(pos, np.tile(radii, tiles * tiles)), side, h


def slab_coordinates(z: np.ndarray, side: float) -> np.ndarray:
    """z relative to the slab's middle (R), in [−L/2, L/2): the circular mean of z."""
    angle = 2.0 * np.pi * z / side
    centre = side / (2.0 * np.pi) * math.atan2(np.sin(angle).mean(), np.cos(angle).mean())
    return np.mod(z - centre + 0.5 * side, side) - 0.5 * side
