"""The tensiometer's options: one frozen object from ``--set`` (or a call) to the summary.

Light on purpose (no numpy): ``activetissue compress --help`` lists these fields, and the
command line builds the object before anything heavy is imported. The sets of allowed
words that live with the model (the wall laws, the profile modes) are imported only when
a value is checked.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from activetissue import _checks
from activetissue.assays.registry import Assay, Input
from activetissue.errors import UserError
from activetissue.options import Options, model_unit, option

CLOSINGS = ("both", "top")
"""How the plates close: both towards the droplet's middle, or the top one only (paper)."""


def _fraction(name: str, value: Any) -> float:
    """0 < value < 1 (the strain)."""
    if not 0.0 < _checks.positive(name, value) < 1.0:
        raise UserError(f"{name}: {value} must be between 0 and 1")
    return float(value)


def _window(name: str, value: Any) -> float:
    """0 < value <= 1 (a fraction of the hold)."""
    if not 0.0 < _checks.positive(name, value) <= 1.0:
        raise UserError(f"{name}: {value} must be in (0, 1]")
    return float(value)


def _wall_law(name: str, value: Any) -> str:
    from activetissue.model.walls import WALL_LAWS

    return _checks.choice(name, value, WALL_LAWS)


def _profile_mode(name: str, value: Any) -> str:
    from activetissue.analysis.shape import PROFILE_MODES

    return _checks.choice(name, value, PROFILE_MODES)


@dataclasses.dataclass(frozen=True)
class CompressionOptions(Options):
    """A simulated tensiometer compression and how it is measured.

    Every field has its unit, a description and a validator
    (:meth:`~activetissue.options.Options.help_rows`, ``activetissue compress --help``).
    The run's identity (droplet, output folder, model parameters, ``dt``, ``seed``) is not
    an option: it is an argument of
    :func:`~activetissue.assays.compression.run_compression`.
    """

    wall_speed: float = option(
        1.0,
        unit="R/τ",
        help="Speed (R/τ) at which the gap between the walls closes: of the top wall alone, "
        "or half of it for each wall when both close.",
        check=_checks.positive,
    )
    closing: str = option(
        "both",
        help='``"both"`` (default): both walls close towards the middle of the droplet at '
        "``wall_speed``/2 each, so no net force pushes the droplet through the fixed "
        'background and at the plateau the two walls\' forces balance. ``"top"``: the '
        "paper's protocol, the bottom wall fixed just below the droplet and the top wall "
        "moving at ``wall_speed``; the droplet is then pushed down at F/N against the "
        "background until it rests on the bottom wall.",
        check=_checks.one_of(CLOSINGS),
    )
    strain: float = option(
        0.10,
        help="Compression as a fraction of the initial z-radius (0 < strain < 1).",
        check=_fraction,
    )
    hold_time: float = option(
        500.0, unit="τ", help="Time the walls are held after they stop (τ).", check=_checks.positive
    )
    wall_radius: float = option(
        0.5, unit="R", help="Radius R_w of the wall particles (R).", check=_checks.positive
    )
    wall_stiffness: float = option(
        1.0,
        unit="K·R",
        help="Stiffness k_w of the wall–cell contact (K·R).",
        check=_checks.positive,
    )
    wall_law: str = option(
        "inverse_cube",
        help='Force law of the wall–cell contact. One of ``"inverse_cube"``, ``"harmonic"``.',
        check=_wall_law,
    )
    wall_spacing: float | None = option(
        None,
        unit="R",
        help="Lattice spacing of the wall particles (R); default: area fraction 1.",
        check=_checks.optional(_checks.positive),
    )
    initial_gap: float = option(
        0.5,
        unit="R",
        help="Clearance (R) between the top wall and the highest cell at the start.",
        check=_checks.non_negative,
    )
    bottom_gap: float = option(
        0.05,
        unit="R",
        help="Clearance (R) between the bottom wall and the lowest cell at the start (kept "
        "small, see the module notes).",
        check=_checks.non_negative,
    )
    orient: bool = option(
        True,
        help="Turn the droplet onto its flattest bottom first (``rest_orientation``).",
        check=_checks.flag,
    )
    record_every: int = option(
        1, help="Steps between rows of force.csv (1: every step).", check=_checks.whole(1)
    )
    output_every: float = option(
        5.0,
        unit="τ",
        help="Interval (τ) between trajectory frames and geometry samples.",
        check=_checks.positive,
    )
    geometry_window: float = option(
        0.5,
        help="Fraction of the hold, at its end, over which R1–R3 are averaged.",
        check=_window,
    )
    fit_delay: float = option(
        0.0,
        unit="τ",
        help="Start the relaxation fit this long (τ) after the stop (default 0, the "
        "paper's). A few τ leave out the fast microscopic transient that follows a fast "
        "compression, which otherwise dominates a single-exponential fit.",
        check=_checks.non_negative,
    )
    profile_mode: str = option(
        "centres",
        help="Profile of the cell centres (paper) or of the cell surfaces. "
        'One of ``"centres"``, ``"envelope"``.',
        check=_profile_mode,
    )
    profile_bin: float = option(
        1.0, unit="R", help="z-bin width of the profile (R).", check=_checks.positive
    )
    profile_margin: float = option(
        0.5,
        unit="R",
        help="Margin (R) of the profile left out next to each contact layer.",
        check=_checks.non_negative,
    )
    sectors: int = option(8, help="Azimuthal sectors of the profile.", check=_checks.whole(1))
    bootstrap: int = option(
        200, help="Block-bootstrap refits for the relaxation fit's errors.", check=_checks.whole(0)
    )
    length_unit_um: float | None = model_unit("µm")
    time_unit_s: float | None = model_unit("s")
    force_unit_dyn: float | None = model_unit("dyn")

    def plateau_start(self, stop_time: float) -> float:
        """When the plateau's window opens (τ): the last ``geometry_window`` of the hold
        that starts at ``stop_time``. R1–R3 and the force balance are read from there on."""
        return float(stop_time) + (1.0 - self.geometry_window) * self.hold_time

    def check_together(self) -> None:
        """The hold's measuring window must hold at least one output frame."""
        if self.output_every > self.geometry_window * self.hold_time:
            raise UserError(
                f"output_every: {self.output_every:g} leaves no frame in the last "
                f"{self.geometry_window:g} of the hold to measure R1-R3 (must be <= "
                f"{self.geometry_window * self.hold_time:g})"
            )


ASSAY = Assay(
    name="compression",
    command="compress",
    options="activetissue.assays.compression.options:CompressionOptions",
    run="activetissue.assays.compression:run_compression",
    help="tissue surface tensiometer: compress a droplet between plates, fit the relaxation",
    description="Two lattice walls close on the droplet, the gap between them shrinking at "
    "wall_speed (R/τ): by default both walls move, each at half that speed, towards the "
    "droplet's middle (closing=both; closing=top is the paper's protocol, the top wall "
    "alone moving down onto a fixed bottom wall), until the droplet's z-extent is reduced "
    "by strain × its z-radius; they then hold for hold_time (τ). Writes force.csv (force "
    "in K·R), trajectory.gsd, summary.json (τ_r, F_eq, R1, R2, R3, surface tension, also "
    "in min, µm and dyn/cm) and force.png.",
    files=("summary.json", "force.csv", "trajectory.gsd", "force.png"),
    summary=("relaxation_time", "F_eq", "R1", "R2", "R3", "surface_tension"),
    stage="compression",
    inputs=(Input("--droplet", "droplet GSD file", required=True),),
)
