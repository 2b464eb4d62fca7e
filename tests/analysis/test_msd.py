"""MSD and ⟨Δr⁴⟩: analytic walks, brute-force pooled pairs, drift, rotation, trackpy, freud."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from activetissue.analysis.dynamics import local_slope, window_estimates
from activetissue.analysis.msd import (
    mean_squared_displacement,
    subtract_drift,
    subtract_rotation,
)
from activetissue.errors import UserError


def brute_force(pos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pooled-pairs MSD, ⟨Δr⁴⟩ and pair counts by looping over every lag."""
    n_frames = pos.shape[1]
    msd, msd4, count = (np.full(n_frames, np.nan), np.full(n_frames, np.nan), np.zeros(n_frames))
    for k in range(n_frames):
        d2 = np.sum((pos[:, k:] - pos[:, : n_frames - k]) ** 2, axis=-1)
        d2 = d2[np.isfinite(d2)]
        count[k] = len(d2)
        if len(d2):
            msd[k], msd4[k] = d2.mean(), (d2**2).mean()
    return msd, msd4, count


def brownian(n: int, t: int, dim: int, diff: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    steps = rng.normal(0.0, np.sqrt(2 * diff), size=(n, t, dim))
    steps[:, 0] = 0.0
    return np.cumsum(steps, axis=1)


def rotation_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


# --------------------------------------------------------------------------- analytic walks


def test_brownian_msd_is_6Dt_with_alpha_1_and_gaussian():
    diff = 0.25
    pos = brownian(300, 400, 3, diff, seed=1)
    res = mean_squared_displacement(pos, frame_interval=2.0, remove_drift=False)
    lag = res.lag
    assert lag[1] == 2.0
    # Brownian steps of variance 2·D per frame and coordinate, frames every 2 time units.
    expected = 6 * diff * res.lag_frames
    k = slice(1, 41)
    np.testing.assert_allclose(res.msd[k], expected[k], rtol=0.04)
    assert np.all(np.abs(res.alpha2[k]) < 0.04)
    est = window_estimates(lag, res.msd, 3)
    assert est.alpha == pytest.approx(1.0, abs=0.08)
    assert est.D == pytest.approx(diff / 2.0, rel=0.15)  # D per time unit (frames 2 apart)
    np.testing.assert_allclose(local_slope(lag, res.msd)[k], 1.0, atol=0.08)


def test_ballistic_motion_has_alpha_2():
    rng = np.random.default_rng(2)
    v = rng.normal(size=(50, 1, 3))
    pos = v * np.arange(100)[None, :, None] + rng.normal(size=(50, 1, 3))
    res = mean_squared_displacement(pos, remove_drift=False)
    np.testing.assert_allclose(res.msd[1:], np.mean(np.sum(v**2, -1)) * res.lag[1:] ** 2, rtol=1e-9)
    np.testing.assert_allclose(local_slope(res.lag, res.msd)[1:], 2.0, rtol=1e-9)
    assert window_estimates(res.lag, res.msd, 3).alpha == pytest.approx(2.0, rel=1e-9)


def test_equal_jumps_have_alpha2_minus_0p4_at_one_step():
    rng = np.random.default_rng(3)
    steps = rng.normal(size=(200, 200, 3))
    steps *= 0.7 / np.linalg.norm(steps, axis=-1, keepdims=True)
    pos = np.cumsum(steps, axis=1)
    res = mean_squared_displacement(pos, remove_drift=False)
    assert res.msd[1] == pytest.approx(0.49, rel=1e-9)
    assert res.alpha2[1] == pytest.approx(-0.4, abs=1e-9)
    # A sum of n independent jumps has α₂ = −0.4 / n.
    assert res.alpha2[2] == pytest.approx(-0.2, abs=0.01)
    assert res.alpha2[5] == pytest.approx(-0.08, abs=0.012)


@pytest.mark.parametrize("dim", [1, 2])
def test_gaussian_alpha2_vanishes_in_1d_and_2d(dim):
    pos = brownian(400, 200, dim, 1.0, seed=4 + dim)
    res = mean_squared_displacement(pos if dim > 1 else pos[..., 0], remove_drift=False)
    assert res.dim == dim
    np.testing.assert_allclose(res.msd[1:21], 2 * dim * res.lag[1:21], rtol=0.05)
    assert np.all(np.abs(res.alpha2[1:21]) < 0.05)


# --------------------------------------------------------------------------- brute force


@st.composite
def gappy_tracks(draw):
    n = draw(st.integers(1, 4))
    t = draw(st.integers(1, 14))
    dim = draw(st.integers(1, 3))
    pos = draw(arrays(np.float64, (n, t, dim), elements=st.floats(-100, 100, width=64)))
    missing = draw(arrays(np.bool_, (n, t)))
    pos[missing] = np.nan
    return pos


@settings(max_examples=80, deadline=None)
@given(gappy_tracks(), st.integers(1, 5), st.booleans())
def test_fft_matches_pooled_pairs_brute_force(pos, chunk, per_track):
    res = mean_squared_displacement(pos, remove_drift=False, chunk_size=chunk, per_track=per_track)
    msd, msd4, count = brute_force(pos)
    np.testing.assert_array_equal(res.n_pairs, count)
    finite = pos[np.isfinite(pos)]
    spread = max(float(np.ptp(finite)) if finite.size else 1.0, 1.0)
    np.testing.assert_allclose(res.msd, msd, rtol=1e-9, atol=1e-10 * spread**2)
    np.testing.assert_allclose(res.msd4, msd4, rtol=1e-9, atol=1e-10 * spread**4)
    if per_track:
        pt = res.per_track
        np.testing.assert_array_equal(pt.n_pairs.sum(axis=0), res.n_pairs)
        ok = res.n_pairs > 0
        np.testing.assert_allclose(
            pt.sum2.sum(axis=0)[ok] / res.n_pairs[ok], msd[ok], rtol=1e-9, atol=1e-10 * spread**2
        )


def test_max_lag_truncates_without_changing_values():
    pos = brownian(10, 80, 3, 1.0, seed=5)
    pos[np.random.default_rng(5).random((10, 80)) < 0.2] = np.nan
    full = mean_squared_displacement(pos)
    part = mean_squared_displacement(pos, max_lag=10)
    assert len(part.lag) == 11
    np.testing.assert_allclose(part.msd, full.msd[:11], rtol=1e-10)
    np.testing.assert_allclose(part.msd4, full.msd4[:11], rtol=1e-10)


def test_large_offsets_keep_precision():
    # Positions far from the origin (µm-scale coordinates of a large explant).
    pos = brownian(20, 300, 3, 0.01, seed=6) + np.array([5e4, -3e4, 1e4])
    pos[:, ::7] = np.nan
    res = mean_squared_displacement(pos, remove_drift=False)
    msd, msd4, _ = brute_force(pos)
    np.testing.assert_allclose(res.msd[1:], msd[1:], rtol=1e-7)
    np.testing.assert_allclose(res.msd4[1:], msd4[1:], rtol=1e-6)


def test_bad_shape_is_a_user_error():
    with pytest.raises(UserError):
        mean_squared_displacement(np.zeros((2, 3, 3, 1)))


# --------------------------------------------------------------------------- drift, rotation


def test_drift_removal_recovers_planted_drift_with_gaps():
    rng = np.random.default_rng(7)
    walk = brownian(60, 150, 3, 0.005, seed=7)
    walk[rng.random(walk.shape[:2]) < 0.15] = np.nan
    v = np.array([0.4, -0.2, 0.1])
    drifting = walk + v * np.arange(150)[None, :, None]
    _, drift = subtract_drift(drifting)
    # What is removed is the planted drift (60 at the end) plus the walkers' own mean
    # motion, a random walk of about 0.17 after 150 frames here.
    assert np.max(np.abs(drift - v * np.arange(150)[:, None])) < 0.7
    # The corrected MSD is identical to that of the walk without the planted drift.
    a = mean_squared_displacement(drifting).msd
    b = mean_squared_displacement(walk).msd
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    raw = mean_squared_displacement(drifting, remove_drift=False).msd
    assert raw[100] > 10 * a[100]


def test_drift_path_without_gaps_is_the_centre_of_mass_path():
    walk = brownian(30, 50, 2, 1.0, seed=8)
    _, drift = subtract_drift(walk)
    com = walk.mean(axis=0)
    np.testing.assert_allclose(drift, com - com[0], atol=1e-12)


def test_rotation_removal_recovers_planted_rigid_rotation():
    rng = np.random.default_rng(9)
    n, t = 80, 120
    body = rng.uniform(-1, 1, size=(n, 3)) * 8.0
    walk = body[:, None, :] + brownian(n, t, 3, 0.002, seed=9)
    axis = np.array([0.3, 0.5, 1.0])
    rot = np.array([rotation_matrix(axis, 0.02 * k) for k in range(t)])
    shift = np.array([0.05, 0.02, -0.03]) * np.arange(t)[:, None]
    turned = np.einsum("tij,ntj->nti", rot, walk) + shift[None]
    turned[rng.random((n, t)) < 0.1] = np.nan
    walk_gappy = np.where(np.isnan(turned), np.nan, walk)

    _, rotations, _ = subtract_rotation(turned)
    # Recovered rotation equals the planted one up to the walkers' own net rotation, a
    # random walk of about 0.0025 rad per frame here.
    angle_error = [
        np.arccos(np.clip((np.trace(rotations[k].T @ rot[k]) - 1) / 2, -1, 1)) for k in range(t)
    ]
    assert max(angle_error) < 0.04
    assert np.arccos((np.trace(rot[-1]) - 1) / 2) > 2.0  # the planted turn is large

    a = mean_squared_displacement(turned, remove_rotation=True).msd
    b = mean_squared_displacement(walk_gappy, remove_rotation=True).msd
    np.testing.assert_allclose(a, b, rtol=1e-6)
    c = mean_squared_displacement(walk_gappy, remove_drift=False).msd
    np.testing.assert_allclose(a[1:60], c[1:60], rtol=0.1)
    raw = mean_squared_displacement(turned).msd
    assert raw[60] > 30 * a[60]


# --------------------------------------------------------------------------- other codes


def _table(pos: np.ndarray) -> pd.DataFrame:
    n, t, _ = pos.shape
    df = pd.DataFrame(
        {
            "particle": np.repeat(np.arange(n), t),
            "frame": np.tile(np.arange(t), n),
            "x": pos[..., 0].ravel(),
            "y": pos[..., 1].ravel(),
            "z": pos[..., 2].ravel(),
        }
    )
    return df.dropna()


@pytest.mark.filterwarnings("ignore:Starting with pandas version 4.0")  # inside trackpy
def test_matches_trackpy_emsd_and_gappy_msd():
    trackpy = pytest.importorskip("trackpy")
    pos = brownian(12, 60, 3, 0.3, seed=10)
    ref = trackpy.emsd(_table(pos), mpp=1, fps=1, max_lagtime=59, pos_columns=["x", "y", "z"])
    ours = mean_squared_displacement(pos, remove_drift=False)
    np.testing.assert_allclose(ours.msd[1:], ref.to_numpy(), rtol=1e-10)
    # One track with gaps: trackpy's per-track MSD is the pooled-pairs mean.
    one = pos[:1].copy()
    one[0, [3, 4, 10, 30, 31, 32]] = np.nan
    ref1 = trackpy.msd(_table(one), mpp=1, fps=1, max_lagtime=59, pos_columns=["x", "y", "z"])
    ours1 = mean_squared_displacement(one, remove_drift=False).msd[1:]
    r1 = ref1["msd"].to_numpy()
    ok = np.isfinite(r1)
    assert ok.sum() > 50
    np.testing.assert_allclose(ours1[ok], r1[ok], rtol=1e-10)
    assert np.all(np.isnan(ours1[~ok]))


def test_matches_freud_window_msd():
    freud = pytest.importorskip("freud")
    pos = brownian(25, 90, 3, 0.3, seed=11).astype(np.float32).astype(np.float64)
    ref = freud.msd.MSD(mode="window").compute(np.transpose(pos, (1, 0, 2))).msd
    ours = mean_squared_displacement(pos, remove_drift=False).msd
    # freud works in float32.
    np.testing.assert_allclose(ours[1:], ref[1:], rtol=2e-4, atol=1e-4)
