"""What a tissue is measured to be: the targets of a calibration, as one typed object.

:class:`CalibrationTargets` holds what :func:`activetissue.sweep.calibrate.calibrate`
matches: tracks and how to read them, or D, t_c and φ given as numbers (or the paper's, by
tissue name), the cell radius, the time unit if known, and the constraints of the fit. It is
what ``activetissue calibrate`` builds from its options and ``--set KEY=VALUE``, what
``--help`` lists, and what ``calibration.json`` records under ``calibration_targets``
(``CalibrationTargets.from_dict(result["calibration_targets"])`` reads it back).

:func:`experimental_targets` turns it into the numbers the fit matches, in µm and minutes
(D µm²/min, t_c min, R µm), with τ* = D t_c / R² and the errors; D and t_c are measured
from the tracks when tracks are given. This module imports no array library at import.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from activetissue import _checks, paper
from activetissue.errors import UserError
from activetissue.options import (
    Options,
    check_keys,
    option,
    path_text,
    quantity,
    quantity_text,
    unit_name,
)

TISSUES = ("ectoderm", "mesendoderm")
"""The tissues whose measured values the paper gives."""
PAPER_EXPERIMENT = {t: paper.experiment_targets(t) for t in TISSUES}
"""Experimental values of the paper (D in µm²/min, t_c in min, R in µm), from paper.py."""
TRACK_READING = ("frame_interval", "length_unit", "skip", "t_c_min_lag")
"""The fields that say how to read ``tracks`` (meaningless without them)."""


def _alpha_range(name: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise UserError(f"{name}: expected two numbers [low, high], got {value!r}")
    low, high = (_checks.number(name, v) for v in value)
    if not low < high:
        raise UserError(f"{name}: low {low:g} must be below high {high:g}")
    return (low, high)


def _constraints(name: str, value: Any) -> dict[str, Any]:
    from activetissue.sweep.phase import DEFAULT_CONSTRAINTS  # costs numpy: at use only

    if not isinstance(value, Mapping):
        raise UserError(f"{name}: expected a table, e.g. {{D_min = 1e-4}}, got {value!r}")
    check_keys(value, sorted(DEFAULT_CONSTRAINTS), prefix=f"{name}.")
    out: dict[str, Any] = {}
    for key, v in value.items():
        if key == "tau_star_range":
            out[key] = _alpha_range(f"{name}.{key}", v)
        else:
            out[key] = _checks.number(f"{name}.{key}", v)
    return out


@dataclasses.dataclass(frozen=True)
class CalibrationTargets(Options):
    """What a calibration matches: a tissue's tracks or its measured D, t_c and φ.

    Each field is declared with its unit, default and description
    (``activetissue calibrate --help`` lists them). Quantities with a unit are normalised:
    ``radius="8um"`` becomes ``8.0`` (µm), ``t_c="600s"`` becomes ``10.0`` (min),
    ``time_unit="4s"`` becomes ``4.0`` (s). ``frame_interval`` is kept as given: a bare
    number is in the track file's time unit.

    :meth:`check_together` requires a radius (or a tissue), D and t_c from the tracks, the
    numbers or a tissue, and refuses settings that would be ignored: a way of reading
    tracks without tracks, or an error of D or t_c that the tracks measure.
    """

    tracks: str | None = option(
        None,
        help="Track table (CSV/Parquet/TrackMate) from which D and t_c (with bootstrap "
        "errors) are measured; unset: D and t_c are given, or the tissue's.",
        check=_checks.optional(path_text),
    )
    frame_interval: str | float | None = option(
        None,
        help="For tracks: time between frames, e.g. 2min (a bare number is in the file's "
        "time unit); unset: the file's.",
        check=_checks.optional(quantity_text("time")),
    )
    length_unit: str | None = option(
        None,
        help="For tracks: unit of the positions, e.g. um; unset: the file's.",
        check=_checks.optional(unit_name("length")),
    )
    skip: float | None = option(
        None,
        unit="min",
        help="For tracks: time discarded at their start, min (or with a unit, e.g. 20min); "
        "unset: none.",
        check=_checks.optional(quantity("min", allow_zero=True)),
    )
    t_c_min_lag: float | None = option(
        None,
        unit="min",
        help="For tracks: smallest lag at which t_c (the peak of α₂) is looked for, min (or "
        "with a unit, e.g. 4min); unset: 0.",
        check=_checks.optional(quantity("min", allow_zero=True)),
    )
    radius: float | None = option(
        None,
        unit="µm",
        help="Mean cell radius R, µm (or with a unit, e.g. 8um); unset: the tissue's "
        "(required without a tissue).",
        check=_checks.optional(quantity("um")),
    )
    radius_error: float | None = option(
        None,
        unit="µm",
        help="Error of the radius, µm; unset: the tissue's, else 0.",
        check=_checks.optional(quantity("um", allow_zero=True)),
    )
    D: float | None = option(
        None,
        unit="µm²/min",
        help="Measured diffusion constant, µm²/min; unset: measured from the tracks, or "
        "the tissue's (overrides both when given).",
        check=_checks.optional(_checks.positive),
    )
    D_error: float | None = option(
        None,
        unit="µm²/min",
        help="Error of a given D, µm²/min; unset: 0, or the tissue's when no tracks are "
        "given (a D measured from tracks has its bootstrap error).",
        check=_checks.optional(_checks.non_negative),
    )
    t_c: float | None = option(
        None,
        unit="min",
        help="Measured crossover time, min (or with a unit, e.g. 20min); unset: measured "
        "from the tracks, or the tissue's (overrides both when given).",
        check=_checks.optional(quantity("min")),
    )
    t_c_error: float | None = option(
        None,
        unit="min",
        help="Error of a given t_c, min; unset: 0 (a t_c measured from tracks has its "
        "bootstrap error).",
        check=_checks.optional(quantity("min", allow_zero=True)),
    )
    phi: float | None = option(
        None,
        help="Packing fraction to match; unset: the tissue's, else 1 (confluent tissue; "
        "tracks do not measure it).",
        check=_checks.optional(_checks.positive),
    )
    phi_error: float = option(
        0.10,
        help="Tolerance of phi, relative to it (0.1: the paper's 10 %).",
        check=_checks.non_negative,
    )
    tissue: str | None = option(
        None,
        help="ectoderm or mesendoderm: the paper's measured values for this tissue (the "
        "fields given override them) and its Table 1 beside the fit; unset: none.",
        check=_checks.optional(lambda name, value: _checks.choice(name, value, TISSUES)),
    )
    time_unit: float | None = option(
        None,
        unit="s",
        help="τ if known, s (or with a unit, e.g. 78s): D_sim = D τ / R² becomes a third "
        "target, as the paper calibrates mesendoderm with the ectoderm's τ; unset: not a "
        "target.",
        check=_checks.optional(quantity("s")),
    )
    time_unit_error: float | None = option(
        None,
        unit="s",
        help="Error of a given time_unit, s (e.g. 1.3s), which the preset written carries; "
        "unset: the relative error of D_sim R²/D at the optimum.",
        check=_checks.optional(quantity("s", allow_zero=True)),
    )
    young_modulus: float | None = option(
        None,
        unit="Pa",
        help="The tissue's Young's modulus Y, Pa, for the force unit K·R = Y R² of the preset "
        "written; unset: the paper's ectoderm, 44 ± 11 Pa.",
        check=_checks.optional(_checks.positive),
    )
    young_modulus_error: float | None = option(
        None,
        unit="Pa",
        help="Error of a given young_modulus, Pa; unset: 0.",
        check=_checks.optional(_checks.non_negative),
    )
    alpha_range: tuple[float, float] | None = option(
        None,
        help="Also require the MSD exponent α within [low, high], e.g. [0.8, 1.2]; "
        "unset: no constraint.",
        check=_checks.optional(_alpha_range),
    )
    constraints: Mapping[str, Any] | None = option(
        None,
        help="Overrides of the paper's constraints (activetissue.sweep.phase."
        "DEFAULT_CONSTRAINTS), e.g. {D_min = 1e-5} (R²/τ) or {unstable_fraction = 0.3}; "
        "unset: the paper's.",
        check=_checks.optional(_constraints),
    )

    def check_together(self) -> None:
        """A radius, D and t_c from somewhere; no setting that would be ignored.

        Raises
        ------
        UserError
            Naming the field missing or contradicted.
        """
        if self.time_unit_error is not None and self.time_unit is None:
            raise UserError("time_unit_error: the error of a given time_unit; give time_unit")
        if self.young_modulus_error is not None and self.young_modulus is None:
            raise UserError("young_modulus_error: the error of a given young_modulus")
        if self.radius is None and self.tissue is None:
            raise UserError("radius: the cell radius is required (e.g. radius='8um')")
        if self.tracks is None:
            for name in ("D", "t_c"):
                if getattr(self, name) is None and self.tissue is None:
                    raise UserError(
                        f"{name}: required (or give tracks to measure it from, or a tissue: "
                        f"{', '.join(TISSUES)})"
                    )
            for name in TRACK_READING:
                if getattr(self, name) is not None:
                    raise UserError(f"{name}: says how to read tracks, but no tracks are given")
        else:
            for name in ("D", "t_c"):
                if getattr(self, f"{name}_error") is not None and getattr(self, name) is None:
                    raise UserError(
                        f"{name}_error: the error of a given {name}; the {name} measured "
                        "from the tracks has its bootstrap error"
                    )


def experimental_targets(
    targets: CalibrationTargets | None = None,
    *,
    observables: Mapping[str, Any] | None = None,
    **keywords: Any,
) -> dict:
    """The experimental targets in µm and minutes (D µm²/min, t_c min, R µm).

    ``tissue="ectoderm"`` / ``"mesendoderm"`` fills in the paper's values; fields given
    override them. With ``tracks``, D and t_c (with bootstrap errors) are measured by the
    analysis pipeline; φ cannot be measured from tracks and defaults to 1 (confluent
    tissue, the paper's value).

    Parameters
    ----------
    targets : CalibrationTargets, optional
        The targets; None: the defaults (then ``keywords`` must give them).
    observables : mapping, optional
        A sweep's ``[observables]`` table: tracks are read with its ``estimator`` of D and
        its ``diffusive_window`` (default: the diffusive window), as the simulations were.
    **keywords
        Fields of :class:`CalibrationTargets` replacing those of ``targets``, e.g.
        ``D=0.22, t_c="20min", radius="8um"`` or ``tissue="ectoderm"``.

    Returns
    -------
    dict
        ``radius``, ``radius_error`` (µm), ``D``, ``D_error`` (µm²/min), ``t_c``,
        ``t_c_error`` (min), ``phi``, ``phi_error`` (absolute), ``tau_star``,
        ``tau_star_error``, ``source`` and ``curves`` (the tracks' MSD and α₂ in µm and
        min, a DataFrame, or None); with tracks also ``alpha`` and ``n_tracks``.
    """
    t = CalibrationTargets.from_keywords(keywords, targets, caller="experimental_targets")
    base: dict[str, Any] = dict(PAPER_EXPERIMENT[t.tissue]) if t.tissue is not None else {}
    r = t.radius if t.radius is not None else base["radius"]
    r_err = t.radius_error if t.radius_error is not None else float(base.get("radius_error", 0.0))
    out: dict[str, Any] = {
        "radius": r,
        "radius_error": r_err,
        "curves": None,
        "source": t.tissue or "given",
    }
    if t.tracks is not None:
        out.update(_measured(t, r, observables or {}))
    else:
        out["D"] = t.D if t.D is not None else base["D"]
        out["D_error"] = t.D_error if t.D_error is not None else float(base.get("D_error", 0.0))
        out["t_c"] = t.t_c if t.t_c is not None else base["t_c"]
        out["t_c_error"] = t.t_c_error if t.t_c_error is not None else 0.0
    if not (out["D"] > 0 and out["t_c"] > 0):
        raise UserError(f"D = {out['D']:g} um^2/min and t_c = {out['t_c']:g} min must be > 0")
    out["phi"] = t.phi if t.phi is not None else float(base.get("phi", 1.0))
    out["phi_error"] = t.phi_error * out["phi"]
    out["tau_star"] = out["D"] * out["t_c"] / r**2
    rel = math.sqrt(
        (out["D_error"] / out["D"]) ** 2
        + (out["t_c_error"] / out["t_c"]) ** 2
        + (2 * r_err / r) ** 2
    )
    out["tau_star_error"] = out["tau_star"] * rel
    return out


def _measured(t: CalibrationTargets, r: float, observables: Mapping[str, Any]) -> dict[str, Any]:
    """D and t_c (µm²/min, min, with errors) of the tracks, and their MSD and α₂ curves."""
    import pandas as pd

    from activetissue.analysis.dynamics import DiffusiveWindow
    from activetissue.analysis.glassy import analyze_tracks
    from activetissue.io.tracks import read_tracks
    from activetissue.units import conversion_factor

    tr = read_tracks(t.tracks, frame_interval=t.frame_interval, length_unit=t.length_unit)
    try:
        lf = conversion_factor(tr.length_unit, "um")
        tf = conversion_factor(tr.time_unit, "min")
    except UserError:
        raise UserError(
            f"{t.tracks}: positions in {tr.length_unit} and times in {tr.time_unit} cannot be "
            "converted to um and min (give length_unit and frame_interval with units)"
        ) from None
    if t.skip is not None:
        tr = tr.skip(t.skip / tf)
    min_lag = t.t_c_min_lag / tf if t.t_c_min_lag is not None else 0.0
    known_t_c = t.t_c / tf if t.t_c is not None else None
    res = analyze_tracks(
        tr,
        radius=r / lf,
        min_lag=min_lag,
        known_t_c=known_t_c,
        estimator=str(observables.get("estimator", "diffusive")),
        diffusive_window=DiffusiveWindow(**observables.get("diffusive_window", {})),
    )
    s = res.summary
    for key in ("t_c", "D"):
        if getattr(t, key) is None and s[key].get("resolved") is False:
            raise UserError(
                f"{t.tracks}: {key} is not resolved by these tracks ({s[key]['reason']}); "
                f"give {key} explicitly or longer tracks"
            )
    return {
        "D": t.D if t.D is not None else s["D"]["value"] * lf**2 / tf,
        "D_error": (t.D_error or 0.0) if t.D is not None else (s["D"]["error"] or 0.0) * lf**2 / tf,
        "t_c": t.t_c if t.t_c is not None else s["t_c"]["value"] * tf,
        "t_c_error": (t.t_c_error or 0.0) if t.t_c is not None else (s["t_c"]["error"] or 0.0) * tf,
        "source": str(t.tracks),
        "estimator": s["estimator"],
        "window": s["window"],
        "alpha": s["alpha"]["value"],
        "n_tracks": s["n_tracks"],
        "curves": pd.DataFrame(
            {"lag": res.msd["lag"] * tf, "msd": res.msd["msd"] * lf**2, "alpha2": res.msd["alpha2"]}
        ),
    }


def recorded_targets(calibration: Mapping[str, Any] | str | Path) -> CalibrationTargets:
    """The targets a calibration was run with, from its result or its ``calibration.json``.

    Parameters
    ----------
    calibration : dict or path-like
        The result of :func:`~activetissue.sweep.calibrate.calibrate`, or the path of its
        ``calibration.json`` (or of the folder holding it).

    Returns
    -------
    CalibrationTargets
        Validated; a key written by a later version is ignored.
    """
    if not isinstance(calibration, Mapping):
        import json

        path = Path(calibration)
        if path.is_dir():
            path = path / "calibration.json"
        calibration = json.loads(path.read_text())
    if "calibration_targets" not in calibration:
        raise UserError("calibration: no calibration_targets recorded (an older calibration)")
    return CalibrationTargets.from_record(calibration["calibration_targets"])
