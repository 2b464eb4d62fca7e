"""The settings of ``activetissue analyze`` as one typed object.

:class:`AnalysisOptions` is what :func:`activetissue.pipelines.analyze.analyze_path` takes,
what ``activetissue analyze --set KEY=VALUE`` builds, what its ``--help`` lists and what
``summary.json`` records under ``options`` (read back with
:meth:`~activetissue.options.Options.from_dict`). This module imports no array library, so
``--help`` stays fast.

Its fields are checked by the shared validators of :mod:`activetissue._checks` and
:mod:`activetissue.options` (quantities with units).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from activetissue import _checks
from activetissue.analysis.glassy_options import DIFFUSIVE_WINDOW, ESTIMATORS, GlassyOptions
from activetissue.errors import UserError
from activetissue.options import Options, option, quantity, quantity_text, unit_name

MIN_TRACK_LENGTH = 10
"""Default shortest track kept, in frames: ``activetissue.io.tracks.DEFAULT_MIN_TRACK_LENGTH``,
stated here without importing pandas (a test checks that they agree)."""
_GLASSY = GlassyOptions()
"""The measurement's defaults, which the command line's shares."""
DUPLICATES = ("error", "first", "mean")
"""What to do with two rows for the same track and frame (as ``read_tracks`` takes it)."""


def _fraction(name: str, value: Any) -> float:
    value = _checks.non_negative(name, value)
    if not 0 < value <= 1:
        raise UserError(f"{name}: {value} out of range (must be in (0, 1])")
    return value


def _formats(name: str, value: Any) -> tuple[str, ...]:
    if isinstance(value, str):  # "png,svg", or "[png,svg]" typed without quotes
        value = value.strip("[]").replace('"', "").replace("'", "")
    return _checks.figure_formats(name, value)


@dataclasses.dataclass(frozen=True)
class AnalysisOptions(Options):
    """How a trajectory or a track table is read and analysed (``activetissue analyze``).

    Each field is declared with its unit, default and description (``--help`` lists them).
    The ``diffusive_*`` fields are those of
    :class:`~activetissue.analysis.dynamics.DiffusiveWindow` (:meth:`diffusive_window`).
    Values given with a unit (``skip="10min"``) are kept as given: a bare number is in the
    file's unit, known only once the file is read.
    """

    frame_interval: str | float | None = option(
        None,
        help="Time between frames of a track table, e.g. 2min (a bare number is in the "
        "file's time unit); a GSD trajectory carries its times (if given, it must agree); "
        "unset: the file's, else frames.",
        check=_checks.optional(quantity_text("time")),
    )
    length_unit: str | None = option(
        None,
        help="Unit of the track positions, e.g. um; unset: the file's, else px "
        "(a simulation is in R).",
        check=_checks.optional(unit_name("length")),
    )
    radius: str | float | None = option(
        None,
        help="Mean cell radius R, e.g. 8um (a bare number is in the positions' unit), "
        "needed for tau* and the caging events; unset: 1 R for simulations, none for tracks.",
        check=_checks.optional(quantity_text("length")),
    )
    skip: str | float | None = option(
        None,
        help="Time discarded at the start, e.g. 20 or 10min (τ for simulations, else the "
        "tracks' time unit); unset: the paper's 20 τ transient for simulations, 0 for tracks.",
        check=_checks.optional(quantity_text("time", allow_zero=True)),
    )
    min_track_length: int = option(
        MIN_TRACK_LENGTH,
        help="Shortest track kept, in detected frames after skipping (the number dropped "
        "is reported).",
        check=_checks.whole(0),
    )
    min_lag: str | float | None = option(
        None,
        help="Smallest lag for the peak of α₂ (t_c), e.g. 6min, to skip short-lag "
        "artefacts (the tracks' time unit); unset: 0.",
        check=_checks.optional(quantity_text("time", allow_zero=True)),
    )
    max_lag: int | None = option(
        _GLASSY.max_lag,
        help="Largest lag of the MSD, in frames; unset: all.",
        check=_checks.optional(_checks.whole(1)),
    )
    formats: tuple[str, ...] = option(
        ("png",),
        help="Figure formats among png, svg, pdf (e.g. png,svg).",
        check=_formats,
    )
    remove_rotation: bool = option(
        _GLASSY.remove_rotation,
        help="Remove the rigid rotation (and the drift) of the droplet or explant before the MSD.",
        check=_checks.flag,
    )
    remove_drift: bool = option(
        _GLASSY.remove_drift,
        help="Remove the centre-of-mass drift before the MSD.",
        check=_checks.flag,
    )
    estimator: str = option(
        _GLASSY.estimator,
        help="Estimator of D and α: diffusive (a line through the MSD from the later of "
        "3 t_c and MSD = R² to a third of the tracks' length, or not resolved) or paper "
        "(the paper's window of the lags whose MSD ranks 80-90 %); the other is reported "
        "beside it.",
        check=_checks.one_of(ESTIMATORS),
    )
    diffusive_min_lag_tc: float = option(
        DIFFUSIVE_WINDOW["min_lag_tc"],
        unit="t_c",
        help="The diffusive window starts at least this many crossover times in.",
        check=_checks.non_negative,
    )
    diffusive_min_msd: float = option(
        DIFFUSIVE_WINDOW["min_msd"],
        unit="R²",
        help="... and where the MSD has reached this many squared cell radii (needs the radius).",
        check=_checks.non_negative,
    )
    diffusive_max_lag_fraction: float = option(
        DIFFUSIVE_WINDOW["max_lag_fraction"],
        help="The diffusive window ends at this fraction of the longest lag.",
        check=lambda name, value: _fraction(name, value),
    )
    diffusive_max_lag_tc: float | None = option(
        DIFFUSIVE_WINDOW["max_lag_tc"],
        unit="t_c",
        help="... or at this many crossover times, if earlier (the same window in units of "
        "t_c for runs of different lengths); unset: no such bound.",
        check=_checks.optional(_checks.non_negative),
    )
    diffusive_max_msd_rg: float | None = option(
        DIFFUSIVE_WINDOW["max_msd_rg"],
        unit="R_g²",
        help="... or where the MSD reaches this many squared radii of gyration of the "
        "tracked cells, if earlier (the aggregate's size bends the MSD over); unset: no "
        "such bound.",
        check=_checks.optional(_checks.non_negative),
    )
    diffusive_min_span: float = option(
        DIFFUSIVE_WINDOW["min_span"],
        help="Fewest factor between the diffusive window's last and first lag; a shorter "
        "window leaves D not resolved.",
        check=_checks.non_negative,
    )
    n_bootstrap: int = option(
        _GLASSY.n_bootstrap,
        help="Bootstrap replicates over cells for the errors (0: no errors).",
        check=_checks.whole(0),
    )
    seed: int = option(_GLASSY.seed, help="Seed of the bootstrap.", check=_checks.whole(0))
    duplicates: str = option(
        "error",
        help="Two rows for the same track and frame: error, keep the first, or mean.",
        check=lambda name, value: _checks.choice(name, value, DUPLICATES),
    )
    drop_nan: bool = option(
        False, help="Drop rows of a track table with a missing position.", check=_checks.flag
    )
    g_r_max: float | None = option(
        None,
        unit="R",
        help="Largest distance of g(r), R (simulations); unset: 4 R.",
        check=_checks.optional(quantity("R")),
    )
    assume_pixels: bool = option(
        False,
        help="Analyse a track table that carries no units, and is given none, in px and "
        "frames (summary.json records it under input.units_assumed).",
        check=_checks.flag,
    )

    def diffusive_window(self) -> Any:
        """The ``diffusive_*`` fields as one
        :class:`~activetissue.analysis.dynamics.DiffusiveWindow`."""
        from activetissue.analysis.dynamics import DiffusiveWindow

        return DiffusiveWindow(
            **{key: getattr(self, f"diffusive_{key}") for key in DIFFUSIVE_WINDOW}
        )

    def check_together(self) -> None:
        try:
            self.diffusive_window()  # the window's own checks (e.g. max_lag_tc > min_lag_tc)
        except UserError as exc:
            raise UserError(f"diffusive_{exc}") from None
