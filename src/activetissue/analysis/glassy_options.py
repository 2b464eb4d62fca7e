"""The settings of the glassy-dynamics measurement, each with its one default.

Light on purpose (no numpy): the command line's options (``activetissue analyze``) take their
defaults from here, and :class:`~activetissue.analysis.glassy.GlassyDynamics`,
:func:`~activetissue.analysis.glassy.analyze_tracks` and the diffusive window
(:class:`~activetissue.analysis.dynamics.DiffusiveWindow`) read them from here.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from activetissue import _checks
from activetissue.errors import UserError
from activetissue.options import Options, option

ESTIMATORS = ("diffusive", "paper")
"""Estimators of D and α: the diffusive window (default) and the paper's rank window."""
PAPER_WINDOW = (0.8, 0.9)
"""Rank fractions of the MSD values that make the paper's window for α and D."""
DIFFUSIVE_WINDOW = {
    "min_lag_tc": 3.0,
    "min_msd": 1.0,
    "max_lag_fraction": 1.0 / 3.0,
    "max_lag_tc": None,
    "max_msd_rg": 0.1,
    "min_span": 1.5,
}
"""The diffusive window's defaults (the fields of
:class:`~activetissue.analysis.dynamics.DiffusiveWindow`)."""


def _ranks(name: str, value: Any) -> tuple[float, float]:
    """Two rank fractions 0 <= low < high <= 1."""
    if isinstance(value, str) or not hasattr(value, "__len__") or len(value) != 2:
        raise UserError(f"{name}: expected two rank fractions, got {value!r}")
    low, high = (_checks.number(f"{name}[{i}]", v) for i, v in enumerate(value))
    if not 0.0 <= low < high <= 1.0:
        raise UserError(f"{name}: {value!r} must be two fractions 0 <= low < high <= 1")
    return (low, high)


def _workers(name: str, value: Any) -> int:
    """A thread count, or -1 for every core."""
    n = _checks.integer(name, value)
    if n == 0 or n < -1:
        raise UserError(f"{name}: {value!r} must be a positive thread count or -1 (all cores)")
    return n


@dataclasses.dataclass(frozen=True)
class GlassyOptions(Options):
    """How the glassy dynamics of a set of tracks is measured (lengths and times in the
    tracks' units)."""

    radius: float | None = option(
        None,
        help="Cell radius (the tracks' length unit), for τ* = D t_c / R² and the diffusive "
        "window's MSD = R² bound; unset: no τ*.",
        check=_checks.optional(_checks.positive),
    )
    min_lag: float = option(
        0.0,
        help="Shortest lag (the tracks' time unit) at which the crossover time t_c is looked "
        "for (a frame interval's noise can make α₂ peak at the first lag).",
        check=_checks.non_negative,
    )
    max_lag: int | None = option(
        None,
        help="Longest lag of the MSD, in frames; unset: all.",
        check=_checks.optional(_checks.whole(1)),
    )
    remove_drift: bool = option(
        True, help="Remove the centre-of-mass drift before the MSD.", check=_checks.flag
    )
    remove_rotation: bool = option(
        False,
        help="Remove the rigid rotation (and the drift) of the droplet or explant before the MSD.",
        check=_checks.flag,
    )
    n_bootstrap: int = option(
        200,
        help="Bootstrap replicates over cells for the errors (0: no errors).",
        check=_checks.whole(0),
    )
    seed: int = option(0, help="Seed of the bootstrap.", check=_checks.whole(0))
    estimator: str = option(
        "diffusive",
        help="Estimator of D and α: diffusive (a line through the MSD from the later of "
        "3 t_c and MSD = R² to a third of the tracks' length, or not resolved) or paper "
        "(the paper's window of the lags whose MSD ranks 80-90 %); the other is reported "
        "beside it.",
        check=_checks.one_of(ESTIMATORS),
    )
    window_ranks: tuple[float, float] = option(
        PAPER_WINDOW,
        help="Rank window of the paper's estimator of α and D (the MSD ranks 80-90 %).",
        check=_ranks,
    )
    known_t_c: float | None = option(
        None,
        help="A crossover time known from elsewhere (the tracks' time unit), for the "
        "diffusive window and τ* in place of the measured one (still reported as t_c).",
        check=_checks.optional(_checks.positive),
    )
    fft_workers: int = option(-1, help="Threads of the MSD's FFTs (-1: all cores).", check=_workers)
