"""What the assays share: reading a droplet, writing a table, reading the figure formats.

The run loop, its actions and the :data:`~activetissue.simulation.Progress` callback
type are in :mod:`activetissue.simulation`; the validators of options (a positive
number, an integer, a choice) in :mod:`activetissue._checks`.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import pandas as pd

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.io.jsonio import atomic_write
from activetissue.io.trajectory import read_frame
from activetissue.model.state import Tissue


def load_droplet(source: str | os.PathLike[str] | Tissue) -> tuple[Tissue, str]:
    """A droplet from a GSD file (last frame, cells only) or a :class:`Tissue`.

    Returns the tissue (a copy) and a description of its source for the summary.
    """
    if isinstance(source, Tissue):
        return source.copy(), "tissue"
    if not isinstance(source, str | os.PathLike):
        raise UserError(f"droplet: expected a GSD file or a Tissue, got {type(source).__name__}")
    pos, radii, _ = read_frame(source)
    return Tissue(pos, radii), str(source)


def write_csv_atomic(path: Path, frame: pd.DataFrame) -> None:
    """Write a table to CSV (12 significant digits) via a temporary file and rename."""
    atomic_write(path, lambda fh: frame.to_csv(fh, index=False, float_format="%.12g"))


def parse_formats(formats: str | Iterable[str]) -> tuple[str, ...]:
    """Figure formats from ``"png,svg"`` or a list (case and a leading dot ignored).

    Raises
    ------
    UserError
        A format that :func:`activetissue.plots.dynamics.save_figure` does not write.
    """
    return _checks.figure_formats("formats", formats)
