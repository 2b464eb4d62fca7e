"""The routes of docs/architecture.md: an option from ``--set`` to its use, and a preset's σ
to the kernels, each through the modules the page names, in at most five."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import numpy as np
import pytest

PAGE = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"


def route(name: str) -> list[str]:
    """The modules of the page's table under ``<!-- route: name -->``, in order."""
    text = PAGE.read_text(encoding="utf-8")
    table = text.split(f"<!-- route: {name} -->", 1)[1].strip().split("\n\n", 1)[0]
    return re.findall(r"^\| `([\w.]+)` \|", table, flags=re.M)


@pytest.mark.parametrize("name", ["hold_time", "active_force"])
def test_a_route_is_short_and_its_modules_exist(name):
    modules = route(name)
    assert 2 <= len(modules) <= 5, modules
    for module in modules:
        importlib.import_module(module)


def test_hold_time_travels_from_set_to_the_plateau(monkeypatch, tmp_path):
    from activetissue.assays.compression.options import CompressionOptions
    from activetissue.cli import main

    calls = []
    monkeypatch.setattr(
        "activetissue.assays.compression.run_compression",
        lambda *args, **kwargs: calls.append(args) or {},
    )
    out = tmp_path / "c"
    argv = ["compress", "--droplet", "d.gsd", "--out", str(out), "--quiet"]
    assert main([*argv, "--set", "hold_time=3000"]) == 0
    (_droplet, _out, options) = calls[-1]
    # one object, of the assay's class, checked once: handed on as it is
    assert type(options) is CompressionOptions and options.hold_time == 3000.0
    assert CompressionOptions.from_keywords({}, options, caller="run") is options
    assert options.plateau_start(12.0) == 12.0 + (1 - options.geometry_window) * 3000.0
    assert "activetissue.assays.compression.options" in route("hold_time")


def test_a_presets_active_force_is_the_kernels_amplitude():
    from activetissue.model.integrator import Engine
    from activetissue.model.parameters import ModelParameters, xi_scale
    from activetissue.model.state import Tissue
    from activetissue.presets import preset_model

    sigma = preset_model("ectoderm")["active_force"]
    params = ModelParameters.from_dict({"preset": "ectoderm"})
    assert params.active_force == sigma
    tissue = Tissue(np.array([[0.0, 0.0, 0.0], [1.9, 0.0, 0.0]]), np.ones(2))
    engine = Engine(tissue, params, dt=0.01, seed=1)
    assert engine.kernel_parameters.amplitude == sigma * xi_scale(params.xi_normalization)
