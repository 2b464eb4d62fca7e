"""Ctrl-C and SIGTERM during a run wait for the end of the chunk they arrive in, so the code
that catches them sees the engine's step, positions and records agree."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest

from activetissue.model import kernels
from activetissue.model.integrator import Engine
from activetissue.model.parameters import ModelParameters
from activetissue.simulation import Every, Simulation


def signal_after_kernel_call(monkeypatch, call: int, signum: int = signal.SIGINT) -> None:
    """Send ``signum`` from another thread as the ``call``-th kernel call returns: inside
    ``Engine.advance``, after the cells moved and before the engine counts the steps."""
    calls = 0

    def wrap(stepper):
        def run(*args):
            nonlocal calls
            result = stepper(*args)
            calls += 1
            if calls == call:
                sender = threading.Thread(target=os.kill, args=(os.getpid(), signum))
                sender.start()
                sender.join()
            return result

        return run

    runners = {fns[0] for fns in kernels.STEPPERS.values()}
    compiled_copy = kernels.compiled_copy

    def copy(kernel, args, choices):
        found = compiled_copy(kernel, args, choices)
        return wrap(found) if kernel in runners else found

    monkeypatch.setattr(kernels, "compiled_copy", copy)


def reference(tissue, steps: int) -> np.ndarray:
    sim = Engine(tissue, ModelParameters(), seed=4)
    sim.advance(steps)
    return sim.positions


def test_ctrl_c_during_the_kernel_is_raised_once_the_chunk_and_its_actions_are_done(
    small_droplet, monkeypatch
):
    sim = Simulation(small_droplet, ModelParameters(), seed=4)
    seen: list[int] = []
    signal_after_kernel_call(monkeypatch, 3)
    with pytest.raises(KeyboardInterrupt):
        sim.run(600, [Every(40, lambda s: seen.append(s.step))])
    assert 0 < sim.step < 600 and sim.step % 40 == 0
    assert seen[-1] == sim.step  # the action due at the chunk's end fired
    np.testing.assert_array_equal(sim.positions, reference(small_droplet, sim.step))
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_callers_handler_runs_after_the_chunk_and_the_run_goes_on(small_droplet, monkeypatch):
    sim = Simulation(small_droplet, ModelParameters(), seed=4)
    handled: list[int] = []

    def handler(signum, frame):
        handled.append(sim.step)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        signal_after_kernel_call(monkeypatch, 2, signal.SIGTERM)
        sim.run(300, [Every(50, lambda s: None)])
        assert signal.getsignal(signal.SIGTERM) is handler
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert sim.step == 300 and len(handled) == 1 and handled[0] % 50 == 0
    np.testing.assert_array_equal(sim.positions, reference(small_droplet, 300))


def test_a_signal_left_to_the_system_is_not_taken_over(small_droplet):
    previous = signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        seen = []
        Simulation(small_droplet, ModelParameters(), seed=4).run(
            20, [Every(10, lambda s: seen.append(signal.getsignal(signal.SIGTERM)))]
        )
        assert seen == [signal.SIG_IGN, signal.SIG_IGN]
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_a_long_run_without_actions_stops_soon_after_ctrl_c(small_droplet):
    sim = Simulation(small_droplet, ModelParameters(), seed=4)
    sim.run(10)  # compiled
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt):
            timer.start()  # in the block: wherever the signal lands, it is caught here
            sim.run(10_000_000)  # hours in one chunk: the loop cuts it into short ones
    finally:
        timer.cancel()
    assert sim.step < 10_000_000 and time.perf_counter() - start < 60
    np.testing.assert_array_equal(sim.positions, reference(small_droplet, sim.step))


def test_a_run_in_another_thread_holds_nothing(small_droplet):
    seen = []

    def work():
        Simulation(small_droplet, ModelParameters(), seed=4).run(
            10, [Every(10, lambda s: seen.append(signal.getsignal(signal.SIGINT)))]
        )

    thread = threading.Thread(target=work)
    thread.start()
    thread.join()
    assert seen == [signal.default_int_handler]
