"""Figures: MSD, non-Gaussian parameter and pair correlation (:mod:`.dynamics`)."""

from activetissue.plots.dynamics import (
    FORMATS,
    plot_alpha2,
    plot_msd,
    plot_pair_correlation,
    pretty_unit,
    save_figure,
)

__all__ = [
    "FORMATS",
    "plot_alpha2",
    "plot_msd",
    "plot_pair_correlation",
    "pretty_unit",
    "save_figure",
]
