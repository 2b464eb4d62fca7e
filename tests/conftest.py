"""Shared fixtures: a small prepared droplet (made once per test session)."""

import numpy as np
import pytest

from activetissue.model.state import Tissue


@pytest.fixture(scope="session")
def small_droplet() -> Tissue:
    from activetissue.assays.droplet import prepare_droplet

    tissue, _ = prepare_droplet(150, seed=3, max_rounding_time=10.0)
    return tissue


@pytest.fixture(scope="session")
def small_droplet_file(tmp_path_factory, small_droplet):
    from activetissue.assays.droplet import DropletReport, save_droplet

    path = tmp_path_factory.mktemp("droplet") / "droplet.gsd"
    save_droplet(path, small_droplet, DropletReport(cells=150, seed=3, box_length=0.0))
    return path


def random_cluster(seed: int, n: int, spread: float) -> Tissue:
    rng = np.random.default_rng(seed)
    return Tissue(rng.uniform(0, spread, size=(n, 3)), rng.triangular(0.95, 1.0, 1.05, size=n))
