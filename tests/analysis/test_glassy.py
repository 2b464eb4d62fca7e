"""GlassyDynamics against analytic Brownian motion, and as the one implementation."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from activetissue.analysis.glassy import GlassyDynamics, analyze_tracks
from activetissue.io.tracks import Tracks


def brownian_tracks(n: int = 400, frames: int = 400, D: float = 0.25, dt: float = 2.0, seed=0):
    """3D random walks with diffusion constant D (µm²/min), frames every dt min, spread over
    a tissue 400 µm across (far larger than their paths)."""
    rng = np.random.default_rng(seed)
    steps = rng.normal(scale=np.sqrt(2 * D * dt), size=(n, frames, 3))
    pos = rng.uniform(-200, 200, size=(n, 1, 3)) + np.cumsum(steps, axis=1)
    rows = [
        {"particle": i, "frame": f, "x": pos[i, f, 0], "y": pos[i, f, 1], "z": pos[i, f, 2]}
        for i in range(n)
        for f in range(frames)
    ]
    return Tracks.from_dataframe(
        pd.DataFrame(rows), frame_interval=f"{dt}min", length_unit="um", min_track_length=10
    )


def test_brownian_D_alpha_and_alpha2_match_the_analytic_values():
    tracks = brownian_tracks()
    gd = GlassyDynamics(radius=8.0, n_bootstrap=50).compute(tracks)
    assert gd.D == pytest.approx(0.25, rel=0.05)
    assert gd.alpha == pytest.approx(1.0, abs=0.05)
    res = gd.msd_result
    short = (res.lag > 0) & (res.lag <= 40)
    assert np.allclose(res.msd[short], 6 * 0.25 * res.lag[short], rtol=0.05)
    assert np.nanmax(np.abs(res.alpha2[short])) < 0.05  # Gaussian displacements
    s = gd.summary
    assert s["D"]["unit"] == "um^2/min" and s["D"]["error"] > 0
    assert gd.errors["D"] == pytest.approx(s["D"]["error"])


def test_analyze_tracks_reports_what_glassy_dynamics_computes():
    tracks = brownian_tracks(n=100, frames=200, seed=2)
    result = analyze_tracks(tracks, radius=8.0, n_bootstrap=0)
    gd = GlassyDynamics(radius=8.0, n_bootstrap=0).compute(tracks)
    assert result.summary["D"] == gd.summary["D"]
    assert result.summary["t_c"] == gd.summary["t_c"]
    pd.testing.assert_frame_equal(result.msd, gd.to_frame())
    assert "caging" in result.summary


def test_results_need_compute_first():
    gd = GlassyDynamics()
    assert "not computed" in repr(gd)
    with pytest.raises(RuntimeError, match="compute"):
        _ = gd.summary


def test_a_run_whose_dynamics_slows_down_is_flagged():
    """Brownian cells whose D halves at the run's middle: the second half's time origins give
    half the MSD, and the summary says so; a steady run is not flagged."""
    from activetissue.analysis.glassy import format_summary

    rng = np.random.default_rng(5)
    n, frames = 200, 600
    d = np.where(np.arange(frames) < frames // 2, 0.02, 0.01)[None, :, None]
    steps = rng.normal(size=(n, frames, 3)) * np.sqrt(2 * d)
    start = rng.uniform(-200, 200, size=(n, 1, 3))
    times = np.arange(frames, dtype=float)
    ids = np.arange(n)
    slowing = Tracks(
        start + np.cumsum(steps, axis=1), times, np.arange(frames), ids, 1.0, "tau", "R"
    )
    gd = GlassyDynamics(radius=1.0).compute(slowing)
    st = gd.summary["stationarity"]
    assert st["ratio"] == pytest.approx(0.5, abs=0.12) and "ageing" in st["note"]
    assert "ageing" in format_summary({"input": {}, **gd.summary})
    steady = start + np.cumsum(rng.normal(size=(n, frames, 3)) * np.sqrt(0.04), axis=1)
    gd = GlassyDynamics(radius=1.0).compute(
        Tracks(steady, times, np.arange(frames), ids, 1.0, "tau", "R")
    )
    assert gd.summary["stationarity"]["ratio"] == pytest.approx(1.0, abs=0.1)
    assert gd.summary["stationarity"]["note"] == ""


def test_the_function_and_the_compute_object_share_one_default_for_each_option():
    # each option has one default (GlassyOptions): called plainly, both bootstrap alike
    from activetissue.analysis.glassy_options import GlassyOptions
    from activetissue.pipelines.analysis_options import AnalysisOptions

    tracks = brownian_tracks(n=60, frames=120, seed=3)
    plain = GlassyDynamics(radius=8.0).compute(tracks)
    assert plain.n_bootstrap == GlassyOptions().n_bootstrap > 0
    assert analyze_tracks(tracks, radius=8.0).summary["D"] == plain.summary["D"]
    shared = set(GlassyOptions.field_names()) & set(AnalysisOptions.field_names())
    assert shared >= {"n_bootstrap", "seed", "estimator", "remove_rotation", "max_lag"}
    for name in shared - {"radius", "min_lag"}:  # the command line's take units
        assert getattr(AnalysisOptions(), name) == getattr(GlassyOptions(), name), name
    with pytest.raises(TypeError, match="n_boot"):
        GlassyDynamics(n_boot=3)
