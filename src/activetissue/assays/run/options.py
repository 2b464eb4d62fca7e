"""A plain run's options: a run configuration, one frozen object from a TOML file (and
``--set``) to the run's record.

Example::

    initial = "droplet.gsd"   # any GSD file; its last frame is the start
    steps = 50000
    dt = 0.01                 # τ
    output_every = 100        # steps between trajectory frames
    checkpoint_every = 10000  # steps between checkpoints
    seed = 1
    [model]
    preset = "ectoderm"       # calibrated Γ, σ, p_t (the default); or "mesendoderm", "paper"
    active_force = 0.75       # σ: any key given overrides the preset

``activetissue run`` reads the file (:func:`read_config`) and changes any key with
``--set key=value`` (``model.active_force=0.5``); the value is read as a TOML value
(numbers, strings, booleans), or as a bare string. A relative path in the file (``initial``,
``model.preset``) is taken from the file's folder, one given with ``--set`` from the working
directory.

Light on purpose (no numpy): ``activetissue run --help`` lists these fields; the model's
parameters are imported when a run is made.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

from activetissue import _checks
from activetissue.assays.registry import Assay, Input
from activetissue.errors import UserError
from activetissue.io.config import read_toml
from activetissue.options import Options, option, parse_override
from activetissue.presets import relative_to

if TYPE_CHECKING:
    from activetissue.model.parameters import ModelParameters


def _initial(name: str, value: Any) -> str:
    """The GSD file a run starts from: required."""
    if not isinstance(value, str):
        raise UserError(f"{name}: expected str, got {value!r}")
    if not value:
        raise UserError(f"{name}: no initial GSD file given")
    return value


def _dt(name: str, value: Any) -> float:
    from activetissue.model.parameters import check_dt

    dt = _checks.number(name, value)
    check_dt(dt)
    return dt


def _model(name: str, value: Any) -> ModelParameters:
    """The model: its parameters, or the ``[model]`` table they are read from."""
    from activetissue.model.parameters import ModelParameters

    if value is None:
        return ModelParameters()
    if isinstance(value, ModelParameters):
        return value
    if not isinstance(value, Mapping):
        raise UserError(f"{name}: expected a table")
    return ModelParameters.from_dict(value)


@dataclass(frozen=True)
class RunOptions(Options):
    """A run of the model from an initial GSD frame (``activetissue run``).

    Each key of a configuration file (and of ``--set KEY=VALUE``) is a field, declared once
    with its default, unit and check; ``model`` is the ``[model]`` table
    (:class:`~activetissue.model.parameters.ModelParameters`, which checks its own keys).
    """

    initial: str = option(
        "",
        help="GSD file whose last frame (cell centres and diameters) is the start; a relative "
        "path is taken from the configuration file's folder.",
        check=_initial,
    )
    steps: int = option(50_000, help="Number of steps of dt.", check=_checks.whole(1))
    dt: float = option(0.01, unit="τ", help="Time step (τ).", check=_dt)
    output_every: int = option(100, help="Steps between trajectory frames.", check=_checks.whole(1))
    checkpoint_every: int = option(
        10_000,
        help="Steps between checkpoints, written also at the start and at the end (0: only "
        "at the end).",
        check=_checks.whole(0),
    )
    seed: int = option(1, help="Seed of the run's random numbers.", check=_checks.whole(0))
    model: ModelParameters = option(  # noqa: RUF009 (ModelParameters is frozen)
        None,
        help="The model's parameters (the [model] table); unset: the default preset's.",
        check=_model,
    )

    def __post_init__(self) -> None:
        # the default model is made when a run is, not when the module is imported
        if self.model is None:
            from activetissue.model.parameters import ModelParameters

            object.__setattr__(self, "model", ModelParameters())

    def check_together(self) -> None:
        """The model's parameters at this time step (:meth:`ModelParameters.validate`)."""
        self.model.validate(self.dt)

    def to_dict(self) -> dict[str, Any]:
        """Every key and its value, the model's as a table."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "model"}
        out["model"] = self.model.to_dict()
        return out


def read_config(path: str | Path) -> dict[str, Any]:
    """The keys of a run configuration file, as ``activetissue run`` starts from them.

    A relative path in it (``initial``, and ``preset`` in its ``[model]`` table) is taken
    from the file's folder.

    Raises
    ------
    UserError
        No such file, or not TOML (one line naming it).
    """
    data = read_toml(path)
    folder = Path(path).parent
    model = data.get("model")
    if isinstance(model, dict) and "preset" in model:
        # A preset file named in the configuration is beside it, as `initial` is.
        data["model"] = {**model, "preset": relative_to(model["preset"], folder)}
    initial = data.get("initial")
    if isinstance(initial, str) and initial and not Path(initial).is_absolute():
        data["initial"] = str(folder / initial)
    return data


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``--set`` overrides to a nested mapping (returns a new mapping)."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    for text in overrides:
        key, value = parse_override(text)
        parts = key.split(".")
        node = out
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise UserError(f"--set {key}: {part} is not a table")
            node = child
        node[parts[-1]] = value
    return out


def config_from_dict(data: dict[str, Any], base_dir: Path | None = None) -> RunOptions:
    """Build :class:`RunOptions` from a mapping (a configuration file's), checking its keys
    and values; a relative ``initial`` is taken from ``base_dir``."""
    if base_dir is not None:
        initial = data.get("initial")
        if isinstance(initial, str) and initial and not Path(initial).is_absolute():
            data = {**data, "initial": str(base_dir / initial)}
    return RunOptions.from_overrides(data)


def load_run_config(
    path: str | Path, overrides: list[str] | None = None, seed: int | None = None
) -> RunOptions:
    """Read a run configuration (:func:`read_config`), apply ``--set`` overrides and
    ``seed``, validate."""
    data = apply_overrides(read_config(path), overrides or [])
    if seed is not None:
        data["seed"] = seed
    return config_from_dict(data)


ASSAY = Assay(
    name="run",
    command="run",
    options="activetissue.assays.run.options:RunOptions",
    run="activetissue.assays.run:run_plain",
    help="run the model from a TOML configuration",
    description="Run the model (explicit Euler, dt in τ) from the last frame of the "
    "configuration's initial GSD file; writes DIR/trajectory.gsd, DIR/checkpoint.npz and "
    "DIR/run.json.",
    files=("run.json", "trajectory.gsd", "checkpoint.npz"),
    summary=(),
    stage="readings",
    inputs=(
        Input(
            "config",
            "run configuration (TOML)",
            slots=0,
            settings="activetissue.assays.run.options:read_config",
        ),
    ),
    resume=True,
    # the run's identity (its seed, its time step) is the configuration's: no keys beside it
    keys="activetissue.options:Options",
    report="activetissue.assays.run.write:run_line",
)
