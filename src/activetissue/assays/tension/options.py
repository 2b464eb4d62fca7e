"""The slab tension's options: one frozen object from ``--set`` (or a call) to the summary.

Light on purpose (no numpy): ``activetissue tension --help`` lists these fields.
"""

from __future__ import annotations

import dataclasses

from activetissue import _checks
from activetissue.assays.registry import Assay, Flag
from activetissue.errors import UserError
from activetissue.options import Options, option


@dataclasses.dataclass(frozen=True)
class TensionOptions(Options):
    """The slab of :func:`~activetissue.assays.tension.run_tension` and how it is sampled.

    The run's identity (output folder, model parameters, ``dt``, ``seed``) is not an option:
    it is an argument of :func:`~activetissue.assays.tension.run_tension`.
    """

    cells: int = option(500, help="Number of cells in the slab.", check=_checks.whole(2))
    tiles: int = option(
        2,
        help="Box side over slab thickness (>= 2): the minimised cube is tiled tiles × tiles "
        "in x and y.",
        check=_checks.whole(2),
    )
    equilibrate: float = option(
        100.0, unit="τ", help="Time (τ) run before sampling.", check=_checks.non_negative
    )
    duration: float = option(
        500.0, unit="τ", help="Time (τ) over which the virial is sampled.", check=_checks.positive
    )
    sample_every: float = option(
        1.0, unit="τ", help="Time (τ) between samples.", check=_checks.positive
    )
    bins: int = option(
        40, help="Bins in z across the box for the profiles.", check=_checks.whole(1)
    )

    def samples(self, dt: float) -> tuple[int, int]:
        """Steps between samples and the number of samples at time step ``dt`` (τ).

        Raises
        ------
        UserError
            Fewer than 20 samples (the error comes from 10 blocks of them).
        """
        every = max(1, round(self.sample_every / dt))
        n_samples = int(round(self.duration / dt)) // every
        if n_samples < 20:
            raise UserError(
                f"duration: {self.duration} τ gives {n_samples} samples every "
                f"{self.sample_every} τ (need 20)"
            )
        return every, n_samples


ASSAY = Assay(
    name="tension",
    command="tension",
    options="activetissue.assays.tension.options:TensionOptions",
    run="activetissue.assays.tension:run_tension",
    help="surface tension of a slab of tissue by the virial (no plates, no fit)",
    description="A minimised packing at packing fraction 1 is cut along z and tiled in x and "
    "y into a slab periodic in x and y with two free surfaces; the tissue runs equilibrate "
    "τ, then the virial of every pair force (contacts and active pulls) is sampled every "
    "sample_every τ for duration τ, and γ = <2 W_zz − W_xx − W_yy>/(4A) (K; dyn/cm by the "
    "preset's units), its error by 10 blocks in time. Writes summary.json, profile.csv "
    "(density and P_N − P_T across the slab), tension.csv (γ per sample) and tension.png.",
    files=("summary.json", "profile.csv", "tension.csv", "tension.png"),
    summary=("surface_tension",),
    stage="tension",
    flags=(Flag("--cells", "cells", int, "cells in the slab (default 500; or --set cells=)"),),
)
