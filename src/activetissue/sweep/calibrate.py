"""Calibration: the model parameters (Γ, σ, p_t) and time unit τ that match a tissue.

Targets (the paper's, SI "Calibrating the model")
-------------------------------------------------
From tracks (the analysis pipeline measures D and t_c in physical units) or from numbers
given directly, as a :class:`~activetissue.sweep.targets.CalibrationTargets` (or its fields
as keywords): τ* = D t_c / R² and φ, with the constraints D_sim > 1e-4 R²/τ (the paper's
proxy for α ≈ 1) and, optionally, α within a range. τ* and φ are dimensionless, so they pin
two parameters; the third is held at the sweep's value (the paper fixes Γ = 0.04 because D
and φ barely depend on Γ < 0.05). With ``time_unit`` known (the paper's mesendoderm
procedure: τ from the ectoderm), D_sim = D_exp τ / R² is a third target.

χ² = Σ_k ((O_k − T_k) / s_k)², with s_k² = (experimental error)² + (seed-to-seed standard
error of the simulated mean)². The τ* error comes from the errors of D, t_c and R; the φ
error is the paper's 10 % (one cell radius in the outer radius of an aggregate).

Stages
------
1. Grid: the seed means of the sweep (:func:`activetissue.sweep.phase.aggregate`) are
   interpolated linearly over the fitted axes onto a fine grid; the feasible point of least
   χ² is the start.
2. Refinement (``refine=True``): a local quadratic response surface. A 3^k design (k ≤ 2;
   face-centred composite for k = 3) spanning ± one grid spacing around the start is run
   with ``seeds`` seeds each (common seeds across the design, so seed noise partly cancels
   in differences); quadratics in the scaled coordinates are fitted by weighted least squares
   to the seed means of τ*, φ and log10 D, and χ² of the fitted surfaces is minimised over the
   design box. An optimum on the box edge re-centres the design (``max_rounds``). Why not
   Nelder–Mead: every simulated value is noisy, and a simplex chases the noise; a surface
   fitted to a whole design averages it.
3. Verification: ``seeds`` runs at the optimum, reported beside the targets (a mismatch is
   reported, not hidden), and their MSD and α₂ curves drawn over the experimental ones.

Uncertainty: with J the Jacobian of the fitted surfaces at the optimum, the parameter
covariance is (Jᵀ S⁻² J)⁻¹ (S: the s_k above); the report gives the experimental and the
seed-scatter parts separately and combined.

Unit conversion: τ = D_sim R² / D_exp (R in µm, D_exp in µm²/min, D_sim in R²/τ), reported
in seconds beside the paper's Table 1 (τ ≈ 4 s, R = 8 µm).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from activetissue import paper
from activetissue.errors import UserError
from activetissue.io.jsonio import write_json
from activetissue.sweep import refine as rs
from activetissue.sweep.calibration_options import CalibrationOptions
from activetissue.sweep.phase import DEFAULT_CONSTRAINTS, Grid, aggregate, axis_key
from activetissue.sweep.store import read_store, store_observables
from activetissue.sweep.targets import (
    TISSUES,
    CalibrationTargets,
    experimental_targets,
)

PAPER_TABLE1 = {t: paper.best_fit(t) for t in TISSUES}
"""The paper's Table 1 (best-fit parameters and conversion factors), from paper.py."""
MODEL_READING_KEYS = ("active_scope", "ring_point", "xi_normalization", "renewal")
PARAMETERS = ("adhesion", "active_force", "persistence_time")
"""The model parameters a calibration reports (fitted or held)."""

__all__ = [
    "MODEL_READING_KEYS",
    "PAPER_TABLE1",
    "PARAMETERS",
    "calibrate",
    "effective_point",
    "spec_of_store",
]


def spec_of_store(sweep_dir: Path) -> Any:
    """The sweep spec recorded in a finished sweep folder (``sweep.json``)."""
    record = sweep_dir / "sweep.json"
    if not record.is_file():
        raise UserError(f"{sweep_dir}: no sweep.json (not a sweep out dir)")
    return spec_of_record(json.loads(record.read_text()))


def spec_of_record(d: dict[str, Any]) -> Any:
    """The sweep spec of a resolved sweep's record (``sweep.json``, or the one a calibration
    grid keeps): its run configuration, model, observables and droplets, with one point."""
    from activetissue.sweep.spec import spec_from_dict

    data = {
        "name": d["name"],
        "seed": d["seed"],
        "seeds": d["seeds"],
        "run": {
            "dt": d["run"]["dt"],
            "steps": d["run"]["steps"],
            "transient": d["run"]["transient_steps"] * d["run"]["dt"],
            "output_interval": d["run"]["output_every"] * d["run"]["dt"],
            **({"cells": d["run"]["cells"]} if d["run"]["cells"] is not None else {}),
        },
        "model": d["model"],
        "observables": d["observables"],
        "output": d["output"],
        "points": [{}],
    }
    drops = d["droplets"]
    if drops and drops[0].get("path"):
        data["droplet"] = {"paths": [x["path"] for x in drops]}
    else:
        data["droplet"] = {
            "seeds": [x["seed"] for x in drops],
            "max_rounding_time": drops[0]["max_rounding_time"],
            # the sweep's own rounding: refinement runs start from the same droplets
            **({"rounding": drops[0]["rounding"]} if drops[0].get("rounding") else {}),
        }
    return spec_from_dict(data, source="sweep.json")


def _simulated_targets(targets: dict[str, Any], time_unit: float | None) -> list[rs.Target]:
    """What the simulation must match: τ*, φ (and D in R²/τ when τ is known)."""
    out = [
        rs.Target("tau_star", targets["tau_star"], targets["tau_star_error"], log=False),
        rs.Target("phi", targets["phi"], targets["phi_error"], log=False),
    ]
    if time_unit is not None:
        # D_sim = D_exp τ / R², in log10 (D spans decades); its error from D_exp and R.
        d_sim = targets["D"] / 60.0 * time_unit / targets["radius"] ** 2
        rel = math.hypot(
            targets["D_error"] / targets["D"], 2 * targets["radius_error"] / targets["radius"]
        )
        out.append(rs.Target("D", d_sim, rel / math.log(10), log=True))
    return out


@dataclasses.dataclass
class _Problem:
    """What is matched (targets, measured and simulated) on which grid of the sweep."""

    targets: CalibrationTargets
    measured: dict[str, Any]  # experimental_targets(targets)
    simulated: list[rs.Target]  # what the simulation must match
    constraints: dict[str, Any]  # DEFAULT_CONSTRAINTS with the targets' overrides
    rows: pd.DataFrame  # the sweep's store
    grid: Grid  # its seed means over the fitted axes
    source: dict[str, Any]  # which grid (a sweep folder, the shipped grid, a grid file)

    @property
    def reading(self) -> dict[str, Any]:
        """The model reading of the sweep (its keys in MODEL_READING_KEYS)."""
        return {k: self.grid.fixed.get(k) for k in MODEL_READING_KEYS}


def calibrate(
    targets: CalibrationTargets | None = None,
    options: CalibrationOptions | None = None,
    *,
    out_dir: str | Path,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    evaluate: Callable[[list[dict[str, Any]], str], pd.DataFrame] | None = None,
    **keywords: Any,
) -> dict[str, Any]:
    """Find the model parameters that match a tissue (see the module notes); write them as
    a preset file.

    ``calibrate(tissue="ectoderm", sweep_dir="grid", refine=False, out_dir=...)`` and
    ``calibrate(CalibrationTargets(tissue="ectoderm"), CalibrationOptions(sweep_dir="grid",
    refine=False), out_dir=...)`` are the same calibration.

    Parameters
    ----------
    targets : CalibrationTargets, optional
        What to match: tracks (and how to read them) or measured D, t_c and φ, or a
        tissue's, with the radius, a known time unit, an α range and constraint overrides.
        None: the defaults, with ``keywords`` giving the targets.
    options : CalibrationOptions, optional
        How to match them (default: the defaults of every field): the grid (``sweep_dir``,
        a finished sweep's folder, or ``grid``, a calibration grid file; neither: the grid
        shipped with activetissue), the parameters to ``fit`` and those held ``fixed``,
        whether to ``refine`` and ``verify`` (default: with a sweep, both; with a grid,
        neither), the ``seeds`` of each refinement point and of the verification, and the
        refinement's ``max_rounds``.
    out_dir : path-like
        Where ``calibration.json``, ``calibration.txt``, ``calibration.png``,
        ``preset.toml`` and the refinement runs are written.
    scheduler : str, optional
        Scheduler of the refinement and verification runs (as in
        :func:`activetissue.sweep.execute.run_sweep`).
    workers : int, optional
        Workers of the local cluster or SLURM jobs (as in
        :func:`activetissue.sweep.execute.run_sweep`).
    progress : bool
        Print progress of the runs on stderr.
    evaluate : callable, optional
        Replaces the simulations: ``evaluate(points, name) -> rows`` (for tests).
    **keywords
        Fields of :class:`~activetissue.sweep.calibration_options.CalibrationOptions`
        replacing those of ``options`` (``sweep_dir``, ``grid``, ``fit``, ``fixed``,
        ``refine``, ``seeds``, ``max_rounds``, ``verify``), and fields of
        :class:`~activetissue.sweep.targets.CalibrationTargets` replacing those
        of ``targets``: ``tracks``, ``frame_interval``, ``length_unit``, ``skip``,
        ``t_c_min_lag``, ``radius`` (µm), ``radius_error``, ``D`` (µm²/min), ``D_error``,
        ``t_c`` (min), ``t_c_error``, ``phi``, ``phi_error``, ``tissue``, ``time_unit``
        (s), ``time_unit_error``, ``young_modulus`` (Pa), ``young_modulus_error``,
        ``alpha_range``, ``constraints``; e.g. ``calibrate(D=0.22, t_c="20min",
        radius="8um", out_dir=...)``.

    Returns
    -------
    dict
        The calibration (also written as ``out_dir/calibration.json``): the targets as
        given (``calibration_targets``) and in µm and min (``targets``), the grid it was
        matched on, grid and refined optimum, parameters with errors, τ (s), R (µm) and the
        force unit (dyn), the paper's Table 1, the model reading, the verification, any
        mismatch, and ``preset`` (the path of ``preset.toml``, or None with the reason
        under ``notes``).

    Raises
    ------
    UserError
        A target out of range or missing (naming the field), no grid, or a grid that
        cannot fit them.
    TypeError
        A keyword that is neither a parameter nor a field of the options or the targets.
    """
    how = {k: v for k, v in keywords.items() if k in CalibrationOptions.field_names()}
    what = {k: v for k, v in keywords.items() if k not in how}
    o = CalibrationOptions.from_keywords(how, options, caller="calibrate")
    t = CalibrationTargets.from_keywords(what, targets, caller="calibrate")
    source = _source(o.sweep_dir, o.grid)
    refine = source.sweep is not None if o.refine is None else o.refine
    verify = (source.sweep is not None or refine) if o.verify is None else o.verify
    out = Path(out_dir)
    problem = _problem(t, source, o.fit, o.fixed)
    g = rs.grid_optimum(problem.grid, problem.simulated, problem.constraints, t.alpha_range)
    if not g["best"]:
        raise UserError(f"{source.name}: no point of the grid has finite tau* and phi to fit")
    out.mkdir(parents=True, exist_ok=True)
    result = _record(problem, g)
    if (refine or verify) and evaluate is None:
        spec = source.spec()
        evaluate = _make_evaluator(
            spec, problem.grid.fixed, source.droplets, out, o.seeds, scheduler, workers, progress
        )
    best, errors, predicted = dict(g["best"]), g["errors"], g["observables"]
    if refine:
        assert evaluate is not None
        ref = rs.refine(
            problem.grid, g["best"], problem.simulated, problem.constraints, t.alpha_range,
            evaluate, max_rounds=o.max_rounds,
        )  # fmt: skip
        result["refine"] = ref
        best, errors, predicted = dict(ref["best"]), ref["errors"]["combined"], ref["observables"]
    dt = float(problem.rows["dt"].iloc[0]) if "dt" in problem.rows else math.nan
    if math.isfinite(dt) and dt > 0:
        best = _snapped(best, dt, problem.grid.fixed.get("renewal"), result["notes"])
    if verify:
        assert evaluate is not None
        sim_rows = evaluate([best], "verify")
        verification = rs.summarize_rows(sim_rows)
    else:
        sim_rows, verification = rs.nearest_rows(problem.rows, problem.grid, best), None
    _conclude(problem, result, best, errors, predicted, verification)
    result["stage"] = "refined" if refine else "grid"
    result["verified"] = verification is not None
    return _write(out, result, sim_rows, problem.measured)


@dataclasses.dataclass(frozen=True)
class _Source:
    """Where a calibration's grid comes from: a sweep folder, or a grid file."""

    name: str
    rows: pd.DataFrame
    record: dict[str, Any]  # what calibration.json and the preset record of it
    sweep: Path | None = None
    grid_record: dict[str, Any] | None = None

    def spec(self) -> Any:
        """The sweep's spec: refinement and verification runs are made with it."""
        if self.sweep is not None:
            return spec_of_store(self.sweep)
        assert self.grid_record is not None
        return spec_of_record(self.grid_record["sweep"])

    @property
    def droplets(self) -> Path | None:
        """The sweep's prepared droplets (a grid's are prepared again from their seeds)."""
        return None if self.sweep is None else self.sweep / "droplets"


def _source(sweep_dir: str | Path | None, grid: str | Path | None) -> _Source:
    if sweep_dir is not None and grid is not None:
        raise UserError("--grid: give either a sweep (--sweep) or a grid file, not both")
    if sweep_dir is not None:
        sweep = Path(sweep_dir)
        rows = read_store(sweep)
        record: dict[str, Any] = {"grid": f"sweep {sweep.name}", "rows": len(rows)}
        if len(rows):
            # The run facts a calibration grid's record has, so that a preset says them.
            record["cells"] = int(rows["cells"].iloc[0])
            record["duration"] = float(rows["duration"].iloc[0])
            record["seeds"] = int(rows.groupby("point").size().min())
            record["estimator"] = store_observables(rows)["estimator"]
        return _Source(str(sweep), rows, record, sweep=sweep)
    from activetissue.sweep.calibration_grid import load_calibration_grid

    g = load_calibration_grid(grid)
    return _Source(g.path, g.rows, g.describe(), grid_record=g.record)


def _problem(
    targets: CalibrationTargets,
    source: _Source,
    fit: list[str] | None,
    fixed: dict[str, Any] | None,
) -> _Problem:
    """The targets measured and the sweep's grid over the fitted axes.

    Tracks are read with the estimator of D (and window) that the sweep's runs were read
    with, so that simulation and experiment are compared alike.
    """
    df, sweep = source.rows, source.name
    measured = experimental_targets(targets, observables=store_observables(df))
    simulated = _simulated_targets(measured, targets.time_unit)
    constraints = {**DEFAULT_CONSTRAINTS, **(targets.constraints or {})}
    axes = [axis_key(a) for a in fit] if fit else None
    if axes is None:
        from activetissue.sweep.phase import varying_parameters

        axes = varying_parameters(df)
        if fixed:
            axes = [a for a in axes if a not in {axis_key(k) for k in fixed}]
    if not axes:
        raise UserError(f"{sweep}: the sweep varies no parameter; nothing to fit")
    grid = aggregate(df, axes, fixed=fixed)
    for a, v in zip(grid.axes, grid.values, strict=True):
        if len(v) < 2:
            raise UserError(f"fit {a!r}: the sweep has a single value; fix it instead")
    return _Problem(targets, measured, simulated, constraints, df, grid, source.record)


def _record(problem: _Problem, g: dict[str, Any]) -> dict[str, Any]:
    """The start of ``calibration.json``: what was matched, on which grid, the grid stage."""
    t, measured = problem.targets, problem.measured
    return {
        "tissue": t.tissue or measured["source"],
        "calibration_targets": t.to_dict(),
        "grid_source": problem.source,
        "model_reading": problem.reading,
        "observables": store_observables(problem.rows),
        "targets": {k: v for k, v in measured.items() if k != "curves"},
        "simulated_targets": [s.to_dict() for s in problem.simulated],
        "fit_axes": problem.grid.axes,
        "fixed": dict(problem.grid.fixed),
        "constraints": problem.constraints,
        "grid": g,
        "refine": None,
        "notes": [],
    }


def _snapped(
    best: dict[str, Any], dt: float, renewal: str | None, notes: list[str]
) -> dict[str, Any]:
    """The optimum as the engine runs it (:func:`effective_point`), noting a change."""
    snapped = effective_point(best, dt, renewal)
    if abs(snapped.get("persistence_time", 0.0) - best.get("persistence_time", 0.0)) > 1e-9:
        notes.append(
            f"persistence_time {best['persistence_time']:.4g} runs as "
            f"{snapped['persistence_time']:.4g} (deterministic renewal resolves p_t to dt)"
        )
    return snapped


def _conclude(
    problem: _Problem,
    result: dict[str, Any],
    best: dict[str, Any],
    errors: dict[str, Any],
    predicted: dict[str, Any],
    verification: dict[str, Any] | None,
) -> None:
    """Add the optimum, its parameters, τ, R, the paper's Table 1 and the mismatches."""
    grid, measured = problem.grid, problem.measured
    result["best"] = best
    result["parameters"] = {
        k: {
            "value": best.get(k, grid.fixed.get(k)),
            "error": errors.get(k) if k in errors else None,
            "fitted": k in grid.axes,
        }
        for k in PARAMETERS
    }
    result["predicted"] = predicted
    result["verification"] = verification
    obs = verification if verification is not None else predicted
    d_sim = (obs.get("D") or {}).get("value") if isinstance(obs.get("D"), dict) else obs.get("D")
    result["time_unit_s"] = rs.time_unit(d_sim, obs, measured)
    result["length_unit_um"] = {"value": measured["radius"], "error": measured["radius_error"]}
    result["force_unit_dyn"] = force_unit(
        measured["radius"], measured["radius_error"], problem.targets
    )
    known = problem.targets.time_unit
    if known is not None:  # τ was given, not fitted: the preset carries it as given
        fitted = result["time_unit_s"]
        given_error = problem.targets.time_unit_error
        error, note = given_error, "given (time_unit) with its error"
        if not given_error:
            # A τ held without an error is still only known as well as the tracks fix it:
            # it carries the relative error of D_sim R²/D at the optimum (D's and R's errors).
            relative = (
                (fitted.get("error") or 0.0) / fitted["value"] if fitted.get("value") else None
            )
            error = known * relative if relative is not None else 0.0
            note = (
                "given (time_unit) without an error: it carries the relative error of "
                "D_sim R^2 / D at the optimum"
            )
        result["time_unit_s"] = {
            **fitted,
            "value": known,
            "error": error,
            "fitted": fitted.get("value"),
            "fitted_error": fitted.get("error"),
            "note": f"{note}; 'fitted' is D_sim R^2 / D at the optimum",
        }
    tissue = problem.targets.tissue
    paper_key = tissue if tissue in PAPER_TABLE1 else "ectoderm"
    result["paper"] = {"tissue": paper_key, **PAPER_TABLE1[paper_key]}
    result["mismatch"] = rs.mismatches(
        obs, problem.simulated, problem.constraints, problem.reading, problem.targets.time_unit
    )


def force_unit(radius_um: float, radius_error_um: float, targets: CalibrationTargets) -> dict:
    """The force unit K·R = Y R² in dyn, Y the tissue's Young's modulus (the paper's ectoderm
    44 ± 11 Pa unless the targets give one), R the cell radius; errors in quadrature."""
    y, y_err, source = targets.young_modulus, targets.young_modulus_error, "given"
    if y is None:
        e = paper.experiment("ectoderm")["young_modulus_Pa"]
        y, y_err, source = paper.value(e), float(e["error"]), "the paper's ectoderm"
    y_err = y_err or 0.0
    value = 10.0 * y * (radius_um * 1e-4) ** 2  # 1 Pa = 10 dyn/cm²; R in cm
    rel = math.hypot(y_err / y, 2.0 * radius_error_um / radius_um)
    return {
        "value": value,
        "error": value * rel,
        "young_modulus_Pa": {"value": y, "error": y_err, "source": source},
        "formula": "Y R^2",
    }


def _write(
    out: Path, result: dict[str, Any], sim_rows: pd.DataFrame | None, measured: dict[str, Any]
) -> dict[str, Any]:
    """Write the figure, ``preset.toml``, ``calibration.json`` and ``calibration.txt``; the
    result."""
    from activetissue.io.jsonio import atomic_write
    from activetissue.plots import save_figure
    from activetissue.sweep.report import calibration_figure, format_calibration

    fig = calibration_figure(sim_rows, measured, result)
    result["figure"] = str(save_figure(fig, out, "calibration", ["png"])[0])
    result["json"] = str(out / "calibration.json")
    result["preset"] = None
    preset = calibration_preset(result, measured)
    if preset is None:
        result["notes"].append(
            "no preset.toml: the optimum has no positive D, so the time unit is unknown"
        )
    else:
        from activetissue.presets import preset_text

        text = preset_text(preset, table=_table_name(result), comment=PRESET_COMMENT)
        atomic_write(out / "preset.toml", lambda fh: fh.write(text))
        result["preset"] = str(out / "preset.toml")
    write_json(out / "calibration.json", result)
    text = format_calibration(result) + "\n"
    atomic_write(out / "calibration.txt", lambda fh: fh.write(text))
    return result


PRESET_COMMENT = """A preset written by activetissue calibrate: the fitted parameters, the model
reading and the units with their errors (one standard error each). Give it wherever a
preset's name is taken: --set model.preset=PATH, [model] preset = "PATH",
activetissue predict PATH."""

PRESET_MODEL_KEYS = (*PARAMETERS, *MODEL_READING_KEYS, "contact_law")
"""The model keys a calibrated preset records: the parameters and the reading."""


def _table_name(result: dict[str, Any]) -> str:
    tissue = result.get("calibration_targets", {}).get("tissue")
    return f"{tissue}_calibrated" if tissue else "calibrated"


def _plain(value: Any) -> Any:
    """A value as TOML writes it (numpy scalars as Python's)."""
    return value.item() if hasattr(value, "item") else value


def calibration_preset(result: dict[str, Any], measured: dict[str, Any]) -> Any:
    """The preset a calibration result stands for (None without a time unit).

    The model keys are the optimum's parameters and the grid's reading
    (:data:`PRESET_MODEL_KEYS`); the errors those of the fit; the units τ (fitted, or as
    given), R (the radius) and K·R (:func:`force_unit`), each with its error; the
    ``calibration`` table records the tracks (with their digest), the targets, the grid
    and how D was read, the stage, χ² and the mismatches.
    """
    from activetissue import __version__
    from activetissue.presets import Preset

    tau = result["time_unit_s"]
    if tau.get("value") is None or not tau["value"] > 0:
        return None
    fixed = result["fixed"]
    model = {}
    for key in PRESET_MODEL_KEYS:
        value = result["parameters"][key]["value"] if key in PARAMETERS else fixed.get(key)
        if value is not None:
            model[key] = _plain(value)
    errors = {
        k: float(v["error"]) if v["error"] is not None else 0.0
        for k, v in result["parameters"].items()
        if v["error"] is not None or not v["fitted"]
    }
    tracks = result["calibration_targets"].get("tracks")
    targets = {k: v for k, v in result["targets"].items() if k not in ("window",)}
    reading = ", ".join(f"{k} {model[k]}" for k in MODEL_READING_KEYS if k in model)
    obs = result.get("observables", {})
    g = result.get("grid_source", {})
    tau_star, phi = result["targets"]["tau_star"], result["targets"]["phi"]
    matched = f"τ* = {tau_star:.3g}, φ = {phi:.3g}"
    what = result["tissue"] if tracks is None else f"the tracks {Path(tracks).name}"
    calibration = {
        "tissue": result.get("calibration_targets", {}).get("tissue"),
        "tracks": tracks,
        "tracks_sha256": _digest(tracks),
        "targets": result["calibration_targets"],
        "measured": targets,
        "estimator": obs.get("estimator"),
        "diffusive_window": obs.get("diffusive_window"),
        "grid": g,
        "stage": result.get("stage"),
        "verified": result.get("verified"),
        "chi2": (result.get("refine") or result["grid"]).get("chi2"),
        "mismatch": list(result.get("mismatch") or []),
        "force_unit": result["force_unit_dyn"],
        "time_unit": {k: v for k, v in tau.items() if k not in ("value", "error")},
        "activetissue": __version__,
    }
    return Preset(
        name="calibrated",
        description=f"calibrated to {what} ({matched}) under {reading}",
        source=(
            f"activetissue {__version__} calibrate, {result.get('stage')} stage on "
            f"{g.get('grid', 'a sweep')} ({g.get('cells', '?')} cells, "
            f"{g.get('duration', '?')} τ, {g.get('seeds', '?')} seeds per point), "
            f"D read by the {obs.get('estimator')} estimator"
        ),
        model=model,
        error=errors,
        units={
            "time_unit_s": {"value": float(tau["value"]), "error": float(tau.get("error") or 0)},
            "length_unit_um": {
                "value": float(result["length_unit_um"]["value"]),
                "error": float(result["length_unit_um"]["error"] or 0.0),
            },
            "force_unit_dyn": {
                "value": float(result["force_unit_dyn"]["value"]),
                "error": float(result["force_unit_dyn"]["error"]),
            },
        },
        calibration={k: v for k, v in calibration.items() if v is not None},
    )


def _digest(path: str | None) -> str | None:
    if path is None or not Path(path).is_file():
        return None
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _make_evaluator(
    spec: Any,
    base_model: dict[str, Any],
    droplets: Path | None,
    out: Path,
    seeds: int,
    scheduler: str | None,
    workers: int | None,
    progress: bool,
) -> Callable[[list[dict[str, Any]], str], pd.DataFrame]:
    """Run points with the sweep's run configuration and droplets; return their rows.

    A sweep's prepared droplets are copied; those of a grid (prepared from seeds) are
    prepared again, in ``out/droplets``.
    """
    import shutil
    from dataclasses import replace

    from activetissue.sweep.execute import execute_spec

    cache = out / "droplets"
    if droplets is not None and droplets.is_dir() and not cache.exists():
        shutil.copytree(droplets, cache)
    counter = {"n": 0}

    def evaluate(points: list[dict[str, Any]], name: str) -> pd.DataFrame:
        counter["n"] += 1
        points = [effective_point(p, spec.run.dt, spec.model.get("renewal")) for p in points]
        sub = replace(
            spec,
            model={**spec.model, **_model_only(base_model)},
            seeds=seeds,
            common_seeds=True,
            name=f"calibrate-{name}",
        )
        sub = sub.with_points(points)
        target = out / f"{counter['n']:02d}-{name}"
        execute_spec(
            sub,
            target,
            scheduler=scheduler,
            workers=workers,
            resume=True,
            progress=progress,
            droplet_cache=cache,
        )
        # Only this call's runs: the folder also keeps those of an earlier calibration
        # (another optimum, before --force), which must not enter this one's statistics.
        rows = read_store(target)
        keys = {task.key for task in sub.tasks()}
        return rows[rows["key"].isin(keys)].reset_index(drop=True)

    return evaluate


def effective_point(point: dict[str, Any], dt: float, renewal: str | None) -> dict[str, Any]:
    """The point as the engine runs it: under deterministic renewal a persistence window is
    round(p_t/dt) steps, so p_t is resolved only to dt; asking for p_t between two multiples
    runs the nearer one. Design points are snapped so the response surface is fitted at the
    values actually simulated (two design points may then coincide; their seeds pool)."""
    if "persistence_time" not in point or (renewal or "deterministic") != "deterministic":
        return dict(point)
    steps = max(1, round(float(point["persistence_time"]) / dt))
    return {**point, "persistence_time": round(steps * dt, 12)}


def _model_only(values: dict[str, Any]) -> dict[str, Any]:
    from activetissue.sweep.spec import MODEL_KEYS

    return {
        k: (None if isinstance(v, float) and math.isnan(v) else v)
        for k, v in values.items()
        if k in MODEL_KEYS
    }
