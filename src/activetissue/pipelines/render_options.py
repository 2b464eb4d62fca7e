"""How a trajectory is rendered as a movie: one frozen object from ``--set`` (or a call).

:class:`RenderOptions` holds the settings of
:func:`~activetissue.pipelines.render.render_trajectory`: the movie's geometry (voxel size,
the length unit R in µm, frame interval and τ, the frames, the stack's size and margin) and
its optics and noise (the fields of :class:`~activetissue.imaging.render.RenderSettings`
but the voxel size). The trajectory, the movie's path and the seed of the noise are not
options: they are arguments of ``render_trajectory``.

Values are kept as given (``"8um"``, ``"2min"``, ``"0.86,0.86,4"``): the renderer reads
them in their units, and ``MOVIE.render.json`` records what it read. Light on purpose (no
numpy): ``activetissue render --help`` lists these fields; the readers of lengths and times,
which live with the movies, are imported only when a value is checked.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.options import Options, option, quantity_text

UINT16_MAX = 65535
"""The largest count of a voxel (the movie is uint16)."""


def _as_given(check: Callable[[str, Any], Any]) -> Callable[[str, Any], Any]:
    """``check``, the value kept as given (the renderer reads it, and records what it read)."""

    def run(name: str, value: Any) -> Any:
        check(name, value)
        return value

    return run


def _lengths(count: int) -> Callable[[str, Any], Any]:
    """``count`` positive lengths (µm, or with a unit: ``"8um"``, ``"0.86,0.86,4"``)."""

    def run(name: str, value: Any) -> Any:
        from activetissue.io.movie import parse_lengths  # costs numpy: at use only

        return parse_lengths(value, what=name, counts=(count,))

    return _as_given(run)


def _interval(name: str, value: Any) -> Any:
    from activetissue.io.movie import parse_interval

    return parse_interval(value, what=name)


def _frames(name: str, value: Any) -> str:
    """A slice ``START:STOP:STEP`` (its frames are checked against the trajectory's)."""
    if not isinstance(value, str):
        raise UserError(f"{name}: expected START:STOP:STEP, got {value!r}")
    return value


def voxel_counts(shape: Sequence[int] | str) -> tuple[int, int, int]:
    """A stack size given as (X, Y, Z) voxels (``"512,512,60"``), returned as (Z, Y, X).

    Raises
    ------
    UserError
        Not three positive whole numbers.
    """
    items = str(shape).split(",") if isinstance(shape, str) else list(shape)
    try:
        xyz = [int(str(s).strip()) for s in items]
    except ValueError:
        raise UserError(f"shape={shape!r}: expected three whole numbers of voxels X,Y,Z") from None
    if len(xyz) != 3 or min(xyz) < 1:
        raise UserError(f"shape={shape!r}: expected three positive numbers of voxels X,Y,Z")
    return xyz[2], xyz[1], xyz[0]


def _shape(name: str, value: Any) -> Any:
    voxel_counts(value)
    return value


def _bleaching(name: str, value: Any) -> Any:
    """0 <= bleaching < 1."""
    if _checks.number(name, value, minimum=0.0) >= 1.0:
        raise UserError(f"{name}: {value} out of range (must be < 1)")
    return value


def _offset(name: str, value: Any) -> Any:
    """0 <= offset < the largest count."""
    if _checks.number(name, value, minimum=0.0) >= UINT16_MAX:
        raise UserError(f"{name}: {value} out of range (must be < {UINT16_MAX})")
    return value


@dataclasses.dataclass(frozen=True)
class RenderOptions(Options):
    """How a simulated trajectory becomes a microscopy movie: its geometry, optics and noise.

    Every field has its unit, a description and a validator
    (:meth:`~activetissue.options.Options.help_rows`, ``activetissue render --help``).
    Lengths are in µm and times in minutes unless given with a unit; intensities are in
    photons. The optics and noise fields are those of
    :class:`~activetissue.imaging.render.RenderSettings`, with its defaults
    (``tests/pipelines/test_render_options.py`` checks that they agree).
    """

    voxel_size: str | tuple[float, float, float] = option(
        (0.86, 0.86, 4.0),
        unit="µm",
        help="Voxel size x,y,z (µm), e.g. 0.86,0.86,4 (the paper's).",
        check=_lengths(3),
    )
    radius: str | float = option(
        8.0,
        unit="µm",
        help="The length unit R in µm (the mean cell radius), e.g. 8um.",
        check=_lengths(1),
    )
    frame_interval: str | float = option(
        2.0,
        unit="min",
        help="Time between the movie's frames (min, or with a unit: 120s). Without tau, one "
        "trajectory frame is one movie frame and this fixes τ; with tau, frames are taken "
        "from the trajectory every frame_interval (a multiple of its output interval).",
        check=_as_given(_interval),
    )
    tau: str | float | None = option(
        None,
        help="The time unit τ, e.g. 78s (a bare number is s); unset: none, one trajectory "
        "frame per movie frame.",
        check=_checks.optional(quantity_text("time")),
    )
    frames: str | None = option(
        None,
        help="Subset of the (resulting) frames, START:STOP:STEP; unset: all.",
        check=_checks.optional(_frames),
    )
    shape: str | tuple[int, int, int] | None = option(
        None,
        help="Stack size X,Y,Z in voxels, e.g. 512,512,60; unset: the cells' extent plus "
        "margin, the droplet centred.",
        check=_checks.optional(_shape),
    )
    margin: str | float | None = option(
        None,
        help="Space around the cells (µm, or with a unit); unset: 1.5 × the cell radius.",
        check=_checks.optional(_lengths(1)),
    )
    nucleus_sigma: float = option(
        2.0,
        unit="µm",
        help="Standard deviation of a nucleus's Gaussian profile (µm; 2 µm: FWHM 4.7 µm).",
        check=_as_given(_checks.positive),
    )
    psf_sigma: str | tuple[float, float, float] = option(
        (0.25, 0.25, 1.2),
        unit="µm",
        help="Standard deviation of the point-spread function x,y,z (µm).",
        check=_lengths(3),
    )
    snr: float = option(
        10.0,
        help="Peak signal of a nucleus over the background noise, sqrt(background + read_noise²).",
        check=_as_given(_checks.positive),
    )
    background: float = option(
        100.0, help="Background per voxel, in photons.", check=_as_given(_checks.non_negative)
    )
    read_noise: float = option(
        5.0,
        help="Camera read noise, in photons (standard deviation).",
        check=_as_given(_checks.non_negative),
    )
    gain: float = option(1.0, help="Counts per photon.", check=_as_given(_checks.positive))
    offset: float = option(100.0, help="Camera offset, in counts.", check=_offset)
    brightness_spread: float = option(
        0.15,
        help="Log-normal spread (standard deviation of log brightness) between nuclei.",
        check=_as_given(_checks.non_negative),
    )
    bleaching: float = option(
        0.0, help="Fraction of the signal lost per frame (0 <= bleaching < 1).", check=_bleaching
    )
    attenuation_length: float | None = option(
        None,
        unit="µm",
        help="Depth over which the signal falls by e (µm from the first plane); unset: none.",
        check=_checks.optional(_as_given(_checks.positive)),
    )


RENDER_SETTINGS = (
    "nucleus_sigma",
    "psf_sigma",
    "snr",
    "background",
    "read_noise",
    "gain",
    "offset",
    "brightness_spread",
    "bleaching",
    "attenuation_length",
)
"""The fields of :class:`RenderOptions` that are
:class:`~activetissue.imaging.render.RenderSettings`' (all of them but ``voxel_size``)."""
