"""Fusion: placement, a short run end to end, options or keywords, checkpoint + resume, movies."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import tifffile
from skimage.draw import disk

from activetissue.analysis.fusion import plateau_reached
from activetissue.analysis.structure import outer_radius
from activetissue.assays.fusion import (
    FusionOptions,
    analyze_fusion_movie,
    place_droplets,
    run_fusion,
)
from activetissue.errors import UserError
from activetissue.io.checkpoint import load_checkpoint
from activetissue.io.trajectory import read_trajectory
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue
from tests.assays.helpers import PARAMS, _one_thread, ball_droplet  # noqa: F401

# Passive adhesive spheres: no activity, so a pair pushed into each other relaxes at once.
PASSIVE = ModelParameters(adhesion=0.04, active_force=0.0, persistence_time=1.0)


@pytest.fixture(scope="module")
def pair150() -> tuple[Tissue, Tissue]:
    return ball_droplet(150, 1), ball_droplet(150, 2)


def test_placement_overlaps_outer_radii(pair150):
    a, b = pair150
    tissue, labels, info = place_droplets(a, b, overlap=0.5)
    ra = outer_radius(a.positions, a.radii)
    rb = outer_radius(b.positions, b.radii)
    ca = tissue.positions[labels == 0].mean(axis=0)
    cb = tissue.positions[labels == 1].mean(axis=0)
    assert cb - ca == pytest.approx([ra + rb - 0.5, 0.0, 0.0], abs=1e-9)
    assert info["separation"] == pytest.approx(ra + rb - 0.5)
    assert (labels == 0).sum() == a.n_cells and tissue.n_cells == a.n_cells + b.n_cells
    with pytest.raises(UserError, match="overlap"):
        place_droplets(a, b, overlap=100.0)


def test_short_fusion_aspect_ratio_decreases(tmp_path, pair150):
    # Pushed 2 R into each other, passive adhesive droplets must widen their neck: the
    # aspect ratio falls from about 2 within a τ or so. Measured every 0.5 τ that drop is
    # two samples, not a decay resolved in time: the fit says so instead of giving τ_f
    # (the fits that do give one are tests/assays/test_fusion_verdicts.py's).
    a, b = pair150
    s = run_fusion(a, b, tmp_path, parameters=PASSIVE, overlap=2.0, duration=20.0,
                   measure_every=0.5, checkpoint_every=10.0, bootstrap=30, quiet=True,
                   time_unit_s=4.0)  # fmt: skip
    table = pd.read_csv(tmp_path / "aspect_ratio.csv")
    ar = table["aspect_ratio"].to_numpy()
    assert len(table) == 41 and table["time"].iloc[-1] == pytest.approx(20.0)
    assert ar[0] > 1.9 and ar[-1] < ar[0] - 0.2
    assert table["aspect_ratio_2d"].iloc[-1] < table["aspect_ratio_2d"].iloc[0]
    assert not s["fit"]["converged"] and 0.2 < s["fit"]["tau"] < 3 * 0.5
    tau = s["decay_time"]
    assert tau["value"] is None and "under 3 sampling intervals" in tau["note"]
    assert s["rescaled_decay_time"]["value"] is None
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["seed"] == 1 and on_disk["parameters"] == PASSIVE.to_dict()
    for name in ("aspect_ratio.png", "start.png", "end.png", "trajectory.gsd", "checkpoint.npz"):
        assert (tmp_path / name).stat().st_size > 0


def test_fusion_under_the_model_runs(tmp_path):
    # The default reading, the paper's overlap, droplets prepared on the fly with different
    # seeds: a short stretch only checks the pipeline (the paper's τ_f is 33,500 τ);
    # progress reports the aspect ratio.
    seen = []
    s = run_fusion(None, None, tmp_path, parameters=PARAMS, cells=80, droplet_seeds=(4, 5),
                   duration=4.0, measure_every=1.0, bootstrap=0, quiet=True, figures=False,
                   progress=lambda t, tmax, st: seen.append((t, st["aspect_ratio"])))  # fmt: skip
    assert [t for t, _ in seen] == pytest.approx([1, 2, 3, 4])
    # (An 80-cell pair is small: only the hull AR's being a finite ratio >= 1 is checked.)
    assert all(1.0 <= ar < np.inf for _, ar in seen)
    assert s["aspect_ratio"]["measurements"] == 5
    assert s["setup"]["cells_a"] == s["setup"]["cells_b"] == 80
    assert "seed=4" in s["setup"]["droplet_a"] and "seed=5" in s["setup"]["droplet_b"]
    # Droplets prepared on the fly are carved balls: round, and the summary says so.
    assert "initial_shape=ball" in s["setup"]["droplet_a"] and s["setup"]["droplets_round"]
    assert all(s["setup"]["roundness"][k]["ratio"] <= 1.5 for k in ("a", "b"))
    with pytest.raises(UserError, match="droplet_shape"):
        run_fusion(None, None, tmp_path / "x", parameters=PARAMS, droplet_shape="disc")
    # A 4 τ record cannot determine τ_f: the summary says so instead of giving numbers.
    if not s["fit"]["converged"]:
        assert s["decay_time"]["value"] is None and s["decay_time"]["note"]


def test_checkpoint_resume_continues_identically(tmp_path):
    # The straight run in the keyword form; the interrupted one and its resumption with the
    # options object: the same run, bit for bit.
    kw = dict(parameters=PARAMS, quiet=True)
    fields = dict(duration=3.0, measure_every=0.25, output_every=0.5, checkpoint_every=1.0,
                  bootstrap=0, figures=False)  # fmt: skip
    options = FusionOptions(**fields)
    a, b = ball_droplet(60, 3), ball_droplet(60, 4)
    run_fusion(a, b, tmp_path / "straight", **kw, **fields)

    def interrupt(t, tmax, status):
        if t >= 1.7:  # after the checkpoint at 1 τ, between checkpoints
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_fusion(a, b, tmp_path / "cut", options, progress=interrupt, **kw)
    state, _ = load_checkpoint(tmp_path / "cut" / "checkpoint.npz")
    assert int(state["step"]) == 175  # saved on Ctrl-C
    # Resuming ignores the droplet arguments and continues from the checkpoint.
    run_fusion(None, None, tmp_path / "cut", options, resume=True, **kw)
    s1, _ = load_checkpoint(tmp_path / "straight" / "checkpoint.npz")
    s2, _ = load_checkpoint(tmp_path / "cut" / "checkpoint.npz")
    assert int(s1["step"]) == int(s2["step"]) == 300
    np.testing.assert_array_equal(s1["positions"], s2["positions"])
    np.testing.assert_array_equal(s1["ar_rows"], s2["ar_rows"])
    t1 = pd.read_csv(tmp_path / "straight" / "aspect_ratio.csv")
    t2 = pd.read_csv(tmp_path / "cut" / "aspect_ratio.csv")
    pd.testing.assert_frame_equal(t1, t2)
    r1 = read_trajectory(tmp_path / "straight" / "trajectory.gsd")
    r2 = read_trajectory(tmp_path / "cut" / "trajectory.gsd")
    np.testing.assert_array_equal(r1.steps, r2.steps)
    np.testing.assert_array_equal(r1.positions, r2.positions)
    # A longer duration (a keyword over the options) continues the same run; a changed
    # seed or view axis refuses to resume.
    s = run_fusion(None, None, tmp_path / "cut", options, resume=True, duration=3.5, **kw)
    assert s["steps"] == 350 and s["aspect_ratio"]["measurements"] == 15
    with pytest.raises(UserError, match="seed"):
        run_fusion(None, None, tmp_path / "cut", options, resume=True, seed=9, **kw)
    with pytest.raises(UserError, match="view_axis"):
        run_fusion(None, None, tmp_path / "cut", options, resume=True, view_axis=0, **kw)
    with pytest.raises(UserError, match="no checkpoint"):
        run_fusion(None, None, tmp_path / "empty", resume=True, **kw, **fields)


RECORDED_OPTIONS = {
    # The names a summary's "options" has always held: run_fusion's keywords but the
    # droplets, the folder, the parameters, dt, seed and progress.
    "overlap", "duration", "measure_every", "output_every", "checkpoint_every",
    "plateau_stop", "plateau_factor", "resume", "cells", "droplet_seeds", "droplet_shape",
    "view_axis", "bootstrap", "radius_ratio", "tension_ratio", "length_unit_um",
    "surface_tension", "surface_tension_error",  # added with the model's own γ
    "time_unit_s", "force_unit_dyn", "figures", "quiet",
    "decay_start",  # added with the fit from the decay's onset
}  # fmt: skip


def test_keyword_call_is_the_options_call(tmp_path):
    # The call form of earlier versions and the options object make the same run, bit for
    # bit; the summary records the options under the names it always had, and they read
    # back as the object.
    a, b = ball_droplet(40, 5), ball_droplet(40, 6)
    fields = dict(overlap=1.0, duration=1.5, measure_every=0.25, output_every=0.5,
                  view_axis=1, bootstrap=0, figures=False)  # fmt: skip
    s1 = run_fusion(a, b, tmp_path / "keywords", parameters=PARAMS, quiet=True, **fields)
    s2 = run_fusion(a, b, tmp_path / "options", FusionOptions(**fields), parameters=PARAMS,
                    quiet=True)  # fmt: skip
    for name in ("aspect_ratio.csv", "trajectory.gsd"):
        assert (tmp_path / "keywords" / name).read_bytes() == (
            tmp_path / "options" / name
        ).read_bytes(), name
    assert s1 == s2
    on_disk = json.loads((tmp_path / "options" / "summary.json").read_text())
    assert set(on_disk["options"]) == RECORDED_OPTIONS
    assert on_disk["options"]["droplet_seeds"] == [1, 2] and on_disk["options"]["quiet"] is True
    assert FusionOptions.from_dict(on_disk["options"], strict=False) == FusionOptions(**fields)
    # An unknown keyword is the TypeError Python gives; a bad value names the option.
    with pytest.raises(TypeError, match="durtion"):
        run_fusion(a, b, tmp_path / "x", parameters=PARAMS, durtion=1.0)
    with pytest.raises(UserError, match=r"^measure_every: "):
        run_fusion(a, b, tmp_path / "x", FusionOptions(), measure_every=0)
    assert not (tmp_path / "x").exists()


def test_plateau_criterion():
    t = np.arange(0.0, 1000.0, 10.0)
    noise = np.random.default_rng(0).normal(0.0, 0.005, len(t))
    rows = [
        [x, 1.2 + 0.8 * np.exp(-x / 100.0) + e] + [0.0] * 5 for x, e in zip(t, noise, strict=True)
    ]
    assert plateau_reached(rows, 3.0)  # 1000 τ >= 3 τ_f
    assert not plateau_reached(rows[:25], 3.0)  # 240 τ < 300 τ
    flat = [[x, 2.0 + 1e-3 * np.sin(x)] + [0.0] * 5 for x in t]
    assert not plateau_reached(flat, 3.0)
    # a rising AR (a dumbbell filling into a cylinder) is no fusion plateau
    rising = [[x, 3.0 - 0.8 * np.exp(-x / 100.0)] + [0.0] * 5 for x in t]
    assert not plateau_reached(rising, 3.0)


def test_plateau_criterion_takes_correlated_noise_into_account():
    # A small slow decay in noise correlated over ~1,000 τ, shaped like a 2 x 1,000-cell
    # fusion's hull AR at the preset: covariance errors call τ_f ≈ 5,300 determined and would
    # stop the run at 19,500 τ; block-bootstrap errors say it is not determined yet.
    t = np.arange(0.0, 19520.0, 20.0)
    rng = np.random.default_rng(1)
    rho = 0.98
    kicks = rng.normal(0.0, 0.03 * np.sqrt(1 - rho**2), len(t))
    noise = np.zeros(len(t))
    noise[0] = rng.normal(0.0, 0.03)
    for k in range(1, len(t)):
        noise[k] = rho * noise[k - 1] + kicks[k]
    y = 1.98 + 0.19 * np.exp(-t / 6094.0) + noise
    rows = [[x, v] + [0.0] * 5 for x, v in zip(t, y, strict=True)]
    assert not plateau_reached(rows, 3.0)
    # Covariance errors (bootstrap=0) once stopped it here; now the plateau check refuses
    # as well: the AR still drifts over the record's last quarter.
    assert not plateau_reached(rows, 3.0, bootstrap=0)


def test_plateau_stop_ends_the_run(tmp_path, pair150, monkeypatch):
    # The pair's aspect ratio as measured replaced by a clean decay, τ_f = 5 τ: the run
    # stops at the first checkpoint past 3 τ_f where the fit finds the plateau.
    import activetissue.assays.fusion.run as fusion_run

    rng = np.random.default_rng(0)

    def measured(positions, time, view_axis=2):
        ar = 1.3 + 0.7 * np.exp(-time / 5.0) + rng.normal(0.0, 0.003)
        return [time, ar, 1.0, 1.0, ar, 1.0, 1.0]

    monkeypatch.setattr(fusion_run, "aspect_ratio_row", measured)
    s = run_fusion(*pair150, tmp_path, parameters=PASSIVE, overlap=2.0, duration=200.0,
                   measure_every=0.5, checkpoint_every=5.0, plateau_stop=True, bootstrap=0,
                   quiet=True, figures=False)  # fmt: skip
    assert s["stopped"] == "plateau"
    assert 15.0 <= s["time"] < 50.0


def _movie(path, taus=300.0, n=40, dt_min=2.0):
    """Two touching disks of radius 40 px whose centres approach as s(t) = 70 exp(-t/τ) px."""
    frames = []
    for k in range(n):
        img = np.full((200, 400), 200, np.uint8)  # bright background, dark aggregates
        s = 70.0 * np.exp(-k * dt_min / taus)
        for c in (200 - s / 2, 200 + s / 2):
            img[disk((100, c), 40, shape=img.shape)] = 60
        frames.append(img)
    tifffile.imwrite(path, np.stack(frames))
    return 1.0 + 70.0 / 80.0 * np.exp(-np.arange(n) * dt_min / taus)


def test_analyze_fusion_movie(tmp_path):
    tif = tmp_path / "fusion.tif"
    truth = _movie(tif, taus=30.0, n=120)  # 240 min: 8 decay times, to the plateau
    s = analyze_fusion_movie(tif, tmp_path / "out", pixel_size="0.5um",
                             frame_interval="2min", bootstrap=50)  # fmt: skip
    table = pd.read_csv(tmp_path / "out" / "aspect_ratio.csv")
    # AR of the stadium: (s + 2r)/(2r), within a pixel.
    np.testing.assert_allclose(table["aspect_ratio"], truth, rtol=0.03)
    assert table["major_um"].iloc[0] == pytest.approx(0.5 * 150, rel=0.02)
    assert s["fit"]["converged"]
    tau = s["decay_time"]
    assert tau["unit"] == "min" and tau["value"] == pytest.approx(30.0, rel=0.1)
    assert (tmp_path / "out" / "overlay.png").stat().st_size > 10_000
    with pytest.raises(UserError, match="no such TIFF"):
        analyze_fusion_movie(tmp_path / "none.tif", tmp_path, pixel_size=1, frame_interval=1)
    with pytest.raises(UserError, match="pixel_size"):
        analyze_fusion_movie(tif, tmp_path, pixel_size="2s", frame_interval=1)


@pytest.mark.slow
def test_long_fusion_under_the_model(tmp_path):
    # Two prepared 300-cell droplets, 1,000 τ under the default reading, with checkpoints
    # and the plateau stop armed. Checks that the run completes, the series is complete,
    # and the summary either fits τ_f or says why not; prints the AR trend.
    from activetissue.assays.droplet.run import prepare_droplet

    a, _ = prepare_droplet(300, seed=1)
    b, _ = prepare_droplet(300, seed=2)
    s = run_fusion(a, b, tmp_path, parameters=PARAMS, duration=1000.0, measure_every=10.0,
                   checkpoint_every=100.0, plateau_stop=True, quiet=True)  # fmt: skip
    table = pd.read_csv(tmp_path / "aspect_ratio.csv")
    assert len(table) == s["aspect_ratio"]["measurements"]
    assert s["fit"]["converged"] or s["decay_time"]["note"]
    print(table.iloc[::10].to_string())
    print(json.dumps(s["decay_time"]))


def test_analysis_of_a_run_and_young_rescaling(tmp_path, pair150):
    from activetissue.analysis.fusion import young_rescaling
    from activetissue.analysis.tensiometry import SimulationUnits
    from activetissue.assays.fusion import analyze_fusion_run

    a, b = pair150
    run_fusion(a, b, tmp_path, parameters=PASSIVE, overlap=2.0, duration=20.0,
               measure_every=0.5, output_every=2.0, checkpoint_every=10.0, bootstrap=0,
               quiet=True, figures=False)  # fmt: skip
    r = analyze_fusion_run(tmp_path, gamma_sim=0.01, gamma_sim_error=0.002, bootstrap=20)
    assert r["finished"] and r["measurements"] == 41
    assert r["duration"] == 20.0  # the run's options, read back from its summary
    g = r["geometry"]
    assert len(g["time"]) == 11 and g["neck_radius"][-1] > g["neck_radius"][0]
    # pushed 2 R into each other, the passive pair widens its neck: the AR falls
    assert r["classification"]["aspect_ratio_change"] < 0
    # the passive pair's drop is two samples (0.5 τ apart): no τ_f, so no minutes either
    q = r["rescaled_decay_time"]
    assert q["unit"] == "min" and q["value"] is None and "converged" in q["note"]
    # τ_exp = τ_f τ (R_exp/R_sim) / (γ_exp/γ_sim), γ_exp = 0.8 dyn/cm
    units = SimulationUnits(8.0, 86.0, 2.8e-4)
    y = young_rescaling(100.0, 0.0, units, gamma_sim=0.01, gamma_sim_error=0.0, radius_sim=8.0)
    ratio = 0.8 / (0.01 * units.tension_dyn_per_cm)
    assert y["value"] == pytest.approx(100 * 86 / 60 * (160.0 / 64.0) / ratio)
    none = young_rescaling(100.0, 0.0, units, gamma_sim=None, gamma_sim_error=None, radius_sim=8.0)
    assert none["value"] is None and "surface tension" in none["note"]


def test_analysis_of_a_run_still_in_progress(tmp_path, pair150):
    from activetissue.assays.fusion import analyze_fusion_run

    a, b = pair150
    run_fusion(a, b, tmp_path, parameters=PASSIVE, overlap=2.0, duration=10.0,
               measure_every=0.5, checkpoint_every=5.0, bootstrap=0, quiet=True,
               figures=False)  # fmt: skip
    (tmp_path / "summary.json").unlink()  # as if still running: checkpoint and table only
    r = analyze_fusion_run(tmp_path, bootstrap=0)
    assert not r["finished"] and r["cells"] == [150, 150] and r["duration"] is None
    assert r["aspect_ratio"]["final"] < r["aspect_ratio"]["initial"]
