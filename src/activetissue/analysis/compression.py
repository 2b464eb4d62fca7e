"""The tensiometer's measurements: from a force curve and a plateau geometry to τ_r, γ, E.

Pure computations on arrays and on the geometry's record (no files, no simulation): the
compression assay (:mod:`activetissue.assays.compression`) calls them on a run as it ends
and on a finished run read back from its files.

- :func:`compression_measurements`: the relaxation fits (single exponential, the paper's;
  two exponentials and their AIC comparison, :mod:`activetissue.analysis.relaxation`), F_eq,
  the plateau check, R1, R2, R3 and γ by both forms of Laplace's law, the cap form, and the
  Hertz modulus of the loading (:func:`hertz_from_loading`);
- :func:`r1_r2_fitted`: whether the profile circle determines R1 and R2;
- :func:`combine_seeds`: mean ± standard deviation of each measurement over runs.

Lengths in R, times in τ, forces in K·R, tensions in K; each quantity also carries its
physical value, the units' errors included
(:meth:`~activetissue.analysis.tensiometry.SimulationUnits.quantity`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from activetissue.analysis.relaxation import RelaxationFit, analyze_relaxation
from activetissue.analysis.tensiometry import (
    SimulationUnits,
    cap_radius,
    fit_hertz,
    propagate_error,
    surface_tension_contact,
    surface_tension_equatorial,
)
from activetissue.errors import UserError


def r1_r2_fitted(geo: dict[str, Any]) -> tuple[bool, str]:
    """Whether the profile circle determines R1 and R2, and if not why (with the numbers).

    Fitted: a circle through >= 4 profile bins, 0 < R2 <= 3 R1 (a flatter side profile has
    no curvature to measure) and R2's block error below half of R2.
    """
    r1, r2 = geo.get("R1", math.nan), geo.get("R2", math.nan)
    err = (geo.get("errors") or {}).get("R2")
    points = geo.get("circle_points", 0) or 0
    if not (math.isfinite(r1) and math.isfinite(r2)):
        return False, (
            "no circle: fewer than 3 profile bins between the contact layers "
            f"(z {geo.get('z_contact_bottom', math.nan):.3g} to "
            f"{geo.get('z_contact_top', math.nan):.3g} R)"
        )
    if points < 4:
        return False, f"the circle rests on only {points} profile bins"
    if not 0 < r2 <= 3 * r1:
        return False, (
            f"the side profile is nearly flat: R2 = {r2:.3g} R against R1 = {r1:.3g} R "
            "(R2 > 3 R1), no curvature at the equator to measure"
        )
    if err is not None and math.isfinite(err) and err > 0.5 * r2:
        return False, f"R2 = {r2:.3g} ± {err:.2g} R is not determined (error > R2/2)"
    return True, ""


def hertz_from_loading(
    time: np.ndarray,
    force: np.ndarray,
    wall_z: np.ndarray,
    t_stop: float,
    radius: float,
    units: SimulationUnits,
    *,
    poisson_ratio: float = 0.5,
    max_points: int = 2000,
) -> dict[str, Any]:
    """Young's modulus from the loading (plate travel to the stop) by Hertz, K/R and Pa.

    d is the top plate's travel from its start; the contact point d0 is fitted
    (:func:`activetissue.analysis.tensiometry.fit_hertz`, two plates, ν = 0.5, R the
    droplet's initial z-radius). The loading is viscous as well as elastic (the plate moves
    at ``wall_speed`` through an overdamped tissue), so this is an upper bound of the
    elastic modulus. Pa: E (K/R) × force unit / (length unit)², since 1 dyn/cm² = 0.1 Pa.
    """
    t = np.asarray(time, float)
    f = np.asarray(force, float)
    z = np.asarray(wall_z, float)
    load = (t <= t_stop) & np.isfinite(f)
    touched = np.nonzero(load & (f > 0))[0]
    convention = "F = (4/3) E/(1 - nu^2) sqrt(R) (d/2)^(3/2), nu = 0.5, d0 fitted"
    if len(touched) < 4:
        return units.quantity(
            None,
            None,
            "K/R",
            "Pa",
            convention=convention,
            note=f"only {len(touched)} loading samples in contact",
        )
    i0 = max(int(touched[0]) - 20, 0)
    idx = np.arange(i0, int(np.nonzero(load)[0][-1]) + 1)
    if len(idx) > max_points:
        idx = idx[np.linspace(0, len(idx) - 1, max_points).astype(int)]
    travel = z[0] - z[idx]
    hz = fit_hertz(travel, f[idx], radius, poisson_ratio=poisson_ratio, geometry="two_plates")
    ok = hz.converged
    return units.quantity(
        hz.young_modulus if ok else None,
        hz.young_modulus_error if ok else None,
        "K/R",
        "Pa",
        convention=convention,
        points=hz.n_points,
        contact_offset=hz.contact_offset if ok else None,
        note="" if ok else hz.message,
    )


@dataclass(frozen=True)
class CompressionMeasurement:
    """Every measurement of one compression (:func:`compression_measurements`).

    Attributes
    ----------
    fields : dict
        The summary's fields: τ_r, F_eq, R1–R3, γ by both Laplace forms, the relaxation
        fits and their comparison, the plateau check, the Hertz modulus (each with its
        units and errors).
    fit : RelaxationFit
        The single exponential + constant fit of the relaxation (the paper's).
    """

    fields: dict[str, Any]
    fit: RelaxationFit

    def to_dict(self) -> dict[str, Any]:
        """The summary's fields (JSON-able)."""
        return dict(self.fields)


def compression_measurements(
    time: np.ndarray,
    force: np.ndarray,
    wall_z: np.ndarray,
    t_stop: float,
    geo: dict[str, Any],
    units: SimulationUnits,
    *,
    setup: dict[str, Any] | None = None,
    fit_delay: float = 0.0,
    bootstrap: int = 200,
    seed: int = 0,
    aic_threshold: float = 10.0,
) -> CompressionMeasurement:
    """Every measurement of one compression from its force curve and plateau geometry.

    τ_r of the single exponential + constant (the paper's); the two-exponential fit and
    the AIC comparison (:mod:`activetissue.analysis.relaxation`); F_eq of the preferred
    model; the plateau check; R1, R2, R3 and γ by both Laplace forms (and, when R1, R2 are
    not fitted, the contact form with R1 = R2 = the largest radius of the profile); the
    Hertz modulus of the loading.

    Returns
    -------
    CompressionMeasurement
        The summary's fields and the single fit.
    """
    t = np.asarray(time, float)
    f = np.asarray(force, float)
    ana = analyze_relaxation(t, f, t0=t_stop + fit_delay, bootstrap=bootstrap, seed=seed,
                             threshold=aic_threshold)  # fmt: skip
    fit, double = ana.single, ana.double
    best = ana.preferred
    res = _measurements(fit, best, geo, units)
    res["relaxation"] = ana.to_dict()
    res["preferred_model"] = ana.comparison.preferred
    res["plateau"] = ana.plateau.to_dict()
    for key, tau, err in (
        ("relaxation_time_fast", double.tau_fast, double.errors[2]),
        ("relaxation_time_slow", double.tau_slow, double.errors[4]),
    ):
        ok = double.converged
        res[key] = units.quantity(
            tau if ok else None, err if ok else None, "tau", "min",
            note="" if ok else double.message,
        )  # fmt: skip
    res["F_eq_single"] = units.quantity(
        fit.plateau if fit.converged else None,
        fit.plateau_error if fit.converged else None,
        "K*R",
        "dyn",
    )
    radius = (setup or {}).get("initial_z_radius")
    if radius:
        res["young_modulus"] = hertz_from_loading(t, f, wall_z, t_stop, radius, units)
    if (setup or {}).get("compression"):
        res.update(_cap_form(res, 0.5 * float(setup["compression"]), units))
    return CompressionMeasurement(res, fit)


def _cap_form(res: dict[str, Any], depth: float, units: SimulationUnits) -> dict[str, Any]:
    """The contact form with R3 from the squeeze's geometry instead of the touching cells.

    Once the stress has relaxed about one cell touches each plate at a time, and √(2⟨ρ²⟩)
    of so few cells is a noisy, high estimate of the contact disc; the disc of a sphere of
    radius R1 flattened by ``depth`` (half the compression, R) on each side is
    √(depth (2 R1 − depth)) (docs/reproduction.md, section 6).
    """
    F, R1, R2 = res["F_eq"], res["R1"], res["R2"]
    r3 = gamma = gamma_err = None
    note = ""
    if F["value"] is None:
        note = "not computed: no converged relaxation fit"
    elif not R1.get("fitted"):
        note = f"not computed: R1, R2 not fitted ({R1.get('note', '')})"
    else:
        r3 = cap_radius(R1["value"], depth)
        args = {"F_eq": F["value"], "R1": R1["value"], "R2": R2["value"]}

        def law(F_eq: float, R1: float, R2: float) -> float:
            return surface_tension_contact(F_eq, R1, R2, cap_radius(R1, depth))

        gamma = law(**args)
        gamma_err = propagate_error(
            law, args, {"F_eq": F["error"], "R1": R1["error"], "R2": R2["error"]}
        )
    return {
        "R3_cap": units.quantity(r3, None, "R", "um", depth=depth),
        "surface_tension_cap": units.quantity(
            gamma, gamma_err, "K", "dyn/cm",
            law="F_eq/(pi R3^2) = (1/R2 + 1/R1) gamma, R3 = sqrt(d (2 R1 - d)), d = half the "
            "compression", note=note,
        ),
    }  # fmt: skip


def _measurements(fit, best, geo: dict[str, Any], units: SimulationUnits) -> dict[str, Any]:
    """Summary fields from the relaxation fit and the plateau geometry.

    ``fit`` is the single exponential (τ_r), ``best`` the preferred model (F_eq, γ).
    """
    ok = fit.converged
    tau = fit.tau if ok else None
    tau_err = fit.tau_error if ok else None
    okb = best is not None and best.converged
    F = best.plateau if okb else None
    F_err = best.plateau_error if okb else None
    e = geo["errors"]
    fitted, why = r1_r2_fitted(geo)
    res: dict[str, Any] = {
        "fit": fit.to_dict(),
        "relaxation_time": units.quantity(
            tau, tau_err, "tau", "min", note="" if ok else fit.message
        ),
        "F_eq": units.quantity(F, F_err, "K*R", "dyn"),
        "R1": units.quantity(geo["R1"], e["R1"], "R", "um", fitted=fitted, note=why),
        "R2": units.quantity(geo["R2"], e["R2"], "R", "um", fitted=fitted, note=why),
        "R3": units.quantity(
            geo["R3"],
            e["R3"],
            "R",
            "um",
            note=(
                ""
                if geo["contacts_top_mean"] >= 3
                else f"only {geo['contacts_top_mean']:.2g} cells touch the upper plate on average; "
                "R3 (mean over frames with contacts) is poorly determined"
            ),
        ),
        "R3_circle": units.quantity(geo.get("R3_circle"), None, "R", "um"),
        "geometry": {k: v for k, v in geo.items() if k != "errors"},
    }
    if ok:
        res["relaxation_time"]["covariance_error"] = fit.covariance_errors[2]
    R_max = geo.get("profile_max", math.nan)
    values = {"F_eq": F if okb else math.nan, "R1": geo["R1"], "R2": geo["R2"], "R3": geo["R3"]}
    errors = {"F_eq": F_err, "R1": e["R1"], "R2": e["R2"], "R3": e["R3"]}
    laws = (
        ("surface_tension", surface_tension_contact, "F_eq R1 R2 R3",
         "F_eq/(pi R3^2) = (1/R2 + 1/R1) gamma", values),
        ("surface_tension_equatorial", surface_tension_equatorial, "F_eq R1 R2",
         "F_eq/(pi R1^2) = (1/R2 - 1/R1) gamma", values),
        ("surface_tension_R3", surface_tension_contact, "F_eq R1 R2 R3",
         "F_eq/(pi R3^2) = (2/R_max) gamma, R1 = R2 = R_max the largest profile radius",
         {**values, "R1": R_max, "R2": R_max}),
    )  # fmt: skip
    for key, law, names, text, vals in laws:
        args = {k: vals[k] for k in names.split()}
        gamma = gamma_err = None
        note = "" if okb else "not computed: no converged relaxation fit"
        if key != "surface_tension_R3" and okb and not fitted:
            note = f"not computed: R1, R2 not fitted ({why})"
        elif okb and not all(math.isfinite(v) for v in args.values()):
            note = "not computed: geometry undetermined"
        elif okb:
            try:
                gamma = law(**args)
                errs = errors if key != "surface_tension_R3" else {**errors, "R1": 0, "R2": 0}
                gamma_err = propagate_error(law, args, errs)
            except UserError as exc:  # the equatorial form needs R2 < R1
                note = str(exc)
        res[key] = units.quantity(gamma, gamma_err, "K", "dyn/cm", law=text, note=note)
    return res


SEED_KEYS = (
    "relaxation_time",
    "relaxation_time_fast",
    "relaxation_time_slow",
    "F_eq",
    "F_eq_single",
    "R1",
    "R2",
    "R3",
    "surface_tension",
    "surface_tension_equatorial",
    "surface_tension_R3",
    "surface_tension_cap",
    "young_modulus",
)


def combine_seeds(runs: list[dict[str, Any]], keys: tuple[str, ...] = SEED_KEYS) -> dict[str, Any]:
    """Mean ± standard deviation over runs (seeds) of each measurement, sim and physical.

    A run whose value is missing does not count; ``n`` says how many did. The standard
    deviation (the spread of single runs) is the error; ``sem`` is that over √n.
    """
    out: dict[str, Any] = {"runs": len(runs)}
    for key in keys:
        vals, phys, unit, punit, notes = [], [], None, None, []
        for r in runs:
            q = r.get(key) or {}
            unit = q.get("unit", unit)
            if q.get("value") is None:
                if q.get("note"):
                    notes.append(q["note"])
                continue
            vals.append(float(q["value"]))
            p = q.get("physical") or {}
            punit = p.get("unit", punit)
            if p.get("value") is not None:
                phys.append(float(p["value"]))
        entry: dict[str, Any] = {"n": len(vals), "values": vals, "unit": unit}

        def stats(v: list[float]) -> tuple[float | None, float | None, float | None]:
            if not v:
                return None, None, None
            sd = float(np.std(v, ddof=1)) if len(v) > 1 else None
            return float(np.mean(v)), sd, None if sd is None else sd / math.sqrt(len(v))

        entry["value"], entry["error"], entry["sem"] = stats(vals)
        if punit is not None:
            pv, pe, ps = stats(phys)
            entry["physical"] = {"value": pv, "error": pe, "sem": ps, "unit": punit}
        if notes:
            entry["notes"] = sorted(set(notes))
        out[key] = entry
    out["plateau_reached"] = sum(bool((r.get("plateau") or {}).get("reached")) for r in runs)
    out["preferred_model"] = [r.get("preferred_model") for r in runs]
    out["r1_r2_fitted"] = sum(bool((r.get("R1") or {}).get("fitted")) for r in runs)
    return out
