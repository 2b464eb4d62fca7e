"""Relaxation fits: one exponential + constant, two exponentials + constant, and which fits.

Used by the tensiometer (force after the plates stop), fusion (aspect ratio against time)
and shape analyses.

Single exponential
------------------
    y(t) = plateau + A exp(−(t − t0)/τ),     t >= t0,

with t0 the start of the fitted window, so A is the excess at t0. The fit is a
variable-projection least-squares fit: for a given τ the model is linear in (plateau, A),
so τ is first located on a logarithmic grid and then refined together with (plateau, A) by
``scipy.optimize.curve_fit``. Two uncertainties are reported:

- ``covariance``: the square roots of the diagonal of the least-squares covariance (residual
  variance × (JᵀJ)⁻¹). It assumes independent residuals and so underestimates the error of
  curves whose noise is correlated in time (the simulated wall force is);
- ``bootstrap`` (the one quoted as ``error``): a moving-block bootstrap of the residuals —
  blocks of consecutive residuals are resampled with replacement, added to the fitted curve
  and the fit repeated. The block length defaults to max(n^(1/3), 4 τ_int), τ_int the
  integrated autocorrelation time of the residuals in samples (Sokal's window), so that
  blocks keep the correlation of the noise. On synthetic curves with AR(1) noise
  (τ_int ≈ 40 samples of 2,000) the bootstrap error of τ is still about 20 % smaller than
  the true scatter (2σ covers the truth in ~80 % of curves), while the covariance error is
  ~7× too small: quote 2–3 bootstrap errors for a conservative interval.

A fit is *not converged* (``converged = False`` with a message; values are kept for
inspection, never silently reported) when the optimiser fails, when the best τ lies beyond
``max_tau_factor`` × the window length (the plateau is not reached: the plateau would be an
extrapolation), when τ is below the sampling interval, when the covariance is not finite,
when the amplitude is not resolved (|A| < 2 standard errors), or when τ's error is as
large as τ itself.

Two exponentials
----------------
    y(t) = plateau + A₁ exp(−(t − t0)/τ₁) + A₂ exp(−(t − t0)/τ₂),    τ₁ < τ₂,

fitted the same way: (τ₁, τ₂) on a logarithmic grid with the three linear coefficients
solved at each pair, then refined by least squares (covariance errors, inflated by
√τ_int for correlated residuals). Not converged when either amplitude is not resolved
(< 2 errors), when τ₂/τ₁ < 1.5 (the two times are not distinct), when τ₂ exceeds
``max_tau_factor`` × the window, or when τ₁ is below the sampling interval.

Which model (:func:`compare_models`)
------------------------------------
Akaike's criterion AIC = n_eff ln(RSS/n) + 2k with k = 3 (single) or 5 (double) fitted
parameters, and n_eff = n/τ_int the number of independent residuals (τ_int of the single
fit's residuals, in samples): with correlated noise the raw n would favour the larger
model on noise alone. The double exponential is preferred when both converged and
ΔAIC = AIC_single − AIC_double > ``threshold`` (10 by default: "decisive"). The F-test
of the nested models on n_eff points is reported beside it.

Plateau (:func:`plateau_check`)
-------------------------------
A record has reached its plateau when (a) the decay the preferred fit still has left at the
end of the record, |y_fit(t_end) − plateau|, is below ``fraction`` (5 %) of |plateau|,
and (b) the drift over the last ``window_fraction`` (25 %) of the record — the slope of a
straight line fitted there times the window's length — is within 2 standard errors of
zero, the slope's standard error inflated by √τ_int of that line's residuals.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import OptimizeWarning, curve_fit

from activetissue.errors import UserError


class FitFailed(UserError):
    """A fit did not converge; the message says why (one line)."""


def _clean(x: float | None) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def integrated_autocorrelation_time(x: np.ndarray, c: float = 5.0) -> float:
    """τ_int = 1 + 2 Σ_{k<=M} ρ_k in samples, with Sokal's window: the least M >= c τ_int(M)."""
    x = np.asarray(x, float) - np.mean(x)
    n = len(x)
    if n < 4 or not np.any(x):
        return 1.0
    f = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]
    acf /= acf[0]
    taus = 1.0 + 2.0 * np.cumsum(acf[1:])
    ok = np.nonzero(np.arange(1, n) >= c * taus)[0]
    tau = taus[ok[0]] if len(ok) else taus[-1]
    return float(max(1.0, tau))


def _model(t: np.ndarray, plateau: float, amplitude: float, tau: float) -> np.ndarray:
    return plateau + amplitude * np.exp(-t / tau)


def _linear_given_tau(t: np.ndarray, y: np.ndarray, tau: float) -> tuple[float, float, float]:
    """Best (plateau, amplitude) at fixed τ and the residual sum of squares."""
    e = np.exp(-t / tau)
    design = np.column_stack([np.ones_like(t), e])
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    r = y - design @ coef
    return float(coef[0]), float(coef[1]), float(r @ r)


@dataclass(frozen=True)
class RelaxationFit:
    """Fit of y(t) = plateau + amplitude · exp(−(t − t0)/tau).

    Attributes
    ----------
    plateau : float
        Best-fit plateau (units of y).
    amplitude : float
        Best-fit amplitude (units of y).
    tau : float
        Best-fit decay time (units of t).
    plateau_error : float
        Quoted uncertainty of ``plateau``: the block bootstrap's standard deviation when a
        bootstrap was run, else the covariance error.
    amplitude_error : float
        Quoted uncertainty of ``amplitude``, likewise.
    tau_error : float
        Quoted uncertainty of ``tau``, likewise.
    covariance_errors : tuple of 3 floats
        √diag of the least-squares covariance (independent residuals assumed).
    bootstrap_errors : tuple of 3 floats or None
        Standard deviations of the bootstrap refits (None without a bootstrap).
    t0 : float
        Start of the fitted window (t units).
    window : float
        Length of the fitted window (t units).
    n_points : int
        Points fitted (after binning to at most ``max_points``).
    block_length : int
        Points per block of the block bootstrap.
    n_bootstrap : int
        Bootstrap refits run (0 without a bootstrap).
    residual_rms : float
        Root-mean-square residual (units of y).
    converged : bool
        Whether the fit converged.
    message : str
        Why the fit is not converged ("" when it is).
    """

    plateau: float
    amplitude: float
    tau: float
    plateau_error: float
    amplitude_error: float
    tau_error: float
    covariance_errors: tuple[float, float, float]
    bootstrap_errors: tuple[float, float, float] | None
    t0: float
    window: float
    n_points: int
    block_length: int
    n_bootstrap: int
    residual_rms: float
    converged: bool
    message: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def predict(self, t: np.ndarray) -> np.ndarray:
        """The fitted curve at times ``t`` (same units as the fitted data)."""
        return _model(np.asarray(t, float) - self.t0, self.plateau, self.amplitude, self.tau)

    def require(self) -> RelaxationFit:
        """Return self, or raise :class:`FitFailed` if the fit did not converge."""
        if not self.converged:
            raise FitFailed(f"relaxation fit: {self.message}")
        return self

    def to_dict(self) -> dict[str, Any]:
        """JSON-able record of the fit (NaN → None)."""

        def clean(x: float) -> float | None:
            return float(x) if x is not None and math.isfinite(x) else None

        return {
            "converged": bool(self.converged),
            "message": self.message,
            "plateau": clean(self.plateau),
            "amplitude": clean(self.amplitude),
            "tau": clean(self.tau),
            "errors": [
                clean(self.plateau_error),
                clean(self.amplitude_error),
                clean(self.tau_error),
            ],
            "covariance_errors": [clean(x) for x in self.covariance_errors],
            "bootstrap_errors": None
            if self.bootstrap_errors is None
            else [clean(x) for x in self.bootstrap_errors],
            "t0": clean(self.t0),
            "window": clean(self.window),
            "n_points": int(self.n_points),
            "block_length": int(self.block_length),
            "n_bootstrap": int(self.n_bootstrap),
            "residual_rms": clean(self.residual_rms),
        }


def _refine(t: np.ndarray, y: np.ndarray, p0: tuple[float, float, float], tau_max: float):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OptimizeWarning)
        popt, pcov = curve_fit(
            _model,
            t,
            y,
            p0=p0,
            bounds=([-np.inf, -np.inf, 1e-12], [np.inf, np.inf, tau_max]),
            method="trf",
            x_scale="jac",
            maxfev=2000,
        )
    return popt, pcov


def _grid_tau(t: np.ndarray, y: np.ndarray, tau_lo: float, tau_hi: float) -> float:
    grid = np.geomspace(tau_lo, tau_hi, 60)
    rss = [_linear_given_tau(t, y, tau)[2] for tau in grid]
    return float(grid[int(np.argmin(rss))])


def fit_relaxation(
    t: np.ndarray,
    y: np.ndarray,
    *,
    t0: float | None = None,
    t_end: float | None = None,
    bootstrap: int = 200,
    block_length: int | None = None,
    seed: int = 0,
    max_tau_factor: float = 1.0,
    max_points: int = 5000,
) -> RelaxationFit:
    """Fit y(t) = plateau + A exp(−(t − t0)/τ) with covariance and block-bootstrap errors.

    Parameters
    ----------
    t : array_like (n,)
        Times (any unit, increasing), e.g. τ or s.
    y : array_like (n,)
        Values (any unit), e.g. K·R or dyn.
    t0 : float, optional
        Start of the fitted window (default: the first time).
    t_end : float, optional
        End of the fitted window (default: the last time).
    bootstrap : int
        Number of block-bootstrap refits (0: covariance errors only).
    block_length : int, optional
        Bootstrap block length in (fitted) samples; default max(n^(1/3), 4 τ_int).
    seed : int
        Seed of the bootstrap resampling.
    max_tau_factor : float
        A τ beyond this multiple of the window length is reported as not converged.
    max_points : int
        Longer windows are averaged in consecutive bins down to this many points (cost;
        an exponential is unchanged by bins much shorter than τ).

    Returns
    -------
    RelaxationFit
        Check ``converged`` (or call ``.require()``) before using the values.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1:
        raise UserError("fit: time and value arrays must be 1-D of the same length")
    keep = np.isfinite(t) & np.isfinite(y)
    start = float(t[keep].min()) if t0 is None and keep.any() else t0
    if t_end is not None:
        keep &= t <= t_end
    if start is not None:
        keep &= t >= start
    t, y = t[keep], y[keep]
    nan3 = (math.nan, math.nan, math.nan)

    def failed(msg: str, p=nan3, n: int = len(t)) -> RelaxationFit:
        window = float(t[-1] - t[0]) if len(t) > 1 else 0.0
        return RelaxationFit(
            *p, *nan3, nan3, None, float(start or 0.0), window, n, 0, 0, math.nan, False, msg
        )

    if len(t) < 6:
        return failed(f"only {len(t)} points in the fit window (need >= 6)")
    order = np.argsort(t, kind="stable")
    t, y = t[order], y[order]
    if len(t) > max_points:  # bin-average consecutive samples
        nb = int(math.ceil(len(t) / max_points))
        m = len(t) // nb * nb
        t = t[:m].reshape(-1, nb).mean(axis=1)
        y = y[:m].reshape(-1, nb).mean(axis=1)
    x = t - float(start)
    window = float(x[-1] - x[0])
    dx = float(np.median(np.diff(x)))
    if not window > 0 or not dx > 0:
        return failed("the fit window has zero length")
    tau_hi = 20.0 * window
    tau0 = _grid_tau(x, y, dx, tau_hi)
    c0, a0, _ = _linear_given_tau(x, y, tau0)
    try:
        popt, pcov = _refine(x, y, (c0, a0, tau0), tau_hi)
    except (RuntimeError, ValueError) as exc:
        return failed(f"optimiser did not converge ({exc})")
    resid = y - _model(x, *popt)
    rms = float(np.sqrt(np.mean(resid**2)))
    cov_err = tuple(float(v) for v in np.sqrt(np.abs(np.diag(pcov))))
    if not np.all(np.isfinite(pcov)):
        cov_err = nan3
    p = tuple(float(v) for v in popt)
    tau_int = integrated_autocorrelation_time(resid)
    if block_length is None:
        block_length = int(math.ceil(max(len(x) ** (1 / 3), 4.0 * tau_int)))
    block_length = int(max(1, min(block_length, len(x) // 4)))
    boot = None
    if bootstrap > 0 and all(math.isfinite(v) for v in cov_err):
        boot = _block_bootstrap(x, y - resid, resid, p, tau_hi, bootstrap, block_length, seed)
    errs = boot if boot is not None else cov_err
    msg = ""
    if p[2] >= max_tau_factor * window:
        msg = (
            f"tau = {p[2]:.4g} exceeds {max_tau_factor:g} x the fit window ({window:.4g}): "
            "the plateau is not reached; fit a longer record"
        )
    elif p[2] <= dx:
        msg = f"tau = {p[2]:.4g} is below the sampling interval ({dx:.4g})"
    elif not all(math.isfinite(v) for v in cov_err):
        msg = "the fit covariance is not finite (parameters not determined)"
    elif abs(p[1]) < 2.0 * errs[1]:
        msg = (
            f"the decay amplitude {p[1]:.3g} is not resolved from the noise "
            f"(error {errs[1]:.3g}); no relaxation detected"
        )
    elif not errs[2] < p[2]:
        msg = f"tau = {p[2]:.4g} is not determined (error {errs[2]:.3g} >= tau)"
    return RelaxationFit(
        p[0],
        p[1],
        p[2],
        *errs,
        cov_err,
        boot,
        float(start),
        window,
        len(x),
        block_length,
        bootstrap if boot is not None else 0,
        rms,
        msg == "",
        msg,
        {"tau_int_samples": tau_int},
    )


def _block_bootstrap(x, fitted, resid, p, tau_hi, n_boot, block, seed):
    """Moving-block bootstrap of residuals; returns the standard deviations of the refits."""
    rng = np.random.default_rng([seed, 0x7E5])
    n = len(x)
    n_blocks = int(math.ceil(n / block))
    out = []
    for _ in range(n_boot):
        starts = rng.integers(0, n - block + 1, size=n_blocks)
        idx = (starts[:, None] + np.arange(block)[None, :]).ravel()[:n]
        yb = fitted + resid[idx]
        try:
            popt, _ = _refine(x, yb, p, tau_hi)
        except (RuntimeError, ValueError):
            continue
        out.append(popt)
    if len(out) < max(10, n_boot // 2):
        return None
    return tuple(float(v) for v in np.std(np.asarray(out), axis=0, ddof=1))


def _window(
    t: np.ndarray, y: np.ndarray, t0: float | None, t_end: float | None, max_points: int
) -> tuple[np.ndarray, np.ndarray, float]:
    """Finite, sorted samples in [t0, t_end], bin-averaged to at most ``max_points``."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1:
        raise UserError("fit: time and value arrays must be 1-D of the same length")
    keep = np.isfinite(t) & np.isfinite(y)
    start = float(t[keep].min()) if t0 is None and keep.any() else float(t0 or 0.0)
    keep &= t >= start
    if t_end is not None:
        keep &= t <= t_end
    t, y = t[keep], y[keep]
    order = np.argsort(t, kind="stable")
    t, y = t[order], y[order]
    if len(t) > max_points:
        nb = int(math.ceil(len(t) / max_points))
        m = len(t) // nb * nb
        t = t[:m].reshape(-1, nb).mean(axis=1)
        y = y[:m].reshape(-1, nb).mean(axis=1)
    return t, y, start


# -- two exponentials ---------------------------------------------------------------------
def _model2(t, plateau, a1, tau1, a2, tau2):
    return plateau + a1 * np.exp(-t / tau1) + a2 * np.exp(-t / tau2)


@dataclass(frozen=True)
class TwoExponentialFit:
    """Fit of y(t) = plateau + A₁ exp(−(t − t0)/τ₁) + A₂ exp(−(t − t0)/τ₂), τ₁ < τ₂.

    Errors are least-squares covariance errors × √τ_int (correlated residuals).
    """

    plateau: float
    amplitude_fast: float
    tau_fast: float
    amplitude_slow: float
    tau_slow: float
    errors: tuple[float, float, float, float, float]
    t0: float
    window: float
    n_points: int
    rss: float
    converged: bool
    message: str = ""

    @property
    def plateau_error(self) -> float:
        return self.errors[0]

    def predict(self, t: np.ndarray) -> np.ndarray:
        x = np.asarray(t, float) - self.t0
        return _model2(
            x,
            self.plateau,
            self.amplitude_fast,
            self.tau_fast,
            self.amplitude_slow,
            self.tau_slow,
        )

    def to_dict(self) -> dict[str, Any]:
        names = ("plateau", "amplitude_fast", "tau_fast", "amplitude_slow", "tau_slow")
        out: dict[str, Any] = {"converged": bool(self.converged), "message": self.message}
        for k, e in zip(names, self.errors, strict=True):
            out[k] = _clean(getattr(self, k))
            out[f"{k}_error"] = _clean(e)
        out.update(
            t0=_clean(self.t0),
            window=_clean(self.window),
            n_points=int(self.n_points),
            rss=_clean(self.rss),
        )
        return out


def fit_two_exponentials(
    t: np.ndarray,
    y: np.ndarray,
    *,
    t0: float | None = None,
    t_end: float | None = None,
    max_tau_factor: float = 1.0,
    max_points: int = 2000,
    grid: int = 36,
) -> TwoExponentialFit:
    """Fit y = plateau + A₁ e^(−(t−t0)/τ₁) + A₂ e^(−(t−t0)/τ₂) (module notes)."""
    x, yy, start = _window(t, y, t0, t_end, max_points)
    x = x - start
    nan5 = (math.nan,) * 5

    def failed(msg: str, p=nan5, rss=math.nan) -> TwoExponentialFit:
        w = float(x[-1] - x[0]) if len(x) > 1 else 0.0
        return TwoExponentialFit(*p, nan5, start, w, len(x), rss, False, msg)

    if len(x) < 10:
        return failed(f"only {len(x)} points in the fit window (need >= 10)")
    window = float(x[-1] - x[0])
    dx = float(np.median(np.diff(x)))
    if not window > 0 or not dx > 0:
        return failed("the fit window has zero length")
    taus = np.geomspace(dx, 20.0 * window, grid)
    ones = np.ones_like(x)
    best = (np.inf, 0, 1)
    for i, ta in enumerate(taus):
        ea = np.exp(-x / ta)
        for tb in taus[i + 2 :]:
            design = np.column_stack([ones, ea, np.exp(-x / tb)])
            coef, *_ = np.linalg.lstsq(design, yy, rcond=None)
            r = yy - design @ coef
            rss = float(r @ r)
            if rss < best[0]:
                best = (rss, ta, tb, *coef)
    if not math.isfinite(best[0]):
        return failed("no pair of decay times fits")
    _, ta, tb, c, a1, a2 = best
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", OptimizeWarning)
            popt, pcov = curve_fit(
                _model2,
                x,
                yy,
                p0=(c, a1, ta, a2, tb),
                bounds=(
                    [-np.inf, -np.inf, 1e-12, -np.inf, 1e-12],
                    [np.inf, np.inf, 20 * window, np.inf, 20 * window],
                ),
                method="trf",
                x_scale="jac",
                maxfev=4000,
            )
    except (RuntimeError, ValueError) as exc:
        return failed(f"optimiser did not converge ({exc})")
    p = [float(v) for v in popt]
    err = np.sqrt(np.abs(np.diag(pcov))) if np.all(np.isfinite(pcov)) else np.full(5, np.nan)
    if p[2] > p[4]:  # order: fast first
        p = [p[0], p[3], p[4], p[1], p[2]]
        err = err[[0, 3, 4, 1, 2]]
    resid = yy - _model2(x, *p)
    rss = float(resid @ resid)
    err = err * math.sqrt(integrated_autocorrelation_time(resid))
    e = tuple(float(v) for v in err)
    msg = ""
    if not all(math.isfinite(v) for v in e):
        msg = "the fit covariance is not finite (parameters not determined)"
    elif p[4] >= max_tau_factor * window:
        msg = f"slow tau = {p[4]:.4g} exceeds {max_tau_factor:g} x the fit window ({window:.4g})"
    elif p[2] <= dx:
        msg = f"fast tau = {p[2]:.4g} is below the sampling interval ({dx:.4g})"
    elif p[4] / p[2] < 1.5:
        msg = f"the two decay times ({p[2]:.3g}, {p[4]:.3g}) are not distinct (ratio < 1.5)"
    elif abs(p[1]) < 2 * e[1] or abs(p[3]) < 2 * e[3]:
        msg = f"an amplitude is not resolved ({p[1]:.3g} ± {e[1]:.2g}, {p[3]:.3g} ± {e[3]:.2g})"
    return TwoExponentialFit(*p, e, start, window, len(x), rss, msg == "", msg)


# -- model comparison ---------------------------------------------------------------------
@dataclass(frozen=True)
class ModelComparison:
    """Single against double exponential on the same samples (module notes)."""

    n_points: int
    n_effective: float
    tau_int_samples: float
    rss_single: float
    rss_double: float
    aic_single: float
    aic_double: float
    delta_aic: float
    f_statistic: float
    f_pvalue: float
    threshold: float
    preferred: str
    reason: str

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in self.__dict__.items():
            out[k] = _clean(v) if isinstance(v, float) else v
        out["criterion"] = (
            f"double exponential if both converged and AIC_single - AIC_double > "
            f"{self.threshold:g}, AIC = n_eff ln(RSS/n) + 2k, n_eff = n / tau_int"
        )
        return out


def compare_models(
    t: np.ndarray,
    y: np.ndarray,
    single: RelaxationFit,
    double: TwoExponentialFit,
    *,
    threshold: float = 10.0,
    max_points: int = 2000,
) -> ModelComparison:
    """AIC (with n_eff = n/τ_int) and F-test of the two fits on the same window."""
    from scipy.stats import f as f_dist

    x, yy, _ = _window(t, y, single.t0, single.t0 + single.window + 1e-9, max_points)
    n = len(x)
    r1 = yy - single.predict(x)
    r2 = yy - double.predict(x)
    rss1, rss2 = float(r1 @ r1), float(r2 @ r2)
    tau_int = integrated_autocorrelation_time(r1)
    n_eff = max(n / tau_int, 6.0)
    if not (rss1 > 0 and rss2 > 0 and math.isfinite(rss2)):
        aic1 = aic2 = delta = fstat = pval = math.nan
    else:
        aic1 = n_eff * math.log(rss1 / n) + 2 * 3
        aic2 = n_eff * math.log(rss2 / n) + 2 * 5
        delta = aic1 - aic2
        dof = n_eff - 5
        fstat = ((rss1 - rss2) / 2) / (rss2 / dof) if dof > 0 else math.nan
        pval = float(f_dist.sf(fstat, 2, dof)) if dof > 0 and math.isfinite(fstat) else math.nan
    if not single.converged and not double.converged:
        preferred, reason = "none", "neither fit converged"
    elif not double.converged:
        preferred, reason = "single", f"double exponential not converged: {double.message}"
    elif not single.converged:
        preferred, reason = "double", f"single exponential not converged: {single.message}"
    elif math.isfinite(delta) and delta > threshold:
        preferred, reason = "double", f"delta AIC = {delta:.1f} > {threshold:g}"
    else:
        preferred, reason = "single", f"delta AIC = {delta:.1f} <= {threshold:g}"
    return ModelComparison(
        n, n_eff, tau_int, rss1, rss2, aic1, aic2, delta, fstat, pval, threshold, preferred,
        reason,
    )  # fmt: skip


# -- plateau ------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlateauCheck:
    """Whether a record has reached its plateau (criterion in the module notes)."""

    reached: bool
    remaining: float
    remaining_fraction: float
    fraction: float
    drift: float
    drift_error: float
    drift_consistent_with_zero: bool
    window: tuple[float, float]
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "reached": bool(self.reached),
            "remaining": _clean(self.remaining),
            "remaining_fraction": _clean(self.remaining_fraction),
            "fraction": self.fraction,
            "drift": _clean(self.drift),
            "drift_error": _clean(self.drift_error),
            "drift_consistent_with_zero": bool(self.drift_consistent_with_zero),
            "window": [_clean(v) for v in self.window],
            "reason": self.reason,
            "criterion": (
                f"remaining fitted decay at the end < {self.fraction:.0%} of the plateau, and "
                "the linear drift over the last quarter within 2 standard errors of zero"
            ),
        }


def plateau_check(
    t: np.ndarray,
    y: np.ndarray,
    fit: RelaxationFit | TwoExponentialFit | None,
    *,
    fraction: float = 0.05,
    window_fraction: float = 0.25,
) -> PlateauCheck:
    """Has ``y(t)`` reached the plateau of ``fit``? (criterion in the module notes)."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    if fit is not None:
        sel = t >= fit.t0
        t, y = t[sel], y[sel]
    if len(t) < 8:
        return PlateauCheck(False, math.nan, math.nan, fraction, math.nan, math.nan, False,
                            (math.nan, math.nan), f"only {len(t)} points")  # fmt: skip
    lo = t[-1] - window_fraction * (t[-1] - t[0])
    sel = t >= lo
    tw, yw = t[sel], y[sel]
    a = np.column_stack([np.ones_like(tw), tw - tw.mean()])
    coef, *_ = np.linalg.lstsq(a, yw, rcond=None)
    r = yw - a @ coef
    sxx = float(((tw - tw.mean()) ** 2).sum())
    se = math.sqrt(float(r @ r) / max(len(tw) - 2, 1) / sxx) if sxx > 0 else math.nan
    se *= math.sqrt(integrated_autocorrelation_time(r))
    span = float(tw[-1] - tw[0])
    drift, drift_err = float(coef[1]) * span, se * span
    scale = float(np.abs(yw).mean()) if len(yw) else 0.0
    flat = bool(abs(drift) <= 2 * drift_err + 1e-12 * max(scale, 1e-300))
    if fit is None or not fit.converged:
        why = "no converged fit" if fit is None else f"fit not converged: {fit.message}"
        return PlateauCheck(False, math.nan, math.nan, fraction, drift, drift_err, flat,
                            (float(lo), float(t[-1])), why)  # fmt: skip
    remaining = float(abs(fit.predict(np.array([t[-1]]))[0] - fit.plateau))
    frac = remaining / abs(fit.plateau) if fit.plateau != 0 else math.inf
    reasons = []
    if not frac < fraction:
        reasons.append(f"remaining decay {frac:.1%} of the plateau (>= {fraction:.0%})")
    if not flat:
        reasons.append(f"drift {drift:.3g} ± {drift_err:.2g} over the last {window_fraction:.0%}")
    reached = not reasons
    reason = "reached" if reached else "; ".join(reasons)
    return PlateauCheck(reached, remaining, frac, fraction, drift, drift_err, flat,
                        (float(lo), float(t[-1])), reason)  # fmt: skip


# -- all of it ----------------------------------------------------------------------------
@dataclass(frozen=True)
class RelaxationAnalysis:
    """Single and double exponential fits of one record, the comparison and the plateau."""

    single: RelaxationFit
    double: TwoExponentialFit
    comparison: ModelComparison
    plateau: PlateauCheck

    @property
    def preferred(self) -> RelaxationFit | TwoExponentialFit | None:
        return {"single": self.single, "double": self.double}.get(self.comparison.preferred)

    def to_dict(self) -> dict[str, Any]:
        return {
            "single": self.single.to_dict(),
            "double": self.double.to_dict(),
            "comparison": self.comparison.to_dict(),
            "plateau": self.plateau.to_dict(),
        }


def analyze_relaxation(
    t: np.ndarray,
    y: np.ndarray,
    *,
    t0: float | None = None,
    t_end: float | None = None,
    bootstrap: int = 200,
    seed: int = 0,
    threshold: float = 10.0,
    plateau_fraction: float = 0.05,
) -> RelaxationAnalysis:
    """Both fits from ``t0``, their comparison and the plateau check of the preferred one."""
    single = fit_relaxation(t, y, t0=t0, t_end=t_end, bootstrap=bootstrap, seed=seed)
    double = fit_two_exponentials(t, y, t0=t0, t_end=t_end)
    comp = compare_models(t, y, single, double, threshold=threshold)
    best = {"single": single, "double": double}.get(comp.preferred)
    tt = np.asarray(t, float)
    yy = np.asarray(y, float)
    if t_end is not None:
        yy, tt = yy[tt <= t_end], tt[tt <= t_end]
    if t0 is not None:
        yy, tt = yy[tt >= t0], tt[tt >= t0]
    plat = plateau_check(tt, yy, best, fraction=plateau_fraction)
    return RelaxationAnalysis(single, double, comp, plat)
