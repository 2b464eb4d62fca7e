"""Run configurations: TOML files with keys in the paper's words.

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

Any key can be overridden with ``--set key=value`` (``model.active_force=0.5``); the
value is read as a TOML value (numbers, strings, booleans), or as a bare string.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.model.parameters import ModelParameters, check_dt
from activetissue.options import Options, option, parse_override
from activetissue.presets import relative_to


def _initial(name: str, value: Any) -> str:
    """The GSD file a run starts from: required."""
    if not isinstance(value, str):
        raise UserError(f"{name}: expected str, got {value!r}")
    if not value:
        raise UserError(f"{name}: no initial GSD file given")
    return value


def _dt(name: str, value: Any) -> float:
    dt = _checks.number(name, value)
    check_dt(dt)
    return dt


def _model(name: str, value: Any) -> ModelParameters:
    """The model: its parameters, or the ``[model]`` table they are read from."""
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
            object.__setattr__(self, "model", ModelParameters())

    def check_together(self) -> None:
        """The model's parameters at this time step (:meth:`ModelParameters.validate`)."""
        self.model.validate(self.dt)

    def to_dict(self) -> dict[str, Any]:
        """Every key and its value, the model's as a table."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "model"}
        out["model"] = self.model.to_dict()
        return out


def __getattr__(name: str) -> Any:
    # RunConfig is RunOptions: the old name still works, with a warning
    if name == "RunConfig":
        import warnings

        warnings.warn(
            "activetissue.io.config.RunConfig is activetissue.io.config.RunOptions: import it "
            "from there (this path goes in the next minor version)",
            DeprecationWarning,
            stacklevel=2,
        )
        return RunOptions
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing or malformed file is a one-line :class:`UserError`."""
    p = Path(path)
    if not p.is_file():
        raise UserError(f"{p}: no such configuration file")
    try:
        with open(p, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{p}: malformed TOML ({exc})") from None
    except UnicodeDecodeError:
        raise UserError(f"{p}: not a text file") from None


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
    """Read a run configuration, apply ``--set`` overrides and ``--seed``, validate."""
    data = read_toml(path)
    model = data.get("model")
    if isinstance(model, dict) and "preset" in model:
        # A preset file named in the configuration is beside it, as `initial` is; one given
        # with --set model.preset= is taken from the working directory.
        data["model"] = {**model, "preset": relative_to(model["preset"], Path(path).parent)}
    data = apply_overrides(data, overrides or [])
    if seed is not None:
        data["seed"] = seed
    return config_from_dict(data, Path(path).parent)
