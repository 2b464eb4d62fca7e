"""Tissue surface tensiometry: relaxation fits, Laplace's law, Hertz modulus, units.

Relaxation fit
--------------
After the plates stop, the force on the upper plate relaxes as
F(t) = F_eq + A exp(−(t − t0)/τ_r); the fit, its two uncertainties (covariance and
moving-block bootstrap) and when it counts as not converged are described in
:mod:`activetissue.analysis.relaxation`, whose names this module re-exports.

Laplace's law (force F on the plate, R1 equatorial radius, R2 radius of curvature of the
profile at the equator, R3 radius of the contact disc with the plate)
---------------------------------------------------------------------------------------
- contact form (used for simulated aggregates): F/(π R3²) = γ (1/R2 + 1/R1): the pressure
  jump times the contact area;
- equatorial ("modified") form (experiments): F/(π R1²) = γ (1/R2 − 1/R1): force balance
  across the equatorial plane, pressure γ(1/R1 + 1/R2) on π R1² minus the tension 2π R1 γ.
  It needs R2 < R1 (a profile more curved than the equator), else γ is undefined.

Hertz modulus
-------------
A sphere of radius R pressed by a distance d onto a rigid plate: F = (4/3) E* √R d^(3/2),
with the contact modulus E* = E/(1 − ν²) (the plate rigid). Between two parallel plates
(the tensiometer) both contacts carry the same F, each indented by d/2 of the total plate
travel d: F = (4/3) E* √R (d/2)^(3/2). ν defaults to 0.5 (incompressible tissue).

Units
-----
Simulation units: length R, time τ, force K·R, surface tension K (force/length). The
paper's ectoderm conversion is R = 8 µm, τ = 4 s, K·R = 3e-4 dyn, so the tension unit is
3e-4 dyn / 8e-4 cm = 0.375 dyn/cm. :class:`SimulationUnits` holds a conversion.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import curve_fit

from activetissue.errors import UserError
from activetissue.units import power_relative_error, quantity_dict, scaled_with_error

# Forces in dyn per unit (1 dyn = 1e-5 N; a balance reading of 1 mg weighs g·1 mg).
FORCE_UNITS = {"dyn": 1.0, "N": 1e5, "mN": 1e2, "uN": 0.1, "nN": 1e-4, "mg": 0.980665}
DYN_PER_CM2_TO_PA = 0.1
HERTZ_GEOMETRIES = ("two_plates", "sphere_on_plate")


# -- units ------------------------------------------------------------------------------
@dataclass(frozen=True)
class SimulationUnits:
    """Conversion from simulation units to physical units.

    Parameters
    ----------
    length_um : float
        The length unit R in µm (paper: 8).
    time_s : float
        The time unit τ in s (paper: 4).
    force_dyn : float
        The force unit K·R in dyn (paper: 3e-4).
    length_error_um : float
        The standard error of ``length_um`` (0: exact); :meth:`quantity` adds the units'
        errors to a converted value's.
    time_error_s : float
        The standard error of ``time_s``.
    force_error_dyn : float
        The standard error of ``force_dyn``.
    """

    length_um: float = 8.0
    time_s: float = 4.0
    force_dyn: float = 3e-4
    length_error_um: float = 0.0
    time_error_s: float = 0.0
    force_error_dyn: float = 0.0

    def __post_init__(self) -> None:
        for name in ("length_um", "time_s", "force_dyn"):
            v = getattr(self, name)
            if (
                isinstance(v, bool)
                or not isinstance(v, int | float)
                or not (math.isfinite(v) and v > 0)
            ):
                raise UserError(f"units.{name}: expected a finite number > 0, got {v!r}")
        for name in ("length_error_um", "time_error_s", "force_error_dyn"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not v >= 0:
                raise UserError(f"units.{name}: expected a number >= 0, got {v!r}")

    @classmethod
    def from_preset(cls, name: str) -> SimulationUnits:
        """The physical units of a preset, shipped or a file (:mod:`activetissue.presets`),
        with their errors."""
        from activetissue.presets import load_preset

        p = load_preset(name)
        return cls(
            p.length_unit_um,
            p.time_unit_s,
            p.force_unit_dyn,
            p.unit_error("length_unit_um"),
            p.unit_error("time_unit_s"),
            p.unit_error("force_unit_dyn"),
        )

    @property
    def relative_errors(self) -> tuple[float, float, float]:
        """The relative standard errors of R, τ and K·R."""
        return (
            self.length_error_um / self.length_um,
            self.time_error_s / self.time_s,
            self.force_error_dyn / self.force_dyn,
        )

    def conversion(self, unit: str, physical_unit: str) -> tuple[float, float]:
        """The factor from a simulation unit to a physical one, and its relative error.

        ``unit`` is one of :data:`SIMULATION_DIMENSIONS` (``"tau"``, ``"R"``, ``"K*R"``,
        ``"K"``, ``"K/R"``, ``"R^2/tau"``); ``physical_unit`` one of the same dimension in
        :data:`PHYSICAL_UNITS` (``"min"``, ``"um"``, ``"dyn"``, ``"dyn/cm"``, ``"Pa"``,
        ``"um^2/min"``, ...). The relative error is that of the units' powers
        (:func:`activetissue.units.power_relative_error`).
        """
        if unit not in SIMULATION_DIMENSIONS:
            raise UserError(f"unit: {unit!r} is not one of {', '.join(SIMULATION_DIMENSIONS)}")
        dims = SIMULATION_DIMENSIONS[unit]
        if physical_unit not in PHYSICAL_UNITS or PHYSICAL_UNITS[physical_unit][0] != dims:
            raise UserError(f"physical_unit: {unit} cannot be expressed in {physical_unit!r}")
        a, b, c = dims
        factor = self.length_um**a * self.time_s**b * self.force_dyn**c
        return factor * PHYSICAL_UNITS[physical_unit][1], power_relative_error(
            dims, self.relative_errors
        )

    def quantity(
        self,
        value: float | None,
        error: float | None,
        unit: str,
        physical_unit: str,
        **extra: Any,
    ) -> dict[str, Any]:
        """:func:`quantity_with_physical` with this conversion and the units' errors.

        The physical value's ``error`` adds the units' relative error to the value's own
        (in quadrature); ``statistical_error`` is the value's own error alone, converted,
        and ``units_relative_error`` the units' part.
        """
        factor, rel = self.conversion(unit, physical_unit)
        return quantity_with_physical(
            value, error, unit, factor, physical_unit, factor_error=rel, **extra
        )

    @property
    def tension_dyn_per_cm(self) -> float:
        """The surface-tension unit K = (K·R)/R in dyn/cm."""
        return self.force_dyn / (self.length_um * 1e-4)

    def time_min(self, t_tau: float) -> float:
        """Time τ → min."""
        return t_tau * self.time_s / 60.0

    def time_tau(self, t_min: float) -> float:
        """Time min → τ."""
        return t_min * 60.0 / self.time_s

    def length_um_of(self, length_R: float) -> float:
        """Length R → µm."""
        return length_R * self.length_um

    def length_R_of(self, length_um: float) -> float:
        """Length µm → R."""
        return length_um / self.length_um

    def force_dyn_of(self, force_sim: float) -> float:
        """Force K·R → dyn."""
        return force_sim * self.force_dyn

    def force_sim_of(self, force_dyn: float) -> float:
        """Force dyn → K·R."""
        return force_dyn / self.force_dyn

    def tension_dyn_per_cm_of(self, gamma_sim: float) -> float:
        """Surface tension K → dyn/cm."""
        return gamma_sim * self.tension_dyn_per_cm

    def tension_sim_of(self, gamma_dyn_per_cm: float) -> float:
        """Surface tension dyn/cm → K."""
        return gamma_dyn_per_cm / self.tension_dyn_per_cm

    def to_dict(self) -> dict[str, float]:
        return {
            "length_um": self.length_um,
            "time_s": self.time_s,
            "force_dyn": self.force_dyn,
            "surface_tension_dyn_per_cm": self.tension_dyn_per_cm,
            "length_error_um": self.length_error_um,
            "time_error_s": self.time_error_s,
            "force_error_dyn": self.force_error_dyn,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SimulationUnits:
        """Read back :meth:`to_dict` (a record without errors has exact units)."""
        return cls(
            d["length_um"],
            d["time_s"],
            d["force_dyn"],
            float(d.get("length_error_um") or 0.0),
            float(d.get("time_error_s") or 0.0),
            float(d.get("force_error_dyn") or 0.0),
        )


SIMULATION_DIMENSIONS: dict[str, tuple[int, int, int]] = {
    "tau": (0, 1, 0),
    "R": (1, 0, 0),
    "R^2": (2, 0, 0),
    "K*R": (0, 0, 1),
    "K": (-1, 0, 1),
    "K/R": (-2, 0, 1),
    "R^2/tau": (2, -1, 0),
}
"""Powers of (R, τ, K·R) in each simulation unit."""
PHYSICAL_UNITS: dict[str, tuple[tuple[int, int, int], float]] = {
    "s": ((0, 1, 0), 1.0),
    "min": ((0, 1, 0), 1.0 / 60.0),
    "h": ((0, 1, 0), 1.0 / 3600.0),
    "um": ((1, 0, 0), 1.0),
    "um^2": ((2, 0, 0), 1.0),
    "dyn": ((0, 0, 1), 1.0),
    "dyn/cm": ((-1, 0, 1), 1e4),  # dyn/µm → dyn/cm
    "mN/m": ((-1, 0, 1), 1e4),  # 1 dyn/cm = 1 mN/m
    "Pa": ((-2, 0, 1), 1e8 * DYN_PER_CM2_TO_PA),  # dyn/µm² → dyn/cm² → Pa
    "um^2/min": ((2, -1, 0), 60.0),
}
"""Each physical unit's powers of (µm, s, dyn) and its factor from them."""


def force_to_dyn(value: np.ndarray | float, unit: str) -> np.ndarray | float:
    """Convert forces in ``unit`` (dyn, N, mN, uN, nN or mg of balance reading) to dyn."""
    key = {"µN": "uN", "μN": "uN", "dyne": "dyn"}.get(unit, unit)
    if key not in FORCE_UNITS:
        raise UserError(f"force_unit: {unit!r} is not one of {', '.join(FORCE_UNITS)}")
    out = np.asarray(value, dtype=float) * FORCE_UNITS[key]
    return float(out) if out.ndim == 0 else out


# -- Laplace's law ----------------------------------------------------------------------
def _check_positive(**values: float) -> None:
    for name, v in values.items():
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise UserError(f"{name}: expected a finite number > 0, got {v!r}")


def surface_tension_contact(F_eq: float, R1: float, R2: float, R3: float) -> float:
    """γ from F/(π R3²) = γ (1/R2 + 1/R1) (units: F / length)."""
    _check_positive(R1=R1, R2=R2, R3=R3)
    return float(F_eq / (math.pi * R3**2 * (1.0 / R2 + 1.0 / R1)))


def cap_radius(radius: float, depth: float) -> float:
    """Radius of the disc where a plane cuts a sphere of ``radius`` ``depth`` below its top.

    A spherical cap: a² = h (2R − h). For a droplet squeezed by δ on each side, the contact
    disc a plate would make if the droplet kept its spherical shape elsewhere (lengths in
    one unit).
    """
    _check_positive(radius=radius, depth=depth)
    if depth > 2.0 * radius:
        raise UserError(f"depth: {depth:.4g} is more than the sphere's diameter {2 * radius:.4g}")
    return float(math.sqrt(depth * (2.0 * radius - depth)))


def surface_tension_equatorial(F_eq: float, R1: float, R2: float) -> float:
    """γ from the modified law F/(π R1²) = γ (1/R2 − 1/R1) (units: F / length).

    Raises
    ------
    UserError
        If R2 >= R1: the equatorial form has no solution (1/R2 − 1/R1 <= 0).
    """
    _check_positive(R1=R1, R2=R2)
    curvature = 1.0 / R2 - 1.0 / R1
    if curvature <= 0:
        raise UserError(
            f"R2: the modified Laplace law needs R2 < R1 (got R1 = {R1:.4g}, R2 = {R2:.4g})"
        )
    return float(F_eq / (math.pi * R1**2 * curvature))


def propagate_error(
    f: Callable[..., float], values: dict[str, float], errors: dict[str, float | None]
) -> float:
    """Linear propagation of independent errors through ``f(**values)`` (central differences).

    Missing (None/NaN) errors count as zero.
    """
    total = 0.0
    for k, v in values.items():
        e = errors.get(k)
        if e is None or not math.isfinite(e) or e == 0:
            continue
        h = 1e-6 * max(abs(v), 1e-12)
        hi = dict(values, **{k: v + h})
        lo = dict(values, **{k: v - h})
        total += ((f(**hi) - f(**lo)) / (2 * h) * e) ** 2
    return math.sqrt(total)


# -- Hertz ------------------------------------------------------------------------------
def hertz_force(
    d: np.ndarray | float, E_star: float, R: float, geometry: str = "sphere_on_plate"
) -> np.ndarray | float:
    """Hertz force F = (4/3) E* √R δ^(3/2), δ = d (sphere on plate) or d/2 (two plates).

    Units: consistent (e.g. E* in dyn/cm², R and d in cm → F in dyn). Negative d gives 0.
    """
    if geometry not in HERTZ_GEOMETRIES:
        raise UserError(f"hertz_geometry: {geometry!r} is not one of {HERTZ_GEOMETRIES}")
    delta = np.clip(np.asarray(d, float), 0.0, None) * (0.5 if geometry == "two_plates" else 1.0)
    f = 4.0 / 3.0 * E_star * math.sqrt(R) * delta**1.5
    return float(f) if np.ndim(f) == 0 else f


def young_from_contact_modulus(E_star: float, poisson_ratio: float = 0.5) -> float:
    """E = E* (1 − ν²) for a sphere on a rigid plate."""
    if not -1.0 < poisson_ratio <= 0.5:
        raise UserError(f"poisson_ratio: {poisson_ratio} out of range (-1, 0.5]")
    return E_star * (1.0 - poisson_ratio**2)


@dataclass(frozen=True)
class HertzFit:
    """Young's modulus from F = (4/3) E* √R δ^(3/2), δ = (d − d0) or (d − d0)/2."""

    young_modulus: float
    young_modulus_error: float
    contact_modulus: float
    contact_offset: float
    n_points: int
    geometry: str
    poisson_ratio: float
    converged: bool
    message: str = ""


def fit_hertz(
    d: np.ndarray,
    F: np.ndarray,
    R: float,
    *,
    poisson_ratio: float = 0.5,
    geometry: str = "two_plates",
    fit_offset: bool = True,
) -> HertzFit:
    """Fit the Hertz law to a loading curve (consistent units, e.g. cm and dyn → dyn/cm²).

    Parameters
    ----------
    d : array_like
        Plate travel (length) during loading, increasing.
    F : array_like
        Force (positive in compression).
    R : float
        Undeformed radius of the aggregate (length).
    geometry : {"two_plates", "sphere_on_plate"}
        Two plates (default): each contact takes half the travel.
    fit_offset : bool
        Fit the contact point d0 (default) or take d0 = 0.

    Returns
    -------
    HertzFit
        E in force/length² (×0.1 for Pa from dyn/cm²).
    """
    _check_positive(aggregate_radius=R)
    if geometry not in HERTZ_GEOMETRIES:
        raise UserError(f"hertz_geometry: {geometry!r} is not one of {HERTZ_GEOMETRIES}")
    d = np.asarray(d, float)
    F = np.asarray(F, float)
    ok = np.isfinite(d) & np.isfinite(F)
    d, F = d[ok], F[ok]
    share = 0.5 if geometry == "two_plates" else 1.0
    if len(d) < (4 if fit_offset else 2):
        return HertzFit(
            *(math.nan,) * 4,
            len(d),
            geometry,
            poisson_ratio,
            False,
            f"only {len(d)} loading points",
        )

    def model(dd, k, d0):
        return k * np.clip(dd - d0, 0.0, None) ** 1.5

    k0 = float(
        np.sum(F * np.clip(d, 0, None) ** 1.5) / max(np.sum(np.clip(d, 0, None) ** 3), 1e-300)
    )
    try:
        if fit_offset:
            span = float(d.max() - d.min())
            popt, pcov = curve_fit(
                model,
                d,
                F,
                p0=(k0, float(d.min())),
                bounds=([0, d.min() - span], [np.inf, d.max()]),
            )
            k, d0, k_err = float(popt[0]), float(popt[1]), float(np.sqrt(pcov[0, 0]))
        else:
            x = np.clip(d, 0, None) ** 1.5
            k = float(x @ F / (x @ x))
            r = F - k * x
            k_err = float(np.sqrt((r @ r) / (len(d) - 1) / (x @ x)))
            d0 = 0.0
    except (RuntimeError, ValueError) as exc:
        return HertzFit(
            *(math.nan,) * 4,
            len(d),
            geometry,
            poisson_ratio,
            False,
            f"Hertz fit did not converge ({exc})",
        )
    # k = (4/3) E* √R share^(3/2)
    e_star = 3.0 * k / (4.0 * math.sqrt(R) * share**1.5)
    factor = young_from_contact_modulus(1.0, poisson_ratio)
    e_err = 3.0 * k_err / (4.0 * math.sqrt(R) * share**1.5) * factor
    good = math.isfinite(e_err) and k > 0
    return HertzFit(
        e_star * factor,
        e_err,
        e_star,
        d0,
        len(d),
        geometry,
        poisson_ratio,
        good,
        "" if good else "Hertz fit undetermined",
    )


def quantity_with_physical(
    value: float | None,
    error: float | None,
    unit: str,
    factor: float,
    physical_unit: str,
    *,
    factor_error: float = 0.0,
    **extra: Any,
) -> dict[str, Any]:
    """``{value, error, unit, physical: {value, error, unit}, **extra}``; physical = factor·sim.

    ``factor_error`` is the factor's relative standard error (the units'): when it is not 0
    the physical error includes it (:func:`activetissue.units.scaled_with_error`), and the
    physical entry also gives ``statistical_error`` (the value's own, converted) and
    ``units_relative_error``.
    """
    if factor_error <= 0.0:
        pv = None if value is None else value * factor
        pe = None if error is None else error * factor
        physical = quantity_dict(pv, pe, physical_unit)
    else:
        pv, pe = scaled_with_error(value, error, factor, factor_error)
        own = None if value is None or error is None else abs(error * factor)
        physical = quantity_dict(
            pv, pe, physical_unit, statistical_error=own, units_relative_error=factor_error
        )
    return quantity_dict(value, error, unit, physical=physical, **extra)


def preset_units(
    parameters: Any,
    length_um: float | None = None,
    time_s: float | None = None,
    force_dyn: float | None = None,
) -> SimulationUnits:
    """Units for a run: those given, else the parameters' preset's (default preset if custom),
    with the preset's errors (a unit given here is exact).

    ``parameters`` is a :class:`~activetissue.model.parameters.ModelParameters`.
    """
    from activetissue.presets import DEFAULT_PRESET

    base = SimulationUnits.from_preset(parameters.preset() or DEFAULT_PRESET)
    # A unit given explicitly is taken as exact; the preset's keep their errors.
    return SimulationUnits(
        base.length_um if length_um is None else length_um,
        base.time_s if time_s is None else time_s,
        base.force_dyn if force_dyn is None else force_dyn,
        base.length_error_um if length_um is None else 0.0,
        base.time_error_s if time_s is None else 0.0,
        base.force_error_dyn if force_dyn is None else 0.0,
    )


def force_balance(
    time: np.ndarray,
    force_top: np.ndarray,
    force_bottom: np.ndarray,
    start: float,
    *,
    blocks: int = 10,
    tolerance: float = 3.0,
) -> dict[str, Any]:
    """Whether the two plates carry the same load after ``start`` (τ).

    ``force_top`` is the cells' force on the top plate (≥ 0, pushing up), ``force_bottom``
    on the bottom plate (≤ 0). In a static squeeze they balance: F_top + F_bottom = 0.
    Means and their standard errors from ``blocks`` blocks in time; balanced when the
    difference is within ``tolerance`` combined standard errors. Forces in K·R.
    """
    from activetissue.analysis.tension import block_error

    t = np.asarray(time, float)
    use = t >= start
    if use.sum() < 2 * blocks:
        return {"balanced": None, "note": f"fewer than {2 * blocks} samples after {start:g} τ"}
    top, top_se = block_error(np.asarray(force_top, float)[use], blocks)
    bot, bot_se = block_error(-np.asarray(force_bottom, float)[use], blocks)
    se = math.hypot(top_se, bot_se)
    diff = top - bot
    return {
        "top": quantity_dict(top, top_se, "K*R"),
        "bottom": quantity_dict(bot, bot_se, "K*R"),
        "difference": quantity_dict(diff, se, "K*R"),
        "balanced": bool(abs(diff) <= tolerance * se),
        "window_start": start,
    }


_MOVED = ("FitFailed", "RelaxationFit", "fit_relaxation", "integrated_autocorrelation_time")


def __getattr__(name: str) -> Any:
    # the relaxation fit's names, imported from here by older code: they warn and still work
    if name in _MOVED:
        import warnings

        from activetissue.analysis import relaxation

        warnings.warn(
            f"activetissue.analysis.tensiometry.{name} is "
            f"activetissue.analysis.relaxation.{name}: import it from there (this path goes "
            "in the next minor version)",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(relaxation, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
