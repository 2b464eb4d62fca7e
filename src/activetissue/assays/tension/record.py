"""What a slab's run leaves: :class:`TensionRecord`, which the run
(:mod:`~activetissue.assays.tension.run`) returns and the measurement
(:mod:`~activetissue.assays.tension.measure`) takes."""

from __future__ import annotations

import dataclasses

import numpy as np

from activetissue.model.parameters import ModelParameters


@dataclasses.dataclass(frozen=True)
class TensionRecord:
    """The virial samples of a slab's run, and the slab they were taken on.

    Attributes
    ----------
    contact : (samples, bins) array
        The contact virial profile (K·R) of each sample, in bins of z.
    active : (samples, bins) array
        The active pulls' virial profile (K·R) of each sample, in bins of z.
    counts : (samples, bins) int array
        Cells per bin at each sample.
    times : list of float
        Times of the samples (τ).
    thickness : list of float
        The slab's thickness √12 · sd(z) at each sample (R).
    edges : (bins + 1,) array
        Edges of the z bins from the slab's middle (R).
    z_end : (N,) array
        The cells' z from the slab's middle at the end (R).
    side : float
        The box side L (R).
    thickness_initial : float
        The slab's starting thickness h (R).
    cells : int
        Cells in the slab.
    parameters : ModelParameters
        The model the run was given; ``run_parameters`` is it in the slab's periodic box.
    seed : int
        Seed of the slab and of the run.
    dt : float
        Time step (τ).
    every : int
        Steps between samples.
    started : float
        ``time.perf_counter()`` when the assay began (its wall time runs from there).
    """

    contact: np.ndarray
    active: np.ndarray
    counts: np.ndarray
    times: list[float]
    thickness: list[float]
    edges: np.ndarray
    z_end: np.ndarray
    side: float
    thickness_initial: float
    cells: int
    parameters: ModelParameters
    run_parameters: ModelParameters
    seed: int
    dt: float
    every: int
    started: float
