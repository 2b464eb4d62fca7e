"""Analysis of simulated and experimental cell tracks.

* :mod:`.msd` — MSD and fourth moment by FFT, drift and rotation removal;
* :mod:`.dynamics` — α(t), the estimators of α and D (the diffusive window, the default, and
  the paper's rank window), non-Gaussian parameter α₂, t_c, τ*, bootstrap over cells;
* :mod:`.caging` — cage-breaking events;
* :mod:`.structure` — g(r) with edge correction, outer radius, packing fraction, Voronoi
  volumes, asphericity;
* :mod:`.glassy` — :class:`GlassyDynamics`, the compute object behind every D, α, t_c and τ*,
  and :func:`analyze_tracks`.

The names below load on first use, so that importing the light modules of this package
(``glassy_options``) costs nothing. Reading files, drawing and writing live above, in
:mod:`activetissue.pipelines.analyze`.
"""

from __future__ import annotations

from activetissue._lazy import lazy_exports

# name -> module that defines it
_EXPORTS = {
    "AnalysisResult": "activetissue.analysis.glassy",
    "analyze_tracks": "activetissue.analysis.glassy",
    "asphericity": "activetissue.analysis.structure",
    "bootstrap_over_cells": "activetissue.analysis.dynamics",
    "cage_breaking_events": "activetissue.analysis.caging",
    "crossover_time": "activetissue.analysis.dynamics",
    "DiffusionEstimate": "activetissue.analysis.dynamics",
    "diffusive_estimate": "activetissue.analysis.dynamics",
    "DiffusiveWindow": "activetissue.analysis.dynamics",
    "estimate_diffusion": "activetissue.analysis.dynamics",
    "ESTIMATORS": "activetissue.analysis.glassy_options",
    "fit_diffusion": "activetissue.analysis.dynamics",
    "FIT_WINDOW": "activetissue.analysis.dynamics",
    "GlassyDynamics": "activetissue.analysis.glassy",
    "GlassyOptions": "activetissue.analysis.glassy_options",
    "Gyration": "activetissue.analysis.structure",
    "hull_depth": "activetissue.analysis.structure",
    "local_slope": "activetissue.analysis.dynamics",
    "mean_squared_displacement": "activetissue.analysis.msd",
    "MSDResult": "activetissue.analysis.msd",
    "non_gaussian_parameter": "activetissue.analysis.dynamics",
    "outer_radius": "activetissue.analysis.structure",
    "packing_fraction": "activetissue.analysis.structure",
    "PackingFraction": "activetissue.analysis.structure",
    "pair_correlation": "activetissue.analysis.structure",
    "PairCorrelation": "activetissue.analysis.structure",
    "PAPER_WINDOW": "activetissue.analysis.glassy_options",
    "PerTrackSums": "activetissue.analysis.msd",
    "subtract_drift": "activetissue.analysis.msd",
    "subtract_rotation": "activetissue.analysis.msd",
    "tau_star": "activetissue.analysis.dynamics",
    "voronoi_volumes": "activetissue.analysis.structure",
    "window_estimates": "activetissue.analysis.dynamics",
    "WindowEstimate": "activetissue.analysis.dynamics",
}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
