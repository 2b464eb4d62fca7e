"""The state of a tissue: cell centres, radii and the step count."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from activetissue.errors import UserError


@dataclass
class Tissue:
    """Cell centres and radii (units of R).

    Parameters
    ----------
    positions : ndarray (N, 3)
        Cell centres, float64.
    radii : ndarray (N,)
        Cell radii, > 0.
    """

    positions: np.ndarray
    radii: np.ndarray

    def __post_init__(self) -> None:
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float64)
        self.radii = np.ascontiguousarray(self.radii, dtype=np.float64)
        if self.positions.ndim != 2 or self.positions.shape[1] != 3:
            raise UserError(f"positions: expected shape (N, 3), got {self.positions.shape}")
        if self.radii.shape != (self.positions.shape[0],):
            raise UserError(
                f"radii: expected {self.positions.shape[0]} values, got {self.radii.shape}"
            )
        if self.positions.shape[0] < 2:
            raise UserError(f"cells: need at least 2, got {self.positions.shape[0]}")
        if not np.all(np.isfinite(self.positions)):
            raise UserError("positions: non-finite values")
        if not np.all(self.radii > 0) or not np.all(np.isfinite(self.radii)):
            raise UserError("radii: every radius must be finite and > 0")

    @property
    def n_cells(self) -> int:
        return int(self.positions.shape[0])

    @property
    def volumes(self) -> np.ndarray:
        """Cell volumes 4/3 π R_i³."""
        return 4.0 / 3.0 * np.pi * self.radii**3

    def copy(self) -> Tissue:
        return Tissue(self.positions.copy(), self.radii.copy())
