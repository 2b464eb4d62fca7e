"""Parameter sweeps, phase diagrams, calibration and sensitivity analysis.

* :func:`run_sweep` — run a sweep file (:mod:`~activetissue.sweep.spec`) on dask.distributed
  into a crash-safe, resumable result store (:mod:`~activetissue.sweep.store`);
* :func:`phase_diagram` — colour maps of log10 D and φ with the paper's constraint regions,
  jamming line, unstable region and best-fit points (:mod:`~activetissue.sweep.phase`);
* :func:`calibrate` — (Γ, σ, p_t) and τ for a tissue from its tracks or measured D, t_c, φ
  (:mod:`~activetissue.sweep.calibrate`);
* :func:`sensitivity` — (∂O/∂x)(x/O) of D and φ (:mod:`~activetissue.sweep.sensitivity`).

The submodules are imported on first use, so importing this package is cheap. Import
:func:`calibrate` and :func:`sensitivity` from their modules
(``from activetissue.sweep.calibrate import calibrate``): once a submodule of the same name
has been imported, the package attribute is that module.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_EXPORTS = {
    "run_sweep": "activetissue.sweep.execute",
    "execute_spec": "activetissue.sweep.execute",
    "load_spec": "activetissue.sweep.spec",
    "read_store": "activetissue.sweep.store",
    "phase_diagram": "activetissue.sweep.phase",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'activetissue.sweep' has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
