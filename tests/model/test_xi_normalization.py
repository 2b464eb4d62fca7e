"""The normalisations of ξ are one model with σ rescaled (docs/reproduction.md).

σ ξ = σ c χ₃ with c = 1/sd χ₃ (``unit_variance``), 1 (``chi``) or 1/mean χ₃ (``unit_mean``):
the same draws of χ₃ under every reading, scaled. So a run under one normalisation at σ is
the run under another at σ c/c': the readings differ only in what the paper's σ 0.88 means.
"""

from __future__ import annotations

import numpy as np
import pytest

from activetissue.model.parameters import CHI3_MEAN, CHI3_SD, ModelParameters, xi_scale
from activetissue.simulation import Simulation
from tests.sweep.conftest import lattice_cluster


def test_scales_are_the_chi3_moments():
    assert xi_scale("chi") == 1.0
    assert xi_scale("unit_variance") == pytest.approx(1 / CHI3_SD)
    assert xi_scale("unit_mean") == pytest.approx(1 / CHI3_MEAN)
    assert CHI3_MEAN == pytest.approx(1.5957691216, rel=1e-10)
    assert CHI3_SD == pytest.approx(np.sqrt(3 - 8 / np.pi), rel=1e-12)


@pytest.mark.parametrize("scope", ["per_cell", "per_pair"])
@pytest.mark.parametrize("other", ["unit_variance", "unit_mean"])
def test_a_run_under_one_normalisation_is_a_run_under_another(scope, other):
    """Equal σ·c give the same amplitudes and, over a short run, the same positions (up to
    the rounding of σ·c, far below the drift of a chaotic trajectory in 200 steps)."""
    sigma_chi = 0.88 if scope == "per_cell" else 0.15
    runs = {}
    for xi, sigma in (("chi", sigma_chi), (other, sigma_chi / xi_scale(other))):
        params = ModelParameters(
            adhesion=0.04,
            active_force=sigma,
            persistence_time=0.05,
            active_scope=scope,
            xi_normalization=xi,
        )
        sim = Simulation(lattice_cluster(3), params, dt=0.01, seed=11)
        sim.advance(200)
        runs[xi] = (sim.positions.copy(), sim.active_draws()["amplitude"])
    (pa, aa), (pb, ab) = runs["chi"], runs[other]
    np.testing.assert_allclose(ab, aa, rtol=1e-12, atol=0)
    assert np.abs(aa).max() > 0
    np.testing.assert_allclose(pb, pa, rtol=0, atol=1e-9)
