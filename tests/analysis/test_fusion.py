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


def _delayed_decay(seed: int, t_d: float = 10_000.0, tau: float = 6_000.0) -> tuple:
    # AR = 1.25 + 1.0 until t_d, then 1.25 + exp(-(t - t_d)/tau), with correlated noise
    # (a running mean of white noise over 200 τ) as a fusing pair's hull AR has
    t = np.arange(0.0, 50_000.0, 10.0)
    ar = 1.25 + np.where(t < t_d, 1.0, np.exp(-(t - t_d) / tau))
    white = np.random.default_rng(seed).normal(0.0, 0.05, len(t) + 19)
    return t, ar + np.convolve(white, np.ones(20) / 20, mode="valid")


def test_a_delayed_decay_is_an_exponential_from_its_onset():
    # The fit from contact cannot describe the hold before the decay: over three records
    # it lands well off the true τ_f (or gives up); from the onset every one recovers τ_f
    # and AR_∞ within their errors.
    from activetissue.analysis.fusion import decay_start_time, fit_fusion_decay

    tau = 6_000.0
    for seed in (1, 2, 3):
        t, ar = _delayed_decay(seed, tau=tau)
        onset = decay_start_time(t, ar, "onset")
        assert onset == pytest.approx(10_000.0 + tau * np.log(1 / 0.9), abs=500.0)
        fit = fit_fusion_decay(t, ar, decay_start="onset", bootstrap=50, seed=seed)
        assert fit.converged, fit.message
        assert fit.t0 == onset
        assert abs(fit.tau - tau) < 3 * fit.tau_error + 0.05 * tau, (fit.tau, fit.tau_error)
        assert abs(fit.plateau - 1.25) < 3 * fit.plateau_error + 0.01
        contact = fit_fusion_decay(t, ar, decay_start="contact", bootstrap=50, seed=seed)
        assert not contact.converged or abs(contact.tau - tau) > 0.2 * tau


def test_no_onset_in_the_record_gives_no_fusion_time():
    from activetissue.analysis.fusion import fit_fusion_decay

    t, ar = _delayed_decay(1)
    keep = t < 9_000.0  # ends during the hold
    fit = fit_fusion_decay(t[keep], ar[keep], decay_start="onset", bootstrap=0)
    assert not fit.converged and "no onset" in fit.message
    with pytest.raises(ValueError, match="decay_start"):
        fit_fusion_decay(t, ar, decay_start="neck")


def test_a_plateau_below_one_is_no_fusion_time():
    # AR ≥ 1 for every shape: a fit whose plateau lies below 1 has extrapolated the decay
    # past the record's end, however well it otherwise passes.
    from activetissue.analysis.fusion import fit_fusion_decay

    t = np.arange(0.0, 40_000.0, 10.0)
    noise = np.random.default_rng(4).normal(0.0, 0.01, len(t))
    below = fit_fusion_decay(t, 0.9 + 1.2 * np.exp(-t / 5_000.0) + noise, bootstrap=50)
    assert not below.converged and "below 1" in below.message, below.message
    above = fit_fusion_decay(t, 1.1 + 1.2 * np.exp(-t / 5_000.0) + noise, bootstrap=50)
    assert above.converged, above.message


def test_the_plateau_stop_counts_decay_times_from_the_decay_start():
    from activetissue.analysis.fusion import plateau_reached

    t, ar = _delayed_decay(2, tau=3_000.0)
    rows = np.column_stack([t, ar])
    # the record ends 4 τ_f past the onset (≈ 10,300 τ), at 7.4 τ_f of t: not yet 5
    keep = rows[:, 0] < 10_316.0 + 4 * 3_000.0
    assert not plateau_reached(rows[keep], 5.0, decay_start="onset")
    assert plateau_reached(rows, 5.0, decay_start="onset")
