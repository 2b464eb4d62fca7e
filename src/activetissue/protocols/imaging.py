"""Moved to :mod:`activetissue.pipelines.track` and :mod:`activetissue.pipelines.render`."""

import warnings

from activetissue.pipelines.render import render_trajectory
from activetissue.pipelines.track import (
    DEFAULT_MEMORY,
    TRACK_COLUMNS,
    detect_movie,
    format_track_summary,
    track_movie,
)

warnings.warn(
    "activetissue.protocols.imaging moved to activetissue.pipelines.track and "
    "activetissue.pipelines.render",
    DeprecationWarning,
    stacklevel=2,
)

__all__ = [
    "DEFAULT_MEMORY",
    "TRACK_COLUMNS",
    "detect_movie",
    "format_track_summary",
    "render_trajectory",
    "track_movie",
]
