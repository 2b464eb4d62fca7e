"""Which detections are nuclei: the edge and aggregate filters, and the minmass choice.

* :func:`edge_filter`: features closer to a face of the stack than their radius are cut by
  it (their centroid is biased) and dropped;
* :func:`aggregate_mask` / :func:`inside_mask`: features outside the aggregate (a mask from
  the Gaussian-smoothed image, Otsu threshold, grown by one feature radius, holes filled,
  small components dropped) are debris or loose cells and dropped;
* :func:`choose_minmass`: the smallest integrated brightness of a nucleus, chosen from the
  distribution of candidate masses over the movie.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from activetissue.errors import UserError
from activetissue.imaging.nuclei.detection import POS, FeatureGeometry


def edge_filter(
    features: pd.DataFrame, shape: Sequence[int], geometry: FeatureGeometry
) -> np.ndarray:
    """Boolean mask of the features not cut by a face of the stack.

    A feature is kept if its ellipsoid (radius ``geometry.radius``) lies inside the stack,
    whose faces are half a voxel beyond the outermost voxel centres.
    """
    keep = np.ones(len(features), dtype=bool)
    n_xyz = (shape[2], shape[1], shape[0])
    for axis, n, v, r in zip(POS, n_xyz, geometry.voxel_size, geometry.radius, strict=True):
        p = features[axis].to_numpy()
        keep &= (p - r >= -0.5 * v - 1e-9) & (p + r <= (n - 0.5) * v + 1e-9)
    return keep


@dataclass(frozen=True)
class AggregateMask:
    """The aggregate in one stack, at a reduced resolution.

    Attributes
    ----------
    mask : ndarray of bool, shape (Z, Y/b, X/b)
        Inside the aggregate.
    binning : int
        Voxels binned along x and y.
    threshold : float
        Otsu threshold of the smoothed image (counts).
    """

    mask: np.ndarray
    binning: int
    threshold: float

    @property
    def fraction(self) -> float:
        """Fraction of the stack inside the aggregate."""
        return float(self.mask.mean())


def aggregate_mask(
    frame: np.ndarray, geometry: FeatureGeometry, *, min_fraction: float = 0.1
) -> AggregateMask:
    """The aggregate of nuclei in a stack: smoothed image, Otsu threshold, grown, filled.

    Parameters
    ----------
    frame : ndarray (Z, Y, X)
    geometry : FeatureGeometry
        The smoothing width is half the feature diameter along each axis; the mask is grown
        by one feature radius, so the centres of the outermost nuclei lie inside it.
    min_fraction : float
        Connected pieces smaller than this fraction of the largest are dropped (debris).
    """
    from scipy import ndimage
    from skimage.filters import threshold_otsu

    vx, vy, vz = geometry.voxel_size
    dx = geometry.diameter[0] / vx
    # Bin x and y so that a nucleus spans about 4 binned voxels: the mask needs no detail.
    b = max(1, int(dx // 4))
    arr = np.asarray(frame, dtype=np.float32)
    nz, ny, nx = arr.shape
    ny_b, nx_b = ny // b, nx // b
    if b > 1 and ny_b > 0 and nx_b > 0:
        arr = arr[:, : ny_b * b, : nx_b * b].reshape(nz, ny_b, b, nx_b, b).mean(axis=(2, 4))
    else:
        b = 1
    sigma = [
        0.5 * d / v for d, v in zip(geometry.diameter[::-1], (vz, vy * b, vx * b), strict=True)
    ]
    smooth = ndimage.gaussian_filter(arr, sigma, mode="nearest")
    if float(smooth.max()) == float(smooth.min()):
        return AggregateMask(np.ones(smooth.shape, dtype=bool), b, float(smooth.max()))
    thr = float(threshold_otsu(smooth))
    mask = smooth > thr
    # Grow by one radius (ellipsoid), then fill holes plane by plane and in 3D.
    rz, ry, rx = (r / v for r, v in zip(geometry.radius[::-1], (vz, vy * b, vx * b), strict=True))
    zz, yy, xx = np.ogrid[-int(rz) : int(rz) + 1, -int(ry) : int(ry) + 1, -int(rx) : int(rx) + 1]
    ball = (zz / max(rz, 1e-9)) ** 2 + (yy / max(ry, 1e-9)) ** 2 + (xx / max(rx, 1e-9)) ** 2 <= 1
    mask = ndimage.binary_dilation(mask, structure=ball)
    mask = ndimage.binary_fill_holes(mask)
    for k in range(mask.shape[0]):
        mask[k] = ndimage.binary_fill_holes(mask[k])
    labels, n = ndimage.label(mask)
    if n > 1:
        sizes = np.bincount(labels.ravel())[1:]
        keep = np.flatnonzero(sizes >= min_fraction * sizes.max()) + 1
        mask = np.isin(labels, keep)
    return AggregateMask(mask, b, thr)


def inside_mask(features: pd.DataFrame, mask: AggregateMask) -> np.ndarray:
    """Boolean mask of the features whose voxel lies inside the aggregate."""
    if len(features) == 0:
        return np.zeros(0, dtype=bool)
    m = mask.mask
    z = np.clip(np.rint(features["zv"].to_numpy()).astype(int), 0, m.shape[0] - 1)
    y = np.clip((features["yv"].to_numpy() + 0.5) // mask.binning, 0, m.shape[1] - 1).astype(int)
    x = np.clip((features["xv"].to_numpy() + 0.5) // mask.binning, 0, m.shape[2] - 1).astype(int)
    return m[z, y, x]


# --------------------------------------------------------------------------- minmass


@dataclass(frozen=True)
class MinmassChoice:
    """The smallest integrated brightness of a nucleus and how it was chosen.

    Attributes
    ----------
    value : float
        minmass (band-passed counts).
    method : str
        ``"given"``, ``"otsu"`` (bimodal log-mass distribution: Otsu's threshold) or
        ``"tail"`` (unimodal: 4 robust standard deviations below the median log mass).
    n_candidates : int
        Candidates the choice was made from.
    separability : float or None
        Otsu's between-class share of the log-mass variance (1: two sharp classes).
    """

    value: float
    method: str
    n_candidates: int
    separability: float | None = None

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


SEPARABILITY_BIMODAL = 0.8
"""Otsu's between-class variance share above which the masses are taken as two classes
(a single normal distribution split at its mean gives 2/π ≈ 0.64)."""


def choose_minmass(masses: np.ndarray) -> MinmassChoice:
    """Choose minmass from the candidate masses of a movie (see the module notes).

    Parameters
    ----------
    masses : ndarray
        Integrated brightness of every candidate feature (band-passed counts).
    """
    from skimage.filters import threshold_otsu

    m = np.asarray(masses, dtype=np.float64)
    m = m[np.isfinite(m) & (m > 0)]
    if len(m) < 2:
        raise UserError(
            "no candidate nuclei in the movie: check the diameter, the channel and the data"
        )
    logm = np.log10(m)
    median = float(np.median(logm))
    spread = 1.4826 * float(np.median(np.abs(logm - median)))
    if np.ptp(logm) == 0:
        return MinmassChoice(float(0.5 * m.min()), "tail", len(m), None)
    t = float(threshold_otsu(logm, nbins=256))
    lo, hi = logm[logm <= t], logm[logm > t]
    total = float(np.var(logm))
    between = len(lo) * len(hi) / len(logm) ** 2 * (float(hi.mean()) - float(lo.mean())) ** 2
    eta = between / total if total > 0 else 0.0
    if eta >= SEPARABILITY_BIMODAL:
        return MinmassChoice(float(10**t), "otsu", len(m), eta)
    return MinmassChoice(float(10 ** (median - 4.0 * spread)), "tail", len(m), eta)
