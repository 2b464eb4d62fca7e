"""From microscopy to tracks, validated on movies rendered from a simulation.

The truth is a run of the model (the 150-cell droplet of the shared fixture, ``per_cell``
reading at σ = 0.70, p_t = 0.04, Γ = 0.04, where it calibrates to the ectoderm with
τ ≈ 78 s) scaled to the paper's units: R = 8 µm, one frame every 2 min (154 steps of
0.01 τ), rendered at the paper's voxel size 0.86 × 0.86 × 4 µm at SNR 10. Tracking must
find ≥ 95 % of the nuclei within 2 µm, keep ≥ 95 % of the true frame-to-frame links, and
give D and t_c within 15 % / 25 % of the same analysis of the true positions.
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tifffile

from activetissue.errors import UserError
from activetissue.imaging import nuclei as nu
from activetissue.io.trajectory import TrajectoryWriter, make_frame
from activetissue.pipelines.analyze import analyze_path
from activetissue.pipelines.render import render_trajectory
from activetissue.pipelines.track import TRACK_COLUMNS, track_movie
from activetissue.pipelines.tracking_options import TrackingOptions

STEPS_PER_FRAME = 154  # 2 min at τ = 78 s, dt = 0.01 τ
DIAMETER = "8,8,12um"


def write_trajectory(path, positions, dt_tau=1.54):
    """A GSD trajectory of cell centres (frames, N, 3) in R, frames every ``dt_tau``."""
    with TrajectoryWriter(path) as w:
        for k, p in enumerate(positions):
            w.append(
                make_frame(
                    p,
                    np.ones(len(p)),
                    step=k * STEPS_PER_FRAME,
                    time=k * dt_tau,
                    parameters={"dt": 0.01},
                )
            )
    return path


def jiggled_trajectory(path, tissue, frames, seed=0, step=0.05):
    """A GSD trajectory of ``tissue`` random-walking ``step`` R per axis between frames."""
    rng = np.random.default_rng(seed)
    moves = rng.normal(0, step, size=(frames, *tissue.positions.shape))
    return write_trajectory(path, tissue.positions[None] + np.cumsum(moves, axis=0))


def simulate(tissue, frames, seed=1):
    """Positions (frames, N, 3) in R of the per_cell reading at the ectoderm calibration."""
    from activetissue.model.parameters import ModelParameters
    from activetissue.simulation import Simulation
    from activetissue.sweep.observables import limit_threads

    params = ModelParameters(
        adhesion=0.04, active_force=0.70, persistence_time=0.04, active_scope="per_cell"
    )
    with limit_threads(1):  # numba's threads busy-wait on a loaded machine
        sim = Simulation(tissue, params, dt=0.01, seed=seed)
        sim.advance(3000)  # 30 τ: leave the rounding state
        out = [sim.positions.copy()]
        for _ in range(frames - 1):
            sim.advance(STEPS_PER_FRAME)
            out.append(sim.positions.copy())
    return np.array(out)


@pytest.fixture(scope="module")
def run_60(tmp_path_factory, small_droplet):
    path = tmp_path_factory.mktemp("sim") / "trajectory.gsd"
    return write_trajectory(path, simulate(small_droplet, 60))


@pytest.fixture(scope="module")
def tracked_60(tmp_path_factory, run_60):
    d = tmp_path_factory.mktemp("movie")
    movie = d / "movie.tif"
    render_trajectory(run_60, movie, voxel_size="0.86,0.86,4", radius="8um", seed=1)
    record = track_movie(movie, d / "tracks", diameter=DIAMETER)
    return movie, d / "tracks", record


def _dynamics(path, out, n_frames):
    s = analyze_path(
        path,
        out,
        frame_interval="2min",
        length_unit="um",
        radius="8um",
        skip=0,
        max_lag=n_frames // 2,  # lags with at least half the movie's time origins
        n_bootstrap=0,
        # A 2-hour movie at τ = 78 s is a few t_c: the diffusive window cannot resolve D,
        # so compare the paper's window, the same estimator on both.
        estimator="paper",
    )
    # The same estimator on both: the α₂ maximum, also where it is "not resolved" (at the
    # end of a short movie's lags), in which case it is reported as the lower bound.
    t_c = s["t_c"]["value"] if s["t_c"]["resolved"] else s["t_c"]["lower_bound"]
    alpha2 = pd.read_csv(Path(out) / "msd.csv")["alpha2"].to_numpy()
    return s["D"]["value"], t_c, alpha2


def validate(movie, tracks_dir, tmp_path, n_frames):
    truth_path = movie.with_name(movie.stem + ".truth.parquet")
    truth = pd.read_parquet(truth_path)
    tracks = pd.read_parquet(tracks_dir / "tracks.parquet")
    score, matches = nu.match_detections(truth, tracks, max_distance=2.0)
    links = nu.link_recovery(matches)
    d_true, tc_true, a2_true = _dynamics(truth_path, tmp_path / "a_true", n_frames)
    d_trk, tc_trk, a2_trk = _dynamics(tracks_dir / "tracks.parquet", tmp_path / "a_trk", n_frames)
    return score, links, (d_true, d_trk), (tc_true, tc_trk), (a2_true, a2_trk)


def test_tracking_recovers_nuclei_links_and_dynamics(tracked_60, tmp_path):
    movie, tracks_dir, _ = tracked_60
    score, links, (d_true, d_trk), _, (a2_true, a2_trk) = validate(movie, tracks_dir, tmp_path, 60)
    assert score.recall >= 0.95
    assert score.precision >= 0.95
    assert max(score.rms_error) < 0.5  # µm, z included (4 µm sections)
    assert links >= 0.95
    assert d_true is not None and d_trk is not None
    assert abs(d_trk / d_true - 1) <= 0.15
    # Over 60 frames the α₂ maximum is broad, so its lag (t_c) moves by several frames with
    # the realisation whatever the tracking (true t_c from 8 to 14 min across seeds); what
    # tracking must keep is the curve itself. t_c is checked on the 150-frame movie (slow).
    ok = np.isfinite(a2_true) & np.isfinite(a2_trk)
    assert ok.sum() >= 25
    assert np.max(np.abs(a2_trk[ok] - a2_true[ok])) <= 0.25 * np.max(np.abs(a2_true[ok])) + 0.02


@pytest.mark.slow
def test_tracking_validation_long_movie(tmp_path, small_droplet):
    """150 frames (5 h): t_c well inside the lags analysed, a second seed."""
    gsd = write_trajectory(tmp_path / "t.gsd", simulate(small_droplet, 150, seed=2))
    movie = tmp_path / "movie.tif"
    render_trajectory(gsd, movie, seed=2)
    track_movie(movie, tmp_path / "tracks", diameter=DIAMETER)
    score, links, (d_true, d_trk), (tc_true, tc_trk), _ = validate(
        movie, tmp_path / "tracks", tmp_path, 150
    )
    assert score.recall >= 0.95 and links >= 0.95
    assert abs(d_trk / d_true - 1) <= 0.15
    assert abs(tc_trk / tc_true - 1) <= 0.25


def test_outputs_and_record(tracked_60):
    _, tracks_dir, record = tracked_60
    names = sorted(p.name for p in tracks_dir.iterdir())
    assert names == [
        "detections.png",
        "projection.png",
        "track.json",
        "track_lengths.png",
        "tracks.parquet",
    ]
    tracks = pd.read_parquet(tracks_dir / "tracks.parquet")
    assert tuple(tracks.columns) == TRACK_COLUMNS
    on_disk = json.loads((tracks_dir / "track.json").read_text())
    assert on_disk == json.loads(json.dumps(record))
    assert on_disk["movie"]["voxel_size"]["value"] == pytest.approx([0.86, 0.86, 4.0])
    assert on_disk["movie"]["frame_interval"] == {"value": pytest.approx(2.0), "unit": "min"}
    det = on_disk["detection"]
    assert det["geometry"]["diameter_voxels_zyx"] == [3, 9, 9]
    assert det["minmass"]["method"] in ("otsu", "tail") and det["minmass"]["value"] > 0
    per_frame = on_disk["per_frame"]
    assert len(per_frame["kept"]) == 60 and sum(per_frame["kept"]) == len(tracks)
    stats = on_disk["linking"]["statistics"]
    assert stats["n_tracks"] == tracks["particle"].nunique()
    assert set(stats) >= {"mean_length", "gaps_filled", "links_dropped", "n_links"}
    assert on_disk["linking"]["search_range"]["value"] == pytest.approx(8.0)
    # the options used, read back as the object
    options = TrackingOptions.from_dict(on_disk["options"])
    assert options == TrackingOptions.from_overrides({"diameter": DIAMETER})
    assert on_disk["options"]["diameter"] == [8.0, 8.0, 12.0]  # µm


def test_given_minmass_workers_and_no_filters(tracked_60, tmp_path):
    movie, _, _ = tracked_60
    small = tmp_path / "small.tif"
    with tifffile.TiffFile(movie) as tif:
        data = tif.asarray()[:4]
    from activetissue.io.movie import write_movie

    write_movie(small, data, voxel_size=(0.86, 0.86, 4.0), frame_interval=2.0)
    one = track_movie(small, tmp_path / "one", diameter=DIAMETER, minmass=300.0)
    two = track_movie(
        small, tmp_path / "two", diameter=DIAMETER, minmass=300.0, workers=2, quiet=True
    )
    assert one["detection"]["minmass"]["method"] == "given"
    pd.testing.assert_frame_equal(
        pd.read_parquet(tmp_path / "one" / "tracks.parquet"),
        pd.read_parquet(tmp_path / "two" / "tracks.parquet"),
    )
    assert one["per_frame"] == two["per_frame"]
    bare = track_movie(
        small, tmp_path / "bare", diameter=DIAMETER, aggregate=False, edges=False, memory=0
    )
    assert bare["detection"]["totals"]["cut_by_edges"] == 0
    assert bare["linking"]["memory"]["value"] == 0


def test_a_bad_frame_in_a_worker_is_a_user_error(tracked_60, tmp_path):
    movie, _, _ = tracked_60
    with tifffile.TiffFile(movie) as tif:
        data = tif.asarray()[:3]
    data[1] = 0
    from activetissue.io.movie import write_movie

    write_movie(tmp_path / "bad.tif", data, voxel_size=(0.86, 0.86, 4.0), frame_interval=2.0)
    with pytest.raises(UserError, match="frame 1: empty"):
        track_movie(tmp_path / "bad.tif", tmp_path / "out", diameter=DIAMETER, workers=2)
    assert not (tmp_path / "out").exists()


def test_a_failed_run_leaves_no_output(tracked_60, tmp_path, monkeypatch):
    movie, _, _ = tracked_60
    out = tmp_path / "out"
    import activetissue.pipelines.track as imaging

    def broken(*args, **kwargs):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(imaging, "_tracking_figures", broken)
    with pytest.raises(RuntimeError):
        track_movie(movie, out, diameter=DIAMETER, minmass=300.0)
    assert list(out.iterdir()) == []  # no tracks.parquet, no track.json, no staging folder


def test_errors_before_any_output(tracked_60, tmp_path):
    movie, _, _ = tracked_60
    out = tmp_path / "out"
    with pytest.raises(UserError, match="diameter"):
        track_movie(movie, out, diameter="8um")
    with pytest.raises(UserError, match="workers"):
        track_movie(movie, out, diameter=DIAMETER, workers=0)
    assert not out.exists()


def test_render_outputs_truth_and_metadata(run_60, tmp_path):
    movie = tmp_path / "m.tif"
    record = render_trajectory(run_60, movie, frames="0:6:2", seed=3, snr=8.0)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "m.render.json",
        "m.tif",
        "m.truth.parquet",
    ]
    truth = pd.read_parquet(tmp_path / "m.truth.parquet")
    assert list(truth.columns) == ["particle", "frame", "x", "y", "z"]
    assert sorted(truth["frame"].unique()) == [0, 1, 2]
    assert record["trajectory_frames"] == [0, 2, 4]
    assert record["frame_interval"]["value"] == pytest.approx(4.0)  # every second frame
    assert record["tau"]["value"] == pytest.approx(120 / 1.54)
    from activetissue.io.movie import read_movie

    m = read_movie(movie)
    assert m.shape[0] == 3 and m.shape[1:] == tuple(record["shape_tzyx"][1:])
    assert m.voxel_size == pytest.approx((0.86, 0.86, 4.0))
    assert m.frame_interval == pytest.approx(4.0)
    # the truth lies inside the stack, in its coordinates (µm)
    z, _, x = m.shape[1:]
    assert truth["x"].between(0, (x - 1) * 0.86).all()
    assert truth["z"].between(0, (z - 1) * 4.0).all()
    again = render_trajectory(run_60, tmp_path / "again.tif", frames="0:6:2", seed=3, snr=8.0)
    assert again["offset"] == record["offset"]
    with tifffile.TiffFile(movie) as a, tifffile.TiffFile(tmp_path / "again.tif") as b:
        np.testing.assert_array_equal(a.asarray(), b.asarray())


def test_render_with_tau_shape_and_errors(run_60, tmp_path):
    rec = render_trajectory(
        run_60, tmp_path / "a.tif", tau="60s", frame_interval="4.62min", shape="60,50,20"
    )  # 4.62 min = 3 frames of 1.54 τ at τ = 60 s
    assert rec["trajectory_frames"][:3] == [0, 3, 6]
    assert rec["shape_tzyx"][1:] == [20, 50, 60]
    with pytest.raises(UserError, match="frame_interval"):
        render_trajectory(run_60, tmp_path / "b.tif", tau="60s", frame_interval="2min")
    with pytest.raises(TypeError, match="unexpected keyword argument 'brightness'"):
        render_trajectory(run_60, tmp_path / "b.tif", brightness=3)
    with pytest.raises(UserError, match=r"\.tif"):
        render_trajectory(run_60, tmp_path / "b.png")
    with pytest.raises(UserError, match="frames"):
        render_trajectory(run_60, tmp_path / "b.tif", frames="100:200")
    assert not (tmp_path / "b.tif").exists()
