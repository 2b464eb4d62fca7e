"""The measurements of a compression as its run ends: the stop, the plates, τ_r, R1–R3, γ.

The computations themselves are pure functions of the force curve and the plateau
geometry (:mod:`activetissue.analysis.compression`); here they are applied to a run's
:class:`~activetissue.assays.compression.record.CompressionRecord`, and what a reader should
know (unbalanced plates, a fit that did not converge) is logged.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any

import numpy as np

from activetissue.analysis.compression import compression_measurements
from activetissue.analysis.relaxation import RelaxationFit
from activetissue.analysis.tensiometry import SimulationUnits, force_balance
from activetissue.assays.compression.options import CompressionOptions
from activetissue.paper import compression_values

if TYPE_CHECKING:
    from activetissue.assays.compression.record import CompressionRecord
    from activetissue.assays.compression.setup import CompressionSetup

logger = logging.getLogger(__name__)
PAPER_COMPRESSION = compression_values()
"""The paper's simulated tensiometer (:func:`activetissue.paper.compression_values`)."""


def stop_time(record: CompressionRecord, plates: dict[str, Any]) -> float | None:
    """When both walls had reached their targets (τ); None if they never did."""
    reached = np.nonzero(
        (record.log[:, 0] <= plates["z_top_target"] + 1e-12)
        & (record.bottom_z >= plates["z_bottom_target"] - 1e-12)
    )[0]
    return float(record.time[int(reached[0])]) if len(reached) else None


def measure_compression(
    record: CompressionRecord,
    setup: CompressionSetup,
    options: CompressionOptions,
    units: SimulationUnits,
    t_stop: float | None,
    *,
    seed: int,
    quiet: bool = False,
) -> tuple[dict[str, Any], RelaxationFit | None]:
    """The summary's measurements of a complete run, and its single-exponential fit.

    The plates' force balance on the plateau (the hold's last ``geometry_window``), the
    cells touching each plate, then every measurement of
    :func:`~activetissue.analysis.compression.compression_measurements`. A run that failed
    or whose walls never reached their targets has none: ``({}, None)``.

    Parameters
    ----------
    record : CompressionRecord
        The run's force log and geometry samples.
    setup : CompressionSetup
        Its walls' targets and the droplet's initial z-radius.
    options : CompressionOptions
        The assay's options (hold, window, profile margin, fit delay, bootstrap).
    units : SimulationUnits
        For the physical values.
    t_stop : float or None
        When the walls stopped (τ), from :func:`stop_time`.
    seed : int
        Seed of the fit's bootstrap (the run's).
    quiet : bool
        Do not log the notes.
    """
    if t_stop is None or record.failure is not None:
        return {}, None
    time, log = record.time, record.log
    plateau_start = options.plateau_start(t_stop)
    balance = force_balance(time, log[:, 1], log[:, 2], plateau_start)
    geo = record.geometry.result(options.profile_margin)
    fields: dict[str, Any] = {
        "force_balance": balance,
        "plates": {
            "cells_touching_top": geo.get("contacts_top_mean"),
            "cells_touching_bottom": geo.get("contacts_bottom_mean"),
            "R3_top": geo.get("R3"),
            "R3_bottom": geo.get("R3_bottom"),
            "R3_paper": PAPER_COMPRESSION["R3"],
            "unit": "R",
        },
    }
    if balance["balanced"] is False and not quiet:
        d = balance["difference"]
        logger.warning(
            "compression: the plates' forces do not balance on the plateau: top %.3g, "
            "bottom %.3g K·R (difference %.3g ± %.2g)",
            balance["top"]["value"],
            balance["bottom"]["value"],
            d["value"],
            d["error"],
        )
    measured = compression_measurements(
        time,
        log[:, 1],
        log[:, 0],
        t_stop,
        geo,
        units,
        setup=setup.plates,
        fit_delay=options.fit_delay,
        bootstrap=options.bootstrap,
        seed=seed,
    )
    fit = measured.fit
    fields.update(measured.fields)
    if not fit.converged and not quiet:
        logger.warning("compression fit not converged: %s", fit.message)
    return fields, fit
