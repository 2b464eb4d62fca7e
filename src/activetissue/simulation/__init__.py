"""The run loop: a :class:`Simulation` advanced with actions, each on its own trigger.

:class:`Simulation` is the engine (:class:`activetissue.model.integrator.Engine`) with
``run(steps, actions)``, the one loop every assay, sweep point and study calls. Actions
(:mod:`~activetissue.simulation.actions`) write frames, save checkpoints, record frames
in memory, measure, or stop the run; :func:`resume_from_checkpoint` continues a run
bit-identically.
"""

from activetissue.simulation.actions import Action, Checkpointer, Every, GSDWriter, Recorder
from activetissue.simulation.loop import (
    Progress,
    Simulation,
    check_frames_reach,
    load_resumable,
    resume_from_checkpoint,
    run_loop,
)

__all__ = [
    "Action",
    "Checkpointer",
    "Every",
    "GSDWriter",
    "Progress",
    "Recorder",
    "Simulation",
    "check_frames_reach",
    "load_resumable",
    "resume_from_checkpoint",
    "run_loop",
]
