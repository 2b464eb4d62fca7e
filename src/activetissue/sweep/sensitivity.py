"""Sensitivity of D and φ to the model parameters: (∂O/∂x)(x/O) by central differences.

At a point x₀ (default: the ectoderm preset of the default reading) each parameter
is moved to x₀(1 ± h) (h = ``step``, 10 % by default) with the others fixed, and

    S = (O(x₊) − O(x₋)) / (x₊ − x₋) · x₀ / O(x₀),

each O the mean over ``seeds`` runs. All points share the seeds and droplets of replicate k
(common random numbers), so most of the droplet-to-droplet scatter cancels in O₊ − O₋. The
error bar is δS² = (δΔ/(x₊ − x₋))² (x₀/O₀)² + S² (δO₀/O₀)², with δΔ the standard error of the
paired differences O₊,k − O₋,k over replicates (of the two means, taken as independent, when
a replicate is missing or unstable). Also reported: the log–log
estimate (ln O₊ − ln O₋)/(ln x₊ − ln x₋), exact for a power law, which the linear central
difference overestimates for steep responses (for O ∝ σ^6.6 and h = 0.1 it gives 6.9).

The paper's SI table: D — Γ 0.95, σ 6.6, p_t 2.07; φ — Γ 0.04, σ 0.36, p_t −0.17.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue import paper
from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_write, write_json
from activetissue.sweep.report import PAPER_SENSITIVITY, format_sensitivity
from activetissue.sweep.sensitivity_options import SensitivityOptions

PAPER_POINT = {k: paper.best_fit()[k] for k in ("adhesion", "active_force", "persistence_time")}
DEFAULT_RUN = {
    "dt": 0.01,
    "duration": 520.0,
    "transient": 20.0,
    "output_interval": 1.0,
    "cells": 1000,
}
"""The paper's run: 1,000 cells, 500 τ analysed after a 20 τ transient."""


def design_points(
    at: dict[str, float],
    parameters: Sequence[str],
    step: float,
    *,
    dt: float | None = None,
) -> list[dict[str, Any]]:
    """The centre, then x₀(1 + h) and x₀(1 − h) of each parameter (h absolute if x₀ = 0).

    With ``dt`` (deterministic renewal), every persistence time is snapped to the whole
    number of steps the engine runs it as, and the derivative uses the snapped values: p_t
    0.04 ± 10 % at dt 0.01 τ would otherwise run as 0.04 on both sides.
    """
    if not 0 < step < 1:
        raise UserError(f"step: {step} out of range (a relative step in (0, 1))")

    def snapped(q: dict[str, Any]) -> dict[str, Any]:
        if dt is not None and "persistence_time" in q:
            q["persistence_time"] = round(max(1, round(q["persistence_time"] / dt)) * dt, 9)
        return q

    points = [snapped({"role": "center", **at})]
    for x in parameters:
        x0 = float(points[0][x]) if x == "persistence_time" else float(at[x])
        dx = abs(x0) * step if x0 != 0 else step
        points.append(snapped({**points[0], "role": f"{x}+", x: x0 + dx}))
        points.append(snapped({**points[0], "role": f"{x}-", x: max(x0 - dx, 0.0)}))
        plus, minus = points[-2][x], points[-1][x]
        if plus == minus:
            raise UserError(
                f"step: {step:g} of {x} = {x0:g} is less than one time step either side "
                f"(dt = {dt:g}); take a larger step"
            )
    return points


def _mean(rows: pd.DataFrame, name: str) -> tuple[float, float, int]:
    ok = rows[rows["status"] == "ok"]
    v = ok[name].to_numpy(float)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return math.nan, math.nan, 0
    sem = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.nan
    return float(v.mean()), sem, len(v)


def sensitivity_from_rows(
    rows: pd.DataFrame,
    points: list[dict[str, Any]],
    parameters: Sequence[str],
    observables: Sequence[str] = ("D", "phi"),
) -> tuple[dict[str, Any], dict[str, Any], list[dict[str, Any]]]:
    """Sensitivities from the rows of :func:`design_points` (``rows.point`` = index).

    Returns
    -------
    (sensitivity, center, per_point)
        ``sensitivity[O][x]`` = {value, error, log_estimate}; ``center[O]`` = {value, error}.
    """
    stats: dict[str, dict[str, tuple[float, float, int]]] = {}
    reps: dict[str, dict[str, dict[int, float]]] = {}
    per_point = []
    for i, p in enumerate(points):
        sel = rows[rows["point"] == i]
        stats[p["role"]] = {o: _mean(sel, o) for o in observables}
        ok = sel[sel["status"] == "ok"]
        reps[p["role"]] = {
            o: {
                int(k): float(v)
                for k, v in zip(ok["replicate"], ok[o], strict=True)
                if math.isfinite(float(v))
            }
            for o in observables
        }
        per_point.append(
            {
                **p,
                "runs": len(sel),
                "unstable": int((sel["status"] == "unstable").sum()),
                **{o: stats[p["role"]][o][0] for o in observables},
                **{f"{o}_sem": stats[p["role"]][o][1] for o in observables},
            }
        )
    center = points[0]
    out: dict[str, Any] = {}
    for o in observables:
        o0, e0, _ = stats["center"][o]
        out[o] = {}
        for x in parameters:
            (op, ep, _), (om, em, _) = stats[f"{x}+"][o], stats[f"{x}-"][o]
            xp = next(p[x] for p in points if p["role"] == f"{x}+")
            xm = next(p[x] for p in points if p["role"] == f"{x}-")
            x0 = float(center[x])
            if not all(math.isfinite(v) for v in (o0, op, om)) or o0 == 0:
                out[o][x] = {
                    "value": None,
                    "error": None,
                    "log_estimate": None,
                    "note": "missing or zero O",
                }
                continue
            scale = x0 / o0
            s = (op - om) / (xp - xm) * scale
            plus, minus = reps[f"{x}+"][o], reps[f"{x}-"][o]
            paired = len(plus) >= 2 and set(plus) == set(minus)
            if paired:
                # Replicate k of both points shares seed and droplet: the scatter of the
                # differences, not of the two means, is the noise of the derivative.
                d = np.array([plus[k] - minus[k] for k in sorted(plus)])
                var = (d.std(ddof=1) / math.sqrt(len(d)) / (xp - xm) * scale) ** 2
            else:
                var = (np.nan_to_num(ep) ** 2 + np.nan_to_num(em) ** 2) / (xp - xm) ** 2 * scale**2
            var += s**2 * (np.nan_to_num(e0) / o0) ** 2
            log_est = None
            if op > 0 and om > 0 and xp > 0 and xm > 0:
                log_est = (math.log(op) - math.log(om)) / (math.log(xp) - math.log(xm))
            out[o][x] = {
                "value": float(s),
                "error": float(math.sqrt(var)),
                "log_estimate": log_est,
                "errors_from": "paired differences" if paired else "independent means",
            }
    c = {o: {"value": stats["center"][o][0], "error": stats["center"][o][1]} for o in observables}
    return out, c, per_point


def _base_spec(
    sweep_toml: str | Path | None, sweep_dir: str | Path | None, run: dict[str, Any] | None
) -> dict[str, Any]:
    import tomllib

    if sweep_toml is not None and sweep_dir is not None:
        raise UserError("sensitivity: give sweep_toml or sweep_dir, not both")
    data: dict[str, Any]
    if sweep_toml is not None:
        p = Path(sweep_toml)
        if not p.is_file():
            raise UserError(f"{p}: no such sweep file")
        data = tomllib.loads(p.read_text())
        data.pop("axes", None)
        data.pop("points", None)
        if data.get("resolution") == "full":
            from activetissue.sweep.spec import deep_merge

            data = deep_merge({k: v for k, v in data.items() if k != "full"}, data.get("full", {}))
        data.pop("full", None)
        data.pop("resolution", None)
        base_dir = p.parent
    elif sweep_dir is not None:
        from activetissue.sweep.calibrate import spec_of_store

        spec = spec_of_store(Path(sweep_dir))
        data = {
            "run": {
                "dt": spec.run.dt, "steps": spec.run.steps, "transient": spec.run.transient,
                "output_interval": spec.run.output_interval,
                **({"cells": spec.run.cells} if spec.run.cells else {}),
            },
            "model": dict(spec.model),
            "observables": dict(spec.observables),
            "droplet": {"seeds": [d.seed for d in spec.droplets]} if spec.droplets[0].path is None
            else {"paths": [d.path for d in spec.droplets]},
        }  # fmt: skip
        base_dir = Path(".")
    else:
        data = {"run": dict(DEFAULT_RUN), "droplet": {"seeds": [0]}}
        base_dir = Path(".")
    if run:
        merged = {**data.get("run", {}), **run}
        if "steps" in run:
            merged.pop("duration", None)
        if "duration" in run:
            merged.pop("steps", None)
        data["run"] = merged
    data["_base_dir"] = str(base_dir)
    return data


def sensitivity(
    at: dict[str, float] | None = None,
    options: SensitivityOptions | None = None,
    *,
    out_dir: str | Path | None = None,
    sweep_toml: str | Path | None = None,
    sweep_dir: str | Path | None = None,
    run: dict[str, Any] | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    evaluate: Callable[[Any, Path], pd.DataFrame] | None = None,
    **fields: Any,
) -> dict[str, Any]:
    """Sensitivities (∂O/∂x)(x/O) of D and φ at a point, beside the paper's SI table.

    ``sensitivity(at, seeds=8, step=0.05)`` and
    ``sensitivity(at, SensitivityOptions(seeds=8, step=0.05))`` are the same measurement.

    Parameters
    ----------
    at : dict, optional
        The point (model keys); default the paper's ectoderm best fit. Other model keys
        (``active_scope``, …) may be given too.
    options : SensitivityOptions, optional
        The design (default: the defaults of every field): ``seeds`` per point, the
        relative ``step`` h (±10 % by default), the ``parameters`` differentiated (default
        adhesion, active_force, persistence_time), the ``observables`` (default D and φ)
        and the ``droplets`` the replicates cycle through (default one per seed).
    out_dir : path-like, optional
        Where the runs and ``sensitivity.json`` go (default: a temporary directory).
    sweep_toml : path-like, optional
        A sweep file to take the run configuration, base model and droplets from (its
        axes and points are ignored). Give at most one of ``sweep_toml`` and
        ``sweep_dir``; with neither, the paper's run (1,000 cells, 520 τ).
    sweep_dir : path-like, optional
        A finished sweep's out dir to take the run configuration, base model and droplets
        from (its axes are ignored).
    run : dict, optional
        Overrides of the run configuration (e.g. ``{"cells": 200, "duration": 220}``;
        times in τ).
    scheduler : str, optional
        Scheduler of the runs (as in :func:`activetissue.sweep.execute.run_sweep`).
    workers : int, optional
        Workers of the local cluster or SLURM jobs (as in
        :func:`activetissue.sweep.execute.run_sweep`).
    progress : bool
        Print progress of the runs on stderr.
    evaluate : callable, optional
        Replaces the simulations: ``evaluate(spec, out_dir) -> rows`` (for tests).
    **fields
        Fields of :class:`~activetissue.sweep.sensitivity_options.SensitivityOptions`
        (``seeds=8``, ``parameters=["active_force"]``), applied on ``options``.

    Returns
    -------
    dict
        ``sensitivity[O][x]`` with ``value``, ``error``, ``log_estimate``; ``center``; the
        points; the paper's table; the model reading and run configuration.

    Raises
    ------
    TypeError
        A keyword that is no option (as Python reports an unknown keyword argument).
    UserError
        A value out of range, naming it; a point without a parameter's value.
    """
    o = SensitivityOptions.from_keywords(fields, options, caller="sensitivity")
    seeds, step, observables = o.seeds, o.step, o.observables
    from activetissue.sweep.execute import execute_spec
    from activetissue.sweep.spec import MODEL_KEYS, spec_from_dict

    if at is None:  # the default preset, under the default reading
        from activetissue.model.parameters import ModelParameters

        default = ModelParameters()
        at = {k: getattr(default, k) for k in PAPER_POINT}
    at = dict(at)
    for k in at:
        if k not in MODEL_KEYS:
            raise UserError(f"at.{k}: not a model key")
    params = list(o.parameters) if o.parameters is not None else [k for k in PAPER_POINT if k in at]
    for x in params:
        if x not in at or isinstance(at[x], str):
            raise UserError(f"parameters: {x!r} needs a numeric value in at")
    data = _base_spec(sweep_toml, sweep_dir, run)
    base_dir = data.pop("_base_dir")
    # The reading given in ``at`` is the base model too, so droplets round under it.
    data.setdefault("model", {}).update({k: v for k, v in at.items() if isinstance(v, str)})
    model = {**data.get("model", {}), **at}
    deterministic = model.get("renewal", "deterministic") == "deterministic"
    dt = float(data.get("run", {}).get("dt", 0.01)) if deterministic else None
    points = design_points(at, params, step, dt=dt)
    data.update(
        name="sensitivity",
        seeds=int(seeds),
        common_seeds=True,
        points=[{k: v for k, v in p.items() if k != "role"} for p in points],
    )
    drop = data.setdefault("droplet", {"seeds": [0]})
    if "path" not in drop and "paths" not in drop:
        first = int(drop.get("seed", (drop.get("seeds") or [0])[0]))
        drop.pop("seed", None)
        drop["seeds"] = [first + i for i in range(o.droplets or seeds)]
    spec = spec_from_dict(data, base_dir=base_dir, source="sensitivity")
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(out_dir) if out_dir is not None else Path(tmp)
        if evaluate is not None:
            rows = evaluate(spec, target)
        else:
            from activetissue.sweep.store import read_store

            execute_spec(
                spec, target, scheduler=scheduler, workers=workers, resume=True, progress=progress
            )
            rows = read_store(target)
        sens, center, per_point = sensitivity_from_rows(rows, points, params, observables)
    reading = {
        k: spec.tasks()[0].model[k]
        for k in ("active_scope", "ring_point", "xi_normalization", "renewal")
    }
    result = {
        "at": at,
        "parameters": params,
        "observables": list(observables),
        "step": step,
        "seeds": int(seeds),
        "model_reading": reading,
        "run": spec.run.to_dict(),
        "sensitivity": sens,
        "center": center,
        "points": per_point,
        "paper": PAPER_SENSITIVITY,
        "method": "central differences x0(1 ± step), common seeds; error from seed standard errors",
    }
    text = format_sensitivity(result)
    if out_dir is not None:
        write_json(Path(out_dir) / "sensitivity.json", result)
        atomic_write(Path(out_dir) / "sensitivity.txt", lambda fh: fh.write(text + "\n"))
    return result
