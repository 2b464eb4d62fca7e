"""The one run loop: a :class:`Simulation` advanced with actions, each on its own trigger.

Every protocol (a plain run, droplet rounding, a sweep point, compression, fusion) is the
engine plus a few actions: write a GSD frame, save a checkpoint, record frames in memory,
measure something, decide to stop. The loop advances the engine straight to the next step
at which any action is due, so the compiled kernels run in long chunks and an action costs
nothing between its firings. ::

    import activetissue as at
    sim = at.Simulation(tissue, at.ModelParameters(), dt=0.01, seed=1)
    traj = sim.run(20_000, record_every=100)                 # frames in memory
    sim.run(50_000, [at.GSDWriter("run/trajectory.gsd", every=100)])
    if sim.stopped: ...                                        # an action ended it early

An action is any object with ``every`` (steps between firings, > 0), optionally ``phase``
(it fires at steps ≡ phase mod every; default 0), and ``__call__(sim) -> bool | None``;
returning True stops the run after this step (a stationarity test, a plateau).
``progress(t, total, status)`` (:data:`Progress`) is called after each chunk with the
time done and the total (τ) and a status: a short line, or named values.

Resume lives here too (:func:`resume_from_checkpoint`): a run continued from its
checkpoint is bit-identical to one never interrupted.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.errors import SimulationUnstable, UserError
from activetissue.io.checkpoint import load_checkpoint
from activetissue.io.trajectory import Trajectory, truncate_after_step
from activetissue.model.integrator import Engine
from activetissue.simulation.actions import Action, Recorder, check_period

Progress = Callable[[float, float, Any], None]
"""The one progress callback type: ``progress(done, total, status)``.

``done`` and ``total`` are in τ for a run (cell-steps for the reproduction, whose work is
counted that way); ``status`` is a short line of text (a plain run, the rounding) or a
mapping of named values shown beside the bar (``{"force": 1.2}`` from the compression,
``{"aspect_ratio": 2.1}`` from the fusion, the stage and its ETA from the reproduction).
:class:`activetissue.cli._common.ProgressBar` takes either.
"""


def load_resumable(
    checkpoint: str | Path,
    meta: dict[str, Any],
    ignore: Iterable[str] = ("steps",),
    section: str | None = None,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The state and settings of ``checkpoint``, if it was written with the settings ``meta``.

    Keys in ``ignore`` are not compared (a resumed run may be asked to go further); with
    ``section``, ``meta`` is compared with that table of the saved settings.

    Raises
    ------
    UserError
        No readable checkpoint, or one written with other settings (names the keys).
    """
    state, saved = load_checkpoint(Path(checkpoint))
    skip = set(ignore)
    table = saved.get(section, {}) if section is not None else saved
    a = {k: v for k, v in table.items() if k not in skip}
    b = {k: v for k, v in meta.items() if k not in skip}
    if a != b:
        diff = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
        raise UserError(f"--resume: checkpoint was written with other settings ({diff})")
    return state, saved


def resume_from_checkpoint(
    sim: Engine,
    checkpoint: str | Path,
    meta: dict[str, Any],
    trajectory: str | Path | None = None,
    ignore: Iterable[str] = ("steps",),
) -> dict[str, Any]:
    """Continue ``sim`` from ``checkpoint`` if it was written with the same settings.

    Frames of ``trajectory`` written after the checkpoint are dropped, to be written again.
    Returns what the checkpoint holds besides the engine's state (a protocol's own records).

    Raises
    ------
    UserError
        No readable checkpoint, or one written with other settings (names the keys).
    """
    state, _ = load_resumable(checkpoint, meta, ignore)
    extras = {k: state.pop(k) for k in list(state) if k not in sim.get_state()}
    sim.set_state(state)
    if trajectory is not None:
        truncate_after_step(trajectory, sim.step)
    return extras


def run_loop(
    sim: Engine,
    steps: int,
    actions: Sequence[Action] = (),
    *,
    progress: Progress | None = None,
    status: Callable[[], Any] | None = None,
    on_advance: Callable[[Any, int], None] | None = None,
) -> bool:
    """Advance ``sim`` by ``steps``, firing each action whenever ``sim.step`` is a multiple
    of its ``every`` (shifted by its ``phase``).

    Parameters
    ----------
    sim : Simulation
    steps : int
        Steps to run from ``sim.step``.
    actions : sequence of Action
        Fired in the order given, after the step at which they are due.
    progress : callable(t, total, status), optional
        After every chunk; times in τ from the start of this call's target.
    status : callable() -> str or dict, optional
        The status passed to ``progress`` (a line, or named values such as
        ``{"aspect_ratio": 2.1}``).
    on_advance : callable(result, first_step), optional
        Receives what the engine's ``advance`` returns for each chunk (the per-step wall
        forces of a tensiometer run) and the chunk's first step.

    Returns
    -------
    bool
        True if an action stopped the run early.

    Raises
    ------
    SimulationUnstable
        As the engine raises it; actions already fired keep what they wrote.
    """
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 0:
        raise UserError(f"steps: expected a whole number >= 0, got {steps!r}")
    for k, action in enumerate(actions):
        check_period(f"actions[{k}]", getattr(action, "every", None))
    end = sim.step + int(steps)
    total_t = end * sim.dt
    while sim.step < end:
        nxt = end
        for action in actions:
            every, phase = action.every, getattr(action, "phase", 0)
            nxt = min(nxt, phase + ((sim.step - phase) // every + 1) * every)
        first = sim.step
        result = sim.advance(nxt - sim.step)
        if on_advance is not None:
            on_advance(result, first)
        stop = False
        for action in actions:
            if (sim.step - getattr(action, "phase", 0)) % action.every == 0:
                stop = bool(action(sim)) or stop
        if progress is not None:
            progress(sim.time, total_t, status() if status else "")
        if stop:
            return True
    return False


class Simulation(Engine):
    """The engine (:class:`activetissue.model.integrator.Engine`) with the run loop.

    Parameters are the engine's: ``Simulation(tissue, parameters, dt=0.01, seed=0)``.

    Attributes
    ----------
    stopped : bool
        Whether the last :meth:`run` was ended early by an action.
    """

    stopped: bool = False

    def run(
        self,
        steps: int,
        actions: Sequence[Action] = (),
        *,
        record_every: int | None = None,
        progress: Progress | None = None,
        status: Callable[[], Any] | None = None,
        on_advance: Callable[[Any, int], None] | None = None,
    ) -> Trajectory | None:
        """Advance ``steps`` steps, firing ``actions``; return the recorded frames.

        Parameters
        ----------
        steps : int
            Steps of ``dt`` to run (``steps * dt`` τ).
        actions : sequence of Action
            :class:`~activetissue.simulation.GSDWriter`,
            :class:`~activetissue.simulation.Checkpointer`,
            :class:`~activetissue.simulation.Every`, ...; fired in the order given after
            the step at which they are due. One returning True ends the run
            (:attr:`stopped`).
        record_every : int, optional
            Keep the centres in memory every this many steps, and at the start: the
            returned :class:`~activetissue.io.trajectory.Trajectory` (``.to_tracks()``
            gives :class:`~activetissue.io.tracks.Tracks` in R and τ).
        progress : callable(t, total, status), optional
            After every chunk; times in τ.
        status : callable() -> str or dict, optional
            The status passed to ``progress``.
        on_advance : callable(result, first_step), optional
            Receives what the engine's ``advance`` returns for each chunk (the per-step
            wall forces of a tensiometer run) and the chunk's first step.

        Returns
        -------
        Trajectory or None
            None without ``record_every``.

        Raises
        ------
        SimulationUnstable
            With the frames recorded so far in ``partial["trajectory"]``.
        """
        recorder = Recorder(record_every) if record_every is not None else None
        every = [*actions, recorder] if recorder is not None else list(actions)
        params = {**self.parameters.describe(), "seed": self.seed, "dt": self.dt}
        if recorder is not None:
            recorder(self)
        self.stopped = False
        try:
            self.stopped = run_loop(
                self, steps, every, progress=progress, status=status, on_advance=on_advance
            )
        except SimulationUnstable as exc:
            if recorder is None:
                raise
            raise exc.with_partial(trajectory=recorder.trajectory(self.radii, params)) from None
        return None if recorder is None else recorder.trajectory(self.radii, params)
