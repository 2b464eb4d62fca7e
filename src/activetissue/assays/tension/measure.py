"""The tension assay's measurement: γ by Kirkwood–Buff from a
:class:`~activetissue.assays.tension.record.TensionRecord`, and the run's summary."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from activetissue.analysis.tensiometry import preset_units
from activetissue.analysis.tension import SlabTension, slab_tension
from activetissue.assays.tension.options import TensionOptions
from activetissue.assays.tension.record import TensionRecord


def measure_tension(
    record: TensionRecord, options: TensionOptions
) -> tuple[SlabTension, dict[str, Any]]:
    """γ = ⟨2 W_zz − W_xx − W_yy⟩ / (4 L²) with its error by 10 blocks in time
    (:func:`activetissue.analysis.tension.slab_tension`), and the summary: γ in K and
    dyn/cm, the slab (its thickness at the start and the end, the cells that left it), the
    run's seed, parameters and options.
    """
    side, h = record.side, record.thickness_initial
    result = slab_tension(
        record.contact, record.active, side * side, edges=record.edges, counts=record.counts
    )
    left = int(np.sum(np.abs(record.z_end) > 0.5 * h + 3.0))
    params = record.parameters
    units = preset_units(params)
    thickness = record.thickness
    summary: dict[str, Any] = {
        "protocol": "tension",
        "seed": record.seed,
        "parameters": record.run_parameters.to_dict(),
        **params.describe(),
        "cells": record.cells,
        "tiles": options.tiles,
        "box_length": side,
        "area": side * side,
        "slab_thickness": {"initial": h, "start": thickness[0], "end": thickness[-1], "unit": "R"},
        "cells_outside_slab": left,
        "equilibrate": options.equilibrate,
        "duration": options.duration,
        "sample_every": record.every * record.dt,
        "samples": len(record.times),
        "dt": record.dt,
        "surface_tension": units.quantity(
            result.value,
            result.error,
            "K",
            "dyn/cm",
            contact=result.contact,
            active=result.active,
            method="Kirkwood-Buff: <2 W_zz - W_xx - W_yy> / (4 A), 10 blocks in time",
        ),
        "units": dataclasses.asdict(units),
        "options": options.to_dict(),
        "wall_time_s": time.perf_counter() - record.started,
    }
    return result, summary
