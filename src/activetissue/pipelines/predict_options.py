"""The settings of ``activetissue predict`` as one typed object.

:class:`PredictOptions` is what :func:`activetissue.pipelines.predict.predict` takes, what
``activetissue predict --set KEY=VALUE`` builds, what its ``--help`` lists and what
``prediction.json`` records under ``options``. Sizes left unset are those of ``size``
(:data:`SIZES`): ``quick`` runs in minutes on one core and shows the chain working, at
droplet sizes and times far below the paper's; ``full`` is the paper's. This module imports
no array library, so ``--help`` stays fast.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from activetissue import _checks
from activetissue.options import Options, option

SIZES: dict[str, dict[str, Any]] = {
    "quick": {
        "seeds": 2,
        "tension_cells": 500,
        "tension_equilibrate": 100.0,
        "tension_duration": 400.0,
        "compression_cells": 500,
        "hold_time": 500.0,
        "fusion_cells": 150,
        "fusion_duration": 2000.0,
        "fusion_seeds": 1,
        "measure_every": 10.0,
    },
    "full": {
        "seeds": 3,
        "tension_cells": 1000,
        "tension_equilibrate": 100.0,
        "tension_duration": 1000.0,
        "compression_cells": 1000,
        "hold_time": 3000.0,
        "fusion_cells": 1000,
        "fusion_duration": 50000.0,
        "fusion_seeds": 2,
        "measure_every": 10.0,
    },
}
"""Each size's runs: the slab (cells, τ equilibrated, τ sampled), the tensiometer (cells,
hold in τ, ``seeds`` droplets) and the fusion (cells per droplet, τ, pairs, τ between
measurements). ``full`` is the paper's: 1,000-cell droplets, a hold long enough for the
force to level off (3,000 τ; the paper held 500 τ), 2 × 1,000 cells fused for up to
50,000 τ, stopping at the plateau."""

TENSION_SOURCES = ("slab", "preset", "paper")
"""Where fusion's rescaling to minutes takes the model's surface tension from."""
UNIT_ERRORS = ("propagate", "sample")
"""How the units' errors enter a physical prediction."""


def _size_field(name: str, unit: str, text: str, check: Any) -> Any:
    return option(
        None,
        unit=unit,
        help=f"{text}; unset: the size's (quick {SIZES['quick'][name]:g}, full "
        f"{SIZES['full'][name]:g}).",
        check=_checks.optional(check),
    )


@dataclasses.dataclass(frozen=True)
class PredictOptions(Options):
    """What ``predict`` runs at a preset's point, and how it converts and compares.

    The preset, the output folder, ``dt``, ``seed`` and the experiment are not options: they
    are arguments of :func:`~activetissue.pipelines.predict.predict`.
    """

    size: str = option(
        "quick",
        help='``"quick"``: minutes on one core, droplets and times far below the paper\'s '
        '(the numbers show the chain, not the paper\'s predictions); ``"full"``: the '
        "paper's sizes (hours; the fusion days on one core).",
        check=_checks.one_of(tuple(SIZES)),
    )
    seeds: int | None = _size_field(
        "seeds", "", "Tensiometer droplets (seeds), each compressed once", _checks.whole(1)
    )
    tension_cells: int | None = _size_field(
        "tension_cells", "", "Cells of the slab whose virial gives γ", _checks.whole(8)
    )
    tension_equilibrate: float | None = _size_field(
        "tension_equilibrate", "τ", "Time (τ) the slab runs before it is sampled", _checks.positive
    )
    tension_duration: float | None = _size_field(
        "tension_duration",
        "τ",
        "Time (τ) over which the slab's virial is sampled",
        _checks.positive,
    )
    compression_cells: int | None = _size_field(
        "compression_cells", "", "Cells of each tensiometer droplet", _checks.whole(20)
    )
    hold_time: float | None = _size_field(
        "hold_time", "τ", "Time (τ) the tensiometer's plates are held", _checks.positive
    )
    fusion_cells: int | None = _size_field(
        "fusion_cells", "", "Cells of each droplet of a fusing pair", _checks.whole(20)
    )
    fusion_duration: float | None = _size_field(
        "fusion_duration", "τ", "Longest fusion (τ); it stops at its plateau", _checks.positive
    )
    fusion_seeds: int | None = _size_field(
        "fusion_seeds", "", "Fusing pairs (seeds)", _checks.whole(1)
    )
    measure_every: float | None = _size_field(
        "measure_every", "τ", "Interval (τ) between a fusion's aspect-ratio measurements",
        _checks.positive,
    )  # fmt: skip
    fusion_decay_start: str = option(
        "contact",
        help="Where the fusion's exponential starts: ``\"contact\"`` (the paper's fit from "
        't = 0) or ``"onset"`` (from when the AR\'s excess has fallen by a tenth: a pair '
        "that holds while its neck forms and only then decays); FusionOptions.decay_start.",
        check=_checks.one_of(("contact", "onset")),
    )
    droplet_shape: str = option(
        "ball",
        help='How the droplets start: ``"ball"`` (round, carved from a packing and settled '
        'under the preset) or ``"cube"`` (the paper\'s rounded cube, rougher).',
        check=_checks.one_of(("ball", "cube")),
    )
    tension: str = option(
        "slab",
        help="The model's surface tension behind fusion's minutes (Young's relation): "
        '``"slab"`` measures it (the slab runs); ``"preset"`` takes the one the preset '
        'records (no slab run); ``"paper"`` uses the paper\'s fixed γ_exp/γ_sim = 23 and '
        "R_exp/R_sim = 2, which belong to the paper's model, not this one.",
        check=_checks.one_of(TENSION_SOURCES),
    )
    unit_errors: str = option(
        "propagate",
        help='How the preset\'s unit errors enter: ``"propagate"`` (first order: relative '
        'errors in quadrature with their powers) or ``"sample"`` (Monte Carlo of log-normal '
        "units: the error is half the 68 % interval, which is also reported).",
        check=_checks.one_of(UNIT_ERRORS),
    )
    bootstrap: int = option(
        50, help="Block-bootstrap refits of each relaxation fit.", check=_checks.whole(0)
    )

    def sizes(self) -> dict[str, Any]:
        """Every size, the unset ones from :data:`SIZES` of ``size``."""
        base = SIZES[self.size]
        return {k: base[k] if getattr(self, k) is None else getattr(self, k) for k in base}
