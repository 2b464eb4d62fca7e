"""How a droplet is prepared: one frozen object from a call (or a flag) to the preparation.

:class:`DropletOptions` holds the settings of
:func:`~activetissue.assays.droplet.run.prepare_droplet`: the cell radii, the initial shape, and
the rounding stage's time step, length and stationarity test. The droplet's identity (its
number of cells and seed, :class:`DropletKeys`) and the rounding stage's model parameters
are not options: they are arguments of ``prepare_droplet``.

Light on purpose (no numpy): ``activetissue droplet --help`` may list these fields before
anything heavy is imported. The allowed readings of the radius width, which live with the
model, are imported only when a value is checked.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from activetissue import _checks
from activetissue.assays.registry import Assay, Flag
from activetissue.errors import UserError
from activetissue.options import Options, option

INITIAL_SHAPES = ("cube", "ball")
"""Shapes a droplet is prepared from: the paper's cube, or a ball carved from a packing."""


def _radius_width(name: str, value: Any) -> float:
    """0 <= width < 1 (radii stay positive under either reading)."""
    width = _checks.number(name, value, minimum=0.0)
    if width >= 1.0:
        raise UserError(f"{name}: {value} out of range (must be < 1)")
    return width


def _width_reading(name: str, value: Any) -> str:
    from activetissue.model.parameters import WIDTH_READINGS  # costs numpy: at use only

    return _checks.choice(name, value, WIDTH_READINGS)


@dataclasses.dataclass(frozen=True)
class DropletOptions(Options):
    """The preparation of a droplet: its radii, its initial shape and its rounding stage.

    Every field has its unit, a description and a validator
    (:meth:`~activetissue.options.Options.help_rows`). See
    :mod:`activetissue.assays.droplet` for the protocol.
    """

    radius_width: float = option(
        0.1,
        unit="R",
        help="Width of the triangular distribution of cell radii, in R (see "
        ":func:`activetissue.model.parameters.sample_radii`).",
        check=_radius_width,
    )
    radius_width_reading: str = option(
        "full",
        help='Whether ``radius_width`` is the distribution\'s full width (``"full"``) or its '
        'half-width (``"half"``).',
        check=_width_reading,
    )
    initial_shape: str = option(
        "ball",
        help='``"ball"``: the N cells nearest the centre of a minimised periodic packing of '
        "about ``BALL_MARGIN`` × 6/π × N cells, round before the rounding stage starts; "
        '``"cube"``: the paper\'s random cube, rounded.',
        check=_checks.one_of(INITIAL_SHAPES),
    )
    dt: float = option(
        0.01, unit="τ", help="Time step (τ) of the rounding stage.", check=_checks.positive
    )
    min_rounding_time: float = option(
        100.0,
        unit="τ",
        help="Shortest rounding stage (τ). It is there because the shape creeps: a 1,000-cell "
        "cube under ``per_cell`` changes its asphericity by less than 0.01 per 20 τ after "
        "~50 τ while still far from round.",
        check=_checks.non_negative,
    )
    max_rounding_time: float = option(
        300.0,
        unit="τ",
        help="Longest rounding stage (τ); the stage stops earlier once the droplet is stationary.",
        check=_checks.non_negative,
    )
    check_every: float = option(
        1.0, unit="τ", help="Interval (τ) of the stationarity check.", check=_checks.positive
    )
    window: float = option(
        20.0, unit="τ", help="Length (τ) of the stationarity window.", check=_checks.positive
    )
    tolerance: float = option(
        0.01,
        help="Stationary when the linear trends over the last ``window`` τ change the hull "
        "volume by less than this fraction and the asphericity by less than this amount.",
        check=_checks.non_negative,
    )


@dataclasses.dataclass(frozen=True)
class DropletKeys(Options):
    """The droplet's identity, read beside its options: arguments of
    :func:`~activetissue.assays.droplet.run.run_droplet`, not options of the preparation."""

    cells: int = option(1000, help="Number of cells N.", check=_checks.whole(2))
    seed: int = option(
        0, help="Seed of the random packing and of the rounding run.", check=_checks.whole(0)
    )


ASSAY = Assay(
    name="droplet",
    command="droplet",
    options="activetissue.assays.droplet.options:DropletOptions",
    run="activetissue.assays.droplet:run_droplet",
    help="prepare a rounded droplet (DIR/droplet.gsd)",
    description="The cells nearest the middle of a minimised packing at packing fraction 1 (a "
    "ball, round from the start), their surface settled under the preset (the default); or, "
    "with --shape cube, the paper's random cube at packing fraction 1, FIRE minimisation and "
    "rounding with σ = 1, p_t = 0.1, Γ = 0.04 (free boundary), which leaves it rougher than "
    "a ball.",
    files=("droplet.gsd",),
    summary=(),
    keys="activetissue.assays.droplet.options:DropletKeys",
    report="activetissue.assays.droplet.write:droplet_line",
    flags=(
        Flag(
            "--shape",
            "initial_shape",
            str,
            "start from a ball carved from a packing, round from the start (default), or from "
            "the paper's cube",
            choices=("ball", "cube"),
        ),
        Flag(
            "--preset",
            "model.preset",
            str,
            "preset (a name or a preset file) a ball settles under (default: the default "
            "preset, ectoderm)",
        ),
        Flag("--cells", "cells", int, "number of cells N (default 1000)"),
        Flag(
            "--radius-width",
            "radius_width",
            float,
            "width of the triangular radius distribution, in R (default 0.1)",
        ),
        Flag(
            "--radius-width-reading",
            "radius_width_reading",
            str,
            "width as full width (support 1±0.05, default) or half-width",
            choices=("full", "half"),
        ),
        Flag(
            "--max-rounding-time",
            "max_rounding_time",
            float,
            "longest rounding stage, in τ (default 300; it stops once stationary, after 100)",
        ),
    ),
)
