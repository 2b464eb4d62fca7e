"""Figures: labelled axes with units, window and t_c marked."""

import numpy as np

from activetissue.plots.dynamics import (
    plot_alpha2,
    plot_msd,
    plot_pair_correlation,
    pretty_unit,
)

LAG = np.arange(200.0) * 2.0
MSD = 6 * 0.2 * LAG + 1.0 - np.exp(-LAG / 4)


def test_msd_figure_has_units_guide_and_window():
    fig = plot_msd(LAG, MSD, time_unit="min", length_unit="um", window=(320.0, 360.0), D=0.2)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert ax.get_xlabel() == "lag time t (min)"
    assert ax.get_ylabel() == "MSD (µm²)"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "MSD" in labels and any("slope 1" in s for s in labels) and "α, D window" in labels
    guide = ax.get_lines()[1]
    np.testing.assert_allclose(guide.get_ydata(), 6 * 0.2 * LAG[1:])


def test_alpha2_figure_marks_t_c_and_excluded_lags():
    a2 = np.exp(-((np.log(LAG + 1) - 3) ** 2))
    fig = plot_alpha2(LAG, a2, time_unit="tau", t_c=20.0, min_lag=4.0)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "lag time t (τ)"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "t_c = 20 τ" in labels and any("excluded" in s for s in labels)


def test_pair_correlation_figure():
    r = np.linspace(0.05, 4, 80)
    fig = plot_pair_correlation(r, 1 + np.sin(3 * r) / r, length_unit="R")
    assert fig.axes[0].get_xlabel() == "r (R)"
    assert pretty_unit("um") == "µm" and pretty_unit("s") == "s"


def test_msd_window_mask_shades_each_run():
    mask = np.zeros(len(LAG), dtype=bool)
    mask[[50, 51, 52, 90, 120, 121]] = True
    fig = plot_msd(LAG, MSD, time_unit="min", length_unit="um", window=mask)
    ax = fig.axes[0]
    assert len(ax.patches) == 3  # runs 50–52, 90, 120–121
    flat = plot_msd(LAG, np.full(len(LAG), 0.8), time_unit="tau", length_unit="R")
    lo, hi = flat.axes[0].get_ylim()
    assert hi / lo >= 10  # a flat MSD still gets a decade, so the slope-1 guide shows
