"""Nuclei detection, filters, minmass, linking and the scores against a known truth."""

import numpy as np
import pandas as pd
import pytest

from activetissue.errors import UserError
from activetissue.imaging import nuclei as nu
from activetissue.imaging.render import RenderSettings, render_stack

VOXEL = (0.86, 0.86, 4.0)
DIAMETER = (8.0, 8.0, 12.0)


def _lattice(n_side=3, spacing=14.0, seed=0, jitter=1.5):
    """Nuclei on a jittered cubic lattice, µm, inside a stack with room at every face."""
    rng = np.random.default_rng(seed)
    g = np.arange(n_side) * spacing
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    pts = pts + rng.uniform(-jitter, jitter, size=pts.shape) + np.array([14.0, 14.0, 12.0])
    shape = (int((pts[:, 2].max() + 12) / 4) + 1, int((pts[:, 1].max() + 14) / 0.86) + 1)
    return pts, (shape[0], shape[1], shape[1])


def _truth_table(frames_pos):
    n_f, n = frames_pos.shape[:2]
    return pd.DataFrame(
        {
            "particle": np.tile(np.arange(n), n_f),
            "frame": np.repeat(np.arange(n_f), n),
            "x": frames_pos[:, :, 0].ravel(),
            "y": frames_pos[:, :, 1].ravel(),
            "z": frames_pos[:, :, 2].ravel(),
        }
    )


def test_geometry_in_odd_voxels_per_axis():
    g = nu.feature_geometry(DIAMETER, VOXEL)
    assert g.diameter_voxels == (3, 9, 9)  # z, y, x
    assert g.separation == (6.0, 6.0, 6.0)  # 0.75 × the smallest diameter, isotropic in µm
    assert g.separation_voxels == pytest.approx((1.5, 6 / 0.86, 6 / 0.86))
    assert nu.odd_voxels(10.2, 1.0) == 11 and nu.odd_voxels(9.9, 1.0) == 9
    assert nu.feature_geometry(8.0, (1, 1, 1)).diameter == (8.0, 8.0, 8.0)


def test_diameter_below_three_voxels_is_a_user_error():
    with pytest.raises(UserError, match=r"diameter: 8 um is 2 voxels along z.*8,8,12um"):
        nu.feature_geometry(8.0, VOXEL)
    with pytest.raises(UserError, match="diameter"):
        nu.feature_geometry((2.0, 8.0, 12.0), VOXEL)


def test_check_frame_names_the_frame():
    nu.check_frame(np.arange(8).reshape(2, 2, 2), 0)
    with pytest.raises(UserError, match="frame 3: empty"):
        nu.check_frame(np.zeros((4, 5, 5), np.uint16), 3)
    with pytest.raises(UserError, match="frame 1: constant"):
        nu.check_frame(np.full((4, 5, 5), 7, np.uint16), 1)
    with pytest.raises(UserError, match="frame 2: empty"):
        nu.check_frame(np.zeros((0, 5, 5)), 2)


def test_noise_estimate_is_robust_to_nuclei():
    pts, shape = _lattice()
    s = RenderSettings(voxel_size=VOXEL, snr=10, background=100, read_noise=5)
    frame = render_stack(pts[None], shape, s, seed=1)[0]
    assert nu.noise_sigma(frame) == pytest.approx(s.noise, rel=0.15)


def test_locate_finds_every_nucleus_with_sub_voxel_accuracy():
    pts, shape = _lattice(seed=2)
    frame = render_stack(pts[None], shape, RenderSettings(voxel_size=VOXEL, snr=10), seed=2)[0]
    g = nu.feature_geometry(DIAMETER, VOXEL)
    errors = {}
    for refine in ("auto", "com"):
        found = nu.locate_frame(frame, g, refine=refine)
        found["frame"] = 0
        score, _ = nu.match_detections(_truth_table(pts[None]), found, 2.0)
        assert score.recall == 1.0 and score.precision == 1.0
        errors[refine] = score.rms_error
    assert errors["auto"][0] < 0.3 and errors["auto"][1] < 0.3
    # The Gaussian three-point fit removes the centroid's pull towards z-voxel centres.
    assert errors["auto"][2] < 0.4
    assert errors["auto"][2] < 0.6 * errors["com"][2]
    found = nu.locate_frame(frame, g)
    assert set(nu.OUTPUT_COLUMNS) - {"frame"} <= set(found.columns)
    assert (found["size"] > 0).all() and (found["mass"] > 0).all()


def test_stack_smaller_than_the_feature():
    g = nu.feature_geometry(DIAMETER, VOXEL)
    with pytest.raises(UserError, match="along Z"):
        nu.locate_frame(np.ones((2, 30, 30), np.uint16), g)


def test_edge_filter_drops_features_cut_by_faces():
    g = nu.feature_geometry(DIAMETER, VOXEL)
    shape = (10, 50, 60)  # z extent: -2 .. 38 µm
    f = pd.DataFrame({"x": [20.0, 2.0, 20.0, 20.0], "y": [20.0, 20.0, 20.0, 20.0]})
    f["z"] = [20.0, 20.0, 3.0, 33.0]
    assert nu.edge_filter(f, shape, g).tolist() == [True, False, False, False]


def test_aggregate_mask_keeps_the_aggregate_and_drops_debris():
    pts, _ = _lattice(n_side=4, spacing=12.0, seed=3)
    debris = np.array([[pts[:, 0].max() + 45.0, pts[:, 1].mean(), pts[:, 2].mean()]])
    allp = np.concatenate([pts, debris])
    shape = (int((allp[:, 2].max() + 12) / 4) + 1, 100, int((allp[:, 0].max() + 14) / 0.86) + 1)
    frame = render_stack(allp[None], shape, RenderSettings(voxel_size=VOXEL), seed=3)[0]
    g = nu.feature_geometry(DIAMETER, VOXEL)
    found = nu.locate_frame(frame, g)
    mask = nu.aggregate_mask(frame, g)
    inside = nu.inside_mask(found, mask)
    far = found["x"].to_numpy() > pts[:, 0].max() + 20
    assert far.sum() == 1 and not inside[far].any()  # the lone nucleus is debris
    assert inside[~far].all() and (~far).sum() == len(pts)  # surface nuclei stay inside
    assert 0 < mask.fraction < 1


def test_choose_minmass_bimodal_unimodal_and_empty():
    rng = np.random.default_rng(0)
    nuclei = rng.lognormal(np.log(2000), 0.2, 300)
    noise = rng.lognormal(np.log(50), 0.4, 3000)
    both = nu.choose_minmass(np.concatenate([nuclei, noise]))
    assert both.method == "otsu"
    assert (nuclei > both.value).mean() > 0.99 and (noise < both.value).mean() > 0.99
    only = nu.choose_minmass(nuclei)
    assert only.method == "tail"
    assert (nuclei > only.value).mean() > 0.99
    given = nu.MinmassChoice(5.0, "given", 10)
    assert given.as_dict()["method"] == "given"
    with pytest.raises(UserError, match="no candidate"):
        nu.choose_minmass(np.array([]))


def test_link_random_walkers_exactly_and_count_gaps():
    rng = np.random.default_rng(1)
    n, frames = 30, 12
    start = np.stack(np.meshgrid(*[np.arange(0, 40, 13.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    start = start[:n]
    pos = start + np.cumsum(rng.normal(0, 0.8, size=(frames, len(start), 3)), axis=0)
    truth = _truth_table(pos)
    det = truth.drop(columns="particle").sample(frac=1.0, random_state=0)  # any row order
    gap_row = det[(det["frame"] == 5)].index[0]
    det = det.drop(index=gap_row)  # one missed detection
    tracks, stats = nu.link_nuclei(det, search_range=5.0, memory=2)
    assert stats.n_tracks == len(start)
    assert stats.gaps_filled == 1 and stats.frames_bridged == 1
    assert stats.links_dropped == 0
    assert stats.n_links == len(det) - len(start)
    assert stats.mean_length == pytest.approx(len(det) / len(start))
    assert tracks["particle"].iloc[0] == 0
    score, matches = nu.match_detections(truth, tracks, 1e-6 + 0.01)
    assert score.n_matched == len(det)
    # every true link is kept except the two around the missed detection
    assert nu.link_recovery(matches) == pytest.approx(1 - 2 / (len(start) * (frames - 1)))


def test_linking_statistics_counts_unmade_links_and_singles():
    t = pd.DataFrame(
        {
            "particle": [0, 0, 0, 1, 1, 2],
            "frame": [0, 1, 2, 3, 4, 0],
            "x": [0.0, 0.5, 1.0, 2.0, 2.5, 50.0],
            "y": 0.0,
            "z": 0.0,
        }
    )
    s = nu.linking_statistics(t, search_range=5.0, memory=0)
    assert s.links_dropped == 1  # track 0 ends at frame 2, track 1 starts 1 µm away at 3
    assert s.n_single == 1 and s.n_tracks == 3 and s.n_links == 3
    assert nu.linking_statistics(t, search_range=0.5, memory=0).links_dropped == 0


def test_link_recovery_sees_a_swap():
    truth = _truth_table(
        np.array([[[0.0, 0, 0], [10, 0, 0]], [[0.5, 0, 0], [10.5, 0, 0]], [[1, 0, 0], [11, 0, 0]]])
    )
    tracks = truth.copy()
    tracks.loc[(tracks["frame"] == 2), "particle"] = [1, 0]  # swapped in the last frame
    _, matches = nu.match_detections(truth, tracks, 0.1)
    assert nu.link_recovery(matches) == pytest.approx(0.5)


def test_link_errors():
    with pytest.raises(UserError, match="no nuclei"):
        nu.link_nuclei(pd.DataFrame(columns=["frame", "x", "y", "z"]), search_range=1.0)
    with pytest.raises(UserError, match="search_range"):
        nu.link_nuclei(pd.DataFrame({"frame": [0], "x": [0], "y": [0], "z": [0]}), search_range=0)
