"""Active-force draws: ξ moments, persistence windows and renewal rules."""

import numba
import numpy as np
import pytest
from scipy import stats

from activetissue.model.integrator import Engine
from activetissue.model.parameters import CHI3_MEAN, CHI3_SD, ModelParameters, xi_scale
from activetissue.model.random import draw_chi3, draw_uniforms, sincos_turn
from activetissue.model.state import Tissue


def test_uniforms_are_uniform_and_decorrelated():
    a = np.arange(200_000)
    u = draw_uniforms(7, a, np.zeros_like(a), 0, 0, 1)
    assert 0.0 < u.min() and u.max() < 1.0
    assert u.mean() == pytest.approx(0.5, abs=3e-3)
    assert u.var() == pytest.approx(1 / 12, rel=1e-2)
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 0.01
    v = draw_uniforms(7, a, np.zeros_like(a), 0, 0, 2)  # another stream of the same keys
    assert abs(np.corrcoef(u, v)[0, 1]) < 0.01
    w = draw_uniforms(8, a, np.zeros_like(a), 0, 0, 1)  # another seed
    assert abs(np.corrcoef(u, w)[0, 1]) < 0.01


@pytest.mark.parametrize(
    ("normalization", "mean", "var"),
    [
        ("unit_variance", CHI3_MEAN / CHI3_SD, 1.0),
        ("chi", CHI3_MEAN, 3.0 - CHI3_MEAN**2),
        ("unit_mean", 1.0, (3.0 - CHI3_MEAN**2) / CHI3_MEAN**2),
    ],
)
def test_xi_moments(normalization, mean, var):
    x = draw_chi3(3, np.arange(400_000), 0, 0) * xi_scale(normalization)
    se = np.sqrt(var / x.size)
    assert x.mean() == pytest.approx(mean, abs=5 * se)
    assert x.var() == pytest.approx(var, rel=0.01)
    # the fourth raw moment of χ₃ is 15 (E|g|⁴ for a 3-vector of unit normals)
    assert np.mean((x / xi_scale(normalization)) ** 4) == pytest.approx(15.0, rel=0.03)


def test_unit_variance_mean_matches_model_statement():
    assert CHI3_MEAN / CHI3_SD == pytest.approx(2.370, abs=1e-3)
    assert CHI3_MEAN == pytest.approx(1.596, abs=1e-3)


def _pair_sim(renewal, p_t=0.07, seed=4, n_pairs=400):
    # Isolated pairs held at a fixed distance: positions never change (dt·F applied but
    # we only use compute_forces), so each pair is in contact for the whole test.
    x = np.arange(n_pairs) * 10.0
    pos = np.concatenate(
        [np.column_stack([x, 0 * x, 0 * x]), np.column_stack([x, 0 * x + 1.5, 0 * x])]
    )
    radii = np.ones(2 * n_pairs)
    params = ModelParameters(
        active_force=0.88,
        persistence_time=p_t,
        renewal=renewal,
        active_scope="per_pair",
        xi_normalization="unit_variance",
    )
    return Engine(Tissue(pos, radii), params, dt=0.01, seed=seed)


def _draw_history(sim, steps):
    amps = []
    for _ in range(steps):
        sim.compute_forces()
        amps.append(sim.active_draws()["amplitude"])
        sim.step += 1  # time passes, cells stay: isolates the renewal rule
    return np.array(amps)


def test_deterministic_windows_constant_then_renewed():
    sim = _pair_sim("deterministic")
    amps = _draw_history(sim, 60)
    changes = np.diff(amps, axis=0) != 0
    window = 7  # round(0.07 / 0.01)
    for k in range(amps.shape[1]):
        steps = np.flatnonzero(changes[:, k]) + 1
        assert len(steps) >= 7
        # after the random first window every window lasts exactly 7 steps
        assert np.all(np.diff(steps) == window)
        assert 1 <= steps[0] <= window
    # the random phase spreads first renewals over the window
    firsts = [np.flatnonzero(changes[:, k])[0] + 1 for k in range(amps.shape[1])]
    assert len(set(firsts)) == window


def test_poisson_windows_are_geometric():
    sim = _pair_sim("poisson", p_t=0.05)
    amps = _draw_history(sim, 300)
    lengths = []
    for k in range(amps.shape[1]):
        steps = np.flatnonzero(np.diff(amps[:, k]) != 0) + 1
        lengths.extend(np.diff(steps))
    lengths = np.array(lengths)
    p = 0.01 / 0.05
    assert lengths.mean() == pytest.approx(1 / p, rel=0.05)
    assert lengths.var() == pytest.approx((1 - p) / p**2, rel=0.15)
    assert lengths.min() >= 1


def test_draws_independent_across_windows_and_pullers_balanced():
    sim = _pair_sim("deterministic", n_pairs=2000)
    amps = _draw_history(sim, 15)
    a0, a1 = np.abs(amps[0]), np.abs(amps[14])  # two windows apart for every pair
    assert abs(np.corrcoef(a0, a1)[0, 1]) < 0.07
    assert np.mean(amps[0] > 0) == pytest.approx(0.5, abs=0.04)
    # magnitudes are σ ξ with unit-variance ξ
    assert np.abs(amps[0]).mean() == pytest.approx(0.88 * 2.370, rel=0.03)


def test_new_contact_draws_fresh_values():
    pos = np.array([[0.0, 0, 0], [1.5, 0, 0]])
    params = ModelParameters(active_force=0.88, persistence_time=1.0, active_scope="per_pair")
    sim = Engine(Tissue(pos, np.ones(2)), params, seed=9)
    sim.compute_forces()
    first = sim.active_draws()["amplitude"].copy()
    sim.positions[1, 0] = 2.5  # break the contact
    sim.compute_forces()
    assert sim.active_draws()["amplitude"].size == 0
    sim.step += 1
    sim.positions[1, 0] = 1.5  # re-form within the same would-be window
    sim.compute_forces()
    again = sim.active_draws()
    assert again["birth"][0] == 1
    assert again["amplitude"][0] != first[0]


def test_per_cell_one_pull_per_cell_on_a_contact():
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, 7, size=(120, 3))
    params = ModelParameters(active_force=0.88, persistence_time=0.07, active_scope="per_cell")
    sim = Engine(Tissue(pos, np.ones(120)), params, seed=1)
    sim.compute_forces()
    draws = sim.active_draws()
    i, j = sim.contacts()
    neighbours = {k: set() for k in range(120)}
    for a, b in zip(i, j, strict=True):
        neighbours[a].add(b)
        neighbours[b].add(a)
    for cell, partner in enumerate(draws["partner"]):
        if neighbours[cell]:
            assert partner in neighbours[cell]
        else:
            assert partner == -1
    assert np.all(draws["amplitude"][draws["partner"] >= 0] > 0)


@numba.njit
def _turns(u):
    out = np.empty((u.shape[0], 2))
    for k in range(u.shape[0]):
        out[k, 0], out[k, 1] = sincos_turn(u[k])
    return out


def test_sincos_turn_is_accurate_on_the_whole_turn():
    # Against extended precision: within 3e-16 everywhere, quarter points included.
    u = np.concatenate(
        [
            np.random.default_rng(5).random(1_000_000),
            np.arange(9) / 8,
            np.nextafter(np.arange(1, 9) / 8, 0.0),
            np.nextafter(np.arange(8) / 8, 1.0),
        ]
    )
    got = _turns(u)
    two_pi = 2 * np.longdouble("3.14159265358979323846264338327950288")
    theta = two_pi * u.astype(np.longdouble)
    assert np.max(np.abs(got[:, 0] - np.cos(theta))) < 3e-16
    assert np.max(np.abs(got[:, 1] - np.sin(theta))) < 3e-16


def test_chi3_draws_follow_the_maxwell_distribution():
    # χ₃ is Maxwell with unit scale; a test of the whole distribution, not only moments.
    x = draw_chi3(11, np.arange(200_000), 0, 0)
    assert stats.kstest(x, stats.maxwell.cdf).pvalue > 1e-3
