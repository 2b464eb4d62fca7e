"""Assay figures: drawn and returned, written by ``save_figure`` as the assays write them
(atomically, at 120 dpi), each a readable, non-blank image."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.image import imread
from skimage.draw import disk

from activetissue.analysis.relaxation import fit_relaxation
from activetissue.analysis.shape import hull_aspect_ratio, mask_aspect_ratio
from activetissue.plots import save_figure
from activetissue.plots.assays import (
    plot_aspect_ratio,
    plot_force_curve,
    plot_hull_snapshot,
    plot_image_overlay,
)


def _check_png(fig, path, min_side=300):
    assert isinstance(fig, Figure)
    assert not path.exists()  # drawing wrote nothing
    (written,) = save_figure(fig, path, dpi=120)
    assert written == path
    img = imread(path)
    assert img.shape[0] >= min_side and img.shape[1] >= min_side
    assert img[..., :3].std() > 0.05  # something drawn, not a blank canvas
    assert not list(path.parent.glob(".*tmp*"))  # the temporary file was renamed


@pytest.fixture
def curve():
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 100.0, 0.05)
    f = np.where(t < 2, 10 * t, 1.5 + 18.5 * np.exp(-(t - 2) / 15.0)) + rng.normal(0, 1, t.size)
    return t, f


def test_force_curve(tmp_path, curve):
    t, f = curve
    fit = fit_relaxation(t, f, t0=2.0, bootstrap=0)
    assert fit.converged
    fig = plot_force_curve(t, f, fit=fit, stop_time=2.0, wall_z=np.maximum(10 - t, 8.0))
    assert len(fig.axes) == 3  # force, the hold in close-up, the plate height
    _check_png(fig, tmp_path / "force.png")
    # An unconverged fit is drawn dotted and labelled as such; no fit at all is fine.
    bad = fit_relaxation(t[:50], f[:50], bootstrap=0, max_tau_factor=1e-6)
    assert not bad.converged
    _check_png(plot_force_curve(t, f, fit=bad), tmp_path / "bad.png")
    _check_png(plot_force_curve(t, f, time_unit="s", force_unit="dyn"), tmp_path / "plain.png")


def test_force_curve_into_given_axes(curve):
    t, f = curve
    fig = Figure()
    top, bottom = fig.subplots(2, 1)
    assert plot_force_curve(t, f, wall_z=np.maximum(10 - t, 8.0), ax=[top, bottom]) is fig
    assert top.get_ylabel().startswith("force") and bottom.get_ylabel().startswith("plate z")


def test_aspect_ratio_plot(tmp_path):
    t = np.linspace(0, 500, 51)
    ar = 1.1 + 0.9 * np.exp(-t / 120) + np.random.default_rng(1).normal(0, 0.01, t.size)
    fit = fit_relaxation(t, ar, bootstrap=0)
    fig = plot_aspect_ratio(t, ar, fit=fit, aspect_ratio_2d=ar - 0.05, fit_2d=fit)
    _check_png(fig, tmp_path / "ar.png")


def test_hull_snapshot(tmp_path):
    rng = np.random.default_rng(2)
    shift = np.array([3.0, 0.0, 0.0])
    pts = np.concatenate([rng.normal(size=(200, 3)) - shift, rng.normal(size=(200, 3)) + shift])
    labels = np.repeat([0, 1], 200)
    fig = plot_hull_snapshot(pts, hull=hull_aspect_ratio(pts), labels=labels, title="two")
    _check_png(fig, tmp_path / "snap.png")


def test_image_overlay(tmp_path):
    img = np.zeros((120, 200))
    img[disk((60, 80), 30)] = 1.0
    img[disk((60, 120), 30)] = 1.0
    h = mask_aspect_ratio(img > 0.5, pixel_size=2.0)
    fig = plot_image_overlay([img, img], [h, h], pixel_size=2.0, titles=["first", "last"])
    _check_png(fig, tmp_path / "overlay.png", min_side=250)
