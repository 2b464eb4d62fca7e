"""Named parameter sets shipped as package data (``data/presets.toml``).

A preset names model parameters (Γ, σ, p_t and the reading they were calibrated under)
with their uncertainties, and the physical units that go with them: the time unit τ in
seconds, the length unit R in µm and the force unit K·R in dyn. ``ectoderm`` is the
default of :class:`~activetissue.model.parameters.ModelParameters`, of run configs and of
the command line; ``[model] preset = "mesendoderm"`` in a config selects another, and any
key given beside it overrides the preset's value.
"""

from __future__ import annotations

import functools
import tomllib
from dataclasses import dataclass
from importlib import resources
from typing import Any

from activetissue.errors import UserError

DEFAULT_PRESET = "ectoderm"


@dataclass(frozen=True)
class Preset:
    """One named parameter set.

    Attributes
    ----------
    name : str
        The preset's name (``"ectoderm"``).
    description : str
        One line on what it is.
    source : str
        Where its values come from.
    model : dict
        Model keys and values (natural units).
    error : dict
        Standard errors of the model values that were calibrated.
    units : dict
        ``time_unit_s``, ``length_unit_um``, ``force_unit_dyn``, each ``{value, error}``.
    """

    name: str
    description: str
    source: str
    model: dict[str, Any]
    error: dict[str, float]
    units: dict[str, dict[str, float]]

    @property
    def time_unit_s(self) -> float:
        return float(self.units["time_unit_s"]["value"])

    @property
    def length_unit_um(self) -> float:
        return float(self.units["length_unit_um"]["value"])

    @property
    def force_unit_dyn(self) -> float:
        return float(self.units["force_unit_dyn"]["value"])

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "description": self.description,
            "source": self.source,
            "model": dict(self.model),
            "error": dict(self.error),
            "units": {k: dict(v) for k, v in self.units.items()},
        }


@functools.cache
def _table() -> dict[str, Any]:
    text = resources.files("activetissue").joinpath("data/presets.toml").read_text("utf-8")
    return tomllib.loads(text)


def preset_names() -> tuple[str, ...]:
    """Names of the shipped presets."""
    return tuple(_table())


def load_preset(name: str) -> Preset:
    """The preset ``name``; a one-line :class:`UserError` names the known ones otherwise."""
    table = _table()
    if not isinstance(name, str) or name not in table:
        raise UserError(f"model.preset: {name!r} is not one of {', '.join(table)}")
    t = table[name]
    return Preset(
        name=name,
        description=str(t.get("description", "")),
        source=str(t.get("source", "")),
        model=dict(t.get("model", {})),
        error={k: float(v) for k, v in t.get("error", {}).items()},
        units={k: dict(v) for k, v in t.get("units", {}).items()},
    )
