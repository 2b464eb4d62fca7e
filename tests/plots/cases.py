"""Every drawing function of ``activetissue.plots`` on small synthetic data.

:data:`CASES` maps a case's name (the function's name first) to a :class:`Case`: how to draw
it (``draw(ax=None)``) and which Axes to hand it when it is given some (``panels(fig)``).
The layout checks (``test_layout.py``) and the contract checks (``test_contract.py``) both
draw them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from activetissue.analysis.glassy import GlassyDynamics
from activetissue.analysis.relaxation import fit_relaxation
from activetissue.analysis.shape import hull_aspect_ratio, mask_aspect_ratio
from activetissue.analysis.tension import SlabTension
from activetissue.io.tracks import Tracks
from activetissue.plots import assays, dynamics, predictions, report, tension, tracking

LONG = "D not resolved (< 0.015 R²/τ): no positive MSD slope in the window of the data"


def one(fig: Figure) -> Any:
    return fig.add_subplot()


def row(n: int) -> Callable[[Figure], Any]:
    return lambda fig: list(fig.subplots(1, n))


def column(n: int) -> Callable[[Figure], Any]:
    return lambda fig: list(fig.subplots(n, 1))


def three_d(fig: Figure) -> Any:
    return fig.add_subplot(projection="3d")


@dataclass(frozen=True)
class Case:
    draw: Callable[..., Any]
    """``draw(ax=None)``: the function on this case's data, drawing into ``ax`` if given."""
    panels: Callable[[Figure], Any] = one
    """The Axes (one, or a list) the function draws into, made on a given figure."""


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


def _slab():
    z = np.linspace(-5, 5, 21)
    samples = 0.8 + 0.2 * np.sin(np.arange(30.0))
    return SlabTension(0.8, 0.1, 0.5, 0.3, samples, z, np.exp(-((z / 3) ** 4)), np.sin(z))


def _prediction_inputs():
    rows = {
        "a": {
            "label": "τ_r",
            "physical": {"value": 2.6, "error": 1.3},
            "experiment": {"value": 4.5, "error": 0.8},
        },
        "b": {
            "label": "γ",
            "physical": {"value": 0.01, "error": 0.002},
            "experiment": {"value": 2.0, "error": 0.5},
        },
        "c": {"label": "τ_f", "physical": {"value": None}, "experiment": {"value": 30.0}},
    }
    t = np.linspace(0, 100, 60)
    fit = {"converged": True, "plateau": 1.0, "amplitude": 3.0, "tau": 20.0}
    curves = {
        "compression": [{"time": t, "force": 1 + 3 * np.exp(-t / 20), "fit": fit, "seed": 1}],
        "fusion": [{"time": t, "aspect_ratio": 1.2 + 0.8 * np.exp(-t / 40), "seed": 2}],
    }
    return rows, curves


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
    trk = pd.DataFrame(
        {
            "particle": np.repeat([0, 1], 5),
            "frame": np.tile(np.arange(5), 2),
            "x": np.linspace(5, 50, 10),
            "y": np.linspace(5, 40, 10),
        }
    )
    curves = [{"lag": lag_mid, "msd": msd_mid, "alpha2": np.sin(lag_mid / 20), "label": "a"}]
    gd = GlassyDynamics(radius=8.0).compute(_tracks())
    rows, series = _prediction_inputs()
    slab = _slab()

    yield (
        "plot_msd short lags",
        Case(
            lambda ax=None: dynamics.plot_msd(
                lag_short, msd_short, time_unit="min", length_unit="um", window=(10.0, 20.0), ax=ax
            )
        ),
    )
    yield (
        "plot_msd long title",
        Case(
            lambda ax=None: dynamics.plot_msd(
                lag_mid,
                msd_mid,
                time_unit="tau",
                length_unit="R",
                window=(40.0, 60.0),
                title=LONG,
                ax=ax,
            )
        ),
    )
    yield (
        "plot_msd many decades",
        Case(
            lambda ax=None: dynamics.plot_msd(
                lag_long, msd_long, time_unit="tau", length_unit="R", D=0.05, ax=ax
            )
        ),
    )
    yield (
        "plot_alpha2 short lags",
        Case(
            lambda ax=None: dynamics.plot_alpha2(
                lag_short,
                a2,
                time_unit="min",
                t_c=8.0,
                min_lag=4.0,
                title="t_c not resolved: " + LONG,
                ax=ax,
            )
        ),
    )
    yield (
        "plot_alpha2 many decades",
        Case(
            lambda ax=None: dynamics.plot_alpha2(
                lag_long,
                np.exp(-((np.log(lag_long + 1) - 2) ** 2)),
                time_unit="tau",
                t_c=7.0,
                ax=ax,
            )
        ),
    )
    yield (
        "plot_pair_correlation",
        Case(
            lambda ax=None: dynamics.plot_pair_correlation(
                r, 1 + np.sin(3 * r) / r, length_unit="R", title="g(r)", ax=ax
            )
        ),
    )
    yield (
        "plot_glassy_dynamics both",
        Case(lambda ax=None: dynamics.plot_glassy_dynamics(gd, ax=ax, which="both"), row(2)),
    )
    yield (
        "plot_glassy_dynamics msd",
        Case(lambda ax=None: dynamics.plot_glassy_dynamics(gd, ax=ax, which="msd")),
    )
    yield (
        "plot_force_curve",
        Case(
            lambda ax=None: assays.plot_force_curve(
                tf, f, fit=ffit, stop_time=2.0, wall_z=np.maximum(10 - tf, 8.0), title=LONG, ax=ax
            ),
            column(3),
        ),
    )
    yield (
        "plot_force_curve one panel",
        Case(lambda ax=None: assays.plot_force_curve(tf, f, fit=ffit, ax=ax)),
    )
    yield (
        "plot_aspect_ratio",
        Case(
            lambda ax=None: assays.plot_aspect_ratio(
                t, ar, fit=fit, aspect_ratio_2d=ar - 0.05, fit_2d=fit, title="fusion", ax=ax
            )
        ),
    )
    yield (
        "plot_hull_snapshot",
        Case(
            lambda ax=None: assays.plot_hull_snapshot(
                pts, hull=hull_aspect_ratio(pts), labels=labels, title="two droplets", ax=ax
            ),
            three_d,
        ),
    )
    yield (
        "plot_image_overlay",
        Case(
            lambda ax=None: assays.plot_image_overlay(
                frames, hulls, pixel_size=2.0, titles=["first", "last"], ax=ax
            ),
            row(2),
        ),
    )
    yield (
        "plot_tension",
        Case(
            lambda ax=None: tension.plot_tension(
                slab,
                gamma={"physical": {"value": 1.5, "error": 0.3}},
                times=list(10.0 * np.arange(30)),
                ax=ax,
            ),
            row(2),
        ),
    )
    yield (
        "plot_predictions",
        Case(
            lambda ax=None: predictions.plot_predictions(rows, series, title="at a preset", ax=ax),
            row(3),
        ),
    )
    yield (
        "plot_force_panel",
        Case(lambda ax=None: predictions.plot_force_panel(series["compression"], ax=ax)),
    )
    yield (
        "plot_fusion_panel",
        Case(lambda ax=None: predictions.plot_fusion_panel(series["fusion"], ax=ax)),
    )
    yield ("plot_ratio_panel", Case(lambda ax=None: predictions.plot_ratio_panel(rows, ax=ax)))
    yield (
        "plot_msd_alpha2",
        Case(
            lambda ax=None: report.plot_msd_alpha2(
                curves, experiment_D=0.2, experiment_t_c=20.0, ax=ax
            ),
            row(2),
        ),
    )
    x, y = np.linspace(0.2, 1.4, 7), np.linspace(0.02, 0.2, 6)
    logd = -5 + np.add.outer(y * 10, x * 2)
    yield (
        "plot_phase_slice",
        Case(
            lambda ax=None: report.plot_phase_slice(
                x,
                y,
                logd,
                np.ones_like(logd),
                best=(0.8, 0.1),
                paper=(0.9, 0.07),
                title="slice",
                ax=ax,
            )
        ),
    )
    yield (
        "plot_force_fits",
        Case(lambda ax=None: report.plot_force_fits(tf, f, t_stop=2.0, single=ffit, ax=ax)),
    )
    geometry = {
        "time": t,
        "centre_distance": 20 - t / 50,
        "neck_radius": t / 60,
        "crossed_fraction": t / 1000,
    }
    yield (
        "plot_fusion_fit",
        Case(
            lambda ax=None: report.plot_fusion_fit(
                t, ar, aspect_ratio_2d=ar - 0.05, fit=fit, geometry=geometry, ax=ax
            ),
            row(2),
        ),
    )
    yield (
        "plot_gofr_compare",
        Case(lambda ax=None: report.plot_gofr_compare(r, 1 + np.sin(3 * r) / r, 1 + r, ax=ax)),
    )
    yield (
        "plot_fusion_snapshots",
        Case(
            lambda ax=None: report.plot_fusion_snapshots(
                [(pts, labels, 0.0), (pts, labels, 500.0), (pts, labels, 1000.0)], ax=ax
            ),
            row(3),
        ),
    )
    yield (
        "plot_detections",
        Case(
            lambda ax=None: tracking.plot_detections(
                proj, (0.86, 0.86, 4.0), pd.DataFrame(det), trk, frame=3, ax=ax
            )
        ),
    )
    yield (
        "plot_track_lengths",
        Case(
            lambda ax=None: tracking.plot_track_lengths(
                np.array([1, 3, 5, 5, 40]), n_frames=40, ax=ax
            )
        ),
    )
    yield (
        "plot_detections_per_frame",
        Case(
            lambda ax=None: tracking.plot_detections_per_frame(
                np.arange(40),
                np.full(40, 300),
                candidates=np.full(40, 340),
                frame_interval=2.0,
                ax=ax,
            )
        ),
    )


CASES: dict[str, Case] = dict(_cases())
"""Each case by name; a function's first case is named by the function alone or first."""


def first_case(function: str) -> Case:
    """The first case of ``function``."""
    return next(c for name, c in CASES.items() if name.split(" ")[0] == function)
