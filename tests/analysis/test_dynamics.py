"""α(t), the paper's window estimators, D fits, α₂, t_c, τ*, bootstrap; the caged walker."""

import numpy as np
import pytest

from activetissue.analysis.dynamics import (
    bootstrap_over_cells,
    crossover_time,
    fit_diffusion,
    local_slope,
    non_gaussian_parameter,
    tau_star,
    window_estimates,
)
from activetissue.analysis.msd import mean_squared_displacement
from activetissue.errors import UserError

from .walkers import caged_alpha2, caged_walkers


def test_window_is_the_80_to_90_percent_msd_ranks():
    lag = np.arange(101.0)
    msd = 6 * 0.3 * lag
    est = window_estimates(lag, msd, 3)
    # 100 lags > 0 ranked by MSD; ranks 80–90 % are lags 81 … 90.
    assert (est.lag_min, est.lag_max) == (81.0, 90.0)
    assert est.window.sum() == 10
    assert est.alpha == pytest.approx(1.0, rel=1e-12)
    assert est.D == pytest.approx(0.3, rel=1e-12)


def test_window_estimates_of_a_power_law():
    lag = np.linspace(0, 50, 201)
    msd = 2.0 * lag**0.6
    est = window_estimates(lag, msd, 2)
    assert est.alpha == pytest.approx(0.6, rel=1e-3)
    t = lag[est.window]
    assert est.D == pytest.approx(np.mean(2.0 * 0.6 * t ** (-0.4)) / 4, rel=1e-3)
    with pytest.raises(UserError):
        window_estimates(lag, msd, 3, ranks=(0.9, 0.8))


def test_window_ranks_follow_msd_values_not_lag_order():
    lag = np.arange(11.0)
    msd = np.array([0, 1, 2, 3, 4, 5, 6, 7, 8, 10, 9.0])  # last two lags swapped in rank
    est = window_estimates(lag, msd, 3, ranks=(0.8, 0.9))
    assert np.flatnonzero(est.window).tolist() == [10]
    est = window_estimates(lag, msd, 3, ranks=(0.9, 1.0))
    assert np.flatnonzero(est.window).tolist() == [9]


def test_fit_diffusion_recovers_slope_and_intercept():
    lag = np.arange(0, 200.0)
    D, c, window = fit_diffusion(lag, 6 * 0.02 * lag + 0.5, 3)
    assert D == pytest.approx(0.02, rel=1e-10)
    assert c == pytest.approx(0.5, rel=1e-8)
    D, _, window = fit_diffusion(lag, 4 * 0.1 * lag, 2, lag_range=(10, 20))
    assert D == pytest.approx(0.1)
    assert window.sum() == 11


@pytest.mark.parametrize(("dim", "factor"), [(1, 3.0), (2, 2.0), (3, 5 / 3)])
def test_non_gaussian_parameter_normalisation(dim, factor):
    # Gaussian displacements: ⟨Δr⁴⟩ = (1 + 2/d) ⟨Δr²⟩² gives α₂ = 0.
    msd = np.array([0.0, 2.0, 3.0])
    a2 = non_gaussian_parameter(msd, factor * msd**2, dim)
    assert np.isnan(a2[0])
    np.testing.assert_allclose(a2[1:], 0.0, atol=1e-14)
    assert non_gaussian_parameter(np.array([1.0]), np.array([2 * factor]), dim)[0] == pytest.approx(
        1.0, rel=1e-12
    )


def test_crossover_time_respects_min_lag():
    lag = np.arange(30.0)
    a2 = np.exp(-((lag - 20) ** 2) / 20)
    a2[2] = 5.0  # short-lag artefact
    assert crossover_time(lag, a2) == 2.0
    assert crossover_time(lag, a2, min_lag=5.0) == 20.0
    assert np.isnan(crossover_time(lag, a2, min_lag=100.0))
    assert tau_star(0.22, 20.0, 8.0) == pytest.approx(0.22 * 20 / 64)


def test_local_slope_handles_zero_lag_and_nan():
    lag = np.arange(6.0)
    msd = lag**1.5
    msd[3] = np.nan
    a = local_slope(lag, msd)
    assert np.isnan(a[0]) and np.isnan(a[3])
    assert a[-1] == pytest.approx(1.5, rel=0.05)


def test_bootstrap_error_matches_scatter_between_samples():
    rng = np.random.default_rng(12)
    estimates, errors = [], []
    for _ in range(8):
        steps = rng.normal(0, np.sqrt(2 * 0.5), size=(40, 150, 3))
        res = mean_squared_displacement(np.cumsum(steps, axis=1), per_track=True)
        pt = res.per_track
        reps = bootstrap_over_cells(
            res.lag, pt.n_pairs, pt.sum2, pt.sum4, 3, n_bootstrap=100, seed=1, estimator="paper"
        )
        estimates.append(window_estimates(res.lag, res.msd, 3).D)
        errors.append(np.std(reps["D"], ddof=1))
        np.testing.assert_array_equal(reps["D"], reps["D_paper"])
        again = bootstrap_over_cells(
            res.lag, pt.n_pairs, pt.sum2, pt.sum4, 3, n_bootstrap=100, seed=1, estimator="paper"
        )
        np.testing.assert_array_equal(again["D"], reps["D"])  # seeded: reproducible
    scatter = np.std(estimates, ddof=1)
    assert 0.4 * scatter < np.mean(errors) < 2.5 * scatter
    assert np.mean(estimates) == pytest.approx(0.5, rel=0.15)


def test_caged_walker_plateau_and_alpha2_peak_at_the_crossover():
    cage, rate, jump = 0.1, 1e-3, 2.0
    pos, hops = caged_walkers(100, 2000, cage=cage, rate=rate, jump=jump, seed=1)
    assert len(hops) > 150
    res = mean_squared_displacement(pos, remove_drift=False)
    alpha = local_slope(res.lag, res.msd)
    # Caged: a plateau near 6·cage² with a slope well below 1, diffusive at long lags.
    assert res.msd[10] == pytest.approx(6 * cage**2 + rate * jump**2 * 10, rel=0.15)
    assert np.all(alpha[4:9] < 0.5)
    assert np.mean(alpha[150:300]) > 0.85
    # α₂ follows the analytic curve and peaks at t = 6 cage² / (rate ℓ²) = 15 frames.
    theory = caged_alpha2(res.lag, cage=cage, rate=rate, jump=jump)
    k = slice(8, 100)
    np.testing.assert_allclose(res.alpha2[k], theory[k], rtol=0.25)
    t_c = crossover_time(res.lag, res.alpha2, min_lag=2)
    assert 10 <= t_c <= 25
    D, _, _ = fit_diffusion(res.lag, res.msd, 3, lag_range=(50, 400))
    assert D == pytest.approx(rate * jump**2 / 6, rel=0.25)


def test_plateau_msd_is_not_resolved_and_gives_an_upper_bound():
    from activetissue.analysis.dynamics import resolution

    lag = np.arange(200.0)
    msd = 0.83 * (1 - np.exp(-lag / 0.5)) + 1e-6 * lag  # caged: a plateau, a tiny upturn
    est = window_estimates(lag, msd, 3)
    assert est.D > 0 and est.alpha < 0.1  # the paper's window reads the upturn
    res = resolution(lag, msd, est, t_c=50.0)
    assert not res.D and "plateau" in res.D_reason, res.D_reason
    assert res.D_upper_bound == pytest.approx(msd[-1] / (6 * lag[-1]))
    assert res.t_c  # t_c at a quarter of the data is a result


def test_negative_slope_and_late_alpha2_peak_are_not_resolved():
    from activetissue.analysis.dynamics import resolution

    lag = np.arange(100.0)
    msd = np.where(lag > 0, 1.0 - 1e-3 * lag, 0.0)  # shrinking: compaction, not diffusion
    est = window_estimates(lag, msd, 3)
    assert est.D < 0
    res = resolution(lag, msd, est, t_c=95.0)
    assert not res.D and "no positive" in res.D_reason
    assert not res.t_c and "end of the data" in res.t_c_reason
    assert res.t_c_lower_bound == 95.0 and not res.tau_star
    ok = resolution(lag, 6 * 0.1 * lag, window_estimates(lag, 6 * 0.1 * lag, 3), t_c=20.0)
    assert ok.D and ok.t_c and ok.tau_star


def test_summary_of_caged_tracks_never_reports_a_negative_d():
    from activetissue.analysis.glassy import analyze_tracks, format_summary
    from activetissue.io.tracks import Tracks

    rng = np.random.default_rng(4)
    n, t = 60, 300
    centres = rng.uniform(-20, 20, size=(n, 1, 3))
    pos = centres + 0.3 * rng.normal(size=(n, t, 3))  # jiggling in cages, no drift
    tracks = Tracks(pos, np.arange(t, dtype=float), np.arange(t), np.arange(n), 1.0, "tau", "R")
    result = analyze_tracks(tracks, radius=1.0, n_bootstrap=0)
    d = result.summary["D"]
    assert d["resolved"] is False and d["value"] is None and d["upper_bound"] > 0
    assert result.summary["alpha"]["value"] is None
    assert result.summary["tau_star"]["value"] is None
    assert "not resolved" in format_summary({"input": {}, **result.summary})


# -- the diffusive estimator ------------------------------------------------------------


def _estimates(pos, radius=0.5, window=None):
    from activetissue.analysis.dynamics import (
        diffusive_estimate,
        gyration_squared,
        paper_estimate,
    )

    res = mean_squared_displacement(pos, remove_drift=False)
    t_c = crossover_time(res.lag, res.alpha2)
    new = diffusive_estimate(
        res.lag, res.msd, t_c, 3, radius=radius, window=window, gyration2=gyration_squared(pos)
    )
    return new, paper_estimate(res.lag, res.msd, t_c, 3), t_c


def test_diffusive_estimate_recovers_the_d_of_caged_hopping():
    # Caged, then diffusive: a plateau of 6·0.15² R², hops of 1 R every 300 frames; the
    # long-time D is exactly rate·jump²/6 and the α₂ peak lies near 40 frames.
    rate, jump = 1 / 300, 1.0
    # Spread over a ball far larger than their paths: free space, an aggregate's R_g of 155.
    pos, _ = caged_walkers(400, 3000, cage=0.15, rate=rate, jump=jump, seed=1, ball=200.0)
    new, paper, t_c = _estimates(pos)
    assert 25 <= t_c <= 60
    assert new.resolved, new.reason
    assert new.D == pytest.approx(rate * jump**2 / 6, rel=0.05)
    # The window: beyond 3 t_c and MSD >= 1 R² (radius 0.5: 0.25), up to a third of the run.
    assert new.lag_min >= 3 * t_c and new.lag_max == pytest.approx(1000, abs=1)
    assert 0.85 < new.alpha < 1.02
    assert "least-squares line" in new.description and paper.estimator == "paper"


def test_diffusive_estimate_is_not_resolved_on_a_run_too_short():
    rate, jump = 1 / 300, 1.0
    pos, _ = caged_walkers(200, 240, cage=0.15, rate=rate, jump=jump, seed=2, ball=200.0)
    new, paper, _ = _estimates(pos)
    assert not new.resolved and "run too short" in new.reason, new.reason
    assert np.isnan(new.D) and new.upper_bound > rate * jump**2 / 6
    assert paper.resolved  # the paper's window gives a number on any run: a biased one


def test_diffusive_estimate_is_not_resolved_where_cells_stay_within_a_radius():
    pos, _ = caged_walkers(200, 1200, cage=0.15, rate=1 / 2000, jump=0.5, seed=3, ball=200.0)
    new, _, _ = _estimates(pos, radius=1.0)
    assert not new.resolved and "move less than 1 R" in new.reason, new.reason
    assert new.upper_bound > 0


def test_paper_window_loses_d_in_a_finite_aggregate_the_diffusive_window_keeps_it():
    """In a finite aggregate the paper's lags (0.8–0.9 T) reach the size plateau: its D
    falls with the run's length; the diffusive window stops at MSD = R_g²/10 and does not."""
    free = (1 / 25) * 0.5**2 / 6
    new, old = [], []
    for t in (3000, 9000):
        pos, _ = caged_walkers(300, t, cage=0.15, rate=1 / 25, jump=0.5, seed=4, ball=10.0)
        a, b, _ = _estimates(pos)
        new.append(a.D)
        old.append(b.D)
    assert new[1] == pytest.approx(new[0], rel=0.05)  # independent of the run's length
    assert new[1] == pytest.approx(free, rel=0.2)  # a ball of 10 jumps: close to free space
    assert old[1] < 0.8 * old[0] and old[1] < 0.7 * new[1]


def test_diffusive_window_checks_its_fields():
    from activetissue.analysis.dynamics import DiffusiveWindow

    for field, value in (("min_lag_tc", -1.0), ("max_lag_fraction", 1.5), ("min_span", 1.0)):
        with pytest.raises(UserError, match=field):
            DiffusiveWindow(**{field: value})
    with pytest.raises(UserError, match="max_lag_tc"):
        DiffusiveWindow(min_lag_tc=3.0, max_lag_tc=2.0)
    assert "t_c" in DiffusiveWindow().describe()
