"""Detection of nuclei in one 3D stack: the feature geometry, trackpy's locate, refinement.

The feature diameter and separation are given in µm and converted per axis into voxels
(odd sizes for the diameter, so the anisotropic voxels of a confocal stack are handled);
:func:`locate_frame` runs trackpy's 3D ``locate`` with a band-pass clip level from a robust
estimate of the frame's noise, then refines the positions (:func:`refine_gaussian`) and
returns them in µm with voxel (0, 0, 0) centred at the origin.
"""

from __future__ import annotations

import contextlib
import logging
import math
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from activetissue.errors import UserError

POS = ("x", "y", "z")
MIN_DIAMETER_VOXELS = 3
"""trackpy needs a feature to span at least 3 voxels along every axis."""
OUTPUT_COLUMNS = ("frame", "x", "y", "z", "mass", "size", "signal")


@contextlib.contextmanager
def trackpy_quiet() -> Iterator[None]:
    """Hold trackpy's per-frame INFO messages (printed to stdout) and warnings for one call.

    Its warnings ("no maxima", pandas deprecations inside trackpy) say nothing about the
    user's data that the counts in the results do not.
    """
    logger = logging.getLogger("trackpy")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", module=r"trackpy(\.|$)")
            warnings.filterwarnings("ignore", message="I am interpreting the image as")
            yield
    finally:
        logger.setLevel(level)


# --------------------------------------------------------------------------- geometry


def odd_voxels(length_um: float, voxel_um: float) -> int:
    """The odd number of voxels nearest to ``length_um / voxel_um`` (ties round up)."""
    return 2 * int(math.floor(length_um / voxel_um / 2.0)) + 1


@dataclass(frozen=True)
class FeatureGeometry:
    """A nucleus's size in µm and in voxels of one stack.

    Attributes
    ----------
    voxel_size : (float, float, float)
        Voxel size (x, y, z), µm.
    diameter : (float, float, float)
        Feature diameter (x, y, z), µm: the extent trackpy integrates over.
    separation : (float, float, float)
        Smallest distance between two features (x, y, z), µm; closer maxima are merged.
    noise_size : (float, float, float)
        Width of the Gaussian noise filter (x, y, z), µm.
    """

    voxel_size: tuple[float, float, float]
    diameter: tuple[float, float, float]
    separation: tuple[float, float, float]
    noise_size: tuple[float, float, float]

    @property
    def diameter_voxels(self) -> tuple[int, int, int]:
        """Odd diameter in voxels, in trackpy's axis order (z, y, x)."""
        return tuple(  # type: ignore[return-value]
            odd_voxels(d, v)
            for d, v in zip(self.diameter[::-1], self.voxel_size[::-1], strict=True)
        )

    @property
    def separation_voxels(self) -> tuple[float, float, float]:
        """Separation in voxels (z, y, x)."""
        return tuple(  # type: ignore[return-value]
            s / v for s, v in zip(self.separation[::-1], self.voxel_size[::-1], strict=True)
        )

    @property
    def noise_voxels(self) -> tuple[float, float, float]:
        """Noise filter width in voxels (z, y, x)."""
        return tuple(  # type: ignore[return-value]
            s / v for s, v in zip(self.noise_size[::-1], self.voxel_size[::-1], strict=True)
        )

    @property
    def radius(self) -> tuple[float, float, float]:
        """Half the diameter (x, y, z), µm."""
        return tuple(0.5 * d for d in self.diameter)  # type: ignore[return-value]

    def as_dict(self) -> dict[str, object]:
        out: dict[str, object] = {k: list(v) for k, v in asdict(self).items()}
        out["diameter_voxels_zyx"] = list(self.diameter_voxels)
        out["separation_voxels_zyx"] = [round(s, 4) for s in self.separation_voxels]
        return out


def _triplet(value: float | Sequence[float], what: str) -> tuple[float, float, float]:
    v = [float(value)] * 3 if isinstance(value, int | float) else [float(x) for x in value]
    if len(v) == 1:
        v = v * 3
    if len(v) != 3 or not all(math.isfinite(x) and x > 0 for x in v):
        raise UserError(f"{what}={value!r}: expected one or three positive lengths (µm)")
    return v[0], v[1], v[2]


def feature_geometry(
    diameter: float | Sequence[float],
    voxel_size: Sequence[float],
    *,
    separation: float | Sequence[float] | None = None,
    noise_size: float | Sequence[float] | None = None,
) -> FeatureGeometry:
    """Check and convert the feature size of a stack.

    Parameters
    ----------
    diameter : float or (float, float, float)
        Feature diameter in µm, one value or (x, y, z). It must span at least 3 voxels
        along every axis; with 4 µm z-sections a nucleus needs a z-diameter of 12 µm.
    voxel_size : (float, float, float)
        Voxel size (x, y, z), µm.
    separation : float or (float, float, float), optional
        Smallest distance between nuclei, µm (default 0.75 × the smallest diameter, the
        same along every axis: nuclei are apart in space, whatever the voxels).
    noise_size : float or (float, float, float), optional
        Width of the noise filter, µm (default: the smallest voxel size along every axis).

    Raises
    ------
    UserError
        Naming ``diameter`` if it spans fewer than 3 voxels along an axis.
    """
    vox = _triplet(voxel_size, "voxel_size")
    diam = _triplet(diameter, "diameter")
    for axis, d, v in zip(POS, diam, vox, strict=True):
        if d / v < MIN_DIAMETER_VOXELS - 1e-9:
            example = ",".join(
                f"{max(dd, MIN_DIAMETER_VOXELS * vv):g}" for dd, vv in zip(diam, vox, strict=True)
            )
            raise UserError(
                f"diameter: {d:g} um is {d / v:.2g} voxels along {axis} (voxel {v:g} um); a "
                f"nucleus must span at least {MIN_DIAMETER_VOXELS} voxels along every axis, "
                f"e.g. diameter {example}um (x,y,z)"
            )
    sep = _triplet(0.75 * min(diam) if separation is None else separation, "separation")
    noise = _triplet(min(vox) if noise_size is None else noise_size, "noise_size")
    return FeatureGeometry(vox, diam, sep, noise)


# --------------------------------------------------------------------------- one frame


def check_frame(frame: np.ndarray, index: int) -> None:
    """Raise a UserError naming frame ``index`` if it is empty or constant."""
    if frame.size == 0 or 0 in frame.shape:
        raise UserError(f"frame {index}: empty (shape {frame.shape})")
    lo, hi = np.min(frame), np.max(frame)
    if lo == hi:
        what = "empty" if lo == 0 else "constant"
        raise UserError(f"frame {index}: {what} (every voxel is {lo}); nothing to detect")
    if not np.isfinite(lo) or not np.isfinite(hi):
        raise UserError(f"frame {index}: holds non-finite values")


def noise_sigma(frame: np.ndarray) -> float:
    """Robust standard deviation of the noise of a stack (counts).

    From the median absolute deviation of differences between neighbouring voxels along x,
    which the slowly varying nuclei barely affect; a sub-sample of planes keeps it cheap.
    """
    step = max(1, frame.shape[0] // 16)
    d = np.diff(frame[::step].astype(np.float32), axis=-1).ravel()
    mad = float(np.median(np.abs(d - np.median(d))))
    if mad == 0:  # quantised, nearly noiseless images
        mad = float(np.mean(np.abs(d - np.mean(d))))
    return 1.4826 * mad / math.sqrt(2.0)


def bandpass_noise_factor(noise_voxels: Sequence[float]) -> float:
    """Standard deviation of white noise after trackpy's Gaussian filter, per unit noise."""
    factor = 1.0
    for s in noise_voxels:
        if s <= 0:
            continue
        half = max(1, int(math.ceil(4 * s)))
        x = np.arange(-half, half + 1)
        g = np.exp(-0.5 * (x / s) ** 2)
        g /= g.sum()
        factor *= math.sqrt(float(np.sum(g**2)))
    return factor


def locate_frame(
    frame: np.ndarray,
    geometry: FeatureGeometry,
    *,
    minmass: float = 0.0,
    threshold: float | None = None,
    refine: str = "auto",
    engine: str = "auto",
) -> pd.DataFrame:
    """Nuclei in one stack (Z, Y, X), positions in µm.

    Parameters
    ----------
    frame : ndarray (Z, Y, X)
        One stack (integer or float).
    geometry : FeatureGeometry
    minmass : float
        Smallest integrated brightness kept (band-passed counts); 0 keeps every candidate.
    threshold : float, optional
        Band-pass clip level (counts); default 3 standard deviations of band-passed noise.
    refine : {"auto", "com", "gaussian"}
        Sub-voxel refinement: trackpy's iterated centroid (``"com"``), followed by a
        Gaussian three-point fit (:func:`refine_gaussian`) along the axes where the feature
        spans at most 5 voxels (``"auto"``, the default) or along every axis
        (``"gaussian"``).
    engine : {"auto", "numba", "python"}
        trackpy's refinement engine.

    Returns
    -------
    DataFrame
        Columns x, y, z (µm), mass, size (radius of gyration, µm, the root mean square over
        the axes), signal, and the voxel positions xv, yv, zv.
    """
    import trackpy as tp

    arr = np.asarray(frame)
    diam = geometry.diameter_voxels
    for axis, n, d in zip("ZYX", arr.shape, diam, strict=True):
        if n < d:
            raise UserError(
                f"the stack has {n} voxels along {axis}, fewer than the feature diameter "
                f"({d} voxels)"
            )
    if threshold is None:
        threshold = 3.0 * noise_sigma(arr) * bandpass_noise_factor(geometry.noise_voxels)
        if np.issubdtype(arr.dtype, np.integer):
            threshold = max(threshold, 1.0)
    with trackpy_quiet(), np.errstate(invalid="ignore", divide="ignore"):
        found = tp.locate(
            arr,
            diam,
            minmass=minmass,
            separation=geometry.separation_voxels,
            noise_size=geometry.noise_voxels,
            threshold=threshold,
            engine=engine,
            characterize=True,
        )
    if refine not in ("auto", "com", "gaussian"):
        raise UserError(f"refine={refine!r}: expected 'auto', 'com' or 'gaussian'")
    if refine == "gaussian":
        axes = ["z", "y", "x"]
    elif refine == "auto":
        axes = [a for a, d in zip("zyx", diam, strict=True) if d <= COARSE_AXIS_VOXELS]
    else:
        axes = []
    found = refine_gaussian(arr, found, geometry, axes)
    return _to_um(found, geometry)


COARSE_AXIS_VOXELS = 5
"""Axes along which a feature spans at most this many voxels are refined by a Gaussian
three-point fit (``refine="auto"``): there the centroid is pulled towards voxel centres."""


def refine_gaussian(
    frame: np.ndarray, found: pd.DataFrame, geometry: FeatureGeometry, axes: Sequence[str]
) -> pd.DataFrame:
    """Sub-voxel positions along ``axes`` from a Gaussian through three voxels.

    Along a coarsely sampled axis (4 µm z-sections for a 12 µm feature) the centroid of a
    3-voxel window is biased towards the voxel centre by up to a third of a voxel. The
    logarithm of a Gaussian is a parabola, so the peak of the parabola through the log
    intensities of the brightest voxel and its two neighbours is unbiased, also for
    voxel-averaged Gaussians (within 0.01 voxel). Intensities are averaged over a small
    window across the other axes (weighted by a Gaussian of a quarter of the diameter) and
    measured above the frame's background (its 25th percentile). Features where the fit is
    not possible (at a face, or a non-positive intensity) keep trackpy's position.

    Parameters
    ----------
    frame : ndarray (Z, Y, X)
    found : DataFrame
        trackpy's output (positions in voxels, columns z, y, x).
    geometry : FeatureGeometry
    axes : sequence of {"x", "y", "z"}
        The axes to refine.

    Returns
    -------
    DataFrame
        ``found`` with the refined voxel positions.
    """
    if len(found) == 0 or not axes:
        return found
    arr = np.asarray(frame, dtype=np.float32)
    step = max(1, arr.shape[0] // 16)
    background = float(np.percentile(arr[::step, ::2, ::2], 25))
    out = found.copy()
    zyx = ("z", "y", "x")
    centre = np.rint(found[list(zyx)].to_numpy()).astype(np.int64)
    diam = geometry.diameter_voxels
    for name in axes:
        a = zyx.index(name)
        b, c = (k for k in range(3) if k != a)
        hb, hc = (max(1, int(round(0.25 * diam[k]))) for k in (b, c))
        ob, oc = np.arange(-hb, hb + 1), np.arange(-hc, hc + 1)
        weights = np.outer(
            np.exp(-0.5 * (ob / (0.5 * hb)) ** 2), np.exp(-0.5 * (oc / (0.5 * hc)) ** 2)
        )
        weights /= weights.sum()
        window = (centre, a, b, c, ob, oc, weights, background)
        peak = centre[:, a].copy()
        # Climb to the local maximum along the axis (at most two voxels from trackpy's).
        for _ in range(2):
            here = _window_mean(arr, peak, *window)
            up = _window_mean(arr, peak + 1, *window)
            down = _window_mean(arr, peak - 1, *window)
            move = np.where(up > here, 1, np.where(down > here, -1, 0))
            peak = peak + np.where(np.isfinite(up) & np.isfinite(down), move, 0)
        i0 = _window_mean(arr, peak, *window)
        ip = _window_mean(arr, peak + 1, *window)
        im = _window_mean(arr, peak - 1, *window)
        ok = np.isfinite(ip) & np.isfinite(im) & (i0 > 0) & (ip > 0) & (im > 0)
        with np.errstate(invalid="ignore", divide="ignore"):
            l0, lp, lm = np.log(i0), np.log(ip), np.log(im)
            curv = lm - 2 * l0 + lp
            delta = (lm - lp) / (2 * curv)
        ok &= (curv < 0) & (np.abs(delta) <= 0.5)
        out[name] = np.where(ok, peak + delta, found[name].to_numpy())
    return out


def _window_mean(
    arr: np.ndarray,
    pos_a: np.ndarray,
    centre: np.ndarray,
    a: int,
    b: int,
    c: int,
    ob: np.ndarray,
    oc: np.ndarray,
    weights: np.ndarray,
    background: float,
) -> np.ndarray:
    """Weighted mean above background of the (b, c) window at ``pos_a`` along axis a.

    NaN for features whose window leaves the stack.
    """
    shape = (len(centre), len(ob), len(oc))
    idx: list[np.ndarray] = [np.empty(0)] * 3
    idx[a] = np.broadcast_to(pos_a[:, None, None], shape)
    idx[b] = np.broadcast_to(centre[:, b][:, None, None] + ob[None, :, None], shape)
    idx[c] = np.broadcast_to(centre[:, c][:, None, None] + oc[None, None, :], shape)
    inside = np.ones(len(centre), dtype=bool)
    for k in range(3):
        inside &= np.all((idx[k] >= 0) & (idx[k] < arr.shape[k]), axis=(1, 2))
    safe = tuple(np.clip(idx[k], 0, arr.shape[k] - 1) for k in range(3))
    values = (arr[safe] * weights).sum(axis=(1, 2)) - background
    return np.where(inside, values, np.nan)


def _to_um(found: pd.DataFrame, geometry: FeatureGeometry) -> pd.DataFrame:
    vx, vy, vz = geometry.voxel_size
    n = len(found)
    if n == 0:
        cols = ["x", "y", "z", "mass", "size", "signal", "xv", "yv", "zv"]
        return pd.DataFrame({c: np.zeros(0) for c in cols})
    if "size" in found:
        sizes = [found["size"].to_numpy() * v for v in (vx, vy, vz)]
    else:
        sizes = [found[f"size_{a}"].to_numpy() * v for a, v in zip(POS, (vx, vy, vz), strict=True)]
    size = np.sqrt(np.mean(np.square(sizes), axis=0))
    return pd.DataFrame(
        {
            "x": found["x"].to_numpy() * vx,
            "y": found["y"].to_numpy() * vy,
            "z": found["z"].to_numpy() * vz,
            "mass": found["mass"].to_numpy(np.float64),
            "size": size,
            "signal": found["signal"].to_numpy(np.float64),
            "xv": found["x"].to_numpy(),
            "yv": found["y"].to_numpy(),
            "zv": found["z"].to_numpy(),
        }
    )
