"""Sweep specifications: a TOML file → the list of runs (point × replicate).

A sweep file holds

* top-level keys: ``name``, ``seed`` (the sweep seed), ``seeds`` (replicates per point),
  ``resolution`` (``"coarse"`` or ``"full"``; ``"full"`` deep-merges the ``[full]`` table over
  the file) and ``common_seeds`` (replicate k of every point uses the same seed; for finite
  differences) or ``replicate_seeds`` (the seed of each replicate, used as given: replicate k
  of every point runs on ``replicate_seeds[k]``, for a study that fixes its own seeds);
* ``[run]``: ``dt`` (τ), ``duration`` (τ, including the transient) or ``steps``, ``transient``
  (τ discarded before analysis, default 20), ``output_interval`` (τ between recorded frames,
  default 1), ``cells``;
* ``[model]``: base values of any :class:`~activetissue.model.parameters.ModelParameters` key;
* ``[axes]``: ``model.<key> = [values]`` or ``{start, stop, num}`` / ``{start, stop, step}``
  (inclusive; ``log = true`` for geometric spacing) — the sweep is the Cartesian product, the
  first axis outermost; or ``[[points]]``: an explicit list of ``{model.<key> = value}``;
* ``[droplet]``: ``path`` / ``paths`` (GSD files, relative to the sweep file) or ``seed`` /
  ``seeds`` (droplets of ``run.cells`` cells prepared on the fly and cached in the out dir);
  replicate k starts from droplet k mod (number of droplets);
* ``[observables]``: ``measure`` (subset of :data:`OBSERVABLES`), ``t_c_min_lag`` (τ),
  ``remove_rotation``, ``phi_method`` (``"hull"`` or ``"radial"``), ``phi_frames``,
  ``estimator`` of D and α (``"diffusive"``, the default, or ``"paper"``) and
  ``diffusive_window`` (a table of :class:`~activetissue.analysis.dynamics.DiffusiveWindow`'s
  fields);
* ``[output]``: ``trajectories`` (keep a GSD per run), ``curve_points`` (lags kept of each MSD);
* ``[execution]``: ``scheduler``, ``workers``, ``shared_filesystem``, ``slurm`` (keyword
  arguments of dask-jobqueue's SLURMCluster), ``threads`` (numba and FFT threads of each run
  under the ``serial`` scheduler: default 1, as on a worker; 0 leaves the process's setting).

Seeds are per run, never per worker: replicate k of a point gets
``derive_seed(sweep seed, point's full model parameters, k)`` (or ``replicate_seeds[k]``), so
the same sweep gives the same store on any number of workers, and adding values to an axis
leaves the other runs unchanged.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from activetissue import _checks
from activetissue.analysis.dynamics import DiffusiveWindow
from activetissue.analysis.glassy_options import ESTIMATORS
from activetissue.errors import UserError
from activetissue.model.parameters import ModelParameters
from activetissue.options import check_keys

OBSERVABLES = ("D", "alpha", "t_c", "tau_star", "phi", "max_overlap", "clusters", "detached")
"""Observables a sweep can measure (the dynamics ones come from one MSD)."""
MODEL_KEYS = tuple(f.name for f in fields(ModelParameters))
_TOP_KEYS = {
    "name",
    "seed",
    "seeds",
    "resolution",
    "common_seeds",
    "replicate_seeds",
    "run",
    "model",
    "axes",
    "points",
    "droplet",
    "observables",
    "output",
    "execution",
    "full",
}
_RUN_KEYS = {"dt", "duration", "steps", "transient", "output_interval", "cells"}
_DROPLET_KEYS = {"path", "paths", "seed", "seeds", "max_rounding_time", "rounding"}
_OBS_KEYS = {
    "measure",
    "t_c_min_lag",
    "remove_rotation",
    "phi_method",
    "phi_frames",
    "estimator",
    "diffusive_window",
}
_OUTPUT_KEYS = {"trajectories", "curve_points"}
_EXEC_KEYS = {"scheduler", "workers", "shared_filesystem", "slurm", "threads"}
_RANGE_KEYS = {"start", "stop", "num", "step", "log"}


def derive_seed(*parts: Any) -> int:
    """A seed in [0, 2**63) from any JSON-serialisable parts (stable across machines)."""
    text = json.dumps(parts, sort_keys=True, separators=(",", ":"), default=str)
    return int.from_bytes(hashlib.blake2b(text.encode(), digest_size=8).digest(), "big") >> 1


def _clean(x: float) -> float:
    """Round to 12 significant digits so linspace noise (0.30000000000000004) stays out."""
    return float(f"{x:.12g}")


@dataclass(frozen=True)
class PointRun:
    """Run length and cadence of each sweep point, in steps (times in τ are derived).

    The default is the paper's protocol: a 20 τ transient, then 500 τ measured (52,000
    steps of 0.01 τ). A standalone run's configuration is
    :class:`activetissue.assays.run.options.RunOptions`.

    Attributes
    ----------
    dt : float
        Time step (τ).
    steps : int
        Total steps, transient included.
    transient_steps : int
        Steps discarded before analysis.
    output_every : int
        Steps between recorded frames.
    cells : int or None
        Cells of droplets prepared on the fly.
    """

    dt: float = 0.01
    steps: int = 52_000
    transient_steps: int = 2_000
    output_every: int = 100
    cells: int | None = 1000

    @property
    def duration(self) -> float:
        return self.steps * self.dt

    @property
    def transient(self) -> float:
        return self.transient_steps * self.dt

    @property
    def output_interval(self) -> float:
        return self.output_every * self.dt

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class DropletSource:
    """Where a run's initial droplet comes from: a GSD file or (cells, seed) prepared."""

    cells: int | None
    seed: int | None = None
    path: str | None = None
    max_rounding_time: float = 300.0
    digest: str | None = None
    rounding: dict[str, Any] = field(default_factory=dict)

    def identity(self) -> dict[str, Any]:
        """What identifies the droplet (a file by its name and content, not its location)."""
        if self.path is not None:
            return {"file": Path(self.path).name, "sha256": self.digest}
        return {
            "cells": self.cells,
            "seed": self.seed,
            "max_rounding_time": self.max_rounding_time,
            "rounding": dict(sorted(self.rounding.items())),
        }

    @property
    def name(self) -> str:
        if self.path is not None:
            return Path(self.path).name
        tag = derive_seed(self.identity()["rounding"]) % 16**6
        return f"droplet-n{self.cells}-s{self.seed}-r{tag:06x}.gsd"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Task:
    """One run: a point of the sweep and a replicate (everything a worker needs)."""

    key: str
    point: int
    replicate: int
    seed: int
    model: dict[str, Any]
    axes: dict[str, Any]
    run: PointRun
    droplet: DropletSource
    observables: dict[str, Any]
    output: dict[str, Any]
    sweep: str
    sweep_seed: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "point": self.point,
            "replicate": self.replicate,
            "seed": self.seed,
            "model": dict(self.model),
            "axes": dict(self.axes),
            "run": self.run.to_dict(),
            "droplet": self.droplet.to_dict(),
            "observables": dict(self.observables),
            "output": dict(self.output),
            "sweep": self.sweep,
            "sweep_seed": self.sweep_seed,
        }


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep (see the module notes for the file format)."""

    name: str
    seed: int
    seeds: int
    run: PointRun
    model: dict[str, Any]
    axes: dict[str, tuple[Any, ...]]
    points: tuple[dict[str, Any], ...] | None
    droplets: tuple[DropletSource, ...]
    observables: dict[str, Any]
    output: dict[str, Any]
    execution: dict[str, Any]
    resolution: str = "coarse"
    common_seeds: bool = False
    replicate_seeds: tuple[int, ...] | None = None
    source: str = ""
    raw: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def axis_names(self) -> tuple[str, ...]:
        """Model keys that vary (``adhesion``, …), in axis order."""
        if self.points is not None:
            names: dict[str, None] = {}
            for p in self.points:
                names.update(dict.fromkeys(p))
            return tuple(names)
        return tuple(self.axes)

    def point_values(self) -> list[dict[str, Any]]:
        """Axis values of every point, in sweep order."""
        if self.points is not None:
            return [dict(p) for p in self.points]
        names = list(self.axes)
        return [
            dict(zip(names, combo, strict=True)) for combo in itertools.product(*self.axes.values())
        ]

    def tasks(self) -> list[Task]:
        """Every run of the sweep: points × replicates, with their seeds and keys."""
        out = []
        run = self.run.to_dict()
        for index, values in enumerate(self.point_values()):
            model = ModelParameters.from_dict({**self.model, **values}).to_dict()
            for k in range(self.seeds):
                if self.replicate_seeds is not None:
                    seed = int(self.replicate_seeds[k])
                elif self.common_seeds:
                    seed = derive_seed("replicate", self.seed, k)
                else:
                    seed = derive_seed("run", self.seed, model, k)
                droplet = self.droplets[k % len(self.droplets)]
                key = derive_seed(run, droplet.identity(), self.observables, model, seed, k)
                out.append(
                    Task(
                        key=f"{key:016x}",
                        point=index,
                        replicate=k,
                        seed=seed,
                        model=model,
                        axes=dict(values),
                        run=self.run,
                        droplet=droplet,
                        observables=dict(self.observables),
                        output=dict(self.output),
                        sweep=self.name,
                        sweep_seed=self.seed,
                    )
                )
        return out

    def fingerprint(self) -> dict[str, Any]:
        """What must match for ``resume`` (axes and seeds may grow)."""
        return {
            "run": self.run.to_dict(),
            "model": dict(self.model),
            "droplets": [d.identity() for d in self.droplets],
            "observables": dict(self.observables),
            "seed": self.seed,
            "common_seeds": self.common_seeds,
            "replicate_seeds": _seed_list(self.replicate_seeds),
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable record of the resolved sweep (written to the out dir)."""
        return {
            "name": self.name,
            "seed": self.seed,
            "seeds": self.seeds,
            "resolution": self.resolution,
            "common_seeds": self.common_seeds,
            "replicate_seeds": _seed_list(self.replicate_seeds),
            "run": self.run.to_dict(),
            "model": dict(self.model),
            "axes": {k: list(v) for k, v in self.axes.items()},
            "points": None if self.points is None else [dict(p) for p in self.points],
            "droplets": [d.to_dict() for d in self.droplets],
            "observables": dict(self.observables),
            "output": dict(self.output),
            "execution": dict(self.execution),
            "source": self.source,
        }

    def with_points(self, points: list[dict[str, Any]], **changes: Any) -> SweepSpec:
        """A copy that runs explicit points (used by calibration and sensitivity)."""
        from dataclasses import replace

        clean = tuple({_axis_key(k, "points"): v for k, v in p.items()} for p in points)
        return replace(self, points=clean, axes={}, **changes)


def _seed_list(seeds: tuple[int, ...] | None) -> list[int] | None:
    return None if seeds is None else list(seeds)


# --------------------------------------------------------------------------- parsing


def deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``base`` updated by ``over`` table by table (ranges replace, not merge); a copy."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict) and not _is_range(v):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _is_range(v: Any) -> bool:
    return isinstance(v, dict) and "start" in v


def _number(value: Any, name: str, *, positive: bool = False, integer: bool = False) -> float:
    v = _checks.number(name, value, minimum=0.0, strict=positive)
    if integer and v != int(v):
        raise UserError(f"{name}: expected an integer, got {value!r}")
    return v


def _axis_key(key: str, where: str) -> str:
    name = key[len("model.") :] if key.startswith("model.") else key
    if name not in MODEL_KEYS:
        raise UserError(
            f"{where}.{key}: not a model key "
            f"(sweepable: {', '.join('model.' + k for k in MODEL_KEYS)})"
        )
    return name


def _flatten_axes(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"model": {"adhesion": [...]}}`` and ``{"model.adhesion": [...]}`` alike."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        full = f"{prefix}{key}"
        if isinstance(value, dict) and not _is_range(value):
            out.update(_flatten_axes(value, full + "."))
        else:
            out[full] = value
    return out


def axis_values(value: Any, name: str) -> tuple[Any, ...]:
    """Values of one axis: a list, or a range table ``{start, stop, num | step, log}``."""
    if isinstance(value, list):
        if not value:
            raise UserError(f"{name}: empty list of values")
        return tuple(_clean(v) if isinstance(v, float) else v for v in value)
    if not isinstance(value, dict):
        raise UserError(f"{name}: expected a list or a {{start, stop, num}} table, got {value!r}")
    check_keys(value, sorted(_RANGE_KEYS), prefix=f"{name}.")
    if "stop" not in value:
        raise UserError(f"{name}.stop: required for a range")
    start = _checks.number(f"{name}.start", value["start"])
    stop = _checks.number(f"{name}.stop", value["stop"])
    log = bool(value.get("log", False))
    if ("num" in value) == ("step" in value):
        raise UserError(f"{name}: give exactly one of num and step")
    if "num" in value:
        num = int(_number(value["num"], f"{name}.num", positive=True, integer=True))
    else:
        step = _checks.number(f"{name}.step", value["step"])
        if step == 0 or (stop - start) * step < 0:
            raise UserError(f"{name}.step: {step} does not go from {start} to {stop}")
        if log:
            raise UserError(f"{name}: log spacing takes num, not step")
        num = int(math.floor((stop - start) / step + 1e-9)) + 1
        stop = start + (num - 1) * step
    if log:
        if start <= 0 or stop <= 0:
            raise UserError(f"{name}: log spacing needs start and stop > 0")
        vals = np.geomspace(start, stop, num)
    else:
        vals = np.linspace(start, stop, num)
    return tuple(_clean(v) for v in vals)


def _run_config(run: dict[str, Any]) -> PointRun:
    check_keys(run, sorted(_RUN_KEYS), prefix="run.")
    dt = _number(run.get("dt", 0.01), "run.dt", positive=True)
    if "steps" in run and "duration" in run:
        raise UserError("run: give either steps or duration, not both")
    if "steps" in run:
        steps = int(_number(run["steps"], "run.steps", positive=True, integer=True))
    else:
        steps = round(_number(run.get("duration", 520.0), "run.duration", positive=True) / dt)
    transient = round(_number(run.get("transient", 20.0), "run.transient") / dt)
    every = round(
        _number(run.get("output_interval", 1.0), "run.output_interval", positive=True) / dt
    )
    if every < 1:
        raise UserError(f"run.output_interval: shorter than dt = {dt}")
    if steps - transient < 4 * every:
        raise UserError(
            f"run.duration: {steps * dt:g} tau leaves fewer than 4 frames after the "
            f"{transient * dt:g} tau transient (output_interval {every * dt:g} tau)"
        )
    cells = run.get("cells")
    if cells is not None:
        cells = int(_number(cells, "run.cells", positive=True, integer=True))
        if cells < 2:
            raise UserError(f"run.cells: need at least 2, got {cells}")
    return PointRun(dt, steps, transient, every, cells)


def _rounding(table: Any, model: dict[str, Any]) -> dict[str, Any]:
    """Rounding-stage parameters: the reading's (:func:`rounding_parameters`), overridden."""
    from activetissue.assays.droplet.setup import rounding_parameters

    if not isinstance(table, dict):
        raise UserError("droplet.rounding: expected a table of model keys")
    base = rounding_parameters(model.get("active_scope"), model.get("ring_point")).to_dict()
    check_keys(table, list(base), prefix="droplet.rounding.")
    merged = {**base, **table}
    ModelParameters.from_dict(merged).validate(0.01)
    return merged


def _droplets(
    table: dict[str, Any], run: PointRun, base_dir: Path, model: dict[str, Any] | None = None
) -> tuple[DropletSource, ...]:
    check_keys(table, sorted(_DROPLET_KEYS), prefix="droplet.")
    rounding = _number(
        table.get("max_rounding_time", 300.0), "droplet.max_rounding_time", positive=True
    )
    round_with = _rounding(table.get("rounding", {}), model or {})
    paths = table.get("paths", [table["path"]] if "path" in table else None)
    if paths is not None:
        if "seed" in table or "seeds" in table:
            raise UserError("droplet: give either path(s) or seed(s), not both")
        if not isinstance(paths, list) or not paths:
            raise UserError("droplet.paths: expected a non-empty list of GSD files")
        out = []
        for p in paths:
            if not isinstance(p, str):
                raise UserError(f"droplet.path: expected a file name, got {p!r}")
            full = (base_dir / p).resolve()
            if not full.is_file():
                raise UserError(f"droplet.path: {p}: no such file")
            digest = hashlib.sha256(full.read_bytes()).hexdigest()[:16]
            out.append(
                DropletSource(
                    cells=run.cells, path=str(full), max_rounding_time=rounding, digest=digest
                )
            )
        return tuple(out)
    if run.cells is None:
        raise UserError("run.cells: required to prepare droplets (or give droplet.path)")
    seeds = table.get("seeds", [table.get("seed", 0)])
    if not isinstance(seeds, list) or not seeds:
        raise UserError("droplet.seeds: expected a non-empty list of integers")
    return tuple(
        DropletSource(
            cells=run.cells,
            seed=int(_number(s, "droplet.seed", integer=True)),
            max_rounding_time=rounding,
            rounding=round_with,
        )
        for s in seeds
    )


def _observables(table: dict[str, Any]) -> dict[str, Any]:
    check_keys(table, sorted(_OBS_KEYS), prefix="observables.")
    measure = table.get("measure", list(OBSERVABLES))
    if isinstance(measure, str):
        measure = [measure]
    for m in measure:
        if m not in OBSERVABLES:
            raise UserError(f"observables.measure: {m!r} is not one of {', '.join(OBSERVABLES)}")
    method = table.get("phi_method", "hull")
    if method not in ("hull", "radial"):
        raise UserError(f"observables.phi_method: {method!r} is not one of hull, radial")
    estimator = table.get("estimator", "diffusive")
    if estimator not in ESTIMATORS:
        raise UserError(
            f"observables.estimator: {estimator!r} is not one of {', '.join(ESTIMATORS)}"
        )
    rule = table.get("diffusive_window", {})
    if not isinstance(rule, dict):
        raise UserError("observables.diffusive_window: expected a table")
    known = set(DiffusiveWindow().to_dict())
    check_keys(rule, sorted(known), prefix="observables.diffusive_window.")
    try:
        window = DiffusiveWindow(**rule).to_dict()
    except UserError as exc:
        raise UserError(f"observables.diffusive_window.{exc}") from None
    return {
        "measure": [m for m in OBSERVABLES if m in measure],
        "t_c_min_lag": _number(table.get("t_c_min_lag", 0.0), "observables.t_c_min_lag"),
        "remove_rotation": bool(table.get("remove_rotation", False)),
        "phi_method": method,
        "phi_frames": int(
            _number(
                table.get("phi_frames", 20), "observables.phi_frames", positive=True, integer=True
            )
        ),
        "estimator": estimator,
        "diffusive_window": window,
    }


def spec_from_dict(
    data: dict[str, Any],
    *,
    base_dir: str | Path = ".",
    source: str = "",
    resolution: str | None = None,
) -> SweepSpec:
    """Parse a sweep given as a mapping (the TOML file's content).

    Parameters
    ----------
    data : dict
        The file's tables (see the module notes).
    base_dir : path-like
        Directory that relative droplet paths are taken from.
    source : str
        Name of the file, for messages.
    resolution : str, optional
        ``"coarse"`` or ``"full"``: overrides the file's ``resolution``; None keeps the
        file's (``"coarse"`` if it has none).
    """
    where = source or "sweep"
    check_keys(data, sorted(_TOP_KEYS), prefix=f"{where}: ")
    res = resolution or data.get("resolution", "coarse")
    if res not in ("coarse", "full"):
        raise UserError(f"{where}: resolution {res!r} is not one of coarse, full")
    full = data.get("full", {})
    if not isinstance(full, dict):
        raise UserError(f"{where}: [full] must be a table")
    if res == "full":
        data = deep_merge({k: v for k, v in data.items() if k != "full"}, full)
    for table in ("run", "model", "axes", "droplet", "observables", "output", "execution"):
        if not isinstance(data.get(table, {}), dict):
            raise UserError(f"{where}: [{table}] must be a table")
    run = _run_config(data.get("run", {}))
    model = dict(data.get("model", {}))
    if "preset" in model:  # a preset file beside the sweep file, as its droplets are
        from activetissue.presets import relative_to

        model["preset"] = relative_to(model["preset"], base_dir)
    ModelParameters.from_dict(model).validate(run.dt)  # base values: one-line UserError
    seeds = int(_number(data.get("seeds", 1), "seeds", positive=True, integer=True))
    seed = int(_number(data.get("seed", 0), "seed", integer=True))
    axes: dict[str, tuple[Any, ...]] = {}
    for key, value in _flatten_axes(data.get("axes", {})).items():
        name = _axis_key(key, "axes")
        if name in axes:
            raise UserError(f"axes.{key}: given twice")
        axes[name] = axis_values(value, f"axes.{key}")
    points = None
    if "points" in data:
        if axes:
            raise UserError(f"{where}: give either [axes] or [[points]], not both")
        raw_points = data["points"]
        if not isinstance(raw_points, list) or not raw_points:
            raise UserError("points: expected a non-empty array of tables")
        points = tuple(
            {_axis_key(k, "points"): v for k, v in _flatten_axes(p).items()} for p in raw_points
        )
    output = dict(data.get("output", {}))
    check_keys(output, sorted(_OUTPUT_KEYS), prefix="output.")
    output = {
        "trajectories": bool(output.get("trajectories", False)),
        "curve_points": int(
            _number(
                output.get("curve_points", 64), "output.curve_points", positive=True, integer=True
            )
        ),
    }
    execution = dict(data.get("execution", {}))
    check_keys(execution, sorted(_EXEC_KEYS), prefix="execution.")
    spec = SweepSpec(
        name=str(data.get("name", Path(source).stem if source else "sweep")),
        seed=seed,
        seeds=seeds,
        run=run,
        model=model,
        axes=axes,
        points=points,
        droplets=_droplets(data.get("droplet", {}), run, Path(base_dir), model),
        observables=_observables(data.get("observables", {})),
        output=output,
        execution=execution,
        resolution=res,
        common_seeds=bool(data.get("common_seeds", False)),
        replicate_seeds=_replicate_seeds(data.get("replicate_seeds"), seeds),
        source=source,
        raw=data,
    )
    # Validate every point now, so a bad value fails before any cluster starts.
    for values in spec.point_values():
        ModelParameters.from_dict({**model, **values}).validate(run.dt)
    return spec


def _replicate_seeds(value: Any, seeds: int) -> tuple[int, ...] | None:
    """The ``replicate_seeds`` list: one integer seed per replicate, or None."""
    if value is None:
        return None
    if not isinstance(value, list) or len(value) != seeds:
        raise UserError(f"replicate_seeds: expected a list of {seeds} seeds (one per replicate)")
    return tuple(int(_number(v, "replicate_seeds", integer=True)) for v in value)


def load_spec(path: str | Path, *, resolution: str | None = None) -> SweepSpec:
    """Read a sweep TOML file (see the module notes); mistakes raise a one-line UserError."""
    p = Path(path)
    if not p.is_file():
        raise UserError(f"{p}: no such sweep file")
    try:
        data = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{p}: not valid TOML ({exc})") from None
    return spec_from_dict(data, base_dir=p.parent, source=p.name, resolution=resolution)
