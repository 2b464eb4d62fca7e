"""Surface tension without plates: a periodic slab of tissue and the Kirkwood–Buff route.

The slab fills a periodic cube of side L between two free surfaces normal to z: its
thickness h = L / ``tiles`` at packing fraction 1, the rest of the box empty, so the cells
are periodic in x and y and meet no image across z (the gap is wider than any contact). It
is a minimised periodic packing (FIRE, no activity, Γ = 0, as for a droplet) cut along z
and tiled in x and y (:func:`prepare_slab`); then the tissue runs at the model's parameters for
``equilibrate`` τ and the virial of every pair force is sampled every ``sample_every`` τ
for ``duration`` τ. γ = ⟨2 W_zz − W_xx − W_yy⟩ / (4 L²) (:mod:`activetissue.analysis.tension`),
its error by 10 blocks in time, and the profiles of density and P_N − P_T across the slab,
in bins of z from the slab's middle (the circular mean of z, so a drifting slab is
followed).

This is the reference the tensiometer is checked against: no plates, no contact radius, no
fit. The one assumption is that the slab stays a slab (a thin one can break into a
cylinder or a droplet): the summary reports the slab's thickness at the start and the end
and the cells that left it.

The assay's steps: :mod:`~activetissue.assays.tension.options` (``TensionOptions``),
:mod:`~activetissue.assays.tension.setup` (the slab), :mod:`~activetissue.assays.tension.run`
(``run_tension``, and ``sample_slab``, which returns a ``TensionRecord``),
:mod:`~activetissue.assays.tension.measure` (``measure_tension``) and
:mod:`~activetissue.assays.tension.write`. The names below load on first use.
"""

from __future__ import annotations

from activetissue._lazy import lazy_exports

_HOME = "activetissue.assays.tension"
# name -> module that defines it
_EXPORTS = {
    "TensionOptions": f"{_HOME}.options",
    "GAP_MIN": f"{_HOME}.setup",
    "prepare_slab": f"{_HOME}.setup",
    "slab_coordinates": f"{_HOME}.setup",
    "TensionRecord": f"{_HOME}.record",
    "run_tension": f"{_HOME}.run",
    "sample_slab": f"{_HOME}.run",
    "measure_tension": f"{_HOME}.measure",
    "write_tension": f"{_HOME}.write",
}
# the single module this package replaces had these names
_DEPRECATED = {"write_outputs": (f"{_HOME}.write", "write_tension")}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS, _DEPRECATED)
