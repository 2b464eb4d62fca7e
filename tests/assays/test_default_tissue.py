"""The default model is a tissue: one cohesive, fluid droplet with no free cells."""

import numpy as np
import pytest

from activetissue.analysis.contacts import contact_network, detached_cells
from activetissue.analysis.msd import mean_squared_displacement
from activetissue.assays.droplet.run import prepare_droplet
from activetissue.model.parameters import ModelParameters
from activetissue.simulation import Simulation


@pytest.fixture(scope="module")
def default_run():
    tissue, report = prepare_droplet(250, seed=7, initial_shape="cube")  # it rounds
    sim = Simulation(tissue, ModelParameters(), dt=0.01, seed=7)
    sim.advance(2000)  # 20 τ transient
    frames = [sim.positions]
    for _ in range(105):
        sim.advance(100)
        frames.append(sim.positions)
    return report, np.array(frames), sim.radii


def test_default_droplet_is_one_cohesive_cluster(default_run):
    report, frames, radii = default_run
    assert report.rounding["active_scope"] == "per_cell"
    net = contact_network(frames[-1], radii)
    assert net.clusters == 1 and net.isolated == 0
    assert 5 <= net.contacts_per_cell <= 16
    assert 0 < net.mean_overlap < 0.5
    assert detached_cells(frames, radii, interval=1.0, min_duration=10.0) == 0


def test_default_droplet_is_fluid(default_run):
    _, frames, _ = default_run
    res = mean_squared_displacement(np.transpose(frames, (1, 0, 2)), 1.0, remove_rotation=True)
    msd = dict(zip(res.lag.round(6), res.msd, strict=True))
    assert msd[100.0] > 2 * msd[5.0]  # still growing: no cage holds a cell for the run


def test_droplet_rounds_towards_a_ball(default_run):
    report, _, _ = default_run
    assert report.asphericity_ball < report.asphericity_final < report.asphericity_initial
    assert report.stationary and report.rounded
