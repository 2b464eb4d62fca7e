"""Synthetic microscopy of nuclei: cell positions (µm) to a uint16 4D stack (T, Z, Y, X).

Each nucleus is a 3D Gaussian blob whose widths combine the nucleus itself and an
anisotropic point-spread function, σ_axis² = σ_nucleus² + σ_psf,axis², averaged over the
extent of each voxel (a 4 µm z-section integrates 4 µm of the blob). The camera model:

    counts = offset + gain · (Poisson(background + signal) + Normal(0, read_noise))

in photons, clipped to uint16. The peak signal of a nucleus centred in a voxel is
``snr · sqrt(background + read_noise²)``: the SNR is the peak contrast over the noise of
the background. Optional effects: a spread of nuclear brightness (log-normal, fixed per
nucleus), bleaching (a fraction of the signal lost per frame), and attenuation with depth
(the signal of plane z multiplied by exp(−z / attenuation_length)).

Coordinates follow trackpy: the centre of voxel (z, y, x) = (0, 0, 0) is the origin, so a
position p (µm) lies at voxel p / voxel_size. Every random draw comes from a numpy
Generator seeded with ``seed`` (the noise of frame k from ``[seed, k]``), so a frame looks
the same whichever subset of frames is rendered.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy.special import erf

from activetissue.errors import UserError

UINT16_MAX = 65535


@dataclass(frozen=True)
class RenderSettings:
    """How a movie is rendered (all lengths in µm, intensities in photons).

    Attributes
    ----------
    voxel_size : (float, float, float)
        Voxel size (x, y, z), µm. The paper's: (0.86, 0.86, 4).
    nucleus_sigma : float
        Standard deviation of a nucleus's Gaussian profile, µm (2 µm: FWHM 4.7 µm).
    psf_sigma : (float, float, float)
        Standard deviation of the point-spread function (x, y, z), µm.
    snr : float
        Peak signal of a nucleus over the background noise, sqrt(background + read_noise²).
    background : float
        Background per voxel, photons.
    read_noise : float
        Camera read noise, photons (standard deviation).
    gain : float
        Counts per photon.
    offset : float
        Camera offset, counts.
    brightness_spread : float
        Log-normal spread (standard deviation of log brightness) between nuclei.
    bleaching : float
        Fraction of the signal lost per frame (0 ≤ bleaching < 1).
    attenuation_length : float or None
        Depth over which the signal falls by e, µm from the first plane (None: none).
    """

    voxel_size: tuple[float, float, float] = (0.86, 0.86, 4.0)
    nucleus_sigma: float = 2.0
    psf_sigma: tuple[float, float, float] = (0.25, 0.25, 1.2)
    snr: float = 10.0
    background: float = 100.0
    read_noise: float = 5.0
    gain: float = 1.0
    offset: float = 100.0
    brightness_spread: float = 0.15
    bleaching: float = 0.0
    attenuation_length: float | None = None

    def __post_init__(self) -> None:
        vox = tuple(float(v) for v in self.voxel_size)
        psf = tuple(float(v) for v in self.psf_sigma)
        if len(vox) != 3 or not all(math.isfinite(v) and v > 0 for v in vox):
            raise UserError(f"voxel_size={self.voxel_size!r}: expected three positive µm")
        if len(psf) != 3 or not all(math.isfinite(v) and v >= 0 for v in psf):
            raise UserError(f"psf_sigma={self.psf_sigma!r}: expected three non-negative µm")
        object.__setattr__(self, "voxel_size", vox)
        object.__setattr__(self, "psf_sigma", psf)
        checks = {
            "nucleus_sigma": self.nucleus_sigma > 0,
            "snr": self.snr > 0,
            "background": self.background >= 0,
            "read_noise": self.read_noise >= 0,
            "gain": self.gain > 0,
            "offset": 0 <= self.offset < UINT16_MAX,
            "brightness_spread": self.brightness_spread >= 0,
            "bleaching": 0 <= self.bleaching < 1,
        }
        for name, ok in checks.items():
            value = getattr(self, name)
            if not (math.isfinite(value) and ok):
                raise UserError(f"{name}={value!r}: out of range")
        if self.attenuation_length is not None and not self.attenuation_length > 0:
            raise UserError(f"attenuation_length={self.attenuation_length!r}: must be > 0")
        if self.background + self.read_noise**2 <= 0:
            raise UserError("background and read_noise are both 0: the SNR is undefined")

    @property
    def sigma(self) -> tuple[float, float, float]:
        """Width (x, y, z) of a nucleus in the image, µm: nucleus and PSF combined."""
        return tuple(math.hypot(self.nucleus_sigma, p) for p in self.psf_sigma)  # type: ignore[return-value]

    @property
    def noise(self) -> float:
        """Noise of the background, photons: sqrt(background + read_noise²)."""
        return math.sqrt(self.background + self.read_noise**2)

    @property
    def peak(self) -> float:
        """Peak signal of a nucleus centred in a voxel, photons (snr × noise)."""
        return self.snr * self.noise

    def as_dict(self) -> dict[str, object]:
        out = asdict(self)
        out["sigma_um"] = list(self.sigma)
        out["peak_photons"] = self.peak
        out["noise_photons"] = self.noise
        return out


def _voxel_profile(offsets: np.ndarray, sigma: float, voxel: float) -> np.ndarray:
    """Mean of exp(−u²/2σ²) over voxels of width ``voxel`` centred at ``offsets`` (µm)."""
    s = math.sqrt(2.0) * sigma
    hi = erf((offsets + 0.5 * voxel) / s)
    lo = erf((offsets - 0.5 * voxel) / s)
    return (hi - lo) * (math.sqrt(math.pi) * sigma / (2.0 * voxel))


def fit_volume(
    positions: np.ndarray,
    voxel_size: Sequence[float],
    margin: float,
    shape: Sequence[int] | None = None,
) -> tuple[np.ndarray, tuple[int, int, int], np.ndarray]:
    """Place positions (µm) in a stack: shift them inside it and choose its shape.

    Parameters
    ----------
    positions : ndarray, shape (frames, N, 3)
        Positions (x, y, z) in µm, any origin.
    voxel_size : (float, float, float)
        Voxel size (x, y, z), µm.
    margin : float
        Space kept between the outermost position and the stack's faces, µm.
    shape : (int, int, int), optional
        Stack shape (Z, Y, X). Default: the bounding box of every frame plus ``margin``.
        When given, the positions' bounding box is centred in it.

    Returns
    -------
    shifted : ndarray, shape (frames, N, 3)
        Positions in the stack's coordinates (µm; voxel (0, 0, 0) centred at the origin).
    shape : (int, int, int)
        Stack shape (Z, Y, X).
    offset : ndarray, shape (3,)
        What was added to the positions (x, y, z), µm.
    """
    pos = np.asarray(positions, dtype=np.float64)
    vox = np.asarray(voxel_size, dtype=np.float64)
    lo = np.nanmin(pos.reshape(-1, 3), axis=0)
    hi = np.nanmax(pos.reshape(-1, 3), axis=0)
    if shape is None:
        n_xyz = np.ceil((hi - lo + 2.0 * margin) / vox).astype(int) + 1
        offset = margin - lo
    else:
        if len(shape) != 3 or min(shape) < 1:
            raise UserError(f"shape={tuple(shape)!r}: expected three positive sizes (Z, Y, X)")
        n_xyz = np.array(shape[::-1], dtype=int)
        centre_stack = 0.5 * (n_xyz - 1) * vox
        offset = centre_stack - 0.5 * (lo + hi)
    return pos + offset, (int(n_xyz[2]), int(n_xyz[1]), int(n_xyz[0])), offset


def brightness_factors(n: int, spread: float, seed: int) -> np.ndarray:
    """Per-nucleus brightness, log-normal with mean 1 (fixed over the movie)."""
    rng = np.random.default_rng([seed, 2**31 - 1])  # a stream apart from every frame's
    if spread <= 0:
        return np.ones(n)
    return rng.lognormal(mean=-0.5 * spread**2, sigma=spread, size=n)


def render_signal(
    positions: np.ndarray,
    shape: Sequence[int],
    settings: RenderSettings,
    brightness: np.ndarray | None = None,
) -> np.ndarray:
    """Expected signal (photons, float32, shape (Z, Y, X)) of nuclei at ``positions``.

    Parameters
    ----------
    positions : ndarray, shape (N, 3)
        Nucleus centres (x, y, z) in the stack's coordinates, µm; NaN rows are skipped.
    shape : (int, int, int)
        Stack shape (Z, Y, X).
    settings : RenderSettings
    brightness : ndarray, shape (N,), optional
        Relative brightness of each nucleus (default 1).
    """
    nz, ny, nx = (int(s) for s in shape)
    out = np.zeros((nz, ny, nx), dtype=np.float32)
    vox = settings.voxel_size
    sig = settings.sigma
    # Normalise so that a nucleus centred in a voxel peaks at exactly ``peak`` photons.
    norm = [float(_voxel_profile(np.zeros(1), s, v)[0]) for s, v in zip(sig, vox, strict=True)]
    half = [max(1, math.ceil(4.0 * s / v)) for s, v in zip(sig, vox, strict=True)]
    pos = np.asarray(positions, dtype=np.float64)
    amp = settings.peak * (np.ones(len(pos)) if brightness is None else np.asarray(brightness))
    n_axes = (nx, ny, nz)
    for p, a in zip(pos, amp, strict=True):
        if not np.all(np.isfinite(p)):
            continue
        centre = p / np.asarray(vox)
        profiles = []
        ranges = []
        for axis in range(3):
            c = int(round(centre[axis]))
            i0, i1 = max(c - half[axis], 0), min(c + half[axis] + 1, n_axes[axis])
            if i0 >= i1:
                break
            idx = np.arange(i0, i1)
            prof = _voxel_profile(idx * vox[axis] - p[axis], sig[axis], vox[axis]) / norm[axis]
            profiles.append(prof)
            ranges.append(slice(i0, i1))
        if len(profiles) < 3:
            continue  # outside the stack
        fx, fy, fz = profiles
        block = (a * fz[:, None, None] * fy[None, :, None] * fx[None, None, :]).astype(np.float32)
        out[ranges[2], ranges[1], ranges[0]] += block
    return out


def iter_render(
    positions: np.ndarray,
    shape: Sequence[int],
    settings: RenderSettings,
    *,
    seed: int,
    frames: Sequence[int] | None = None,
) -> Iterator[np.ndarray]:
    """Yield the rendered frames (uint16, (Z, Y, X)) one at a time.

    Parameters
    ----------
    positions : ndarray, shape (n_frames, N, 3)
        Nucleus centres (x, y, z) in µm in the stack's coordinates (see :func:`fit_volume`).
    shape : (int, int, int)
        Stack shape (Z, Y, X).
    settings : RenderSettings
    seed : int
        Seed of the brightness spread and of the noise.
    frames : sequence of int, optional
        Which frames of ``positions`` to render, in order (default: all). Bleaching counts
        frames of ``positions`` (frame k keeps (1 − bleaching)^k of its signal).
    """
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 3 or pos.shape[2] != 3:
        raise UserError(f"positions: expected shape (frames, N, 3), got {pos.shape}")
    if len(shape) != 3 or min(int(s) for s in shape) < 1:
        raise UserError(f"shape={tuple(shape)!r}: expected three positive sizes (Z, Y, X)")
    picks = list(range(pos.shape[0])) if frames is None else [int(k) for k in frames]
    for k in picks:
        if not 0 <= k < pos.shape[0]:
            raise UserError(f"frames: frame {k} out of range (0..{pos.shape[0] - 1})")
    bright = brightness_factors(pos.shape[1], settings.brightness_spread, seed)
    nz = int(shape[0])
    depth = np.ones(nz, dtype=np.float32)
    if settings.attenuation_length is not None:
        z_um = np.arange(nz) * settings.voxel_size[2]
        depth = np.exp(-z_um / settings.attenuation_length).astype(np.float32)
    for k in picks:
        rng = np.random.default_rng([seed, k])
        signal = render_signal(pos[k], shape, settings, bright)
        signal *= depth[:, None, None] * np.float32((1.0 - settings.bleaching) ** k)
        photons = rng.poisson(signal + np.float32(settings.background)).astype(np.float32)
        if settings.read_noise > 0:
            photons += rng.normal(0.0, settings.read_noise, size=photons.shape).astype(np.float32)
        counts = np.rint(settings.offset + settings.gain * photons)
        yield np.clip(counts, 0, UINT16_MAX).astype(np.uint16)


def render_stack(
    positions: np.ndarray,
    shape: Sequence[int],
    settings: RenderSettings,
    *,
    seed: int,
    frames: Sequence[int] | None = None,
) -> np.ndarray:
    """Render nuclei at ``positions`` (µm) into a uint16 stack (T, Z, Y, X).

    See :func:`iter_render` for the parameters; this collects its frames into one array.

    Examples
    --------
    >>> pos = np.array([[[10.0, 10.0, 8.0]]])           # one frame, one nucleus, µm
    >>> stack = render_stack(pos, (5, 24, 24), RenderSettings(), seed=0)
    >>> stack.shape, stack.dtype
    ((1, 5, 24, 24), dtype('uint16'))
    """
    return np.stack(list(iter_render(positions, shape, settings, seed=seed, frames=frames)))
