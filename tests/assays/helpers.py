"""Shared pieces of the assay tests: a quickly relaxed ball of cells, one numba thread."""

from __future__ import annotations

import numpy as np
import pytest

from activetissue.model.parameters import ModelParameters, sample_radii
from activetissue.model.state import Tissue
from activetissue.simulation import Simulation

PARAMS = ModelParameters.from_dict({"preset": "paper", "xi_normalization": "unit_variance"})
"""The paper's Table 1 with unit-variance ξ (a fluid tissue: the assays' tests were sized on
it); its units: R 8 µm, τ 4 s, K·R 3e-4 dyn."""


@pytest.fixture(autouse=True, scope="module")
def _one_thread():
    # The cores are shared: one numba thread is faster than oversubscribed ones here.
    import numba

    old = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(old)


def ball_droplet(n: int, seed: int, relax: float = 5.0) -> Tissue:
    """Random centres in a ball at packing fraction 1, relaxed under the model for ``relax`` τ."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    pos = u * n ** (1 / 3) * rng.uniform(0, 1, (n, 1)) ** (1 / 3)
    sim = Simulation(Tissue(pos, sample_radii(n, rng)), PARAMS, seed=seed)
    sim.advance(int(round(relax / 0.01)))
    return sim.tissue
