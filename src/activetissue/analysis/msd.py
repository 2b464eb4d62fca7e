"""Mean squared displacement and its fourth moment, averaged over time origins and cells.

Definition (pooled pairs)
-------------------------
For a lag of k frames, ``MSD(k)`` is the mean of ``|r_i(t + k) − r_i(t)|²`` over every cell i
and every time origin t at which the cell is detected in both frames t and t + k;
``msd4(k)`` is the same mean of ``|Δr|⁴`` and ``n_pairs(k)`` the number of such pairs. Cells
with longer tracks therefore weigh more, in proportion to the pairs they contribute. Missing
frames (gaps) simply contribute no pairs.

Algorithm
---------
With a presence mask ``m(t)`` and positions ``x(t)`` set to zero where missing, every sum
over pairs is a correlation ``Σ_t f(t) g(t + k)`` of products of ``m``, ``q = |x|²`` and the
coordinates, e.g. ``Σ m m' (q + q') − 2 Σ_d x_d x_d'`` for ``|Δr|²`` and the expansion of
``(|a|² + |b|² − 2 a·b)²`` for ``|Δr|⁴``. All correlations are computed with zero-padded real
FFTs along the time axis, in batches of tracks: per track the transforms of x_d, q·x_d and
x_d·x_e (d ≤ e; the transform of q is the sum of the diagonal ones), 12 in 3D, plus those of
m and q² for a track with gaps (14); for a gap-free track the mask terms are cumulative sums
instead. The spectra are summed over tracks before the single inverse transform, so the cost
is O(n_tracks · n_frames · log n_frames). Each track is first shifted by its mean
position (displacements do not change) so that the expansion loses no precision to large
absolute coordinates. Everything is float64.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import pandas as pd
import scipy.fft

from activetissue.analysis.dynamics import non_gaussian_parameter
from activetissue.errors import UserError


@dataclass(frozen=True)
class PerTrackSums:
    """Per-track pair sums, for resampling cells (bootstrap).

    Attributes
    ----------
    n_pairs : ndarray (n_tracks, n_lags), int64
        Number of displacement pairs of each track at each lag.
    sum2 : ndarray (n_tracks, n_lags), float64
        Σ |Δr|² over each track's pairs, in length².
    sum4 : ndarray (n_tracks, n_lags), float64
        Σ |Δr|⁴ over each track's pairs, in length⁴.
    """

    n_pairs: np.ndarray
    sum2: np.ndarray
    sum4: np.ndarray


@dataclass(frozen=True)
class MSDResult:
    """MSD, fourth moment and pair counts for lags 0 … n_lags − 1 frames.

    Attributes
    ----------
    lag : ndarray (n_lags,)
        Lag time in the time unit of ``frame_interval``.
    lag_frames : ndarray (n_lags,), int64
    msd : ndarray (n_lags,)
        ⟨|Δr|²⟩ in length² (NaN where no pair exists).
    msd4 : ndarray (n_lags,)
        ⟨|Δr|⁴⟩ in length⁴.
    n_pairs : ndarray (n_lags,), int64
    dim : int
        Spatial dimension.
    per_track : PerTrackSums or None
    """

    lag: np.ndarray
    lag_frames: np.ndarray
    msd: np.ndarray
    msd4: np.ndarray
    n_pairs: np.ndarray
    dim: int
    per_track: PerTrackSums | None = None

    @property
    def alpha2(self) -> np.ndarray:
        """Non-Gaussian parameter α₂ at each lag (dimensionless)."""
        return non_gaussian_parameter(self.msd, self.msd4, self.dim)

    def to_frame(self) -> pd.DataFrame:
        """Columns lag, lag_frames, msd, msd4, alpha2, n_pairs."""
        return pd.DataFrame(
            {
                "lag": self.lag,
                "lag_frames": self.lag_frames,
                "msd": self.msd,
                "msd4": self.msd4,
                "alpha2": self.alpha2,
                "n_pairs": self.n_pairs,
            }
        )


def _as_tracks(positions: np.ndarray) -> np.ndarray:
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim == 2:  # (n_tracks, n_frames): one dimension
        pos = pos[..., None]
    if pos.ndim != 3:
        raise UserError(f"positions must have shape (n_tracks, n_frames, dim), got {pos.shape}")
    return pos


def subtract_drift(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Remove the centre-of-mass drift of a group of tracks.

    The drift between frames t and t + 1 is the mean displacement of the cells detected in
    both frames; the drift path is its cumulative sum from zero at the first frame, and it is
    subtracted from every position of the frame. Using displacements of cells present in both
    frames (rather than the centroid of each frame) keeps cells that appear or vanish (gaps,
    track ends) from faking a jump of the centre of mass. A frame pair with no common cell
    contributes no drift.

    Parameters
    ----------
    positions : ndarray (n_tracks, n_frames, dim)
        NaN where a track has no detection.

    Returns
    -------
    corrected : ndarray (n_tracks, n_frames, dim)
    drift : ndarray (n_frames, dim)
        The drift path that was subtracted, in the length unit of ``positions``.
    """
    pos = _as_tracks(positions)
    drift = _drift_path(pos)
    return pos - drift[None], drift


def _drift_path(pos: np.ndarray) -> np.ndarray:
    step_sum, count = _drift_steps(pos)
    mean_step = step_sum / np.maximum(count, 1)[:, None]
    return np.concatenate([np.zeros((1, pos.shape[2])), np.cumsum(mean_step, axis=0)])


@numba.njit(cache=True)
def _drift_steps(pos):  # pragma: no cover - compiled
    """Sum and number of the displacements between consecutive frames, per frame pair."""
    n, t, d = pos.shape
    total = np.zeros((max(t - 1, 0), d))
    count = np.zeros(max(t - 1, 0))
    for i in range(n):
        for k in range(t - 1):
            if np.isfinite(pos[i, k, 0]) and np.isfinite(pos[i, k + 1, 0]):
                count[k] += 1.0
                for a in range(d):
                    total[k, a] += pos[i, k + 1, a] - pos[i, k, a]
    return total, count


def _kabsch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation R minimising Σ |(b − b̄) − R (a − ā)|² (rows are points)."""
    h = (a - a.mean(axis=0)).T @ (b - b.mean(axis=0))
    u, _, vt = np.linalg.svd(h)
    fix = np.ones(len(h))
    fix[-1] = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    return vt.T @ (fix[:, None] * u.T)


def subtract_rotation(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Remove the rigid motion (rotation and translation) of a group of tracks.

    Between consecutive frames, the best rigid motion of the cells detected in both frames is
    found by the Kabsch fit (least squares about their centroids); the motions are composed
    from the first frame, and each frame is mapped back by the inverse of the composed motion.
    This also removes the centre-of-mass drift, in the same way as :func:`subtract_drift`. A
    frame pair with fewer than ``dim`` common cells contributes its centroid shift only.

    Parameters
    ----------
    positions : ndarray (n_tracks, n_frames, dim)
        NaN where a track has no detection; ``dim`` 2 or 3.

    Returns
    -------
    corrected : ndarray (n_tracks, n_frames, dim)
        Positions in the co-rotating frame, centred on the first frame's centroid.
    rotations : ndarray (n_frames, dim, dim)
        Composed rotation of each frame relative to the first.
    translations : ndarray (n_frames, dim)
        Composed translation: ``x ≈ rotations[t] @ y + translations[t]``.
    """
    pos = _as_tracks(positions)
    _, t, d = pos.shape
    present = np.isfinite(pos[..., 0])
    rot = np.empty((t, d, d))
    trans = np.empty((t, d))
    rot[0] = np.eye(d)
    first = pos[present[:, 0], 0]
    trans[0] = first.mean(axis=0) if len(first) else 0.0
    for k in range(t - 1):
        common = present[:, k] & present[:, k + 1]
        a, b = pos[common, k], pos[common, k + 1]
        if len(a) == 0:
            r, ca, cb = np.eye(d), trans[k], trans[k]
        else:
            ca, cb = a.mean(axis=0), b.mean(axis=0)
            r = _kabsch(a, b) if len(a) >= d and d > 1 else np.eye(d)
        # x_{k+1} = r (x_k − ca) + cb: compose with x_k = rot[k] y + trans[k].
        rot[k + 1] = r @ rot[k]
        trans[k + 1] = cb + r @ (trans[k] - ca)
    corrected = np.einsum("ntd,tde->nte", pos - trans[None], rot)
    return corrected, rot, trans


def _n_signals(d: int, gapped: bool) -> int:
    # x_d, |x|² x_d, x_d x_e (d ≤ e); tracks with gaps also need the mask and |x|⁴.
    return 2 * d + d * (d + 1) // 2 + (2 if gapped else 0)


@numba.njit(cache=True)
def _fill_signals(block, offset, idx, gapped, buf, qbuf):  # pragma: no cover - compiled
    """Write the signals of tracks ``block[idx] − offset`` into the zero-padded FFT buffer.

    ``offset`` (n_frames, dim) is the drift path to subtract (zeros for none).
    """
    d = block.shape[2]
    n_frames = block.shape[1]
    o = 2 if gapped else 0
    for j in range(len(idx)):
        i = idx[j]
        mean = np.zeros(d)
        count = 0
        for t in range(n_frames):
            if np.isfinite(block[i, t, 0]):
                count += 1
                for a in range(d):
                    mean[a] += block[i, t, a] - offset[t, a]
        for a in range(d):
            mean[a] /= max(count, 1)
        # Coordinates and |x|² first, then one signal row at a time (sequential writes).
        for t in range(n_frames):
            q = 0.0
            if np.isfinite(block[i, t, 0]):
                for a in range(d):
                    v = block[i, t, a] - offset[t, a] - mean[a]
                    buf[o + a, j, t] = v
                    q += v * v
            else:
                for a in range(d):
                    buf[o + a, j, t] = 0.0
            qbuf[j, t] = q
        for a in range(d):
            for t in range(n_frames):
                v = buf[o + a, j, t]
                buf[o + d + a, j, t] = qbuf[j, t] * v
                buf[o + 2 * d + a, j, t] = v * v
        k = o + 3 * d
        for a in range(d):
            for b in range(a + 1, d):
                for t in range(n_frames):
                    buf[k, j, t] = buf[o + a, j, t] * buf[o + b, j, t]
                k += 1
        if gapped:
            for t in range(n_frames):
                buf[0, j, t] = 1.0 if np.isfinite(block[i, t, 0]) else 0.0
                buf[1, j, t] = qbuf[j, t] * qbuf[j, t]


@numba.njit(cache=True)
def _combine_spectra(f, d, gapped, per_track, out):  # pragma: no cover - compiled
    """Spectra of n_pairs, Σ|Δr|² and Σ|Δr|⁴ from the signals' transforms.

    |Δr|² = |a|² + |b|² − 2 a·b and |Δr|⁴ = (|a|² + |b|² − 2 a·b)² expanded into
    correlations; each correlation's transform is conj(F_f) F_g, symmetrised (lags ±k) to
    2 Re(conj(F_f) F_g). ``out`` is (3, c, n_freq) per track or (3, 1, n_freq) summed.
    """
    o = 2 if gapped else 0
    n_sig, c, n_freq = f.shape
    for i in range(c):
        row = i if per_track else 0
        for k in range(n_freq):
            s2 = 0.0
            s4 = 0.0
            qr = 0.0
            qi = 0.0
            for a in range(d):
                x = f[o + a, i, k]
                qx = f[o + d + a, i, k]
                p = f[o + 2 * d + a, i, k]
                qr += p.real  # transform of |x|² = Σ_d transform of x_d²
                qi += p.imag
                s2 -= 2.0 * (x.real * x.real + x.imag * x.imag)
                s4 += 4.0 * (p.real * p.real + p.imag * p.imag)
                s4 -= 8.0 * (x.real * qx.real + x.imag * qx.imag)
            for s in range(o + 3 * d, n_sig):
                p = f[s, i, k]
                s4 += 8.0 * (p.real * p.real + p.imag * p.imag)
            s4 += 2.0 * (qr * qr + qi * qi)
            if gapped:
                m = f[0, i, k]
                q2 = f[1, i, k]
                out[0, row, k] += m.real * m.real + m.imag * m.imag
                s2 += 2.0 * (m.real * qr + m.imag * qi)
                s4 += 2.0 * (m.real * q2.real + m.imag * q2.imag)
            out[1, row, k] += s2
            out[2, row, k] += s4


@numba.njit(cache=True)
def _box_terms(qbuf, first, length, per_track, out):  # pragma: no cover - compiled
    """Mask terms of gap-free tracks, by cumulative sums instead of FFTs.

    For a track present on frames [s, s + n), Σ_t m m' (q + q') at lag k is the sum of q
    over [s + k, s + n) plus over [s, s + n − k); likewise for q². ``out`` is
    (3, c, n_lags) per track or (3, 1, n_lags) summed.
    """
    n_lags = out.shape[2]
    for j in range(qbuf.shape[0]):
        row = j if per_track else 0
        s = first[j]
        n = length[j]
        c1 = np.zeros(n + 1)
        c2 = np.zeros(n + 1)
        for t in range(n):
            q = qbuf[j, s + t]
            c1[t + 1] = c1[t] + q
            c2[t + 1] = c2[t] + q * q
        for k in range(min(n, n_lags)):
            out[0, row, k] += n - k
            out[1, row, k] += (c1[n] - c1[k]) + c1[n - k]
            out[2, row, k] += (c2[n] - c2[k]) + c2[n - k]


def mean_squared_displacement(
    positions: np.ndarray,
    frame_interval: float = 1.0,
    *,
    max_lag: int | None = None,
    remove_drift: bool = True,
    remove_rotation: bool = False,
    per_track: bool = False,
    chunk_size: int | None = None,
    workers: int = -1,
) -> MSDResult:
    """MSD ⟨|Δr|²⟩, fourth moment ⟨|Δr|⁴⟩ and pair counts for every lag, by FFT.

    Parameters
    ----------
    positions : ndarray (n_tracks, n_frames, dim) or (n_tracks, n_frames)
        Positions in any length unit, NaN where a track has no detection (gaps allowed).
        Frames are evenly spaced by ``frame_interval``.
    frame_interval : float
        Time between frames; lags come out in its unit.
    max_lag : int, optional
        Largest lag in frames (default: every lag, ``n_frames − 1``).
    remove_drift : bool
        Subtract the centre-of-mass drift first (:func:`subtract_drift`).
    remove_rotation : bool
        Subtract the rigid rotation and drift first (:func:`subtract_rotation`).
    per_track : bool
        Also return the per-track pair sums (for a bootstrap over cells).
    chunk_size : int, optional
        Tracks per FFT batch; by default as many as keep the batch's signals near 2 MB (so
        they stay in cache), between 4 and 64.
    workers : int
        Threads for the FFTs (scipy.fft convention, −1 = all CPUs).

    Returns
    -------
    MSDResult
        MSD in length², msd4 in length⁴; see the module notes for the definition.
    """
    pos = _as_tracks(positions)
    if remove_rotation:
        pos = subtract_rotation(pos)[0]
    n, t, d = pos.shape
    if t == 0 or n == 0:
        raise UserError("no positions to compute an MSD from")
    # The drift path is subtracted while filling the FFT buffers (no copy of the input).
    offset = _drift_path(pos) if remove_drift and not remove_rotation else np.zeros((t, d))
    n_lags = t if max_lag is None else int(min(max(max_lag, 0) + 1, t))
    # Linear (not circular) correlation up to lag n_lags − 1 needs L ≥ t + n_lags − 1.
    length = scipy.fft.next_fast_len(t + n_lags - 1, real=True)
    n_freq = length // 2 + 1

    present = np.isfinite(pos[..., 0])
    count = present.sum(axis=1)
    first = np.argmax(present, axis=1)
    last = t - 1 - np.argmax(present[:, ::-1], axis=1)
    # Gap-free tracks get their mask terms from cumulative sums (three fewer FFTs each).
    contiguous = (count > 0) & (count == last - first + 1)
    groups = [
        (np.flatnonzero(contiguous), False),
        (np.flatnonzero(~contiguous & (count > 0)), True),
    ]

    spec = np.zeros((3, 1, n_freq))  # summed spectra of n_pairs, Σ|Δr|², Σ|Δr|⁴
    box = np.zeros((3, 1, n_lags))  # summed lag-domain terms of gap-free tracks
    if per_track:
        tracks_out = np.zeros((3, n, n_lags))
    for members, gapped in groups:
        if len(members) == 0:
            continue
        n_sig = _n_signals(d, gapped)
        chunk = chunk_size or int(np.clip(2e6 / (n_sig * length * 8), 4, 64))
        c_max = min(chunk, len(members))
        buf = np.zeros((n_sig, c_max, length))  # zero padding beyond t stays zero
        qbuf = np.empty((c_max, t))
        for j0 in range(0, len(members), chunk):
            idx = members[j0 : j0 + chunk]
            c = len(idx)
            _fill_signals(pos, offset, idx, gapped, buf, qbuf)
            f = scipy.fft.rfft(buf[:, :c], axis=-1, workers=workers)
            if per_track:
                part = np.zeros((3, c, n_freq))
                _combine_spectra(f, d, gapped, True, part)
                back = scipy.fft.irfft(part, n=length, axis=-1, workers=workers)
                back = np.ascontiguousarray(back[..., :n_lags])  # one layout: one compilation
                if not gapped:
                    _box_terms(qbuf[:c], first[idx], count[idx], True, back)
                tracks_out[:, idx] = back
            else:
                _combine_spectra(f, d, gapped, False, spec)
                if not gapped:
                    _box_terms(qbuf[:c], first[idx], count[idx], False, box)
    if per_track:
        totals = tracks_out.sum(axis=1)
    else:
        totals = scipy.fft.irfft(spec[:, 0], n=length, axis=-1)[:, :n_lags] + box[:, 0]
    n_pairs = np.rint(totals[0]).astype(np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        msd = np.where(n_pairs > 0, totals[1] / n_pairs, np.nan)
        msd4 = np.where(n_pairs > 0, totals[2] / n_pairs, np.nan)
    msd[0] = msd4[0] = 0.0 if n_pairs[0] > 0 else np.nan  # exact zero, not FFT round-off
    lag_frames = np.arange(n_lags, dtype=np.int64)
    sums = None
    if per_track:
        tracks_out[1:, :, 0] = 0.0
        sums = PerTrackSums(np.rint(tracks_out[0]).astype(np.int64), tracks_out[1], tracks_out[2])
    return MSDResult(
        lag=lag_frames * float(frame_interval),
        lag_frames=lag_frames,
        msd=msd,
        msd4=msd4,
        n_pairs=n_pairs,
        dim=d,
        per_track=sums,
    )
