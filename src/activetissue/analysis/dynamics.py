"""Glassy-dynamics observables of an MSD: α(t), D, the non-Gaussian parameter, t_c and τ*.

All functions take plain arrays; lags are in any time unit T and MSDs in length² L², and the
results come out in those units (D in L²/T). In simulation units T = τ and L = R.

Paper's estimators (Schötz et al. 2013, SI "Calibrating the model")
-------------------------------------------------------------------
* α(t) = d log MSD / d log t (:func:`local_slope`).
* α and D: over the window of lags whose MSD ranks between the 80 % and 90 % largest, the
  mean of α(t) and of (1/(2d))·dMSD/dt (:func:`window_estimates`). "Ranks between the 80 %
  and 90 % largest" is read as: sort the MSD values of all lags > 0 in increasing order and
  keep those whose rank fraction lies in [0.8, 0.9), i.e. "10 % of the data points"; for a
  monotone MSD these are the lags between 80 % and 90 % of the longest lag.
* t_c: lag of the maximum of α₂(t) at lags ≥ ``min_lag`` (:func:`crossover_time`).
* τ* = D t_c / R² (:func:`tau_star`).

The diffusive estimator (the default, :func:`diffusive_estimate`)
-----------------------------------------------------------------
On a run of length T the paper's window lies at lags 0.8–0.9 T, where each cell contributes
fewer than two independent displacements and every time origin lies in the first fifth of the
run: a droplet that still relaxes there (its size or shape drifting after preparation) or a
slow collective deformation adds a displacement that grows faster than diffusion, the local
slope climbs above 1 and D comes out too large, by an amount that shrinks as the run grows.
The diffusive estimator reads D where the MSD is diffusive and well sampled instead:

* lags from ``max(min_lag_tc · t_c, the first lag with MSD ≥ min_msd · R²)`` (beyond the
  cage escape, and after the cells have moved a cell radius, below which the paper finds α
  unreliable) up to ``max_lag_fraction · T`` (by default T/3: at least three independent
  displacements per cell, origins spread over two thirds of the run), ``max_lag_tc · t_c``
  if given, or the first lag where the MSD reaches ``max_msd_rg`` times the aggregate's
  squared radius of gyration R_g² (by default R_g²/10, a displacement of a third of R_g:
  beyond it the aggregate's finite size bends the MSD over, towards its plateau of about
  2 R_g²), whichever comes first;
* D from the least-squares line MSD = 2 d D t + c over those lags (the intercept absorbs the
  cage plateau), α from the least-squares slope of log MSD against log t over the same lags;
* "not resolved" — with the apparent D at the window's end, MSD/(2 d t), as an upper bound
  (it is one wherever the MSD grows sub-diffusively towards its diffusive line) — when t_c is
  not resolved (no cage escape in the data; where α₂ stays below :data:`NO_CAGE_ALPHA2` up to
  the window's end the displacements are Gaussian, there is no cage, and the window starts at
  the MSD bound alone), when the MSD stays below ``min_msd`` · R² up to
  the window's end, or when the window spans less than a factor ``min_span`` in lag (the run
  is too short; the reason says how long it must be).

Also offered: :func:`fit_diffusion` (a least-squares line over any window) and bootstrap
uncertainties of all of these from resampling cells with replacement
(:func:`bootstrap_over_cells`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from activetissue.analysis.glassy_options import (
    DIFFUSIVE_WINDOW,
    ESTIMATORS,
    PAPER_WINDOW,
    GlassyOptions,
)
from activetissue.errors import UserError

FIT_WINDOW = (0.5, 0.9)
"""Default rank fractions of :func:`fit_diffusion` when no lag range is given."""
NO_CAGE_ALPHA2 = 0.05
"""Where α₂ stays below this up to the diffusive window's end the displacements are Gaussian
(no caging): the window then does not wait for a crossover time."""


@dataclass(frozen=True)
class DiffusiveWindow:
    """Where the diffusive estimator reads D and α (:func:`diffusive_estimate`).

    Attributes
    ----------
    min_lag_tc : float
        The window starts at least this many crossover times t_c in (default 3: beyond the
        cage escape).
    min_msd : float
        ... and where the MSD has reached this many squared cell radii (default 1: the cells
        have moved one radius). Ignored when no cell radius is known.
    max_lag_fraction : float
        The window ends at this fraction of the longest lag T (default 1/3: three
        independent displacements per cell).
    max_lag_tc : float or None
        ... or at this many t_c, if earlier (to compare runs of different lengths over the
        same window in units of t_c); None: no such bound.
    max_msd_rg : float or None
        ... or where the MSD reaches this many times the aggregate's squared radius of
        gyration (default 0.1), if earlier; None: no such bound.
    min_span : float
        Fewest factor between the window's last and first lag (default 1.5); a shorter
        window means the run is too short (or the aggregate too small for its cells'
        mobility), and D is not resolved.
    """

    min_lag_tc: float = DIFFUSIVE_WINDOW["min_lag_tc"]  # type: ignore[assignment]
    min_msd: float = DIFFUSIVE_WINDOW["min_msd"]  # type: ignore[assignment]
    max_lag_fraction: float = DIFFUSIVE_WINDOW["max_lag_fraction"]  # type: ignore[assignment]
    max_lag_tc: float | None = DIFFUSIVE_WINDOW["max_lag_tc"]
    max_msd_rg: float | None = DIFFUSIVE_WINDOW["max_msd_rg"]
    min_span: float = DIFFUSIVE_WINDOW["min_span"]  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if not (np.isfinite(self.min_lag_tc) and self.min_lag_tc >= 0):
            raise UserError(f"min_lag_tc: {self.min_lag_tc} out of range (must be >= 0)")
        if not (np.isfinite(self.min_msd) and self.min_msd >= 0):
            raise UserError(f"min_msd: {self.min_msd} out of range (must be >= 0)")
        if not 0 < self.max_lag_fraction <= 1:
            raise UserError(
                f"max_lag_fraction: {self.max_lag_fraction} out of range (must be in (0, 1])"
            )
        if self.max_lag_tc is not None and not self.max_lag_tc > self.min_lag_tc:
            raise UserError(
                f"max_lag_tc: {self.max_lag_tc} out of range (must be > min_lag_tc, "
                f"{self.min_lag_tc})"
            )
        if self.max_msd_rg is not None and not self.max_msd_rg > 0:
            raise UserError(f"max_msd_rg: {self.max_msd_rg} out of range (must be > 0)")
        if not self.min_span > 1:
            raise UserError(f"min_span: {self.min_span} out of range (must be > 1)")

    def describe(self) -> str:
        """The window's rule in words (recorded in summaries)."""
        ends = [f"{self.max_lag_fraction:.3g} of the longest lag"]
        if self.max_lag_tc is not None:
            ends.append(f"{self.max_lag_tc:g} t_c")
        if self.max_msd_rg is not None:
            ends.append(f"MSD = {self.max_msd_rg:g} R_g^2")
        end = ends[0] if len(ends) == 1 else f"the earliest of {', '.join(ends)}"
        return (
            f"lags from max({self.min_lag_tc:g} t_c, MSD >= {self.min_msd:g} R^2) to {end}, "
            f"spanning at least a factor {self.min_span:g}"
        )

    def to_dict(self) -> dict[str, float | None]:
        return {
            "min_lag_tc": self.min_lag_tc,
            "min_msd": self.min_msd,
            "max_lag_fraction": self.max_lag_fraction,
            "max_lag_tc": self.max_lag_tc,
            "max_msd_rg": self.max_msd_rg,
            "min_span": self.min_span,
        }


def non_gaussian_parameter(msd: np.ndarray, msd4: np.ndarray, dim: int = 3) -> np.ndarray:
    """Non-Gaussian parameter α₂ = ⟨Δr⁴⟩ / ((1 + 2/d) ⟨Δr²⟩²) − 1.

    That is 3⟨Δr⁴⟩/(5⟨Δr²⟩²) − 1 in 3D, ⟨Δr⁴⟩/(2⟨Δr²⟩²) − 1 in 2D and
    ⟨Δx⁴⟩/(3⟨Δx²⟩²) − 1 in 1D; zero for Gaussian displacements. Dimensionless; NaN where
    the MSD is zero or missing.
    """
    msd = np.asarray(msd, dtype=np.float64)
    msd4 = np.asarray(msd4, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = msd4 / ((1.0 + 2.0 / dim) * msd**2) - 1.0
    return np.where(msd > 0, out, np.nan)


def local_slope(lag: np.ndarray, msd: np.ndarray) -> np.ndarray:
    """α(t) = d log MSD / d log t, by centred differences on the log–log curve.

    Dimensionless; NaN at lag 0 and where the MSD is not positive.
    """
    lag = np.asarray(lag, dtype=np.float64)
    msd = np.asarray(msd, dtype=np.float64)
    out = np.full(len(lag), np.nan)
    ok = (lag > 0) & (msd > 0) & np.isfinite(msd)
    if ok.sum() >= 2:
        out[ok] = np.gradient(np.log(msd[ok]), np.log(lag[ok]))
    return out


def _rank_window(msd: np.ndarray, lag: np.ndarray, ranks: tuple[float, float]) -> np.ndarray:
    lo, hi = ranks
    if not 0.0 <= lo < hi <= 1.0:
        raise UserError(f"window ranks {ranks}: need 0 <= low < high <= 1")
    valid = np.flatnonzero((lag > 0) & np.isfinite(msd))
    mask = np.zeros(len(msd), dtype=bool)
    if len(valid) == 0:
        return mask
    order = valid[np.argsort(msd[valid], kind="stable")]
    n = len(order)
    start = int(np.floor(lo * n))
    stop = max(int(np.floor(hi * n)), start + 1)
    mask[order[start:stop]] = True
    return mask


@dataclass(frozen=True)
class WindowEstimate:
    """α and D averaged over a window of lags.

    Attributes
    ----------
    alpha : float
        Mean of d log MSD / d log t over the window (dimensionless).
    D : float
        Mean of (1/(2 dim)) dMSD/dt over the window, in L²/T.
    lag_min : float
        First lag of the window, in T.
    lag_max : float
        Last lag of the window, in T.
    window : ndarray of bool
        Which lags are in the window.
    """

    alpha: float
    D: float
    lag_min: float
    lag_max: float
    window: np.ndarray


def window_estimates(
    lag: np.ndarray,
    msd: np.ndarray,
    dim: int = 3,
    ranks: tuple[float, float] = PAPER_WINDOW,
) -> WindowEstimate:
    """The paper's α and D: means of α(t) and of (1/(2d)) dMSD/dt over a rank window.

    Parameters
    ----------
    lag : ndarray
        Lags in T (lag 0 allowed; it is never in the window).
    msd : ndarray
        MSD in L².
    dim : int
        Spatial dimension (D = slope / (2 dim)).
    ranks : (float, float)
        Rank fractions of the MSD values that make the window (see the module notes).
    """
    lag = np.asarray(lag, dtype=np.float64)
    msd = np.asarray(msd, dtype=np.float64)
    window = _rank_window(msd, lag, ranks)
    if not window.any():
        nan = float("nan")
        return WindowEstimate(nan, nan, nan, nan, window)
    alpha = local_slope(lag, msd)
    ok = (lag > 0) & np.isfinite(msd)
    slope = np.full(len(lag), np.nan)
    if ok.sum() >= 2:
        slope[ok] = np.gradient(msd[ok], lag[ok])
    return WindowEstimate(
        alpha=float(np.nanmean(alpha[window])),
        D=float(np.nanmean(slope[window]) / (2 * dim)),
        lag_min=float(lag[window].min()),
        lag_max=float(lag[window].max()),
        window=window,
    )


def fit_diffusion(
    lag: np.ndarray,
    msd: np.ndarray,
    dim: int = 3,
    *,
    ranks: tuple[float, float] = FIT_WINDOW,
    lag_range: tuple[float, float] | None = None,
) -> tuple[float, float, np.ndarray]:
    """D from a least-squares line MSD = 2 d D t + c through the long-time MSD.

    Parameters
    ----------
    lag : ndarray
        Lags in T.
    msd : ndarray
        MSD in L².
    dim : int
        Spatial dimension.
    ranks : (float, float)
        Rank window of MSD values to fit (default [0.5, 0.9)), used unless ``lag_range``.
    lag_range : (float, float), optional
        Fit the lags in [low, high] (in T) instead.

    Returns
    -------
    D : float
        In L²/T.
    intercept : float
        In L².
    window : ndarray of bool
        The lags fitted.
    """
    lag = np.asarray(lag, dtype=np.float64)
    msd = np.asarray(msd, dtype=np.float64)
    if lag_range is not None:
        window = (lag >= lag_range[0]) & (lag <= lag_range[1]) & (lag > 0) & np.isfinite(msd)
    else:
        window = _rank_window(msd, lag, ranks)
    if window.sum() < 2:
        return float("nan"), float("nan"), window
    slope, intercept = np.polyfit(lag[window], msd[window], 1)
    return float(slope / (2 * dim)), float(intercept), window


@dataclass(frozen=True)
class DiffusionEstimate:
    """D and α read from one window of lags, by one estimator, or why they are not resolved.

    Attributes
    ----------
    estimator : str
        ``"diffusive"`` or ``"paper"`` (:data:`ESTIMATORS`).
    D : float
        Diffusion constant, L²/T (NaN when the window is empty).
    alpha : float
        Log–log slope of the MSD over the window (dimensionless).
    lag_min : float
        The window's first lag, in T (NaN when there is none).
    lag_max : float
        The window's last lag, in T (NaN when there is none).
    window : ndarray of bool
        Which lags are in the window.
    resolved : bool
        Whether D and α are results (see the module notes for when they are not).
    reason : str
        Why not; empty when resolved.
    upper_bound : float
        The apparent D, MSD/(2 d t), at the window's end (diffusive estimator) or at the
        longest lag (paper's): reported in place of D when D is not resolved, in L²/T.
    description : str
        The estimator and its lags in words, for summaries.
    """

    estimator: str
    D: float
    alpha: float
    lag_min: float
    lag_max: float
    window: np.ndarray
    resolved: bool
    reason: str
    upper_bound: float
    description: str


def gyration_squared(positions: np.ndarray) -> float:
    """Mean over frames of the squared radius of gyration of the cells present, in L².

    Parameters
    ----------
    positions : ndarray (n_tracks, n_frames, dim)
        NaN where a track has no detection.
    """
    pos = np.asarray(positions, dtype=np.float64)
    present = np.isfinite(pos[..., 0])
    count = present.sum(axis=0)
    keep = count >= 2
    if not keep.any():
        return float("nan")
    filled = np.where(present[..., None], pos, 0.0)
    centre = filled.sum(axis=0) / np.maximum(count, 1)[:, None]
    dev2 = np.where(present, ((filled - centre[None]) ** 2).sum(axis=-1), 0.0)
    return float(np.mean(dev2.sum(axis=0)[keep] / count[keep]))


def _apparent_d(lag: np.ndarray, msd: np.ndarray, at: float, dim: int) -> float:
    """MSD(t)/(2 d t) at the lag nearest ``at`` (L²/T), NaN without data."""
    if len(lag) == 0 or not np.isfinite(at):
        return float("nan")
    k = int(np.argmin(np.abs(lag - at)))
    return float(max(msd[k], 0.0) / (2 * dim * lag[k]))


def diffusive_estimate(
    lag: np.ndarray,
    msd: np.ndarray,
    t_c: float,
    dim: int = 3,
    *,
    radius: float | None = None,
    window: DiffusiveWindow | None = None,
    t_c_resolved: bool = True,
    gyration2: float | None = None,
    alpha2: np.ndarray | None = None,
) -> DiffusionEstimate:
    """D and α from the diffusive, well-sampled part of the MSD (see the module notes).

    Parameters
    ----------
    lag : ndarray
        Lags in T (lag 0 allowed; it is never in the window).
    msd : ndarray
        MSD in L².
    t_c : float
        Crossover time (T), the lag of the α₂ maximum (:func:`crossover_time`).
    dim : int
        Spatial dimension.
    radius : float, optional
        Cell radius R in L, for the ``min_msd`` bound (no such bound without it).
    window : DiffusiveWindow, optional
        The window's rule (default :class:`DiffusiveWindow()`).
    t_c_resolved : bool
        Whether t_c is a result (:func:`resolution`); D is not resolved without one.
    gyration2 : float, optional
        The aggregate's squared radius of gyration R_g² in L² (:func:`gyration_squared`),
        for the ``max_msd_rg`` bound (no such bound without it).
    alpha2 : ndarray, optional
        α₂ at each lag: where it stays below :data:`NO_CAGE_ALPHA2` up to the window's end
        there is no cage and no crossover to wait for (without it, a cage is assumed).
    """
    rule = window or DiffusiveWindow()
    lag = np.asarray(lag, dtype=np.float64)
    msd = np.asarray(msd, dtype=np.float64)
    ok = (lag > 0) & np.isfinite(msd)
    nan = float("nan")
    empty = np.zeros(len(lag), dtype=bool)
    if not ok.any():
        return DiffusionEstimate(
            "diffusive", nan, nan, nan, nan, empty, False, "no MSD", nan, rule.describe()
        )
    lg, ms = lag[ok], msd[ok]
    longest = float(lg.max())
    hi = rule.max_lag_fraction * longest
    if rule.max_lag_tc is not None and np.isfinite(t_c):
        hi = min(hi, rule.max_lag_tc * t_c)
    if rule.max_msd_rg is not None and gyration2 is not None and gyration2 > 0:
        beyond = np.flatnonzero(ms >= rule.max_msd_rg * gyration2)
        if len(beyond):
            hi = min(hi, float(lg[beyond[0]]))
    upper = _apparent_d(lg, ms, hi, dim)
    lo = float(lg.min())
    reason = ""
    caged = True
    if alpha2 is not None:
        a2 = np.asarray(alpha2, dtype=np.float64)
        early = (lag > 0) & (lag <= hi) & np.isfinite(a2)
        caged = not (early.any() and np.max(a2[early]) < NO_CAGE_ALPHA2)
    if caged and not (t_c_resolved and np.isfinite(t_c)):
        reason = "no crossover time (alpha2 still rising at the end of the data)"
    else:
        if caged:
            lo = max(lo, rule.min_lag_tc * t_c)
        if radius and rule.min_msd > 0:
            reached = np.flatnonzero(ms >= rule.min_msd * float(radius) ** 2)
            if len(reached) == 0 or lg[reached[0]] > hi:
                reason = (
                    f"the cells move less than {np.sqrt(rule.min_msd):g} R by the window's "
                    f"end (MSD {_at(lg, ms, hi):.3g} at {hi:.4g})"
                )
            else:
                lo = max(lo, float(lg[reached[0]]))
        if not reason and hi < rule.min_span * lo:
            need = rule.min_span * lo / rule.max_lag_fraction
            reason = (
                f"run too short: the window {lo:.4g}-{hi:.4g} spans less than a factor "
                f"{rule.min_span:g} (it needs data to a lag of about {need:.3g})"
            )
    mask = ok & (lag >= lo) & (lag <= hi)
    if not reason and mask.sum() < 3:
        reason = f"fewer than 3 lags in the window {lo:.4g}-{hi:.4g}"
    text = f"least-squares line MSD = {2 * dim} D t + c over {rule.describe()}"
    if reason:
        return DiffusionEstimate("diffusive", nan, nan, nan, nan, empty, False, reason, upper, text)
    slope, _ = np.polyfit(lag[mask], msd[mask], 1)
    pos = mask & (msd > 0)
    alpha = float(np.polyfit(np.log(lag[pos]), np.log(msd[pos]), 1)[0]) if pos.sum() >= 2 else nan
    d = float(slope / (2 * dim))
    resolved = d > 0
    return DiffusionEstimate(
        "diffusive",
        d,
        alpha,
        float(lag[mask].min()),
        float(lag[mask].max()),
        mask,
        resolved,
        "" if resolved else "no positive MSD slope in the window",
        upper,
        text,
    )


def _at(lag: np.ndarray, values: np.ndarray, at: float) -> float:
    return float(values[int(np.argmin(np.abs(lag - at)))])


def paper_estimate(
    lag: np.ndarray,
    msd: np.ndarray,
    t_c: float,
    dim: int = 3,
    *,
    ranks: tuple[float, float] = PAPER_WINDOW,
) -> DiffusionEstimate:
    """The paper's α and D (:func:`window_estimates`) with :func:`resolution`'s verdict."""
    est = window_estimates(lag, msd, dim, ranks)
    res = resolution(lag, msd, est, t_c, dim)
    lo, hi = (int(round(100 * x)) for x in ranks)
    return DiffusionEstimate(
        "paper",
        est.D,
        est.alpha,
        est.lag_min,
        est.lag_max,
        est.window,
        res.D,
        res.D_reason,
        res.D_upper_bound,
        f"mean of (1/{2 * dim}) dMSD/dt over lags whose MSD ranks {lo}-{hi} % (the paper's)",
    )


def estimate_diffusion(
    lag: np.ndarray,
    msd: np.ndarray,
    t_c: float,
    dim: int = 3,
    *,
    estimator: str = "diffusive",
    radius: float | None = None,
    window: DiffusiveWindow | None = None,
    ranks: tuple[float, float] = PAPER_WINDOW,
    t_c_resolved: bool = True,
    gyration2: float | None = None,
    alpha2: np.ndarray | None = None,
) -> DiffusionEstimate:
    """D and α by the named estimator (``"diffusive"``, the default, or ``"paper"``)."""
    if estimator == "diffusive":
        return diffusive_estimate(
            lag,
            msd,
            t_c,
            dim,
            radius=radius,
            window=window,
            t_c_resolved=t_c_resolved,
            gyration2=gyration2,
            alpha2=alpha2,
        )
    if estimator == "paper":
        return paper_estimate(lag, msd, t_c, dim, ranks=ranks)
    raise UserError(f"estimator: {estimator!r} is not one of {', '.join(ESTIMATORS)}")


def crossover_time(lag: np.ndarray, alpha2: np.ndarray, min_lag: float = 0.0) -> float:
    """t_c: the lag (in T) of the maximum of α₂(t) among lags > 0 and ≥ ``min_lag``.

    ``min_lag`` skips the short-lag peak that mislabelled features give noisy experimental
    tracks (paper: 3–5 min in ectoderm). NaN if no lag qualifies.
    """
    lag = np.asarray(lag, dtype=np.float64)
    alpha2 = np.asarray(alpha2, dtype=np.float64)
    ok = (lag > 0) & (lag >= min_lag) & np.isfinite(alpha2)
    if not ok.any():
        return float("nan")
    idx = np.flatnonzero(ok)
    return float(lag[idx[np.argmax(alpha2[idx])]])


def tau_star(D: float, t_c: float, radius: float = 1.0) -> float:
    """τ* = D t_c / R² (dimensionless), with D in L²/T, t_c in T and R in L."""
    return float(D) * float(t_c) / float(radius) ** 2


def bootstrap_over_cells(
    lag: np.ndarray,
    n_pairs: np.ndarray,
    sum2: np.ndarray,
    sum4: np.ndarray,
    dim: int = 3,
    options: GlassyOptions | None = None,
    *,
    window: DiffusiveWindow | None = None,
    gyration2: float | None = None,
    **fields: Any,
) -> dict[str, np.ndarray]:
    """Bootstrap replicates of α, D, t_c and τ* (and the paper's α and D) from resampling cells.

    Each replicate draws n_tracks cells with replacement, pools their pairs into a new MSD
    and fourth moment, and applies the same estimators (t_c first, then D and α by
    ``estimator`` with that replicate's t_c).

    Parameters
    ----------
    lag : ndarray (n_lags,)
        Lags in T.
    n_pairs : ndarray (n_tracks, n_lags)
        Per-track pair counts (:class:`~activetissue.analysis.msd.PerTrackSums`).
    sum2 : ndarray (n_tracks, n_lags)
        Per-track sums of |Δr|², in L².
    sum4 : ndarray (n_tracks, n_lags)
        Per-track sums of |Δr|⁴, in L⁴.
    dim : int
        Spatial dimension.
    options : GlassyOptions, optional
        ``n_bootstrap`` (replicates), ``seed`` (of the resampling), ``estimator`` of D and
        α, ``window_ranks`` (the paper's estimator's), ``min_lag`` (T, where t_c may lie)
        and ``radius`` (L, for τ* and the diffusive window's MSD bound; unset: 1)
        (:class:`~activetissue.analysis.glassy_options.GlassyOptions`).
    window : DiffusiveWindow, optional
        The diffusive estimator's window rule.
    gyration2 : float, optional
        The aggregate's squared radius of gyration (L²), for the window's confinement bound.

    Returns
    -------
    dict of ndarray (n_boot,)
        Keys ``alpha``, ``D``, ``t_c``, ``tau_star``, ``alpha_paper``, ``D_paper``; the
        standard deviation of each (over the finite replicates) is its bootstrap error.
    """
    opts = GlassyOptions.from_keywords(fields, options, caller="bootstrap_over_cells")
    n_boot, estimator, ranks = opts.n_bootstrap, opts.estimator, opts.window_ranks
    min_lag, radius = opts.min_lag, (opts.radius or 1.0)
    n_tracks = n_pairs.shape[0]
    rng = np.random.default_rng(opts.seed)
    weights = rng.multinomial(n_tracks, np.full(n_tracks, 1.0 / n_tracks), size=n_boot)
    weights = weights.astype(np.float64)
    count = weights @ n_pairs.astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        msd = np.where(count > 0, (weights @ sum2) / count, np.nan)
        msd4 = np.where(count > 0, (weights @ sum4) / count, np.nan)
    msd[:, 0] = 0.0
    keys = ("alpha", "D", "t_c", "tau_star", "alpha_paper", "D_paper")
    out = {k: np.empty(n_boot) for k in keys}
    for b in range(n_boot):
        a2 = non_gaussian_parameter(msd[b], msd4[b], dim)
        t_c = crossover_time(lag, a2, min_lag)
        t_c_ok = resolution(lag, msd[b], window_estimates(lag, msd[b], dim, ranks), t_c, dim).t_c
        est = estimate_diffusion(
            lag,
            msd[b],
            t_c,
            dim,
            estimator=estimator,
            radius=radius,
            window=window,
            ranks=ranks,
            t_c_resolved=t_c_ok,
            gyration2=gyration2,
            alpha2=np.where(lag >= min_lag, a2, np.nan),
        )
        paper = paper_estimate(lag, msd[b], t_c, dim, ranks=ranks)
        out["alpha"][b] = est.alpha
        out["D"][b] = est.D
        out["t_c"][b] = t_c
        out["tau_star"][b] = tau_star(est.D, t_c, radius)
        out["alpha_paper"][b] = paper.alpha
        out["D_paper"][b] = paper.D
    return out


END_FRACTION = 0.9
"""t_c at or beyond this fraction of the longest lag analysed is "at the end of the data"."""
PLATEAU_ALPHA = 0.1
"""A window slope α below this is an MSD plateau: no diffusive regime in the data."""


@dataclass(frozen=True)
class Resolution:
    """Whether D, α and t_c are resolved by the data, and why not.

    Attributes
    ----------
    D : bool
        False when the window's mean slope is not positive; when the MSD grows slower than
        t^:data:`PLATEAU_ALPHA` over the decade of lags that ends at the window (a plateau:
        the cells are caged for the whole run; the window's own α is too noisy to tell, as
        α(t) = t·MSD'/MSD multiplies the noise by t). D does not wait for t_c: Brownian
        tracks have a diffusion constant and no crossover at all.
    t_c : bool
        False when the maximum of α₂ lies at ≥ :data:`END_FRACTION` of the longest lag
        (α₂ still rising at the end of the data), or α₂ is undefined.
    D_reason : str
        Why D is not resolved; empty when it is.
    t_c_reason : str
        Why t_c is not resolved; empty when it is.
    D_upper_bound : float
        MSD(longest lag) / (2 d · longest lag): an upper bound on D (L²/T), reported in
        place of D when D is not resolved.
    t_c_lower_bound : float
        The lag of the α₂ maximum (T): a lower bound on t_c when t_c is not resolved.
    """

    D: bool
    t_c: bool
    D_reason: str
    t_c_reason: str
    D_upper_bound: float
    t_c_lower_bound: float

    @property
    def tau_star(self) -> bool:
        return self.D and self.t_c


def resolution(
    lag: np.ndarray,
    msd: np.ndarray,
    estimate: WindowEstimate,
    t_c: float,
    dim: int = 3,
) -> Resolution:
    """Decide whether the window's D and α, and t_c, are results or artefacts.

    A negative or zero D, or a plateau read as a slow upturn, is not a diffusion constant;
    an α₂ maximum at the last lags is not a crossover. Both are reported as not resolved,
    with a bound, instead of as numbers.
    """
    lag = np.asarray(lag, dtype=np.float64)
    msd = np.asarray(msd, dtype=np.float64)
    ok = (lag > 0) & np.isfinite(msd)
    longest = float(lag[ok].max()) if ok.any() else float("nan")
    upper = float(msd[ok][np.argmax(lag[ok])] / (2 * dim * longest)) if ok.any() else float("nan")
    t_reason = ""
    if not np.isfinite(t_c):
        t_reason = "alpha2 undefined"
    elif t_c >= END_FRACTION * longest:
        t_reason = (
            f"alpha2 still rising at the end of the data (maximum at {t_c:.3g} of {longest:.3g})"
        )
    growth = _long_lag_exponent(lag[ok], msd[ok], estimate.lag_max)
    d_reason = ""
    if not np.isfinite(estimate.D) or estimate.D <= 0.0:
        d_reason = "no positive MSD slope in the window"
    elif not np.isfinite(growth) or growth < PLATEAU_ALPHA:
        d_reason = (
            f"MSD plateau (it grows as t^{growth:.2g} over the decade below the window, "
            f"< t^{PLATEAU_ALPHA:g})"
        )
    return Resolution(
        D=not d_reason,
        t_c=not t_reason,
        D_reason=d_reason,
        t_c_reason=t_reason,
        D_upper_bound=max(upper, 0.0) if np.isfinite(upper) else upper,
        t_c_lower_bound=float(t_c),
    )


def _long_lag_exponent(lag: np.ndarray, msd: np.ndarray, lag_max: float) -> float:
    """log(MSD(t)/MSD(t/10)) / log 10 at t = ``lag_max`` (the nearest lags): the MSD's growth."""
    if len(lag) < 2 or not np.isfinite(lag_max):
        return float("nan")
    hi = int(np.argmin(np.abs(lag - lag_max)))
    lo = int(np.argmin(np.abs(lag - lag_max / 10.0)))
    if lo == hi or msd[lo] <= 0 or msd[hi] <= 0:
        return float("nan")
    return float(np.log(msd[hi] / msd[lo]) / np.log(lag[hi] / lag[lo]))
