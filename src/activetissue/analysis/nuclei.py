"""Nuclei in 3D stacks: detection (Crocker–Grier, via trackpy), filters, linking, and scores.

Pure functions on arrays and DataFrames; nothing here reads or writes files.

Detection (:func:`locate_frame`)
    trackpy's 3D ``locate`` on one stack (Z, Y, X) with the feature diameter and separation
    given in µm and converted per axis into voxels (odd sizes for the diameter, so the
    anisotropic voxels of a confocal stack are handled), then its sub-voxel refinement: the
    centroid of the band-passed image within the feature's ellipsoid, iterated until it
    moves less than half a voxel (trackpy's ``refine_com``). The band-pass clip level is set
    from a robust estimate of the frame's noise (3 standard deviations of band-passed noise),
    which discards most noise maxima before the (costly) refinement. Positions are returned
    in µm with voxel (0, 0, 0) centred at the origin.

Filters
    * :func:`edge_filter`: features closer to a face of the stack than their radius are cut
      by it (their centroid is biased) and dropped;
    * :func:`aggregate_mask` / :func:`inside_mask`: features outside the aggregate (a mask
      from the Gaussian-smoothed image, Otsu threshold, grown by one feature radius, holes
      filled, small components dropped) are debris or loose cells and dropped;
    * :func:`choose_minmass`: the smallest integrated brightness of a nucleus, chosen from
      the distribution of candidate masses over the movie (Otsu's threshold on log mass
      where that distribution is bimodal, else 4 robust standard deviations below the
      median log mass).

Linking (:func:`link_nuclei`)
    trackpy's ``link`` on positions in µm with a memory for missed frames and an adaptive
    search range where the subnetworks are too crowded; :class:`LinkingStats` counts tracks,
    lengths, gaps filled and the links left unmade (ambiguous or cut by the adaptive search).

Scores against a known truth (:func:`match_detections`, :func:`link_recovery`), used to
validate the chain on movies rendered by :mod:`activetissue.analysis.render`.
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
def _trackpy_quiet() -> Iterator[None]:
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
    with _trackpy_quiet(), np.errstate(invalid="ignore", divide="ignore"):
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


# --------------------------------------------------------------------------- linking


@dataclass(frozen=True)
class LinkingStats:
    """What linking made of the detections.

    Attributes
    ----------
    n_tracks : int
        Tracks (including single detections).
    mean_length : float
        Mean number of detections per track.
    median_length : float
        Median number of detections per track.
    n_single : int
        Detections linked to nothing.
    n_links : int
        Links between consecutive detections of a track (across a gap counts once).
    gaps_filled : int
        Links that bridge missed frames (memory).
    frames_bridged : int
        Missed frames inside tracks.
    links_dropped : int
        Track ends followed, within ``memory + 1`` frames, by a track start within the
        search range: links the linker left unmade (ambiguous, or cut by the adaptive
        search where crowded).
    search_range : float
        Largest distance a nucleus moves between frames, µm.
    adaptive_stop : float
        Smallest search range of the adaptive search where crowded, µm.
    memory : int
        Frames a nucleus may be missed.
    """

    n_tracks: int
    mean_length: float
    median_length: float
    n_single: int
    n_links: int
    gaps_filled: int
    frames_bridged: int
    links_dropped: int
    search_range: float
    adaptive_stop: float | None
    memory: int

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def link_nuclei(
    features: pd.DataFrame,
    *,
    search_range: float,
    memory: int = 2,
    adaptive_stop: float | None = None,
    adaptive_step: float = 0.95,
) -> tuple[pd.DataFrame, LinkingStats]:
    """Link detections (columns frame, x, y, z in µm) into tracks with trackpy.

    Parameters
    ----------
    features : DataFrame
        One row per detection; positions in µm.
    search_range : float
        Largest displacement between frames, µm.
    memory : int
        Frames a nucleus may go undetected and keep its track.
    adaptive_stop : float, optional
        Where a subnetwork is too large to solve, the search range is reduced step by step
        (× ``adaptive_step``) down to this value (µm); default 0.2 × ``search_range``.
    adaptive_step : float
        Factor of each reduction.

    Returns
    -------
    tracks : DataFrame
        ``features`` with a ``particle`` column (0, 1, … in order of first appearance),
        sorted by particle and frame.
    stats : LinkingStats
    """
    import trackpy as tp
    from trackpy.linking import SubnetOversizeException

    if search_range <= 0:
        raise UserError(f"search_range={search_range!r}: must be > 0 um")
    if memory < 0:
        raise UserError(f"memory={memory!r}: must be >= 0 frames")
    stop = 0.2 * search_range if adaptive_stop is None else float(adaptive_stop)
    if len(features) == 0:
        raise UserError("no nuclei detected: nothing to link")
    with _trackpy_quiet():
        try:
            linked = tp.link(
                features.reset_index(drop=True),
                search_range,
                pos_columns=list(POS),
                memory=int(memory),
                adaptive_stop=stop,
                adaptive_step=adaptive_step,
            )
        except SubnetOversizeException:
            raise UserError(
                f"linking: too many candidate links even at a search range of {stop:g} um; "
                "give a smaller search_range"
            ) from None
    first = linked.groupby("particle")["frame"].transform("min")
    order = np.lexsort((linked["frame"].to_numpy(), linked["particle"].to_numpy(), first))
    linked = linked.iloc[order].reset_index(drop=True)
    codes, _ = pd.factorize(linked["particle"], sort=False)
    linked["particle"] = codes.astype(np.int64)
    return linked, linking_statistics(
        linked, search_range=search_range, memory=memory, adaptive_stop=stop
    )


def linking_statistics(
    tracks: pd.DataFrame,
    *,
    search_range: float,
    memory: int,
    adaptive_stop: float | None = None,
) -> LinkingStats:
    """Count tracks, lengths, gaps and unmade links of a linked table (see LinkingStats)."""
    from scipy.spatial import cKDTree

    frame = tracks["frame"].to_numpy()
    particle = tracks["particle"].to_numpy()
    lengths = np.bincount(particle)
    lengths = lengths[lengths > 0]
    same = particle[1:] == particle[:-1]
    steps = np.diff(frame)[same]
    gaps = steps[steps > 1]
    # Track ends and starts, for links left unmade.
    g = tracks.groupby("particle", sort=False)
    ends = g.tail(1)
    starts = g.head(1)
    last_frame = int(frame.max())
    first_frame = int(frame.min())
    dropped = 0
    ends = ends[ends["frame"] < last_frame]
    starts = starts[starts["frame"] > first_frame]
    if len(ends) and len(starts):
        start_pos = starts[list(POS)].to_numpy()
        start_frame = starts["frame"].to_numpy()
        tree = cKDTree(start_pos)
        for fe, pe in zip(ends["frame"].to_numpy(), ends[list(POS)].to_numpy(), strict=True):
            near = tree.query_ball_point(pe, search_range)
            if any(fe < start_frame[j] <= fe + memory + 1 for j in near):
                dropped += 1
    return LinkingStats(
        n_tracks=int(len(lengths)),
        mean_length=float(lengths.mean()) if len(lengths) else 0.0,
        median_length=float(np.median(lengths)) if len(lengths) else 0.0,
        n_single=int((lengths == 1).sum()),
        n_links=int(same.sum()),
        gaps_filled=int(len(gaps)),
        frames_bridged=int((gaps - 1).sum()),
        links_dropped=int(dropped),
        search_range=float(search_range),
        adaptive_stop=None if adaptive_stop is None else float(adaptive_stop),
        memory=int(memory),
    )


# --------------------------------------------------------------------------- scores


@dataclass(frozen=True)
class DetectionScore:
    """Detections against the true positions.

    Attributes
    ----------
    n_true : int
        True nuclei.
    n_detected : int
        Detections.
    n_matched : int
        One-to-one pairs of a detection and a true nucleus closer than ``max_distance``.
    recall : float
        n_matched / n_true: the share of nuclei found.
    precision : float
        n_matched / n_detected.
    rms_error : (float, float, float)
        Root-mean-square error of the matched positions (x, y, z), µm.
    max_distance : float
        µm.
    """

    n_true: int
    n_detected: int
    n_matched: int
    recall: float
    precision: float
    rms_error: tuple[float, float, float]
    max_distance: float

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def _match(true_pos: np.ndarray, found: np.ndarray, max_distance: float) -> np.ndarray:
    """Index of the detection matched to each true position (−1: none), one to one."""
    from scipy.optimize import linear_sum_assignment
    from scipy.spatial import cKDTree

    out = np.full(len(true_pos), -1, dtype=np.int64)
    if len(true_pos) == 0 or len(found) == 0:
        return out
    k = min(8, len(found))
    dist, idx = cKDTree(found).query(true_pos, k=k, distance_upper_bound=max_distance)
    dist, idx = dist.reshape(len(true_pos), k), idx.reshape(len(true_pos), k)
    ok = np.isfinite(dist)
    if not ok.any():
        return out
    big = 1e6 * (max_distance + 1.0)
    cost = np.full((len(true_pos), len(found)), big)
    rows_i = np.repeat(np.arange(len(true_pos)), k).reshape(len(true_pos), k)
    cost[rows_i[ok], idx[ok]] = dist[ok]
    rows, cols = linear_sum_assignment(cost)
    ok = cost[rows, cols] <= max_distance
    out[rows[ok]] = cols[ok]
    return out


def match_detections(
    truth: pd.DataFrame, detections: pd.DataFrame, max_distance: float = 2.0
) -> tuple[DetectionScore, pd.DataFrame]:
    """Match detections to true positions frame by frame (one to one, closest first).

    Parameters
    ----------
    truth : DataFrame
        Columns particle, frame, x, y, z (µm).
    detections : DataFrame
        Columns frame, x, y, z (µm), optionally particle (the track).
    max_distance : float
        Largest distance of a match, µm.

    Returns
    -------
    score : DetectionScore
    matches : DataFrame
        One row per true position: particle, frame, ``detection`` (row label in
        ``detections``, −1 if unmatched) and ``track`` (the detection's particle, −1).
    """
    rows = []
    errs = []
    n_det = len(detections)
    by_frame = dict(tuple(detections.groupby("frame")))
    for f, tf in truth.groupby("frame"):
        df = by_frame.get(f)
        tp_ = tf[list(POS)].to_numpy()
        if df is None:
            idx = np.full(len(tf), -1)
            labels = np.zeros(0, dtype=np.int64)
        else:
            idx = _match(tp_, df[list(POS)].to_numpy(), max_distance)
            labels = df.index.to_numpy()
            ok = idx >= 0
            errs.append(df[list(POS)].to_numpy()[idx[ok]] - tp_[ok])
        det = np.where(idx >= 0, labels[np.maximum(idx, 0)] if len(labels) else -1, -1)
        if df is not None and "particle" in df:
            parts = df["particle"].to_numpy()
            track = np.where(idx >= 0, parts[np.maximum(idx, 0)], -1)
        else:
            track = np.full(len(tf), -1)
        rows.append(
            pd.DataFrame(
                {
                    "particle": tf["particle"].to_numpy(),
                    "frame": f,
                    "detection": det,
                    "track": track,
                }
            )
        )
    matches = pd.concat(rows, ignore_index=True)
    n_true = len(matches)
    n_matched = int((matches["detection"] >= 0).sum())
    e = np.concatenate(errs) if errs else np.zeros((0, 3))
    rms = tuple(float(v) for v in np.sqrt(np.mean(e**2, axis=0))) if len(e) else (np.nan,) * 3
    score = DetectionScore(
        n_true=n_true,
        n_detected=n_det,
        n_matched=n_matched,
        recall=n_matched / n_true if n_true else float("nan"),
        precision=n_matched / n_det if n_det else float("nan"),
        rms_error=rms,  # type: ignore[arg-type]
        max_distance=float(max_distance),
    )
    return score, matches


def link_recovery(matches: pd.DataFrame) -> float:
    """Share of the true frame-to-frame links kept in the tracks.

    A true link (a nucleus in frames f and f + 1) is kept when both of its detections are
    matched and belong to the same track. ``matches`` is the table of
    :func:`match_detections` computed with linked detections (a ``particle`` column).
    """
    m = matches.sort_values(["particle", "frame"])
    same_cell = (m["particle"].to_numpy()[1:] == m["particle"].to_numpy()[:-1]) & (
        np.diff(m["frame"].to_numpy()) == 1
    )
    track = m["track"].to_numpy()
    kept = same_cell & (track[1:] >= 0) & (track[1:] == track[:-1])
    n = int(same_cell.sum())
    return float(kept.sum() / n) if n else float("nan")
