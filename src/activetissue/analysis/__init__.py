"""Analysis of simulated and experimental cell tracks.

* :mod:`.msd` — MSD and fourth moment by FFT, drift and rotation removal;
* :mod:`.dynamics` — α(t), the estimators of α and D (the diffusive window, the default, and
  the paper's rank window), non-Gaussian parameter α₂, t_c, τ*, bootstrap over cells;
* :mod:`.caging` — cage-breaking events;
* :mod:`.structure` — g(r) with edge correction, outer radius, packing fraction, Voronoi
  volumes, asphericity;
* :mod:`.glassy` — :class:`GlassyDynamics`, the compute object behind every D, α, t_c and τ*,
  and :func:`analyze_tracks`.

Reading files, drawing and writing live above, in :mod:`activetissue.pipelines.analyze`.
"""

from activetissue.analysis.caging import cage_breaking_events
from activetissue.analysis.dynamics import (
    ESTIMATORS,
    FIT_WINDOW,
    PAPER_WINDOW,
    DiffusionEstimate,
    DiffusiveWindow,
    WindowEstimate,
    bootstrap_over_cells,
    crossover_time,
    diffusive_estimate,
    estimate_diffusion,
    fit_diffusion,
    local_slope,
    non_gaussian_parameter,
    tau_star,
    window_estimates,
)
from activetissue.analysis.glassy import AnalysisResult, GlassyDynamics, analyze_tracks
from activetissue.analysis.msd import (
    MSDResult,
    PerTrackSums,
    mean_squared_displacement,
    subtract_drift,
    subtract_rotation,
)
from activetissue.analysis.structure import (
    Gyration,
    PackingFraction,
    PairCorrelation,
    asphericity,
    hull_depth,
    outer_radius,
    packing_fraction,
    pair_correlation,
    voronoi_volumes,
)

__all__ = [
    "ESTIMATORS",
    "FIT_WINDOW",
    "PAPER_WINDOW",
    "AnalysisResult",
    "DiffusionEstimate",
    "DiffusiveWindow",
    "GlassyDynamics",
    "Gyration",
    "MSDResult",
    "PackingFraction",
    "PairCorrelation",
    "PerTrackSums",
    "WindowEstimate",
    "analyze_tracks",
    "asphericity",
    "bootstrap_over_cells",
    "cage_breaking_events",
    "crossover_time",
    "diffusive_estimate",
    "estimate_diffusion",
    "fit_diffusion",
    "hull_depth",
    "local_slope",
    "mean_squared_displacement",
    "non_gaussian_parameter",
    "outer_radius",
    "packing_fraction",
    "pair_correlation",
    "subtract_drift",
    "subtract_rotation",
    "tau_star",
    "voronoi_volumes",
    "window_estimates",
]
