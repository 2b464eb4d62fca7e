"""The settings of :func:`~activetissue.pipelines.track.track_movie`, as one typed object.

:class:`TrackingOptions` holds how a movie is read (voxel size, frame interval, channel,
axes), how nuclei are detected (diameter, separation, minmass, threshold, refinement,
filters) and how they are linked (search range, memory). It is what ``track_movie`` takes,
what ``activetissue track`` builds from its flags and ``--set KEY=VALUE``, and what
``track.json`` records under ``"options"``, so a run is read back with
``TrackingOptions.from_dict(record["options"])``. ::

    opts = TrackingOptions.from_overrides({"diameter": "8,8,12um", "memory": 1})
    opts.diameter        # (8.0, 8.0, 12.0), µm
    opts.search_range_um()   # (8.0, "the smallest diameter")

Lengths may carry a unit (``"3um"``, ``"0.5mm"``; a bare number is µm) and the frame
interval a time unit (``"120s"``; a bare number is minutes); :meth:`Options.validate`
converts them, so after validation a length is a float in µm (one value) or a tuple of
three (x, y, z), and the frame interval a float in minutes.

This module imports only the options base and the validators (the unit parsers are
imported when a value is checked), so the command line's ``--help`` stays fast.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.options import Check, Options, option

DEFAULT_MEMORY = 2
"""Frames a nucleus may go undetected and keep its track, by default."""
REFINE_METHODS = ("auto", "com", "gaussian")


def _lengths(counts: tuple[int, ...], *, required: str = "") -> Check:
    """A check reading one or three lengths (µm): one value as a float, three as a tuple.

    ``required``: the message when the value is unset (empty: unset is allowed).
    """

    def check(name: str, value: Any) -> Any:
        if value is None:
            if required:
                raise UserError(f"{name}: required: {required}")
            return None
        from activetissue.io.movie import parse_lengths

        values = parse_lengths(value, what=name, counts=counts)
        return values[0] if len(values) == 1 else values

    return check


def _interval(name: str, value: Any) -> float | None:
    """A time between frames in minutes (a bare number is minutes), or unset."""
    if value is None:
        return None
    from activetissue.io.movie import parse_interval

    return parse_interval(value, what=name)


def _text(name: str, value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise UserError(f"{name}: expected a word, got {value!r}")
    return value


@dataclasses.dataclass(frozen=True)
class TrackingOptions(Options):
    """How a 3D time-lapse is read, its nuclei detected and linked into tracks.

    Attributes
    ----------
    diameter : float or (float, float, float)
        Nucleus diameter, µm, one value or (x, y, z) (``"8um"``, ``"8,8,12um"``). Required;
        at least 3 voxels along every axis (with 4 µm z-sections: 12 µm in z).
    separation : float or (float, float, float), optional
        Smallest distance between nuclei, µm; unset: 0.75 × the smallest diameter.
    minmass : float, optional
        Smallest integrated brightness, band-passed counts; unset: chosen from the movie's
        candidates (:func:`~activetissue.imaging.nuclei.choose_minmass`).
    threshold : float, optional
        Band-pass clip level, counts; unset: 3 noise standard deviations.
    refine : {"auto", "com", "gaussian"}
        Sub-voxel refinement (:func:`~activetissue.imaging.nuclei.locate_frame`).
    aggregate : bool
        Keep only nuclei inside the aggregate.
    edges : bool
        Keep only nuclei not cut by the stack's faces.
    search_range : float, optional
        Largest displacement between frames, µm; unset: from ``expected_step``
        (:meth:`search_range_um`).
    expected_step : float, optional
        Typical (root-mean-square) displacement of a nucleus between frames, µm.
    memory : int
        Frames a nucleus may go undetected and keep its track.
    voxel_size : (float, float, float), optional
        Voxel size (x, y, z), µm; unset: from the file's metadata.
    frame_interval : float, optional
        Time between frames, min (``"2min"``, ``"120s"``); unset: from the metadata.
    channel : int, optional
        Channel of a multichannel file.
    axes : str, optional
        Axes of a file without axis metadata, e.g. ``"TZYX"``.
    """

    diameter: float | tuple[float, ...] | str | None = option(
        None,
        unit="µm",
        help="Nucleus diameter, one value or x,y,z (8um or 8,8,12um); at least 3 voxels "
        "along every axis.",
        check=_lengths((1, 3), required="the nucleus diameter in µm, e.g. --diameter 8,8,12um"),
    )
    separation: float | tuple[float, ...] | str | None = option(
        None,
        unit="µm",
        help="Smallest distance between nuclei; unset: 0.75 × the smallest diameter.",
        check=_lengths((1, 3)),
    )
    minmass: float | None = option(
        None,
        unit="counts",
        help="Smallest integrated brightness (band-passed); unset: chosen from the movie.",
        check=_checks.optional(lambda name, v: _checks.number(name, v, minimum=0.0)),
    )
    threshold: float | None = option(
        None,
        unit="counts",
        help="Band-pass clip level; unset: 3 noise standard deviations.",
        check=_checks.optional(lambda name, v: _checks.number(name, v, minimum=0.0)),
    )
    refine: str = option(
        "auto",
        help="Sub-voxel refinement: auto (centroid, plus a Gaussian fit along axes of at "
        "most 5 voxels), com (centroid only) or gaussian (the fit along every axis).",
        check=lambda name, v: _checks.choice(name, v, REFINE_METHODS),
    )
    aggregate: bool = option(
        True, help="Keep only nuclei inside the aggregate.", check=_checks.flag
    )
    edges: bool = option(
        True, help="Keep only nuclei not cut by the stack's faces.", check=_checks.flag
    )
    search_range: float | str | None = option(
        None,
        unit="µm",
        help="Largest displacement between frames; unset: 3 × expected_step within [0.5, 1] "
        "× the smallest diameter, or the smallest diameter.",
        check=_lengths((1,)),
    )
    expected_step: float | str | None = option(
        None,
        unit="µm",
        help="Typical displacement of a nucleus between frames (sets the search range).",
        check=_lengths((1,)),
    )
    memory: int = option(
        DEFAULT_MEMORY,
        unit="frames",
        help="Frames a nucleus may go undetected and keep its track.",
        check=lambda name, v: _checks.integer(name, v, minimum=0),
    )
    voxel_size: tuple[float, float, float] | str | None = option(
        None,
        unit="µm",
        help="Voxel size x,y,z (0.86,0.86,4); unset: from the file's metadata.",
        check=_lengths((3,)),
    )
    frame_interval: float | str | None = option(
        None,
        unit="min",
        help="Time between frames (2min, 120s); unset: from the file's metadata.",
        check=_interval,
    )
    channel: int | None = option(
        None,
        help="Channel of a multichannel file.",
        check=_checks.optional(lambda name, v: _checks.integer(name, v, minimum=0)),
    )
    axes: str | None = option(
        None, help="Axes of a file without axis metadata, e.g. TZYX.", check=_checks.optional(_text)
    )

    def search_range_um(self) -> tuple[float, str]:
        """The linking search range, µm, and the rule that gave it (for the record).

        ``search_range`` where given; else 3 × ``expected_step`` within [0.5, 1] × the
        smallest diameter; else the smallest diameter (a nucleus moves less than its own
        size between frames). Call on validated options (lengths in µm).
        """
        diameter = self.diameter
        d_min = min(diameter) if isinstance(diameter, tuple) else float(diameter)  # type: ignore[arg-type]
        if self.search_range is not None:
            return float(self.search_range), "given"
        if self.expected_step is not None:
            step = float(self.expected_step)
            return (
                min(max(3.0 * step, 0.5 * d_min), d_min),
                f"3 x expected step {step:g} um, within [0.5, 1] x smallest diameter",
            )
        return d_min, "the smallest diameter"
