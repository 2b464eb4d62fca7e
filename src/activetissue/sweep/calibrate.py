"""Calibration: the model parameters (Γ, σ, p_t) and time unit τ that match a tissue.

Targets (the paper's, SI "Calibrating the model")
-------------------------------------------------
From tracks (the analysis pipeline measures D and t_c in physical units) or from numbers
given directly: τ* = D t_c / R² and φ, with the constraints D_sim > 1e-4 R²/τ (the paper's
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

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from activetissue import paper
from activetissue.errors import UserError
from activetissue.sweep import refine as rs
from activetissue.sweep.phase import DEFAULT_CONSTRAINTS, aggregate, axis_key
from activetissue.sweep.store import read_store, write_json

PAPER_EXPERIMENT = {t: paper.experiment_targets(t) for t in ("ectoderm", "mesendoderm")}
"""Experimental values of the paper (D in µm²/min, t_c in min, R in µm), from paper.py."""
PAPER_TABLE1 = {t: paper.best_fit(t) for t in ("ectoderm", "mesendoderm")}
"""The paper's Table 1 (best-fit parameters and conversion factors), from paper.py."""
MODEL_READING_KEYS = ("active_scope", "ring_point", "xi_normalization", "renewal")


def _quantity(value: Any, unit: str, what: str) -> float:
    from activetissue.units import to_unit

    return to_unit(value, unit, what=what)


def experimental_targets(
    *,
    tracks: str | Path | None = None,
    frame_interval: str | float | None = None,
    length_unit: str | None = None,
    radius: str | float | None = None,
    radius_error: float | None = None,
    D: float | None = None,
    D_error: float | None = None,
    t_c: str | float | None = None,
    t_c_error: float | None = None,
    phi: float | None = None,
    phi_error: float = 0.10,
    t_c_min_lag: str | float | None = None,
    skip: str | float | None = None,
    tissue: str | None = None,
) -> dict[str, Any]:
    """The experimental targets in µm and minutes (D µm²/min, t_c min, R µm).

    ``tissue="ectoderm"`` / ``"mesendoderm"`` fills in the paper's values; explicit
    arguments override them. With ``tracks``, D and t_c (with bootstrap errors) are measured
    by the analysis pipeline; φ cannot be measured from tracks and defaults to 1 (confluent
    tissue, the paper's value).
    """
    base: dict[str, Any] = {}
    if tissue is not None:
        if tissue not in PAPER_EXPERIMENT:
            raise UserError(f"tissue {tissue!r}: expected one of {', '.join(PAPER_EXPERIMENT)}")
        base = dict(PAPER_EXPERIMENT[tissue])
    r = _quantity(radius, "um", "radius") if radius is not None else base.get("radius")
    if r is None or r <= 0:
        raise UserError("radius: the cell radius is required (e.g. radius='8um')")
    r_err = (
        float(radius_error) if radius_error is not None else float(base.get("radius_error", 0.0))
    )
    out: dict[str, Any] = {
        "radius": r,
        "radius_error": r_err,
        "curves": None,
        "source": tissue or "given",
    }
    if tracks is not None:
        from activetissue.analysis.glassy import analyze_tracks
        from activetissue.io.tracks import read_tracks

        tr = read_tracks(tracks, frame_interval=frame_interval, length_unit=length_unit)
        from activetissue.units import conversion_factor

        try:
            lf = conversion_factor(tr.length_unit, "um")
            tf = conversion_factor(tr.time_unit, "min")
        except UserError:
            raise UserError(
                f"{tracks}: positions in {tr.length_unit} and times in {tr.time_unit} cannot be "
                "converted to um and min (give length_unit and frame_interval with units)"
            ) from None
        if skip is not None:
            tr = tr.skip(_quantity(skip, "min", "skip") / tf)
        min_lag = (
            _quantity(t_c_min_lag, "min", "t_c_min_lag") / tf if t_c_min_lag is not None else 0.0
        )
        res = analyze_tracks(tr, radius=r / lf, min_lag=min_lag)
        s = res.summary
        for key, given in (("D", D), ("t_c", t_c)):
            if given is None and s[key].get("resolved") is False:
                raise UserError(
                    f"{tracks}: {key} is not resolved by these tracks ({s[key]['reason']}); "
                    f"give {key} explicitly or longer tracks"
                )
        d_val = float(D) if D is not None else s["D"]["value"] * lf**2 / tf
        d_err = float(D_error or 0.0) if D is not None else (s["D"]["error"] or 0.0) * lf**2 / tf
        tc_val = _quantity(t_c, "min", "t_c") if t_c is not None else s["t_c"]["value"] * tf
        tc_err = float(t_c_error or 0.0) if t_c is not None else (s["t_c"]["error"] or 0.0) * tf
        out.update(
            D=d_val,
            D_error=d_err,
            t_c=tc_val,
            t_c_error=tc_err,
            source=str(tracks),
            alpha=s["alpha"]["value"],
            n_tracks=s["n_tracks"],
        )
        out["curves"] = pd.DataFrame(
            {"lag": res.msd["lag"] * tf, "msd": res.msd["msd"] * lf**2, "alpha2": res.msd["alpha2"]}
        )
    else:
        out["D"] = float(D) if D is not None else base.get("D")
        out["D_error"] = float(D_error) if D_error is not None else float(base.get("D_error", 0.0))
        out["t_c"] = _quantity(t_c, "min", "t_c") if t_c is not None else base.get("t_c")
        out["t_c_error"] = float(t_c_error) if t_c_error is not None else 0.0
        for k in ("D", "t_c"):
            if out[k] is None:
                raise UserError(f"{k}: required (or give tracks=, or tissue='ectoderm')")
    if not (out["D"] > 0 and out["t_c"] > 0):
        raise UserError(f"D = {out['D']:g} um^2/min and t_c = {out['t_c']:g} min must be > 0")
    out["phi"] = float(phi) if phi is not None else float(base.get("phi", 1.0))
    out["phi_error"] = float(phi_error) * out["phi"]
    out["tau_star"] = out["D"] * out["t_c"] / r**2
    rel = math.sqrt(
        (out["D_error"] / out["D"]) ** 2
        + (out["t_c_error"] / out["t_c"]) ** 2
        + (2 * r_err / r) ** 2
    )
    out["tau_star_error"] = out["tau_star"] * rel
    return out


def spec_of_store(sweep_dir: Path) -> Any:
    """The sweep spec recorded in a finished sweep folder (``sweep.json``)."""
    from activetissue.sweep.spec import spec_from_dict

    record = sweep_dir / "sweep.json"
    if not record.is_file():
        raise UserError(f"{sweep_dir}: no sweep.json (not a sweep out dir)")
    d = json.loads(record.read_text())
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


def calibrate(
    *,
    tracks: str | Path | None = None,
    frame_interval: str | float | None = None,
    length_unit: str | None = None,
    radius: str | float | None = None,
    radius_error: float | None = None,
    D: float | None = None,
    D_error: float | None = None,
    t_c: str | float | None = None,
    t_c_error: float | None = None,
    phi: float | None = None,
    phi_error: float = 0.10,
    t_c_min_lag: str | float | None = None,
    skip: str | float | None = None,
    tissue: str | None = None,
    time_unit: float | None = None,
    sweep_dir: str | Path | None = None,
    out_dir: str | Path,
    fit: list[str] | None = None,
    fixed: dict[str, Any] | None = None,
    constraints: dict[str, Any] | None = None,
    alpha_range: tuple[float, float] | None = None,
    refine: bool = True,
    seeds: int = 3,
    max_rounds: int = 2,
    verify: bool = True,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    evaluate: Callable[[list[dict[str, Any]], str], pd.DataFrame] | None = None,
) -> dict[str, Any]:
    """Find the model parameters that match a tissue (see the module notes).

    Parameters
    ----------
    tracks : path-like, optional
        A track file (as :func:`activetissue.io.tracks.read_tracks` reads it); D and t_c
        (with bootstrap errors) are measured from it.
    frame_interval : str or float, optional
        For ``tracks``: time between frames, with a unit (``"2min"``) or in the file's time
        unit (see :func:`activetissue.io.tracks.read_tracks`).
    length_unit : str, optional
        For ``tracks``: unit of the positions (e.g. ``"um"``; see
        :func:`activetissue.io.tracks.read_tracks`).
    radius : str or float
        Cell radius R (µm, or with a unit: ``"8um"``). Required unless ``tissue`` gives it.
    radius_error : float, optional
        Error of ``radius`` (µm); None takes the ``tissue`` value, else 0.
    D : float, optional
        Measured diffusion constant (µm²/min); required when no ``tracks`` or ``tissue``
        give it, and overrides theirs.
    D_error : float, optional
        Error of an explicit ``D`` (µm²/min); None means 0, or the ``tissue`` value when
        no ``tracks`` are given. A D measured from ``tracks`` has its bootstrap error.
    t_c : str or float, optional
        Measured crossover time (min, or with a unit: ``"20min"``); required when no
        ``tracks`` or ``tissue`` give it, and overrides theirs.
    t_c_error : float, optional
        Error of an explicit ``t_c`` (min); None means 0. A t_c measured from ``tracks``
        has its bootstrap error.
    phi : float, optional
        Packing fraction target (dimensionless); None takes the ``tissue`` value, else 1
        (confluent tissue).
    phi_error : float
        Tolerance of ``phi``, relative to it (default 0.10, i.e. 10 %).
    t_c_min_lag : str or float, optional
        For ``tracks``: smallest lag at which t_c is looked for (min, or with a unit).
    skip : str or float, optional
        For ``tracks``: time discarded at the start of the tracks (min, or with a unit).
    tissue : str, optional
        ``"ectoderm"`` or ``"mesendoderm"``: fill in the paper's experimental values
        (explicit arguments override them).
    time_unit : float, optional
        τ (s) if known: adds the target D_sim = D_exp τ / R² (R²/τ), as the paper does for
        mesendoderm.
    sweep_dir : path-like
        Out dir of a sweep over the fitted parameters (its rows, configuration, droplets).
        Required (None raises).
    out_dir : path-like
        Where ``calibration.json``, ``calibration.png`` and the refinement runs are written.
    fit : list of str, optional
        Parameters to fit (model keys); None fits the sweep's varying parameters not in
        ``fixed``. The others stay at ``fixed`` or the sweep's values.
    fixed : dict, optional
        Values of other varying parameters of the sweep to hold (model keys), selecting
        the sweep's rows at those values.
    constraints : dict, optional
        Overrides of :data:`activetissue.sweep.phase.DEFAULT_CONSTRAINTS`, e.g. ``D_min``
        (R²/τ; the paper's 1e-4) and ``unstable_fraction``.
    alpha_range : (float, float), optional
        Also require the exponent α (dimensionless) within this range.
    refine : bool
        Run the response-surface refinement near the grid optimum.
    seeds : int
        Seeds per refinement design point and for the verification.
    max_rounds : int
        Refinement rounds at most (a round whose optimum is on the box edge re-centres).
    verify : bool
        Run ``seeds`` simulations at the optimum and report their observables.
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

    Returns
    -------
    dict
        The calibration (also written as ``out_dir/calibration.json``): targets, grid and
        refined optimum, parameters with errors, τ (s) and R (µm), the paper's Table 1, the
        model reading, the verification and any mismatch.
    """
    from activetissue.sweep.report import calibration_figure, format_calibration

    if sweep_dir is None:
        raise UserError("sweep_dir: calibration needs a sweep's out dir (run a sweep first)")
    sweep = Path(sweep_dir)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    targets = experimental_targets(
        tracks=tracks, frame_interval=frame_interval, length_unit=length_unit, radius=radius,
        radius_error=radius_error, D=D, D_error=D_error, t_c=t_c, t_c_error=t_c_error, phi=phi,
        phi_error=phi_error, t_c_min_lag=t_c_min_lag, skip=skip, tissue=tissue,
    )  # fmt: skip
    sim_targets = _simulated_targets(targets, time_unit)
    cons = {**DEFAULT_CONSTRAINTS, **(constraints or {})}
    df = read_store(sweep)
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
    base_model = {**grid.fixed}
    reading = {k: base_model.get(k) for k in MODEL_READING_KEYS}
    g = rs.grid_optimum(grid, sim_targets, cons, alpha_range)
    if not g["best"]:
        raise UserError(f"{sweep}: no point of the sweep has finite tau* and phi to fit")
    result: dict[str, Any] = {
        "tissue": tissue or targets["source"],
        "model_reading": reading,
        "targets": {k: v for k, v in targets.items() if k != "curves"},
        "simulated_targets": [t.to_dict() for t in sim_targets],
        "fit_axes": grid.axes,
        "fixed": {k: v for k, v in grid.fixed.items()},
        "constraints": cons,
        "grid": g,
        "refine": None,
        "notes": [],
    }
    best = dict(g["best"])
    errors = {a: None for a in grid.axes}
    predicted = g["observables"]
    spec = None
    if refine or verify:
        if evaluate is None:
            spec = spec_of_store(sweep)
            evaluate = _make_evaluator(
                spec, base_model, sweep, out, seeds, scheduler, workers, progress
            )
    if refine:
        ref = rs.refine(
            grid, g["best"], sim_targets, cons, alpha_range, evaluate, max_rounds=max_rounds
        )
        result["refine"] = ref
        best = dict(ref["best"])
        errors = ref["errors"]["combined"]
        predicted = ref["observables"]
    else:
        errors = g["errors"]
    if spec is not None:
        snapped = effective_point(best, spec.run.dt, base_model.get("renewal"))
        if abs(snapped.get("persistence_time", 0.0) - best.get("persistence_time", 0.0)) > 1e-9:
            result["notes"].append(
                f"persistence_time {best['persistence_time']:.4g} runs as "
                f"{snapped['persistence_time']:.4g} (deterministic renewal resolves p_t to dt)"
            )
        best = snapped
    verification = None
    sim_rows = None
    if verify:
        sim_rows = evaluate([best], "verify")
        verification = rs.summarize_rows(sim_rows)
    else:
        sim_rows = rs.nearest_rows(df, grid, best)
    result["best"] = best
    result["parameters"] = {
        k: {
            "value": best.get(k, grid.fixed.get(k)),
            "error": errors.get(k) if k in errors else None,
            "fitted": k in grid.axes,
        }
        for k in ("adhesion", "active_force", "persistence_time")
    }
    result["predicted"] = predicted
    result["verification"] = verification
    obs = verification if verification is not None else predicted
    d_sim = (obs.get("D") or {}).get("value") if isinstance(obs.get("D"), dict) else obs.get("D")
    result["time_unit_s"] = rs.time_unit(d_sim, obs, targets)
    result["length_unit_um"] = {"value": targets["radius"], "error": targets["radius_error"]}
    paper_key = tissue if tissue in PAPER_TABLE1 else "ectoderm"
    result["paper"] = {"tissue": paper_key, **PAPER_TABLE1[paper_key]}
    result["mismatch"] = rs.mismatches(obs, sim_targets, cons, reading, time_unit)
    fig = calibration_figure(sim_rows, targets, result)
    from activetissue.plots.dynamics import save_figure

    result["figure"] = str(save_figure(fig, out, "calibration", ["png"])[0])
    result["json"] = str(out / "calibration.json")
    write_json(out / "calibration.json", result)
    text = format_calibration(result)
    (out / "calibration.txt").write_text(text + "\n")
    return result


def _make_evaluator(
    spec: Any,
    base_model: dict[str, Any],
    sweep: Path,
    out: Path,
    seeds: int,
    scheduler: str | None,
    workers: int | None,
    progress: bool,
) -> Callable[[list[dict[str, Any]], str], pd.DataFrame]:
    """Run points with the sweep's run configuration and droplets; return their rows."""
    import shutil
    from dataclasses import replace

    from activetissue.sweep.execute import execute_spec

    cache = out / "droplets"
    if (sweep / "droplets").is_dir() and not cache.exists():
        shutil.copytree(sweep / "droplets", cache)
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
        return read_store(target)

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
