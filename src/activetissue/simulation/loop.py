"""The one run loop: a :class:`Simulation` advanced with actions, each on its own trigger.

Every assay (a plain run, droplet rounding, a sweep point, compression, fusion) is the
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

Ctrl-C and SIGTERM wait for the end of a chunk (:class:`held_signals`): the engine is
called in chunks of about :data:`CHUNK_SECONDS`, and a signal that arrives during one is
handled (``KeyboardInterrupt``, or the command line's
:class:`~activetissue.errors.Terminated`) once the chunk is done and the actions due at its
last step have fired, so code that catches the interrupt (an assay saving its checkpoint)
sees the engine's step, positions and records agree.

Resume lives here too (:func:`resume_from_checkpoint`): a run continued from its
checkpoint is bit-identical to one never interrupted.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any

import numpy as np

from activetissue.errors import SimulationUnstable, UserError
from activetissue.io.checkpoint import load_checkpoint
from activetissue.io.trajectory import Trajectory, last_frame_step, truncate_after_step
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


CHUNK_SECONDS = 0.5
"""About how long the engine runs between two returns to the loop: a held Ctrl-C or
SIGTERM waits about this long (actions due sooner end a chunk sooner)."""
FIRST_CHUNK_CELL_STEPS = 1_000_000
"""The first chunk's length in cell-steps (a fraction of a second), before the loop has
timed the engine."""
HELD_SIGNALS = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM") if hasattr(signal, name)
)
"""The signals a run holds to the end of its chunk."""

_held: dict[str, Any] = {"depth": 0, "previous": {}, "pending": []}


def _hold(signum: int, frame: FrameType | None) -> None:
    """The handler while a run holds signals: remember the signal (once) for later."""
    if all(held != signum for held, _ in _held["pending"]):
        _held["pending"].append((signum, frame))


def handle_held_signals() -> None:
    """Run the handlers of the signals held since the last call, as they would have run.

    The run loop calls it after each chunk's actions; the handler of Ctrl-C raises
    ``KeyboardInterrupt`` here, the command line's SIGTERM handler
    :class:`~activetissue.errors.Terminated`. Only the main thread handles signals.
    """
    if threading.current_thread() is not threading.main_thread():
        return
    pending, previous = _held["pending"], _held["previous"]
    while pending:
        signum, frame = pending.pop(0)
        handler = previous.get(signum)
        if callable(handler):
            handler(signum, frame)


class held_signals:
    """A context in which Ctrl-C and SIGTERM wait for :func:`handle_held_signals`.

    On entry, each signal of :data:`HELD_SIGNALS` whose handler is a Python function
    (Python's own Ctrl-C handler, the command line's SIGTERM handler, a caller's) gets one
    that only notes its arrival; on exit the previous handlers are back (unless something
    set another meanwhile) and a signal still held is handled then. A signal left to the
    system (``SIG_DFL``, ``SIG_IGN``) keeps its disposition. Nested contexts hold once; in a
    thread other than the main one (where signals cannot be handled) it does nothing.
    """

    def __enter__(self) -> held_signals:
        self.active = threading.current_thread() is threading.main_thread()
        if not self.active:
            return self
        _held["depth"] += 1
        if _held["depth"] == 1:
            for signum in HELD_SIGNALS:
                handler = signal.getsignal(signum)
                if callable(handler) and handler is not _hold:
                    _held["previous"][signum] = handler
                    signal.signal(signum, _hold)
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if not self.active:
            return
        _held["depth"] -= 1
        if _held["depth"]:
            return
        try:
            for signum, handler in _held["previous"].items():
                if signal.getsignal(signum) is _hold:
                    signal.signal(signum, handler)
            # An interrupt already on its way out is the stop a held one asks for.
            if exc_type is None or not issubclass(exc_type, KeyboardInterrupt):
                handle_held_signals()
        finally:
            _held["pending"].clear()
            _held["previous"].clear()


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
        raise UserError(
            f"{checkpoint}: written with other settings ({diff})",
            hint="resume with the settings it was written with, or pass resume=False to start "
            "again",
            cli_hint="resume with the settings it was written with, or give --force in place "
            "of --resume to start again",
        )
    return state, saved


def check_frames_reach(trajectory: str | Path, step: int, every: int) -> None:
    """Refuse to resume at ``step`` a run whose ``trajectory`` (a frame every ``every``
    steps) stops short of it: the checkpoint is then another run's (one left by an earlier
    run in the folder), and the two would be joined into one.

    Raises
    ------
    UserError
        The trajectory is missing, or its last frame is before the last frame due by
        ``step``.
    """
    last = last_frame_step(trajectory)
    if last is not None and last >= step - step % int(every):
        return
    has = "no frames" if last is None else f"its last frame at step {last}"
    raise UserError(
        f"{trajectory}: {has}, but the checkpoint beside it is at step {step}: they are not "
        "one run",
        hint="pass resume=False to start the run again",
        cli_hint="give --force in place of --resume to start the run again",
    )


def resume_from_checkpoint(
    sim: Engine,
    checkpoint: str | Path,
    meta: dict[str, Any],
    trajectory: str | Path | None = None,
    ignore: Iterable[str] = ("steps",),
    *,
    every: int | None = None,
) -> dict[str, Any]:
    """Continue ``sim`` from ``checkpoint`` if it was written with the same settings.

    Frames of ``trajectory`` written after the checkpoint are dropped, to be written again;
    with ``every`` (its steps between frames), a trajectory that stops short of the
    checkpoint is refused (:func:`check_frames_reach`). Returns what the checkpoint holds
    besides the engine's state (an assay's own records).

    Raises
    ------
    UserError
        No readable checkpoint, one written with other settings (names the keys), or one
        past the trajectory's frames.
    """
    state, _ = load_resumable(checkpoint, meta, ignore)
    extras = {k: state.pop(k) for k in list(state) if k not in sim.get_state()}
    if trajectory is not None and every is not None:
        check_frames_reach(trajectory, int(state["step"]), every)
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
    KeyboardInterrupt
        On Ctrl-C (or SIGTERM, where its handler raises one), once the chunk it arrived in
        is done and the actions due at the chunk's end have fired: the engine's step and
        positions, and what the actions recorded, agree.
    """
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 0:
        raise UserError(f"steps: expected a whole number >= 0, got {steps!r}")
    for k, action in enumerate(actions):
        check_period(f"actions[{k}]", getattr(action, "every", None))
    end = sim.step + int(steps)
    total_t = end * sim.dt
    limit = max(1, FIRST_CHUNK_CELL_STEPS // max(1, sim.n_cells))
    with held_signals():
        while sim.step < end:
            nxt = end
            for action in actions:
                every, phase = action.every, getattr(action, "phase", 0)
                nxt = min(nxt, phase + ((sim.step - phase) // every + 1) * every)
            first = sim.step
            n = min(nxt - first, limit)
            start = time.perf_counter()
            result = sim.advance(n)
            limit = _next_limit(limit, n, time.perf_counter() - start)
            if on_advance is not None:
                on_advance(result, first)
            stop = False
            for action in actions:
                if (sim.step - getattr(action, "phase", 0)) % action.every == 0:
                    stop = bool(action(sim)) or stop
            if progress is not None:
                progress(sim.time, total_t, status() if status else "")
            handle_held_signals()
            if stop:
                return True
    return False


def _next_limit(limit: int, steps: int, seconds: float) -> int:
    """The next chunk's longest length: :data:`CHUNK_SECONDS` at the rate just timed.

    A chunk cut short by a due action times the engine's call overhead with few steps, so
    its rate is a lower bound: it may raise the limit, not lower it. A full chunk sets it,
    at least half the last one (one slow chunk, a compilation, does not shrink it to nothing).
    """
    timed = int(steps / seconds * CHUNK_SECONDS) if seconds > 0 else 2 * limit
    if steps < limit:
        return max(limit, timed)
    return max(1, limit // 2, timed)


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
        KeyboardInterrupt
            On Ctrl-C (or SIGTERM, where its handler raises one), once the chunk it arrived
            in is done and its actions have fired (:func:`run_loop`).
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
