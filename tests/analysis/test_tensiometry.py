"""Relaxation fit, Laplace's law, Hertz and unit conversions against hand calculations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from activetissue.analysis.relaxation import (
    FitFailed,
    fit_relaxation,
    integrated_autocorrelation_time,
)
from activetissue.analysis.tensiometry import (
    SimulationUnits,
    cap_radius,
    fit_hertz,
    force_to_dyn,
    hertz_force,
    propagate_error,
    surface_tension_contact,
    surface_tension_equatorial,
    young_from_contact_modulus,
)
from activetissue.errors import UserError


def _ar1(n: int, corr_samples: float, rng: np.random.Generator) -> np.ndarray:
    """Unit-variance AR(1) noise with correlation time ``corr_samples``."""
    a = math.exp(-1.0 / corr_samples)
    w = rng.normal(size=n) * math.sqrt(1 - a * a)
    e = np.empty(n)
    e[0] = rng.normal()
    for i in range(1, n):
        e[i] = a * e[i - 1] + w[i]
    return e


def test_fit_recovers_parameters_white_noise_coverage():
    # 60 noisy curves: the covariance errors must cover the truth about as often as a
    # Gaussian 1-sigma interval does (68 %), and every estimate lies within 4 sigma.
    rng = np.random.default_rng(1)
    t = np.linspace(0.0, 500.0, 800)
    hits_tau = hits_f = 0
    n = 60
    for _ in range(n):
        y = 1.45 + 2.0 * np.exp(-t / 98.0) + rng.normal(0.0, 0.3, t.size)
        f = fit_relaxation(t, y, bootstrap=0)
        assert f.converged, f.message
        assert abs(f.tau - 98.0) < 4 * f.tau_error
        assert abs(f.plateau - 1.45) < 4 * f.plateau_error
        hits_tau += abs(f.tau - 98.0) < f.tau_error
        hits_f += abs(f.plateau - 1.45) < f.plateau_error
    assert 0.5 < hits_tau / n < 0.85
    assert 0.5 < hits_f / n < 0.85


def test_block_bootstrap_covers_correlated_noise():
    # Correlated noise (correlation time 20 samples): covariance errors are far too small;
    # the block bootstrap's are realistic (measured: ~20 % below the true scatter). With the
    # covariance errors (7x too small) 3 sigma would cover the truth in ~1/3 of the curves.
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 500.0, 2000)
    cover2 = cover3 = 0
    ratio = []
    n = 12
    for k in range(n):
        y = 1.45 + 2.0 * np.exp(-t / 98.0) + 0.3 * _ar1(t.size, 20.0, rng)
        f = fit_relaxation(t, y, bootstrap=50, seed=k)
        assert f.bootstrap_errors is not None
        ratio.append(f.tau_error / f.covariance_errors[2])
        cover2 += abs(f.tau - 98.0) < 2 * f.tau_error
        cover3 += abs(f.tau - 98.0) < 3 * f.tau_error
    assert np.median(ratio) > 3.0
    assert cover2 >= 0.5 * n and cover3 >= 0.75 * n


def test_fit_window_and_t0():
    t = np.linspace(0.0, 60.0, 601)
    y = np.where(t < 10.0, 0.0, 3.0 + 5.0 * np.exp(-(t - 10.0) / 4.0))
    f = fit_relaxation(t, y, t0=10.0, bootstrap=0)
    assert f.converged
    assert f.tau == pytest.approx(4.0, rel=1e-6)
    assert f.amplitude == pytest.approx(5.0, rel=1e-6)
    assert f.plateau == pytest.approx(3.0, rel=1e-6)
    assert f.predict(np.array([10.0]))[0] == pytest.approx(8.0)


def test_fit_that_cannot_converge_says_so():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 10.0, 500)
    # Decay far slower than the window: the plateau is not reached.
    slow = fit_relaxation(t, 1.0 + np.exp(-t / 1000.0) + rng.normal(0, 1e-3, t.size),
                          bootstrap=0)  # fmt: skip
    assert not slow.converged and "plateau is not reached" in slow.message
    with pytest.raises(FitFailed, match="plateau"):
        slow.require()
    # Pure noise: no relaxation to fit.
    noise = fit_relaxation(t, rng.normal(0, 1.0, t.size), bootstrap=0)
    assert not noise.converged and noise.message
    # Too few points.
    few = fit_relaxation(t[:4], t[:4], bootstrap=0)
    assert not few.converged and "points" in few.message
    assert few.to_dict()["tau"] is None


def test_integrated_autocorrelation_time():
    rng = np.random.default_rng(0)
    assert integrated_autocorrelation_time(rng.normal(size=20000)) == pytest.approx(1.0, abs=0.1)
    # AR(1) with a = e^(-1/10): tau_int = (1 + a)/(1 - a) ≈ 19.0
    x = _ar1(100000, 10.0, rng)
    assert integrated_autocorrelation_time(x) == pytest.approx(19.0, rel=0.15)


def test_laplace_law_hand_values():
    # Paper's numbers: F = 1.45, R1 = 8.9, R2 = 10.1, R3 = 5.3 (simulation units):
    # gamma = 1.45 / (pi 5.3^2 (1/10.1 + 1/8.9)) = 0.077748...
    g = surface_tension_contact(1.45, 8.9, 10.1, 5.3)
    hand = 1.45 / (math.pi * 28.09 * (1 / 10.1 + 1 / 8.9))
    assert g == pytest.approx(hand, rel=1e-12)
    assert g == pytest.approx(0.07775, rel=1e-3)
    # In dyn/cm with the paper's units (3e-4 dyn / 8 um = 0.375 dyn/cm): 0.0292 dyn/cm.
    assert SimulationUnits().tension_dyn_per_cm_of(g) == pytest.approx(0.02916, rel=1e-3)
    # Modified law: R1 = 200 um, R2 = 150 um, F = 0.02 dyn:
    # pi R1^2 = 1.2566e-3 cm^2, 1/R2 - 1/R1 = 16.667 /cm -> gamma = 0.02/0.020944 = 0.9549 dyn/cm
    r1, r2 = 200e-4, 150e-4  # cm
    g2 = surface_tension_equatorial(0.02, r1, r2)
    assert g2 == pytest.approx(0.02 / (math.pi * r1**2 * (1 / r2 - 1 / r1)), rel=1e-12)
    assert g2 == pytest.approx(0.95493, rel=1e-4)  # dyn/cm
    with pytest.raises(UserError, match="R2"):
        surface_tension_equatorial(1.45, 8.9, 10.1)  # the paper's R2 > R1
    with pytest.raises(UserError, match="R3"):
        surface_tension_contact(1.0, 1.0, 1.0, -1.0)


def test_error_propagation_matches_analytic():
    # gamma = F/(pi R3^2 (1/R2 + 1/R1)): relative error from F and R3 only = sqrt(e_F^2 + 4 e_R3^2)
    vals = {"F_eq": 1.45, "R1": 8.9, "R2": 10.1, "R3": 5.3}
    errs = {"F_eq": 0.145, "R1": None, "R2": 0.0, "R3": 0.053}
    g = surface_tension_contact(**vals)
    e = propagate_error(surface_tension_contact, vals, errs)
    assert e / g == pytest.approx(math.sqrt(0.1**2 + 4 * 0.01**2), rel=1e-5)


def test_hertz_hand_values():
    # E* = 100 dyn/cm^2, R = 0.01 cm, d = 1e-3 cm: F = 4/3 * 100 * 0.1 * (1e-3)^1.5
    f = hertz_force(1e-3, 100.0, 0.01)
    assert f == pytest.approx(4 / 3 * 100 * 0.1 * 1e-3**1.5, rel=1e-12)
    # Two plates: each contact takes half the travel.
    assert hertz_force(2e-3, 100.0, 0.01, geometry="two_plates") == pytest.approx(f)
    assert young_from_contact_modulus(100.0, 0.5) == pytest.approx(75.0)
    # Fit recovers E from a synthetic loading curve with an unknown contact point.
    E, nu, R = 440.0, 0.5, 150e-4  # dyn/cm^2 (44 Pa), cm
    e_star = E / (1 - nu**2)
    d = np.linspace(0, 30e-4, 60)
    F = hertz_force(d - 2e-4, e_star, R, geometry="two_plates")
    fit = fit_hertz(d, F, R, poisson_ratio=nu)
    assert fit.converged
    assert fit.young_modulus == pytest.approx(E, rel=1e-4)
    assert fit.contact_offset == pytest.approx(2e-4, rel=1e-3)
    fit0 = fit_hertz(d, hertz_force(d, e_star, R, "sphere_on_plate"), R,
                     geometry="sphere_on_plate", fit_offset=False)  # fmt: skip
    assert fit0.young_modulus == pytest.approx(E, rel=1e-9)
    with pytest.raises(UserError, match="poisson"):
        young_from_contact_modulus(1.0, 0.7)


def test_unit_round_trips():
    u = SimulationUnits(8.0, 4.0, 3e-4)
    assert u.tension_dyn_per_cm == pytest.approx(0.375)
    assert u.time_min(98.0) == pytest.approx(6.5333, rel=1e-4)  # paper: 6.7 +- 1.0 min
    assert u.time_min(33500.0) == pytest.approx(2233.3, rel=1e-4)  # paper: 2250 min
    for x in (0.0, 1.0, 123.456):
        assert u.time_tau(u.time_min(x)) == pytest.approx(x)
        assert u.length_R_of(u.length_um_of(x)) == pytest.approx(x)
        assert u.force_sim_of(u.force_dyn_of(x)) == pytest.approx(x)
        assert u.tension_sim_of(u.tension_dyn_per_cm_of(x)) == pytest.approx(x)
    assert force_to_dyn(1.0, "uN") == pytest.approx(0.1)
    assert force_to_dyn(1.0, "N") == pytest.approx(1e5)
    assert np.allclose(force_to_dyn(np.array([1.0, 2.0]), "mg"), [0.980665, 1.96133])
    with pytest.raises(UserError, match="force_unit"):
        force_to_dyn(1.0, "kg")
    with pytest.raises(UserError, match="length_um"):
        SimulationUnits(length_um=-1.0)


def test_force_balance_of_plates():
    from activetissue.analysis.tensiometry import force_balance

    rng = np.random.default_rng(5)
    t = np.arange(2000) * 0.1
    top = 0.5 + 0.05 * rng.normal(size=t.size)
    balanced = force_balance(t, top, -0.5 + 0.05 * rng.normal(size=t.size), 50.0)
    assert balanced["balanced"] is True
    assert balanced["top"]["value"] == pytest.approx(0.5, abs=0.01)
    floating = force_balance(t, top, np.zeros_like(t), 50.0)  # the bottom plate carries nothing
    assert floating["balanced"] is False and floating["bottom"]["value"] == 0.0
    assert force_balance(t, top, -top, 199.5)["balanced"] is None  # too few samples


def test_cap_radius_of_a_cut_sphere():
    # The plane z = R - h cuts the sphere |r| = R in a circle of radius sqrt(R² - (R - h)²);
    # checked against points of the sphere that lie in a thin band about the plane.
    rng = np.random.default_rng(0)
    R, h = 9.0, 0.45
    u = rng.normal(size=(400_000, 3))
    u *= R / np.linalg.norm(u, axis=1)[:, None]
    band = np.abs(u[:, 2] - (R - h)) < 1e-3
    rho = np.hypot(u[band, 0], u[band, 1])
    assert cap_radius(R, h) == pytest.approx(rho.mean(), rel=1e-3)
    assert cap_radius(R, R) == pytest.approx(R)  # the equator
    assert cap_radius(R, h) == pytest.approx(math.sqrt(2 * R * h), rel=0.03)  # shallow cap
    with pytest.raises(UserError, match="depth"):
        cap_radius(R, 2.5 * R)
