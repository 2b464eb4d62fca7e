"""Phase diagrams: seed aggregation, constraint regions, figures."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from activetissue.errors import UserError
from activetissue.sweep.phase import aggregate, constraint_masks, phase_diagram
from activetissue.sweep.store import read_store

from .conftest import synthetic_rows, write_synthetic_store

SIGMA = [0.6, 0.7, 1.0, 1.2]
GAMMA = [0.0, 0.04, 0.08]


def _observe(model, k):
    s, g = model["active_force"], model["adhesion"]
    if s >= 1.2 and g == 0.08:
        return None  # unstable corner
    noise = 1.0 + (0.1 if k == 0 else -0.1)
    d = 1e-4 * (s / 0.8) ** 6 * noise
    return {"D": d, "phi": 1.3 - 0.3 * s + g, "tau_star": d * 300, "alpha": 1.0, "t_c": 300.0}


@pytest.fixture
def store(tmp_path):
    points = [{"active_force": s, "adhesion": g} for s, g in itertools.product(SIGMA, GAMMA)]
    rows = synthetic_rows(points, _observe, base={"persistence_time": 0.1})
    return write_synthetic_store(tmp_path / "syn", rows)


def test_aggregate_means_over_seeds(store):
    grid = aggregate(read_store(store), ["sigma", "model.adhesion"])
    assert grid.axes == ["active_force", "adhesion"]
    assert np.allclose(grid.values[0], SIGMA) and np.allclose(grid.values[1], GAMMA)
    # Seeds ±10 %: the mean is the noise-free value, the SEM 10 % of it.
    expect = 1e-4 * (np.array(SIGMA) / 0.8) ** 6
    assert np.allclose(grid.mean["D"][:, 0], expect)
    assert np.allclose(grid.sem["D"][:, 0], 0.1 * expect)
    assert np.isnan(grid.mean["D"][3, 2]) and grid.unstable[3, 2] == 1.0
    assert grid.count[3, 2] == 0 and grid.count[0, 0] == 2 and grid.runs[3, 2] == 2
    assert grid.fixed["persistence_time"] == 0.1


def test_constraint_masks_known_answer(store):
    grid = aggregate(read_store(store), ["active_force", "adhesion"])
    m = constraint_masks(grid)
    # D > 1e-4 for σ ≥ 1; φ = 1.3 − 0.3σ + Γ within 10 % of 1.
    assert m["D"][:, 0].tolist() == [False, False, True, True]
    phi = 1.3 - 0.3 * np.array(SIGMA)[:, None] + np.array(GAMMA)[None, :]
    ok = np.abs(phi - 1) <= 0.1
    ok[3, 2] = False  # unstable: no φ
    assert (m["phi"] == ok).all()
    tau = 300 * grid.mean["D"]
    assert (m["tau_star"] == ((tau > 0.03) & (tau < 0.08))).all()
    assert m["unstable"][3, 2] and m["unstable"].sum() == 1
    assert (m["all"] == (m["phi"] & m["D"] & m["tau_star"])).all()
    m2 = constraint_masks(grid, {"D_min": 1e-5})
    assert m2["D"][:, 0].all()
    with pytest.raises(UserError, match=r"constraints\.D_max: unknown key"):
        constraint_masks(grid, {"D_max": 1.0})


def test_figures_written(store, tmp_path):
    paths = phase_diagram(store, x="sigma", y="Gamma", color="both", out=tmp_path / "figs")
    assert [p.name for p in paths] == [
        "phase-active_force-adhesion-D.png",
        "phase-active_force-adhesion-phi.png",
    ]
    for p in paths:
        assert p.stat().st_size > 10_000
    table = (tmp_path / "figs" / "phase-active_force-adhesion.csv").read_text().splitlines()
    assert len(table) == 1 + len(SIGMA) * len(GAMMA)
    single = phase_diagram(store, x="sigma", y="Gamma", color="tau_star", out=tmp_path / "t.svg")
    assert single == [tmp_path / "t.svg"] and single[0].stat().st_size > 0


def test_selection_errors(tmp_path):
    points = [
        {"active_force": s, "adhesion": 0.04, "persistence_time": p}
        for s, p in itertools.product([0.8, 1.0], [0.07, 0.1])
    ]
    out = write_synthetic_store(tmp_path / "s3", synthetic_rows(points, _observe, seeds=1))
    df = read_store(out)
    with pytest.raises(UserError, match="also varies persistence_time"):
        aggregate(df, ["active_force", "adhesion"])
    grid = aggregate(df, ["active_force"], fixed={"p_t": 0.1})
    assert grid.mean["D"].shape == (2,)
    with pytest.raises(UserError, match="no row of the store"):
        aggregate(df, ["active_force"], fixed={"p_t": 0.2})
    with pytest.raises(UserError, match="not a model parameter"):
        aggregate(df, ["viscosity"])
    with pytest.raises(UserError, match="color 'rainbow'"):
        phase_diagram(out, x="sigma", y="p_t", color="rainbow")


def test_tiny_real_sweep_figures(tiny_store, tmp_path):
    paths = phase_diagram(tiny_store, x="active_force", y="adhesion", color="D,phi", out=tmp_path)
    assert len(paths) == 2 and all(p.stat().st_size > 10_000 for p in paths)
