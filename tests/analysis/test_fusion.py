"""Fusion measurements read from an aspect-ratio record."""

from __future__ import annotations

import numpy as np
import pytest


def test_excess_fall_times_read_a_delayed_decay():
    # AR = 2.2 until t_d, then 1 + 1.2 exp(-(t - t_d)/tau): the excess crosses a fraction f
    # of its start at t_d + tau ln(1/f) exactly; noise and the running mean shift it little.
    from activetissue.analysis.fusion import excess_fall_times

    t_d, tau = 10_000.0, 20_000.0
    t = np.arange(0.0, 60_000.0, 10.0)
    ar = np.where(t < t_d, 2.2, 1.0 + 1.2 * np.exp(-(t - t_d) / tau))
    ar = ar + np.random.default_rng(1).normal(0.0, 0.02, len(t))
    got = excess_fall_times(t, ar, smooth=1000.0)
    for name, fraction in (("onset", 0.9), ("half", 0.5), ("one_over_e", 1 / np.e)):
        assert got[name] == pytest.approx(t_d + tau * np.log(1 / fraction), abs=600.0), name
    # a record that ends before the excess halves says so
    short = excess_fall_times(t[t < 20_000], ar[t < 20_000])
    assert short["onset"] is not None and short["half"] is None and short["one_over_e"] is None
    # an AR that does not start above 1 gives nothing
    assert excess_fall_times(t, np.ones_like(t)) == dict.fromkeys(("onset", "half", "one_over_e"))


def test_excess_fall_times_of_a_record_shorter_than_the_smoothing():
    from activetissue.analysis.fusion import excess_fall_times

    t = np.arange(0.0, 20.5, 0.5)  # 41 points, smoothed over 1,000 τ: one mean of them all
    got = excess_fall_times(t, 2.0 - 0.02 * t)
    assert got == dict.fromkeys(("onset", "half", "one_over_e"))
