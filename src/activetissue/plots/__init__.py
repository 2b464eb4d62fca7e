"""Figures. Every ``plot_*`` function takes ``ax=None`` (the Axes to draw into, a sequence of
them for a figure of several panels; without, a new :class:`~matplotlib.figure.Figure`, no
pyplot state), returns the figure and writes nothing; :func:`save_figure` (:mod:`.figures`)
is the one writer. (``GlassyDynamics.plot()``, freud's way, returns the Axes drawn into.)

The modules: :mod:`.dynamics` (MSD, non-Gaussian parameter, pair correlation),
:mod:`.assays` (force curves, aspect ratio, hull snapshots and overlays), :mod:`.tension`,
:mod:`.predictions`, :mod:`.tracking`, :mod:`.report` and :mod:`.reproduction` (the
reproduction report's figures).
"""

from activetissue.plots.dynamics import (
    plot_alpha2,
    plot_msd,
    plot_pair_correlation,
    pretty_unit,
)
from activetissue.plots.figures import FORMATS, save_figure

__all__ = [
    "FORMATS",
    "plot_alpha2",
    "plot_msd",
    "plot_pair_correlation",
    "pretty_unit",
    "save_figure",
]
