"""Surface tension of a slab by the mechanical route (Kirkwood–Buff), and its profile.

A slab of tissue, periodic in x and y (area A) with two free surfaces normal to z, has

    γ = (L_z / 2) ⟨P_N − P_T⟩ = ⟨2 W_zz − W_xx − W_yy⟩ / (4 A),

with P = W / V the virial pressure tensor, W = Σ_pairs (r_i − r_j) ⊗ f_i summed over every
pair force (contacts and active pulls: each is equal and opposite, so W/V is the tissue's
mechanical stress; overdamped cells carry no kinetic term), P_N = P_zz and
P_T = (P_xx + P_yy)/2. The factor 1/2 is for the two surfaces. Units: W in K·R², A in R²,
γ in K (force K·R per length R).

For a static passive slab this γ is the surface stress, the derivative of the energy with
respect to the surface area at fixed volume (tests/model/test_virial.py checks the virial
against that derivative); for a fluid slab it is the surface tension.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from activetissue.errors import UserError


def normal_minus_tangential(w: np.ndarray) -> np.ndarray:
    """W_zz − (W_xx + W_yy)/2 of virial tensors (..., 3, 3)."""
    w = np.asarray(w, dtype=float)
    return w[..., 2, 2] - 0.5 * (w[..., 0, 0] + w[..., 1, 1])


def block_error(samples: np.ndarray, blocks: int = 10) -> tuple[float, float]:
    """Mean of a time series and its standard error from ``blocks`` consecutive blocks.

    Blocks much longer than the correlation time make their means independent; the error
    is then the standard deviation of the block means over √blocks.
    """
    x = np.asarray(samples, dtype=float)
    if x.ndim != 1 or len(x) < 2 * blocks:
        raise UserError(f"samples: need at least {2 * blocks} samples for {blocks} blocks")
    means = np.array([b.mean() for b in np.array_split(x, blocks)])
    return float(x.mean()), float(means.std(ddof=1) / np.sqrt(blocks))


@dataclass(frozen=True)
class SlabTension:
    """Surface tension of a slab from virial samples (see the module notes).

    Attributes
    ----------
    value, error : float
        γ and its block standard error (K).
    contact, active : float
        The contact forces' and the active pulls' parts of γ (K); they add up to ``value``.
    samples : ndarray
        γ at each sample (K).
    z : ndarray
        Bin centres (R, from the slab's middle).
    density : ndarray
        Cells per R³ in each bin, averaged over the samples.
    stress_difference : ndarray
        (P_N − P_T)(z) per bin (K/R): γ = ½ Σ (P_N − P_T) Δz.
    """

    value: float
    error: float
    contact: float
    active: float
    samples: np.ndarray
    z: np.ndarray
    density: np.ndarray
    stress_difference: np.ndarray

    def to_dict(self) -> dict[str, float]:
        return {
            "value": self.value,
            "error": self.error,
            "contact": self.contact,
            "active": self.active,
        }


def slab_tension(
    contact: np.ndarray,
    active: np.ndarray,
    area: float,
    *,
    edges: np.ndarray | None = None,
    counts: np.ndarray | None = None,
    blocks: int = 10,
) -> SlabTension:
    """γ of a slab from per-sample virial profiles.

    Parameters
    ----------
    contact, active : ndarray (samples, bins, 3, 3)
        Virial of the contact forces and of the active pulls per sample and z bin (K·R²),
        e.g. ``Simulation.virial(cell_bins, n_bins)``'s profiles.
    area : float
        The slab's periodic cross-section A (R²).
    edges : ndarray (bins + 1,) or None
        Bin edges in z (R); needed for the profiles.
    counts : ndarray (samples, bins) or None
        Cells per bin per sample, for the density profile.
    blocks : int
        Blocks of the time series for the error.
    """
    contact = np.asarray(contact, dtype=float)
    active = np.asarray(active, dtype=float)
    if contact.shape != active.shape or contact.ndim != 4 or contact.shape[2:] != (3, 3):
        raise UserError("virial profiles: expected two arrays of shape (samples, bins, 3, 3)")
    if not area > 0:
        raise UserError(f"area: expected a positive number, got {area!r}")
    per_c = normal_minus_tangential(contact.sum(axis=1)) / (2.0 * area)
    per_a = normal_minus_tangential(active.sum(axis=1)) / (2.0 * area)
    samples = per_c + per_a
    value, error = block_error(samples, blocks)
    nbins = contact.shape[1]
    if edges is None:
        z = np.zeros(nbins)
        density = np.full(nbins, np.nan)
        diff = np.full(nbins, np.nan)
    else:
        edges = np.asarray(edges, dtype=float)
        if edges.shape != (nbins + 1,):
            raise UserError(f"edges: expected {nbins + 1} bin edges, got {edges.shape}")
        dz = np.diff(edges)
        z = 0.5 * (edges[1:] + edges[:-1])
        w = (contact + active).mean(axis=0)
        diff = normal_minus_tangential(w) / (area * dz)
        if counts is None:
            density = np.full(nbins, np.nan)
        else:
            density = np.asarray(counts, dtype=float).mean(axis=0) / (area * dz)
    return SlabTension(
        value, error, float(per_c.mean()), float(per_a.mean()), samples, z, density, diff
    )
