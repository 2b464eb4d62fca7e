"""The fusion's measurements: the pair's aspect ratio, its decay, the plateau, Young's scaling.

Array computations only (the run, its files and its figures are
:mod:`activetissue.assays.fusion`'s). Lengths in R, times in τ unless a unit is given.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from activetissue.analysis.relaxation import RelaxationFit
from activetissue.analysis.shape import (
    fit_aspect_ratio,
    hull_aspect_ratio,
    projected_aspect_ratio,
)
from activetissue.analysis.tensiometry import SimulationUnits
from activetissue.units import power_relative_error, quantity_dict, scaled_with_error

COLUMNS = ["time", "aspect_ratio", "major", "minor", "aspect_ratio_2d", "major_2d", "minor_2d"]
"""The columns of ``aspect_ratio.csv``: the 3D hull's AR and axes, then the 2D projection's."""

PLATEAU_PRECISION = 3.0
"""A run stops at its plateau only once τ_f and the decay's amplitude are each at least this
many block-bootstrap errors from zero."""

PLATEAU_BOOTSTRAP = 50
"""Fewest block-bootstrap refits behind a plateau stop (the run's ``bootstrap`` if more, with
its seed, so that a run stops only where its final fit finds the plateau too)."""


def aspect_ratio_row(positions: np.ndarray, time: float, view_axis: int = 2) -> list[float]:
    """One row of ``aspect_ratio.csv`` (:data:`COLUMNS`): time, 3D AR, major, minor, 2D AR,
    major, minor.

    Parameters
    ----------
    positions : (N, 3) array
        Cell centres (R).
    time : float
        Time of the measurement (τ).
    view_axis : int
        Axis (0, 1, 2) the 2D projection looks along.
    """
    h3 = hull_aspect_ratio(positions)
    h2 = projected_aspect_ratio(positions, view_axis)
    return [time, h3.aspect_ratio, h3.major, h3.minor, h2.aspect_ratio, h2.major, h2.minor]


def plateau_reached(
    rows: list[list[float]] | np.ndarray,
    factor: float,
    bootstrap: int = PLATEAU_BOOTSTRAP,
    seed: int = 0,
    decay_start: str = "contact",
) -> bool:
    """The AR has decayed (amplitude > 0) for ``factor`` fitted decay times since the
    decay's start (:func:`decay_start_time`).

    A converged fit of a *rising* aspect ratio (a dumbbell filling into a cylinder, or
    inter-diffusion) is no plateau of fusion, however long ago its time constant. The fit's
    errors are block-bootstrap ones, as in the final fit: the covariance errors ignore that
    the AR's noise is correlated over hundreds of τ and call a decay time determined that
    the final fit then finds undetermined. A fit that only just converges does not stop
    the run either (:data:`PLATEAU_PRECISION`): another bootstrap could undo it.

    Parameters
    ----------
    rows : rows of ``aspect_ratio.csv``
        Time (τ) first, the hull AR second (:data:`COLUMNS`).
    factor : float
        How many decay times τ_f the series must span.
    bootstrap : int
        Block-bootstrap refits of the fit.
    seed : int
        Seed of the bootstrap.
    decay_start : {"contact", "onset"}
        Where the fitted exponential starts (:func:`decay_start_time`).
    """
    data = np.asarray(rows, dtype=float)
    if len(data) < 10:
        return False
    # The final fit and its verdict, so that a run never stops where its summary finds no τ_f.
    fit = fit_fusion_decay(
        data[:, 0], data[:, 1], decay_start=decay_start, bootstrap=bootstrap, seed=seed
    )
    if not (fit.converged and data[-1, 0] - fit.t0 >= factor * fit.tau):
        return False
    return bool(
        fit.tau >= PLATEAU_PRECISION * fit.tau_error
        and fit.amplitude >= PLATEAU_PRECISION * fit.amplitude_error
    )


FEW_DECAY_TIMES = 3.0
"""A fusion fit needs a record of at least this many decay times τ_f: over a shorter one the
plateau AR_∞ is an extrapolation of the first part of the decay."""

PLATEAU_DRIFT = 0.05
"""A fusion's record has reached its plateau when, besides little decay left, its drift over
the last quarter is within 2 standard errors of zero or under this fraction of the decay's
amplitude."""

SAMPLES_PER_DECAY = 3.0
"""A fusion fit needs τ_f of at least this many sampling intervals: a faster "decay" is the
first few measurements (the pair settling where it was placed), not resolved as a decay."""


def decay_only(fit: RelaxationFit) -> RelaxationFit:
    """The fit, marked not converged where the aspect ratio rises: a rise is no fusion."""
    if not (fit.converged and fit.amplitude <= 0):
        return fit
    return replace(
        fit,
        converged=False,
        message=(
            f"the aspect ratio rises (amplitude {fit.amplitude:.3g} < 0, tau {fit.tau:.3g}): "
            "no fusion decay"
        ),
    )


def fusion_verdict(fit: RelaxationFit, time: np.ndarray, aspect_ratio: np.ndarray) -> RelaxationFit:
    """The fit of a fusion's aspect ratio, marked not converged unless it measures τ_f.

    On top of the fit's own checks (:func:`activetissue.analysis.relaxation.fit_relaxation`)
    and a decay (:func:`decay_only`), a τ_f is reported only when

    * the record spans at least :data:`FEW_DECAY_TIMES` × τ_f (else the plateau is
      extrapolated from the start of the decay);
    * τ_f is at least :data:`SAMPLES_PER_DECAY` sampling intervals (else the fitted decay
      is the first few measurements: the pair settling where it was placed);
    * the record has reached the fitted plateau
      (:func:`~activetissue.analysis.relaxation.plateau_check`: little decay left, and no
      drift over its last quarter beyond its noise or :data:`PLATEAU_DRIFT` of the decay).

    The message names the first check that fails; the fitted values are kept for
    inspection.

    Parameters
    ----------
    fit : RelaxationFit
        AR(t) = AR_∞ + A exp(−t/τ_f), times in τ.
    time : array_like
        The times of the record it was fitted to (τ).
    aspect_ratio : array_like
        The record's aspect ratios.
    """
    from activetissue.analysis.relaxation import plateau_check

    fit = decay_only(fit)
    if not fit.converged:
        return fit
    t = np.asarray(time, float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else math.nan
    reason = ""
    if fit.window < FEW_DECAY_TIMES * fit.tau:
        reason = (
            f"the record ({fit.window:.4g}) is shorter than {FEW_DECAY_TIMES:g} decay times "
            f"(tau_f = {fit.tau:.4g} ± {fit.tau_error:.2g}): the plateau AR = "
            f"{fit.plateau:.3g} is an extrapolation; run longer"
        )
    elif fit.tau < SAMPLES_PER_DECAY * dt:
        reason = (
            f"tau_f = {fit.tau:.3g} is under {SAMPLES_PER_DECAY:g} sampling intervals "
            f"({dt:.3g}): the fitted decay is the first measurements (the pair settling), "
            "not a fusion resolved in time"
        )
    else:
        plateau = plateau_check(t, np.asarray(aspect_ratio, float), fit)
        # A drift that is significant but a few per cent of the decay is the plateau of a
        # long, quiet record (a movie's AR quantised by its pixels), not a decay still on.
        small = abs(plateau.drift) <= PLATEAU_DRIFT * abs(fit.amplitude)
        left = plateau.remaining_fraction < plateau.fraction
        if fit.plateau < 1.0:
            # major ≥ minor for every hull: a plateau below 1 is no shape, only an
            # exponential continued past the record's end
            reason = (
                f"the plateau AR = {fit.plateau:.3g} is below 1, which no shape has: the "
                "decay's end is not in the record; run longer"
            )
        elif not (plateau.reached or (left and small)):
            reason = f"the plateau AR = {fit.plateau:.3g} is not reached ({plateau.reason})"
    if not reason:
        return fit
    return replace(fit, converged=False, message=reason)


EXCESS_FRACTIONS = {"onset": 0.9, "half": 0.5, "one_over_e": 1.0 / math.e}
"""Fractions of the starting excess AR − 1 whose crossing times :func:`excess_fall_times`
reads: the decay's onset (10 % gone), its half and its 1/e."""


def excess_fall_times(
    time: np.ndarray, aspect_ratio: np.ndarray, smooth: float = 1000.0
) -> dict[str, float | None]:
    """When the aspect ratio's excess over 1 first falls to fractions of its start (no fit).

    A fusing pair's AR can hold for a long time while the neck forms and only then decay,
    which one exponential from the start does not describe (:func:`fusion_verdict` then
    gives no τ_f); these times are read from the record itself. The AR is a running mean
    over ``smooth`` (in the units of ``time``), and the starting excess the mean of its
    first ``smooth``. Each entry of :data:`EXCESS_FRACTIONS` maps to the first time the
    smoothed excess is below that fraction of the start, or None if it never is (or the
    AR does not start above 1).

    Parameters
    ----------
    time : ndarray
        Measurement times, increasing (τ).
    aspect_ratio : ndarray
        The aspect ratio at those times.
    smooth : float
        Width of the running mean (τ).
    """
    t = np.asarray(time, dtype=float)
    ar = np.asarray(aspect_ratio, dtype=float)
    out: dict[str, float | None] = dict.fromkeys(EXCESS_FRACTIONS)
    if len(t) < 2:
        return out
    step = float(np.median(np.diff(t)))
    half = int(round(0.5 * smooth / step)) if step > 0 else 0
    # a centred running mean, shortened at the ends
    n = len(ar)
    sums = np.concatenate(([0.0], np.cumsum(ar)))
    idx = np.arange(n)
    lo, hi = np.clip(idx - half, 0, n), np.clip(idx + half + 1, 0, n)
    mean = (sums[hi] - sums[lo]) / (hi - lo)
    start = float(ar[t <= t[0] + smooth].mean()) - 1.0
    if not start > 0:
        return out
    for name, fraction in EXCESS_FRACTIONS.items():
        below = np.flatnonzero(mean - 1.0 < fraction * start)
        out[name] = float(t[below[0]]) if len(below) else None
    return out


def decay_start_time(
    time: np.ndarray, aspect_ratio: np.ndarray, decay_start: str = "contact"
) -> float | None:
    """The time (τ) the fusion's exponential is fitted from, or None with no onset yet.

    ``"contact"`` is 0, the paper's fit of the whole record. ``"onset"`` is the first time
    the excess has fallen by a tenth (:func:`excess_fall_times`): a pair whose AR holds
    while the neck forms, and only then decays, is an exponential from there. Since an
    exponential has no memory, any start inside the decay gives the same τ_f; the onset is
    the earliest such start that the record itself fixes.
    """
    if decay_start == "contact":
        return 0.0
    if decay_start == "onset":
        return excess_fall_times(time, aspect_ratio)["onset"]
    raise ValueError(f"decay_start: {decay_start!r} is not 'contact' or 'onset'")


def fit_fusion_decay(
    time: np.ndarray,
    aspect_ratio: np.ndarray,
    *,
    decay_start: str = "contact",
    bootstrap: int = 200,
    seed: int = 0,
) -> RelaxationFit:
    """Fit AR(t) = AR_∞ + A exp(−(t − t₀)/τ_f) from :func:`decay_start_time` on, and judge
    it (:func:`fusion_verdict`).

    With ``decay_start="onset"`` and no onset in the record (its excess never falls by a
    tenth), the fit from contact is returned, marked not converged.

    Parameters
    ----------
    time : ndarray
        Measurement times, increasing (τ).
    aspect_ratio : ndarray
        The aspect ratio at those times.
    decay_start : {"contact", "onset"}
        Where the exponential starts (:func:`decay_start_time`).
    bootstrap : int
        Block-bootstrap refits for the errors.
    seed : int
        Seed of the bootstrap.
    """
    t = np.asarray(time, dtype=float)
    ar = np.asarray(aspect_ratio, dtype=float)
    start = decay_start_time(t, ar, decay_start)
    fit = fit_aspect_ratio(
        t, ar, t0=0.0 if start is None else start, bootstrap=bootstrap, seed=seed
    )
    if start is None:
        return replace(
            fit,
            converged=False,
            message=(
                f"no onset: the excess AR - 1 has not fallen to "
                f"{EXCESS_FRACTIONS['onset']:.0%} of its start in the record; run longer"
            ),
        )
    keep = t >= start
    return fusion_verdict(fit, t[keep], ar[keep])


def decay_summary(fit: RelaxationFit, units: SimulationUnits) -> dict[str, Any]:
    """The fit, τ_f (τ, and min through ``units``, their errors included) and AR_∞, or why
    they are missing."""
    ok = fit.converged
    return {
        "fit": fit.to_dict(),
        "decay_time": units.quantity(
            fit.tau if ok else None,
            fit.tau_error if ok else None,
            "tau",
            "min",
            note="" if ok else fit.message,
        ),
        "AR_inf": quantity_dict(
            fit.plateau if ok else None, fit.plateau_error if ok else None, "1"
        ),
    }


def rescaled_decay_time(
    fit: RelaxationFit, units: SimulationUnits, radius_ratio: float, tension_ratio: float
) -> dict[str, Any]:
    """τ_f in experimental minutes with fixed ratios: τ_f · τ · (R_exp/R_sim)/(γ_exp/γ_sim).

    The paper's way (R_exp/R_sim ≈ 2, γ_exp/γ_sim ≈ 23, its own model's tension). The error
    adds the time unit's to the fit's.

    Parameters
    ----------
    fit : RelaxationFit
        The fit of the aspect ratio (τ); none without convergence.
    units : SimulationUnits
        τ in s, with its error.
    radius_ratio : float
        R_exp/R_sim.
    tension_ratio : float
        γ_exp/γ_sim.
    """
    tau = fit.tau if fit.converged else None
    err = fit.tau_error if fit.converged else None
    scale = radius_ratio / tension_ratio
    value, error = scaled_with_error(
        tau, err, units.time_s / 60.0 * scale, units.relative_errors[1]
    )
    return quantity_dict(
        value,
        error,
        "min",
        formula="tau_f * (R_exp/R_sim) / (gamma_exp/gamma_sim) * tau_unit",
        radius_ratio=radius_ratio,
        tension_ratio=tension_ratio,
        tension_source=f"fixed ratio gamma_exp/gamma_sim = {tension_ratio:g} (the paper's is 23)",
        note="" if tau is not None else fit.message,
    )


PAPER_AGGREGATE_RADIUS = "the paper's R_exp/R_sim ~ 2 at its 1,000-cell droplets (10 R of 8 um)"


def paper_aggregate_radius_um() -> float:
    """The experiment's aggregate radius the paper rescales to (µm): its R_exp/R_sim ≈ 2 times
    its 1,000-cell droplet's radius, 1000^(1/3) R of 8 µm, = 160 µm."""
    from activetissue.paper import paper_values, value

    pv = paper_values()
    cells = pv["simulation"]["fusion"]["cells_per_droplet"]
    r_paper_um = cells ** (1 / 3) * value(
        pv["simulation"]["best_fit"]["ectoderm"]["length_unit_um"]
    )
    return 2.0 * r_paper_um


def young_rescaling(
    tau_f: float | None,
    tau_f_error: float | None,
    units: SimulationUnits,
    *,
    gamma_sim: float | None,
    gamma_sim_error: float | None,
    radius_sim: float,
    time_unit_error_s: float | None = None,
    radius_exp_um: float | None = None,
    gamma_exp: tuple[float, float] | None = None,
    tension_source: str | None = None,
) -> dict[str, Any]:
    """τ_f in experimental minutes by Young's relation dr_a/dt ∝ γ/(η V^(1/3)).

    τ_exp = τ_f · τ_unit · (R_exp/R_sim) / (γ_exp/γ_sim), with γ_sim the model's tension
    (K, converted to dyn/cm by the units), R_sim the droplets' outer radius (R, converted
    to µm) and R_exp the experiment's aggregates (default: the paper's R_exp/R_sim ≈ 2 ×
    its 1,000-cell droplet's radius, 10 R of 8 µm: 160 µm). The units enter as
    τ_unit · (K·R) / R², so their errors add as those powers; the relative errors of τ_f,
    γ_sim and γ_exp add in quadrature with them.

    Parameters
    ----------
    tau_f : float or None
        The fitted decay time (τ); None: no converged fit.
    tau_f_error : float or None
        Its error (τ).
    units : SimulationUnits
        The preset's units, with their errors.
    gamma_sim : float or None
        The model's surface tension (K).
    gamma_sim_error : float or None
        Its error (K).
    radius_sim : float
        The simulated droplets' mean outer radius (R).
    time_unit_error_s : float, optional
        The time unit's error (s); default that of ``units``.
    radius_exp_um : float, optional
        The experiment's aggregate radius (µm); default the paper's 160 µm.
    gamma_exp : (float, float), optional
        The experiment's surface tension and its error (dyn/cm); default the paper's
        ectoderm, 0.8 ± 0.2 dyn/cm.
    tension_source : str
        Where ``gamma_sim`` comes from, recorded.
    """
    from activetissue.paper import paper_values, value

    if gamma_exp is None:
        g = paper_values()["experiment"]["ectoderm"]["surface_tension_dyn_per_cm"]
        gamma_exp = (value(g), float(g["error"]) if isinstance(g, dict) else 0.0)
    g_exp, g_exp_err = float(gamma_exp[0]), float(gamma_exp[1] or 0.0)
    r_exp_um = radius_exp_um if radius_exp_um is not None else paper_aggregate_radius_um()
    r_sim_um = radius_sim * units.length_um
    info: dict[str, Any] = {
        "formula": "tau_f * tau_unit * (R_exp/R_sim) / (gamma_exp/gamma_sim)",
        "R_exp_um": r_exp_um,
        "R_exp_note": PAPER_AGGREGATE_RADIUS if radius_exp_um is None else "given",
        "R_sim_um": r_sim_um,
        "radius_ratio": r_exp_um / r_sim_um,
        "gamma_exp_dyn_per_cm": g_exp,
        "gamma_exp_error_dyn_per_cm": g_exp_err,
        "gamma_sim": gamma_sim,
        "gamma_sim_error": gamma_sim_error,
        "gamma_sim_dyn_per_cm": None
        if gamma_sim is None
        else units.tension_dyn_per_cm_of(gamma_sim),
        "tension_source": tension_source or ("measured" if gamma_sim is not None else None),
    }
    if gamma_sim is None or not gamma_sim > 0:
        return quantity_dict(None, None, "min", note="no positive surface tension of the model",
                             **info)  # fmt: skip
    ratio = g_exp / units.tension_dyn_per_cm_of(gamma_sim)
    info["tension_ratio"] = ratio
    if tau_f is None:
        return quantity_dict(None, None, "min", note="no converged fit of the aspect ratio",
                             **info)  # fmt: skip
    t = units.time_min(tau_f) * info["radius_ratio"] / ratio
    rl, rt, rf = units.relative_errors
    if time_unit_error_s is not None:
        rt = time_unit_error_s / units.time_s
    # τ_exp ∝ τ_unit · R_unit⁻² · F_unit: the time once, the length twice (R_sim and γ_sim),
    # the force once (γ_sim)
    rel_units = power_relative_error((1, -2, 1), (rt, rl, rf))
    rel = [
        (tau_f_error or 0.0) / tau_f,
        (gamma_sim_error or 0.0) / gamma_sim,
        g_exp_err / g_exp if g_exp else 0.0,
        rel_units,
    ]
    info["units_relative_error"] = rel_units
    info["statistical_error"] = t * math.sqrt(sum(r * r for r in rel[:3]))
    return quantity_dict(t, t * math.sqrt(sum(r * r for r in rel)), "min", **info)
