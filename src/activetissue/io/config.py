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
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from activetissue.errors import UserError
from activetissue.model.parameters import ModelParameters, check_dt
from activetissue.options import parse_override
from activetissue.presets import relative_to


@dataclass(frozen=True)
class RunConfig:
    """A run of the model from an initial GSD frame.

    Attributes
    ----------
    initial : str
        GSD file whose last frame (cell centres and diameters) is the start. Relative
        paths are relative to the configuration file.
    steps : int
        Number of steps of dt.
    dt : float
        Time step (τ).
    output_every : int
        Steps between trajectory frames.
    checkpoint_every : int
        Steps between checkpoints, written also at the start and at the end (0: only at
        the end).
    seed : int
        Seed of the run's random numbers.
    model : ModelParameters
    """

    initial: str = ""
    steps: int = 50_000
    dt: float = 0.01
    output_every: int = 100
    checkpoint_every: int = 10_000
    seed: int = 1
    model: ModelParameters = field(default_factory=ModelParameters)

    def validate(self) -> None:
        if not self.initial:
            raise UserError("initial: no initial GSD file given")
        for name in ("steps", "output_every", "checkpoint_every", "seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise UserError(f"{name}: expected an integer, got {value!r}")
            if value < 0 or (name in ("steps", "output_every") and value == 0):
                raise UserError(f"{name}: {value} out of range")
        check_dt(self.dt)
        self.model.validate(self.dt)

    def to_dict(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "model"}
        out["model"] = self.model.to_dict()
        return out


_TOP_TYPES = {
    "initial": str,
    "steps": int,
    "dt": float,
    "output_every": int,
    "checkpoint_every": int,
    "seed": int,
}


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


def config_from_dict(data: dict[str, Any], base_dir: Path | None = None) -> RunConfig:
    """Build a :class:`RunConfig` from a mapping, checking keys and types."""
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if key == "model":
            if not isinstance(value, dict):
                raise UserError("model: expected a table")
            kwargs["model"] = ModelParameters.from_dict(value)
            continue
        if key not in _TOP_TYPES:
            known = ", ".join([*_TOP_TYPES, "model"])
            raise UserError(f"{key}: unknown key (known: {known})")
        want = _TOP_TYPES[key]
        if want is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if isinstance(value, bool) or not isinstance(value, want):
            raise UserError(f"{key}: expected {want.__name__}, got {value!r}")
        kwargs[key] = value
    config = RunConfig(**kwargs)
    if base_dir is not None and config.initial and not Path(config.initial).is_absolute():
        config = replace(config, initial=str(base_dir / config.initial))
    return config


def load_run_config(
    path: str | Path, overrides: list[str] | None = None, seed: int | None = None
) -> RunConfig:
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
    config = config_from_dict(data, Path(path).parent)
    config.validate()
    return config
