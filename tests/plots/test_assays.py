"""Assay figures: each is written atomically and is a readable, non-blank image."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.image import imread
from skimage.draw import disk

from activetissue.analysis.shape import hull_aspect_ratio, mask_aspect_ratio
from activetissue.analysis.tensiometry import fit_relaxation
from activetissue.plots.assays import (
    plot_aspect_ratio,
    plot_force_curve,
    plot_hull_snapshot,
    plot_image_overlay,
)


def _check_png(path, min_side=300):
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
    p = plot_force_curve(t, f, tmp_path / "force.png", fit=fit, stop_time=2.0,
                         wall_z=np.maximum(10 - t, 8.0))  # fmt: skip
    _check_png(p)
    # An unconverged fit is drawn dotted and labelled as such; no fit at all is fine.
    bad = fit_relaxation(t[:50], f[:50], bootstrap=0, max_tau_factor=1e-6)
    assert not bad.converged
    _check_png(plot_force_curve(t, f, tmp_path / "bad.png", fit=bad))
    _check_png(plot_force_curve(t, f, tmp_path / "plain.png", time_unit="s", force_unit="dyn"))


def test_aspect_ratio_plot(tmp_path):
    t = np.linspace(0, 500, 51)
    ar = 1.1 + 0.9 * np.exp(-t / 120) + np.random.default_rng(1).normal(0, 0.01, t.size)
    fit = fit_relaxation(t, ar, bootstrap=0)
    _check_png(plot_aspect_ratio(t, ar, tmp_path / "ar.png", fit=fit, aspect_ratio_2d=ar - 0.05,
                                 fit_2d=fit))  # fmt: skip


def test_hull_snapshot(tmp_path):
    rng = np.random.default_rng(2)
    shift = np.array([3.0, 0.0, 0.0])
    pts = np.concatenate([rng.normal(size=(200, 3)) - shift, rng.normal(size=(200, 3)) + shift])
    labels = np.repeat([0, 1], 200)
    _check_png(plot_hull_snapshot(pts, tmp_path / "snap.png", hull=hull_aspect_ratio(pts),
                                  labels=labels, title="two droplets"))  # fmt: skip


def test_image_overlay(tmp_path):
    img = np.zeros((120, 200))
    img[disk((60, 80), 30)] = 1.0
    img[disk((60, 120), 30)] = 1.0
    h = mask_aspect_ratio(img > 0.5, pixel_size=2.0)
    _check_png(plot_image_overlay([img, img], [h, h], tmp_path / "overlay.png", pixel_size=2.0,
                                  titles=["first", "last"]), min_side=250)  # fmt: skip
