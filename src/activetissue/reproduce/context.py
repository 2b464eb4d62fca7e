"""What every stage is handed: the output folder, the parameters, the sizes, the progress.

:class:`Context` also prepares (and caches in ``DIR/droplets/``) the rounded droplets the
stages start from; :class:`Tracker` counts the work done in cell-steps and estimates the
time left from the rate so far.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.simulation import Progress


class Tracker:
    """Work done in cell-steps, and the ETA from the rate so far."""

    def __init__(self, total: float, callback: Progress | None) -> None:
        self.total, self.done, self.callback = max(total, 1.0), 0.0, callback
        self.start = time.perf_counter()
        self.stage = ""

    def add(self, work: float, **status: Any) -> None:
        """Count ``work`` cell-steps as done and report."""
        self.done = min(self.done + work, self.total)
        self.report(**status)

    def report(self, **status: Any) -> None:
        """Call the progress callback with the work done, the total and ``status``."""
        if self.callback is None:
            return
        elapsed = time.perf_counter() - self.start
        eta = elapsed / self.done * (self.total - self.done) if self.done > 0 else math.nan
        self.callback(
            self.done,
            self.total,
            {"stage": self.stage, "elapsed_s": elapsed, "eta_s": eta, **status},
        )


class Context:
    """The run's output folder, parameters, preset (and its units), sizes, tracker and seed.

    ``scheduler`` and ``workers`` say where the stages that sweep run their points
    (:func:`activetissue.sweep.execute.open_executor`; None: in this process); they never
    change a result, so no stage's cache depends on them.
    """

    def __init__(
        self,
        out: Path,
        params: ModelParameters,
        preset: str,
        sizes: dict[str, dict[str, Any]],
        tracker: Tracker,
        seed: int,
        *,
        scheduler: str | None = None,
        workers: int | None = None,
    ):
        from activetissue.analysis.tensiometry import SimulationUnits
        from activetissue.presets import load_preset

        self.out, self.params, self.preset, self.sizes = out, params, preset, sizes
        self.tracker, self.seed = tracker, seed
        self.scheduler, self.workers = scheduler, workers
        loaded = load_preset(preset)
        self.preset_record = loaded.to_dict()
        self.units = SimulationUnits(
            loaded.length_unit_um, loaded.time_unit_s, loaded.force_unit_dyn
        )
        self.unit_errors = {k: float(v.get("error", 0.0)) for k, v in loaded.units.items()}

    def droplet(self, cells: int, seed: int, shape: str = "cube") -> Tissue:
        """A rounded droplet (cached in DIR/droplets/): the paper's rounded cube, or a ball
        carved from a packing and settled under the preset (``shape="ball"``)."""
        from activetissue.assays.droplet.run import prepare_droplet
        from activetissue.assays.droplet.write import save_droplet
        from activetissue.io.trajectory import read_frame

        rounding = self.sizes["droplet"]
        path = self.droplet_path(cells, seed, shape)
        if not path.is_file():
            path.parent.mkdir(parents=True, exist_ok=True)
            tissue, report = prepare_droplet(
                cells,
                seed,
                initial_shape=shape,
                rounding=self.params if shape == "ball" else None,
                min_rounding_time=rounding["min_rounding_time"],
                max_rounding_time=rounding["max_rounding_time"],
            )
            save_droplet(path, tissue, report)
        # Always the stored (float32) positions: a stage's result must not depend on
        # whether its droplet was just prepared or found in the cache.
        positions, radii, _ = read_frame(path)
        return Tissue(positions, radii)

    def droplet_path(self, cells: int, seed: int, shape: str = "cube") -> Path:
        """Where :meth:`droplet` keeps the droplet of ``cells`` cells and ``seed``."""
        rounding_time = self.sizes["droplet"]["max_rounding_time"]
        tag = "" if shape == "cube" else f"-{shape}"
        return self.out / "droplets" / f"n{cells}-s{seed}-r{rounding_time:g}{tag}.gsd"

    def droplet_file(self, cells: int, seed: int, shape: str = "cube") -> Path:
        """The file of :meth:`droplet`, prepared first if it is not there yet.

        A run started from the file gets the stored (float32) positions whether the droplet
        was just prepared or cached, so its result does not depend on the cache.
        """
        path = self.droplet_path(cells, seed, shape)
        if not path.is_file():
            self.droplet(cells, seed, shape)
        return path
