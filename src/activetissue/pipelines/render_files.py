"""The names of the files ``render`` writes beside a movie, in a module that imports no array
library: the renderer writes them, and the command line refuses, before any work, to write
over them."""

from __future__ import annotations

import os
from pathlib import Path


def beside_movie(movie: str | os.PathLike[str]) -> tuple[Path, Path]:
    """The true positions and the record written beside ``movie``: ``M.truth.parquet`` and
    ``M.render.json``, ``M`` the movie's name without its suffix (``m.tif``: ``m``)."""
    p = Path(movie)
    return p.with_name(f"{p.stem}.truth.parquet"), p.with_name(f"{p.stem}.render.json")
