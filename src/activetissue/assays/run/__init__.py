"""A plain run of the model from an initial GSD frame, with trajectory, checkpoints and
record (``activetissue run``).

The assay's steps: :mod:`~activetissue.assays.run.options` (``RunOptions``, a run
configuration, and ``read_config``, which reads one), :mod:`~activetissue.assays.run.setup`
(the simulation at its start), :mod:`~activetissue.assays.run.run` (``run_simulation`` and
``run_plain``), :mod:`~activetissue.assays.run.record` (``RunRecord`` and the files' names),
:mod:`~activetissue.assays.run.measure` (``measure_run``: the record as ``run.json`` holds
it) and :mod:`~activetissue.assays.run.write`. The names below load on first use.
"""

from __future__ import annotations

from activetissue._lazy import lazy_exports

_HOME = "activetissue.assays.run"
# name -> module that defines it
_EXPORTS = {
    "RunOptions": f"{_HOME}.options",
    "apply_overrides": f"{_HOME}.options",
    "config_from_dict": f"{_HOME}.options",
    "load_run_config": f"{_HOME}.options",
    "read_config": f"{_HOME}.options",
    "start_simulation": f"{_HOME}.setup",
    "CHECKPOINT": f"{_HOME}.record",
    "RECORD": f"{_HOME}.record",
    "TRAJECTORY": f"{_HOME}.record",
    "RunRecord": f"{_HOME}.record",
    "run_plain": f"{_HOME}.run",
    "run_simulation": f"{_HOME}.run",
    "measure_run": f"{_HOME}.measure",
    "run_line": f"{_HOME}.write",
    "write_record": f"{_HOME}.write",
}

# Names defined elsewhere that the single module this package replaces passed on: they still
# import, with a DeprecationWarning that names their home.
_DEPRECATED = {
    name: (home, name)
    for home, names in {
        "activetissue.errors": ("SimulationUnstable",),
        "activetissue.io.checkpoint": ("save_checkpoint",),
        "activetissue.io.jsonio": ("write_json",),
        "activetissue.io.trajectory": ("last_frame_step", "read_frame"),
        "activetissue.model.state": ("Tissue",),
        "activetissue.simulation": (
            "Checkpointer",
            "GSDWriter",
            "Progress",
            "Simulation",
            "resume_from_checkpoint",
        ),
    }.items()
    for name in names
}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS, _DEPRECATED)
