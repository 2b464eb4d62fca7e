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

Also offered: D from a least-squares line through the long-time MSD (:func:`fit_diffusion`,
default window: ranks [0.5, 0.9)) and bootstrap uncertainties of all of these from resampling
cells with replacement (:func:`bootstrap_over_cells`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from activetissue.errors import UserError

PAPER_WINDOW = (0.8, 0.9)
"""Rank fractions of the MSD values that make the paper's window for α and D."""
FIT_WINDOW = (0.5, 0.9)
"""Default rank fractions for the linear fit of the long-time MSD."""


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
    *,
    n_boot: int = 200,
    seed: int = 0,
    ranks: tuple[float, float] = PAPER_WINDOW,
    fit_ranks: tuple[float, float] = FIT_WINDOW,
    min_lag: float = 0.0,
    radius: float = 1.0,
) -> dict[str, np.ndarray]:
    """Bootstrap replicates of α, D, D_fit, t_c and τ* from resampling cells.

    Each replicate draws n_tracks cells with replacement, pools their pairs into a new MSD
    and fourth moment, and applies the same estimators.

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
    n_boot : int
        Replicates.
    seed : int
        Seed of the resampling.
    ranks : (float, float)
        Rank window of the paper's estimator of α and D.
    fit_ranks : (float, float)
        Rank window of the linear fit of D.
    min_lag : float
        Smallest lag (T) at which t_c may lie.
    radius : float
        Cell radius R (L), for τ*.

    Returns
    -------
    dict of ndarray (n_boot,)
        Keys ``alpha``, ``D``, ``D_fit``, ``t_c``, ``tau_star``; the standard deviation of
        each is its bootstrap error.
    """
    n_tracks = n_pairs.shape[0]
    rng = np.random.default_rng(seed)
    weights = rng.multinomial(n_tracks, np.full(n_tracks, 1.0 / n_tracks), size=n_boot)
    weights = weights.astype(np.float64)
    count = weights @ n_pairs.astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        msd = np.where(count > 0, (weights @ sum2) / count, np.nan)
        msd4 = np.where(count > 0, (weights @ sum4) / count, np.nan)
    msd[:, 0] = 0.0
    out = {k: np.empty(n_boot) for k in ("alpha", "D", "D_fit", "t_c", "tau_star")}
    for b in range(n_boot):
        est = window_estimates(lag, msd[b], dim, ranks)
        out["alpha"][b] = est.alpha
        out["D"][b] = est.D
        out["D_fit"][b] = fit_diffusion(lag, msd[b], dim, ranks=fit_ranks)[0]
        out["t_c"][b] = crossover_time(lag, non_gaussian_parameter(msd[b], msd4[b], dim), min_lag)
        out["tau_star"][b] = tau_star(est.D, out["t_c"][b], radius)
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
