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


def best_fit(tissue: str = "ectoderm") -> dict[str, float]:
    """The paper's Table 1 for a tissue: Γ, σ, p_t and its time and length units."""
    b = _values()["simulation"]["best_fit"]
    out = dict(b["ectoderm"])
    out.update(b[tissue])
    return {k: float(v) for k, v in out.items() if k != "D"}


def sensitivity_table() -> dict[str, dict[str, float]]:
    """The paper's SI table (∂O/∂x)(x/O) at the ectoderm best fit, O in (D, phi)."""
    sens = _values()["simulation"]["sensitivity"]
    return {
        "D": {k: float(v) for k, v in sens["D"].items()},
        "phi": {k: float(v) for k, v in sens["packing_fraction"].items()},
    }


def experiment_targets(tissue: str = "ectoderm") -> dict[str, float]:
    """A tissue's tracking data as calibration targets: D, D_error (µm²/min), t_c (min),
    radius, radius_error (µm) and phi."""
    e = _values()["experiment"]
    radius = e["ectoderm"]["cell_radius_um"]
    t = e[tissue]
    return {
        "D": value(t["D_um2_per_min"]),
        "D_error": float(t["D_um2_per_min"]["error"]),
        "t_c": value(t["crossover_time_min"]),
        "radius": value(radius),
        "radius_error": float(radius["error"]),
        "phi": float(e["ectoderm"]["packing_fraction"]),
    }


def _pair(entry: dict[str, Any]) -> list[float]:
    return [value(entry), float(entry["error"])]


def compression_values() -> dict[str, Any]:
    """The paper's simulated tensiometer: τ_r as [value, error] in τ and in minutes, F_eq
    (K·R), R1, R2, R3 (R) and γ (dyn/cm)."""
    c = _values()["simulation"]["compression"]
    return {
        "relaxation_time_tau": _pair(c["relaxation_time"]),
        "relaxation_time_min": _pair(c["relaxation_time_min"]),
        **{k: value(c[k]) for k in ("F_eq", "R1", "R2", "R3", "surface_tension_dyn_per_cm")},
    }


def fusion_values() -> dict[str, Any]:
    """The paper's simulated fusion: cells per droplet, τ_f in τ and in minutes, τ_f rescaled
    to the experiment (min), and the experiment's fusion time as [value, error] (min)."""
    f = _values()["simulation"]["fusion"]
    return {
        "cells_per_droplet": int(f["cells_per_droplet"]),
        "decay_time_tau": value(f["decay_time"]),
        "decay_time_min": value(f["decay_time_min"]),
        "rescaled_decay_time_min": value(f["rescaled_decay_time_min"]),
        "experiment_decay_time_min": _pair(_values()["experiment"]["ectoderm"]["fusion_time_min"]),
    }
