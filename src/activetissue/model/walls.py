"""Flat walls made of wall particles on a 2D triangular lattice (tensiometer plates).

A wall is a plane z = z_w of wall particles of radius R_w at the sites
(a (m + n/2), a (√3/2) n) of a triangular lattice. The default spacing makes the
in-plane area fraction of the wall disks 1: π R_w² / ((√3/2) a²) = 1.

Cell–wall force (on the cell, along the line from the wall particle to the cell centre)
for d < R_i + R_w:

- ``inverse_cube`` (default, the paper's "δ⁻³ − 1"): k_w [(d / (R_i + R_w))⁻³ − 1];
- ``harmonic``: k_w (R_i + R_w − d).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from scipy.spatial import cKDTree

from activetissue.errors import UserError

WALL_LAWS = ("inverse_cube", "harmonic")
LAW_INVERSE_CUBE = 0
LAW_HARMONIC = 1
LAW_CODES = {"inverse_cube": LAW_INVERSE_CUBE, "harmonic": LAW_HARMONIC}
"""The kernels' integer code of each cell–wall law (:attr:`Walls.law_code`)."""
SQRT3_2 = math.sqrt(3.0) / 2.0


def unit_area_spacing(wall_radius: float) -> float:
    """Lattice spacing at which wall disks of radius ``wall_radius`` cover area fraction 1."""
    return wall_radius * math.sqrt(math.pi / SQRT3_2)


@dataclass(frozen=True)
class Walls:
    """Two parallel walls, bottom at ``z_bottom`` and top at ``z_top`` (their starting heights).

    Parameters
    ----------
    z_bottom : float
        Starting height of the bottom wall plane (R). The engine moves only the top wall
        (``Engine.set_wall_motion``); the bottom wall moves where its caller puts it
        (``Engine.set_bottom_wall``), as the compression assay does step by step while
        both plates close (``closing="both"``, its default).
    z_top : float
        Starting height of the top wall plane (R); must be above ``z_bottom``.
    radius : float
        Wall particle radius R_w (R), > 0.
    spacing : float, optional
        Lattice spacing a (R), > 0; None gives the spacing at which the wall disks cover
        in-plane area fraction 1 (:func:`unit_area_spacing`).
    stiffness : float
        Wall stiffness k_w (force, K·R), > 0.
    law : {"inverse_cube", "harmonic"}
        Cell–wall force law (see the module notes).
    """

    z_bottom: float
    z_top: float
    radius: float = 0.5
    spacing: float | None = None
    stiffness: float = 1.0
    law: str = "inverse_cube"

    def __post_init__(self) -> None:
        if self.law not in WALL_LAWS:
            raise UserError(f"walls.law: {self.law!r} is not one of {', '.join(WALL_LAWS)}")
        if not self.radius > 0:
            raise UserError(f"walls.radius: {self.radius} must be > 0")
        if not self.stiffness > 0:
            raise UserError(f"walls.stiffness: {self.stiffness} must be > 0")
        if self.spacing is not None and not self.spacing > 0:
            raise UserError(f"walls.spacing: {self.spacing} must be > 0")
        if not self.z_top > self.z_bottom:
            raise UserError("walls: z_top must be above z_bottom")

    @property
    def lattice_spacing(self) -> float:
        return unit_area_spacing(self.radius) if self.spacing is None else float(self.spacing)

    @property
    def law_code(self) -> int:
        """The law as the kernels take it (:data:`LAW_CODES`)."""
        return LAW_CODES[self.law]

    def sites(self, z: float, extent: float) -> np.ndarray:
        """Wall-particle positions of the plane at height ``z`` within |x|, |y| <= extent."""
        a = self.lattice_spacing
        rows = int(math.ceil(extent / (a * SQRT3_2))) + 1
        cols = int(math.ceil(extent / a)) + rows
        n, m = np.meshgrid(np.arange(-rows, rows + 1), np.arange(-cols, cols + 1), indexing="ij")
        x = a * (m + 0.5 * n)
        y = a * SQRT3_2 * n
        keep = (np.abs(x) <= extent) & (np.abs(y) <= extent)
        return np.column_stack([x[keep], y[keep], np.full(keep.sum(), z)])


@nb.njit(cache=True, error_model="numpy", inline="always")
def wall_force_on_cell(x, y, z, r_cell, z_wall, r_wall, spacing, stiffness, law):
    """Force (fx, fy, fz) of one lattice wall at height ``z_wall`` on a cell (K·R).

    ``law`` is a code of :data:`LAW_CODES`; lengths in R, ``stiffness`` in K·R.
    """
    reach = r_cell + r_wall
    h = z - z_wall
    if h >= reach or h <= -reach:
        return 0.0, 0.0, 0.0
    rc = math.sqrt(reach * reach - h * h)
    row = spacing * SQRT3_2
    n_lo = int(math.floor((y - rc) / row))
    n_hi = int(math.ceil((y + rc) / row))
    fx = 0.0
    fy = 0.0
    fz = 0.0
    for n in range(n_lo, n_hi + 1):
        sy = row * n
        shift = 0.5 * n
        m_lo = int(math.floor((x - rc) / spacing - shift))
        m_hi = int(math.ceil((x + rc) / spacing - shift))
        for m in range(m_lo, m_hi + 1):
            sx = spacing * (m + shift)
            dx = x - sx
            dy = y - sy
            d2 = dx * dx + dy * dy + h * h
            if d2 >= reach * reach or d2 == 0.0:
                continue
            d = math.sqrt(d2)
            if law == LAW_INVERSE_CUBE:
                s = reach / d
                mag = stiffness * (s * s * s - 1.0)
            else:
                mag = stiffness * (reach - d)
            fx += mag * dx / d
            fy += mag * dy / d
            fz += mag * h / d
    return fx, fy, fz


def cell_wall_forces(
    positions: np.ndarray, radii: np.ndarray, walls: Walls, z_wall: float
) -> np.ndarray:
    """Force (N, 3) of the wall at height ``z_wall`` on each cell, summed over explicit sites.

    The brute-force reference for the engine's wall kernel: the cell–wall law over the wall
    particles of :meth:`Walls.sites` (a k-d tree finds the sites in reach), one cell at a
    time. The tests compare the kernel with it; protocols use it only to tell which cells
    touch a plate in a recorded frame. Units: K·R.
    """
    pos = np.asarray(positions, float)
    rad = np.asarray(radii, float)
    out = np.zeros_like(pos)
    reach = rad + walls.radius
    near = np.abs(pos[:, 2] - z_wall) < reach
    if not near.any():
        return out
    extent = float(np.abs(pos[near, :2]).max() + reach.max() + 2 * walls.lattice_spacing)
    sites = walls.sites(z_wall, extent)
    tree = cKDTree(sites)
    for i in np.nonzero(near)[0]:
        for k in tree.query_ball_point(pos[i], reach[i]):
            d_vec = pos[i] - sites[k]
            d = float(np.sqrt(d_vec @ d_vec))
            if d == 0.0 or d >= reach[i]:
                continue
            if walls.law == "inverse_cube":
                mag = walls.stiffness * ((d / reach[i]) ** -3 - 1.0)
            else:
                mag = walls.stiffness * (reach[i] - d)
            out[i] += mag * d_vec / d
    return out
