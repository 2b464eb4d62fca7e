"""Sweep files → points, seeds and keys."""

from __future__ import annotations

from pathlib import Path

import pytest

from activetissue.errors import UserError
from activetissue.model.parameters import ModelParameters
from activetissue.sweep.spec import axis_values, derive_seed, load_spec, spec_from_dict

from .conftest import write_sweep

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "sweeps"


def _spec(droplet, **kw):
    return {
        "seed": 3,
        "seeds": 2,
        "run": {"dt": 0.01, "duration": 5.0, "transient": 1.0, "output_interval": 0.1},
        "droplet": {"path": str(droplet)},
        **kw,
    }


def test_ranges_lists_and_product_order(droplet_file):
    spec = spec_from_dict(
        _spec(
            droplet_file,
            axes={
                "model": {"active_force": {"start": 0.4, "stop": 1.4, "num": 6}},
                "model.adhesion": [0.0, 0.04],
            },
        )
    )
    assert spec.axes["active_force"] == (0.4, 0.6, 0.8, 1.0, 1.2, 1.4)  # no 0.6000000000000001
    assert spec.axes["adhesion"] == (0.0, 0.04)
    points = spec.point_values()
    assert len(points) == 12
    # First axis outermost.
    assert points[0] == {"active_force": 0.4, "adhesion": 0.0}
    assert points[1] == {"active_force": 0.4, "adhesion": 0.04}
    assert points[-1] == {"active_force": 1.4, "adhesion": 0.04}
    tasks = spec.tasks()
    assert len(tasks) == 24
    assert [t.replicate for t in tasks[:4]] == [0, 1, 0, 1]
    # Every task records the full parameter set, base values included.
    assert tasks[0].model["persistence_time"] == ModelParameters().persistence_time
    assert tasks[0].model["active_scope"] == "per_cell"
    assert len({t.key for t in tasks}) == 24


def test_step_and_log_ranges():
    assert axis_values({"start": 0.05, "stop": 0.1, "step": 0.01}, "a") == (
        0.05, 0.06, 0.07, 0.08, 0.09, 0.1,
    )  # fmt: skip
    assert axis_values({"start": 0.01, "stop": 1.0, "num": 3, "log": True}, "a") == (0.01, 0.1, 1.0)
    assert axis_values({"start": 1.0, "stop": 0.0, "num": 3}, "a") == (1.0, 0.5, 0.0)
    with pytest.raises(UserError, match="exactly one of num and step"):
        axis_values({"start": 0, "stop": 1, "num": 3, "step": 0.5}, "axes.model.adhesion")
    with pytest.raises(UserError, match=r"axes\.x\.step"):
        axis_values({"start": 0, "stop": 1, "step": -0.5}, "axes.x")


def test_seeds_per_point_not_per_order(droplet_file):
    a = spec_from_dict(_spec(droplet_file, axes={"model.active_force": [0.5, 0.9]}))
    b = spec_from_dict(_spec(droplet_file, axes={"model.active_force": [0.9, 0.7, 0.5]}))
    seeds_a = {(t.model["active_force"], t.replicate): (t.seed, t.key) for t in a.tasks()}
    seeds_b = {(t.model["active_force"], t.replicate): (t.seed, t.key) for t in b.tasks()}
    # Extending or reordering an axis leaves the other runs' seeds and keys unchanged.
    for k, v in seeds_a.items():
        assert seeds_b[k] == v
    assert len({s for s, _ in seeds_b.values()}) == 6  # all distinct
    c = spec_from_dict({**_spec(droplet_file, axes={"model.active_force": [0.5, 0.9]}), "seed": 4})
    assert {t.seed for t in c.tasks()}.isdisjoint({t.seed for t in a.tasks()})
    assert derive_seed("x", 1) == derive_seed("x", 1) < 2**63


def test_common_seeds(droplet_file):
    spec = spec_from_dict(
        {**_spec(droplet_file, axes={"model.active_force": [0.5, 0.9]}), "common_seeds": True}
    )
    t = spec.tasks()
    assert t[0].seed == t[2].seed and t[1].seed == t[3].seed and t[0].seed != t[1].seed
    assert len({x.key for x in t}) == 4


def test_explicit_points_and_droplet_cycling(tmp_path):
    spec = spec_from_dict(
        {
            "seeds": 3,
            "run": {"duration": 5.0, "transient": 1.0, "output_interval": 0.5, "cells": 60},
            "droplet": {"seeds": [10, 11]},
            "points": [
                {"model.active_force": 0.8},
                {"model": {"active_force": 0.9, "adhesion": 0.1}},
            ],
        }
    )
    assert spec.point_values() == [{"active_force": 0.8}, {"active_force": 0.9, "adhesion": 0.1}]
    t = spec.tasks()
    assert [x.droplet.seed for x in t[:3]] == [10, 11, 10]
    assert t[0].droplet.name.startswith("droplet-n60-s10-r")  # tagged by its rounding
    assert t[0].droplet.rounding["active_scope"] == t[0].model.get("active_scope", "per_cell")
    assert spec.run.steps == 500 and spec.run.transient_steps == 100 and spec.run.output_every == 50


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"axes": {"model.foo": [1.0]}}, "axes.model.foo: not a model key"),
        ({"axes": {"model.persistence_time": [0.1, 0.001]}}, "persistence_time"),
        ({"axes": {"model.active_scope": ["per_pair", "sideways"]}}, "active_scope"),
        ({"bogus": 1}, "bogus: unknown key"),
        ({"run": {"duration": 5.0, "steps": 100}}, "either steps or duration"),
        (
            {"run": {"duration": 1.5, "transient": 1.0, "output_interval": 0.2}},
            "fewer than 4 frames",
        ),
        ({"droplet": {"path": "nowhere.gsd"}}, "droplet.path: nowhere.gsd"),
        ({"droplet": {"seed": 1}}, "run.cells: required"),
        ({"observables": {"measure": ["D", "viscosity"]}}, "viscosity"),
        ({"model": {"adhesion": -1.0}}, "model.adhesion"),
    ],
)
def test_mistakes_name_the_key(droplet_file, change, message):
    data = {**_spec(droplet_file, axes={"model.active_force": [0.5]}), **change}
    with pytest.raises(UserError, match=message):
        spec_from_dict(data)


def test_resolution_switch(tmp_path, droplet_file):
    text = (
        'resolution = "coarse"\n[run]\nduration = 5.0\ntransient = 1.0\noutput_interval = 0.1\n'
        "[axes]\nmodel.active_force = {start = 0.4, stop = 1.2, num = 3}\n"
        f'[droplet]\npath = "{droplet_file}"\n'
        "[full]\nseeds = 4\n[full.run]\nduration = 520.0\n"
        "[full.axes]\nmodel.active_force = {start = 0.4, stop = 1.2, num = 9}\n"
    )
    p = tmp_path / "s.toml"
    p.write_text(text)
    coarse = load_spec(p)
    full = load_spec(p, resolution="full")
    assert len(coarse.point_values()) == 3 and coarse.seeds == 1 and coarse.run.steps == 500
    assert len(full.point_values()) == 9 and full.seeds == 4 and full.run.steps == 52_000
    assert full.run.transient_steps == 100  # unchanged keys kept
    p.write_text(text.replace('resolution = "coarse"', 'resolution = "full"'))
    assert len(load_spec(p).point_values()) == 9


def test_load_errors(tmp_path, droplet_file):
    with pytest.raises(UserError, match="no such sweep file"):
        load_spec(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[run\n")
    with pytest.raises(UserError, match=r"bad\.toml: not valid TOML"):
        load_spec(bad)
    ok = write_sweep(tmp_path, droplet_file)
    assert load_spec(ok).name == "tiny"


@pytest.mark.parametrize(("name", "fixed"), [("fig3a", "persistence_time"), ("fig3b", "adhesion")])
def test_example_sweeps(name, fixed):
    """The examples parse at both resolutions and the coarse one fits its 30-minute budget."""
    path = EXAMPLES / f"{name}.toml"
    coarse, full = load_spec(path), load_spec(path, resolution="full")
    assert set(coarse.axes) == set(full.axes) and fixed not in coarse.axes
    assert coarse.tasks()[0].model[fixed] == {"persistence_time": 0.1, "adhesion": 0.04}[fixed]
    assert len(full.tasks()) > 4 * len(coarse.tasks())
    assert full.run.cells == 1000 and full.run.duration == pytest.approx(520.0)
    # Budget: at the engine's ~0.1 M particle-steps/s per core measured here (2 cores), the
    # coarse sweep must stay under 30 minutes (documented in docs/performance.md).
    work = len(coarse.tasks()) * coarse.run.cells * coarse.run.steps
    assert work / (2 * 0.1e6) < 30 * 60
