"""From a preset to the macroscopic predictions, in minutes, dyn and dyn/cm, with error bars.

:func:`predict` runs, at a preset's point (a shipped preset or a file that
``activetissue calibrate`` wrote), the three assays that the paper predicts with no fit
parameter, and puts each prediction beside the experiment's:

1. the slab (:func:`~activetissue.assays.tension.run_tension`): the model's own surface
   tension γ by the virial, no plates, no fit;
2. the tissue surface tensiometer (:func:`~activetissue.assays.compression.run_compression`)
   on ``seeds`` round droplets: τ_r, F_eq and γ by Laplace's law;
3. the fusion of two droplets (:func:`~activetissue.assays.fusion.run_fusion`), ``fusion_seeds``
   pairs, stopping at the plateau: τ_f, and τ_f rescaled to the experiment's aggregates by
   Young's relation with the model's own γ (the slab's; or the preset's recorded γ, or the
   paper's fixed ratio, as :class:`~activetissue.pipelines.predict_options.PredictOptions`
   says).

Errors. Each natural-unit value is the mean over its seeds, its error their standard error
(one seed: that run's own error, from its fit or its blocks). The physical value adds the
preset's unit errors, with their powers (τ_r ∝ τ, F_eq ∝ K·R, γ ∝ K·R/R, rescaled τ_f ∝
τ · K·R / R²), to first order or by sampling the units (``unit_errors``). An experiment's
value is given with its error; a prediction agrees with it when they are within 2 combined
standard errors, and is "not decided" where its own error is as large as its value.

Files (``out``): ``runs/`` (each assay's run folder, reused by a resumed prediction, the
fusion resumed from its checkpoint), ``droplets/``, ``prediction.json`` (everything: the
preset, the options, every run's measurements, the combined predictions, the experiment,
the verdicts, wall times), ``prediction.txt`` (the table), ``prediction.png`` and
``preset.toml`` (the preset with the γ measured here, so that ``fuse`` and a later
``predict --set tension=preset`` rescale with it).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from activetissue.errors import UserError
from activetissue.pipelines.predict_options import PredictOptions

logger = logging.getLogger(__name__)

FILES = ("prediction.json", "prediction.txt", "prediction.png", "preset.toml")
"""What a prediction writes in its folder (beside ``runs/`` and ``droplets/``)."""

EXPERIMENT_QUANTITIES: dict[str, tuple[str, tuple[str, ...]]] = {
    "relaxation_time": ("min", ("tau_r", "tst_relaxation")),
    "F_eq": ("dyn", ("force",)),
    "surface_tension": ("dyn/cm", ("gamma",)),
    "fusion_time": ("min", ("tau_f", "fusion")),
}
"""The experimental values a prediction is compared with: canonical unit, other names."""


# --------------------------------------------------------------------------- experiment


def paper_experiment() -> dict[str, dict[str, Any]]:
    """The paper's ectoderm: τ_r 4.5 ± 0.8 min, γ 0.8 ± 0.2 dyn/cm, fusion 207 ± 23 min."""
    from activetissue.paper import experiment

    e = experiment("ectoderm")
    source = "the paper's ectoderm (Schötz et al. 2013)"

    def entry(key: str, unit: str) -> dict[str, Any]:
        return {
            "value": float(e[key]["value"]),
            "error": float(e[key]["error"]),
            "unit": unit,
            "source": source,
        }

    return {
        "relaxation_time": entry("tst_relaxation_min", "min"),
        "surface_tension": entry("surface_tension_dyn_per_cm", "dyn/cm"),
        "fusion_time": entry("fusion_time_min", "min"),
    }


def _canonical(name: str, where: str) -> str:
    key = name.strip()
    for canonical, (_, aliases) in EXPERIMENT_QUANTITIES.items():
        if key == canonical or key in aliases:
            return canonical
    raise UserError(f"{where}: quantity {name!r} is not one of {', '.join(EXPERIMENT_QUANTITIES)}")


def _to_canonical(value: float, unit: str, quantity: str, where: str) -> float:
    """``value`` in ``unit`` expressed in the quantity's canonical unit."""
    from activetissue.analysis.tensiometry import FORCE_UNITS
    from activetissue.units import conversion_factor

    want = EXPERIMENT_QUANTITIES[quantity][0]
    u = unit.strip()
    try:
        if want == "min":
            return value * conversion_factor(u, "min")
        if want == "dyn":
            return value * FORCE_UNITS[{"µN": "uN", "dyne": "dyn"}.get(u, u)]
        tension = {"dyn/cm": 1.0, "mN/m": 1.0, "N/m": 1e3, "erg/cm^2": 1.0}
        return value * tension[u]
    except (UserError, KeyError):
        raise UserError(f"{where}: unit {unit!r} is not a unit of {quantity}") from None


def read_experiment(path: str | os.PathLike[str] | None) -> dict[str, dict[str, Any]]:
    """The experiment to compare with: a CSV file, or the paper's ectoderm (``None``).

    The CSV has the columns ``quantity``, ``value``, ``error`` and ``unit``, one row per
    measured quantity: ``relaxation_time`` (s, min, h), ``F_eq`` (dyn, N, mN, uN, nN, mg),
    ``surface_tension`` (dyn/cm, mN/m, N/m) and ``fusion_time`` (s, min, h); others are
    refused. Values are converted to min, dyn and dyn/cm.

    Raises
    ------
    UserError
        A missing file, a missing column, a row that does not read (naming its line).
    """
    if path is None:
        return paper_experiment()
    import csv

    p = Path(path)
    if not p.is_file():
        raise UserError(f"--experiment {path}: no such file")
    out: dict[str, dict[str, Any]] = {}
    with open(p, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        missing = {"quantity", "value", "unit"} - set(reader.fieldnames or ())
        if missing:
            raise UserError(f"{p}: missing column(s) {', '.join(sorted(missing))}")
        for line, row in enumerate(reader, start=2):
            where = f"{p}:{line}"
            quantity = _canonical(row["quantity"] or "", where)
            try:
                value = float(row["value"])
                error = float(row.get("error") or 0.0)
            except ValueError:
                raise UserError(f"{where}: value and error must be numbers") from None
            if not (math.isfinite(value) and math.isfinite(error) and error >= 0):
                raise UserError(f"{where}: value and error must be finite, error >= 0")
            unit = row["unit"] or ""
            out[quantity] = {
                "value": _to_canonical(value, unit, quantity, where),
                "error": _to_canonical(error, unit, quantity, where),
                "unit": EXPERIMENT_QUANTITIES[quantity][0],
                "source": f"{p.name}:{line}",
            }
    if not out:
        raise UserError(f"{p}: no rows")
    return out


def verdict(prediction: Mapping[str, Any] | None, experiment: Mapping[str, Any] | None) -> str:
    """The prediction beside the experiment, in words.

    ``agrees`` within 2 combined standard errors, else ``differs`` with the distance in
    them; ``not decided`` where the prediction's error is as large as its value; ``no
    prediction`` (with why) where it has no value; ``—`` without an experiment.
    """
    if prediction is None or prediction.get("value") is None:
        note = (prediction or {}).get("note")
        return f"no prediction ({note})" if note else "no prediction"
    if experiment is None:
        return "—"
    p, sp = float(prediction["value"]), float(prediction.get("error") or 0.0)
    e, se = float(experiment["value"]), float(experiment.get("error") or 0.0)
    if sp >= abs(p):
        return "not decided (the prediction's error is as large as its value)"
    scale = math.hypot(sp, se)
    z = (p - e) / scale if scale > 0 else math.inf * (1 if p != e else 0)
    if abs(z) <= 2.0:
        return f"agrees ({z:+.1f} σ)"
    return f"differs ({z:+.1f} σ; {p / e:.2g} × the experiment's)"


# --------------------------------------------------------------------------- runs


@dataclasses.dataclass
class _Chain:
    """What the stages share: where they write, the model, its units, the sizes."""

    out: Path
    preset: Any  # activetissue.presets.Preset
    parameters: Any  # ModelParameters
    units: Any  # SimulationUnits, with the preset's errors
    options: PredictOptions
    sizes: dict[str, Any]
    dt: float
    seed: int
    resume: bool
    progress: Callable[[str], Any] | None
    wall: dict[str, float] = dataclasses.field(default_factory=dict)

    def bar(self, name: str) -> Any:
        return self.progress(name) if self.progress is not None else None

    def record_of(self, d: Path) -> dict[str, Any] | None:
        path = d / "summary.json"
        return json.loads(path.read_text()) if path.is_file() else None

    def same_run(
        self, summary: Mapping[str, Any] | None, seed: int, options: Any, ignore: tuple = ()
    ) -> bool:
        """Whether a run folder's summary is this prediction's run (to reuse on resume);
        ``ignore`` names options a run records as resolved (a wall spacing)."""
        if not self.resume or summary is None:
            return False
        recorded = summary.get("options") or {}
        wanted = {k: v for k, v in options.to_dict().items() if k not in ignore}
        return (
            int(summary.get("seed", -1)) == seed
            and float(summary.get("dt", self.dt)) == self.dt
            and {k: recorded.get(k) for k in wanted} == wanted
            and _same_model(summary.get("parameters") or {}, self.parameters.to_dict())
        )


def _same_model(recorded: Mapping[str, Any], wanted: Mapping[str, Any]) -> bool:
    """The model keys a run records equal those wanted (a slab's boundary is its own)."""
    skip = {"boundary", "box_length"}
    return all(recorded.get(k) == v for k, v in wanted.items() if k not in skip)


def _with_bar(chain: _Chain, name: str, work: Callable[[Any], dict[str, Any]]) -> dict[str, Any]:
    """``work(progress)`` with the run's progress callable, closed afterwards."""
    bar = chain.bar(name)
    try:
        return work(bar)
    finally:
        if bar is not None and hasattr(bar, "close"):
            bar.close()


def _run_tension(chain: _Chain) -> dict[str, Any]:
    """The slab (one run): the model's γ in K, reused when a resumed prediction has it."""
    from activetissue.assays.tension import run_tension
    from activetissue.assays.tension.options import TensionOptions

    s = chain.sizes
    options = TensionOptions(
        cells=s["tension_cells"],
        equilibrate=s["tension_equilibrate"],
        duration=s["tension_duration"],
    ).validate()
    d = chain.out / "runs" / "tension"
    summary = chain.record_of(d)
    if not chain.same_run(summary, chain.seed, options):
        summary = _with_bar(chain, "tension", lambda bar: run_tension(
            d, options, parameters=chain.parameters, seed=chain.seed, dt=chain.dt,
            progress=bar, quiet=True))  # fmt: skip
    assert summary is not None
    return summary


def _droplet(chain: _Chain, cells: int, seed: int) -> Path:
    """A droplet file in ``out/droplets`` (prepared once: ball or cube, as the options say)."""
    from activetissue.assays.droplet.run import prepare_droplet
    from activetissue.assays.droplet.write import save_droplet

    shape = chain.options.droplet_shape
    path = chain.out / "droplets" / f"n{cells}-s{seed}-{shape}.gsd"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        rounding = chain.parameters if shape == "ball" else None
        tissue, report = prepare_droplet(cells, seed, initial_shape=shape, rounding=rounding)
        save_droplet(path, tissue, report)
    return path


def _run_compressions(chain: _Chain) -> list[dict[str, Any]]:
    """One tensiometer run per seed (a droplet each); finished runs reused on resume."""
    from activetissue.assays.compression import run_compression
    from activetissue.assays.compression.options import CompressionOptions

    s = chain.sizes
    options = CompressionOptions(
        hold_time=s["hold_time"], bootstrap=chain.options.bootstrap
    ).validate()
    out = []
    for k in range(s["seeds"]):
        seed = chain.seed + k
        d = chain.out / "runs" / "compression" / f"seed{seed}"
        summary = chain.record_of(d)
        same = chain.same_run(summary, seed, options, ignore=("wall_spacing",))
        if not (same and summary and summary.get("status") == "complete"):
            droplet = _droplet(chain, s["compression_cells"], seed)
            summary = _with_bar(chain, f"compression seed {seed}", lambda bar, droplet=droplet,
                                d=d, seed=seed: run_compression(
                droplet, d, options, parameters=chain.parameters, dt=chain.dt, seed=seed,
                progress=bar, quiet=True))  # fmt: skip
        assert summary is not None
        out.append({**summary, "folder": str(d.relative_to(chain.out))})
    return out


def _fusion_options(chain: _Chain, k: int, gamma: dict[str, Any] | None) -> Any:
    from activetissue.assays.fusion.options import FusionOptions

    s, o = chain.sizes, chain.options
    seed = chain.seed + k
    extra: dict[str, Any] = {}
    if o.tension == "paper":
        extra["tension_ratio"] = 23.0
    elif gamma is not None and (gamma.get("value") or 0.0) > 0:  # else: no minutes (noted)
        extra["surface_tension"] = gamma["value"]
        extra["surface_tension_error"] = gamma.get("error") or 0.0
    return FusionOptions(
        cells=s["fusion_cells"],
        droplet_seeds=(1000 + 2 * seed, 1001 + 2 * seed),
        droplet_shape=o.droplet_shape,
        duration=s["fusion_duration"],
        measure_every=s["measure_every"],
        plateau_stop=True,
        decay_start=o.fusion_decay_start,
        checkpoint_every=max(s["measure_every"], min(500.0, s["fusion_duration"] / 4)),
        bootstrap=o.bootstrap,
        figures=False,
        **extra,
    ).validate()


def _run_fusions(chain: _Chain, gamma: dict[str, Any] | None) -> list[dict[str, Any]]:
    """``fusion_seeds`` pairs fused to their plateau (or the duration); an interrupted one
    resumes from its checkpoint, a finished one is reused, on resume."""
    from activetissue.assays.fusion import run_fusion

    out = []
    for k in range(chain.sizes["fusion_seeds"]):
        seed = chain.seed + k
        options = _fusion_options(chain, k, gamma)
        d = chain.out / "runs" / "fusion" / f"seed{seed}"
        summary = chain.record_of(d)
        if not chain.same_run(summary, seed, options):
            resume = chain.resume and (d / "checkpoint.npz").is_file()
            summary = _with_bar(chain, f"fusion seed {seed}", lambda bar, d=d, seed=seed,
                                options=options, resume=resume: run_fusion(
                None, None, d, options, parameters=chain.parameters, dt=chain.dt, seed=seed,
                resume=resume, progress=bar, quiet=True))  # fmt: skip
        assert summary is not None
        out.append({**summary, "folder": str(d.relative_to(chain.out))})
    return out


# --------------------------------------------------------------------------- combining


def seed_mean(entries: list[Mapping[str, Any]]) -> dict[str, Any]:
    """Mean over seeds of ``{value, error}`` entries (those with a value), with its error:
    the standard error of the mean over two or more seeds, else the one run's own error.

    Returns ``{value, error, n, values, note}``; the note gathers why runs gave no value.
    """
    values = [float(e["value"]) for e in entries if e.get("value") is not None]
    notes = sorted({str(e["note"]) for e in entries if e.get("value") is None and e.get("note")})
    out: dict[str, Any] = {"n": len(values), "runs": len(entries), "values": values}
    if not values:
        return {**out, "value": None, "error": None, "note": "; ".join(notes) or "no value"}
    mean = sum(values) / len(values)
    if len(values) > 1:
        sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1))
        error, how = sd / math.sqrt(len(values)), "standard error over seeds"
    else:
        own = next(e.get("error") for e in entries if e.get("value") is not None)
        error, how = (float(own) if own is not None else None), "the one run's own error"
    note = f"{len(values)} of {len(entries)} runs" + (f" ({'; '.join(notes)})" if notes else "")
    return {**out, "value": mean, "error": error, "error_from": how, "note": note}


def to_physical(
    q: Mapping[str, Any],
    dims: tuple[float, float, float],
    factor: float,
    unit: str,
    units: Any,
    mode: str,
    *,
    extra_relative: float = 0.0,
    seed: int = 0,
) -> dict[str, Any]:
    """A natural-unit ``{value, error}`` in physical units, the units' errors included.

    The physical value is value × factor × R^a τ^b (K·R)^c with ``dims`` = (a, b, c) and
    R in µm, τ in s, K·R in dyn; ``extra_relative`` is a relative error that comes with the
    conversion besides the units' (the experiment's γ in the rescaled fusion time). With
    ``mode="propagate"`` the relative errors add in quadrature
    (:func:`activetissue.units.scaled_with_error`); with ``"sample"`` the units are drawn
    log-normal (:func:`activetissue.units.sample_scaled`) and the error is half the 68 %
    interval, reported as ``interval_68``.
    """
    from activetissue.units import power_relative_error, sample_scaled, scaled_with_error

    value, error = q.get("value"), q.get("error")
    rel_units = power_relative_error(dims, units.relative_errors)
    rel = math.hypot(rel_units, extra_relative)
    base = units.length_um ** dims[0] * units.time_s ** dims[1] * units.force_dyn ** dims[2]
    out: dict[str, Any] = {"unit": unit, "units_relative_error": rel_units, "how": mode}
    if value is None:
        return {**out, "value": None, "error": None, "note": q.get("note")}
    pv, pe = scaled_with_error(value, error, factor * base, rel)
    out.update(value=pv, error=pe, statistical_error=abs((error or 0.0) * factor * base))
    if mode == "sample":
        import numpy as np

        draws = sample_scaled(
            float(value) * factor,
            float(error or 0.0) * factor,
            [
                (units.length_um, units.length_error_um, dims[0]),
                (units.time_s, units.time_error_s, dims[1]),
                (units.force_dyn, units.force_error_dyn, dims[2]),
                (1.0, extra_relative, 1.0),
            ],
            seed=seed,
        )
        lo, mid, hi = np.percentile(draws, [15.865, 50.0, 84.135])
        out.update(
            error=0.5 * float(hi - lo), median=float(mid), interval_68=[float(lo), float(hi)]
        )
    return out


DIMENSIONS = {
    "relaxation_time": ((0, 1, 0), 1 / 60, "min"),
    "F_eq": ((0, 0, 1), 1.0, "dyn"),
    "surface_tension": ((-1, 0, 1), 1e4, "dyn/cm"),
    "decay_time": ((0, 1, 0), 1 / 60, "min"),
}
"""Each prediction's powers of (R, τ, K·R), the factor from (µm, s, dyn) and the unit."""


def _combined(
    chain: _Chain,
    tension: dict[str, Any] | None,
    compressions: list[dict[str, Any]],
    fusions: list[dict[str, Any]],
    experiment: dict[str, dict[str, Any]],
) -> dict[str, Any]:
    """Every prediction: natural units (mean over seeds), physical units, the experiment's
    value and the verdict."""
    mode, units = chain.options.unit_errors, chain.units
    rows: dict[str, Any] = {}

    def add(
        name: str,
        label: str,
        natural: dict[str, Any],
        key: str,
        exp_key: str | None,
        unit: str,
        **extra: Any,
    ) -> None:
        dims, factor, punit = DIMENSIONS[key]
        physical = to_physical(natural, dims, factor, punit, units, mode, seed=chain.seed)
        exp = experiment.get(exp_key) if exp_key else None
        rows[name] = {
            "label": label,
            "natural": {**natural, "unit": unit},
            "physical": physical,
            "experiment": exp,
            "verdict": verdict(physical, exp),
            **extra,
        }

    for key, label, unit in (
        ("relaxation_time", "τ_r, tensiometer", "tau"),
        ("F_eq", "F_eq, tensiometer plateau", "K*R"),
        ("surface_tension", "γ, tensiometer (Laplace)", "K"),
    ):
        natural = seed_mean([c.get(key) or {} for c in compressions])
        exp_key = key if key in ("relaxation_time", "F_eq") else "surface_tension"
        add(f"tensiometer_{key}", label, natural, key, exp_key, unit)
    if tension is not None:
        g = tension["surface_tension"]
        natural = {"value": g["value"], "error": g["error"], "n": 1, "note": g.get("method")}
        add(
            "slab_surface_tension",
            "γ, slab (virial)",
            natural,
            "surface_tension",
            "surface_tension",
            "K",
        )
    tau_f = seed_mean([f.get("decay_time") or {} for f in fusions])
    label = "τ_f, fusion (model time)"
    if chain.options.fusion_decay_start == "onset":
        label = "τ_f, fusion from its onset (model time)"
    add("fusion_decay_time", label, tau_f, "decay_time", None, "tau")
    rows["fusion_time"] = _fusion_minutes(chain, tau_f, fusions, tension, experiment)
    return rows


def _gamma_for_fusion(
    chain: _Chain, tension: dict[str, Any] | None
) -> tuple[dict[str, Any] | None, str]:
    """The model's γ (K) that fusion's minutes rescale with, and where it comes from."""
    o = chain.options
    if o.tension == "slab":
        assert tension is not None
        g = tension["surface_tension"]
        return {"value": g["value"], "error": g["error"]}, "the slab measured here"
    if o.tension == "preset":
        g = chain.preset.surface_tension
        return {"value": g["value"], "error": g.get("error")}, (
            f"the preset's recorded γ ({g.get('source') or 'no source given'})"
        )
    return None, "the paper's fixed γ_exp/γ_sim = 23 and R_exp/R_sim = 2"


def _fusion_minutes(
    chain: _Chain,
    tau_f: dict[str, Any],
    fusions: list[dict[str, Any]],
    tension: dict[str, Any] | None,
    experiment: dict[str, dict[str, Any]],
) -> dict[str, Any]:
    """τ_f in the experiment's minutes by Young's relation: τ_f · τ · (R_exp/R_sim) ·
    (γ_sim/γ_exp), the model's own γ by default; the units' errors with their powers."""
    from activetissue.analysis.fusion import paper_aggregate_radius_um

    gamma, source = _gamma_for_fusion(chain, tension)
    exp = experiment.get("fusion_time")
    g_exp = experiment.get("surface_tension") or paper_experiment()["surface_tension"]
    radius = [0.5 * (f["setup"]["outer_radius_a"] + f["setup"]["outer_radius_b"]) for f in fusions]
    r_sim = sum(radius) / len(radius)
    r_exp = paper_aggregate_radius_um()
    row: dict[str, Any] = {
        "label": "τ_f rescaled to the experiment (Young)",
        "tension": source,
        "experiment": exp,
    }
    if gamma is None:  # the paper's fixed ratios: τ_exp = τ_f τ (2 / 23)
        natural = {
            **tau_f,
            "value": None if tau_f["value"] is None else tau_f["value"] * 2 / 23,
            "error": None if tau_f["error"] is None else tau_f["error"] * 2 / 23,
        }
        physical = to_physical(
            natural,
            (0, 1, 0),
            1 / 60,
            "min",
            chain.units,
            chain.options.unit_errors,
            seed=chain.seed,
        )
        row.update(natural={**natural, "unit": "tau (x 2/23)"}, physical=physical)
    elif not gamma["value"] > 0:
        note = f"the model's surface tension is not positive (γ = {gamma['value']:.3g} K)"
        natural = {**tau_f, "value": None, "error": None, "note": note}
        physical = {"value": None, "error": None, "unit": "min", "note": note}
        row.update(natural=natural, gamma_sim=gamma, physical=physical)
    else:
        # τ_exp = [τ_f γ_sim / R_sim] · R_exp / γ_exp · τ · (K·R) / R², in min
        value = None if tau_f["value"] is None else tau_f["value"] * gamma["value"] / r_sim
        rel = None
        if value is not None:
            rel = math.hypot(
                (tau_f["error"] or 0.0) / tau_f["value"],
                (gamma.get("error") or 0.0) / gamma["value"],
            )
        natural = {
            **tau_f,
            "value": value,
            "error": None if value is None else value * rel,
            "unit": "tau K / R (tau_f gamma_sim / R_sim)",
        }
        factor = r_exp * 1e4 / float(g_exp["value"]) / 60.0
        g_rel = float(g_exp.get("error") or 0.0) / float(g_exp["value"])
        physical = to_physical(
            natural,
            (-2, 1, 1),
            factor,
            "min",
            chain.units,
            chain.options.unit_errors,
            extra_relative=g_rel,
            seed=chain.seed,
        )
        if gamma["value"] > 0:
            row["tension_ratio"] = float(g_exp["value"]) / chain.units.tension_dyn_per_cm_of(
                gamma["value"]
            )
        row.update(
            natural=natural,
            physical=physical,
            gamma_sim=gamma,
            R_sim=r_sim,
            R_exp_um=r_exp,
            gamma_exp=g_exp,
        )
    if row["physical"].get("value") is None and not row["physical"].get("note"):
        row["physical"]["note"] = tau_f.get("note")
    row["verdict"] = verdict(row["physical"], exp)
    return row


# --------------------------------------------------------------------------- the chain


def predict(
    preset: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    options: PredictOptions | None = None,
    *,
    experiment: str | os.PathLike[str] | None = None,
    model: Mapping[str, Any] | None = None,
    dt: float = 0.01,
    seed: int = 1,
    resume: bool = False,
    progress: Callable[[str], Any] | None = None,
    **keywords: Any,
) -> dict[str, Any]:
    """Predict the tensiometer's and the fusion's results at a preset (module notes).

    Parameters
    ----------
    preset : str or path-like
        A shipped preset's name or a preset file (``calib/preset.toml``).
    out_dir : path-like
        Receives ``runs/``, ``droplets/``, ``prediction.json``, ``.txt``, ``.png`` and
        ``preset.toml``.
    options : PredictOptions, optional
        Sizes, seeds, the droplets' shape, the tension behind fusion's minutes, how the
        units' errors enter (default: the quick size).
    experiment : path-like, optional
        A CSV of measured values (:func:`read_experiment`); default the paper's ectoderm.
    model : mapping, optional
        Model keys overriding the preset's (the preset's units are kept; recorded).
    dt : float
        Time step (τ).
    seed : int
        Seed of the first run of each assay (the k-th uses ``seed + k``).
    resume : bool
        Reuse the finished runs in ``out_dir/runs`` made with the same settings and resume
        an interrupted fusion from its checkpoint.
    progress : callable(name) -> progress or None
        Gives each run its progress callable (:data:`activetissue.simulation.Progress`;
        closed afterwards when it has ``close``).
    **keywords
        Fields of :class:`PredictOptions` by name, replacing those of ``options``.

    Returns
    -------
    dict
        What ``prediction.json`` holds: ``predictions`` (per quantity: natural, physical,
        experiment, verdict), ``runs`` (each run's measurements), the preset, the options
        and sizes, the units, wall times.

    Raises
    ------
    UserError
        A bad preset, option or experiment file (before any run), or a preset without a
        recorded γ under ``tension="preset"``.
    """
    from activetissue import __version__
    from activetissue.analysis.tensiometry import SimulationUnits
    from activetissue.model.parameters import ModelParameters, check_dt
    from activetissue.presets import load_preset

    opts = PredictOptions.from_keywords(keywords, options, caller="predict")
    check_dt(dt)
    p = load_preset(preset)
    parameters = ModelParameters.from_dict({"preset": os.fspath(preset), **(model or {})})
    parameters.validate(dt)
    exp = read_experiment(experiment)
    if opts.tension == "preset" and p.surface_tension is None:
        raise UserError(
            f"tension: the preset {p.name} records no surface tension; use tension=slab"
        )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    chain = _Chain(
        out,
        p,
        parameters,
        SimulationUnits.from_preset(os.fspath(preset)),
        opts,
        opts.sizes(),
        dt,
        seed,
        resume,
        progress,
    )
    start = time.perf_counter()
    tension = None
    if opts.tension == "slab":
        tension = _timed(chain, "tension", lambda: _run_tension(chain))
    compressions = _timed(chain, "compression", lambda: _run_compressions(chain))
    gamma, _ = _gamma_for_fusion(chain, tension)
    fusions = _timed(chain, "fusion", lambda: _run_fusions(chain, gamma))
    chain.wall["total"] = time.perf_counter() - start
    rows = _combined(chain, tension, compressions, fusions, exp)
    result = {
        "protocol": "predict",
        "version": __version__,
        "parameters": parameters.to_dict(),
        "reading": parameters.reading,
        "parameters_preset": parameters.preset(),  # None where model keys override it
        "preset": p.to_dict(),
        "model_overrides": dict(model or {}),
        "options": opts.to_dict(),
        "sizes": chain.sizes,
        "dt": dt,
        "seed": seed,
        "units": chain.units.to_dict(),
        "experiment": exp,
        "predictions": rows,
        "runs": {
            "tension": _run_record(tension) if tension is not None else None,
            "compression": [_run_record(c) for c in compressions],
            "fusion": [_run_record(f) for f in fusions],
        },
        "wall_time_s": chain.wall,
        "load_average": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
    }
    _write(chain, result, compressions, fusions)
    return result


def _timed(chain: _Chain, name: str, work: Callable[[], Any]) -> Any:
    logger.info("predict: %s", name)
    t0 = time.perf_counter()
    result = work()
    chain.wall[name] = time.perf_counter() - t0
    return result


RUN_KEYS = (
    "folder",
    "seed",
    "status",
    "stopped",
    "time",
    "relaxation_time",
    "F_eq",
    "surface_tension",
    "decay_time",
    "AR_inf",
    "rescaled_decay_time",
    "aspect_ratio",
    "fit",
    "force_balance",
    "plateau",
    "droplet",
    "setup",
    "classification",
    "slab_thickness",
    "cells_outside_slab",
    "wall_time_s",
)
"""What ``prediction.json`` keeps of each run's summary (the rest is in its folder)."""


def _run_record(summary: Mapping[str, Any]) -> dict[str, Any]:
    out = {k: summary[k] for k in RUN_KEYS if k in summary}
    if "setup" in out:  # a fusion's setup: its placement and droplets, not its roundness lists
        out["setup"] = {k: v for k, v in out["setup"].items() if k != "rotation"}
    return out


def _write(
    chain: _Chain,
    result: dict[str, Any],
    compressions: list[dict[str, Any]],
    fusions: list[dict[str, Any]],
) -> None:
    """``prediction.json``, ``.txt``, ``.png`` and ``preset.toml``, each written atomically."""
    from activetissue.io.jsonio import atomic_write, write_json
    from activetissue.plots import save_figure
    from activetissue.plots.predictions import plot_predictions
    from activetissue.presets import preset_text

    out = chain.out
    text = format_prediction(result) + "\n"
    atomic_write(out / "prediction.txt", lambda fh: fh.write(text))
    curves = {
        "compression": [_force_curve(out / c["folder"], c) for c in compressions],
        "fusion": [_ar_curve(out / f["folder"], f) for f in fusions],
    }
    fig = plot_predictions(
        result["predictions"],
        curves,
        title=f"predictions at {chain.preset.name} ({chain.options.size})",
    )
    save_figure(fig, out / "prediction.png", dpi=120)
    rows = result["predictions"]
    gamma = rows.get("slab_surface_tension")
    if gamma is not None and gamma["natural"]["value"] is not None:
        s = chain.sizes
        recorded = dataclasses.replace(
            chain.preset,
            surface_tension={
                "value": gamma["natural"]["value"],
                "error": gamma["natural"]["error"] or 0.0,
                "unit": "K",
                "source": f"activetissue predict: slab of {s['tension_cells']} cells, "
                f"{s['tension_duration']:g} τ sampled after {s['tension_equilibrate']:g} τ, "
                f"seed {chain.seed}",
            },
        )
        comment = (
            f"{chain.preset.name} with the surface tension measured by activetissue predict "
            f"(the slab); fusion's minutes rescale with it."
        )
        preset = preset_text(recorded, table=_table(chain.preset.name), comment=comment)
        atomic_write(out / "preset.toml", lambda fh: fh.write(preset))
        result["preset_written"] = str(out / "preset.toml")
    write_json(out / "prediction.json", result)


def _table(name: str) -> str:
    stem = Path(name).stem if name.endswith(".toml") else name
    clean = "".join(c if c.isalnum() or c == "_" else "_" for c in stem)
    return clean or "preset"


def _force_curve(d: Path, summary: Mapping[str, Any]) -> dict[str, Any]:
    """The force on the top plate after the stop (thinned), and its fit."""
    import pandas as pd

    table = pd.read_csv(d / "force.csv")
    t_stop = (summary.get("setup") or {}).get("stop_time") or 0.0
    keep = table["time"] >= t_stop
    step = max(1, int(keep.sum()) // 400)
    fit = summary.get("fit") or {}
    return {
        "time": (table["time"][keep] - t_stop).to_numpy(float)[::step].tolist(),
        "force": table["force_top"][keep].to_numpy(float)[::step].tolist(),
        "fit": fit,
        "seed": summary.get("seed"),
    }


def _ar_curve(d: Path, summary: Mapping[str, Any]) -> dict[str, Any]:
    """The pair's hull aspect ratio against time, and its fit."""
    import pandas as pd

    table = pd.read_csv(d / "aspect_ratio.csv")
    return {
        "time": table["time"].to_numpy(float).tolist(),
        "aspect_ratio": table["aspect_ratio"].to_numpy(float).tolist(),
        "fit": summary.get("fit") or {},
        "seed": summary.get("seed"),
    }


# --------------------------------------------------------------------------- the table


def _pm(q: Mapping[str, Any] | None, unit: str = "") -> str:
    if not q or q.get("value") is None:
        return "—"
    v, e = float(q["value"]), q.get("error")
    if e is None:
        return f"{v:.3g} {unit}".rstrip()
    return f"{v:.3g} ± {float(e):.2g} {unit}".rstrip()


def format_prediction(result: Mapping[str, Any]) -> str:
    """The predictions as a table: natural units, physical units (the units' errors in),
    the experiment, the verdict; then the notes of what did not give a value."""
    p, u, s = result["preset"], result["units"], result["sizes"]
    m = result["parameters"]
    lines = [
        f"predictions at {p['name']}: Γ {m['adhesion']:g}, σ {m['active_force']:g}, p_t "
        f"{m['persistence_time']:g} ({result['reading']})",
        f"units: τ = {u['time_s']:.3g} ± {u['time_error_s']:.2g} s, R = {u['length_um']:.3g} ± "
        f"{u['length_error_um']:.2g} µm, K·R = {u['force_dyn']:.3g} ± {u['force_error_dyn']:.2g} "
        f"dyn; their errors {result['options']['unit_errors']}d into the physical values",
        f"size {result['options']['size']}: slab {s['tension_cells']} cells; tensiometer "
        f"{s['seeds']} × {s['compression_cells']} cells held {s['hold_time']:g} τ; fusion "
        f"{s['fusion_seeds']} × 2 × {s['fusion_cells']} cells up to {s['fusion_duration']:g} τ",
        "",
        f"{'quantity':<40}{'natural':>22}  {'physical':>24}  {'experiment':>18}  verdict",
    ]
    notes = []
    for row in result["predictions"].values():
        nat, phys, exp = row["natural"], row["physical"], row.get("experiment")
        lines.append(
            f"{row['label']:<40}{_pm(nat, _short(nat.get('unit'))):>22}  "
            f"{_pm(phys, phys['unit']):>24}  {_pm(exp, (exp or {}).get('unit', '')):>18}  "
            f"{row['verdict']}"
        )
        if nat.get("value") is None and nat.get("note"):
            notes.append(f"{row['label']}: {nat['note']}")
    fusion = result["predictions"]["fusion_time"]
    lines += ["", f"fusion's minutes rescaled with {fusion['tension']}"]
    if fusion.get("tension_ratio"):
        lines[-1] += f" (γ_exp/γ_sim = {fusion['tension_ratio']:.3g})"
    if notes:
        lines += ["", "not measured:"] + [f"  {n}" for n in notes]
    w = result["wall_time_s"]
    lines += [
        "",
        "wall time: " + ", ".join(f"{k} {v:.0f} s" for k, v in w.items()),
    ]
    return "\n".join(lines)


def _short(unit: str | None) -> str:
    return {"tau K / R (tau_f gamma_sim / R_sim)": "τK/R", "tau (x 2/23)": "τ"}.get(
        unit or "", unit or ""
    )
