"""Preparing a droplet (the paper's "Simulation initialization").

1. N centres uniformly at random in a periodic cube whose volume equals the sum of the
   cell volumes (packing fraction 1).
2. FIRE minimisation of the repulsive energy Σ ½δ² (Γ = 0, no activity).
3. Periodicity removed (centres wrapped into the cube, cross-boundary contacts cut),
   then evolved freely under the reading's rounding parameters
   (:func:`~activetissue.assays.droplet.setup.rounding_parameters`: the paper's σ 1,
   p_t 0.1 under ``per_cell``) until shape and volume are stationary: no trend in the hull
   volume or asphericity over a window of 20 τ. ``rounded`` additionally asks that the
   asphericity has come at least half way from the cube's towards that of a ball of the
   same number of points (:func:`~activetissue.assays.droplet.measure.ball_asphericity`),
   so a cube that is stuck is reported as such.
``initial_shape="ball"`` (the default) replaces steps 1–3's cube by a ball: a periodic
packing of about 1.25 × 6/π × N cells is made and minimised as in 1–2, and the N cells
nearest its centre are kept. Such a droplet is round from the start, so the rounding stage
only lets its surface settle, under the default preset unless other parameters are given.
A cube rounded under the paper's rounding parameters keeps a hull asphericity ~1.8× a
ball's, set by the surface roughness the activity makes (a carved ball run at the same
parameters reaches the same), and the tensiometer's relaxation depends on how round its
droplet is, so every assay starts from a ball unless the paper's cube
(``initial_shape="cube"``) is asked for (docs/reproduction.md).
4. The droplet is saved (GSD) with its cells sorted spatially, so that neighbours are
   near in memory; later runs start from it.

The assay's steps: :mod:`~activetissue.assays.droplet.options` (``DropletOptions``,
``DropletKeys``), :mod:`~activetissue.assays.droplet.setup` (steps 1–3's cells,
``place_cells``), :mod:`~activetissue.assays.droplet.run` (``round_droplet``, which returns a
``DropletReport``; ``prepare_droplet`` and ``run_droplet``),
:mod:`~activetissue.assays.droplet.measure` (how round it is, ``measure_droplet``) and
:mod:`~activetissue.assays.droplet.write` (``save_droplet``). The names below load on first
use.
"""

from __future__ import annotations

from activetissue._lazy import lazy_exports

_HOME = "activetissue.assays.droplet"
# name -> module that defines it
_EXPORTS = {
    "INITIAL_SHAPES": f"{_HOME}.options",
    "DropletKeys": f"{_HOME}.options",
    "DropletOptions": f"{_HOME}.options",
    "BALL_MARGIN": f"{_HOME}.setup",
    "DropletStart": f"{_HOME}.setup",
    "FireResult": f"{_HOME}.setup",
    "minimize_fire": f"{_HOME}.setup",
    "place_cells": f"{_HOME}.setup",
    "random_cube": f"{_HOME}.setup",
    "rounding_parameters": f"{_HOME}.setup",
    "spatial_order": f"{_HOME}.setup",
    "DropletReport": f"{_HOME}.record",
    "prepare_droplet": f"{_HOME}.run",
    "round_droplet": f"{_HOME}.run",
    "run_droplet": f"{_HOME}.run",
    "ROUND_FACTOR": f"{_HOME}.measure",
    "ball_asphericity": f"{_HOME}.measure",
    "hull_shape": f"{_HOME}.measure",
    "measure_droplet": f"{_HOME}.measure",
    "roundness": f"{_HOME}.measure",
    "stationary": f"{_HOME}.measure",
    "droplet_line": f"{_HOME}.write",
    "save_droplet": f"{_HOME}.write",
}

# Names defined elsewhere that the single module this package replaces passed on: they still
# import, with a DeprecationWarning that names their home.
_DEPRECATED = {
    name: (home, name)
    for home, names in {
        "activetissue.analysis.structure": ("asphericity",),
        "activetissue.model.parameters": ("ModelParameters", "sample_radii"),
        "activetissue.model.state": ("Tissue",),
        "activetissue.simulation": ("Every", "Progress", "Simulation"),
    }.items()
    for name in names
}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS, _DEPRECATED)
