"""An experimental tensiometer curve: relaxation fit, γ by the modified Laplace law, Hertz E.

:func:`analyze_compression_curve` applies the simulated compression's relaxation fit
(:func:`~activetissue.analysis.relaxation.fit_relaxation`) to a measured force curve (a
CSV of time and force, optionally the plate displacement), with the equatorial
("modified") form of Laplace's law and a Hertz fit of the loading. Its settings are a
:class:`~activetissue.assays.compression.curve_options.CompressionCurveOptions`.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue.analysis.relaxation import RelaxationFit, fit_relaxation
from activetissue.analysis.tensiometry import (
    fit_hertz,
    force_to_dyn,
    propagate_error,
    surface_tension_equatorial,
)
from activetissue.assays.compression.curve_options import CompressionCurveOptions
from activetissue.errors import UserError
from activetissue.io.jsonio import write_json
from activetissue.units import conversion_factor, convert, parse_quantity, quantity_dict


def _pick_column(
    table: pd.DataFrame,
    given: str | None,
    names: tuple[str, ...],
    what: str,
    path: Path,
    fallback: int | None,
) -> str | None:
    if given is not None:
        if given not in table.columns:
            raise UserError(f"{path}: no column {given!r} ({what}_column)")
        return given
    lower = {str(c).strip().lower(): c for c in table.columns}
    for n in names:
        for key, col in lower.items():
            if (
                key == n
                or key.startswith(n + " ")
                or key.startswith(n + "_")
                or key.startswith(n + "(")
            ):
                return col
    if fallback is not None and table.shape[1] > fallback:
        return table.columns[fallback]
    return None


def _length_um(value: str | float, default_unit: str, what: str) -> float:
    q = parse_quantity(value, default_unit, kind="length", what=what)
    v = convert(q.value, q.unit, "um")
    if not v > 0:
        raise UserError(f"{what}: {value!r} must be > 0")
    return v


def _read_curve(
    path: Path,
    force_unit: str,
    time_column: str | None,
    force_column: str | None,
    displacement_column: str | None,
) -> tuple[pd.DataFrame, tuple[str, str, str | None], np.ndarray, np.ndarray]:
    """The table, its (time, force, displacement) columns, time and force (dyn) as read."""
    if not path.is_file():
        raise UserError(f"{path}: no such CSV file")
    try:
        table = pd.read_csv(path, sep=None, engine="python")
    except Exception as exc:  # pandas raises several types for a bad file
        raise UserError(f"{path}: not a readable CSV ({exc})") from None
    tcol = _pick_column(table, time_column, ("time", "t"), "time", path, 0)
    fcol = _pick_column(table, force_column, ("force", "f"), "force", path, 1)
    dcol = _pick_column(
        table, displacement_column, ("displacement", "d"), "displacement", path, None
    )
    try:
        t = pd.to_numeric(table[tcol]).to_numpy(float)
        raw_force = pd.to_numeric(table[fcol]).to_numpy(float)
    except (ValueError, TypeError):
        raise UserError(f"{path}: columns {tcol!r}, {fcol!r} must be numeric") from None
    force = force_to_dyn(raw_force, force_unit)
    if len(t) < 10:
        raise UserError(f"{path}: only {len(t)} rows (need >= 10)")
    return table, (tcol, fcol, dcol), t, force


def _equatorial_tension(
    fit: RelaxationFit, R1: str | float | None, R2: str | float | None, length_unit: str
) -> dict[str, Any]:
    """γ = F_eq / (π R1² (1/R2 − 1/R1)) in dyn/cm, or a note saying what is missing."""
    ok = fit.converged
    r1 = None if R1 is None else _length_um(R1, length_unit, "R1")
    r2 = None if R2 is None else _length_um(R2, length_unit, "R2")
    gamma = {
        "value": None,
        "error": None,
        "unit": "dyn/cm",
        "law": "F_eq/(pi R1^2) = (1/R2 - 1/R1) gamma",
        "R1_um": r1,
        "R2_um": r2,
    }
    if r1 is not None and r2 is not None and ok:
        vals = {"F_eq": fit.plateau, "R1": r1 * 1e-4, "R2": r2 * 1e-4}  # dyn, cm
        gamma["value"] = surface_tension_equatorial(**vals)
        gamma["error"] = propagate_error(
            surface_tension_equatorial, vals, {"F_eq": fit.plateau_error}
        )
    else:
        gamma["note"] = "give R1 and R2" if ok else fit.message
    return gamma


def _displacement(
    table: pd.DataFrame,
    column: str | None,
    plate_speed: float | None,
    t_s: np.ndarray,
    length_unit: str,
    sec: float,
) -> np.ndarray | None:
    """The plate's displacement (µm): its column, else the plate speed times the time."""
    if column is not None:
        return pd.to_numeric(table[column]).to_numpy(float) * conversion_factor(length_unit, "um")
    if plate_speed is None:
        return None
    speed_um_s = plate_speed * conversion_factor(length_unit, "um") / sec
    return speed_um_s * (t_s - t_s[0])


def _hertz_modulus(
    force: np.ndarray,
    displacement: np.ndarray | None,
    i_stop: int,
    radius: str | float | None,
    length_unit: str,
    poisson_ratio: float,
    hertz_geometry: str,
) -> dict[str, Any]:
    """Young's modulus (Pa) of the loading (to ``i_stop``) by Hertz, or a note."""
    share = "d/2 (two plates)" if hertz_geometry == "two_plates" else "d (sphere on plate)"
    convention = f"F = (4/3) E* sqrt(R) delta^(3/2), E = E* (1 - nu^2), delta = {share}"
    young: dict[str, Any] = {"value": None, "error": None, "unit": "Pa", "convention": convention}
    if displacement is None or radius is None:
        young["note"] = "needs a displacement column or plate_speed, and aggregate_radius or R1"
        return young
    load = slice(0, i_stop + 1)
    r_um = _length_um(radius, length_unit, "aggregate_radius")
    hz = fit_hertz(
        np.abs(displacement[load] - displacement[0]) * 1e-4,
        force[load],
        r_um * 1e-4,
        poisson_ratio=poisson_ratio,
        geometry=hertz_geometry,
    )
    if hz.converged:  # dyn/cm^2 -> Pa
        young.update(
            value=hz.young_modulus * 0.1,
            error=hz.young_modulus_error * 0.1,
            contact_offset_um=hz.contact_offset * 1e4,
            points=hz.n_points,
        )
    else:
        young["note"] = hz.message
    return young


def analyze_compression_curve(
    csv_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    options: CompressionCurveOptions | None = None,
    **fields: Any,
) -> dict[str, Any]:
    """Analyse an experimental tensiometer curve: relaxation, γ (modified law), Hertz E.

    ``analyze_compression_curve(csv, out, R1="150um", R2="120um")`` and
    ``analyze_compression_curve(csv, out, CompressionCurveOptions(R1="150um", R2="120um"))``
    are the same analysis.

    Parameters
    ----------
    csv_path : path
        CSV with a time column and a force column (found by name — ``time``/``t`` and
        ``force``/``f`` — or the first two columns), optionally a plate displacement.
    out_dir : path
        Receives summary.json and force.png.
    options : CompressionCurveOptions, optional
        How the curve is read and fitted (default: the defaults of every field): the radii
        R1, R2 and ``aggregate_radius`` (a text with a unit, or a number in
        ``length_unit``), the units of the columns (``length_unit``, ``time_unit``,
        ``force_unit``), the columns, ``plate_speed`` (``length_unit`` per ``time_unit``),
        ``stop_time`` and ``fit_delay`` (``time_unit``), the Hertz fit's ``poisson_ratio``
        and ``hertz_geometry``, and the relaxation fit's ``bootstrap`` and ``seed``.
    **fields
        Fields of :class:`CompressionCurveOptions` (``R1="150um"``), applied on
        ``options``.

    Returns
    -------
    dict
        The summary written to ``summary.json``; its ``options`` are
        :meth:`CompressionCurveOptions.to_dict` of the analysis.

    Raises
    ------
    TypeError
        A keyword that is no option (as Python reports an unknown keyword argument).
    UserError
        A value out of range, naming it; a missing or unreadable CSV.
    """
    o = CompressionCurveOptions.from_keywords(fields, options, caller="analyze_compression_curve")
    from activetissue.plots import save_figure
    from activetissue.plots.assays import plot_force_curve

    path = Path(csv_path)
    table, (tcol, fcol, dcol), t, force = _read_curve(
        path, o.force_unit, o.time_column, o.force_column, o.displacement_column
    )
    sec = conversion_factor(o.time_unit, "s")
    t_s = t * sec
    inverted = bool(force[np.nanargmax(np.abs(force))] < 0)  # balances read compression < 0
    if inverted:
        force = -force
    i_stop = (
        int(np.nanargmax(force))
        if o.stop_time is None
        else int(np.searchsorted(t_s, o.stop_time * sec))
    )
    if not 0 <= i_stop < len(t) - 6:
        raise UserError(f"stop_time: {o.stop_time} leaves too few points after it")
    t0 = float(t_s[i_stop]) + o.fit_delay * sec
    fit = fit_relaxation(t_s, force, t0=t0, bootstrap=o.bootstrap, seed=o.seed)
    ok = fit.converged
    summary: dict[str, Any] = {
        "protocol": "compression_curve",
        "source": str(path),
        "columns": {"time": str(tcol), "force": str(fcol), "displacement": dcol},
        "force_inverted": inverted,
        "stop_time_s": float(t_s[i_stop]),
        "fit": fit.to_dict(),
        "relaxation_time": quantity_dict(
            fit.tau if ok else None,
            fit.tau_error if ok else None,
            "s",
            minutes=fit.tau / 60 if ok else None,
            note="" if ok else fit.message,
        ),
        "F_eq": quantity_dict(
            fit.plateau if ok else None, fit.plateau_error if ok else None, "dyn"
        ),
        "options": o.to_dict(),
    }
    summary["surface_tension"] = _equatorial_tension(fit, o.R1, o.R2, o.length_unit)
    disp = _displacement(table, dcol, o.plate_speed, t_s, o.length_unit, sec)
    radius = o.aggregate_radius if o.aggregate_radius is not None else o.R1
    summary["young_modulus"] = _hertz_modulus(
        force, disp, i_stop, radius, o.length_unit, o.poisson_ratio, o.hertz_geometry
    )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scale = 1 / 60 if t_s[-1] > 600 else 1.0  # long records are plotted in minutes
    tfit = replace(fit, t0=fit.t0 * scale, window=fit.window * scale, tau=fit.tau * scale)
    fig = plot_force_curve(
        t_s * scale,
        force,
        fit=tfit,
        stop_time=float(t_s[i_stop] * scale),
        time_unit="min" if scale != 1 else "s",
        force_unit="dyn",
        title=path.name,
    )
    save_figure(fig, out / "force.png", dpi=120)
    write_json(out / "summary.json", summary)
    return summary
