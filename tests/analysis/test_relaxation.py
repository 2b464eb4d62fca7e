"""Relaxation fits: single and double exponentials, the AIC choice, the plateau criterion."""

from __future__ import annotations

import numpy as np
import pytest

from activetissue.analysis import tensiometry
from activetissue.analysis.relaxation import (
    analyze_relaxation,
    compare_models,
    fit_relaxation,
    fit_two_exponentials,
    plateau_check,
)


def ar1(n: int, phi: float, sigma: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    e = rng.normal(0, sigma, n)
    out = np.zeros(n)
    for i in range(1, n):
        out[i] = phi * out[i - 1] + e[i]
    return out


def test_old_imports_still_work_and_warn():
    with pytest.warns(DeprecationWarning, match="activetissue.analysis.relaxation.fit_relaxation"):
        assert tensiometry.fit_relaxation is fit_relaxation
    with pytest.warns(DeprecationWarning):
        assert tensiometry.RelaxationFit.__module__ == "activetissue.analysis.relaxation"
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        tensiometry.nothing  # noqa: B018


def test_two_exponentials_recovered_and_preferred():
    t = np.arange(0, 600, 0.2)
    y = 0.5 + 1.0 * np.exp(-t / 4.0) + 0.4 * np.exp(-t / 60.0) + ar1(len(t), 0.9, 0.004, 1)
    ana = analyze_relaxation(t, y, t0=0.0, bootstrap=20)
    d = ana.double
    assert d.converged, d.message
    assert d.tau_fast == pytest.approx(4.0, rel=0.15)
    assert d.tau_slow == pytest.approx(60.0, rel=0.15)
    assert d.plateau == pytest.approx(0.5, abs=0.02)
    assert ana.comparison.preferred == "double" and ana.comparison.delta_aic > 10
    assert ana.preferred is d
    # n_eff counts independent residuals: fewer than the samples for correlated noise
    assert ana.comparison.n_effective < ana.comparison.n_points
    assert ana.plateau.reached, ana.plateau.reason
    assert set(ana.to_dict()) == {"single", "double", "comparison", "plateau"}


def test_single_exponential_is_kept_when_enough():
    t = np.arange(0, 400, 0.2)
    y = 1.0 + 2.0 * np.exp(-t / 20.0) + ar1(len(t), 0.95, 0.01, 2)
    single = fit_relaxation(t, y, bootstrap=0)
    double = fit_two_exponentials(t, y)
    comp = compare_models(t, y, single, double)
    assert comp.preferred == "single", comp.reason
    assert single.tau == pytest.approx(20.0, rel=0.1)


def test_plateau_not_reached_on_a_truncated_record():
    t = np.arange(0, 50, 0.1)
    y = 1.0 + 2.0 * np.exp(-t / 40.0) + ar1(len(t), 0.5, 0.002, 3)
    fit = fit_relaxation(t, y, bootstrap=0, max_tau_factor=2.0)
    chk = plateau_check(t, y, fit)
    assert not chk.reached
    assert "remaining decay" in chk.reason and chk.remaining_fraction > 0.05
    assert not chk.drift_consistent_with_zero  # still falling over the last quarter
    assert "criterion" in chk.to_dict()


def test_plateau_check_without_a_fit_says_why():
    t = np.arange(100.0)
    chk = plateau_check(t, np.ones(100), None)
    assert not chk.reached and chk.reason == "no converged fit"
    assert chk.drift_consistent_with_zero


def test_two_exponentials_reject_indistinct_times():
    t = np.arange(0, 300, 0.5)
    y = 1.0 + np.exp(-t / 30.0) + ar1(len(t), 0.5, 0.003, 4)
    d = fit_two_exponentials(t, y)
    assert not d.converged and d.message
