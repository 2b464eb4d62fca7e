"""Run a droplet and measure it as the paper does (the tracks, phase and sensitivity stages).

:func:`measure_frames` is the sweeps' observable
(:func:`activetissue.sweep.observables.measure`) with the paper's settings, so it sits
above ``sweep`` in the layers; the g(r) of a droplet is
:func:`activetissue.analysis.structure.droplet_gofr`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from activetissue.reproduce.context import Context
from activetissue.reproduce.sizes import DT


def measure_frames(frames: np.ndarray, times: np.ndarray, radii: np.ndarray) -> dict[str, Any]:
    """D, α, t_c, τ*, α₂ max, φ and clusters of recorded frames, as the paper measures them.

    The sweeps' observable (:func:`activetissue.sweep.observables.measure`): MSD and α₂ by
    :class:`~activetissue.analysis.glassy.GlassyDynamics` (rigid rotation removed, R = 1),
    φ from the hull averaged over 20 frames, clusters of the last frame's contact network;
    ``curve_*`` are 64 log-spaced lags of the MSD and α₂.
    """
    from activetissue.sweep.observables import measure

    config = {
        "measure": ["D", "alpha", "t_c", "tau_star", "phi", "clusters"],
        "remove_rotation": True,
        "t_c_min_lag": 0.0,
        "phi_frames": 20,
        "phi_method": "hull",
    }
    out = measure(frames, times, radii, config, curve_points=64)
    out["D_resolved"] = bool(out["D_resolved"])
    out["t_c_resolved"] = bool(out["t_c_resolved"])
    out.pop("phi_error", None)
    out.pop("largest_cluster", None)
    out.pop("D_fit", None)
    return out


def run_and_measure(
    ctx: Context,
    tissue: Tissue,
    params: ModelParameters,
    duration: float,
    transient: float,
    seed: int,
    *,
    gofr_frames: int = 0,
    status: str = "",
) -> dict[str, Any]:
    """Run a droplet, record a frame every 1 τ after the transient, measure like the paper."""
    from activetissue.analysis.structure import droplet_gofr
    from activetissue.simulation import Every, Simulation

    sim = Simulation(tissue, params, dt=DT, seed=seed)
    n_cells = tissue.n_cells
    steps_t = int(round(transient / DT))
    sim.run(steps_t)
    ctx.tracker.add(n_cells * steps_t, message=status)
    n_frames = int(round((duration - transient) / 1.0)) + 1
    frames = np.empty((n_frames, n_cells, 3))
    frames[0] = sim.positions
    every = int(round(1.0 / DT))
    k_frame = [1]

    def record(s: Simulation) -> None:
        k = k_frame[0]
        frames[k] = s.positions
        k_frame[0] += 1
        if k % 20 == 0 or k == n_frames - 1:
            ctx.tracker.add(n_cells * every * (k - (k - 1) // 20 * 20), message=status)

    sim.run((n_frames - 1) * every, [Every(every, record, phase=steps_t)])
    out = measure_frames(frames, np.arange(n_frames) * 1.0, sim.radii)
    if gofr_frames:
        out["gofr"] = droplet_gofr(frames[-gofr_frames:])
    return out


def mean_sd(values: Sequence[float | None]) -> tuple[float | None, float | None, int]:
    """Mean, standard deviation (None for one value) and count of the finite values."""
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    if not v:
        return None, None, 0
    return float(np.mean(v)), (float(np.std(v, ddof=1)) if len(v) > 1 else None), len(v)
