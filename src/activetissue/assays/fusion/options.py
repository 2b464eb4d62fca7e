"""The fusion assay's options: one frozen object from ``--set`` (or a call) to the summary.

Light on purpose (no numpy): ``activetissue fuse --help`` lists these fields and the
command line builds the object before anything heavy is imported.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from activetissue import _checks
from activetissue.assays.registry import Assay, Input
from activetissue.errors import UserError
from activetissue.options import Options, model_unit, option

DROPLET_SHAPES = ("ball", "cube")
"""How droplets prepared on the fly start
(:func:`activetissue.assays.droplet.run.prepare_droplet`)."""

DECAY_STARTS = ("contact", "onset")
"""Where the fusion's fitted exponential starts
(:func:`activetissue.analysis.fusion.decay_start_time`)."""

VIEW_AXES = (0, 1, 2)
"""Axes the 2D projection may look along (x, y, z)."""


def _seeds(name: str, value: Any) -> tuple[int, int]:
    """Two integer seeds, one per droplet."""
    if isinstance(value, str) or not hasattr(value, "__len__") or len(value) != 2:
        raise UserError(f"{name}: expected two integer seeds, got {value!r}")
    return (
        _checks.integer(f"{name}[0]", value[0], minimum=0),
        _checks.integer(f"{name}[1]", value[1], minimum=0),
    )


def _unset_or_interval(name: str, value: Any) -> float | None:
    """An interval > 0 (τ); 0 or None leave it unset, as ``--set output_every=0`` always has."""
    if value is None or (not isinstance(value, bool) and value == 0):
        return None
    return _checks.positive(name, value)


def _droplet_shape(name: str, value: Any) -> str:
    if value not in DROPLET_SHAPES:
        raise UserError(f"{name}: {value!r} must be 'ball' or 'cube'")
    return str(value)


def _decay_start(name: str, value: Any) -> str:
    if value not in DECAY_STARTS:
        raise UserError(f"{name}: {value!r} must be 'contact' or 'onset'")
    return str(value)


def _view_axis(name: str, value: Any) -> int:
    if value not in VIEW_AXES:
        raise UserError(f"{name}: {value!r} must be 0, 1 or 2")
    return int(value)


@dataclasses.dataclass(frozen=True)
class FusionOptions(Options):
    """How two droplets are placed, how long they fuse, and how the fusion is measured.

    Every field has its unit, a description and a validator
    (:meth:`~activetissue.options.Options.help_rows`, ``activetissue fuse --help``). The
    run's identity and plumbing (the two droplets, the output folder, the model
    parameters, ``dt``, ``seed``, ``resume``, ``progress``, ``quiet``) are not options:
    they are arguments of :func:`~activetissue.assays.fusion.run_fusion`. A run's
    ``summary.json`` records :meth:`~activetissue.options.Options.to_dict` under
    ``options``; :meth:`~activetissue.options.Options.from_dict` reads it back.
    """

    overlap: float = option(
        0.5,
        unit="R",
        help="Overlap (R) of the droplets' outer radii at the start.",
        check=_checks.non_negative,
    )
    duration: float = option(
        1000.0,
        unit="τ",
        help="Total simulated time (τ); a resumed run may be given a longer one.",
        check=_checks.positive,
    )
    measure_every: float = option(
        10.0,
        unit="τ",
        help="Interval (τ) between aspect-ratio measurements.",
        check=_checks.positive,
    )
    output_every: float | None = option(
        None,
        unit="τ",
        help="Interval (τ) between trajectory frames (default, or 0: 10 × ``measure_every``); "
        "rounded to a multiple of ``measure_every``, as is ``checkpoint_every``.",
        check=_unset_or_interval,
    )
    checkpoint_every: float = option(
        500.0, unit="τ", help="Interval (τ) between checkpoints.", check=_checks.positive
    )
    plateau_stop: bool = option(
        False,
        help="Stop once the fit has converged, τ_f and the amplitude are 3 bootstrap errors "
        "from zero and t >= ``plateau_factor`` × τ_f. The hull AR can level off before the "
        "pair has fused: at the ectoderm preset a 2 × 1,000-cell pair's AR settles from "
        "2.12 to about 2.0 within ~5,000 τ while the centres keep approaching "
        "(docs/reproduction.md), so check ``geometry`` before trusting a plateau stop.",
        check=_checks.flag,
    )
    plateau_factor: float = option(
        3.0,
        help="How many decay times τ_f to run before ``plateau_stop`` stops the run.",
        check=_checks.positive,
    )
    cells: int = option(
        1000, help="Number of cells of each droplet prepared on the fly.", check=_checks.whole(1)
    )
    droplet_seeds: tuple[int, int] = option(
        (1, 2), help="Seeds of the two droplets prepared on the fly.", check=_seeds
    )
    droplet_shape: str = option(
        "ball",
        help='How droplets prepared on the fly start: ``"ball"`` (default) carves each from '
        "a packing and lets its surface settle for 100 τ under ``parameters``; "
        "``\"cube\"`` is the paper's cube rounded under the reading's rounding parameters, "
        "which keeps a hull asphericity ~1.8× a ball's (activetissue.prepare_droplet). "
        "The summary's "
        "``setup.roundness`` says how round both droplets were.",
        check=_droplet_shape,
    )
    decay_start: str = option(
        "contact",
        help="Where the fitted exponential AR(t) = AR_∞ + A exp(−(t − t₀)/τ_f) starts: "
        '``"contact"`` (t₀ = 0, the paper\'s fit) or ``"onset"`` (t₀ when the excess AR − 1, '
        "smoothed over 1,000 τ, has fallen by a tenth: a pair whose AR holds while the neck "
        "forms and only then decays). Used by the final fit and by ``plateau_stop``.",
        check=_decay_start,
    )
    view_axis: int = option(
        2, help="Axis (0, 1, 2) the 2D projection looks along.", check=_view_axis
    )
    bootstrap: int = option(
        200, help="Block-bootstrap refits for the fit errors.", check=_checks.whole(0)
    )
    surface_tension: float | None = option(
        None,
        unit="K",
        help="The model's surface tension γ_sim at these parameters (K), for the rescaled "
        "time, e.g. from `activetissue tension`; unset: the one the preset records (its "
        "surface_tension table), else no rescaled time.",
        check=_checks.optional(_checks.positive),
    )
    surface_tension_error: float | None = option(
        None,
        unit="K",
        help="Standard error of ``surface_tension`` (K); unset: 0, or the preset's.",
        check=_checks.optional(_checks.non_negative),
    )
    tension_ratio: float | None = option(
        None,
        help="A fixed γ_exp/γ_sim for the rescaled time, in place of the model's own γ "
        "(23: the paper's, with its own model's tension); unset: γ_exp over the model's "
        "γ_sim (``surface_tension``).",
        check=_checks.optional(_checks.positive),
    )
    radius_ratio: float = option(
        2.0,
        help="R_exp/R_sim of the aggregates, used with ``tension_ratio`` (paper: 2); with "
        "the model's γ the ratio is the paper's 160 µm over the droplets' own radius.",
        check=_checks.positive,
    )
    length_unit_um: float | None = model_unit("µm")
    time_unit_s: float | None = model_unit("s")
    force_unit_dyn: float | None = model_unit("dyn")
    figures: bool = option(
        True,
        help="Draw start.png, end.png and aspect_ratio.png (about a second each).",
        check=_checks.flag,
    )

    def steps(self, dt: float) -> tuple[int, int, int, int]:
        """The intervals in steps of ``dt`` (τ): measure, frame, checkpoint, total.

        Frames and checkpoints fall on measurements: their intervals are rounded to a
        multiple of the measurement's, which is at least one step.
        """
        m = max(1, int(round(self.measure_every / dt)))
        o = m * max(1, int(round((self.output_every or 10 * self.measure_every) / (m * dt))))
        c = m * max(1, int(round(self.checkpoint_every / (m * dt))))
        return m, o, c, int(round(self.duration / dt))


ASSAY = Assay(
    name="fusion",
    command="fuse",
    options="activetissue.assays.fusion.options:FusionOptions",
    run="activetissue.assays.fusion:run_fusion",
    help="fusion of two droplets: aspect ratio over time and its decay time",
    description="Place two droplets so their outer radii overlap by `overlap` (R), run, "
    "and measure the aspect ratio of the 3D convex hull of the centres (and its 2D "
    "projection) every measure_every τ; fit AR(t) = AR_∞ + A exp(−(t − t₀)/τ_f) from "
    "decay_start and rescale τ_f to minutes by Young's relation. Long runs checkpoint; "
    "--resume continues.",
    files=("summary.json", "aspect_ratio.csv", "trajectory.gsd", "checkpoint.npz"),
    summary=("decay_time", "rescaled_decay_time"),
    stage="fusion",
    inputs=(
        Input(
            "--droplets",
            "two droplet files (default: prepared on the fly)",
            counts=(0, 2),
            slots=2,
        ),
    ),
    resume=True,
)
