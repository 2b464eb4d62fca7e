"""Analysis of simulated and experimental cell tracks.

* :mod:`.msd` — MSD and fourth moment by FFT, drift and rotation removal;
* :mod:`.dynamics` — α(t), the paper's window estimators of α and D, long-time fit of D,
  non-Gaussian parameter α₂, t_c, τ*, bootstrap over cells;
* :mod:`.caging` — cage-breaking events;
* :mod:`.structure` — g(r) with edge correction, outer radius, packing fraction, Voronoi
  volumes, asphericity;
* :mod:`.units` — quantities written as text ("2min", "8um") and conversions;
* :mod:`.pipeline` — the full analysis of a file (:func:`analyze_path`).
"""

from activetissue.analysis.caging import cage_breaking_events
from activetissue.analysis.dynamics import (
    FIT_WINDOW,
    PAPER_WINDOW,
    WindowEstimate,
    bootstrap_over_cells,
    crossover_time,
    fit_diffusion,
    local_slope,
    non_gaussian_parameter,
    tau_star,
    window_estimates,
)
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
from activetissue.analysis.units import (
    Quantity,
    conversion_factor,
    convert,
    normalize_unit,
    parse_quantity,
    to_unit,
)

# The pipeline imports io.tracks (which imports analysis.units) and matplotlib: loaded on
# first use, so importing a light submodule such as analysis.units stays light and acyclic.
_PIPELINE = ("AnalysisResult", "analyze_path", "analyze_tracks", "format_summary")


def __getattr__(name: str):
    if name in _PIPELINE:
        from activetissue.analysis import pipeline

        return getattr(pipeline, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "FIT_WINDOW",
    "PAPER_WINDOW",
    "AnalysisResult",
    "Gyration",
    "MSDResult",
    "PackingFraction",
    "PairCorrelation",
    "PerTrackSums",
    "Quantity",
    "WindowEstimate",
    "analyze_path",
    "analyze_tracks",
    "asphericity",
    "bootstrap_over_cells",
    "cage_breaking_events",
    "conversion_factor",
    "convert",
    "crossover_time",
    "fit_diffusion",
    "format_summary",
    "hull_depth",
    "local_slope",
    "mean_squared_displacement",
    "non_gaussian_parameter",
    "normalize_unit",
    "outer_radius",
    "packing_fraction",
    "pair_correlation",
    "parse_quantity",
    "subtract_drift",
    "subtract_rotation",
    "tau_star",
    "to_unit",
    "voronoi_volumes",
    "window_estimates",
]
