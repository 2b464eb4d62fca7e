"""The one figure writer, :func:`save_figure`, and the check of the Axes given to a plot.

Every ``plot_*`` function of :mod:`activetissue.plots` draws and returns its figure; the
files are written here, each atomically (a temporary file beside the target, then a
rename), so that a reader never sees a half-written figure.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_write

FORMATS = _checks.FIGURE_FORMATS
"""The formats :func:`save_figure` writes."""


def _format(fmt: str) -> str:
    fmt = fmt.lower().lstrip(".")
    if fmt not in FORMATS:
        raise UserError(f"figure format {fmt!r}: expected one of {', '.join(FORMATS)}")
    return fmt


def save_figure(
    fig: Figure,
    target: str | os.PathLike[str],
    stem: str | None = None,
    formats: Iterable[str] | None = None,
    *,
    dpi: float | None = None,
) -> list[Path]:
    """Write ``fig``, atomically; the paths written.

    Parameters
    ----------
    fig : Figure
        What a ``plot_*`` function returned.
    target : path
        Without ``stem``, the file to write (``DIR/NAME.png``), the format from its suffix.
        With ``stem``, the directory to write ``target/stem.<format>`` into, one file per
        format.
    stem : str, optional
        The files' name without the suffix.
    formats : iterable of str, optional
        With ``stem`` only: the formats (``png``, ``svg``, ``pdf``; a leading dot and the
        case are ignored); default ``("png",)``.
    dpi : float, optional
        Resolution of raster formats; default the figure's own.

    Raises
    ------
    UserError
        A format that is not one of :data:`FORMATS`, or a ``target`` without a suffix and
        no ``stem``.
    """
    if stem is None:
        if formats is not None:
            raise TypeError("save_figure: formats go with a directory and a stem")
        path = Path(target)
        if not path.suffix:
            raise UserError(f"{path}: name the figure's format by its suffix (.png, .svg, .pdf)")
        targets = [(path, _format(path.suffix))]
    else:
        fmts = [_format(f) for f in (("png",) if formats is None else formats)]
        targets = [(Path(target) / f"{stem}.{fmt}", fmt) for fmt in fmts]
    resolution = dpi if dpi is not None else "figure"
    for path, fmt in targets:
        atomic_write(path, functools.partial(fig.savefig, format=fmt, dpi=resolution), "wb")
    return [path for path, _ in targets]


def supplied_axes(ax: Axes | Sequence[Axes], n: int, what: str) -> tuple[Figure, list[Axes]]:
    """The figure and the ``n`` Axes given to ``what`` as its ``ax`` (one Axes when ``n`` is 1,
    or a sequence of ``n``), on one figure.

    Raises
    ------
    UserError
        Another number of Axes, or Axes on different figures.
    """
    axes: list[Any] = [ax] if isinstance(ax, Axes) else list(getattr(ax, "flat", ax))
    if len(axes) != n or not all(isinstance(a, Axes) for a in axes):
        raise UserError(f"{what}: ax: give {'one Axes' if n == 1 else f'{n} Axes'}, got {ax!r}")
    fig = axes[0].figure
    if any(a.figure is not fig for a in axes):
        raise UserError(f"{what}: ax: give Axes of one figure")
    return fig, axes  # type: ignore[return-value]
