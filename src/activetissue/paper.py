"""The paper's numbers (Schötz et al. 2013), shipped as ``data/paper-values.toml``.

Simulation values are in natural units (length R, time τ, force K·R); experimental ones
carry their unit in the key (``D_um2_per_min``, ``crossover_time_min``, …).
"""

from __future__ import annotations

import copy
import functools
import tomllib
from importlib import resources
from typing import Any


@functools.cache
def _values() -> dict[str, Any]:
    text = resources.files("activetissue").joinpath("data/paper-values.toml").read_text("utf-8")
    return tomllib.loads(text)


def paper_values() -> dict[str, Any]:
    """All of the paper's values, as nested dicts (a copy: callers may change it)."""
    return copy.deepcopy(_values())


def experiment(tissue: str = "ectoderm") -> dict[str, Any]:
    """The experimental values of one tissue (``ectoderm`` or ``mesendoderm``)."""
    return copy.deepcopy(_values()["experiment"][tissue])


def value(entry: Any) -> float:
    """The number of an entry that is either a bare number or ``{value, error}``."""
    return float(entry["value"] if isinstance(entry, dict) else entry)
