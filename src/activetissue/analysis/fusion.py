"""The fusion's measurements: the pair's aspect ratio, its decay, the plateau, Young's scaling.

Array computations only (the run, its files and its figures are
:mod:`activetissue.assays.fusion`'s). Lengths in R, times in τ unless a unit is given.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from activetissue.analysis.shape import (
    fit_aspect_ratio,
    hull_aspect_ratio,
    projected_aspect_ratio,
)
from activetissue.analysis.tensiometry import (
    RelaxationFit,
    SimulationUnits,
    quantity_with_physical,
)
from activetissue.units import quantity_dict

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
) -> bool:
    """The AR has decayed (amplitude > 0) for ``factor`` fitted decay times.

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
    """
    data = np.asarray(rows, dtype=float)
    if len(data) < 10:
        return False
    fit = fit_aspect_ratio(data[:, 0], data[:, 1], t0=0.0, bootstrap=bootstrap, seed=seed)
    if not (fit.converged and fit.amplitude > 0 and data[-1, 0] >= factor * fit.tau):
        return False
    return bool(
        fit.tau >= PLATEAU_PRECISION * fit.tau_error
        and fit.amplitude >= PLATEAU_PRECISION * fit.amplitude_error
    )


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


def decay_summary(fit: RelaxationFit, units: SimulationUnits) -> dict[str, Any]:
    """The fit, τ_f (τ, and min through ``units``) and AR_∞, or why they are missing."""
    ok = fit.converged
    return {
        "fit": fit.to_dict(),
        "decay_time": quantity_with_physical(
            fit.tau if ok else None,
            fit.tau_error if ok else None,
            "tau",
            units.time_s / 60,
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

    Parameters
    ----------
    fit : RelaxationFit
        The fit of the aspect ratio (τ); none without convergence.
    units : SimulationUnits
        τ in s.
    radius_ratio : float
        R_exp/R_sim.
    tension_ratio : float
        γ_exp/γ_sim.
    """
    tau = fit.tau if fit.converged else None
    err = fit.tau_error if fit.converged else None
    scale = radius_ratio / tension_ratio
    return quantity_dict(
        None if tau is None else units.time_min(tau) * scale,
        None if err is None else units.time_min(err) * scale,
        "min",
        formula="tau_f * (R_exp/R_sim) / (gamma_exp/gamma_sim) * tau_unit",
        radius_ratio=radius_ratio,
        tension_ratio=tension_ratio,
    )


def young_rescaling(
    tau_f: float | None,
    tau_f_error: float | None,
    units: SimulationUnits,
    *,
    gamma_sim: float | None,
    gamma_sim_error: float | None,
    radius_sim: float,
    time_unit_error_s: float = 0.0,
) -> dict[str, Any]:
    """τ_f in experimental minutes by Young's relation dr_a/dt ∝ γ/(η V^(1/3)).

    τ_exp = τ_f · τ_unit · (R_exp/R_sim) / (γ_exp/γ_sim), with γ_sim the measured tension
    (K, converted to dyn/cm by the units), R_sim the droplets' outer radius (R, converted
    to µm) and R_exp = the paper's R_exp/R_sim (≈ 2) × its 1,000-cell droplet's radius
    (10 R of 8 µm): 160 µm. Relative errors of τ_f, γ_sim, γ_exp and τ_unit are added in
    quadrature.
    """
    from activetissue.paper import paper_values, value

    pv = paper_values()
    exp = pv["experiment"]["ectoderm"]
    g_exp = exp["surface_tension_dyn_per_cm"]
    cells = pv["simulation"]["fusion"]["cells_per_droplet"]
    r_paper_um = cells ** (1 / 3) * value(
        pv["simulation"]["best_fit"]["ectoderm"]["length_unit_um"]
    )
    r_exp_um = 2.0 * r_paper_um
    r_sim_um = radius_sim * units.length_um
    info: dict[str, Any] = {
        "formula": "tau_f * tau_unit * (R_exp/R_sim) / (gamma_exp/gamma_sim)",
        "R_exp_um": r_exp_um,
        "R_exp_note": "the paper's R_exp/R_sim ~ 2 at its 1,000-cell droplets (10 R of 8 um)",
        "R_sim_um": r_sim_um,
        "radius_ratio": r_exp_um / r_sim_um,
        "gamma_exp_dyn_per_cm": value(g_exp),
        "gamma_sim_dyn_per_cm": None
        if gamma_sim is None
        else units.tension_dyn_per_cm_of(gamma_sim),
    }
    if gamma_sim is None or not gamma_sim > 0:
        return quantity_dict(None, None, "min", note="no positive measured surface tension",
                             **info)  # fmt: skip
    ratio = value(g_exp) / units.tension_dyn_per_cm_of(gamma_sim)
    info["tension_ratio"] = ratio
    if tau_f is None:
        return quantity_dict(None, None, "min", note="no converged fit of the aspect ratio",
                             **info)  # fmt: skip
    t = units.time_min(tau_f) * info["radius_ratio"] / ratio
    rel = [
        (tau_f_error or 0.0) / tau_f,
        (gamma_sim_error or 0.0) / gamma_sim,
        float(g_exp["error"]) / float(g_exp["value"]) if isinstance(g_exp, dict) else 0.0,
        time_unit_error_s / units.time_s,
    ]
    return quantity_dict(t, t * math.sqrt(sum(r * r for r in rel)), "min", **info)
