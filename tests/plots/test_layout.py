"""Every figure of ``activetissue.plots`` reads well: nothing clipped, no tick labels overlap.

Each drawing function is rendered on small synthetic data, in the cases that went wrong
before: log axes spanning less than two decades (minor ticks labelled ``2×10⁰3×10⁰``), and
long titles (a "not resolved" reason) wider than the figure.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from matplotlib.figure import Figure

from activetissue.analysis.glassy import GlassyDynamics
from activetissue.analysis.shape import hull_aspect_ratio, mask_aspect_ratio
from activetissue.analysis.tensiometry import fit_relaxation
from activetissue.io.tracks import Tracks
from activetissue.plots import assays, dynamics, report, tracking
from tests.plots.layout import layout_problems

MODULES = (dynamics, assays, report, tracking)
LONG = "D not resolved (< 0.015 R²/τ): no positive MSD slope in the window of the data"


def _lags(lo, hi, n=40):
    lag = np.concatenate([[0.0], np.geomspace(lo, hi, n)])
    return lag, 0.3 * lag**0.8 + 0.05 * (lag > 0)


def _tracks(n=30, frames=40, seed=0):
    rng = np.random.default_rng(seed)
    pos = np.cumsum(rng.normal(0, 0.3, size=(n, frames, 3)), axis=1)
    t = 2.0 * np.arange(frames)
    return Tracks(pos, t, np.arange(frames), np.arange(n), 2.0, "min", "um")


def _fit():
    t = np.linspace(0, 500, 51)
    ar = 1.1 + 0.9 * np.exp(-t / 120) + np.random.default_rng(1).normal(0, 0.01, t.size)
    return t, ar, fit_relaxation(t, ar, bootstrap=0)


def _force():
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 100.0, 0.05)
    f = np.where(t < 2, 10 * t, 1.5 + 18.5 * np.exp(-(t - 2) / 15.0)) + rng.normal(0, 1, t.size)
    return t, f, fit_relaxation(t, f, t0=2.0, bootstrap=0)


def _overlay_inputs():
    from skimage.draw import disk

    img = np.zeros((120, 200))
    img[disk((60, 80), 30)] = 1.0
    img[disk((60, 120), 30)] = 1.0
    h = mask_aspect_ratio(img > 0.5, pixel_size=2.0)
    return [img, img], [h, h]


def _two_droplets():
    rng = np.random.default_rng(2)
    shift = np.array([3.0, 0.0, 0.0])
    pts = np.concatenate([rng.normal(size=(200, 3)) - shift, rng.normal(size=(200, 3)) + shift])
    return pts, np.repeat([0, 1], 200)


def _glassy(which):
    gd = GlassyDynamics(radius=8.0).compute(_tracks())
    return gd.plot(which=which)


def _cases():
    lag_short, msd_short = _lags(2.0, 30.0)  # 1.2 decades: minor ticks labelled
    lag_mid, msd_mid = _lags(2.0, 78.0)  # 1.6 decades: 40 frames every 2 min
    lag_long, msd_long = _lags(0.1, 500.0)
    a2 = np.exp(-((np.log(lag_short + 1) - 2) ** 2))
    t, ar, fit = _fit()
    tf, f, ffit = _force()
    frames, hulls = _overlay_inputs()
    pts, labels = _two_droplets()
    r = np.linspace(0.05, 4, 80)
    proj = np.random.default_rng(3).random((64, 80))
    det = {"x": [5.0, 20.0, 40.0], "y": [5.0, 30.0, 20.0]}
    import pandas as pd

    trk = pd.DataFrame(
        {
            "particle": np.repeat([0, 1], 5),
            "frame": np.tile(np.arange(5), 2),
            "x": np.linspace(5, 50, 10),
            "y": np.linspace(5, 40, 10),
        }
    )
    curves = [{"lag": lag_mid, "msd": msd_mid, "alpha2": np.sin(lag_mid / 20), "label": "a"}]
    yield (
        "plot_msd short lags",
        lambda: dynamics.plot_msd(
            lag_short, msd_short, time_unit="min", length_unit="um", window=(10.0, 20.0)
        ),
    )
    yield (
        "plot_msd long title",
        lambda: dynamics.plot_msd(
            lag_mid, msd_mid, time_unit="tau", length_unit="R", window=(40.0, 60.0), title=LONG
        ),
    )
    yield (
        "plot_msd many decades",
        lambda: dynamics.plot_msd(lag_long, msd_long, time_unit="tau", length_unit="R", D=0.05),
    )
    yield (
        "plot_alpha2 short lags",
        lambda: dynamics.plot_alpha2(
            lag_short, a2, time_unit="min", t_c=8.0, min_lag=4.0, title="t_c not resolved: " + LONG
        ),
    )
    yield (
        "plot_alpha2 many decades",
        lambda: dynamics.plot_alpha2(
            lag_long, np.exp(-((np.log(lag_long + 1) - 2) ** 2)), time_unit="tau", t_c=7.0
        ),
    )
    yield (
        "plot_pair_correlation",
        lambda: dynamics.plot_pair_correlation(
            r, 1 + np.sin(3 * r) / r, length_unit="R", title="g(r)"
        ),
    )
    yield "plot_glassy_dynamics both", lambda: _glassy("both")
    yield "plot_glassy_dynamics msd", lambda: _glassy("msd")
    yield (
        "plot_force_curve",
        lambda: assays.plot_force_curve(
            tf, f, "force.png", fit=ffit, stop_time=2.0, wall_z=np.maximum(10 - tf, 8.0), title=LONG
        ),
    )
    yield (
        "plot_aspect_ratio",
        lambda: assays.plot_aspect_ratio(
            t, ar, "ar.png", fit=fit, aspect_ratio_2d=ar - 0.05, fit_2d=fit, title="fusion"
        ),
    )
    yield (
        "plot_hull_snapshot",
        lambda: assays.plot_hull_snapshot(
            pts, "snap.png", hull=hull_aspect_ratio(pts), labels=labels, title="two droplets"
        ),
    )
    yield (
        "plot_image_overlay",
        lambda: assays.plot_image_overlay(
            frames, hulls, "overlay.png", pixel_size=2.0, titles=["first", "last"]
        ),
    )
    yield (
        "plot_msd_alpha2",
        lambda: report.plot_msd_alpha2(curves, experiment_D=0.2, experiment_t_c=20.0),
    )
    x, y = np.linspace(0.2, 1.4, 7), np.linspace(0.02, 0.2, 6)
    logd = -5 + np.add.outer(y * 10, x * 2)
    yield (
        "plot_phase_slice",
        lambda: report.plot_phase_slice(
            x, y, logd, np.ones_like(logd), best=(0.8, 0.1), paper=(0.9, 0.07), title="slice"
        ),
    )
    yield "plot_force_fits", lambda: report.plot_force_fits(tf, f, t_stop=2.0, single=ffit)
    yield (
        "plot_fusion_fit",
        lambda: report.plot_fusion_fit(
            t,
            ar,
            aspect_ratio_2d=ar - 0.05,
            fit=fit,
            geometry={
                "time": t,
                "centre_distance": 20 - t / 50,
                "neck_radius": t / 60,
                "crossed_fraction": t / 1000,
            },
        ),
    )
    yield "plot_gofr_compare", lambda: report.plot_gofr_compare(r, 1 + np.sin(3 * r) / r, 1 + r)
    yield (
        "plot_fusion_snapshots",
        lambda: report.plot_fusion_snapshots(
            [(pts, labels, 0.0), (pts, labels, 500.0), (pts, labels, 1000.0)]
        ),
    )
    yield (
        "plot_detections",
        lambda: tracking.plot_detections(proj, (0.86, 0.86, 4.0), pd.DataFrame(det), trk, frame=3),
    )
    yield (
        "plot_track_lengths",
        lambda: tracking.plot_track_lengths(np.array([1, 3, 5, 5, 40]), n_frames=40),
    )
    yield (
        "plot_detections_per_frame",
        lambda: tracking.plot_detections_per_frame(
            np.arange(40), np.full(40, 300), candidates=np.full(40, 340), frame_interval=2.0
        ),
    )


CASES = dict(_cases())


@pytest.fixture
def captured(monkeypatch):
    """The figures the assay functions would write (they save instead of returning one)."""
    figures: list[Figure] = []

    def keep(fig, path, dpi=120):
        figures.append(fig)
        return path

    monkeypatch.setattr(assays, "save_figure", keep)
    return figures


def _figure(result, captured) -> Figure:
    if isinstance(result, Figure):
        return result
    if isinstance(result, tuple) and isinstance(result[0], Figure):
        return result[0]
    if captured:
        return captured[-1]
    axes = result if not isinstance(result, tuple) else result[0]
    return axes.figure


@pytest.mark.parametrize("case", sorted(CASES))
def test_figure_reads_well(case, captured):
    fig = _figure(CASES[case](), captured)
    problems = layout_problems(fig, case)
    assert not problems, "\n".join(problems)


def test_every_figure_function_is_covered():
    functions = {
        name
        for module in MODULES
        for name, obj in inspect.getmembers(module, inspect.isfunction)
        if name.startswith("plot_") and obj.__module__ == module.__name__
    }
    covered = {case.split(" ")[0] for case in CASES}
    assert functions <= covered, sorted(functions - covered)


def test_checker_finds_clipping_and_overlap():
    fig = Figure(figsize=(3, 2))
    ax = fig.add_subplot()
    ax.set_xticks([1.0, 1.001], ["a long tick label", "another long one"])
    ax.set_title("a title much wider than the figure it is drawn on, cut off at both sides")
    problems = "\n".join(layout_problems(fig))
    assert "cut off at the left" in problems and "cut off at the right" in problems
    assert "overlap" in problems
