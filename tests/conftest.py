"""Shared fixtures: a small prepared droplet (made once per test session); and a guard that
no test, nor any page whose code the suite runs, asks unknowingly for a persistence time
that deterministic renewal rounds to whole steps."""

import logging

import numpy as np
import pytest

from activetissue.model.state import Tissue


@pytest.fixture(scope="session")
def small_droplet() -> Tissue:
    from activetissue.assays.droplet.run import prepare_droplet

    tissue, _ = prepare_droplet(150, seed=3, initial_shape="cube", max_rounding_time=10.0)
    return tissue


@pytest.fixture(scope="session")
def small_droplet_file(tmp_path_factory, small_droplet):
    from activetissue.assays.droplet.record import DropletReport
    from activetissue.assays.droplet.write import save_droplet

    path = tmp_path_factory.mktemp("droplet") / "droplet.gsd"
    save_droplet(path, small_droplet, DropletReport(cells=150, seed=3, box_length=0.0))
    return path


class _Collect(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


@pytest.fixture(autouse=True)
def persistence_time_not_rounded(request):
    """A p_t that is not a whole number of steps runs as the nearest one: a test (or a page
    whose code the suite runs) meaning it says so with ``@pytest.mark.rounds_persistence``."""
    from activetissue.model import parameters

    parameters._rounded_windows.clear()  # each test hears its own warnings
    handler = _Collect()
    logger = logging.getLogger(parameters.__name__)
    logger.addHandler(handler)
    yield
    logger.removeHandler(handler)
    if handler.messages and request.node.get_closest_marker("rounds_persistence") is None:
        pytest.fail("rounded persistence time: " + "; ".join(handler.messages), pytrace=False)


def random_cluster(seed: int, n: int, spread: float) -> Tissue:
    rng = np.random.default_rng(seed)
    return Tissue(rng.uniform(0, spread, size=(n, 3)), rng.triangular(0.95, 1.0, 1.05, size=n))
